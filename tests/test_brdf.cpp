// Tabulated BRDFs and their effective BRDF in fog (paper section 6.3,
// eq. 23-24): the files, the tables, and S_eff = S conv PSF against the
// core's Lambertian and Phong path (eq. 17-18) and a brute-force integral.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "core/brdf.h"
#include "core/error.h"
#include "core/latlong.h"
#include "core/psf.h"
#include "core/surface.h"
#include "io/brdf_io.h"
#include "pipeline/effective_brdf.h"
#include "scratch.h"

namespace fs = std::filesystem;
using namespace fogmap;
constexpr double kPi = std::numbers::pi;

namespace {

// Bilinear lookup of a slice at local direction (theta, phi) (z = the normal,
// phi from the outgoing azimuth): the map's +Y is the normal, +Z phi = 0.
double slice_at(const Image& s, double theta, double phi, int c) {
    const Vec3 d{std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi)};
    return sample_bilinear(s, (kPi - std::atan2(d.x, d.z)) / (2 * kPi), theta / kPi, c);
}

}  // namespace

// A MERL file written and read back holds the same numbers, bit for bit.
TEST(Brdf, MerlRoundTripIsExact) {
    const TabulatedBrdf b = ggx_brdf({0.05, 0.1, 0.2}, {0.9, 0.6, 0.3}, 0.25);
    const fs::path f = test::scratch_dir("brdf") / "ggx.binary";
    write_brdf(f.string(), b);
    EXPECT_EQ(fs::file_size(f), 12u + 3u * TabulatedBrdf::kBins * 8u);
    const TabulatedBrdf r = read_brdf(f.string());
    for (int c = 0; c < 3; ++c) EXPECT_EQ(std::memcmp(b.raw[c].data(), r.raw[c].data(), TabulatedBrdf::kBins * sizeof(double)), 0) << c;
    const auto v = b.value(0.4, 0.3, 0.7, 2.0), w = r.value(0.4, 0.3, 0.7, 2.0);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(v[c], w[c]);
    // The EXR layout keeps the values to float precision.
    const fs::path e = test::scratch_dir("brdf") / "ggx.exr";
    write_brdf(e.string(), b);
    const TabulatedBrdf x = read_brdf(e.string());
    for (int c = 0; c < 3; ++c)
        for (size_t i = 0; i < TabulatedBrdf::kBins; i += 997) EXPECT_NEAR(x.raw[c][i], b.raw[c][i], 1e-7 * b.raw[c][i] + 1e-30) << c << " " << i;
}

// Bad files: a clear error naming the file, of the documented kind.
TEST(Brdf, BadFilesAreRefused) {
    const fs::path dir = test::scratch_dir("brdf-bad");
    auto kind_of = [](const fs::path& p) {
        try {
            read_brdf(p.string());
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
            return static_cast<int>(e.kind());
        }
        return -1;
    };
    EXPECT_EQ(kind_of(dir / "missing.binary"), static_cast<int>(Error::Kind::UnreadableInput));
    const TabulatedBrdf good = lambertian_brdf(0.3);
    write_brdf((dir / "good.binary").string(), good);
    std::vector<char> bytes(fs::file_size(dir / "good.binary"));
    std::ifstream(dir / "good.binary", std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    auto write_bytes = [&](const char* name, const std::vector<char>& b) {
        std::ofstream(dir / name, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
        return dir / name;
    };
    EXPECT_EQ(kind_of(write_bytes("short.binary", std::vector<char>(bytes.begin(), bytes.end() - 8))), static_cast<int>(Error::Kind::BadInput));
    std::vector<char> header = bytes;
    header[0] = 91;  // 91 x 90 x 180
    EXPECT_EQ(kind_of(write_bytes("header.binary", header)), static_cast<int>(Error::Kind::BadInput));
    // NaN, Inf and values beyond 1e30 (float slices would overflow) are refused.
    for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL, 1e300}) {
        std::vector<char> b = bytes;
        std::memcpy(b.data() + 12 + 8 * 12345, &bad, 8);
        EXPECT_EQ(kind_of(write_bytes("value.binary", b)), static_cast<int>(Error::Kind::BadInput)) << bad;
    }
    // -1 is MERL's mark of a bin it did not measure: read as 0 and counted.
    {
        std::vector<char> b = bytes;
        const double unmeasured = -1.0;
        std::memcpy(b.data() + 12 + 8 * 12345, &unmeasured, 8);
        const TabulatedBrdf read = read_brdf(write_bytes("unmeasured.binary", b).string());
        EXPECT_EQ(read.unmeasured_bins, 1u);
        EXPECT_EQ(read.raw[0][12345], 0.0);
    }
    EXPECT_EQ(kind_of(dir / "table.txt"), static_cast<int>(Error::Kind::InvalidArgument));
}

