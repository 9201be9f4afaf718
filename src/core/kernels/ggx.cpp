// The GGX lobe of the split-sum prefilter (docs/design.md section 17).
// Engines prefilter their environment for GGX with the view and the normal
// both along the reflected direction r (n = v = r), so the weight of light
// from l depends only on the angle gamma between l and r:
//     K(gamma) = N D(gamma / 2) max(cos gamma, 0),
// the half vector lying gamma / 2 from n, and max(cos gamma, 0) the n.l of
// the estimator engines sample (Karis 2013: sum L(l) n.l / sum n.l with h
// drawn from D(h) n.h). D is the GGX (Trowbridge-Reitz) distribution with
// alpha = perceptual roughness^2,
//     D(theta) = alpha^2 / (pi (alpha^2 cos^2 theta + sin^2 theta)^2),
// and N makes integral K d omega = 1.
#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <vector>

#include "core/error.h"
#include "core/kernels/list_decl.h"
#include "core/zonal.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
// Below this roughness (alpha = 1e-4) a lobe is far narrower than any map's pixel.
constexpr double kMinRoughness = 0.01;

// D(gamma / 2) for the half-angle form: alpha^2 c^2 + s^2 has no cancellation.
double ggx_distribution_of_gamma(double gamma, double alpha) {
    const double c = std::cos(0.5 * gamma), s = std::sin(0.5 * gamma);
    const double d = alpha * alpha * c * c + s * s;
    return alpha * alpha / (kPi * d * d);
}
}  // namespace

double ggx_lobe_normalisation(double alpha) {
    // 1 / (2 pi integral_0^(pi/2) D(gamma / 2) cos gamma sin gamma d gamma),
    // by the same panels that make the multipliers (its closed form, used
    // by the tests, cancels as alpha -> 1).
    const std::vector<double> lambda =
        zonal_multipliers([alpha](double g) { return ggx_distribution_of_gamma(g, alpha) * std::cos(g) * std::sin(g); }, 0, kPi / 2);
    return 1.0 / lambda[0];
}

ZonalKernel ggx_kernel(double roughness) {
    if (!(roughness >= kMinRoughness && roughness <= 1.0)) throw_invalid("ggx: roughness must lie in [0.01, 1] (alpha = roughness^2)");
    const double alpha = roughness * roughness;
    const double norm = ggx_lobe_normalisation(alpha);
    KernelFeatures f;
    f.kink = kPi / 2;   // n.l reaches 0 with a slope
    f.support = kPi / 2;
    f.width = alpha;    // D(gamma/2) halves at gamma = 1.29 alpha
    f.heavy_tail = true;  // ~ alpha^2 / gamma^4 beyond the peak, out to the horizon
    if (roughness == 1.0) f.clamped_cosine = norm / kPi;  // D = 1 / pi: the clamped cosine over pi
    auto value = [alpha, norm](double g) { return g < kPi / 2 ? norm * ggx_distribution_of_gamma(g, alpha) * std::cos(g) : 0.0; };
    // The multipliers to the highest band asked for so far, kept: a run asks
    // for the same spectrum several times (the band it needs, the split's ladder).
    struct Cache {
        std::mutex mutex;
        std::vector<double> lambda;
    };
    auto cache = std::make_shared<Cache>();
    return ZonalKernel("ggx", {{"roughness", roughness}}, value,
                       [value, cache](int lmax) {
                           std::lock_guard<std::mutex> lock(cache->mutex);
                           if (static_cast<int>(cache->lambda.size()) <= lmax)
                               cache->lambda = zonal_multipliers([value](double g) { return value(g) * std::sin(g); }, lmax, kPi / 2);
                           return std::vector<double>(cache->lambda.begin(), cache->lambda.begin() + lmax + 1);
                       },
                       f);
}

KernelInfo kernel_info_ggx() {
    return {"ggx", {{"roughness", "perceptual roughness r in [0.01, 1]; alpha = r^2"}},
            "GGX split-sum prefilter lobe N D_ggx(gamma/2) max(cos gamma, 0) (n = v = r), integral 1",
            [](const std::vector<double>& v) { return ggx_kernel(v[0]); }};
}

}  // namespace fogmap
