// The depth airlight kernel (airlight in front of a surface) and the
// run-time basis over (Tsv, Tvp), against independent references.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "core/error.h"
#include "core/kernel.h"
#include "core/psf.h"
#include "core/runtime_basis.h"
#include "reference.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

// Eq. 5 integrated in x itself (tests/reference.h) at Dsv = 1, beta = Tsv:
// the depth kernel is Dsv^2 La / I0 with Dvp = Tvp / beta.
double depth_eq5(double gamma, double tsv, double tvp) { return test::airlight_eq5(gamma, 1.0, tvp / tsv, tsv); }

TEST(DepthKernel, MatchesEq5AtFiniteDepth) {
    // Tolerance 1e-9 relative: both sides are quadratures good to ~1e-12.
    for (double tsv : {0.01, 0.5, 3.0, 20.0})
        for (double ratio : {1e-6, 0.1, 0.999, 1.0, 1.001, 2.0})
            for (double gamma : {1e-6, 1e-3, 0.1, 1.0, 2.0, 3.0, kPi - 1e-6}) {
                const double tvp = ratio * tsv;
                const double expect = depth_eq5(gamma, tsv, tvp), got = psf_depth(gamma, tsv, tvp);
                EXPECT_NEAR(got, expect, 1e-9 * expect) << "tsv " << tsv << " tvp " << tvp << " gamma " << gamma;
            }
    for (double gamma : {1e-6, 0.5, kPi - 1e-6}) {  // Tvp = 50: an object deep in fog
        const double expect = depth_eq5(gamma, 2.0, 50.0);
        EXPECT_NEAR(psf_depth(gamma, 2.0, 50.0), expect, 1e-9 * expect) << gamma;
    }
}

TEST(DepthKernel, TendsToThePsfAndToTheShortSegmentLimit) {
    for (double tsv : {0.1, 1.0, 10.0})
        for (double gamma : {1e-8, 1e-3, 0.5, 2.0, kPi - 1e-9}) {
            // Beyond Tvp = 50 what is left of the ray is below e^-50 of it.
            const double psf = psf_exact(gamma, tsv);
            EXPECT_NEAR(psf_depth(gamma, tsv, 50.0), psf, 1e-9 * psf) << tsv << " " << gamma;
            EXPECT_EQ(psf_depth(gamma, tsv, INFINITY), psf);
            // Tvp -> 0: a segment of length Dvp at the viewer scatters
            // beta Dvp e^-Tsv / (4 pi Dsv^2) of the source towards it, so
            // K / Tvp -> e^-Tsv / (4 pi) at every gamma, to O(Tvp).
            const double limit = std::exp(-tsv) / (4.0 * kPi);
            for (double tvp : {1e-7, 1e-10})
                EXPECT_NEAR(psf_depth(gamma, tsv, tvp) / tvp, limit, 20.0 * tvp * std::max(tsv, 1.0) * limit) << tsv << " " << gamma << " " << tvp;
        }
    EXPECT_EQ(psf_depth(0.5, 1.0, 0.0), 0.0);  // no path
    EXPECT_EQ(psf_depth(0.5, 0.0, 0.0), 0.0);  // no medium
}

TEST(DepthKernel, IsNonNegativeAndItsMultipliersMatchBruteForce) {
    for (double tsv : {0.05, 1.0, 8.0})
        for (double ratio : {0.01, 0.5, 0.99, 1.5}) {
            const ZonalKernel k = make_kernel("depth:tsv=" + std::to_string(tsv) + ",tvp=" + std::to_string(ratio * tsv));
            for (double g = 1e-9; g < kPi; g *= 1.7) {
                const double v = k.value(g);
                EXPECT_TRUE(std::isfinite(v) && v >= 0.0) << k.spec() << " " << g;
                // The kernel's table (gamma K, cubic in log gamma; its nodes are
                // coarsest near pi, ~3e-8 there) against the direct evaluation.
                EXPECT_NEAR(v, psf_depth(g, tsv, ratio * tsv), 1e-7 * psf_depth(g, tsv, ratio * tsv) + 1e-300) << k.spec() << " " << g;
            }
            const std::vector<double> lambda = k.multipliers(6);
            for (int l = 0; l <= 6; ++l) {
                // Brute force in t = sqrt(gamma/pi) (tests/reference.h), to 1e-8 of Lambda_0.
                const double expect = test::zonal_brute([&](double g) { return psf_depth(g, tsv, ratio * tsv); }, l, 2000);
                EXPECT_NEAR(lambda[l], expect, 1e-8 * lambda[0]) << k.spec() << " l " << l;
                EXPECT_GE(lambda[l], -1e-15);
            }
        }
}

