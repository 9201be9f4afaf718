// The airlight kernels: the exact PSF of Dvp = inf (eq. 20) and its
// Henyey-Greenstein form (docs/design.md section 19), the paper's
// normalised NPSF (eq. 21) and its factorisation Tsv e^-Tsv NPSF (eq. 22).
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

double check_tsv(double tsv, const char* kernel) {
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid(std::string(kernel) + ": tsv must be finite and >= 0");
    return tsv;
}
}  // namespace

ZonalKernel psf_kernel(double tsv) {
    check_tsv(tsv, "psf");
    KernelFeatures f;
    f.core = tsv * std::exp(-tsv) / 4.0;  // PSF -> Tsv e^-Tsv / (4 gamma), docs/design.md section 3
    f.support = kPi;
    if (tsv == 0.0)  // beta = 0: no scattering at all (docs/design.md section 3)
        return ZonalKernel("psf", {{"tsv", 0.0}}, [](double) { return 0.0; }, [](int lmax) { return std::vector<double>(lmax + 1, 0.0); }, {});
    auto table = std::make_shared<LogGammaTable>([tsv](double g) { return psf_exact(g, tsv); });
    return ZonalKernel("psf", {{"tsv", tsv}}, [table](double g) { return (*table)(g); },
                       [tsv](int lmax) { return zonal_psf_exact(tsv, lmax); }, f);
}

ZonalKernel psf_hg_kernel(double tsv, double g, double albedo) {
    check_tsv(tsv, "psf");
    if (!(g > -1.0 && g < 1.0)) throw_invalid("psf: g must lie in (-1, 1)");
    if (!(albedo >= 0.0 && albedo <= 1.0)) throw_invalid("psf: albedo must lie in [0, 1]");
    std::vector<std::pair<std::string, double>> params{{"tsv", tsv}};
    if (g != 0.0) params.emplace_back("g", g);
    if (albedo != 1.0) params.emplace_back("albedo", albedo);
    if (g == 0.0) {
        if (albedo == 1.0) return psf_kernel(tsv);  // the same kernel, to the bit
        return scaled_kernel(psf_kernel(tsv), albedo, "psf", std::move(params));  // scattering = albedo x extinction
    }
    KernelFeatures f;
    f.core = albedo * psf_hg_core(tsv, g);
    f.width = psf_hg_width(g);  // the forward lobe, 2 (1-g)/(1+g)
    f.power_law = true;         // the phase falls like gamma^-3 beyond it
    f.support = kPi;
    if (tsv == 0.0 || albedo == 0.0)
        return ZonalKernel("psf", std::move(params), [](double) { return 0.0; }, [](int lmax) { return std::vector<double>(lmax + 1, 0.0); }, {});
    auto table = std::make_shared<LogGammaTable>([tsv, g](double x) { return psf_hg(x, tsv, g); }, 2);
    const double max_panel = psf_hg_panel(g);
    return ZonalKernel("psf", std::move(params), [table, albedo](double x) { return albedo * (*table)(x); },
                       [tsv, g, albedo, max_panel](int lmax) {
                           std::vector<double> lambda = zonal_multipliers([&](double x) { return psf_hg_times_sin(x, tsv, g); }, lmax, kPi, max_panel);
                           for (double& v : lambda) v *= albedo;
                           return lambda;
                       },
                       f);
}

ZonalKernel npsf_kernel() {
    KernelFeatures f;
    f.core = 0.25;  // NPSF = PSF(Tsv = 1) e: core e^-1 / 4 * e
    f.support = kPi;
    auto table = std::make_shared<LogGammaTable>([](double g) { return npsf(g); });
    return ZonalKernel("npsf", {}, [table](double g) { return (*table)(g); }, [](int lmax) { return zonal_npsf(lmax); }, f);
}

ZonalKernel psf_factored_kernel(double tsv) {
    check_tsv(tsv, "psf-factored");
    return scaled_kernel(npsf_kernel(), tsv * std::exp(-tsv), "psf-factored", {{"tsv", tsv}});  // eq. 22
}

KernelInfo kernel_info_psf() {
    return {"psf",
            {{"tsv", "optical thickness viewer-environment, >= 0"},
             {"g", "Henyey-Greenstein asymmetry in (-1, 1); 0: isotropic (the paper's)", 0.0},
             {"albedo", "single-scattering albedo in [0, 1]", 1.0}},
            "exact airlight point-spread function (eq. 20, Dvp = inf), single scattering with the HG phase",
            [](const std::vector<double>& v) { return psf_hg_kernel(v[0], v[1], v[2]); }};
}

KernelInfo kernel_info_psf_factored() {
    return {"psf-factored", {{"tsv", "optical thickness viewer-environment, >= 0"}}, "the paper's factorisation tsv e^-tsv NPSF (eq. 22); exact only at tsv = 1",
            [](const std::vector<double>& v) { return psf_factored_kernel(v[0]); }};
}

KernelInfo kernel_info_npsf() {
    return {"npsf", {}, "normalised point-spread function (eq. 21)", [](const std::vector<double>&) { return npsf_kernel(); }};
}

}  // namespace fogmap
