#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/airlight.h"
#include "core/error.h"
#include "core/kernel.h"
#include "core/psf.h"
#include "core/zonal.h"
#include "reference.h"

using namespace fogmap;
using fogmap::test::kPi;
using fogmap::test::zonal_brute;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Eq. 20: PSF = Dsv^2 La / I0 with Dvp = inf; La from brute-force eq. 5.
TEST(Psf, ExactIsEq20OfBruteForceAirlight) {
    for (double tsv : {0.01, 0.5, 2.0, 10.0, 50.0})
        for (double gamma : {1e-5, 0.1, 1.0, 2.0, 3.1}) {
            const double dsv = 7.0, beta = tsv / dsv;
            const double ref = dsv * dsv * fogmap::test::airlight_eq5(gamma, dsv, kInf, beta);
            EXPECT_NEAR(psf_exact(gamma, tsv) / ref, 1.0, 1e-9) << tsv << " " << gamma;
        }
}

// What `fogmap kernel --gamma` prints and the stencils use, the registry
// kernel's tabulated K(gamma), is eq. 20 of brute-force eq. 5 to 1e-9 at
// every angle, the last degrees before gamma = pi included (the log-gamma
// nodes alone reached 1.1e-7 there).
TEST(Psf, RegistryKernelValuesAreEq20To1e9UpToPi) {
    for (double tsv : {0.01, 0.5, 2.0, 10.0, 50.0}) {
        const ZonalKernel k = psf_kernel(tsv);
        for (double gamma : {1e-5, 0.1, 0.9964, 1.0015, 1.5606, 2.0, 3.0, 3.1289, 3.14, 3.1415})
            EXPECT_NEAR(k.value(gamma) / (49.0 * fogmap::test::airlight_eq5(gamma, 7.0, kInf, tsv / 7.0)), 1.0, 1e-9) << tsv << " " << gamma;
    }
}

// docs/design.md section 3, fact 1 (pointwise): exact vs factored.
TEST(Psf, PointwiseValuesMatchDesign) {
    EXPECT_NEAR(psf_exact(0.1, 0.5), 0.65347, 1e-5);
    EXPECT_NEAR(psf_factored(0.1, 0.5), 0.60320, 1e-5);
    EXPECT_NEAR(psf_exact(1.0, 2.0), 0.015050, 1e-6);
    EXPECT_NEAR(psf_factored(1.0, 2.0), 0.022401, 1e-6);
    EXPECT_NEAR(psf_exact(3.0, 3.1), 0.0013972, 1e-7);
    EXPECT_NEAR(psf_factored(3.0, 3.1), 0.0030967, 1e-7);
    // Eq. 22 is exact at Tsv = 1 by definition (eq. 21).
    EXPECT_NEAR(psf_factored(0.7, 1.0) / psf_exact(0.7, 1.0), 1.0, 1e-14);
}

// Near gamma -> 0 every PSF tends to Tsv e^-Tsv / (4 gamma) (the forward
// scattering of a point at distance D seen at angle gamma: D gamma apart).
TEST(Psf, SmallAngleLimit) {
    for (double tsv : {0.07, 1.0, 5.0}) {
        const double limit = tsv * std::exp(-tsv) / (4 * 1e-7);
        EXPECT_NEAR(psf_exact(1e-7, tsv) / limit, 1.0, 1e-5);
        EXPECT_NEAR(psf_factored(1e-7, 1.0) / (std::exp(-1.0) / (4 * 1e-7)), 1.0, 1e-5);
    }
    // docs/design.md section 3, fact 6: at gamma = 1e-5, Tsv = 0.07 a naive quadrature gives half.
    EXPECT_NEAR(psf_exact(1e-5, 0.07) / (0.07 * std::exp(-0.07) / (4e-5)), 1.0, 1e-3);
}

