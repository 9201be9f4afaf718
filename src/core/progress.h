// Progress of long numerical work (the multipliers of a very high band, say),
// reported to whoever set an observer: the command line shows it on a
// terminal. Without an observer, reporting costs an atomic load.
#pragma once
#include <functional>

namespace fogmap {

// `observer(what, fraction)` may be called from any thread; calls are serialised.
void set_work_progress(std::function<void(const char* what, double fraction)> observer);
bool work_progress_wanted();
void report_work_progress(const char* what, double fraction);

}  // namespace fogmap
