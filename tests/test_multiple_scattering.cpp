// The higher scattering orders (core/multiple_scattering.h, docs/design.md
// section 20) against references that share no code with them: the white
// furnace with single scattering by 2-D quadrature, and the photon tracer
// of src/reference (another estimator, another random stream).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/kernel.h"
#include "core/multiple_scattering.h"
#include "core/parallel.h"
#include "reference.h"
#include "reference/photon_tracer.h"

using namespace fogmap;

namespace {
constexpr double kPi = std::numbers::pi;

HigherOrderMultipliers walk(double tsv, double g, double albedo) {
    HigherOrderOptions o;
    o.tsv = tsv, o.g = g, o.albedo = albedo;
    return higher_order_multipliers(o, psf_hg_kernel(tsv, g, albedo).multipliers(0)[0]);
}

}  // namespace

// At albedo 1 the ball is a white furnace: a uniform map of radiance 1 gives
// radiance 1, so e^-T + single + higher Lambda_0 = 1 and the higher orders'
// Lambda_0 is 1 - e^-T - single, single by quadrature (tests/reference.h). Tolerance: four
// of the walk's standard errors of Lambda_0, plus the fit's own error.
TEST(HigherOrders, WhiteFurnaceFixesLambda0) {
    for (double g : {0.0, 0.85})
        for (double tsv : {0.1, 0.5, 2.0}) {
            const HigherOrderMultipliers h = walk(tsv, g, 1.0);
            const double expected = -std::expm1(-tsv) - test::ball_single_scattering(tsv, g);
            std::printf("  g %g Tsv %g: higher Lambda_0 %.6f (walked %.6f +- %.1e), furnace %.6f, %lld walks, %.3f s\n", g, tsv, h.multiplier(0), h.lambda[0],
                        h.sigma[0], expected, h.walks, h.seconds);
            EXPECT_NEAR(h.multiplier(0), expected, 4.0 * h.sigma[0] + 1e-4 * h.scale) << "g " << g << " Tsv " << tsv;
        }
}

// The walk is the same at any thread count (counter-based streams, batch sums
// added in batch order).
TEST(HigherOrders, IdenticalAtAnyThreadCount) {
    const int before = thread_count();
    set_thread_count(1);
    const HigherOrderMultipliers one = walk(1.0, 0.5, 0.9);
    set_thread_count(2);
    const HigherOrderMultipliers two = walk(1.0, 0.5, 0.9);
    set_thread_count(before);
    EXPECT_EQ(one.lambda, two.lambda);
    EXPECT_EQ(one.lobe_weight, two.lobe_weight);
}

// The kernel is finite and positive at every angle, and is its multipliers:
// K(gamma) against sum_l (2l+1)/(4 pi) Lambda_l P_l to the band where they
// fall below 1e-13 of Lambda_0 (Funk-Hecke), to 1e-7 of the kernel's peak
// (the recurrence's rounding over thousands of bands). Hard cases:
// a vanishing medium, strong back and forward scattering, thick fog that
// absorbs, and nothing scattering at all.
TEST(HigherOrders, KernelIsPositiveAndItsMultipliers) {
    struct Case {
        double tsv, g, albedo;
    };
    for (const Case c : {Case{1e-3, 0.0, 1.0}, Case{0.1, 0.95, 1.0}, Case{0.5, -0.5, 1.0}, Case{3.0, 0.85, 0.8}, Case{50.0, 0.5, 0.1}, Case{2.0, 0.0, 0.0}}) {
        const HigherOrderMultipliers h = walk(c.tsv, c.g, c.albedo);
        const int band = std::min(4000, h.band_for(h.scale > 0 ? 1e-13 * h.multiplier(0) / h.scale : 0.0));
        const std::vector<double> lambda = h.multipliers(band);
        const double peak = h.value(0.0);
        for (double gamma : {0.0, 1e-4, 0.01, 0.1, 0.5, 1.0, 2.0, 3.0, kPi}) {
            const double k = h.value(gamma);
            EXPECT_TRUE(std::isfinite(k) && k >= 0.0) << c.tsv << " " << c.g << " " << gamma << " " << k;
            if (c.albedo == 0.0) {
                EXPECT_EQ(k, 0.0);
                continue;
            }
            double sum = 0.0, p0 = 1.0, p1 = std::cos(gamma);
            for (int l = 0; l <= band; ++l) {
                const double pl = l == 0 ? 1.0 : l == 1 ? p1 : ((2.0 * l - 1) * std::cos(gamma) * p1 - (l - 1.0) * p0) / l;
                if (l >= 2) p0 = p1, p1 = pl;
                sum += (2 * l + 1) / (4 * kPi) * lambda[l] * pl;
            }
            EXPECT_NEAR(k, sum, 1e-7 * peak) << c.tsv << " " << c.g << " " << gamma;
        }
    }
}

// The multipliers against the photon tracer's orders 2..400 in the same
// ball (tests/reference: forced collisions from an unstratified pencil, its
// own Mersenne Twister stream), with its walks sized so its sigma <= 1e-3
// Lambda_0 of all orders. Four cases of the grid here (the bench's
// orders section runs all of them); every band to 16 within 4 of the two
// estimates' joint sigma plus the fit's error (17 bands each: 3 sigma would
// be crossed by chance).
TEST(HigherOrders, MatchThePhotonTracer) {
    struct Case {
        double tsv, g, albedo;
        long long walks;
    };
    for (const Case c : {Case{0.5, 0.0, 1.0, 60000}, Case{1.0, 0.85, 1.0, 45000}, Case{0.1, 0.95, 1.0, 20000}, Case{1.0, 0.5, 0.8, 40000}}) {
        const HigherOrderMultipliers h = walk(c.tsv, c.g, c.albedo);
        reference::PhotonTracerOptions r;
        r.geometry = reference::Geometry::Ball;
        r.tsv = c.tsv, r.g = c.g, r.albedo = c.albedo;
        r.lmax = 16;
        r.max_order = 400;
        r.walks = c.walks;
        r.seed = 20261223;
        const reference::OrderMultipliers mc = reference::trace_orders(r);
        double worst_z = 0.0, worst_sigma = 0.0;
        for (int l = 0; l <= 16; ++l) {
            const double own = l <= h.lmax ? h.sigma[l] : 0.0;
            const double joint = std::hypot(mc.higher_sigma[l], own) + h.fit_worst * h.scale;
            worst_z = std::max(worst_z, std::abs(h.multiplier(l) - mc.higher_mean[l]) / joint);
            worst_sigma = std::max(worst_sigma, mc.higher_sigma[l] / h.scale);
            EXPECT_NEAR(h.multiplier(l), mc.higher_mean[l], 4.0 * joint) << "Tsv " << c.tsv << " g " << c.g << " albedo " << c.albedo << " l " << l;
        }
        std::printf("  Tsv %g g %g albedo %g: higher Lambda_0 %.5f, worst |difference| %.2f joint sigma, tracer sigma <= %.1e Lambda_0\n", c.tsv, c.g, c.albedo,
                    h.multiplier(0), worst_z, worst_sigma);
        EXPECT_LE(worst_sigma, 1e-3) << c.tsv;
    }
}