// Random (Tsv, Tvp), on a denser angle grid than the fit's (2000 angles):
// the fit's nodes and midpoints stand for the whole range, within 1.5 X.
// Every `background_every`-th sample is the background (Tvp = inf), every
// third a depth within 1e-5 of the source's.
void expect_within_off_the_nodes(const RuntimeBasis& b, int samples, unsigned seed, int background_every) {
    const RuntimeBasisOptions& o = b.options;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < samples; ++i) {
        const double tsv = o.tsv_min * std::pow(o.tsv_max / o.tsv_min, u(rng));
        const double tvp = i % background_every == 0 ? INFINITY : tsv * (i % 3 == 0 ? 1.0 - std::pow(10.0, -5.0 * u(rng)) : u(rng));
        EXPECT_LE(runtime_basis_error(b, tsv, tvp), 1.5 * o.tolerance) << tsv << " " << tvp;
    }
}

TEST(RuntimeBasis, MeetsTheToleranceOffTheTableNodes) {
    RuntimeBasisOptions o;
    o.tsv_min = 0.2;
    o.tsv_max = 2.0;
    o.tolerance = 1e-3;
    o.min_angle = 6e-3;
    const RuntimeBasis b = build_runtime_basis(o);
    ASSERT_TRUE(b.met) << b.max_error;
    EXPECT_LE(b.rank, 16);
    EXPECT_EQ(b.error_by_rank.size(), static_cast<size_t>(b.rank));
    EXPECT_LE(b.error_by_rank.back(), o.tolerance);
    // The paper's rank 1 (NPSF, c = 1) is far from it.
    EXPECT_GT(b.rank1_npsf_error, 0.5);
    expect_within_off_the_nodes(b, 40, 7, 8);
    // On the multipliers: |sum c_k Lambda_l(M_k) - Lambda_l(M)| <= integral |error|
    // <= X (1 + 1e-3) Lambda_0 at every l (the bound integrated over the sphere),
    // here for the 64 lowest bands at a few off-node points.
    std::vector<std::vector<double>> basis_lambda;
    for (int k = 0; k < b.rank; ++k) basis_lambda.push_back(runtime_basis_kernel(b.tsv_k[k], b.tvp_k[k]).multipliers(64));
    for (auto [tsv, tvp] : {std::pair{0.33, 0.1}, std::pair{1.7, 1.69}, std::pair{0.9, static_cast<double>(INFINITY)}}) {
        const std::vector<double> exact = runtime_basis_kernel(tsv, tvp).multipliers(64);
        const std::vector<double> c = b.coefficients(tsv, tvp);
        for (int l = 0; l <= 64; ++l) {
            double fit = 0.0;
            for (int k = 0; k < b.rank; ++k) fit += c[k] * basis_lambda[k][l];
            EXPECT_NEAR(fit, exact[l], 1.5 * o.tolerance * exact[0]) << tsv << " " << tvp << " l " << l;
        }
    }
}

// Tsv 0.2-2 at every depth, angles from 6e-3, the background column first:
// a basis of a second's fit.
RuntimeBasisOptions small_column_first_options() {
    RuntimeBasisOptions o;
    o.tsv_min = 0.2;
    o.tsv_max = 2.0;
    o.min_angle = 6e-3;
    o.column_first = true;
    return o;
}

