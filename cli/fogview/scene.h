// fogview's scene mode (paper section 6.5, figure 16): a mesh with its PRT
// transfer (fogmap transfer) lit by the fogged lighting's SH. Where the
// output folder has runtime/, the lighting follows Tsv through the run-time
// basis, SH[X(T)] = e^-T SH[L] + T e^-T sum_k c_k(T, inf) SH[B_k] (the SH of
// its background maps, taken here); else it is sh.json's, at its Tsv only.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "environment.h"
#include "prt/mesh.h"
#include "prt/transfer.h"

namespace fogview {

using Rgb = std::array<double, 3>;

struct Scene {
    fogmap::TriangleMesh mesh;
    fogmap::Transfer transfer;
    int bands = 0;                         // of the lighting used (<= the transfer's)
    std::vector<Rgb> sh_L;                 // SH of the clear-day map (runtime/background_L.exr); empty: none
    std::vector<std::vector<Rgb>> sh_B;    // SH of each runtime/background_bKK.exr
    std::vector<Rgb> sh_fixed;             // sh.json "fogged" at sh_fixed_tsv, when there is no runtime/
    double sh_fixed_tsv = 0.0;
};

// Reads the transfer file and the lighting's SH from the folder's maps.
// Throws fogmap::Error naming the file.
Scene load_scene(const std::string& transfer_file, const std::string& folder, const EnvironmentMaps& maps);

// The lighting's SH at Tsv (clear: Tsv = 0, the clear-day map).
std::vector<Rgb> scene_lighting(const Scene& scene, const EnvironmentMaps& maps, double tsv, bool clear);

// Exit radiance sum_lm L_lm T_lm of every vertex (RGB, vertex-major).
std::vector<float> vertex_radiance(const Scene& scene, const std::vector<Rgb>& lighting);

}  // namespace fogview
