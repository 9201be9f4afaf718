// fogmap bench: speed against error, on the user's maps, the bundled one
// and synthetic hard cases.
#pragma once
#include <set>
#include <string>
#include <vector>

namespace fogmap {

struct BenchOptions {
    std::vector<std::string> inputs;  // user maps (the bundled one is always added)
    std::string bundled;              // path of data/city.exr, "" to skip
    std::string output_dir;
    bool quick = false;               // small maps, few settings, < 1 minute; checks its claims
    int repeats = 5;                  // timing runs per measurement (median)
    bool verbose = true;              // progress on stderr
    // Sections to run: sh (SH-only airlight and prefilter sweeps, SH engine),
    // io, point (point-light formulations), psf (factorisation),
    // convolve (the whole job per pixel, split against sh), scale (the whole
    // job at scale_widths, time and peak memory), engine (the cube chain
    // beside cmgen, bench/bench_engine.h). Empty = all.
    std::set<std::string> sections;
    std::vector<int> scale_widths = {2048, 8192};
    std::string executable;           // the fogmap binary, for the scale section's child runs
    double tolerance = 1e-3;          // the per-pixel bound of the convolve and runtime sections' runs
    double hg_g = 0.0;                // convolve: the medium's Henyey-Greenstein asymmetry (0: isotropic)
    // engine: cmgen's path ("" = PATH) and the texels per level held to the truth.
    std::string cmgen;
    int engine_samples = 64;
};

// The section names BenchOptions::sections accepts.
const std::set<std::string>& bench_sections();

struct BenchRow {
    std::string map, family, setting;
    double seconds = 0.0;        // median wall time of the measured stage(s)
    double rel_l2 = 0.0, max_rel = 0.0, most_negative = 0.0;
    double baseline_ratio = 0.0; // time over a baseline run in the same process (libsharp, OIIO), 0 = none
    std::string note;
    double p99 = 0.0;            // per-pixel rows: 99th percentile of the error
};

struct BenchResult {
    std::vector<BenchRow> rows;
    std::vector<std::string> failed_checks;  // --quick's assertions that did not hold
    std::string markdown;
};

BenchResult run_bench(const BenchOptions& options);

}  // namespace fogmap
