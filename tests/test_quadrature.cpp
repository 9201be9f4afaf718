#include <gtest/gtest.h>

#include <cmath>

#include "core/quadrature.h"

using namespace fogmap;

// An n-point Gauss rule integrates x^k exactly for k <= 2n-1:
// int_-1^1 x^k = 2/(k+1) for even k, 0 for odd.
TEST(Quadrature, GaussLegendreIsExactForPolynomials) {
    for (int n : {1, 2, 5, 15, 20, 40}) {
        GaussRule r = make_gauss_legendre(n);
        for (int k = 0; k <= 2 * n - 1; ++k) {
            double s = 0;
            for (int i = 0; i < n; ++i) s += r.weights[i] * std::pow(r.nodes[i], k);
            EXPECT_NEAR(s, k % 2 ? 0.0 : 2.0 / (k + 1), 1e-13) << "n=" << n << " k=" << k;
        }
    }
}

// Closed forms: int_0^pi sin = 2; int_0^1 e^{-1000 x} = (1 - e^-1000)/1000.
TEST(Quadrature, AdaptiveResolvesConcentratedIntegrands) {
    EXPECT_NEAR(integrate_adaptive([](double x) { return std::sin(x); }, 0.0, M_PI), 2.0, 1e-14);
    EXPECT_NEAR(integrate_adaptive([](double x) { return std::exp(-1000 * x); }, 0.0, 1.0) * 1000, 1.0, 1e-13);
}
