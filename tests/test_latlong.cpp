// Pixel-cell integrals of the lat-long grid (src/core/latlong.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "core/kernel.h"
#include "pixel/direct.h"
#include "core/latlong.h"

using namespace fogmap;

namespace {
constexpr double kPi = std::numbers::pi;

// integral over the cell of max(n . omega, 0) by the midpoint rule on an
// m x m grid in (u, lon), where d omega = du dlon: error O(1/m^2) of the
// cell's integral, about 1e-6 at m = 1000.
double brute_clamped_cosine(const Vec3& n, const Cell& c, int m = 3000) {
    double sum = 0;
    for (int i = 0; i < m; ++i) {
        const double u = c.u0 + (i + 0.5) * (c.u1 - c.u0) / m, r = std::sqrt(1 - u * u);
        for (int j = 0; j < m; ++j) {
            const double l = c.lon0 + (j + 0.5) * (c.lon1 - c.lon0) / m;
            sum += std::max(0.0, n.x * std::sin(l) * r + n.y * u + n.z * std::cos(l) * r);
        }
    }
    return sum * (c.u1 - c.u0) * (c.lon1 - c.lon0) / (static_cast<double>(m) * m);
}
}  // namespace

// Cells the horizon of n crosses, on grids of 16 to 1024 rows, and cells
// where the horizon's extreme latitude (a square-root edge) falls inside:
// the semi-analytic integral against the brute-force one, within 2e-6 of the
// cell's solid angle (the lit part's scale).
TEST(LatLong, ClampedCosineOverCellsTheHorizonCrosses) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u01(0, 1);
    int crossed = 0, tangent = 0;
    for (int h : {16, 64, 256, 1024}) {
        const LatLongGrid g{2 * h, h};
        for (int trial = 0, here = 0; trial < 400 && here < 25; ++trial) {
            const int x = static_cast<int>(u01(rng) * 2 * h), y = static_cast<int>(u01(rng) * h);
            const Cell c = pixel_cell(g, x, y);
            // A normal whose horizon passes through the cell: perpendicular to a point in it.
            const Vec3 p = g.centre(x, y);
            Vec3 t{-p.z, 0.3 * u01(rng), p.x};
            const double a = 2 * kPi * u01(rng);
            Vec3 n{std::cos(a) * t.x + std::sin(a) * (p.y * t.z - p.z * t.y), std::cos(a) * t.y + std::sin(a) * (p.z * t.x - p.x * t.z),
                   std::cos(a) * t.z + std::sin(a) * (p.x * t.y - p.y * t.x)};
            const double len = std::sqrt(dot(n, n));
            if (len < 1e-3) continue;
            n = {n.x / len, n.y / len, n.z / len};
            const double got = cell_clamped_cosine(n, c), want = brute_clamped_cosine(n, c, h >= 64 ? 1000 : 2000);
            const double solid = (c.u1 - c.u0) * (c.lon1 - c.lon0);
            EXPECT_NEAR(got, want, 2e-6 * solid) << "h " << h << " cell " << x << "," << y;
            ++crossed, ++here;
        }
        // The horizon of n touches latitude u = +-R inside the cell: n tilted so
        // that R = |(n_x, n_z)| is the cell's middle u.
        const Cell c = pixel_cell(g, h / 2, h / 5);
        const double um = 0.5 * (c.u0 + c.u1), ny = std::sqrt(1 - um * um);
        for (double lon : {0.5 * (c.lon0 + c.lon1), c.lon0 + 0.1 * (c.lon1 - c.lon0)}) {
            // Horizon's highest point at longitude lon: n = (-sin lon ny', ..): choose n with
            // n_y = ny and its horizontal part opposite lon, so the top of the horizon lies at lon.
            const Vec3 n{-std::sin(lon) * um, ny, -std::cos(lon) * um};
            const double got = cell_clamped_cosine(n, c), want = brute_clamped_cosine(n, c);
            EXPECT_NEAR(got, want, 2e-6 * (c.u1 - c.u0) * (c.lon1 - c.lon0)) << "tangent, h " << h;
            ++tangent;
        }
    }
    EXPECT_EQ(crossed, 100);
    EXPECT_EQ(tangent, 8);
}

