#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "core/special_f.h"
#include "reference.h"

using namespace fogmap;
using fogmap::test::kPi;

// Abramowitz & Stegun 5.2.12: int_0^inf e^{-u w}/(1+w^2) dw = f(u)
// = Ci(u) sin u - si(u) cos u with si = Si - pi/2. With w = tan x this is
// F(u, pi/2). Si and Ci by their power series (fine for u <= 4 in double).
static double as_auxiliary_f(double u) {
    const double euler = 0.57721566490153286;
    double si = 0.0, ci = 0.0, term_s = u, term_c = -u * u / 2.0;
    for (int k = 0; k < 60; ++k) {
        si += term_s / (2 * k + 1);
        ci += term_c / (2 * k + 2);
        term_s *= -u * u / ((2 * k + 2) * (2 * k + 3));
        term_c *= -u * u / ((2 * k + 3) * (2 * k + 4));
    }
    ci += euler + std::log(u);
    return ci * std::sin(u) - (si - kPi / 2) * std::cos(u);
}

TEST(SpecialF, MatchesAbramowitzStegunAuxiliaryFunction) {
    for (double u : {0.001, 0.01, 0.1, 0.5, 1.0, 2.0, 3.0, 4.0})
        EXPECT_NEAR(special_f(u, kPi / 2) / as_auxiliary_f(u), 1.0, 1e-12) << "u=" << u;
}

// Asymptotic series f(u) ~ sum (-1)^k (2k)! / u^(2k+1), 8 terms: for
// u >= 100 the truncation is below 1e-28 relative.
TEST(SpecialF, MatchesAsymptoticSeriesForLargeU) {
    for (double u : {100.0, 300.0, 1000.0}) {
        double sum = 0.0, term = 1.0 / u;
        for (int k = 0; k < 8; ++k) {
            sum += term;
            term *= -(2.0 * k + 1) * (2.0 * k + 2) / (u * u);
        }
        EXPECT_NEAR(special_f(u, kPi / 2) / sum, 1.0, 1e-12) << "u=" << u;
    }
}

// Reference values measured independently (docs/design.md section 3, 12 digits).
TEST(SpecialF, MatchesDesignReferenceValues) {
    EXPECT_NEAR(special_f(0.5, kPi / 2), 0.860526765726, 1e-12);
    EXPECT_NEAR(special_f(2.0, 0.7), 0.362412850611, 1e-12);
    EXPECT_NEAR(special_f(10, kPi / 2), 0.0981910350102, 1e-13);
    EXPECT_NEAR(special_f(0.001, kPi / 2), 1.56346500314, 1e-11);
}

// Interior v: the w-form int_0^{tan v} e^{-uw}/(1+w^2) dw on 2000 panels.
TEST(SpecialF, InteriorMatchesSubstitutedQuadrature) {
    for (double u : {0.0, 0.3, 5.0, 50.0, 1000.0})
        for (double v : {0.1, 0.7, 1.2, 1.5}) {
            std::vector<double> breaks;
            const double top = std::tan(v);
            for (int i = 0; i <= 2000; ++i) breaks.push_back(top * std::pow(i / 2000.0, 2));
            const double ref = fogmap::test::integrate_panels([u](double w) { return std::exp(-u * w) / (1 + w * w); }, breaks);
            EXPECT_NEAR(special_f(u, v) / ref, 1.0, 1e-12) << "u=" << u << " v=" << v;
        }
}

TEST(SpecialF, EdgesAreExactAndFinite) {
    EXPECT_EQ(special_f(0.0, 1.0), 1.0);  // no attenuation: F(0, v) = v
    EXPECT_EQ(special_f(0.0, kPi / 2), kPi / 2);
    EXPECT_EQ(special_f(3.0, 0.0), 0.0);
    // v -> pi/2: tan overflows; F must approach its limit smoothly.
    EXPECT_NEAR(special_f(1e-6, kPi / 2 - 1e-12), special_f(1e-6, kPi / 2), 1e-11);
    EXPECT_THROW(special_f(-1.0, 1.0), Error);
    EXPECT_THROW(special_f(1.0, 2.0), Error);
}

// docs/design.md section 3, fact 2: the paper's 64x64 bilinear table over u in [0, 10] has a
// max relative error of about 11% (worst near u -> 0, v -> pi/2). The table
// error must fall with resolution, and nearest is worse than bilinear.
TEST(SpecialF, PaperTableErrorIsAsMeasured) {
    auto max_error = [](const FTable& t) {
        double worst = 0.0;
        std::mt19937_64 rng(7);
        std::uniform_real_distribution<double> uu(0.0, 10.0), vv(0.0, kPi / 2);
        for (int i = 0; i < 4000; ++i) {
            double u = uu(rng), v = vv(rng), exact = special_f(u, v);
            if (exact > 0) worst = std::max(worst, std::abs(t(u, v) - exact) / exact);
        }
        return worst;
    };
    const double e64 = max_error(FTable(64, 64));
    EXPECT_GT(e64, 0.05);
    EXPECT_LT(e64, 0.2);
    EXPECT_LT(max_error(FTable(256, 256)), e64 / 3);
    EXPECT_GT(max_error(FTable(64, 64, 10.0, Interpolation::Nearest)), e64);
    // Grid nodes reproduce F to float precision.
    FTable t(64, 64);
    EXPECT_NEAR(t(10.0 * 5 / 63, kPi / 2 * 7 / 63), special_f(10.0 * 5 / 63, kPi / 2 * 7 / 63), 1e-7);
}
