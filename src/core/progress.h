// Progress of long work, one type for all of it: Progress(stage, fraction
// of that stage done). It travels two ways:
//  - passed to a job (ConvolveOptions::progress, airlight_split,
//    prefilter_split), which calls it with its stages;
//  - set for the process (set_work_progress), for numerics that no caller
//    passes one to: the multipliers of a very high band, the run-time
//    basis fit, PRT ray casting, the effective BRDF. Without an observer,
//    reporting costs an atomic load.
// An empty Progress reports nothing.
#pragma once
#include <functional>
#include <string>

namespace fogmap {

using Progress = std::function<void(const std::string& stage, double fraction)>;

// Calls `progress` if it is set.
inline void report(const Progress& progress, const std::string& stage, double fraction) {
    if (progress) progress(stage, fraction);
}

// The process's observer; it may be called from any thread, calls are serialised.
void set_work_progress(Progress observer);
bool work_progress_wanted();
void report_work_progress(const std::string& stage, double fraction);

}  // namespace fogmap
