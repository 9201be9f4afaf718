// The Monte Carlo photon tracer (src/reference/photon_tracer.h) against the
// kernels: its direct order is e^-Tsv, its first order the exact PSF's
// multipliers (isotropic, eq. 20, and HG, docs/design.md section 19), within
// 4 sigma and the shell's O(delta^2) bias. The tracer shares no code with
// either, so this checks the single-scattering kernels by a different
// method, and the tracer for the higher orders it will check next.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/kernel.h"
#include "reference/photon_tracer.h"
#include "reference.h"

using namespace fogmap;

TEST(MonteCarlo, DirectAndSingleScatteringAreTheKernels) {
    for (double g : {0.0, 0.85})
        for (double tsv : {0.5, 2.0}) {
            reference::PhotonTracerOptions o;
            o.tsv = tsv;
            o.g = g;
            o.lmax = 8;
            o.max_order = 1;
            o.walks = 200000;
            o.seed = 7;
            const reference::OrderMultipliers mc = reference::trace_orders(o);
            // Order 0: the pencil's own flight, e^-T over the shell.
            for (int l = 0; l <= o.lmax; ++l) EXPECT_NEAR(mc.mean[0][l] / std::exp(-tsv), 1.0, 1e-4) << l;
            const std::vector<double> psf = psf_hg_kernel(tsv, g).multipliers(o.lmax);
            for (int l = 0; l <= o.lmax; ++l) {
                const double sigma = mc.sigma[1][l];
                std::printf("  g %g Tsv %g l %d: MC %.5f +- %.5f, kernel %.5f\n", g, tsv, l, mc.mean[1][l], sigma, psf[l]);
                EXPECT_LT(sigma, 0.01 * psf[0]) << "too few walks to test";
                EXPECT_NEAR(mc.mean[1][l], psf[l], 4.0 * sigma + 1e-4 * psf[0]) << "g " << g << " Tsv " << tsv << " l " << l;
            }
        }
}

// The ball of fog out to the environment (Geometry::Ball), the other model
// an all-orders kernel may take: its direct order is e^-Tsv; its isotropic
// single scattering Lambda_0 is the mean over directions of the light that
// reaches each point of the view ray unscattered from the sphere,
//     integral_0^T e^-t (1/2) integral_-1^1 e^-s(t, mu) dmu dt,
//     s = -t mu + sqrt(T^2 - t^2 (1 - mu^2)),
// by 2-D Gauss (tests/reference.h); and at albedo 1 every walk's light adds up to the
// map's: e^-T + sum of the orders' Lambda_0 = 1 (the white furnace).
TEST(MonteCarlo, BallOfFogIsAWhiteFurnace) {
    for (double tsv : {0.5, 2.0}) {
        reference::PhotonTracerOptions o;
        o.geometry = reference::Geometry::Ball;
        o.tsv = tsv;
        o.lmax = 2;
        o.max_order = 60;
        o.walks = 20000;
        const reference::OrderMultipliers mc = reference::trace_orders(o);
        EXPECT_NEAR(mc.mean[0][0], std::exp(-tsv), 1e-12);
        double total = 0.0;
        for (const auto& order : mc.mean) total += order[0];
        // What 60 orders leave in flight: 1.9e-9 at Tsv 2.
        EXPECT_NEAR(total, 1.0, 1e-7) << tsv;
        const double single = test::ball_single_scattering(tsv, 0.0);
        std::printf("  ball Tsv %g: single %.5f +- %.5f, quadrature %.5f (the paper's PSF: %.5f)\n", tsv, mc.mean[1][0], mc.sigma[1][0], single,
                    psf_kernel(tsv).multipliers(0)[0]);
        EXPECT_NEAR(mc.mean[1][0], single, 4.0 * mc.sigma[1][0]) << tsv;
    }
}
