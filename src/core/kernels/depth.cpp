// The airlight in front of a surface: the PSF of a viewing ray that ends at
// optical depth Tvp (eq. 5 at finite Dvp), for environment light at optical
// distance Tsv (docs/design.md section 11). An object at depth Tvp is seen as
//     L = e^-Tvp L_surface + (L_env conv K_depth)(view direction).
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "core/error.h"
#include "core/kernels/list_decl.h"
#include "core/psf.h"
#include "core/zonal.h"

namespace fogmap {

ZonalKernel depth_kernel(double tsv, double tvp, double hg_g) {
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid("depth: tsv must be finite and >= 0");
    if (!(tvp >= 0.0)) throw_invalid("depth: tvp must be >= 0 (inf: the PSF)");
    if (!(hg_g > -1.0 && hg_g < 1.0)) throw_invalid("depth: g must lie in (-1, 1)");
    std::vector<std::pair<std::string, double>> params{{"tsv", tsv}, {"tvp", tvp}};
    if (hg_g != 0.0) params.emplace_back("g", hg_g);
    if (std::isinf(tvp)) {  // the whole ray: the PSF itself, under this kernel's name
        const ZonalKernel psf = psf_hg_kernel(tsv, hg_g);
        return ZonalKernel("depth", std::move(params), [psf](double g) { return psf.value(g); },
                           [psf](int lmax) { return psf.multipliers(lmax); }, psf.features());
    }
    if (tsv == 0.0 || tvp == 0.0)  // no medium, or no path through it
        return ZonalKernel("depth", std::move(params), [](double) { return 0.0; },
                           [](int lmax) { return std::vector<double>(lmax + 1, 0.0); }, {});
    if (hg_g != 0.0) {
        // The Henyey-Greenstein phase (docs/design.md section 19): the same
        // integral over the optical path lost, ended at the surface.
        KernelFeatures f;
        f.support = std::numbers::pi;
        f.core = psf_hg_core_at_depth(tsv, tvp, hg_g);
        // The forward lobe (width w_g in the scattering angle) seen from a
        // segment that stops short of the source by a fraction 1 - d: the
        // angles of its points reach gamma / (1 - d), so the peak is about
        // (1 - d) w_g wide (g = 0.95, d = 0.95: K halves by gamma = 0.003).
        f.width = std::min(1.0, std::abs(tsv - tvp) / tsv) * (hg_g > 0.0 ? std::min(1.0, psf_hg_width(hg_g)) : 1.0);
        f.power_law = true;
        auto table = std::make_shared<LogGammaTable>([tsv, tvp, hg_g](double g) { return psf_hg_depth(g, tsv, tvp, hg_g); }, 2);
        const bool bounded = tvp < tsv;
        const double max_panel = psf_hg_panel(hg_g);
        return ZonalKernel("depth", std::move(params), [table, bounded](double g) { return (*table)(bounded ? std::max(g, 1e-9) : g); },
                           [tsv, tvp, hg_g, max_panel](int lmax) {
                               return zonal_multipliers([&](double g) { return psf_hg_depth_times_sin(g, tsv, tvp, hg_g); }, lmax, std::numbers::pi, max_panel);
                           },
                           f);
    }
    KernelFeatures f;
    f.support = std::numbers::pi;
    // Past the source (Tvp > Tsv) the ray has the PSF's 1/gamma core; a ray
    // that ends at the source has half of it; one that stops short is
    // bounded, with a peak of width ~ (Tsv - Tvp) / Tsv around the source.
    const double core = tsv * std::exp(-tsv) / 4.0;
    f.core = tvp > tsv ? core : tvp == tsv ? 0.5 * core : 0.0;
    f.width = std::min(1.0, std::abs(tsv - tvp) / tsv);
    f.power_law = true;  // beyond its width, the 1/gamma of the segment's nearest point to the source
    auto table = std::make_shared<LogGammaTable>([tsv, tvp](double g) { return psf_depth(g, tsv, tvp); });
    const bool bounded = tvp < tsv;
    return ZonalKernel("depth", std::move(params),
                       // The table holds gamma K; below its first node a bounded K is flat.
                       [table, bounded](double g) { return (*table)(bounded ? std::max(g, 1e-9) : g); },
                       [tsv, tvp](int lmax) { return zonal_multipliers([tsv, tvp](double g) { return psf_depth_times_sin(g, tsv, tvp); }, lmax); }, f);
}

KernelInfo kernel_info_depth() {
    return {"depth",
            {{"tsv", "optical thickness viewer-environment, >= 0"},
             {"tvp", "optical depth viewer-surface, >= 0 (inf: the psf)"},
             {"g", "Henyey-Greenstein asymmetry in (-1, 1); 0: isotropic", 0.0}},
            "airlight in front of a surface at optical depth tvp (eq. 5 at finite Dvp); tends to tvp e^-tsv p(gamma) as tvp -> 0",
            [](const std::vector<double>& v) { return depth_kernel(v[0], v[1], v[2]); }};
}

}  // namespace fogmap
