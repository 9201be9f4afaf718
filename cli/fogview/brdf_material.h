// fogview's "tabulated" material: the output of `fogmap brdf` (slices.exr,
// effective_t*.exr, brdf.json), ready for textures. The spheres of the
// point-light mode are shaded with it: the original slices for the directly
// transmitted light, the effective ones for the airlight (paper section 6.3).
#pragma once
#include <string>
#include <vector>

#include "io/image_io.h"

namespace fogview {

struct BrdfMaterial {
    int theta_o_count = 0, width = 0, height = 0;
    // Layer l = i * theta_o_count + j: i = 0 the original slices S, i >= 1 the
    // effective slices of tsp[i - 1] divided by Tsp e^-Tsp (so that
    // interpolation in ln Tsp between nodes sees a slowly varying function).
    std::vector<fogmap::Image> layers;
    std::vector<double> tsp;  // ascending
};

// Reads DIR/brdf.json and its files. Throws fogmap::Error naming the file.
BrdfMaterial load_brdf_material(const std::string& dir);

// The radiance I0/Dsp^2 (e^-Tsp S + S_eff(Tsp)) the shader computes, from the
// same layers and the same interpolation (the tests' CPU reference):
// theta_o linear between slices, ln Tsp linear between nodes (held beyond
// them), bilinear within a slice at the local light direction (x toward the
// outgoing azimuth, z the normal).
void brdf_material_radiance(const BrdfMaterial& m, double theta_o, const double light_local[3], double tsp, double i0_over_d2, double rgb[3]);

}  // namespace fogview
