// The reflection lobes of prefiltered lighting: the clamped cosine
// (irradiance) and the normalised Phong lobe.
#include <cmath>
#include <memory>
#include <numbers>

#include "core/error.h"
#include "core/kernels/list_decl.h"
#include "core/psf.h"
#include "core/zonal.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

ZonalKernel cosine_kernel() {
    KernelFeatures f;
    f.kink = kPi / 2;
    f.support = kPi / 2;
    f.clamped_cosine = 1.0;
    return ZonalKernel("cosine", {}, [](double g) { return std::max(std::cos(g), 0.0); }, [](int lmax) { return zonal_clamped_cosine(lmax); }, f);
}

ZonalKernel phong_kernel(double s) {
    if (!(s >= 0.0) || !std::isfinite(s)) throw_invalid("phong: s must be finite and >= 0");
    KernelFeatures f;
    if (s < 3.0) f.kink = kPi / 2;                // cos^s is only C^(s-1) at the horizon
    if (s >= 2.0) f.width = 1.0 / std::sqrt(s);   // cos^s ~ exp(-s gamma^2 / 2)
    // cos^s < 1e-12: beyond it the lobe is dropped.
    f.support = s > 0.0 ? std::min(kPi / 2, std::acos(std::exp(std::log(1e-12) / s))) : kPi / 2;
    const double norm = (s + 1.0) / (2.0 * kPi);
    if (s == 1.0) f.clamped_cosine = norm;
    return ZonalKernel("phong", {{"s", s}},
                       [s, norm](double g) {
                           const double c = std::cos(g);
                           return c > 0.0 ? norm * std::pow(c, s) : 0.0;
                       },
                       [s](int lmax) { return zonal_phong(s, lmax); }, f);
}

KernelInfo kernel_info_cosine() {
    return {"cosine", {}, "clamped cosine max(cos gamma, 0): irradiance E", [](const std::vector<double>&) { return cosine_kernel(); }};
}

KernelInfo kernel_info_phong() {
    return {"phong", {{"s", "Phong exponent, >= 0"}}, "normalised Phong lobe (s+1)/(2 pi) max(cos gamma, 0)^s",
            [](const std::vector<double>& v) { return phong_kernel(v[0]); }};
}

}  // namespace fogmap
