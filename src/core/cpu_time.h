// CPU time, user + system, of every thread: of this process so far, or of
// a child from wait4's rusage; and wall time since a steady-clock instant.
#pragma once
#include <sys/resource.h>

#include <chrono>

namespace fogmap {

inline double seconds_since(std::chrono::steady_clock::time_point t) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(); }

inline double cpu_seconds(const rusage& u) { return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec); }

inline double process_cpu_seconds() {
    rusage u{};
    return getrusage(RUSAGE_SELF, &u) == 0 ? cpu_seconds(u) : 0.0;
}

}  // namespace fogmap