// A Lambertian table gives the core's Lambertian airlight (eq. 17 through
// G0's series) to 1e-3: S_eff(w_s) = kd Tsp / (2 pi) G0(Tsp, theta_s) at
// Dsp = 1. At pixel centres, so that the convolution is measured and not a
// bilinear lookup across the horizon's kink.
TEST(Brdf, LambertianTableGivesTheCoresLambertianAirlight) {
    const double kd = 0.6;
    const BrdfSlices s = brdf_slices(lambertian_brdf(kd), 4, 256);
    double worst = 0;
    for (double tsp : {0.2, 1.0, 4.0}) {
        const BrdfSlices eff = effective_slices(s, tsp);
        for (int j = 0; j < s.theta_o_count; ++j)
            for (int row : {0, 2, 20, 50, 63, 64, 65, 70, 100, 127}) {
                const double theta_s = (row + 0.5) * kPi / 128, phi = kPi - 2 * kPi * (40 + 0.5) / 256;
                const double expected = kd * tsp / (2 * kPi) * g_series(tsp, theta_s, 1.0);
                const double got = slice_at(eff.slices[j], theta_s, phi, 1);
                worst = std::max(worst, std::abs(got / expected - 1));
                EXPECT_NEAR(got / expected, 1.0, 1e-3) << "Tsp " << tsp << " theta_o " << s.theta_o_node(j) << " theta_s " << theta_s;
            }
    }
    std::printf("Lambertian table against eq. 17 (G0 series): worst %.2e\n", worst);
}

namespace {
// A direction at polar angle theta, azimuth phi in the local frame (z = the normal).
void local_direction(double theta, double phi, double v[3]) { v[0] = std::sin(theta) * std::cos(phi), v[1] = std::sin(theta) * std::sin(phi), v[2] = std::cos(theta); }
double angle(const double a[3], const double b[3]) { return std::acos(std::clamp(a[0] * b[0] + a[1] * b[1] + a[2] * b[2], -1.0, 1.0)); }
// The slice's pixel-centre directions: row y, column x of a W x W/2 slice.
void pixel_direction(int x, int y, int width, double& theta, double& phi) {
    theta = (y + 0.5) * kPi / (width / 2);
    phi = kPi - 2 * kPi * (x + 0.5) / width;
}
}  // namespace

