// The higher scattering orders (2, 3, ...) in a ball of fog out to the
// environment (core/multiple_scattering.h, docs/design.md section 20): a
// smooth, positive kernel: a non-negative mixture of HG lobes fitted to the
// walked multipliers.
// Added to psf:tsv=T,g=G,albedo=A it is the airlight of all orders.
#include <cmath>
#include <memory>
#include <numbers>

#include "core/error.h"
#include "core/kernels/list_decl.h"
#include "core/multiple_scattering.h"

namespace fogmap {

ZonalKernel higher_orders_kernel(const HigherOrderMultipliers& orders, double tsv, double g, double albedo) {
    std::vector<std::pair<std::string, double>> params{{"tsv", tsv}};
    if (g != 0.0) params.emplace_back("g", g);
    if (albedo != 1.0) params.emplace_back("albedo", albedo);
    auto walked = std::make_shared<const HigherOrderMultipliers>(orders);
    KernelFeatures f;
    f.support = std::numbers::pi;
    // The narrowest lobe's width, ~ 1 - rho, declared where it is below a
    // pixel of a 64-row map (0.05 rad): wider lobes are smooth over every
    // cell a pixel-space rule integrates (and the isotropic airlight keeps its fast stencil).
    for (double rho : orders.lobe_rho)
        if (rho > 0.0 && 1.0 - rho < 0.05) f.width = f.width > 0.0 ? std::min(f.width, 1.0 - rho) : 1.0 - rho;
    return ZonalKernel("higher-orders", std::move(params), [walked](double gamma) { return walked->value(gamma); },
                       [walked](int lmax) { return walked->multipliers(lmax); }, f);
}

ZonalKernel higher_orders_kernel(double tsv, double g, double albedo) {
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid("higher-orders: tsv must be finite and >= 0");
    if (!(g > -1.0 && g < 1.0)) throw_invalid("higher-orders: g must lie in (-1, 1)");
    if (!(albedo >= 0.0 && albedo <= 1.0)) throw_invalid("higher-orders: albedo must lie in [0, 1]");
    const double single = psf_hg_kernel(tsv, g, albedo).multipliers(0)[0];
    return higher_orders_kernel(higher_order_multipliers(higher_order_options(tsv, g, albedo, 1e-3), single), tsv, g, albedo);
}

KernelInfo kernel_info_higher_orders() {
    return {"higher-orders",
            {{"tsv", "optical thickness viewer-environment, >= 0"},
             {"g", "Henyey-Greenstein asymmetry in (-1, 1)", 0.0},
             {"albedo", "single-scattering albedo in [0, 1]", 1.0}},
            "light scattered twice or more in a ball of fog out to the environment; psf + higher-orders = all orders (multipliers by a deterministic walk, "
            "standard error <= 1e-3 of all orders' Lambda_0)",
            [](const std::vector<double>& v) { return higher_orders_kernel(v[0], v[1], v[2]); }};
}

}  // namespace fogmap
