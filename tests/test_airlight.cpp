#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <tuple>

#include "core/airlight.h"
#include "core/angles.h"
#include "core/error.h"
#include "core/special_f.h"
#include "reference.h"

using namespace fogmap;
using fogmap::test::airlight_eq5;
using fogmap::test::kPi;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The reference against eq. 5 integrated by brute force in x (tests/reference.h),
// over the whole stated domain: relative error <= 1e-9.
TEST(Airlight, ReferenceMatchesBruteForceEq5) {
    const double beta = 0.1;
    for (double gamma : {1e-6, 1e-3, 0.3, 1.5, 2.5, 3.1, kPi - 1e-6})
        for (double tsv : {1e-4, 0.1, 1.0, 10.0, 200.0})
            for (double tvp : {1e-4, 0.5, 5.0, 50.0, kInf}) {
                AirlightQuery q{gamma, tsv / beta, tvp / beta, beta};
                const double ref = airlight_eq5(q.gamma, q.dsv, q.dvp, q.beta);
                const double got = airlight_reference(q);
                ASSERT_GT(ref, 0.0);
                EXPECT_NEAR(got / ref, 1.0, 1e-9) << "gamma=" << gamma << " Tsv=" << tsv << " Tvp=" << tvp;
            }
}

// docs/design.md section 3 reference values (I0 = 1), 10 digits.
TEST(Airlight, MatchesDesignReferenceValues) {
    EXPECT_NEAR(airlight_reference({0.3, 10, kInf, 0.1}) / 0.001826028055, 1.0, 1e-9);
    EXPECT_NEAR(airlight_reference({2.5, 10, 4, 0.1}) / 6.438089816e-05, 1.0, 1e-9);
    EXPECT_NEAR(airlight_reference({0.05, 40, 60, 0.05}) / 0.0006827770691, 1.0, 1e-9);
}

// beta = 0 (clear day) must give exactly no airlight (docs/design.md section 3, fact 5).
TEST(Airlight, ZeroBetaGivesExactlyZero) {
    AirlightTable fast(32, 32);
    for (double dvp : {1.0, kInf}) {
        AirlightQuery q{0.5, 10, dvp, 0.0};
        EXPECT_EQ(airlight_reference(q), 0.0);
        EXPECT_EQ(airlight_paper(q, special_f), 0.0);
        EXPECT_EQ(fast(q), 0.0);
    }
}

// docs/design.md section 3, fact 3: eq. 12 with exact F cancels catastrophically as
// gamma -> pi: at Tsv = 25, gamma = 3.13 it returns about -5.5e-7 where the
// true value is about 5.3e-17. The stable reference must be right there.
TEST(Airlight, PaperFormCancelsWhereReferenceDoesNot) {
    AirlightQuery q{3.13, 100.0, kInf, 0.25};  // Tsv = 25
    const double truth = airlight_eq5(q.gamma, q.dsv, q.dvp, q.beta);
    EXPECT_NEAR(truth / 5.3e-17, 1.0, 0.02);
    EXPECT_NEAR(airlight_reference(q) / truth, 1.0, 1e-9);
    EXPECT_GT(std::abs(airlight_paper(q, special_f) - truth), 1e3 * truth);
    // Where it is well conditioned, eq. 11 with exact F agrees with the reference.
    AirlightQuery easy{0.7, 10, 25, 0.1};
    EXPECT_NEAR(airlight_paper(easy, special_f) / airlight_reference(easy), 1.0, 1e-10);
}

// The fast formulation: over gamma in [0.01, pi - 0.01], Tsv in [0.25, 25],
// Tvp = inf: relative error <= 1e-3; Tvp in [0.5, 50]: error <= 1e-3 of
// La(Tvp = inf). Random sample against the reference (itself checked above).
TEST(Airlight, FastTableMeetsItsBound) {
    AirlightTable fast;
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    double worst_inf = 0, worst_finite = 0;
    for (int i = 0; i < 4000; ++i) {
        const double gamma = 0.01 + (kPi - 0.02) * u01(rng);
        const double tsv = 0.25 * std::pow(100.0, u01(rng));
        const double tvp = 0.5 * std::pow(100.0, u01(rng));
        const double beta = 0.2;
        const AirlightQuery qi{gamma, tsv / beta, kInf, beta}, qf{gamma, tsv / beta, tvp / beta, beta};
        const double ref_inf = airlight_reference(qi);
        worst_inf = std::max(worst_inf, std::abs(fast(qi) - ref_inf) / ref_inf);
        worst_finite = std::max(worst_finite, std::abs(fast(qf) - airlight_reference(qf)) / ref_inf);
    }
    EXPECT_LT(worst_inf, 1e-3);
    EXPECT_LT(worst_finite, 1e-3);
}

