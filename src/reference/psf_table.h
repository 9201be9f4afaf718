// The exact PSF for the bench's direct references: f(g) = PSF(g) sin(g) from
// the stable quadrature (psf_exact_times_sin, or psf_hg_times_sin for the
// Henyey-Greenstein phase: both checked by the tests against brute-force
// eq. 5) on 16385 nodes of t = sqrt(g / pi), linear in t (relative error
// ~1e-8), and its running integral Q(r) = int_0^r f.
#pragma once
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/psf.h"

namespace fogmap::reference {

struct PsfTable {
    static constexpr int n = 16385;
    std::vector<double> f, q;
    explicit PsfTable(double tsv, double hg_g = 0.0) : f(n), q(n, 0.0) {
        for (int i = 0; i < n; ++i) f[i] = hg_g == 0.0 ? psf_exact_times_sin(gamma_of(i), tsv) : psf_hg_times_sin(gamma_of(i), tsv, hg_g);
        for (int i = 1; i < n; ++i) q[i] = q[i - 1] + 0.5 * (f[i - 1] + f[i]) * (gamma_of(i) - gamma_of(i - 1));
    }
    static double gamma_of(int i) { return std::numbers::pi * std::pow(static_cast<double>(i) / (n - 1), 2); }
    double interp(const std::vector<double>& v, double g) const {
        const double t = std::sqrt(std::clamp(g / std::numbers::pi, 0.0, 1.0)) * (n - 1);
        const int i = std::min(static_cast<int>(t), n - 2);
        return v[i] + (t - i) * (v[i + 1] - v[i]);
    }
    double psf(double g) const { return interp(f, g) / std::max(std::sin(g), 1e-300); }
    double cumulative(double r) const { return interp(q, r); }
};

}  // namespace fogmap::reference
