#include "core/progress.h"

#include <atomic>
#include <mutex>

namespace fogmap {
namespace {
std::mutex g_mutex;
Progress g_observer;
std::atomic<bool> g_wanted{false};
}  // namespace

void set_work_progress(Progress observer) {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_observer = std::move(observer);
    g_wanted = static_cast<bool>(g_observer);
}

bool work_progress_wanted() { return g_wanted.load(std::memory_order_relaxed); }

void report_work_progress(const std::string& stage, double fraction) {
    if (!work_progress_wanted()) return;
    std::lock_guard<std::mutex> lock(g_mutex);
    if (g_observer) g_observer(stage, fraction);
}

}  // namespace fogmap
