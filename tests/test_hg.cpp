// Single scattering with the Henyey-Greenstein phase (docs/design.md
// section 19) against eq. 5 integrated in x with the phase inside.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/airlight.h"
#include "core/hg_glow.h"
#include "core/kernel.h"
#include "core/psf.h"
#include "core/runtime_basis.h"
#include "core/surface.h"
#include "reference.h"
#include "reference/photon_tracer.h"

using namespace fogmap;
using fogmap::test::kPi;

namespace {
// PSF = Dsv^2 La / I0 of eq. 5 with the HG phase, Dvp = inf, Dsv = 1, beta = Tsv.
double eq5_hg(double gamma, double tsv, double g) {
    return test::airlight_eq5_phase(gamma, 1.0, INFINITY, tsv, [g](double c) { return test::henyey_greenstein(g, c); });
}

// Lambda_0..lmax by 20-point Gauss on `panels` uniform panels of
// t = sqrt(gamma / pi) (nodes cluster at the 1/gamma core), all bands at once.
std::vector<double> zonal_brute_all(const std::function<double(double)>& kernel, int lmax, int panels) {
    std::vector<double> sum(lmax + 1, 0.0);
    const GaussRule& rule = gauss_legendre_20();
    for (int p = 0; p < panels; ++p) {
        const double a = static_cast<double>(p) / panels, half = 0.5 / panels;
        for (size_t i = 0; i < rule.nodes.size(); ++i) {
            const double t = a + half * (1.0 + rule.nodes[i]), gamma = kPi * t * t, x = std::cos(gamma);
            reference::detail::add_legendre(x, rule.weights[i] * half * kernel(gamma) * std::sin(gamma) * 2.0 * kPi * t * 2.0 * kPi, lmax, sum);
        }
    }
    return sum;
}
}  // namespace

// The grid: g from backward to strongly forward, Tsv from 1e-3 to
// 50, gamma from 1e-6 to pi - 1e-6. Measured worst 1.3e-11.
TEST(HgPhase, SingleScatteringIsEq5WithThePhaseTo1e9) {
    for (double g : {-0.5, 0.0, 0.5, 0.85, 0.95})
        for (double tsv : {1e-3, 0.1, 1.0, 5.0, 50.0})
            for (double gamma : {1e-6, 1e-3, 0.05, 0.3, 1.0, 2.0, 3.0, kPi - 1e-6}) {
                const double value = psf_hg(gamma, tsv, g), ref = eq5_hg(gamma, tsv, g);
                ASSERT_GT(value, 0.0) << g << " " << tsv << " " << gamma;
                EXPECT_NEAR(value / ref, 1.0, 1e-9) << "g=" << g << " tsv=" << tsv << " gamma=" << gamma;
            }
}

// At g = 0 the HG integral is the paper's closed form through F (eq. 20):
// measured 4.8e-13 apart.
TEST(HgPhase, IsotropicIsTheClosedForm) {
    for (double tsv : {1e-3, 0.1, 1.0, 5.0, 50.0})
        for (double gamma : {1e-9, 1e-6, 1e-3, 0.05, 0.3, 1.0, 2.0, 3.0, kPi - 1e-6, kPi})
            EXPECT_NEAR(psf_hg(gamma, tsv, 0.0) / psf_exact(gamma, tsv), 1.0, 1e-12) << tsv << " " << gamma;
}

// As gamma -> 0 the scattering angle sweeps 0..pi over a stretch of the ray
// of width ~ Tsv gamma around the source, so gamma K -> Tsv e^-Tsv times the
// integral of p over theta in [0, pi] (1/4 when isotropic). That integral,
// by Gauss quadrature of the phase itself, checks the elliptic form.
TEST(HgPhase, CoreIsThePhaseIntegratedOverTheScatteringAngle) {
    for (double g : {-0.5, 0.0, 0.5, 0.85, 0.95}) {
        std::vector<double> breaks{0.0, kPi};
        for (double s = 1e-4; s < kPi; s *= 1.5) breaks.push_back(s);
        const double over_theta = test::integrate_panels([g](double th) { return test::henyey_greenstein(g, std::cos(th)); }, breaks);
        for (double tsv : {1e-3, 1.0, 50.0}) {
            EXPECT_NEAR(psf_hg_core(tsv, g) / (tsv * std::exp(-tsv) * over_theta), 1.0, 1e-12) << g;
            // gamma K at gamma = 1e-9 differs from the core by O(Tsv gamma log gamma):
            // measured 2.1e-6 at Tsv = 50.
            EXPECT_NEAR(1e-9 * psf_hg(1e-9, tsv, g) / psf_hg_core(tsv, g), 1.0, 5e-6) << g << " " << tsv;
        }
    }
}

