#include "core/kernel.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "core/psf.h"
#include "core/zonal.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kTableMinGamma = 1e-9;
constexpr int kTableNodes = 2048;

double check_tsv(double tsv, const char* kernel) {
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid(std::string(kernel) + ": tsv must be finite and >= 0");
    return tsv;
}
}  // namespace

ZonalKernel::ZonalKernel(std::string name, std::vector<std::pair<std::string, double>> params, Value value, Multipliers multipliers,
                         KernelFeatures features)
    : name_(std::move(name)), params_(std::move(params)), value_(std::move(value)), multipliers_(std::move(multipliers)), features_(features) {}

std::string ZonalKernel::spec() const {
    std::string s = name_;
    for (size_t i = 0; i < params_.size(); ++i) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.17g", params_[i].second);
        s += (i ? "," : ":") + params_[i].first + "=" + buf;
    }
    return s;
}

LogGammaTable::LogGammaTable(const std::function<double(double)>& kernel)
    : t0_(std::log(kTableMinGamma)), dt_((std::log(kPi) - std::log(kTableMinGamma)) / (kTableNodes - 1)) {
    g_times_k_.resize(kTableNodes);
    for (int i = 0; i < kTableNodes; ++i) {
        const double g = i == kTableNodes - 1 ? kPi : std::exp(t0_ + i * dt_);
        g_times_k_[i] = g * kernel(g);
    }
}

double LogGammaTable::operator()(double gamma) const {
    if (!(gamma > kTableMinGamma)) return g_times_k_[0] / std::max(gamma, 1e-300);
    const double t = (std::log(std::min(gamma, kPi)) - t0_) / dt_;
    // Four-point Lagrange on the nodes around t (clamped at the ends).
    const int i = std::clamp(static_cast<int>(t) - 1, 0, kTableNodes - 4);
    const double x = t - i;
    const double* f = &g_times_k_[i];
    const double v = -f[0] * (x - 1) * (x - 2) * (x - 3) / 6 + f[1] * x * (x - 2) * (x - 3) / 2 - f[2] * x * (x - 1) * (x - 3) / 2 +
                     f[3] * x * (x - 1) * (x - 2) / 6;
    return v / gamma;
}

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
    const double scale = tsv * std::exp(-tsv);  // eq. 22
    const ZonalKernel n = npsf_kernel();
    KernelFeatures f = n.features();
    f.core *= scale;
    return ZonalKernel("psf-factored", {{"tsv", tsv}}, [n, scale](double g) { return scale * n.value(g); },
                       [n, scale](int lmax) {
                           auto lambda = n.multipliers(lmax);
                           for (double& v : lambda) v *= scale;
                           return lambda;
                       },
                       f);
}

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

const std::vector<KernelInfo>& kernel_registry() {
    static const std::vector<KernelInfo> registry = {
        {"psf", "tsv", "exact airlight point-spread function for optical thickness tsv (eq. 20, Dvp = inf)"},
        {"psf-factored", "tsv", "the paper's factorisation tsv e^-tsv NPSF (eq. 22); exact only at tsv = 1"},
        {"npsf", "", "normalised point-spread function (eq. 21)"},
        {"cosine", "", "clamped cosine max(cos gamma, 0): irradiance E"},
        {"phong", "s", "normalised Phong lobe (s+1)/(2 pi) max(cos gamma, 0)^s"},
    };
    return registry;
}

ZonalKernel make_kernel(const std::string& spec) {
    const size_t colon = spec.find(':');
    const std::string name = spec.substr(0, colon);
    std::vector<std::pair<std::string, double>> params;
    if (colon != std::string::npos) {
        std::stringstream ss(spec.substr(colon + 1));
        std::string item;
        while (std::getline(ss, item, ',')) {
            const size_t eq = item.find('=');
            if (eq == std::string::npos) throw_invalid("kernel '" + spec + "': expected key=value, got '" + item + "'");
            const std::string key = item.substr(0, eq), text = item.substr(eq + 1);
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            if (text.empty() || *end != '\0') throw_invalid("kernel '" + spec + "': '" + text + "' is not a number");
            params.emplace_back(key, v);
        }
    }
    const KernelInfo* info = nullptr;
    for (const auto& k : kernel_registry())
        if (k.name == name) info = &k;
    if (!info) {
        std::string names;
        for (const auto& k : kernel_registry()) names += (names.empty() ? "" : ", ") + k.name;
        throw_invalid("unknown kernel '" + name + "' (known: " + names + ")");
    }
    double value = 0.0;
    bool have = false;
    for (const auto& [key, v] : params) {
        if (key != info->params) throw_invalid("kernel '" + name + "' has no parameter '" + key + "'");
        value = v;
        have = true;
    }
    if (!info->params.empty() && !have) throw_invalid("kernel '" + name + "' needs " + info->params + "=VALUE");
    if (name == "psf") return psf_kernel(value);
    if (name == "psf-factored") return psf_factored_kernel(value);
    if (name == "npsf") return npsf_kernel();
    if (name == "cosine") return cosine_kernel();
    return phong_kernel(value);
}

}  // namespace fogmap
