// Derivation of the stable form (from eq. 9 and appendix A of the paper).
//
// Eq. 9 writes La = A0 integral_{gamma/2}^{v} exp(-A1 tan x) dx with
// A0 = beta I0 e^{-Tsv cos g} / (2 pi Dsv sin g), A1 = Tsv sin g. Since
// e^{-Tsv cos g} exp(-A1 tan x) = e^{-Tsv} exp(-A1 (tan x - tan(g/2)))
// (because A1 tan(g/2) = Tsv (1 - cos g)), and with y = pi/2 - x, u = c - y,
// c = (pi - g)/2:  A1 (tan x - tan(g/2)) = A1 sin u / (sin c sin(c - u))
// = 2 Tsv sin(g/2) sin u / sin(c - u). So
//     La = beta I0 e^{-Tsv} / (2 pi Dsv sin g) * J,
//     J  = integral_0^{umax} exp(-2 Tsv sin(g/2) sin u / sin(c - u)) du,
// where umax = c - (pi/2 - v) is half the angle at the source between the
// viewer and the surface point (c itself for Tvp = inf). The e^{-Tsv cos g}
// growth that amplifies the paper's cancellation is gone, and u is measured
// from where the integrand is largest, so small intervals keep full precision.
#include "core/airlight.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/angles.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/quadrature.h"
#include "core/table2d.h"