// The horizon rule for a smooth factor g times the clamped cosine
// (cell_clamped_lobe, GGX's N D(gamma/2) over cos gamma): with g = 1 it is
// the clamped cosine, whose integral along each latitude line is in closed
// form (cell_clamped_cosine, itself held to the brute force above), within
// 1e-7 (4 x 4) and 1e-10 (8 x 8) of the cell's solid angle times its size;
// with GGX's g at roughness 0.106-1, the 4 x 4 rule the
// engine's direction filter takes is within 1e-5 of the 8 x 8 rule's value
// (the budget each of its cell rules keeps; measured worst 9.5e-7 at 64
// rows, 1.5e-9 from 512), and the 8 x 8 rule within 2e-6 of the cell of a
// midpoint brute force on 1000 x 1000 points.
TEST(LatLong, ClampedLobeRulesOverCellsTheHorizonCrosses) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u01(0, 1);
    int cells = 0;
    double worst[2] = {0, 0};
    for (int h : {64, 256, 1024}) {
        const LatLongGrid g{2 * h, h};
        for (double roughness : {0.106, 0.225, 0.55, 1.0}) {
            const ZonalKernel ggx = ggx_kernel(roughness);
            auto factor = [&](double t) { return ggx.value(std::acos(std::clamp(t, 1e-12, 1.0))) / std::max(t, 1e-12); };
            for (int here = 0; here < 12;) {
                const int x = static_cast<int>(u01(rng) * 2 * h), y = static_cast<int>(u01(rng) * h);
                const Cell c = pixel_cell(g, x, y);
                const Vec3 p = g.centre(x, y);
                // A direction whose horizon passes through the cell: perpendicular to p, tilted by up to a row.
                Vec3 t{-p.z, 0.3 * u01(rng) - 0.15, p.x};
                const double tilt = (2 * u01(rng) - 1) * kPi / h, len = std::sqrt(dot(t, t));
                Vec3 n{t.x / len * std::cos(tilt) + p.x * std::sin(tilt), t.y / len * std::cos(tilt) + p.y * std::sin(tilt),
                       t.z / len * std::cos(tilt) + p.z * std::sin(tilt)};
                const double ln = std::sqrt(dot(n, n));
                n = {n.x / ln, n.y / ln, n.z / ln};
                const double solid = (c.u1 - c.u0) * (c.lon1 - c.lon0);
                const double cosine = cell_clamped_cosine(n, c);
                // The scale: the cell's solid angle times its angular size (the largest clamped cosine on a cell the horizon crosses).
                const double scale = solid * kPi / h;
                for (int points : {4, 8}) {
                    const double e = std::abs(cell_clamped_lobe(n, c, [](double) { return 1.0; }, points) - cosine) / scale;
                    worst[points == 8] = std::max(worst[points == 8], e);
                }
                const double w8 = cell_clamped_lobe(n, c, factor, 8), w4 = cell_clamped_lobe(n, c, factor, 4);
                if (!(w8 > 0.0)) continue;
                EXPECT_NEAR(w4, w8, 1e-5 * w8) << "h " << h << " roughness " << roughness;
                if (here == 0) {
                    double brute = 0.0;
                    const int m = 1000;
                    for (int i = 0; i < m; ++i) {
                        const double u = c.u0 + (i + 0.5) * (c.u1 - c.u0) / m, r = std::sqrt(1 - u * u);
                        for (int j = 0; j < m; ++j) {
                            const double l = c.lon0 + (j + 0.5) * (c.lon1 - c.lon0) / m;
                            const double cosine = n.x * std::sin(l) * r + n.y * u + n.z * std::cos(l) * r;
                            if (cosine > 0.0) brute += factor(cosine) * cosine;
                        }
                    }
                    brute *= solid / (static_cast<double>(m) * m);
                    EXPECT_NEAR(w8, brute, 2e-6 * factor(0.0) * solid) << "h " << h << " roughness " << roughness;
                }
                ++here, ++cells;
            }
        }
    }
    EXPECT_EQ(cells, 144);
    EXPECT_LT(worst[0], 1e-7);   // measured 1.3e-8
    EXPECT_LT(worst[1], 1e-10);  // measured 8.3e-12
}

// Over a cell wholly above the horizon the clamped cosine is linear:
// n . (integral of omega), in closed form; wholly below it is 0.
TEST(LatLong, ClampedCosineAwayFromTheHorizon) {
    const LatLongGrid g{64, 32};
    const Cell c = pixel_cell(g, 10, 7);
    const Vec3 p = g.centre(10, 7), m = cell_vector_integral(c);
    EXPECT_NEAR(cell_clamped_cosine(p, c), dot(p, m), 1e-14);
    EXPECT_EQ(cell_clamped_cosine({-p.x, -p.y, -p.z}, c), 0.0);
    // And the kernels that are multiples of it use it.
    EXPECT_NEAR(cell_integral(cosine_kernel(), p, c), dot(p, m), 1e-14);
    EXPECT_NEAR(cell_integral(phong_kernel(1.0), p, c), dot(p, m) / kPi, 1e-14);
}

