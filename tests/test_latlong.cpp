// Pixel-cell integrals of the lat-long grid (src/core/latlong.h).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/kernel.h"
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
