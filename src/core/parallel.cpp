#include "core/parallel.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <exception>

namespace fogmap {
namespace {
std::atomic<int> g_threads{0};
}

void set_thread_count(int threads) {
    g_threads = std::max(0, threads);
    omp_set_dynamic(0);
    omp_set_max_active_levels(1);  // an inner parallel region runs on one thread
    omp_set_num_threads(thread_count());
}

int thread_count() {
    const int t = g_threads.load();
    return t > 0 ? t : std::max(1, omp_get_max_threads());
}

void parallel_for(int count, const std::function<void(int)>& body) {
    const int threads = std::min(thread_count(), count);
    if (threads <= 1 || omp_in_parallel()) {
        for (int i = 0; i < count; ++i) body(i);
        return;
    }
    std::exception_ptr error;
    std::atomic<bool> failed{false};
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int i = 0; i < count; ++i) {
        if (failed.load(std::memory_order_relaxed)) continue;
        try {
            body(i);
        } catch (...) {
#pragma omp critical(fogmap_parallel_error)
            if (!failed.exchange(true)) error = std::current_exception();
        }
    }
    if (error) std::rethrow_exception(error);
}

}  // namespace fogmap