TEST(HgPhase, RegistryKernelAtGZeroIsTodaysKernel) {
    for (double tsv : {0.0, 0.5, 3.0}) {
        const ZonalKernel iso = psf_kernel(tsv), hg = make_kernel("psf:tsv=" + std::to_string(tsv) + ",g=0,albedo=1");
        EXPECT_EQ(hg.spec(), iso.spec());
        const auto a = iso.multipliers(64), b = hg.multipliers(64);
        for (int l = 0; l <= 64; ++l) EXPECT_EQ(a[l], b[l]) << l;
        for (double gamma : {1e-6, 0.3, 3.0}) EXPECT_EQ(iso.value(gamma), hg.value(gamma));
        EXPECT_EQ(iso.features().core, hg.features().core);
    }
    EXPECT_EQ(make_kernel("psf:tsv=0.5,g=0.85").spec(), "psf:tsv=0.5,g=0.85");
    EXPECT_EQ(make_kernel("psf:tsv=0.5,albedo=0.8").spec(), "psf:tsv=0.5,albedo=0.8");
    EXPECT_THROW(make_kernel("psf:tsv=0.5,g=1"), Error);
    EXPECT_THROW(make_kernel("psf:tsv=0.5,albedo=1.5"), Error);
}

// The registry kernel's table (what the split's pixel integrals read)
// against the integral itself, and the albedo as a plain factor.
TEST(HgPhase, TableAndAlbedo) {
    for (double g : {-0.5, 0.85, 0.95}) {
        const ZonalKernel k = psf_hg_kernel(0.7, g), k8 = psf_hg_kernel(0.7, g, 0.8);
        for (double gamma = 1e-7; gamma < kPi; gamma *= 1.37) {
            EXPECT_NEAR(k.value(gamma) / psf_hg(gamma, 0.7, g), 1.0, 1e-9) << g << " " << gamma;
            EXPECT_NEAR(k8.value(gamma) / k.value(gamma), 0.8, 1e-15);
        }
        EXPECT_NEAR(k8.features().core / k.features().core, 0.8, 1e-15);
        EXPECT_NEAR(k8.multipliers(8)[3] / k.multipliers(8)[3], 0.8, 1e-14);
    }
}

// Lambda_l of the HG kernel against an independent rule (uniform panels in
// sqrt(gamma), all bands from one sweep) over the same values: to 1e-9 of
// Lambda_0 at every band up to 256 and 1e-9 of Lambda_l itself up to 64.
TEST(HgPhase, MultipliersMatchBruteForce) {
    for (double g : {-0.5, 0.5, 0.85, 0.95})
        for (double tsv : {1e-3, 1.0, 50.0}) {
            const int lmax = 256;
            const auto lambda = psf_hg_kernel(tsv, g).multipliers(lmax);
            const auto ref = zonal_brute_all([&](double x) { return psf_hg(x, tsv, g); }, lmax, 1500);
            for (int l = 0; l <= lmax; ++l) {
                EXPECT_NEAR(lambda[l], ref[l], 1e-9 * ref[0]) << "g=" << g << " tsv=" << tsv << " l=" << l;
                if (l <= 64) {
                    EXPECT_NEAR(lambda[l] / ref[l], 1.0, 1e-9) << "g=" << g << " tsv=" << tsv << " l=" << l;
                }
            }
        }
}

