// The von Mises-Fisher lobe, a normalised Gaussian on the sphere:
//     K(gamma) = kappa / (4 pi sinh kappa) e^(kappa cos gamma),
// integral K d omega = 1. It stands in for glossy lobes (a GGX lobe of
// roughness alpha is close to kappa ~ 2 / alpha^2) and is the simplest
// kernel whose multipliers are known in closed form for every width:
//     Lambda_l = I_(l+1/2)(kappa) / I_(1/2)(kappa)
// (modified Bessel functions; Funk-Hecke of e^(kappa cos) is a Bessel
// expansion), Lambda_0 = 1, Lambda_l ~ e^(-l(l+1) / (2 kappa)) for kappa >> l.
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/kernels/list_decl.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kMaxKappa = 1e7;

// r_l = I_(l+1/2) / I_(l-1/2) for l = 1..lmax by the backward recurrence
// 1/r_l = (2l+1)/kappa + r_(l+1), started where r is small (N >= 2 kappa)
// from its large-order form kappa / (N + 1/2 + sqrt((N + 1/2)^2 + kappa^2)):
// each step back damps an error in r_(l+1) by r_l^2, so the start is
// forgotten long before l = lmax.
std::vector<double> vmf_multipliers(double kappa, int lmax) {
    std::vector<double> lambda(lmax + 1, 0.0);
    lambda[0] = 1.0;
    if (kappa == 0.0) return lambda;  // uniform: only the mean survives
    const long start = lmax + 64 + static_cast<long>(std::ceil(2.0 * kappa));
    const double n = start + 0.5;
    double r = kappa / (n + std::sqrt(n * n + kappa * kappa));
    std::vector<double> ratio(lmax + 1, 0.0);
    for (long l = start; l >= 1; --l) {
        r = 1.0 / ((2.0 * l + 1.0) / kappa + r);
        if (l <= lmax) ratio[l] = r;
    }
    for (int l = 1; l <= lmax; ++l) lambda[l] = lambda[l - 1] * ratio[l];
    return lambda;
}
}  // namespace

ZonalKernel vmf_kernel(double kappa) {
    if (!(kappa >= 0.0 && kappa <= kMaxKappa)) throw_invalid("vmf: kappa must lie in [0, 1e7]");
    // kappa / (4 pi sinh kappa) e^(kappa cos) = kappa / (2 pi (1 - e^-2kappa)) e^(kappa (cos - 1)),
    // which neither overflows nor loses the kappa -> 0 limit 1 / (4 pi).
    const double norm = kappa > 0.0 ? kappa / (-2.0 * kPi * std::expm1(-2.0 * kappa)) : 1.0 / (4.0 * kPi);
    KernelFeatures f;
    if (kappa >= 4.0) f.width = 1.0 / std::sqrt(kappa);  // e^(-kappa gamma^2 / 2) near the axis
    // e^(kappa (cos - 1)) < 1e-12 beyond 1 - cos = 27.6 / kappa.
    const double drop = std::log(1e12) / std::max(kappa, 1e-300);
    f.support = drop >= 2.0 ? kPi : std::acos(1.0 - drop);
    return ZonalKernel("vmf", {{"kappa", kappa}},
                       [kappa, norm](double g) {
                           // 1 - cos g = 2 sin^2(g/2): no cancellation for a narrow lobe.
                           const double s = std::sin(0.5 * g);
                           return norm * std::exp(-2.0 * kappa * s * s);
                       },
                       [kappa](int lmax) { return vmf_multipliers(kappa, lmax); }, f);
}

KernelInfo kernel_info_vmf() {
    return {"vmf", {{"kappa", "concentration, 0 (uniform) to 1e7; lobe width ~ 1/sqrt(kappa)"}},
            "von Mises-Fisher lobe kappa/(4 pi sinh kappa) e^(kappa cos gamma), integral 1",
            [](const std::vector<double>& v) { return vmf_kernel(v[0]); }};
}

}  // namespace fogmap