// A Phong BRDF written as a table gives the core's eq. 17-18 path (G0 and Gn
// series) to 1e-2 (measured 6.3e-3), the table's resolution: nearest bins of the MERL grid (theta_h
// bins 0.02-2 degrees, theta_d 1 degree) on a lobe of n = 20, outgoing angles
// up to 34 degrees (the core's lobe ignores the horizon; there the table's
// is cut by it, so lobes that reach it differ by construction).
TEST(Brdf, PhongTableMatchesTheCoresPhongPath) {
    const double kd = 0.3, ks = 0.7, n = 20;
    const BrdfSlices s = brdf_slices(phong_brdf(kd, ks, n), 4, 256);
    double worst = 0;
    for (double tsp : {0.5, 2.0}) {
        const BrdfSlices eff = effective_slices(s, tsp);
        for (int j = 0; j < 2; ++j) {
            const double to = s.theta_o_node(j);
            const double mirror[3] = {-std::sin(to), 0.0, std::cos(to)};
            for (auto [x, y] : std::vector<std::pair<int, int>>{{128, 5}, {128, 20}, {140, 30}, {100, 45}, {60, 60}, {128, 70}, {10, 100}, {200, 120}}) {
                double theta, phi, ws[3];
                pixel_direction(x, y, 256, theta, phi);
                local_direction(theta, phi, ws);
                const double expected = tsp / (2 * kPi) * (kd * g_series(tsp, theta, 1.0) + ks * g_series(tsp, angle(ws, mirror), n));
                const double got = slice_at(eff.slices[j], theta, phi, 0);
                worst = std::max(worst, std::abs(got / expected - 1));
                EXPECT_NEAR(got / expected, 1.0, 0.01) << "Tsp " << tsp << " theta_o " << to << " pixel " << x << "," << y;
            }
        }
    }
    std::printf("Phong table against eq. 17-18 (G0, Gn series): worst %.2e\n", worst);
}

// The effective BRDF of a GGX table equals a brute-force integral of the
// table's BRDF x cos x PSF over incident directions (polar coordinates
// around the source, where PSF sin gamma is bounded), at pixel centres, to
// 3e-3 (measured 1.2e-3: the slice is sampled at pixel centres 1.4 degrees apart).
TEST(Brdf, EffectiveBrdfMatchesBruteForce) {
    const TabulatedBrdf brdf = ggx_brdf({0.02, 0.04, 0.08}, {0.95, 0.64, 0.54}, 0.3);
    const BrdfSlices s = brdf_slices(brdf, 3, 256);
    const double tsp = 1.0;
    const BrdfSlices eff = effective_slices(s, tsp);
    double worst = 0;
    for (int j = 0; j < 3; ++j) {
        const double to = s.theta_o_node(j), out[3] = {std::sin(to), 0.0, std::cos(to)};
        for (auto [x, y] : std::vector<std::pair<int, int>>{{128, 10}, {120, 25}, {100, 40}, {40, 50}, {128, 66}, {0, 80}}) {
            double theta, phi, ws[3];
            pixel_direction(x, y, 256, theta, phi);
            local_direction(theta, phi, ws);
            // Frame around w_s: e1, e2 perpendicular.
            double e1[3] = {-ws[1], ws[0], 0.0};
            double n1 = std::hypot(e1[0], e1[1]);
            if (n1 < 1e-9) e1[0] = 1, e1[1] = 0, n1 = 1;
            for (double& v : e1) v /= n1;
            const double e2[3] = {ws[1] * e1[2] - ws[2] * e1[1], ws[2] * e1[0] - ws[0] * e1[2], ws[0] * e1[1] - ws[1] * e1[0]};
            const int ng = 1500, np = 720;
            double sum = 0;
            for (int a = 0; a < ng; ++a) {
                const double g = (a + 0.5) * kPi / ng, k = psf_exact_times_sin(g, tsp) * (kPi / ng) * (2 * kPi / np);
                for (int b = 0; b < np; ++b) {
                    const double p = (b + 0.5) * 2 * kPi / np, cg = std::cos(g), sg = std::sin(g);
                    double in[3];
                    for (int i = 0; i < 3; ++i) in[i] = cg * ws[i] + sg * (std::cos(p) * e1[i] + std::sin(p) * e2[i]);
                    if (in[2] <= 0) continue;
                    sum += k * brdf.value(in, out)[0] * in[2];
                }
            }
            const double got = slice_at(eff.slices[j], theta, phi, 0);
            worst = std::max(worst, std::abs(got / sum - 1));
            EXPECT_NEAR(got / sum, 1.0, 3e-3) << "theta_o " << to << " pixel " << x << "," << y;
        }
    }
    std::printf("GGX effective BRDF against brute force: worst %.2e\n", worst);
}
