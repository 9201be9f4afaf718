// The main job: a lat-long map in, fog-convolved and prefiltered maps out
// (paper section 6.4, eq. 25-27).
#pragma once
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "core/psf.h"
#include "core/zonal.h"
#include "io/image_io.h"

namespace fogmap {

enum class NonFinitePolicy { Error, Black, Neighbors };

// split: exact pixel-space treatment of the near field and of bright sources,
// SH for the rest (docs/design.md section 8), right at every pixel.
// sh: every output through SH alone at a band from the energy tolerance
// (the earlier method, kept for comparison).
enum class Method { Split, Sh };
Method parse_method(const std::string& name);
const char* to_string(Method method);

struct ConvolveOptions {
    std::string input;
    std::string output_dir;
    double tsv = 0.0;           // optical thickness of the medium to the environment, Tsv = beta D
    double beta = -1.0;         // recorded in metadata when given (with distance)
    double distance = -1.0;
    PsfModel psf = PsfModel::Exact;  // Exact, or Npsf for the paper's factorisation (eq. 22)
    // attenuated airlight fogged irradiance specular basis runtime sh report
    std::set<std::string> outputs = {"airlight", "fogged", "irradiance", "specular", "sh", "report"};
    std::vector<double> phong = {1, 4, 16, 64, 256, 1024};
    Method method = Method::Split;
    // split: per-pixel bound |out - truth| <= X (|truth| + 1e-3 mean(truth));
    // sh: allowed fraction of each output's energy lost to band limiting.
    double tolerance = 1e-3;
    int min_prefilter_height = 32;  // smallest irradiance/specular map (rows)
    int lmax = -1;              // cap on every band limit; -1 = from the tolerance
    Window window = Window::Hann;
    int sh_bands = 3;
    // runtime: the basis covers Tsv in [tsv_range_min, tsv_range_max] and
    // objects up to optical depth tvp_range_max (docs/design.md section 11).
    double tsv_range_min = 0.05, tsv_range_max = 10.0;
    double tvp_range_max = INFINITY;
    WriteOptions write;
    ColorOptions color;
    NonFinitePolicy nonfinite = NonFinitePolicy::Error;
    bool keep_negative = false;
    size_t max_pixels = kDefaultMaxPixels;  // larger inputs are refused before they are read
    std::function<void(const std::string& stage, double fraction)> progress;  // may be empty
};

const std::set<std::string>& known_outputs();

struct OutputRecord {
    std::string file;      // path relative to the output folder
    int width = 0, height = 0, lmax = 0;
    double truncation_error = 0.0;  // estimated energy fraction lost to band limit + window
    double min_value = 0.0;
    std::string method;             // split, stencil or sh
    double error_estimate = -1.0;   // split: the run's own estimate of its per-pixel error, relative to the bound's scale (-1: none)
    bool bound_met = true;          // split: the output is within the per-pixel bound --tolerance X by construction (not: a warning says so)
    double max_value = 0.0;
    size_t bright_pixels = 0;
    double seconds = 0.0;           // compute time of this output (not its writing)
};

struct ConvolveResult {
    std::vector<OutputRecord> outputs;
    double seconds_total = 0.0;
    std::string report_json;  // what report.json holds
    std::vector<std::string> warnings;
};

// One file a run makes: its path in the output folder, what it is
// (attenuated airlight fogged irradiance specular basis sh report) and, for
// prefiltered lighting, the kernel spec of its lobe ("cosine", "phong:s=16").
struct PlannedOutput {
    std::string file;
    std::string kind;
    std::string lobe;
};
// The outputs `options` asks for, in the order a run makes them: what the
// run checks against its input before it starts, and what it emits.
std::vector<PlannedOutput> plan_outputs(const ConvolveOptions& options);

// Runs the whole job. Throws Error; on failure no output file is left
// half-written (each is written to a temporary file and renamed).
ConvolveResult run_convolve(const ConvolveOptions& options);

// Name of a specular output for exponent s: specular_s0016.
std::string specular_name(double exponent);

}  // namespace fogmap
