// The kernel registry and the kernels only it defines (the vMF lobe).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/kernel.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

// Brute force: 2 pi integral_0^b K(g) P_l(cos g) sin g dg by composite
// 8-point Gauss-Legendre on `panels` equal panels, P_l by its three-term
// recurrence; b covers the lobe (K < 1e-40 of its peak beyond it).
std::vector<double> brute_multipliers(const ZonalKernel& k, int lmax, double b, int panels) {
    static const double x[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                                0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
    static const double w[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                                0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
    std::vector<double> out(lmax + 1, 0.0);
    const double h = b / panels;
    for (int p = 0; p < panels; ++p)
        for (int i = 0; i < 8; ++i) {
            const double g = (p + 0.5 + 0.5 * x[i]) * h, c = std::cos(g), f = 2.0 * kPi * k.value(g) * std::sin(g) * 0.5 * h * w[i];
            double p0 = 1.0, p1 = c;
            for (int l = 0; l <= lmax; ++l) {
                out[l] += f * p0;
                const double p2 = ((2.0 * l + 3.0) * c * p1 - (l + 1.0) * p0) / (l + 2.0);  // P_(l+2)
                p0 = p1, p1 = p2;
            }
        }
    return out;
}

TEST(Kernels, EveryRegistryEntryBuildsFromItsSpecAndRoundTrips) {
    for (const KernelInfo& info : kernel_registry()) {
        std::string spec = info.name;
        // 0.5 lies in every parameter's range (ggx's roughness is at most 1).
        for (size_t i = 0; i < info.params.size(); ++i) spec += (i ? "," : ":") + info.params[i].name + "=0.5";
        const ZonalKernel k = make_kernel(spec);
        EXPECT_EQ(k.name(), info.name);
        EXPECT_EQ(make_kernel(k.spec()).spec(), k.spec()) << spec;
        const std::vector<double> lambda = k.multipliers(8);
        ASSERT_EQ(lambda.size(), 9u);
        for (double v : lambda) EXPECT_TRUE(std::isfinite(v)) << spec;
        EXPECT_GT(k.value(0.3), 0.0) << spec;
    }
    EXPECT_THROW(make_kernel("vmf"), Error);             // its parameter is required
    EXPECT_THROW(make_kernel("vmf:kappa=-1"), Error);    // out of range
    EXPECT_THROW(make_kernel("vmf:kappa=1,s=2"), Error); // no such parameter
    EXPECT_THROW(make_kernel("box"), Error);
}

// Lambda_l = I_(l+1/2)(kappa) / I_(1/2)(kappa) against brute force, from the
// uniform limit to a lobe of 0.003 rad. Tolerance 1e-9 of Lambda_0 (the
// brute force's own error is ~1e-13 with these panels).
TEST(Kernels, VmfMultipliersMatchBruteForce) {
    for (double kappa : {0.0, 1e-3, 0.5, 10.0, 300.0, 1e5}) {
        const ZonalKernel k = vmf_kernel(kappa);
        const int lmax = 96;
        const double b = kappa > 200.0 ? std::min(kPi, 14.0 / std::sqrt(kappa)) : kPi;
        const std::vector<double> closed = k.multipliers(lmax), brute = brute_multipliers(k, lmax, b, 4000);
        EXPECT_NEAR(brute[0], 1.0, 1e-10) << "kappa " << kappa << ": integral K d omega";
        for (int l = 0; l <= lmax; ++l) EXPECT_NEAR(closed[l], brute[l], 1e-9) << "kappa " << kappa << " l " << l;
    }
}

// For kappa >> l the lobe is a Gaussian of variance 1/kappa and Lambda_l ->
// e^(-l(l+1)/(2 kappa)) (the heat kernel on the sphere), to O(l^2/kappa^2).
TEST(Kernels, VmfNarrowLimitIsTheHeatKernel) {
    const double kappa = 1e7;
    const std::vector<double> lambda = vmf_kernel(kappa).multipliers(200);
    for (int l = 0; l <= 200; ++l) EXPECT_NEAR(lambda[l], std::exp(-l * (l + 1.0) / (2.0 * kappa)), 1e-6) << l;
    // And it decays, never below 0, never NaN, at bands far beyond the lobe.
    const std::vector<double> wide = vmf_kernel(50.0).multipliers(2000);
    for (int l = 1; l <= 2000; ++l) {
        ASSERT_TRUE(wide[l] >= 0.0 && wide[l] <= wide[l - 1]) << l;
    }
    EXPECT_EQ(vmf_kernel(0.0).multipliers(3), (std::vector<double>{1.0, 0.0, 0.0, 0.0}));
    EXPECT_NEAR(vmf_kernel(0.0).value(2.0), 1.0 / (4.0 * kPi), 1e-15);
}

}  // namespace
}  // namespace fogmap