TEST(Psf, HardCasesFiniteAndPositive) {
    for (double tsv : {1e-6, 0.5, 25.0, 50.0, 200.0})
        for (double gamma : {0.0, 1e-12, 1e-3, 1.0, kPi - 1e-9, kPi}) {
            const double v = psf_exact(gamma, tsv);
            EXPECT_TRUE(std::isfinite(v) && v > 0.0) << tsv << " " << gamma << " " << v;
            EXPECT_TRUE(std::isfinite(npsf(gamma)) && npsf(gamma) > 0.0);
        }
    EXPECT_EQ(psf_exact(0.5, 0.0), 0.0);  // beta = 0: exactly no glow
    EXPECT_EQ(psf_factored(0.5, 0.0), 0.0);
    EXPECT_THROW(psf_exact(0.5, -1.0), Error);
}

// docs/design.md section 3 reference multipliers.
TEST(Zonal, MatchesDesignMultipliers) {
    const double npsf_ref[] = {1.1797891, 0.68046829, 0.4794281, 0.3694714, 0.30016976};
    const double psf2_ref[] = {0.23656396, 0.14807139, 0.10956631, 0.087206237, 0.072464117};
    const auto a = zonal_npsf(4), b = zonal_psf_exact(2.0, 4);
    for (int l = 0; l <= 4; ++l) {
        EXPECT_NEAR(a[l] / npsf_ref[l], 1.0, 2e-7) << l;
        EXPECT_NEAR(b[l] / psf2_ref[l], 1.0, 2e-7) << l;
    }
}

// Lambda_l against brute force in gamma = pi t^2 (tests/reference.h):
// relative error <= 1e-7 for l <= 1024.
TEST(Zonal, PsfMultipliersMatchBruteForce) {
    const double tsv = 0.8;
    const auto lambda = zonal_psf_exact(tsv, 1024);
    for (int l : {0, 1, 2, 7, 64, 300, 1024}) {
        const double ref = zonal_brute([tsv](double g) { return psf_exact(g, tsv); }, l);
        EXPECT_NEAR(lambda[l] / ref, 1.0, 1e-7) << "l=" << l;
    }
}

// docs/design.md section 3, fact 1 (energy): Lambda_0 of factored over exact.
TEST(Zonal, FactorisationEnergyRatioMatchesDesign) {
    const double tsv[] = {0.1, 0.5, 2.0, 3.1, 10.0};
    const double ratio[] = {0.575, 0.793, 1.35, 1.69, 3.48};
    for (int i = 0; i < 5; ++i)
        EXPECT_NEAR(zonal_psf_factored(tsv[i], 0)[0] / zonal_psf_exact(tsv[i], 0)[0], ratio[i], 0.006) << tsv[i];
}

// High bands follow the 1/gamma core: Lambda_l ~ (pi/2) Tsv e^-Tsv / l.
TEST(Zonal, HighBandAsymptote) {
    const double tsv = 2.0;
    const auto lambda = zonal_psf_exact(tsv, 4096);
    EXPECT_NEAR(lambda[4096] / (kPi / 2 * tsv * std::exp(-tsv) / 4096), 1.0, 0.02);
    for (double v : lambda) EXPECT_TRUE(std::isfinite(v));
}

// Tsv -> 0: PSF sin(gamma) -> Tsv (pi - gamma) / (4 pi) (J -> c), so
// Lambda_l / Tsv -> (1/2) integral_0^pi (pi - gamma) P_l(cos gamma) dgamma:
// pi^2/4, 1, pi^2/16 for l = 0, 1, 2 (by parts). At 1e-150 and 1e-300 the
// kernel must be made at all (bisection never ended there) and meet them.
TEST(Zonal, VanishingThicknessLimit) {
    for (double tsv : {1e-150, 1e-300}) {
        const auto lambda = zonal_psf_exact(tsv, 2);
        EXPECT_NEAR(lambda[0] / tsv, kPi * kPi / 4, 1e-9) << tsv;
        EXPECT_NEAR(lambda[1] / tsv, 1.0, 1e-9) << tsv;
        EXPECT_NEAR(lambda[2] / tsv, kPi * kPi / 16, 1e-9) << tsv;
        for (double g : {1e-8, 0.5, 3.0}) {
            const double expected = tsv * (kPi - g) / (4 * kPi) / std::sin(g);
            EXPECT_NEAR(psf_exact(g, tsv) / expected, 1.0, 1e-9) << tsv << " " << g;
        }
    }
}

