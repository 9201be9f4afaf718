// The split sum's second factor (Karis 2013), the "DFG" or environment-BRDF
// table: for the GGX microfacet BRDF with the height-correlated Smith
// visibility (Heitz 2014) and Schlick's Fresnel F = F0 + (1 - F0) Fc,
// Fc = (1 - v.h)^5, the hemisphere integral of f_r (n.l) is F0 A + B:
//     A = integral (1 - Fc) G_vis,  B = integral Fc G_vis,
// each an expectation over h ~ D(h) (n.h) with G_vis = 4 V (n.l) (v.h) / (n.h),
// V = 0.5 / (n.l sqrt(n.v^2 (1 - a^2) + a^2) + n.v sqrt(n.l^2 (1 - a^2) + a^2)),
// a = alpha = roughness^2 (docs/design.md section 17).
//
// Computed by quadrature, not sampling: h in (xi, phi) with
// cos^2 theta_h = (1 - xi) / (1 + (a^2 - 1) xi) (D's inverse CDF, which
// makes the measure D (n.h) dh uniform in xi), phi over the arc where
// n.l > 0 (found in closed form), Gauss-Legendre in both, with panel edges
// in xi where that arc starts to close and where it closes.
#pragma once
#include <string>
#include <vector>

namespace fogmap {

struct DfgValue {
    double scale, bias;  // A and B
};
DfgValue dfg_integral(double n_dot_v, double roughness);

// size x size texels, x = n.v, y = perceptual roughness, both at texel
// centres (i + 1/2) / size, row 0 at roughness 1/(2 size). RG per texel:
//   split:        (A, B)            specular = F0 A + B
//   multiscatter: (B, A + B)        Filament's: specular = mix(dfg.x, dfg.y, F0),
//                                   energy compensation 1 + F0 (1 / dfg.y - 1)
enum class DfgLayout { Split, Multiscatter };
// dfg_integral at every texel centre, row-major.
std::vector<DfgValue> dfg_values(int size);

// dfg_values as a file (the default size ships in data/, made once: the
// table depends on no input): a 16-byte tag "fogmap dfg v1", the size as a
// 32-bit integer and 4 bytes of zero, then (A, B) per texel as little-endian
// doubles, row-major. dfg_values_bytes makes it; read_dfg_values returns
// false (and leaves `values` alone) for a file missing, of another size or
// damaged.
std::vector<unsigned char> dfg_values_bytes(const std::vector<DfgValue>& values, int size);
bool read_dfg_values(const std::string& path, int size, std::vector<DfgValue>& values);
std::vector<float> dfg_table(const std::vector<DfgValue>& values, DfgLayout layout);

}  // namespace fogmap
