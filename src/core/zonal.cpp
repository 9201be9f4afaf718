#include "core/zonal.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/psf.h"
#include "core/quadrature.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

void check_lmax(int lmax) {
    if (lmax < 0 || lmax > 65535) throw_invalid("lmax must lie in [0, 65535]");
}
}  // namespace

std::vector<double> zonal_multipliers(const std::function<double(double)>& kernel_times_sin, int lmax, double upper, double max_panel) {
    check_lmax(lmax);
    if (!(upper > 0.0 && upper <= kPi)) throw_invalid("zonal_multipliers: upper limit must lie in (0, pi]");
    // Panel edges: uniform panels of one wavelength of P_lmax (at most pi/16),
    // the first of them split geometrically towards 0.
    // A 20-point rule integrates two wavelengths of cos((l + 1/2) g) to
    // ~1e-16 (degree-39 polynomial), so panels span two wavelengths of P_lmax.
    if (!(max_panel > 0.0)) throw_invalid("zonal_multipliers: panel width must be > 0");
    const double width = std::min({max_panel, 4.0 * kPi / (lmax + 1.0), upper});
    std::vector<double> edges;
    edges.push_back(0.0);
    for (int k = 48; k >= 1; --k) edges.push_back(width * std::ldexp(1.0, -k));
    const int uniform = static_cast<int>(std::ceil(upper / width));
    for (int p = 1; p <= uniform; ++p) edges.push_back(std::min(upper, upper * p / uniform));

    // Fixed chunks of panels, each summed on its own and reduced in order:
    // the same bits at any thread count.
    const GaussRule& rule = gauss_legendre_20();
    const int panels = static_cast<int>(edges.size()) - 1, per_chunk = 16;
    const int chunks = (panels + per_chunk - 1) / per_chunk;
    std::vector<std::vector<double>> partial(chunks);
    // Above a few thousand bands this takes seconds to minutes: say how far it is.
    const bool report = lmax >= 4096 && work_progress_wanted();
    std::atomic<int> done{0};
    parallel_for(chunks, [&](int c) {
        std::vector<double>& acc = partial[c];
        acc.assign(lmax + 1, 0.0);
        for (int e = c * per_chunk; e < std::min(panels, (c + 1) * per_chunk); ++e) {
            const double a = edges[e], b = edges[e + 1], half = 0.5 * (b - a), mid = 0.5 * (a + b);
            for (size_t i = 0; i < rule.nodes.size(); ++i) {
                const double gamma = mid + half * rule.nodes[i];
                const double f = rule.weights[i] * half * kernel_times_sin(gamma);
                if (f == 0.0) continue;
                add_legendre(std::cos(gamma), f, lmax, acc.data());
            }
        }
        if (report) {
            const int n = done.fetch_add(1) + 1;
            if (n % std::max(1, chunks / 100) == 0 || n == chunks) report_work_progress("multipliers", static_cast<double>(n) / chunks);
        }
    });
    std::vector<double> sum(lmax + 1, 0.0);
    for (const auto& acc : partial)
        for (int l = 0; l <= lmax; ++l) sum[l] += acc[l];
    for (double& s : sum) s *= 2.0 * kPi;
    return sum;
}

std::vector<double> zonal_psf_exact(double tsv, int lmax) {
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid("Tsv must be finite and >= 0");
    if (tsv == 0.0) return std::vector<double>(lmax + 1, 0.0);
    return zonal_multipliers([tsv](double g) { return psf_exact_times_sin(g, tsv); }, lmax);
}

std::vector<double> zonal_npsf(int lmax) { return zonal_multipliers([](double g) { return npsf_times_sin(g); }, lmax); }

std::vector<double> zonal_psf_factored(double tsv, int lmax) {
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid("Tsv must be finite and >= 0");
    std::vector<double> lambda = zonal_npsf(lmax);
    for (double& v : lambda) v *= tsv * std::exp(-tsv);  // eq. 22
    return lambda;
}

std::vector<double> zonal_cosine_power(double exponent, int lmax) {
    check_lmax(lmax);
    if (!(exponent >= 0.0) || !std::isfinite(exponent)) throw_invalid("Phong exponent must be finite and >= 0");
    // I_l = integral_0^1 x^s P_l(x) dx: I_0 = 1/(s+1), I_1 = 1/(s+2),
    // I_l = (s - l + 2)/(s + l + 1) I_{l-2} (from the Legendre recurrence
    // and integration by parts).
    std::vector<double> integral(lmax + 1);
    const double s = exponent;
    for (int l = 0; l <= lmax; ++l)
        integral[l] = l == 0 ? 1.0 / (s + 1.0) : l == 1 ? 1.0 / (s + 2.0) : (s - l + 2.0) / (s + l + 1.0) * integral[l - 2];
    for (double& v : integral) v *= 2.0 * kPi;
    return integral;
}

std::vector<double> zonal_clamped_cosine(int lmax) { return zonal_cosine_power(1.0, lmax); }

std::vector<double> zonal_phong(double exponent, int lmax) {
    std::vector<double> lambda = zonal_cosine_power(exponent, lmax);
    for (double& v : lambda) v *= (exponent + 1.0) / (2.0 * kPi);
    return lambda;
}

Window parse_window(const std::string& name) {
    if (name == "none") return Window::None;
    if (name == "hann") return Window::Hann;
    if (name == "lanczos") return Window::Lanczos;
    throw_invalid("unknown window '" + name + "' (expected none, hann or lanczos)");
}

const char* to_string(Window window) {
    switch (window) {
        case Window::None: return "none";
        case Window::Hann: return "hann";
        case Window::Lanczos: return "lanczos";
    }
    return "?";
}

std::vector<double> window_weights(Window window, int lmax) {
    check_lmax(lmax);
    std::vector<double> w(lmax + 1, 1.0);
    for (int l = 0; l <= lmax; ++l) {
        const double t = l / (lmax + 1.0);
        if (window == Window::Hann) w[l] = std::pow(std::cos(0.5 * kPi * t), 2);
        if (window == Window::Lanczos) w[l] = l == 0 ? 1.0 : std::sin(kPi * t) / (kPi * t);
    }
    return w;
}

double zonal_reconstruct(const std::vector<double>& lambda, const std::vector<double>& weights, double gamma) {
    const double x = std::cos(gamma);
    double p0 = 1.0, p1 = x, sum = 0.0;
    for (size_t l = 0; l < lambda.size(); ++l) {
        double p = l == 0 ? 1.0 : l == 1 ? x : 0.0;
        if (l >= 2) {
            p = ((2.0 * l - 1.0) * x * p1 - (l - 1.0) * p0) / l;
            p0 = p1;
            p1 = p;
        }
        const double w = l < weights.size() ? weights[l] : 1.0;
        sum += (2.0 * l + 1.0) / (4.0 * kPi) * lambda[l] * w * p;
    }
    return sum;
}

}  // namespace fogmap
