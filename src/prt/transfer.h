// Precomputed radiance transfer (Sloan, Kautz and Snyder 2002) for the
// fogged lighting of the paper's section 6.5: per-vertex diffuse transfer
// vectors, shadowed and optionally interreflected, by ray casting with
// Embree. With the lighting's SH coefficients L_lm (sh.json: "fogged", the
// environment already convolved with the PSF), the exit radiance of a vertex
// is sum_lm L_lm T_lm:
//   T_lm = (albedo / pi) int V(w) max(n.w, 0) Y_lm(w) dw     (shadowed)
//        + (albedo / pi) int (1 - V(w)) max(n.w, 0) T_lm(hit(w)) dw  (each bounce)
// Y_lm the real SH of sh.json (sh/real_sh_basis.h). Rays are cosine-weighted
// directions of a spherical Fibonacci set (deterministic, the same at any
// thread count); their number comes from an error target on the unshadowed
// transfer, whose exact value is known (docs/design.md section 13).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "prt/mesh.h"

namespace fogmap {

struct TransferOptions {
    int bands = 6;            // 1..16: bands^2 coefficients per vertex
    int bounces = 0;          // interreflections (0: shadowed only)
    double albedo = 1.0;      // diffuse albedo of every surface, in [0, 1]
    double error = 1e-3;      // target: |T - T_exact| / |T_exact| of an unshadowed vertex
    int rays = 0;             // per vertex; 0: from `error`
};

struct Transfer {
    int bands = 0, bounces = 0, rays = 0;
    double albedo = 1.0;
    double unshadowed_error = 0.0;  // measured at `rays` for the error target
    std::vector<float> coefficients;  // vertex-major, bands^2 per vertex
    double seconds = 0.0;
    uint64_t rays_cast = 0;
};

// The exact unshadowed transfer of a vertex with normal n: the clamped cosine's
// SH (albedo / pi) A_l Y_lm(n), A_0 = pi, A_1 = 2 pi / 3, A_l by Funk-Hecke.
std::vector<double> unshadowed_transfer(const Vec3& n, int bands, double albedo);

// The ray count (a power of two) for an error target: the larger of the
// smallest count whose estimate of the unshadowed transfer is within `error`
// (worst over 24 normals; `achieved` gets that error) and the count the
// measured law of shadowed vertices asks (error ~ 1.17e-3 (N/16384)^-0.63).
int rays_for_error(int bands, double error, double* achieved = nullptr);

// Progress goes to core/progress.h. Throws fogmap::Error(InvalidArgument)
// for options out of range.
Transfer compute_transfer(const TriangleMesh& mesh, const TransferOptions& options);

// transfer.bin: the mesh and its transfer vectors (little-endian):
//   char magic[8] = "FOGPRT1\0"; uint32 vertices, triangles, bands, bounces, rays;
//   float32 albedo; float32 positions[3 V], normals[3 V]; uint32 indices[3 T];
//   float32 transfer[V bands^2] (vertex-major, l = 0.., m = -l..l).
void write_transfer(const std::string& path, const TriangleMesh& mesh, const Transfer& transfer);
void read_transfer(const std::string& path, TriangleMesh& mesh, Transfer& transfer);

}  // namespace fogmap