// integral over the cell of K(angle(o, omega)) d omega for a cell that does
// not hold o: 48 x 48 sub-cells of a 4x4 Gauss rule each, in (t, lon) with
// u = 1 - t^2 (or t^2 - 1) in a pole's row, whose cos(latitude) has a
// square-root end there, and in (u, lon) elsewhere: sub-cells 1/48 of the
// cell, for cells at least half a pixel from o (96 gives the test's worst
// figures unchanged).
double brute_cell(const ZonalKernel& k, const Vec3& o, const Cell& c) {
    constexpr double x[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
    constexpr double w[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
    const int m = 48;
    const bool north = c.u1 >= 1.0, south = c.u0 <= -1.0;
    const double a = north ? 0.0 : south ? std::sqrt(1.0 - (-c.u1)) : c.u0;
    const double b = north ? std::sqrt(1.0 - c.u0) : south ? 0.0 : c.u1;
    double sum = 0.0;
    for (int i = 0; i < m; ++i)
        for (int gi = 0; gi < 4; ++gi) {
            const double v = a + (b - a) * (i + 0.5 + 0.5 * x[gi]) / m;
            double u = v, jac = 1.0;
            if (north) u = 1.0 - v * v, jac = 2.0 * v;
            if (south) u = v * v - 1.0, jac = 2.0 * v;
            for (int j = 0; j < m; ++j)
                for (int gj = 0; gj < 4; ++gj) {
                    const double lon = c.lon0 + (c.lon1 - c.lon0) * (j + 0.5 + 0.5 * x[gj]) / m;
                    sum += w[gi] * w[gj] * jac * k.value(angle_between(o, cell_point(u, lon)));
                }
        }
    return sum * std::abs(b - a) * (c.lon1 - c.lon0) / (4.0 * m * m);
}

// brute_cell for a bounded kernel over the cell that holds o, `levels`
// times finer in the quarters that hold o (a peak narrower than the
// sub-cells: 48 x 2^6 of them across a pixel), where cell_integral's 2x2
// Gauss misses the cusp of K(angle) at o by up to 1e-4 of the weight.
double brute_cell_around(const ZonalKernel& k, const Vec3& o, const Cell& c, int levels) {
    if (levels == 0) return brute_cell(k, o, c);
    const double uo = o.y, lo = std::atan2(o.x, o.z);
    const double um = 0.5 * (c.u0 + c.u1), lm = 0.5 * (c.lon0 + c.lon1);
    double sum = 0.0;
    for (const Cell& q : {Cell{c.u0, um, c.lon0, lm}, Cell{c.u0, um, lm, c.lon1}, Cell{um, c.u1, c.lon0, lm}, Cell{um, c.u1, lm, c.lon1}}) {
        const double half_lon = 0.5 * std::abs(q.lon1 - q.lon0), off = std::remainder(lo - 0.5 * (q.lon0 + q.lon1), 2.0 * kPi);
        const bool holds = uo >= std::min(q.u0, q.u1) && uo <= std::max(q.u0, q.u1) && std::abs(off) <= half_lon;
        sum += holds ? brute_cell_around(k, o, q, levels - 1) : brute_cell(k, o, q);
    }
    return sum;
}

// The stencil's shared-geometry rules (src/pixel/direct.cpp, FastStencil: a
// Duffy map in the cell that holds the output centre, quartered 4x4 Gauss
// next to it, fixed 3x3 and 4x4 rules beyond) against independent
// quadratures. One bright pixel at a time, in the rows at a pole (cells up
// to 160 times longer than wide) and at mid-latitude: each output pixel
// within the stencil's radius is that pixel's weight. Measured worst:
// 4.6e-6 of the weight, one row from a pole (1e-5 allowed; the split
// method's bound is 1e-3 of the output). cell_integral, the library's
// general rule, places its nodes in u and is 5e-4 off in a pole's row; it
// is the reference only for the holding cell away from the poles' rows,
// where its refinement reaches 2^-16 of a pixel.
// The worst |stencil weight - independent quadrature| / weight of `kernel`
// over the sources below, at 64x32 and 512x256 (see the test after it);
// one in `far_sample` of the pixels beyond 1.5 px is checked at 256 rows.
double worst_stencil_weight(const ZonalKernel& kernel, const char* label, int far_sample = 17) {
    double worst_all = 0.0;
    for (const auto& [w, h] : {std::pair{64, 32}, std::pair{512, 256}}) {
        const LatLongGrid g{w, h};
        NearField near;
        near.radius = 6.5 * kPi / h;
        for (const auto& [sx, sy] : {std::pair{5, 0}, std::pair{w / 3, 1}, std::pair{w / 2, h - 1}, std::pair{7, h / 3}}) {
            Image one{w, h, PixelBuffer(3 * static_cast<size_t>(w) * h, 0.0f)};
            one.rgb[3 * (static_cast<size_t>(sy) * w + sx)] = 1.0f;
            const Image out = stencil_convolve(one, kernel, near);
            const Cell cell = pixel_cell(g, sx, sy);
            double worst = 0.0;
            int checked = 0;
            for (int y = std::max(0, sy - 3); y <= std::min(h - 1, sy + 3); ++y)
                for (int x = 0; x < w; ++x) {
                    const Vec3 o = g.centre(x, y);
                    const double d = angle_between(o, g.centre(sx, sy));
                    const bool holding = x == sx && y == sy;
                    // The holding cell, a third of the pixels within 1.5 px
                    // (a pole's rows hold hundreds), a sample of the rest.
                    if (d > near.radius || (!holding && (x + 3 * y) % (d <= 1.5 * kPi / h ? 3 : h > 64 ? far_sample : 17) != 0)) continue;
                    if (holding && (sy == 0 || sy == h - 1)) continue;
                    // The sub-cells' reach: the pole row's neighbours lie 0.006 px apart at 512.
                    if (!holding && d < 0.5 * kPi / h) continue;
                    const double expected = !holding ? brute_cell(kernel, o, cell) : kernel.features().core > 0.0 ? cell_integral(kernel, o, cell)
                                                                                                           : brute_cell_around(kernel, o, cell, 6);
                    const double got = out.rgb[3 * (static_cast<size_t>(y) * w + x)];
                    worst = std::max(worst, std::abs(got - expected) / expected);
                    ++checked;
                }
            EXPECT_GE(checked, 8) << label << " " << w << "x" << h << " source " << sx << "," << sy;
            std::printf("%s %dx%d source (%d, %d): %d weights, worst %.2g\n", label, w, h, sx, sy, checked, worst);
            worst_all = std::max(worst_all, worst);
        }
    }
    return worst_all;
}

TEST(LatLong, StencilWeightsMatchIndependentQuadrature) {
    EXPECT_LT(worst_stencil_weight(psf_kernel(0.5), "psf:tsv=0.5"), 1e-5);
}

// The same rules for peaks whose tails fall as a power of gamma
// (KernelFeatures::power_law): the airlight in front of a surface, whose
// peak is (Tsv - Tvp) / Tsv wide, from half the sphere to a thousandth of
// a pixel at 32 rows, and the HG phase's forward lobe (the PSF's and that
// of a ray stopping short of the source). References as for the PSF, the
// holding cell's by brute_cell_around (levels 6, 9 and 14 agree to 9
// digits). 1e-5 of the weight as for the PSF (measured worst 1.2e-7 for
// peaks down to 1/200 of a pixel), except the peak of 1e-4 rad at 64x32,
// 2.1e-5 off in the holding cell next to a pole's row (5e-5 allowed; the
// general rule these kernels took before was 6.8e-3 off there, and 1.4e-4
// at mid-latitude, where the fixed rules are within 1.2e-7).
TEST(LatLong, StencilWeightsOfPowerLawPeaksMatchIndependentQuadrature) {
    for (const auto& [tsv, tvp] : {std::pair{10.0, 5.3}, std::pair{0.5, 0.45}, std::pair{10.0, 9.98}, std::pair{10.0, 9.999}}) {
        const ZonalKernel k = depth_kernel(tsv, tvp);
        ASSERT_TRUE(k.features().power_law);
        EXPECT_LT(worst_stencil_weight(k, k.spec().c_str(), 67), tvp == 9.999 ? 5e-5 : 1e-5);
    }
    for (const ZonalKernel& k : {psf_hg_kernel(0.5, 0.85), depth_kernel(2.0, 1.9, 0.95)}) EXPECT_LT(worst_stencil_weight(k, k.spec().c_str(), 67), 1e-5);
}
