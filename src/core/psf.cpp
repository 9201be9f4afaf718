#include "core/psf.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/airlight.h"
#include "core/angles.h"
#include "core/error.h"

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
