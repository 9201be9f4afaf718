#include "core/progress.h"

#include <atomic>
#include <mutex>

namespace fogmap {
namespace {
std::mutex g_mutex;
std::function<void(const char*, double)> g_observer;
std::atomic<bool> g_wanted{false};
}  // namespace

void set_work_progress(std::function<void(const char* what, double fraction)> observer) {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_observer = std::move(observer);
    g_wanted = static_cast<bool>(g_observer);
}

bool work_progress_wanted() { return g_wanted.load(std::memory_order_relaxed); }

void report_work_progress(const char* what, double fraction) {
    if (!work_progress_wanted()) return;
    std::lock_guard<std::mutex> lock(g_mutex);
    if (g_observer) g_observer(what, fraction);
}

}  // namespace fogmap
