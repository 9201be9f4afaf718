// Independent references the tests compute themselves: brute-force
// quadrature in the paper's original variables, never the library's forms.
#pragma once
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "core/quadrature.h"

namespace fogmap::test {

constexpr double kPi = std::numbers::pi;

// Integral over [a, b] with 20-point Gauss-Legendre on each panel between
// sorted breakpoints.
inline double integrate_panels(const std::function<double(double)>& f, std::vector<double> breaks) {
    std::sort(breaks.begin(), breaks.end());
    double sum = 0.0;
    for (size_t i = 0; i + 1 < breaks.size(); ++i)
        if (breaks[i + 1] > breaks[i]) sum += integrate_fixed(f, breaks[i], breaks[i + 1], gauss_legendre_20());
    return sum;
}

// Breakpoints for eq. 5 integrated in x itself: they grade geometrically
// around the closest approach x* = Dsv cos g (the 1/d^2 peak has width
// h = Dsv sin g, and there a phase function turns from forward to back),
// and panels are at most 1/(2 beta) wide so the exponentials stay resolved;
// past beta x = 60 the rest is < e^-60.
inline std::vector<double> eq5_breaks(double gamma, double dsv, double dvp, double beta) {
    const double h = dsv * std::sin(gamma), xs = dsv * std::cos(gamma);
    const double end = std::min(dvp, std::max(xs, 0.0) + 60.0 / beta + 60.0 * dsv);
    std::vector<double> breaks{0.0, end};
    for (double s = h / 64.0; s < 4.0 * end + 1.0; s *= 1.5) {
        if (xs + s > 0.0 && xs + s < end) breaks.push_back(xs + s);
        if (xs - s > 0.0 && xs - s < end) breaks.push_back(xs - s);
    }
    for (double x = 0.5 / beta; x < end; x += 0.5 / beta) breaks.push_back(x);
    for (double x = dsv / 64.0; x < end; x *= 1.5) breaks.push_back(x);
    if (xs > 0.0 && xs < end) breaks.push_back(xs);
    return breaks;
}

// Eq. 5 as printed: La = beta I0 / (4 pi) int_0^Dvp e^{-beta d} / d^2 e^{-beta x} dx,
// d^2 = Dsv^2 + x^2 - 2 x Dsv cos(gamma), integrated in x itself.
inline double airlight_eq5(double gamma, double dsv, double dvp, double beta, double i0 = 1.0) {
    const double h = dsv * std::sin(gamma), xs = dsv * std::cos(gamma);
    auto f = [&](double x) {
        const double d2 = (x - xs) * (x - xs) + h * h;  // = Dsv^2 + x^2 - 2 x Dsv cos g
        return std::exp(-beta * (std::sqrt(d2) + x)) / d2;
    };
    return beta * i0 / (4.0 * kPi) * integrate_panels(f, eq5_breaks(gamma, dsv, dvp, beta));
}

// Eq. 5 with a phase function p(cos theta) in place of 1 / (4 pi):
// theta is the angle between the light's path from the source to the
// point x and on from there to the viewer, cos theta = (x* - x) / d.
inline double airlight_eq5_phase(double gamma, double dsv, double dvp, double beta, const std::function<double(double)>& phase) {
    const double h = dsv * std::sin(gamma), xs = dsv * std::cos(gamma);
    auto f = [&](double x) {
        const double d2 = (x - xs) * (x - xs) + h * h, d = std::sqrt(d2);
        return phase((xs - x) / d) * std::exp(-beta * (d + x)) / d2;
    };
    return beta * integrate_panels(f, eq5_breaks(gamma, dsv, dvp, beta));
}

// The Henyey-Greenstein phase function, normalised over the sphere.
inline double henyey_greenstein(double g, double cos_theta) {
    return (1.0 - g * g) / (4.0 * kPi * std::pow(1.0 + g * g - 2.0 * g * cos_theta, 1.5));
}

// Eq. 15 by brute force: the integral over the sphere of La(gamma') times
// the lobe max(cos a, 0)^n around an axis at theta from the source, in polar
// coordinates (gamma', psi) about the source (the 1/gamma' core cancels
// against sin gamma'): `panels` Gauss panels in gamma', an m-point midpoint
// rule in psi.
inline double lobe_airlight_brute(const std::function<double(double)>& la, double theta, double n, int panels = 48, int m = 1440) {
    const auto& rule = gauss_legendre_20();
    double sum = 0.0;
    for (int p = 0; p < panels; ++p) {
        const double a = kPi * p / panels, b = kPi * (p + 1) / panels;
        for (size_t i = 0; i < rule.nodes.size(); ++i) {
            const double g = 0.5 * (a + b) + 0.5 * (b - a) * rule.nodes[i];
            double lobe = 0.0;
            for (int k = 0; k < m; ++k) {
                const double c = std::cos(g) * std::cos(theta) + std::sin(g) * std::sin(theta) * std::cos(2 * kPi * (k + 0.5) / m);
                if (c > 0) lobe += std::pow(c, n);
            }
            sum += 0.5 * (b - a) * rule.weights[i] * la(g) * std::sin(g) * lobe * 2 * kPi / m;
        }
    }
    return sum;
}

// Lambda_l of a zonal kernel by brute force in t = sqrt(gamma / pi): the
// substitution gamma = pi t^2 clusters nodes at gamma = 0 (the 1/gamma core
// and its gamma log gamma term), with many uniform panels in t.
// `kink` (an angle where the kernel is not smooth) adds a breakpoint.
inline double zonal_brute(const std::function<double(double)>& kernel, int l, int panels = 4000, double kink = -1.0) {
    std::vector<double> breaks;
    for (int i = 0; i <= panels; ++i) breaks.push_back(static_cast<double>(i) / panels);
    if (kink > 0.0) breaks.push_back(std::sqrt(kink / kPi));
    auto f = [&](double t) {
        const double g = kPi * t * t;
        return kernel(g) * std::legendre(l, std::cos(g)) * std::sin(g) * 2.0 * kPi * t;
    };
    return 2.0 * kPi * integrate_panels(f, breaks);
}

// Single scattering in a ball of fog |x| <= T from a pencil along +z out of
// its centre (the tracer's and the walk's Geometry::Ball): the light that
// reaches each point t of the view ray unscattered from the sphere,
//     integral_0^T e^-t 2 pi integral_-1^1 p(mu) e^-s(t, mu) dmu dt,
//     s = -t mu + sqrt(T^2 - t^2 (1 - mu^2)),
// p the HG phase at the scattering angle (cos = mu), by 2-D Gauss (panels
// in mu graded to the forward peak at mu = 1).
inline double ball_single_scattering(double tsv, double g) {
    const GaussRule& rule = gauss_legendre_20();
    double single = 0.0;
    for (int panel = 0; panel < 16; ++panel)
        single += integrate_fixed(
            [&](double t) {
                double mean = 0.0;
                for (int q = 0; q < 64; ++q)
                    mean += integrate_fixed(
                        [&](double mu) {
                            const double s = -t * mu + std::sqrt(std::max(0.0, tsv * tsv - t * t * (1.0 - mu * mu)));
                            return 2 * kPi * henyey_greenstein(g, mu) * std::exp(-s);
                        },
                        1.0 - 2.0 * std::pow((q + 1) / 64.0, 3.0), 1.0 - 2.0 * std::pow(q / 64.0, 3.0), rule);
                return std::exp(-t) * mean;
            },
            tsv * panel / 16.0, tsv * (panel + 1) / 16.0, rule);
    return single;
}

}  // namespace fogmap::test
