#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/airlight.h"
#include "core/surface.h"
#include "reference.h"

using namespace fogmap;
using fogmap::test::kPi;

// Eq. 15 by brute force (tests/reference.h), La from the reference: n = 1
// around the normal is Lambertian with kd = 1, n > 1 around the reflected
// direction Phong with ks = 1.
static double lpa_brute(double dsp, double beta, double theta, double n) {
    return test::lobe_airlight_brute([&](double g) { return airlight_reference({g, dsp, std::numeric_limits<double>::infinity(), beta}); }, theta, n);
}

// Table-based Lp,a within 1% of brute force for Tsp in [0.05, 10],
// theta in [0, pi/2], n in {1, 10, 20, 100}.
TEST(Surface, TableAirlightMatchesBruteForceHemisphere) {
    for (double n : {1.0, 10.0, 20.0, 100.0}) {
        const SurfaceTables tables(n);
        for (double tsp : {0.05, 0.7, 3.0, 10.0})
            for (double theta : {0.0, 0.4, 1.1, kPi / 2}) {
                const double dsp = 5.0, beta = tsp / dsp;
                SurfacePoint diffuse{dsp, beta, 1.0, theta, 0.0, 1.0, 0.0};
                SurfacePoint specular{dsp, beta, 1.0, kPi / 2, theta, 0.0, 1.0};
                if (n == 10.0) {
                    const double ref = lpa_brute(dsp, beta, theta, 1.0);
                    EXPECT_NEAR(surface_radiance(diffuse, tables).diffuse_airlight / ref, 1.0, 0.01) << tsp << " " << theta;
                }
                const double ref = lpa_brute(dsp, beta, theta, n);
                EXPECT_NEAR(surface_radiance(specular, tables).specular_airlight / ref, 1.0, 0.01) << n << " " << tsp << " " << theta;
            }
    }
}

// The direct terms are eq. 14: I0 kd e^-Tsp cos / Dsp^2; beta = 0 leaves
// exactly the clear-day shading.
TEST(Surface, DirectTermsAndClearDay) {
    const SurfaceTables tables(20.0, 16, 16);
    SurfacePoint p{4.0, 0.0, 30000.0, 0.5, 0.2, 0.3, 0.6};
    const auto r = surface_radiance(p, tables);
    EXPECT_DOUBLE_EQ(r.diffuse_direct, 30000.0 * 0.3 * std::cos(0.5) / 16.0);
    EXPECT_DOUBLE_EQ(r.specular_direct, 30000.0 * 0.6 * std::pow(std::cos(0.2), 20.0) / 16.0);
    EXPECT_EQ(r.diffuse_airlight, 0.0);
    EXPECT_EQ(r.specular_airlight, 0.0);
    p.beta = 0.5;
    const auto fog = surface_radiance(p, tables);
    EXPECT_NEAR(fog.diffuse_direct, r.diffuse_direct * std::exp(-2.0), 1e-9);
    EXPECT_GT(fog.diffuse_airlight, 0.0);
}

TEST(Surface, HardCasesFiniteAndNonNegative) {
    const SurfaceTables tables(100.0, 32, 32);
    for (double tsp : {0.0, 1e-6, 0.05, 10.0, 50.0, 500.0})
        for (double theta : {0.0, 1.0, kPi / 2, 2.5, kPi}) {
            EXPECT_TRUE(std::isfinite(tables.g0(tsp, theta)) && tables.g0(tsp, theta) >= 0);
            EXPECT_TRUE(std::isfinite(tables.gn(tsp, theta)) && tables.gn(tsp, theta) >= 0);
        }
}