TEST(HgPhase, HardCasesFiniteAndPositive) {
    for (double g : {-0.9, 0.0, 0.95, 0.99})
        for (double tsv : {1e-6, 0.5, 50.0, 200.0})
            for (double gamma : {0.0, 1e-12, 1e-3, 1.0, kPi - 1e-9, kPi}) {
                const double v = psf_hg(gamma, tsv, g);
                EXPECT_TRUE(std::isfinite(v) && v > 0.0) << g << " " << tsv << " " << gamma << " " << v;
            }
    EXPECT_EQ(psf_hg(0.3, 0.0, 0.85), 0.0);  // beta = 0: no scattering
}

// The ray that ends at a surface of optical depth Tvp: eq. 5 with the phase
// integrated in x to Dvp = Tvp / beta, before, at and past the source.
TEST(HgPhase, DepthIsEq5WithThePhaseToTheSurface) {
    for (double g : {-0.5, 0.85, 0.95})
        for (double tsv : {0.1, 1.0, 5.0})
            for (double ratio : {1e-3, 0.3, 0.999, 1.0, 2.0})
                for (double gamma : {1e-6, 1e-3, 0.05, 0.3, 1.0, 2.0, kPi - 1e-6}) {
                    const double tvp = ratio * tsv;
                    const double ref = test::airlight_eq5_phase(gamma, 1.0, tvp / tsv, tsv, [g](double c) { return test::henyey_greenstein(g, c); });
                    EXPECT_NEAR(psf_hg_depth(gamma, tsv, tvp, g) / ref, 1.0, 1e-9) << "g=" << g << " tsv=" << tsv << " tvp=" << tvp << " gamma=" << gamma;
                }
    // g = 0 is the isotropic depth kernel (through F), Tvp = inf the psf:
    // measured 5.7e-11 apart where the ray ends at the source (Tsv 3), both
    // sides quadratures good to ~1e-10 there, 1e-13 elsewhere.
    for (double tsv : {0.1, 3.0})
        for (double tvp : {0.01, 3.0, 7.0})
            for (double gamma : {1e-6, 0.3, 3.0}) EXPECT_NEAR(psf_hg_depth(gamma, tsv, tvp, 0.0) / psf_depth(gamma, tsv, tvp), 1.0, 1e-10) << tsv << " " << tvp << " " << gamma;
    EXPECT_EQ(psf_hg_depth(0.4, 2.0, INFINITY, 0.85), psf_hg(0.4, 2.0, 0.85));
    const ZonalKernel iso = make_kernel("depth:tsv=0.5,tvp=0.2"), zero = make_kernel("depth:tsv=0.5,tvp=0.2,g=0");
    EXPECT_EQ(iso.spec(), zero.spec());
    EXPECT_EQ(iso.multipliers(16), zero.multipliers(16));
}

// A ray that ends at the source (Tvp = Tsv) sees the scattering angles
// 0..pi/2 of the core; short of it the kernel is bounded; as Tvp -> 0 the
// segment at the viewer scatters by gamma itself: K / Tvp -> e^-Tsv p(gamma).
TEST(HgPhase, DepthCoreAndShortSegmentLimit) {
    for (double g : {-0.5, 0.85}) {
        std::vector<double> breaks{0.0, kPi / 2};
        for (double s = 1e-4; s < kPi / 2; s *= 1.5) breaks.push_back(s);
        const double half = test::integrate_panels([g](double th) { return test::henyey_greenstein(g, std::cos(th)); }, breaks);
        EXPECT_NEAR(psf_hg_core_at_depth(1.0, 1.0, g) / (std::exp(-1.0) * half), 1.0, 1e-12) << g;
        EXPECT_NEAR(1e-9 * psf_hg_depth(1e-9, 1.0, 1.0, g) / psf_hg_core_at_depth(1.0, 1.0, g), 1.0, 1e-5) << g;
        EXPECT_EQ(psf_hg_core_at_depth(1.0, 0.5, g), 0.0);
        for (double gamma : {1e-3, 0.5, 2.0}) {
            const double limit = std::exp(-2.0) * test::henyey_greenstein(g, std::cos(gamma));
            EXPECT_NEAR(psf_hg_depth(gamma, 2.0, 1e-8, g) / 1e-8, limit, 1e-6 * limit) << g << " " << gamma;
            const ZonalKernel at_viewer = runtime_basis_kernel(2.0, 0.0, g);
            EXPECT_NEAR(at_viewer.value(gamma), test::henyey_greenstein(g, std::cos(gamma)), 1e-15);
        }
        const std::vector<double> lambda = runtime_basis_kernel(2.0, 0.0, g).multipliers(5);  // HG's Legendre moments are g^l
        for (int l = 0; l <= 5; ++l) EXPECT_NEAR(lambda[l], std::pow(g, l), 1e-15);
    }
}

