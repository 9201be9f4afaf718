#include "core/hg_glow.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"
#include "core/psf.h"

namespace fogmap {

HgGlowTable::HgGlowTable(double g, int nx, int ny) : g_(g), nx_(nx), ny_(ny), samples_(static_cast<size_t>(nx) * ny) {
    if (!(g > -1.0 && g < 1.0)) throw_invalid("HG glow table: g must lie in (-1, 1)");
    if (nx < 2 || ny < 2) throw_invalid("HG glow table: needs at least 2 x 2 nodes");
    // The cores' ratio, the limit at gamma = 0 for every Tsv.
    const double core_ratio = psf_hg_core(1.0, g) / (std::exp(-1.0) / 4.0);
    parallel_for(nx, [&](int i) {
        // ln(1 + Tsv / kTsvScale) uniform up to kMaxTsv (the node at 0 is the thin limit, Tsv = 1e-6).
        const double x = static_cast<double>(i) / (nx - 1);
        const double tsv = i == 0 ? 1e-6 : kTsvScale * std::expm1(x * std::log1p(kMaxTsv / kTsvScale));
        for (int j = 0; j < ny; ++j) {
            const double y = static_cast<double>(j) / (ny - 1), gamma = std::numbers::pi * y * y;
            // Both kernels without their common e^-Tsv (no underflow at Tsv = 300),
            // the isotropic one by the same integral at g = 0 (psf_exact to 1e-13).
            const double r = j == 0 ? core_ratio : psf_hg_depth_unattenuated(gamma, tsv, INFINITY, g) / psf_hg_depth_unattenuated(gamma, tsv, INFINITY, 0.0);
            samples_[static_cast<size_t>(i) * ny + j] = static_cast<float>(r);
        }
    });
}

double HgGlowTable::ratio(double tsv, double gamma) const {
    const double x = std::clamp(std::log1p(std::max(tsv, 0.0) / kTsvScale) / std::log1p(kMaxTsv / kTsvScale), 0.0, 1.0) * (nx_ - 1);
    const double y = std::sqrt(std::clamp(gamma / std::numbers::pi, 0.0, 1.0)) * (ny_ - 1);
    const int i = std::min(static_cast<int>(x), nx_ - 2), j = std::min(static_cast<int>(y), ny_ - 2);
    const double fx = x - i, fy = y - j;
    auto at = [&](int a, int b) { return static_cast<double>(samples_[static_cast<size_t>(a) * ny_ + b]); };
    return (1 - fx) * ((1 - fy) * at(i, j) + fy * at(i, j + 1)) + fx * ((1 - fy) * at(i + 1, j) + fy * at(i + 1, j + 1));
}

}  // namespace fogmap