// Clamped cosine against the closed form of Ramamoorthi-Hanrahan 2001
// (docs/design.md section 1), with lgamma for the factorials, and against brute force.
TEST(Zonal, ClampedCosineClosedForm) {
    const auto a = zonal_clamped_cosine(200);
    EXPECT_NEAR(a[0], kPi, 1e-14);
    EXPECT_NEAR(a[1], 2 * kPi / 3, 1e-14);
    for (int l = 2; l <= 200; ++l) {
        double expected = 0.0;
        if (l % 2 == 0) {
            const double log_ratio = std::lgamma(l + 1.0) - l * std::log(2.0) - 2 * std::lgamma(l / 2 + 1.0);
            expected = 2 * kPi * ((l / 2) % 2 ? 1.0 : -1.0) / ((l + 2.0) * (l - 1.0)) * std::exp(log_ratio);
        }
        EXPECT_NEAR(a[l], expected, 1e-12 * std::abs(a[2])) << l;
    }
    for (int l : {0, 2, 4, 10})
        EXPECT_NEAR(a[l], zonal_brute([](double g) { return std::max(0.0, std::cos(g)); }, l, 400, kPi / 2), 1e-12) << l;
}

// Normalised Phong lobe: Lambda_0 = 1 (energy conserving), bands against brute force.
TEST(Zonal, PhongMatchesBruteForce) {
    for (double s : {0.0, 1.0, 4.0, 16.5, 256.0}) {
        const auto lambda = zonal_phong(s, 40);
        EXPECT_NEAR(lambda[0], 1.0, 1e-14);
        auto lobe = [s](double g) { return std::cos(g) > 0 ? (s + 1) / (2 * kPi) * std::pow(std::cos(g), s) : 0.0; };
        for (int l : {1, 2, 5, 13, 40}) EXPECT_NEAR(lambda[l], zonal_brute(lobe, l, 800, kPi / 2), 1e-9) << "s=" << s << " l=" << l;
    }
}

// A zonal kernel reconstructed from its multipliers is the kernel (Funk-Hecke
// round trip), and the Hann window damps the truncation ringing of the PSF
// (docs/design.md section 3, fact 4).
TEST(Zonal, ReconstructionAndWindows) {
    const auto cosine = zonal_phong(8.0, 80);
    const auto none = window_weights(Window::None, 80);
    for (double g : {0.0, 0.4, 1.0, 2.0})
        EXPECT_NEAR(zonal_reconstruct(cosine, none, g), 9 / (2 * kPi) * std::pow(std::max(0.0, std::cos(g)), 8.0), 1e-9);

    const int lmax = 256;
    const auto psf = zonal_psf_exact(1.0, lmax);
    const double pixel = kPi / 256;  // one pixel of the 512x256 map that band limit 256 needs
    auto worst = [&](Window w, double from) {
        double e = 0;
        const auto weights = window_weights(w, lmax);
        for (double g = from; g < 1.0; g += pixel / 4)
            e = std::max(e, std::abs(zonal_reconstruct(psf, weights, g) / psf_exact(g, 1.0) - 1.0));
        return e;
    };
    EXPECT_GT(worst(Window::None, 20 * pixel), 0.05);
    // Measured: none +-10% at 20 pixels; Hann 1.3% at 5 pixels, < 1% from 7.
    EXPECT_LT(worst(Window::Hann, 5 * pixel), 0.015);
    EXPECT_LT(worst(Window::Hann, 7 * pixel), 0.01);
}
