// The glow of a point light in a forward-scattering medium, for real-time
// use (fogview's point-light mode): the Henyey-Greenstein airlight of
// Tvp = inf over the isotropic one, both at the same (Tsv, gamma),
//     R_g(Tsv, gamma) = psf_hg(gamma, Tsv, g) / psf_exact(gamma, Tsv),
// tabulated for one g on x = ln(1 + Tsv / s) / ln(1 + kMaxTsv / s), s =
// kTsvScale (nodes from thin to thick fog; Tsv beyond kMaxTsv read there),
// and y = sqrt(gamma / pi) (the forward lobe, 2 (1-g)/(1+g) wide, spans many
// nodes of y), read bilinearly. Both have the 1/gamma core, so R is
// bounded: at gamma = 0 it is the cores' ratio 2 E(c) / (pi (1 - g)). The HG airlight of a segment
// follows from the same identity as the isotropic one (docs/design.md
// section 9): La(Tvp) = La_inf(V) - e^-Tvp La_inf(P).
#pragma once
#include <vector>

namespace fogmap {

class HgGlowTable {
public:
    static constexpr double kMaxTsv = 300.0, kTsvScale = 0.05;
    explicit HgGlowTable(double g, int nx = 128, int ny = 256);
    double g() const { return g_; }
    double ratio(double tsv, double gamma) const;  // bilinear
    int nx() const { return nx_; }
    int ny() const { return ny_; }
    const std::vector<float>& samples() const { return samples_; }  // row-major over x, y fastest

private:
    double g_;
    int nx_, ny_;
    std::vector<float> samples_;
};

}  // namespace fogmap
