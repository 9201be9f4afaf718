// fogmap bench's engine section: the GGX chain, the E/pi cube, SH9 and the
// DFG table of each real map, side by side with Filament's cmgen when it
// is installed: the same input (re-saved as plain EXR, which cmgen reads),
// cube size and levels (256 -> 16 for a 1024-wide map: Filament's roughness
// mapping), both against direct quadrature of the same GGX kernel at
// sampled texels (the brightest quarter and the rest at random), and the
// whole run's wall time of each.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "bench/bench.h"
#include "core/image.h"

namespace fogmap {

struct EngineBenchOptions {
    std::string cmgen;        // cmgen's path; "" = look it up in PATH (none: fogmap alone)
    int samples = 64;         // texels per level against the truth
    int repeats = 1;          // runs of each tool per map (median time)
    double tolerance = 1e-3;
};

// Rows: "engine fogmap" / "engine cmgen" per map and level (max_rel, p99,
// rel_l2 = median, over the bound |truth| + 1e-3 mean) and per map their
// wall times ("engine time"); a fogmap level above 0 outside 2X max or
// X/10 median without a warning is a failed check.
void bench_engine(const std::vector<std::pair<std::string, Image>>& maps, const std::string& scratch, const EngineBenchOptions& options,
                  std::vector<BenchRow>& rows, std::vector<std::string>& failed, const std::function<void(const std::string&)>& say);

}  // namespace fogmap
