// What fogview's environment mode shows: fogmap's maps, loaded from an
// output folder (or made in-process from an input map).
#pragma once
#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "io/image_io.h"
#include "pipeline/runtime_output.h"

namespace fogview {

// The largest run-time rank the viewer's shader takes (fogmap's own cap).
constexpr int kMaxRuntimeRank = 48;

// A prefiltered map a sphere shows: its file stem, its kernel spec and
// how sharp the lobe is, as the Phong exponent s with the same mean cosine
// (Lambda_1 / Lambda_0 = (s + 1) / (s + 2)).
struct SpecularLobe {
    std::string stem, spec;
    double exponent = 0.0;
};

// The maps of fogmap's filters, f = 0 the background, 1 the irradiance,
// 2 + i the lobe lobes[i]; each filter's maps share one size.
struct EnvironmentMaps {
    double exact_tsv = 0.0;           // the Tsv of fogged.exr (exact PSF)
    std::string psf;                  // "exact" or "factored"
    std::vector<SpecularLobe> lobes;  // up to 4, the sharpness nearest Phong 16, 64, 256, 1024; ascending
    std::vector<fogmap::Image> exact;                 // fogged.exr, irradiance.exr, one map per lobe
    std::vector<std::vector<fogmap::Image>> rank1;    // basis/: {X[L], X[L conv NPSF]} per filter (eq. 22); empty: none
    std::vector<std::vector<fogmap::Image>> runtime;  // runtime/: {X[L], X[B_0], ..., X[B_R-1]} per filter; empty: none
    std::optional<fogmap::RuntimeOutput> runtime_table;  // runtime.json, with runtime/

    int filters() const { return 2 + static_cast<int>(lobes.size()); }
    bool has_rank1() const { return !rank1.empty(); }
    bool has_runtime() const { return !runtime.empty(); }
    bool has_clear_day() const { return has_rank1() || has_runtime(); }
};

// Reads a fogmap output folder: the prefiltered maps its report.json lists
// (in a folder without one, fogmap's specular_s*.exr names). Throws
// fogmap::Error naming the missing file.
EnvironmentMaps load_output_folder(const std::string& dir);

// Runs fogmap's convolve pipeline on an input map into `work_dir` (outputs
// fogged, irradiance, Phong 16/64/256/1024, basis, runtime unless
// `with_runtime` is false, and the report), then loads it.
// hg_g: the medium's Henyey-Greenstein asymmetry (0: isotropic; else no basis/, the paper's isotropic rank 1);
// all_orders: single + the higher scattering orders (no basis/ nor runtime/: they hold single scattering).
EnvironmentMaps convolve_and_load(const std::string& input, double tsv, const std::string& work_dir, bool progress, bool with_runtime = true,
                                  double hg_g = 0.0, bool all_orders = false);

// The run-time basis alone: its maps for `stems` (the filters of maps made
// by convolve_and_load from the same input) and runtime.json's table.
struct RuntimeMaps {
    std::vector<std::vector<fogmap::Image>> runtime;
    std::optional<fogmap::RuntimeOutput> table;
};
// Reads them from a folder (empty where it has no complete set; warnings on stderr).
RuntimeMaps load_runtime_maps(const std::string& dir, const std::vector<std::string>& stems);
// Makes them for `input` into `work_dir` (the slow part of convolve_and_load,
// for a viewer that shows its first frame first). Polls `cancelled` as it
// goes; returns empty maps when it was set.
RuntimeMaps convolve_runtime(const std::string& input, double tsv, double hg_g, const std::string& work_dir, const std::vector<std::string>& stems,
                             const std::atomic<bool>& cancelled);
// The filters' stems in the order EnvironmentMaps keeps them: background, irradiance, the lobes.
std::vector<std::string> filter_stems(const EnvironmentMaps& maps);

// The Phong exponent whose mean cosine is the kernel's (0 for the broadest).
double equivalent_phong_exponent(const std::string& spec);

// Solid-angle weighted mean radiance of a lat-long map (the fog colour of
// OpenGL-style fog).
void mean_radiance(const fogmap::Image& image, float rgb[3]);

// Bilinear lookup of a lat-long map in direction d (OpenEXR convention),
// exactly as the shader's texture() does: the tests' CPU reference.
void sample_latlong(const fogmap::Image& image, const double d[3], double rgb[3]);

}  // namespace fogview