// The point-light glow table (core/hg_glow.h) against the ratio of the two
// kernels themselves, off its nodes: measured worst 1.7e-3 (g = -0.5, Tsv 60).
TEST(HgPhase, GlowTableIsTheKernelsRatio) {
    for (double g : {-0.5, 0.85, 0.95}) {
        const HgGlowTable table(g);
        double worst = 0.0;
        for (double tsv = 0.003; tsv < 60.0; tsv *= 1.37)
            for (double gamma = 1e-4; gamma < kPi; gamma *= 1.29) {
                const double exact = psf_hg(gamma, tsv, g) / psf_exact(gamma, tsv);
                worst = std::max(worst, std::abs(table.ratio(tsv, gamma) / exact - 1.0));
            }
        EXPECT_LT(worst, 3e-3) << g;
        // At gamma = 0 the cores' ratio, 2 E(c) / (pi (1 - g)).
        EXPECT_NEAR(table.ratio(1.0, 0.0), psf_hg_core(1.0, g) / (std::exp(-1.0) / 4.0), 1e-6);
    }
    EXPECT_THROW(HgGlowTable(1.0), Error);
}

// The surfaces' airlight (eq. 15-18) in a forward-scattering medium: the G0
// and Gn tables of the HG PSF (Funk-Hecke with its multipliers) against the
// lobe integrated over the sphere by brute force, as tests/test_surface.cpp
// does for the isotropic tables, with La the isotropic reference glow times
// psf_hg / psf_exact (both checked against eq. 5); within 1 %. And at
// g -> 0 the HG path gives the isotropic tables (through F): measured 1.2e-7.
TEST(HgPhase, SurfaceTablesAreTheHgLobeIntegral) {
    const double g = 0.85, dsp = 5.0;
    auto brute = [&](double beta, double theta, double n) {
        const double tsp = beta * dsp;
        return test::lobe_airlight_brute([&](double x) { return airlight_reference({x, dsp, INFINITY, beta}) * psf_hg(x, tsp, g) / psf_exact(x, tsp); }, theta, n,
                                         96, 720);
    };
    const SurfaceTables tables(20.0, 64, 128, 20.0, g);
    for (double tsp : {0.7, 3.0})
        for (double theta : {0.0, 1.1}) {
            const double beta = tsp / dsp;
            const SurfacePoint diffuse{dsp, beta, 1.0, theta, 0.0, 1.0, 0.0}, specular{dsp, beta, 1.0, kPi / 2, theta, 0.0, 1.0};
            EXPECT_NEAR(surface_radiance(diffuse, tables).diffuse_airlight / brute(beta, theta, 1.0), 1.0, 0.01) << tsp << " " << theta;
            EXPECT_NEAR(surface_radiance(specular, tables).specular_airlight / brute(beta, theta, 20.0), 1.0, 0.01) << tsp << " " << theta;
        }
    const SurfaceTables iso(20.0, 16, 32), near_zero(20.0, 16, 32, 20.0, 1e-12);
    for (size_t k = 0; k < iso.g0_samples().size(); ++k) {
        EXPECT_NEAR(near_zero.g0_samples()[k], iso.g0_samples()[k], 1e-6 * iso.g0_samples()[k] + 1e-12) << k;
        EXPECT_NEAR(near_zero.gn_samples()[k], iso.gn_samples()[k], 1e-6 * iso.gn_samples()[k] + 1e-12) << k;
    }
}
