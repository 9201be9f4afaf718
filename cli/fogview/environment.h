// What fogview's environment mode shows: fogmap's maps, loaded from an
// output folder (or made in-process from an input map).
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "io/image_io.h"
#include "pipeline/runtime_output.h"

namespace fogview {

// The largest run-time rank the viewer's shader takes (fogmap's own cap).
constexpr int kMaxRuntimeRank = 48;

// The maps of fogmap's filters, f = 0 the background, 1 the irradiance,
// 2 + i the Phong lobe exponents[i]; each filter's maps share one size.
struct EnvironmentMaps {
    double exact_tsv = 0.0;           // the Tsv of fogged.exr (exact PSF)
    std::string psf;                  // "exact" or "factored"
    std::vector<double> exponents;    // up to 4 Phong exponents, ascending
    std::vector<fogmap::Image> exact;                 // fogged.exr, irradiance.exr, specular_s*.exr
    std::vector<std::vector<fogmap::Image>> rank1;    // basis/: {X[L], X[L conv NPSF]} per filter (eq. 22); empty: none
    std::vector<std::vector<fogmap::Image>> runtime;  // runtime/: {X[L], X[B_0], ..., X[B_R-1]} per filter; empty: none
    std::optional<fogmap::RuntimeOutput> runtime_table;  // runtime.json, with runtime/

    int filters() const { return 2 + static_cast<int>(exponents.size()); }
    bool has_rank1() const { return !rank1.empty(); }
    bool has_runtime() const { return !runtime.empty(); }
    bool has_clear_day() const { return has_rank1() || has_runtime(); }
};

// Reads a fogmap output folder. Throws fogmap::Error naming the missing file.
EnvironmentMaps load_output_folder(const std::string& dir);

// Runs fogmap's convolve pipeline on an input map into `work_dir` (outputs
// fogged, irradiance, specular 16/64/256/1024, basis and runtime), then loads it.
EnvironmentMaps convolve_and_load(const std::string& input, double tsv, const std::string& work_dir, bool progress);

// Solid-angle weighted mean radiance of a lat-long map (the fog colour of
// OpenGL-style fog).
void mean_radiance(const fogmap::Image& image, float rgb[3]);

// Bilinear lookup of a lat-long map in direction d (OpenEXR convention),
// exactly as the shader's texture() does: the tests' CPU reference.
void sample_latlong(const fogmap::Image& image, const double d[3], double rgb[3]);

}  // namespace fogview