// Relative to La(Tvp) itself, over the whole domain: Tsv in [1e-4, 100],
// gamma log-uniform towards 0 and pi as well as uniform, Tvp in [1e-9, 1e3].
// Short segments, where La_inf(V) - e^-Tvp La_inf(P) cancels, take the
// direct form (airlight_short_segment). Measured worst over 200000 such
// queries: 2.3e-3; the bound leaves 2x for the sample.
TEST(Airlight, FastIsRelativeToItsOwnValueEverywhere) {
    AirlightTable fast;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    double worst = 0;
    for (int i = 0; i < 20000; ++i) {
        const double tsv = std::pow(10.0, -4 + 6 * u01(rng));
        const double gamma = i % 3 == 0 ? std::pow(10.0, -9 + 9 * u01(rng)) : i % 3 == 1 ? kPi - std::pow(10.0, -9 + 9 * u01(rng)) : kPi * u01(rng);
        const double tvp = std::pow(10.0, -9 + 12 * u01(rng));
        const AirlightQuery q{std::min(gamma, kPi), 1.0, tvp / tsv, tsv};
        const double r = airlight_reference(q);
        if (r > 0) worst = std::max(worst, std::abs(fast(q) - r) / r);
    }
    EXPECT_LT(worst, 5e-3);
    // The cases where the difference alone was 11x too large, and 0.
    for (const auto& [tsv, gamma, tvp] : {std::tuple{1.0, 1e-8, 1e-6}, {100.0, 1e-8, 1e-3}, {100.0, 1e-8, 1e-5}}) {
        const AirlightQuery q{gamma, 1.0, tvp / tsv, tsv};
        EXPECT_NEAR(fast(q) / airlight_reference(q), 1.0, 1e-6) << tsv << " " << gamma << " " << tvp;
    }
}

// Hard cases over the wider reference domain: every formulation finite and
// non-negative; reference and fast strictly positive where the physics is.
TEST(Airlight, HardCasesStayFiniteAndPositive) {
    AirlightTable fast;
    for (double gamma : {0.0, 1e-12, 1e-6, 0.01, 1.0, 3.0, kPi - 1e-9, kPi})
        for (double tsv : {1e-4, 0.01, 1.0, 25.0, 50.0, 200.0})
            for (double tvp : {0.0, 1e-4, 0.5, 50.0, 1e4, kInf}) {
                const double beta = 0.5;
                const AirlightQuery q{gamma, tsv / beta, tvp / beta, beta, 30000.0};
                const double r = airlight_reference(q), f = fast(q);
                EXPECT_TRUE(std::isfinite(r) && r >= 0) << gamma << " " << tsv << " " << tvp;
                EXPECT_TRUE(std::isfinite(f) && f >= 0) << gamma << " " << tsv << " " << tvp;
                if (tvp > 0 && tsv < 50) {
                    EXPECT_GT(r, 0.0) << gamma << " " << tsv << " " << tvp;
                }
            }
}

TEST(Airlight, RejectsInvalidQueries) {
    EXPECT_THROW(airlight_reference({-0.1, 1, 1, 1}), Error);
    EXPECT_THROW(airlight_reference({4.0, 1, 1, 1}), Error);
    EXPECT_THROW(airlight_reference({1.0, 0, 1, 1}), Error);
    EXPECT_THROW(airlight_reference({1.0, 1, -1, 1}), Error);
    EXPECT_THROW(airlight_reference({1.0, 1, 1, -1}), Error);
    EXPECT_THROW(airlight_reference({1.0, 1, 1, std::nan("")}), Error);
}

// The table identity behind finite Tvp: La(Tvp) = La_inf(V) - e^-Tvp La_inf(P)
// holds for the reference itself (to its accuracy).
TEST(Airlight, FiniteDistanceIdentityHolds) {
    for (double gamma : {0.05, 1.0, 2.8})
        for (double dvp : {0.5, 5.0, 40.0}) {
            const double dsv = 10, beta = 0.1;
            const auto p = surface_point_geometry(gamma, dsv, dvp);
            const double lhs = airlight_reference({gamma, dsv, dvp, beta});
            const double rhs = airlight_reference({gamma, dsv, kInf, beta}) -
                               std::exp(-beta * dvp) * airlight_reference({p.gamma_p, p.dsp, kInf, beta});
            EXPECT_NEAR(lhs / rhs, 1.0, 1e-10) << gamma << " " << dvp;
        }
}