// The background column first (docs/design.md section 11): the first
// column_rank members alone carry Tvp = inf (their coefficients beyond are
// exactly 0 there, at the nodes and between them), fewer than the whole
// basis, and the bound holds off the nodes at every depth as without it.
TEST(RuntimeBasis, BackgroundColumnFirstKeepsToItsMembers) {
    const RuntimeBasisOptions o = small_column_first_options();
    const RuntimeBasis b = build_runtime_basis(o);
    ASSERT_TRUE(b.met) << b.max_error;
    EXPECT_GE(b.column_rank, 2);
    EXPECT_LT(b.column_rank, b.rank);
    for (double tsv : {0.2, 0.37, 1.0, 1.93, 2.0}) {
        const std::vector<double> c = b.coefficients(tsv, INFINITY);
        for (int k = b.column_rank; k < b.rank; ++k) EXPECT_EQ(c[k], 0.0) << tsv << " member " << k;
        EXPECT_LE(runtime_basis_error(b, tsv, INFINITY), o.tolerance) << tsv;
    }
    expect_within_off_the_nodes(b, 40, 11, 4);
    // The cancellation: sum |c_k M_k| is at least |sum c_k M_k|, within X of M,
    // so each amplification is at least (1 - X) M / (M + floor) ~ 1; the whole
    // basis's is at least the column's (its samples among them).
    EXPECT_GE(b.column_amplification, 0.99);
    EXPECT_GE(b.amplification, b.column_amplification);
    std::printf("column_rank %d of rank %d, fit %.3g, amplification %.3g (column %.3g)\n", b.column_rank, b.rank, b.max_error, b.amplification,
                b.column_amplification);
}

// The fit's ridge (docs/design.md section 11): without it, members with
// 1/gamma cores fit objects at depth by cancelling over the pixel next to a
// bright one (amplification 8.4e4 here); with it the cancellation stays
// small, so that float or PXR24 rounding of the maps cannot pass the bound,
// and the fit still holds X off the nodes.
TEST(RuntimeBasis, RidgeKeepsTheCoefficientsFromCancelling) {
    RuntimeBasisOptions o = small_column_first_options();
    const RuntimeBasis plain = build_runtime_basis(o);
    o.ridge = 1e-3;
    const RuntimeBasis ridged = build_runtime_basis(o);
    ASSERT_TRUE(ridged.met) << ridged.max_error;
    EXPECT_GT(plain.amplification, 1e3);
    EXPECT_LT(ridged.amplification, 20.0);
    // Float rounding (maps and table, 2^-24 each) through it: negligible beside X.
    EXPECT_LT(2.0 * std::ldexp(1.0, -24) * ridged.amplification, 1e-5);
    expect_within_off_the_nodes(ridged, 40, 13, 4);
    std::printf("amplification %.3g (rank %d) without the ridge, %.3g (rank %d) with it\n", plain.amplification, plain.rank, ridged.amplification, ridged.rank);
}

// The run-time basis of a forward-scattering medium: fog of any Tsv and
// objects at any depth from R maps, within the bound off the table's nodes.
// (docs/design.md section 19)
TEST(RuntimeBasis, ForwardScatteringMediumMeetsTheToleranceOffTheNodes) {
    RuntimeBasisOptions o;
    o.tsv_min = 0.2;
    o.tsv_max = 2.0;
    o.min_angle = 6e-3;
    o.hg_g = 0.85;
    const RuntimeBasis b = build_runtime_basis(o);
    ASSERT_TRUE(b.met) << b.max_error;
    std::printf("  g 0.85: rank %d, max error %.2e of the bound\n", b.rank, b.max_error);
    expect_within_off_the_nodes(b, 24, 11, 6);
    // Its kernels are the HG kernels: the background column at Tsv_k is psf:tsv=Tsv_k,g=0.85 over Tsv_k e^-Tsv_k.
    for (int k = 0; k < b.rank; ++k)
        if (std::isinf(b.tvp_k[k])) {
            const double t = b.tsv_k[k];
            EXPECT_NEAR(runtime_basis_kernel(t, INFINITY, 0.85).value(0.2) * t * std::exp(-t) / psf_hg(0.2, t, 0.85), 1.0, 1e-8);
        }
}

TEST(RuntimeBasis, RefusesBadRanges) {
    RuntimeBasisOptions o;
    o.tsv_min = 0.0;
    EXPECT_THROW(build_runtime_basis(o), Error);
    o.tsv_min = 2.0;
    o.tsv_max = 1.0;
    EXPECT_THROW(build_runtime_basis(o), Error);
    o.tsv_min = 0.5;
    o.tvp_max = 0.0;
    EXPECT_THROW(build_runtime_basis(o), Error);
}

}  // namespace
}  // namespace fogmap
