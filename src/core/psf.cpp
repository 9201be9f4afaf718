#include "core/psf.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "core/airlight.h"
#include "core/angles.h"
#include "core/error.h"
#include "core/quadrature.h"

namespace fogmap {
namespace {
void check(double gamma, double tsv) {
    if (!(gamma >= 0.0 && gamma <= std::numbers::pi)) throw_invalid("PSF: gamma must lie in [0, pi]");
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid("PSF: Tsv must be finite and >= 0");
}
}  // namespace

double psf_exact_times_sin(double gamma, double tsv) {
    check(gamma, tsv);
    if (tsv == 0.0) return 0.0;  // beta = 0: no scattering at all
    // D^2 La / I0 with beta D = T: T e^-T J / (2 pi sin g) (see airlight.cpp).
    return tsv * std::exp(-tsv) * airlight_integral_infinite(tsv, std::max(gamma, kMinGamma)) / (2.0 * std::numbers::pi);
}

double psf_depth_times_sin(double gamma, double tsv, double tvp) {
    check(gamma, tsv);
    if (!(tvp >= 0.0)) throw_invalid("PSF: Tvp must be >= 0 (or inf)");
    if (std::isinf(tvp)) return psf_exact_times_sin(gamma, tsv);
    if (tsv == 0.0 || tvp == 0.0) return 0.0;  // no medium, or no path through it
    const double g = std::max(gamma, kMinGamma);
    return tsv * std::exp(-tsv) * airlight_integral(tsv, g, airlight_half_angle(tsv, tvp, g)) / (2.0 * std::numbers::pi);
}

double psf_depth(double gamma, double tsv, double tvp) {
    return psf_depth_times_sin(gamma, tsv, tvp) / stable_sin(std::max(gamma, kMinGamma));
}

double npsf_times_sin(double gamma) { return psf_exact_times_sin(gamma, 1.0) * std::numbers::e; }

double psf_exact(double gamma, double tsv) {
    return psf_exact_times_sin(gamma, tsv) / stable_sin(std::max(gamma, kMinGamma));
}

double npsf(double gamma) { return psf_exact(gamma, 1.0) * std::numbers::e; }

double psf_factored(double gamma, double tsv) {
    check(gamma, tsv);
    return tsv * std::exp(-tsv) * npsf(gamma);
}

namespace {
void check_g(double g) {
    if (!(g > -1.0 && g < 1.0)) throw_invalid("HG phase: g must lie in (-1, 1)");
}
double hg_scale(double g) { return (1.0 - g) / (1.0 + g); }

// T c J' of docs/design.md section 19, so that PSF_hg = T e^-T T c J' / (2 pi (1 - g)):
//   J' = integral_0^inf sqrt(B^2 + c^2 r^2) / (r^2 + B^2)^1.5 e^-u du,
//   r = u + A, A = T (1 - cos gamma), B = T c sin gamma,
// u being the optical path the light loses beyond the direct one (source to
// viewer). Bounded and smooth: its poles lie at r = +-iB and +-iB/c, at
// least hypot(A, B) from u >= 0, so 15-point Gauss on panels that double
// from 0.05 hypot(A, B) converges to rounding (rho >= 5.8); past u = 44 the
// rest is below e^-44. A ray that ends at optical depth Tvp ends the
// integral at u_max = Tvp + d(Tvp) - T (u grows along the ray).
double hg_path_integral(double gamma, double tsv, double c, double tvp) {
    const double x = std::max(gamma, kMinGamma);
    const double sin_half = std::sin(0.5 * x), cos_half = std::sin(0.5 * supplement(x));  // cos(x/2) to full digits near pi
    const double a = 2.0 * tsv * sin_half * sin_half, b = 2.0 * tsv * c * sin_half * cos_half;
    const auto integrand = [a, b, c](double u) {
        const double r = u + a, q = r * r + b * b;
        return std::sqrt(b * b + c * c * r * r) / (q * std::sqrt(q)) * std::exp(-u);
    };
    double end = 44.0;
    if (std::isfinite(tvp)) {
        // u_max = Tvp [(d - e) + 2 T sin^2(gamma/2)] / (d + T), e = T cos gamma - Tvp,
        // d - e without cancellation: no digit lost as Tvp -> 0 or gamma -> 0.
        const double e = tsv * (1.0 - 2.0 * sin_half * sin_half) - tvp, h = 2.0 * tsv * sin_half * cos_half;
        const double d = std::hypot(e, h), d_minus_e = e > 0.0 ? h * h / (d + e) : d - e;
        end = std::min(end, tvp * (d_minus_e + a) / (d + tsv));
    }
    const GaussRule& rule = gauss_legendre_15();
    double sum = 0.0, lo = 0.0;
    for (double hi = std::min(0.05 * std::hypot(a, b), 4.0); lo < end; hi = hi < 4.0 ? std::min(2.0 * hi, 4.0) : hi + 4.0) {
        sum += integrate_fixed(integrand, lo, std::min(hi, end), rule);
        lo = hi;
    }
    return tsv * c * sum;
}
}  // namespace

double hg_phase(double g, double cos_theta) {
    return (1.0 - g * g) / (4.0 * std::numbers::pi * std::pow(1.0 + g * g - 2.0 * g * cos_theta, 1.5));
}

double psf_hg_depth_unattenuated(double gamma, double tsv, double tvp, double g) {
    check(gamma, tsv);
    check_g(g);
    if (!(tvp >= 0.0)) throw_invalid("PSF: Tvp must be >= 0 (or inf)");
    if (tsv == 0.0 || tvp == 0.0) return 0.0;  // no medium, or no path through it
    // docs/design.md section 19: eq. 5 with the HG phase, in the scattering
    // angle along the ray and then in the optical path lost, u.
    return tsv * hg_path_integral(gamma, tsv, hg_scale(g), tvp) / (2.0 * std::numbers::pi * (1.0 - g));
}

double psf_hg_depth(double gamma, double tsv, double tvp, double g) { return std::exp(-tsv) * psf_hg_depth_unattenuated(gamma, tsv, tvp, g); }

double psf_hg_depth_times_sin(double gamma, double tsv, double tvp, double g) {
    return psf_hg_depth(gamma, tsv, tvp, g) * stable_sin(std::max(gamma, kMinGamma));
}

double psf_hg(double gamma, double tsv, double g) { return psf_hg_depth(gamma, tsv, INFINITY, g); }

double psf_hg_times_sin(double gamma, double tsv, double g) { return psf_hg_depth_times_sin(gamma, tsv, INFINITY, g); }

double psf_hg_core_at_depth(double tsv, double tvp, double g) {
    if (tvp > tsv) return psf_hg_core(tsv, g);
    if (tvp < tsv) return 0.0;
    // A ray that ends at the source sees the scattering angles 0..pi/2 only:
    // T e^-T integral_0^(pi/2) p dtheta, by Gauss in theta on panels graded
    // towards the forward peak.
    const GaussRule& rule = gauss_legendre_20();
    const double scale = std::min(1.0, 2.0 * hg_scale(g));
    double sum = 0.0, lo = 0.0;
    for (double hi = 0.01 * scale; lo < std::numbers::pi / 2; hi = std::min(2.0 * hi, std::numbers::pi / 2)) {
        sum += integrate_fixed([g](double th) { return hg_phase(g, std::cos(th)); }, lo, hi, rule);
        lo = hi;
    }
    return tsv * std::exp(-tsv) * sum;
}

double psf_hg_core(double tsv, double g) {
    check_g(g);
    if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid("PSF: Tsv must be finite and >= 0");
    // integral_0^(pi/2) sqrt(sin^2 d + c^2 cos^2 d) dd: E(sqrt(1 - c^2)) for
    // c <= 1, c E(sqrt(1 - 1/c^2)) for c > 1 (backward scattering).
    const double c = hg_scale(g);
    const double e = c <= 1.0 ? std::comp_ellint_2(std::sqrt(1.0 - c * c)) : c * std::comp_ellint_2(std::sqrt(1.0 - 1.0 / (c * c)));
    return tsv * std::exp(-tsv) * e / (2.0 * std::numbers::pi * (1.0 - g));
}

double psf_hg_width(double g) {
    check_g(g);
    return g > 0.0 ? 2.0 * hg_scale(g) : 0.0;
}

double psf_hg_panel(double g) {
    return g > 0.0 ? std::min(std::numbers::pi / 16, 0.5 * psf_hg_width(g)) : std::numbers::pi / 16;
}

double parse_phase(const std::string& text) {
    if (text == "isotropic") return 0.0;
    const std::string prefix = "hg:g=";
    if (text.rfind(prefix, 0) == 0) {
        const std::string number = text.substr(prefix.size());
        char* end = nullptr;
        const double g = std::strtod(number.c_str(), &end);
        if (!number.empty() && *end == '\0' && g > -1.0 && g < 1.0) return g;
        throw_invalid("phase: g must be a number in (-1, 1), got '" + number + "'");
    }
    throw_invalid("phase: expected isotropic or hg:g=G, got '" + text + "'");
}

PsfModel parse_psf_model(const std::string& name) {
    if (name == "exact") return PsfModel::Exact;
    if (name == "factored" || name == "npsf") return PsfModel::Factored;
    throw_invalid("psf: unknown PSF model '" + name + "' (expected exact, or npsf for the factorisation)");
}

const char* to_string(PsfModel model) {
    switch (model) {
        case PsfModel::Exact: return "exact";
        case PsfModel::Factored: return "factored";
    }
    return "?";
}

}  // namespace fogmap
