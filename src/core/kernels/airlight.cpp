// The airlight kernels: the exact PSF of Dvp = inf (eq. 20), the paper's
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
    return {"psf", {{"tsv", "optical thickness viewer-environment, >= 0"}}, "exact airlight point-spread function (eq. 20, Dvp = inf)",
            [](const std::vector<double>& v) { return psf_kernel(v[0]); }};
}

KernelInfo kernel_info_psf_factored() {
    return {"psf-factored", {{"tsv", "optical thickness viewer-environment, >= 0"}}, "the paper's factorisation tsv e^-tsv NPSF (eq. 22); exact only at tsv = 1",
            [](const std::vector<double>& v) { return psf_factored_kernel(v[0]); }};
}

KernelInfo kernel_info_npsf() {
    return {"npsf", {}, "normalised point-spread function (eq. 21)", [](const std::vector<double>&) { return npsf_kernel(); }};
}

}  // namespace fogmap
