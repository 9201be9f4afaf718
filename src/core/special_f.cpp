#include "core/special_f.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"
#include "core/quadrature.h"
#include "core/table2d.h"

namespace fogmap {

double special_f(double u, double v) {
    constexpr double half_pi = std::numbers::pi / 2;
    if (!(u >= 0.0) || !std::isfinite(u)) throw_invalid("F(u, v): u must be finite and >= 0");
    if (!(v >= 0.0 && v <= half_pi)) throw_invalid("F(u, v): v must lie in [0, pi/2]");
    if (u == 0.0) return v;  // no attenuation: F is linear in v
    // exp(-u tan x) is smooth and in [0, 1]; for large u it is concentrated
    // near x = 0 (width 1/u), which the bisection resolves. At x = pi/2
    // tan x overflows to a huge number and the integrand is exactly 0.
    return integrate_adaptive([u](double x) { return std::exp(-u * std::tan(x)); }, 0.0, v, 1e-15);
}

Interpolation parse_interpolation(const std::string& name) {
    if (name == "nearest") return Interpolation::Nearest;
    if (name == "bilinear") return Interpolation::Bilinear;
    throw_invalid("unknown interpolation '" + name + "' (expected nearest or bilinear)");
}

const char* to_string(Interpolation interpolation) {
    return interpolation == Interpolation::Nearest ? "nearest" : "bilinear";
}

FTable::FTable(int nu, int nv, double umax, Interpolation interpolation)
    : nu_(nu), nv_(nv), umax_(umax), interpolation_(interpolation) {
    if (nu < 2 || nv < 2 || nu > 8192 || nv > 8192) throw_invalid("F table size must be between 2 and 8192 per axis");
    if (!(umax > 0.0) || !std::isfinite(umax)) throw_invalid("F table umax must be finite and > 0");
    samples_.resize(static_cast<size_t>(nu) * nv);
    parallel_for(nu, [&](int i) {
        for (int j = 0; j < nv; ++j)
            samples_[static_cast<size_t>(i) * nv + j] =
                static_cast<float>(special_f(umax * i / (nu - 1), (std::numbers::pi / 2) * j / (nv - 1)));
    });
}

double FTable::operator()(double u, double v) const {
    const double x = u / umax_, y = v / (std::numbers::pi / 2);
    if (interpolation_ == Interpolation::Bilinear) return bilinear_lookup(samples_, nu_, nv_, x, y);
    const long i = std::lround(std::clamp(x, 0.0, 1.0) * (nu_ - 1)), j = std::lround(std::clamp(y, 0.0, 1.0) * (nv_ - 1));
    return samples_[static_cast<size_t>(i) * nv_ + j];
}

}  // namespace fogmap
