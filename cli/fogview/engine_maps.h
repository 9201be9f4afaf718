// What fogview's engine mode shows: fogmap's engine files (ibl.ktx2,
// dfg.ktx2, ibl_irradiance.ktx2, sh.json), shaded as real-time engines
// shade with them (the split sum, docs/design.md section 17), and the same
// formula on the CPU: the tests' reference for the shader.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/runtime_basis.h"
#include "engine/ibl_chain.h"
#include "engine/ktx2.h"

namespace fogview {

struct EngineMaps {
    fogmap::Ktx2Texture chain;                        // ibl.ktx2: level i the GGX lobe of roughness[i]
    std::vector<double> roughness;                    // fogmap:roughness
    fogmap::RoughnessMapping mapping = fogmap::RoughnessMapping::Filament;
    std::optional<fogmap::Ktx2Texture> irradiance;    // ibl_irradiance.ktx2 (E/pi), if the folder has it
    std::vector<std::array<double, 3>> sh;            // sh.json's filament_prescaled (9), if the folder has it
    fogmap::Ktx2Texture dfg;                          // dfg.ktx2: (A, B) at (n.v, roughness)
    double tsv = 0.0;
    // The chain at any Tsv (ibl_runtime.json, if the folder has it): the
    // chains of L and of the basis maps b_k, and each map's SH9 (Filament's
    // form). `basis` holds the table's background column as a run-time basis
    // of one column: chain(Tsv) = sum_i w_i chains[i] with w =
    // basis.background_weights(Tsv) (e^-Tsv, then Tsv e^-Tsv c_k(Tsv)).
    struct Runtime {
        std::vector<fogmap::Ktx2Texture> chains;           // L, b00, b01, ...
        std::vector<std::vector<std::array<double, 3>>> sh;  // per chain
        fogmap::RuntimeBasis basis;
    };
    std::optional<Runtime> runtime;
};

// Reads ibl.ktx2 and dfg.ktx2 (required), ibl_irradiance.ktx2 and
// sh.json (either, for the diffuse spheres), and ibl_runtime.json with its
// chains (optional) from a fogmap output folder.
// Throws fogmap::Error naming the missing or damaged file and the command
// that makes it.
EngineMaps load_engine_maps(const std::string& dir);

// The chain's (fractional) mip level for perceptual roughness r: the
// inverse of the file's roughness mapping, (N - 1) r (2 - r) or (N - 1) r.
double roughness_lod(const EngineMaps& maps, double roughness);

// A cube lookup as textureLod does it with GL_LINEAR_MIPMAP_LINEAR:
// bilinear within the face (clamped at its edges, where the GPU's
// seamless filtering blends across), linear between the two levels.
void cube_lookup(const fogmap::Ktx2Texture& cube, const double d[3], double lod, double rgb[3]);

// The DFG table's (A, B) at n.v and roughness, bilinear, clamped.
void dfg_lookup(const EngineMaps& maps, double n_dot_v, double roughness, double ab[2]);

// Filament's pre-scaled SH9 coefficients: sh.json's, or at `tsv` >= 0 the
// runtime maps' combined with their weights.
std::vector<std::array<double, 3>> sh9_at(const EngineMaps& maps, double tsv = -1.0);

// Filament's pre-scaled SH9: E/pi = max(0, sum f_i Y_i(n)) (sh9_at's coefficients).
void sh_irradiance_over_pi(const EngineMaps& maps, const double n[3], double rgb[3], double tsv = -1.0);

// The split sum's specular radiance for normal n and view vector v (unit,
// v towards the viewer): prefiltered(r = reflect(-v, n), lod(roughness)) (F0 A + B),
// the prefiltered light from ibl.ktx2, or at `tsv` >= 0 from the runtime chains.
void split_sum_specular(const EngineMaps& maps, const double n[3], const double v[3], double roughness, double f0, double rgb[3], double tsv = -1.0);

}  // namespace fogview