namespace fogmap {
namespace {

constexpr double kPi = std::numbers::pi;

}  // namespace

void validate(const AirlightQuery& q) {
    if (!(q.gamma >= 0.0 && q.gamma <= kPi)) throw_invalid("gamma must lie in [0, pi], got " + std::to_string(q.gamma));
    if (!(q.dsv > 0.0) || !std::isfinite(q.dsv)) throw_invalid("Dsv must be finite and > 0");
    if (!(q.dvp >= 0.0)) throw_invalid("Dvp must be >= 0 (or inf)");
    if (!(q.beta >= 0.0) || !std::isfinite(q.beta)) throw_invalid("beta must be finite and >= 0");
    if (!(q.i0 >= 0.0) || !std::isfinite(q.i0)) throw_invalid("I0 must be finite and >= 0");
}

namespace {

// Integral of f over [a, b] split at the given increasing breakpoints.
template <class F>
double integrate_pieces(const F& f, std::vector<double> breaks) {
    double total = 0.0;
    for (size_t i = 0; i + 1 < breaks.size(); ++i)
        if (breaks[i + 1] > breaks[i]) total += integrate_adaptive(f, breaks[i], breaks[i + 1], 1e-14);
    return total;
}

}  // namespace

namespace {

// J for k below 1e-12, where bisection would chase features of width k
// (Tsv -> 0: kernel --tsv 1e-150 never ended). With w = c - u the integrand
// is exp(-k g(w)), g(w) = sin c cot w - cos c, and J = umax - D with
//     D = integral_{w0}^{c} (1 - exp(-k g(w))) dw,   w0 = c - umax.
// - w0 = 0 (Tvp = inf): g ~ a/w near 0 (a = k sin c) gives
//   D = k [sin c (1 - gamma_E - ln k) - c cos c] + O(k^2 ln^2 k)
//   (integral_0^c (1 - e^(-a/w)) dw = a (1 - gamma_E + ln(c/a)) + O(a^2/c),
//   plus k times the regular part sin c (cot w - 1/w) - cos c);
// - k g(w0) <= 1e-6: 1 - e^-x = x + O(x^2), so
//   D = k [sin c ln(sin c / sin w0) - umax cos c] to a relative 1e-18;
// - else w0 < 1e-6: J = J(inf) - integral_0^{w0} e^(-a/w) dw, and that
//   integral is w0 e^(-a/w0) - a E1(a/w0).
// Checked against the quadrature at k = 1e-7..1e-11 (tests/test_airlight.cpp).
double airlight_integral_small_k(double k, double c, double umax) {
    constexpr double kEulerGamma = 0.57721566490153286;
    const double sin_c = std::sin(c), cos_c = std::cos(c);
    const double j_infinite = c - k * (sin_c * (1.0 - kEulerGamma - std::log(k)) - c * cos_c);
    if (umax >= c) return j_infinite;
    const double w0 = c - umax, a = k * sin_c;
    if (a / w0 <= 1e-6) return umax - k * (sin_c * std::log(sin_c / std::sin(w0)) - umax * cos_c);
    const double x = a / w0;
    const double tail = w0 * std::exp(-x) + a * std::expint(-x);  // E1(x) = -Ei(-x)
    return std::max(0.0, j_infinite - tail);
}

}  // namespace

namespace {
double airlight_integral_pieces(double k, double c, double umax, bool fixed);
}  // namespace

double airlight_integral(double tsv, double gamma, double umax) {
    const double c = 0.5 * supplement(gamma);
    umax = std::min(umax, c);
    if (!(umax > 0.0)) return 0.0;
    const double k = 2.0 * tsv * std::cos(c);  // 2 T sin(gamma/2)
    if (k == 0.0) return umax;
    if (k < 1e-12) return airlight_integral_small_k(k, c, umax);
    // Very large k: the integrand is exp(-k u / sin c) (1 + O(u)) and J = sin(c) / k
    // to a relative O(1/k) (Laplace), below 1e-12 here; quadrature would chase a
    // feature of width 1/k (and never end for k ~ 1e150).
    if (k > 1e12) return std::sin(c) / k * -std::expm1(-k * umax / std::sin(c));
    return airlight_integral_pieces(k, c, umax, false);
}

namespace {
// J's quadrature for 1e-12 <= k <= 1e12 (airlight_integral): adaptive to
// 1e-14 on each piece, or (`fixed`) 20-point Gauss on pieces graded by
// factors of 4 from both of the integrand's features.
double airlight_integral_pieces(double k, double c, double umax, bool fixed) {
    // The integrand has two features that need breakpoints, or bisection
    // spends thousands of steps finding them:
    // - for large k it falls off within scale = sin(c)/k of u = 0; since
    //   exp(-k sin u / sin(c - u)) <= exp(-(2/pi) u / scale), past 60 scale
    //   it is below e^-38 and is dropped;
    // - for small k it drops to 0 within r0 = k sin(c) of u = c, as
    //   exp(-r0 / (c - u)); below r0/64 it is under e^-64 and is dropped.
    // The half near u = c is integrated in r = c - u, so that points close
    // to c keep full precision (c - u would round to a staircase).
    const double sin_c = std::sin(c), scale = sin_c / k, r0 = k * sin_c;
    const double half = 0.5 * c;
    const double u_end = std::min({umax, half, 60.0 * scale});
    auto pieces = [fixed](const auto& f, const std::vector<double>& breaks) {
        if (!fixed) return integrate_pieces(f, breaks);
        double total = 0.0;
        for (size_t i = 0; i + 1 < breaks.size(); ++i)
            if (breaks[i + 1] > breaks[i]) total += integrate_fixed(f, breaks[i], breaks[i + 1], gauss_legendre_20());
        return total;
    };
    std::vector<double> u_breaks{0.0};
    for (double b = 0.25 * scale; b < u_end; b *= 4.0) u_breaks.push_back(b);
    u_breaks.push_back(u_end);
    double total = pieces([k, c](double u) { return std::exp(-k * std::sin(u) / std::sin(c - u)); }, u_breaks);
    if (umax > half && 60.0 * scale > half) {
        const double r_begin = std::max(c - umax, r0 / 64.0);
        std::vector<double> r_breaks{r_begin};
        // The fixed rule's pieces grow by 4 from r_begin as well: the drop e^(-r0 / r) lies between.
        for (double r = fixed ? 4.0 * r_begin : 16.0 * r0; r < half; r *= 4.0)
            if (r > r_begin) r_breaks.push_back(r);
        r_breaks.push_back(half);
        total += pieces([k, c](double r) { return std::exp(-k * std::sin(c - r) / std::sin(r)); }, r_breaks);
    }
    return total;
}
}  // namespace

namespace {
// G(w) = e^w E1(w) for Re w >= 0, w != 0, to ~1e-15 relative; NaN where
// the continued fraction has not converged.
std::complex<double> scaled_exponential_integral(std::complex<double> w) {
    constexpr double kEulerGamma = 0.57721566490153286;
    if (std::abs(w) < 3.0) {
        // E1(w) = -gamma_E - ln w - sum_{n>=1} (-w)^n / (n n!) (A&S 5.1.11);
        // at |w| < 3 the terms' sizes stay within 5e2 of the sum's.
        std::complex<double> power = 1.0, sum = 0.0;
        for (int n = 1; n < 80; ++n) {
            power *= -w / static_cast<double>(n);
            const std::complex<double> term = power / static_cast<double>(n);
            sum += term;
            if (std::norm(term) <= 1e-34 * std::norm(sum)) break;
        }
        return std::exp(w) * (-kEulerGamma - std::log(w) - sum);
    }
    // G(w) = 1 / (w + 1 - 1 / (w + 3 - 4 / (w + 5 - ...))) (A&S 5.1.22, even
    // part), by the modified Lentz method; |w| >= 3 in the right half plane
    // converges in under 70 steps. Real arithmetic: std::complex's division
    // guards against overflows that cannot happen here and costs 3x.
    auto inverse = [](double re, double im, double& out_re, double& out_im) {
        const double n = re * re + im * im;
        out_re = re / n, out_im = -im / n;
    };
    double b_re = w.real() + 1.0, b_im = w.imag();
    double c_re = 1e300, c_im = 0.0, d_re, d_im;
    inverse(b_re, b_im, d_re, d_im);
    double h_re = d_re, h_im = d_im;
    for (int i = 1; i < 500; ++i) {
        const double a = -static_cast<double>(i) * i;
        b_re += 2.0;
        inverse(a * d_re + b_re, a * d_im + b_im, d_re, d_im);  // d = 1 / (b + a d)
        double ic_re, ic_im;
        inverse(c_re, c_im, ic_re, ic_im);
        c_re = b_re + a * ic_re, c_im = b_im + a * ic_im;        // c = b + a / c
        const double step_re = c_re * d_re - c_im * d_im, step_im = c_re * d_im + c_im * d_re;
        const double next_re = h_re * step_re - h_im * step_im;
        h_im = h_re * step_im + h_im * step_re, h_re = next_re;
        if (std::abs(step_re - 1.0) + std::abs(step_im) < 1e-16) return {h_re, h_im};
    }
    return {std::numeric_limits<double>::quiet_NaN(), 0.0};
}
}  // namespace

// With t = sin u / sin(c - u) (u = atan(t sin c / (1 + t cos c)), du/dt =
// sin c / (t^2 + 2 t cos c + 1)), J = integral_0^tmax e^(-k t) sin c /
// |t + z|^2 dt with z = e^(ic); and sin c / |t + z|^2 = -Im 1 / (t + z), so
// J = -Im e^(kz) [E1(kz) - E1(k (z + tmax))], written with G to stay finite.
double airlight_integral_closed(double tsv, double gamma, double umax) {
    const double c = 0.5 * supplement(gamma);
    umax = std::min(umax, c);
    if (!(umax > 0.0)) return 0.0;
    const double k = 2.0 * tsv * std::cos(c);
    if (!(k >= 1e-12 && k <= 1e12) || c < 1e-6) return airlight_integral(tsv, gamma, umax);
    const std::complex<double> z = std::polar(1.0, c);
    const std::complex<double> whole = scaled_exponential_integral(k * z);
    double j = -whole.imag(), scale = std::abs(whole);
    if (umax < c) {
        const double tmax = std::sin(umax) / std::sin(c - umax);
        const double weight = std::exp(-k * tmax);
        if (weight > 0.0) {
            const std::complex<double> tail = scaled_exponential_integral(k * (z + tmax));
            j += weight * tail.imag();
            scale += weight * std::abs(tail);
        }
    }
    // Each G is good to ~1e-14 of its size: the difference keeps 1e-10 of j
    // only where j is at least 1e-4 of what it is taken from. Else (short
    // segments) the quadrature's pieces by a fixed rule: within 1e-10 as
    // well (tests/test_airlight.cpp), at a tenth of its adaptive cost.
    if (!(std::isfinite(j) && j > 1e-4 * scale)) return airlight_integral_pieces(k, c, umax, true);
    return j;
}

double airlight_integral_infinite(double tsv, double gamma) {
    return airlight_integral(tsv, gamma, std::numeric_limits<double>::infinity());
}

double airlight_half_angle(double tsv, double tvp, double gamma) {
    // Source at Dsv (cos g, sin g) from the viewer, the surface point at
    // Dvp on the ray: the angle at the source between them, in units of 1/beta.
    const double minus_cos = gamma <= kPi / 2 ? -std::cos(gamma) : std::cos(supplement(gamma));
    return 0.5 * std::atan2(tvp * stable_sin(gamma), tsv + tvp * minus_cos);
}

SurfacePointGeometry surface_point_geometry(double gamma, double dsv, double dvp) {
    // Viewer at the origin, ray along +x, source at Dsv (cos g, sin g).
    const double sx = dsv * std::cos(gamma) - dvp, sy = dsv * stable_sin(gamma);
    return {std::hypot(sx, sy), std::atan2(sy, sx)};
}

double airlight_reference(const AirlightQuery& q) {
    validate(q);
    if (q.beta == 0.0 || q.i0 == 0.0 || q.dvp == 0.0) return 0.0;  // no medium, no light, no path
    const double gamma = std::max(q.gamma, kMinGamma);
    const double tsv = q.beta * q.dsv;
    const double sin_g = stable_sin(gamma);
    const double umax = std::isfinite(q.dvp) ? airlight_half_angle(tsv, q.beta * q.dvp, gamma) : std::numeric_limits<double>::infinity();
    const double j = airlight_integral(tsv, gamma, umax);
    return q.beta * q.i0 * std::exp(-tsv) * j / (2.0 * kPi * q.dsv * sin_g);
}

double airlight_paper(const AirlightQuery& q, const FEvaluator& f) {
    validate(q);
    if (q.beta == 0.0 || q.i0 == 0.0 || q.dvp == 0.0) return 0.0;
    const double gamma = std::max(q.gamma, kMinGamma);
    const double tsv = q.beta * q.dsv, tvp = q.beta * q.dvp;
    const double a0 = q.beta * q.i0 * std::exp(-tsv * std::cos(gamma)) / (2.0 * kPi * q.dsv * std::sin(gamma));  // eq. 7
    const double a1 = tsv * std::sin(gamma);                                                                        // eq. 8
    const double v = std::isfinite(tvp) ? kPi / 4 + 0.5 * std::atan((tvp - tsv * std::cos(gamma)) / a1) : kPi / 2;
    return a0 * (f(a1, std::clamp(v, 0.0, kPi / 2)) - f(a1, gamma / 2));  // eq. 11 / 12
}

// ---- fast table ----

double AirlightTable::rho(double tsv, double gamma) {
    const double delta = supplement(gamma);
    // tan(gamma/2) delta = cot(delta/2) delta -> 2 as delta -> 0.
    const double half = 0.5 * delta;
    const double cot_times_delta = half < 1e-8 ? 2.0 : 2.0 * half * std::cos(half) / std::sin(half);
    return tsv * cot_times_delta;
}

AirlightTable::AirlightTable(int nx, int ny) : nx_(nx), ny_(ny) {
    if (nx < 2 || ny < 2 || nx > 4096 || ny > 4096) throw_invalid("airlight table size must be between 2 and 4096 per axis");
    samples_.resize(static_cast<size_t>(nx) * ny);
    parallel_for(nx, [&](int i) {
        const double x = static_cast<double>(i) / (nx - 1);
        for (int j = 0; j < ny; ++j) {
            double r = 1.0;  // x = 1 is rho = inf, where R -> 1 exactly
            if (i < nx - 1) {
                // gamma = 0 is the small-angle limit, reached at T = inf with
                // rho fixed; a tiny positive angle samples it.
                const double gamma = std::max(kPi * j / (ny - 1), 1e-7);
                const double rho_value = x * x / (1.0 - x * x);  // x = sqrt(rho / (1 + rho))
                const double delta = supplement(gamma);
                const double tsv = rho_value / (rho(1.0, gamma));
                const double j_exact = airlight_integral_infinite(tsv, gamma);
                const double j_approx = delta / (2.0 * (1.0 + rho_value));
                r = j_exact / j_approx;
            }
            samples_[static_cast<size_t>(i) * ny + j] = static_cast<float>(r);
        }
    });
}

double AirlightTable::ratio(double x, double y) const { return bilinear_lookup(samples_, nx_, ny_, x, y); }

double AirlightTable::infinite(double tsv, double gamma, double dsv, double beta, double i0) const {
    gamma = std::clamp(gamma, kMinGamma, kPi);
    const double delta = supplement(gamma);
    const double r = rho(tsv, gamma);
    const double x = std::sqrt(r / (1.0 + r));
    return beta * i0 * std::exp(-tsv) * ratio(x, gamma / kPi) * delta / (4.0 * kPi * dsv * stable_sin(gamma) * (1.0 + r));
}

double airlight_short_segment(const AirlightQuery& q, int panels) {
    // Viewer at the origin, ray along +x, source at Dsv (cos g, sin g); the
    // point at x sees the source at distance d(x), and eq. 5 integrates
    // beta I0 e^{-beta (x + d(x))} / (4 pi d(x)^2) dx over [0, Dvp].
    const double sx = q.dsv * std::cos(q.gamma), sy = q.dsv * stable_sin(q.gamma);
    const double h = q.dvp / panels;
    double sum = 0.0;
    for (int p = 0; p < panels; ++p)
        for (int i = 0; i < 8; ++i) {
            const double x = h * (p + 0.5 * (1.0 + kGauss8Nodes[i]));
            const double d2 = (sx - x) * (sx - x) + sy * sy, d = std::sqrt(d2);
            sum += kGauss8Weights[i] * std::exp(-q.beta * (x + d)) / d2;
        }
    return q.beta * q.i0 * 0.5 * h * sum / (4.0 * kPi);
}

int short_segment_panels(const AirlightQuery& q) {
    if (!std::isfinite(q.dvp)) return 0;
    const double sx = q.dsv * std::cos(q.gamma), sy = q.dsv * stable_sin(q.gamma);
    const double x = std::clamp(sx, 0.0, q.dvp);
    if (q.dvp > kShortSegment * std::hypot(sx - x, sy)) return 0;
    // The exponent beta (x + d(x)) never decreases along the ray; panels of
    // at most half an e-folding each keep the rule exact to ~1e-12.
    const double rise = q.beta * (q.dvp + std::hypot(sx - q.dvp, sy) - q.dsv);
    if (!(rise <= 64.0)) return 0;  // steeper: the integrand has decayed, and the difference does not cancel
    return std::max(1, static_cast<int>(std::ceil(2.0 * rise)));
}

double AirlightTable::operator()(const AirlightQuery& q) const {
    if (q.beta == 0.0 || q.i0 == 0.0 || q.dvp == 0.0) return 0.0;
    const double tsv = q.beta * q.dsv;
    // A segment short against its closest distance to the source: the
    // difference below would cancel (its error is relative to La(inf), not
    // to La(Tvp)), while the integrand is smooth there.
    if (const int panels = short_segment_panels(q)) return airlight_short_segment(q, panels);
    const double viewer = infinite(tsv, q.gamma, q.dsv, q.beta, q.i0);
    if (!std::isfinite(q.dvp)) return viewer;
    const SurfacePointGeometry p = surface_point_geometry(std::max(q.gamma, kMinGamma), q.dsv, q.dvp);
    if (!(p.dsp > 0.0)) return viewer;  // surface at the source itself
    const double beyond = std::exp(-q.beta * q.dvp) * infinite(q.beta * p.dsp, p.gamma_p, p.dsp, q.beta, q.i0);
    return std::max(0.0, viewer - beyond);
}

}  // namespace fogmap
