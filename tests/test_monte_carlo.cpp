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
