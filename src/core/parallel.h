// Deterministic parallel loops: work is cut into fixed items independent
// of the thread count, so results are bit-identical at any --threads.
#pragma once
#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>
#include <vector>

namespace fogmap {

// Threads used by parallel_for; 0 = hardware concurrency. Set once from the CLI.
void set_thread_count(int threads);
int thread_count();

// Calls body(i) for i in [0, count), items spread over the threads. Each
// item must write only its own outputs. The first exception is rethrown.
template <class Body>
void parallel_for(int count, const Body& body) {
    const int threads = std::min(thread_count(), count);
    if (threads <= 1) {
        for (int i = 0; i < count; ++i) body(i);
        return;
    }
    std::atomic<int> next{0};
    std::exception_ptr error;
    std::atomic<bool> failed{false};
    auto worker = [&]() {
        for (int i; (i = next.fetch_add(1)) < count && !failed.load();) {
            try {
                body(i);
            } catch (...) {
                if (!failed.exchange(true)) error = std::current_exception();
            }
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    if (error) std::rethrow_exception(error);
}

}  // namespace fogmap