// Tsv -> 0 (k = 2 Tsv sin(gamma/2) below 1e-12), where J comes from its
// small-k expansion instead of bisection (which never ended at Tsv 1e-150).
// Reference: the deficit D = umax - J = integral_{w0}^{c} (1 - exp(-k g(w))) dw,
// g(w) = sin c cot w - cos c, by the trapezoid rule in t = ln w on 400k
// nodes (exact below w = 1e-40, where the integrand is 1 - e^(-huge) = 1).
// D is ~1e-11 against J ~ 1, so umax - J keeps ~5 digits of it: 1e-4.
TEST(Airlight, SmallThicknessExpansionMatchesQuadratureOfTheDeficit) {
    for (double gamma : {1e-6, 0.3, 2.0, 3.1})
        for (double k : {1e-13, 1e-40, 1e-200})
            for (double w0_over_a : {0.0, 1e-3, 3.0, 1e7, -1.0}) {  // Tvp = inf, the tail's two regimes, the linear one; -1: w0 = 0.05
                const double c = 0.5 * supplement(gamma), sin_c = std::sin(c), cos_c = std::cos(c);  // the library's c, to the last bit
                const double w0 = w0_over_a < 0 ? 0.05 : w0_over_a * k * sin_c;
                if (w0 >= c) continue;
                const double tsv = k / (2.0 * std::cos(c));
                const double umax = c - w0;
                const double j = airlight_integral(tsv, gamma, w0 == 0.0 ? kInf : umax);
                const double lo = std::max(w0, 1e-40 * k / 1e-13), t0 = std::log(lo), t1 = std::log(c);
                const int n = 400000;
                double d = lo - w0;  // (0, lo]: integrand 1
                for (int i = 0; i <= n; ++i) {
                    const double t = t0 + (t1 - t0) * i / n, w = std::exp(t);
                    const double f = -std::expm1(-k * (sin_c / std::tan(w) - cos_c)) * w;
                    d += (i == 0 || i == n ? 0.5 : 1.0) * f * (t1 - t0) / n;
                }
                const double deficit = umax - j;
                EXPECT_TRUE(std::isfinite(j) && j > 0) << gamma << " " << k << " " << w0;
                EXPECT_NEAR(deficit, d, 1e-4 * d + 4.0 * std::numeric_limits<double>::epsilon() * c) << gamma << " " << k << " " << w0;
            }
}

// Across k = 1e-12 the expansion meets the quadrature: J changes by no more
// than dJ/dk (about -ln k = 28) times the step, plus rounding.
TEST(Airlight, SmallThicknessExpansionIsContinuousWithQuadrature) {
    for (double gamma : {1e-6, 1.0, 3.0})
        for (double w_frac : {0.0, 1e-3, 0.5}) {
            const double c = 0.5 * (kPi - gamma);
            const double umax = w_frac == 0.0 ? kInf : c * (1.0 - w_frac);
            const double below = 0.999e-12, above = 1.001e-12;
            const double j_below = airlight_integral(below / (2.0 * std::cos(c)), gamma, umax);
            const double j_above = airlight_integral(above / (2.0 * std::cos(c)), gamma, umax);
            EXPECT_NEAR(j_below, j_above, 30.0 * (above - below) + 1e-15 * c) << gamma << " " << w_frac;
        }
}

// The exponential-integral form of J (airlight_integral_closed) against the
// adaptive quadrature (airlight_integral, 1e-14 relative), over Tsv 1e-6 to
// 1e4, gamma from 1e-6 to within 1e-8 of pi, and segments from 1e-9 of the
// ray to the whole of it. Where cancellation would cost the closed form
// precision it hands back the quadrature's value, so 1e-10 holds everywhere
// (measured worst: 2.7e-11 relative, at Tsv 2, gamma 1.49, umax 1e-4 c).
TEST(Airlight, ClosedFormMatchesQuadrature) {
    double worst = 0.0;
    for (double tsv : {1e-6, 1e-3, 0.05, 0.3, 1.0, 3.0, 10.0, 50.0, 200.0, 1e4})
        for (int i = 0; i <= 40; ++i) {
            const double gamma = i < 30 ? 1e-6 * std::pow(kPi / 1e-6, i / 30.0) : kPi - std::pow(10.0, -(i - 29) * 0.8);
            for (double fraction : {1e-9, 1e-6, 1e-4, 1e-2, 0.3, 0.7, 0.99, 1.0 - 1e-9, 2.0}) {
                const double c = 0.5 * supplement(gamma);
                const double umax = fraction > 1.0 ? kInf : fraction * c;
                const double quadrature = airlight_integral(tsv, gamma, umax), closed = airlight_integral_closed(tsv, gamma, umax);
                ASSERT_TRUE(std::isfinite(closed) && closed >= 0.0) << tsv << " " << gamma << " " << fraction;
                const double error = std::abs(closed - quadrature) / quadrature;
                worst = std::max(worst, error);
                EXPECT_LE(error, 1e-10) << tsv << " " << gamma << " " << fraction;
            }
        }
    EXPECT_GT(worst, 0.0);  // the two are computed independently: not the same code path everywhere
    std::printf("closed form (and its fixed-rule fallback for short segments) against the adaptive quadrature: worst %.2g\n", worst);
}
