#include <charconv>
#include "core/kernel.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "core/kernels/list_decl.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kTableMinGamma = 1e-9;
constexpr int kTableNodes = 2048;
// Beyond gamma = 1 the log-gamma nodes are 0.01-0.03 rad apart and the cubic reached
// 1e-7 near gamma = pi; a uniform table there keeps every value within 1e-9.
constexpr int kFarNodes = 512;
constexpr double kFarStart = 1.0;

// Four-point Lagrange through f[0..3] at nodes 0..3, at x.
double lagrange4(const double* f, double x) {
    return -f[0] * (x - 1) * (x - 2) * (x - 3) / 6 + f[1] * x * (x - 2) * (x - 3) / 2 - f[2] * x * (x - 1) * (x - 3) / 2 + f[3] * x * (x - 1) * (x - 2) / 6;
}

}  // namespace

ZonalKernel::ZonalKernel(std::string name, std::vector<std::pair<std::string, double>> params, Value value, Multipliers multipliers,
                         KernelFeatures features)
    : name_(std::move(name)), params_(std::move(params)), value_(std::move(value)), multipliers_(std::move(multipliers)), features_(features) {}

ZonalKernel scaled_kernel(const ZonalKernel& kernel, double factor, std::string name, std::vector<std::pair<std::string, double>> params) {
    KernelFeatures f = kernel.features();
    f.core *= factor;
    f.clamped_cosine *= factor;
    return ZonalKernel(std::move(name), std::move(params), [kernel, factor](double g) { return factor * kernel.value(g); },
                       [kernel, factor](int lmax) {
                           std::vector<double> lambda = kernel.multipliers(lmax);
                           for (double& v : lambda) v *= factor;
                           return lambda;
                       },
                       f);
}

std::string ZonalKernel::spec() const {
    std::string s = name_;
    for (size_t i = 0; i < params_.size(); ++i) {
        // The shortest text that reads back as the same double: 0.85, not 0.84999999999999998.
        char buf[64];
        const auto end = std::to_chars(buf, buf + sizeof buf, params_[i].second).ptr;
        s += (i ? "," : ":") + params_[i].first + "=" + std::string(buf, end);
    }
    return s;
}

LogGammaTable::LogGammaTable(const std::function<double(double)>& kernel, int density)
    : t0_(std::log(kTableMinGamma)),
      dt_((std::log(kPi) - std::log(kTableMinGamma)) / (kTableNodes * density - 1)),
      far_step_((kPi - kFarStart) / (kFarNodes * density - 1)) {
    if (density < 1) throw_invalid("LogGammaTable: density must be >= 1");
    const int nodes = kTableNodes * density, far_nodes = kFarNodes * density;
    g_times_k_.resize(nodes);
    for (int i = 0; i < nodes; ++i) {
        const double g = i == nodes - 1 ? kPi : std::exp(t0_ + i * dt_);
        g_times_k_[i] = g * kernel(g);
    }
    far_.resize(far_nodes);
    for (int i = 0; i < far_nodes; ++i) {
        const double g = i == far_nodes - 1 ? kPi : kFarStart + i * far_step_;
        far_[i] = g * kernel(g);
    }
}

double LogGammaTable::operator()(double gamma) const {
    if (!(gamma > kTableMinGamma)) return g_times_k_[0] / std::max(gamma, 1e-300);
    // Four-point Lagrange on the nodes around gamma (clamped at the ends).
    if (gamma >= kFarStart) {
        const double t = (std::min(gamma, kPi) - kFarStart) / far_step_;
        const int i = std::clamp(static_cast<int>(t) - 1, 0, static_cast<int>(far_.size()) - 4);
        return lagrange4(&far_[i], t - i) / gamma;
    }
    const double t = (std::log(gamma) - t0_) / dt_;
    const int i = std::clamp(static_cast<int>(t) - 1, 0, static_cast<int>(g_times_k_.size()) - 4);
    return lagrange4(&g_times_k_[i], t - i) / gamma;
}

const std::vector<KernelInfo>& kernel_registry() {
    static const std::vector<KernelInfo> registry = {
#define FOGMAP_KERNEL(id) kernel_info_##id(),
#include "core/kernels/list.h"
#undef FOGMAP_KERNEL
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
    std::vector<double> values(info->params.size());
    std::vector<bool> given(info->params.size(), false);
    for (const auto& [key, v] : params) {
        size_t i = 0;
        while (i < info->params.size() && info->params[i].name != key) ++i;
        if (i == info->params.size()) throw_invalid("kernel '" + name + "' has no parameter '" + key + "'");
        values[i] = v;
        given[i] = true;
    }
    for (size_t i = 0; i < info->params.size(); ++i) {
        if (given[i]) continue;
        if (!info->params[i].default_value) throw_invalid("kernel '" + name + "' needs " + info->params[i].name + "=VALUE");
        values[i] = *info->params[i].default_value;
    }
    return info->make(values);
}

}  // namespace fogmap
