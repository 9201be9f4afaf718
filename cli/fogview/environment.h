// What fogview's environment mode shows: fogmap's maps, loaded from an
// output folder (or made in-process from an input map).
#pragma once
#include <string>
#include <vector>

#include "io/image_io.h"

namespace fogview {

struct EnvironmentMaps {
    double exact_tsv = 0.0;           // the Tsv of fogged.exr (exact PSF)
    std::string psf;                  // "exact" or "factored"
    fogmap::Image fogged, irradiance;
    std::vector<double> exponents;    // up to 4 Phong exponents, ascending
    std::vector<fogmap::Image> specular;
    bool has_basis = false;           // basis/: run-time Tsv and clear day
    fogmap::Image L, npsf, irradiance_L, irradiance_npsf;
    std::vector<fogmap::Image> specular_L, specular_npsf;
};

// Reads a fogmap output folder. Throws fogmap::Error naming the missing file.
EnvironmentMaps load_output_folder(const std::string& dir);

// Runs fogmap's convolve pipeline on an input map into `work_dir` (outputs
// fogged, irradiance, specular 16/64/256/1024 and basis), then loads it.
EnvironmentMaps convolve_and_load(const std::string& input, double tsv, const std::string& work_dir, bool progress);

// Solid-angle weighted mean radiance of a lat-long map (the fog colour of
// OpenGL-style fog).
void mean_radiance(const fogmap::Image& image, float rgb[3]);

// Bilinear lookup of a lat-long map in direction d (OpenEXR convention),
// exactly as the shader's texture() does: the tests' CPU reference.
void sample_latlong(const fogmap::Image& image, const double d[3], double rgb[3]);

}  // namespace fogview
