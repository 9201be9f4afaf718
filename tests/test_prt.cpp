// Precomputed radiance transfer (paper section 6.5): the SH basis against
// libsharp, transfer vectors against closed forms and an independent
// brute-force integral with analytic visibility, and lighting x transfer
// against fogmap's irradiance map.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>

#include "core/latlong.h"
#include "core/parallel.h"
#include "image_files.h"
#include "pipeline/convolve.h"
#include "prt/mesh.h"
#include "prt/transfer.h"
#include "scratch.h"
#include "sh/latlong_sh.h"
#include "sh/real_sh_basis.h"
#include "sh/sh_transform.h"

namespace fs = std::filesystem;
using namespace fogmap;
constexpr double kPi = std::numbers::pi;

namespace {

double norm(const double* v, int n) {
    double s = 0;
    for (int i = 0; i < n; ++i) s += v[i] * v[i];
    return std::sqrt(s);
}

constexpr double kSphereHeight = 1.5;

// Moller-Trumbore: does the ray o + s d (s > 0) cross triangle (a, b, c)?
bool ray_hits_triangle(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 e1{b.x - a.x, b.y - a.y, b.z - a.z}, e2{c.x - a.x, c.y - a.y, c.z - a.z};
    const Vec3 p{d.y * e2.z - d.z * e2.y, d.z * e2.x - d.x * e2.z, d.x * e2.y - d.y * e2.x};
    const double det = dot(e1, p);
    if (std::abs(det) < 1e-14) return false;
    const Vec3 t{o.x - a.x, o.y - a.y, o.z - a.z};
    const double u = dot(t, p) / det;
    if (u < 0 || u > 1) return false;
    const Vec3 q{t.y * e1.z - t.z * e1.y, t.z * e1.x - t.x * e1.z, t.x * e1.y - t.y * e1.x};
    const double v = dot(d, q) / det;
    if (v < 0 || u + v > 1) return false;
    return dot(e2, q) / det > 1e-9;
}

// Brute-force transfer of a plane point p (normal +Y) under `sphere`: a
// midpoint rule in (theta, phi) of V cos Y_lm / pi, V by testing every
// triangle of the sphere (within its bounding sphere): independent of Embree
// and of the Fibonacci directions.
std::vector<double> brute_force_plane_transfer(const Vec3& p, const TriangleMesh& sphere, int bands) {
    const int nt = 300, np = 600, k = bands * bands;  // 600 x 1200 gives the same figures
    std::vector<double> t(k, 0.0), y(k);
    for (int i = 0; i < nt; ++i) {
        const double theta = (i + 0.5) * (kPi / 2) / nt;
        for (int j = 0; j < np; ++j) {
            const double phi = (j + 0.5) * 2 * kPi / np;
            const Vec3 d{std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
            const Vec3 oc{-p.x, kSphereHeight - p.y, -p.z};
            const double along = dot(oc, d), closest2 = dot(oc, oc) - along * along;
            bool blocked = false;
            if (along > 0 && closest2 < 1.0001)
                for (size_t f = 0; f < sphere.triangles() && !blocked; ++f)
                    blocked = ray_hits_triangle(p, d, sphere.positions[sphere.indices[3 * f]], sphere.positions[sphere.indices[3 * f + 1]],
                                                sphere.positions[sphere.indices[3 * f + 2]]);
            if (blocked) continue;
            real_sh_basis(d, bands, y.data());
            const double w = std::cos(theta) * std::sin(theta) * (kPi / 2 / nt) * (2 * kPi / np) / kPi;
            for (int c = 0; c < k; ++c) t[c] += w * y[c];
        }
    }
    return t;
}

}  // namespace

// Y_lm evaluated here is the basis sh.json's coefficients multiply: a map of
// Y_lm analysed by libsharp and converted by real_sh() gives the unit vector
// at (l, m) (to the quadrature's 1e-6).
TEST(Prt, RealShBasisMatchesLibsharpsConvention) {
    const int bands = 6, w = 256, h = 128;
    for (int index : {0, 1, 2, 3, 5, 8, 14, 20, 30, 35}) {
        Image img{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3)};
        std::vector<double> y(bands * bands);
        for (int row = 0; row < h; ++row)
            for (int col = 0; col < w; ++col) {
                real_sh_basis(latlong_centre(col, row, w, h), bands, y.data());
                for (int c = 0; c < 3; ++c) img.rgb[3 * (static_cast<size_t>(row) * w + col) + c] = static_cast<float>(y[index]);
            }
        const std::vector<double> c = real_sh(analyse_channel(img, 0, bands - 1), bands);
        for (int j = 0; j < bands * bands; ++j) EXPECT_NEAR(c[j], j == index ? 1.0 : 0.0, 2e-4) << "basis " << index << " coefficient " << j;
    }
}

// An unoccluded plane's transfer is the clamped cosine's SH, and the ray
// count the error target picks meets it.
TEST(Prt, UnoccludedPlaneTransferIsTheClampedCosine) {
    const TriangleMesh plane = ground_plane(0, 0, 0, 4, 8);
    TransferOptions o;
    o.bands = 6;
    o.error = 1e-3;
    const Transfer t = compute_transfer(plane, o);
    const std::vector<double> exact = unshadowed_transfer({0, 1, 0}, 6, 1.0);
    double worst = 0;
    for (size_t v = 0; v < plane.positions.size(); ++v) {
        double diff[36];
        for (int j = 0; j < 36; ++j) diff[j] = t.coefficients[v * 36 + j] - exact[j];
        worst = std::max(worst, norm(diff, 36) / norm(exact.data(), 36));
    }
    EXPECT_LE(worst, 1e-3);
    EXPECT_NEAR(exact[0], 0.28209479, 1e-8);  // T_00 = A_0 Y_00 / pi = Y_00 = 1 / (2 sqrt(pi))
    std::printf("unoccluded plane: %d rays per vertex, worst relative error %.2e\n", t.rays, worst);
}

// A closed convex mesh does not shadow itself: every vertex's transfer is
// the unshadowed one of its normal.
// (12 rings, 325 vertices: the assertion is at every vertex, as it was with 24.)
TEST(Prt, ConvexMeshHasNoSelfShadowing) {
    const TriangleMesh sphere = uv_sphere({0, 0, 0}, 1.0, 12);
    TransferOptions o;
    o.bands = 4;
    const Transfer t = compute_transfer(sphere, o);
    double worst = 0;
    for (size_t v = 0; v < sphere.positions.size(); ++v) {
        const std::vector<double> exact = unshadowed_transfer(sphere.normals[v], 4, 1.0);
        double diff[16];
        for (int j = 0; j < 16; ++j) diff[j] = t.coefficients[v * 16 + j] - exact[j];
        worst = std::max(worst, norm(diff, 16) / norm(exact.data(), 16));
    }
    EXPECT_LE(worst, 1e-3);
    std::printf("convex sphere: worst relative error %.2e over %zu vertices\n", worst, sphere.positions.size());
}

// Transfer at plane vertices around and under the sphere against the
// brute-force integral: within 1e-3 of the unshadowed coefficient norm
// (a 12-ring sphere: the reference tests the same triangles).
TEST(Prt, SphereOverPlaneMatchesBruteForce) {
    const TriangleMesh sphere = uv_sphere({0, kSphereHeight, 0}, 1.0, 12);
    TriangleMesh m = ground_plane(0, 0, 0, 12, 12);
    m.append(sphere);
    TransferOptions o;
    o.bands = 6;
    const Transfer t = compute_transfer(m, o);
    const double unshadowed = norm(unshadowed_transfer({0, 1, 0}, 6, 1.0).data(), 36);
    double worst = 0;
    for (size_t v = 0; v < 169; ++v) {  // the plane's vertices come first
        const Vec3 p = m.positions[v];
        if (std::abs(p.x) > 2.1 || std::abs(p.z) > 1.1 || std::abs(p.z) == 1.0) continue;  // 10 vertices: under, beside and beyond the sphere
        const std::vector<double> ref = brute_force_plane_transfer(p, sphere, 6);
        double diff[36];
        for (int j = 0; j < 36; ++j) diff[j] = t.coefficients[v * 36 + j] - ref[j];
        worst = std::max(worst, norm(diff, 36) / unshadowed);
        EXPECT_LE(norm(diff, 36) / unshadowed, 1e-3) << "vertex at " << p.x << ", " << p.z;
    }
    std::printf("sphere over plane: %d rays, worst %.2e of the unshadowed norm\n", t.rays, worst);
}

namespace {

// sh.json's "fogged" coefficients of the sample map at `tsv` (16 bands), RGB per coefficient.
std::vector<std::array<double, 3>> fogged_sh(double tsv, const fs::path& dir, bool irradiance_map = false) {
    ConvolveOptions o;
    o.input = FOGMAP_SAMPLE_MAP;
    o.output_dir = dir.string();
    o.tsv = tsv;
    o.outputs = irradiance_map ? OutputSet{OutputKind::Sh, OutputKind::Irradiance} : OutputSet{OutputKind::Sh};
    o.sh_bands = 16;
    run_convolve(o);
    std::ifstream in(dir / "sh.json");
    const auto j = nlohmann::json::parse(in);
    std::vector<std::array<double, 3>> c;
    for (const auto& v : j.at("fogged")) c.push_back({v[0].get<double>(), v[1].get<double>(), v[2].get<double>()});
    return c;
}

// Exit radiance sum_lm L_lm T_lm of vertex v (green channel).
double exit_radiance(const Transfer& t, size_t v, const std::vector<std::array<double, 3>>& light) {
    const int k = t.bands * t.bands;
    double sum = 0;
    for (int j = 0; j < k; ++j) sum += light[j][1] * t.coefficients[v * k + j];
    return sum;
}

}  // namespace

// Lighting x transfer at an unoccluded plane vertex is irradiance.exr / pi at
// its normal (+Y) to 1%: the transfer's basis, frame and scale are sh.json's
// (16 bands; at Tsv 2 the sun is attenuated and its SH tail small).
TEST(Prt, LightingTimesTransferIsIrradianceOverPi) {
    const fs::path dir = test::scratch_dir("prt-light");
    const auto light = fogged_sh(2.0, dir, true);
    const TriangleMesh plane = ground_plane(0, 0, 0, 2, 2);
    TransferOptions o;
    o.bands = 16;
    const Transfer t = compute_transfer(plane, o);
    const Image irradiance = test::read_rgb((dir / "irradiance.exr").string());
    // E at +Y: the top row's pixels are half a pixel from the pole; average them.
    double e = 0;
    for (int x = 0; x < irradiance.width; ++x) e += irradiance.rgb[3 * x + 1] / irradiance.width;
    const double got = exit_radiance(t, 4, light);  // the centre vertex
    EXPECT_NEAR(got / (e / kPi), 1.0, 0.01);
    std::printf("lighting x transfer at an open plane vertex: %.4f, irradiance.exr / pi %.4f (%.3f%%)\n", got, e / kPi, 100 * (got / (e / kPi) - 1));
}

// In fog, shadows soften: the contrast of the sphere's shadow of the sun on
// the plane (the vertex in it over an open one 5 units away) rises towards
// 1 with Tsv, as the sun dims (e^-Tsv) and its glow spreads.
TEST(Prt, ShadowsSoftenInFog) {
    const Image map = test::read_rgb(FOGMAP_SAMPLE_MAP);
    size_t sun = 0;
    for (size_t p = 0; p < map.pixels(); ++p)
        if (map.rgb[3 * p + 1] > map.rgb[3 * sun + 1]) sun = p;
    const Vec3 s = latlong_centre(static_cast<int>(sun % map.width), static_cast<int>(sun / map.width), map.width, map.height);
    ASSERT_GT(s.y, 0.1);  // a sun above the horizon
    // The point of the plane behind the sphere's centre, seen from the sun.
    const double k = kSphereHeight / s.y;
    const Vec3 shadow{-k * s.x, 0.0, -k * s.z};
    TriangleMesh m = ground_plane(shadow.x, shadow.z, 0, 12, 12);  // its centre vertex (6, 6) is `shadow`
    m.append(uv_sphere({0, kSphereHeight, 0}, 1.0, 24));
    TransferOptions o;
    o.bands = 8;
    o.error = 3e-3;
    const Transfer t = compute_transfer(m, o);
    const size_t under = 6 * 13 + 6, open = 1 * 13 + 1;  // the shadow, and 5 units off in x and z
    double previous = 0;
    for (double tsv : {0.0, 0.5, 2.0}) {
        const auto light = fogged_sh(tsv, test::scratch_dir("prt-soft-" + std::to_string(tsv)));
        std::vector<std::array<double, 3>> l8(light.begin(), light.begin() + 64);
        const double contrast = exit_radiance(t, under, l8) / exit_radiance(t, open, l8);
        std::printf("shadow contrast (shadowed / unshadowed radiance) at Tsv %.1f: %.3f\n", tsv, contrast);
        EXPECT_GT(contrast, previous) << "Tsv " << tsv;
        EXPECT_LT(contrast, 1.0);
        previous = contrast;
    }
}

// One bounce against a closed form. Uniform white lighting (only L_00 =
// sqrt(4 pi)), albedo 1, the sphere over a plane 400 wide: the plane point
// under the sphere sees the sky except the sphere's cap, a cosine-weighted
// fraction sin^2(asin(1/1.5)) = 4/9, so its direct radiance is 5/9; a sphere
// point with normal n sees all but the plane below the horizon, radiance
// (1 + n_y) / 2, and the bounce adds int_cap (cos / pi) (1 + n_y(hit)) / 2 dw.
TEST(Prt, OneBounceMatchesAClosedForm) {
    TriangleMesh m = ground_plane(0, 0, 0, 400, 4);  // its centre vertex (2, 2) is the origin
    m.append(uv_sphere({0, kSphereHeight, 0}, 1.0, 24));
    TransferOptions o;
    o.bands = 2;
    o.bounces = 1;
    o.error = 3e-3;
    const Transfer t = compute_transfer(m, o);
    const size_t origin = 2 * 5 + 2;
    ASSERT_NEAR(m.positions[origin].x, 0.0, 1e-9);
    const double l00 = std::sqrt(4 * kPi), got = l00 * t.coefficients[origin * 4];
    // The bounce: midpoint rule over the cap (directions that hit the sphere).
    double bounce = 0;
    const int nt = 2000, np = 64;
    const double cap = std::asin(1.0 / kSphereHeight);
    for (int i = 0; i < nt; ++i) {
        const double theta = (i + 0.5) * cap / nt;  // from +Y, the sphere's centre straight up
        // The near hit of the ray (sin theta, cos theta) from the origin on the sphere.
        const double b = kSphereHeight * std::cos(theta), s = b - std::sqrt(b * b - (kSphereHeight * kSphereHeight - 1));
        const double ny = s * std::cos(theta) - kSphereHeight;  // n = hit - centre, radius 1
        bounce += np * (2 * kPi / np) * (cap / nt) * std::sin(theta) * std::cos(theta) / kPi * (1 + ny) / 2;
    }
    const double expected = 5.0 / 9.0 + bounce;
    EXPECT_NEAR(got, expected, 2e-3);
    // The bounce alone, against the same run without it (the same rays): 10%.
    o.bounces = 0;
    const double direct = l00 * compute_transfer(m, o).coefficients[origin * 4];
    EXPECT_NEAR((got - direct) / bounce, 1.0, 0.1);
    std::printf("one bounce under the sphere: %.4f (direct %.4f against 5/9, bounce %.4f against %.4f)\n", got, direct, got - direct, bounce);
}

// A real mesh (a teapot of assimp's test models): transfer at its most and
// least occluded vertices against the brute-force integral with every
// triangle tested, within 1e-3 of the unshadowed norm.
TEST(Prt, RealMeshMatchesBruteForce) {
    const TriangleMesh mesh = load_mesh(FOGMAP_TEST_MESH);
    TransferOptions o;
    o.bands = 4;
    const Transfer t = compute_transfer(mesh, o);
    Vec3 lo, hi;
    mesh_bounds(mesh, lo, hi);
    const double eps = 1e-5 * std::sqrt(dot({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}, {hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}));
    // The vertices whose T_00 is lowest (the most occluded), and two others.
    std::vector<size_t> order(mesh.positions.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return t.coefficients[a * 16] < t.coefficients[b * 16]; });
    const std::vector<size_t> samples = {order[0], order[order.size() / 20], order[order.size() / 2], order.back()};
    const double unshadowed = norm(unshadowed_transfer({0, 1, 0}, 4, 1.0).data(), 16);
    double worst = 0;
    for (size_t v : samples) {
        const Vec3 n = mesh.normals[v], p{mesh.positions[v].x + eps * n.x, mesh.positions[v].y + eps * n.y, mesh.positions[v].z + eps * n.z};
        Vec3 a = std::abs(n.y) < 0.9 ? Vec3{n.z, 0, -n.x} : Vec3{0, -n.z, n.y};
        const double al = std::sqrt(dot(a, a));
        a = {a.x / al, a.y / al, a.z / al};
        const Vec3 b{n.y * a.z - n.z * a.y, n.z * a.x - n.x * a.z, n.x * a.y - n.y * a.x};
        const int nt = 160, np = 320;
        std::vector<double> ref(16, 0.0), y(16);
        for (int i = 0; i < nt; ++i) {
            const double theta = (i + 0.5) * (kPi / 2) / nt;
            for (int j = 0; j < np; ++j) {
                const double phi = (j + 0.5) * 2 * kPi / np, st = std::sin(theta);
                const Vec3 d{st * std::cos(phi) * a.x + st * std::sin(phi) * b.x + std::cos(theta) * n.x,
                             st * std::cos(phi) * a.y + st * std::sin(phi) * b.y + std::cos(theta) * n.y,
                             st * std::cos(phi) * a.z + st * std::sin(phi) * b.z + std::cos(theta) * n.z};
                bool blocked = false;
                for (size_t f = 0; f < mesh.triangles() && !blocked; ++f)
                    blocked = ray_hits_triangle(p, d, mesh.positions[mesh.indices[3 * f]], mesh.positions[mesh.indices[3 * f + 1]], mesh.positions[mesh.indices[3 * f + 2]]);
                if (blocked) continue;
                real_sh_basis(d, 4, y.data());
                const double w = std::cos(theta) * st * (kPi / 2 / nt) * (2 * kPi / np) / kPi;
                for (int c = 0; c < 16; ++c) ref[c] += w * y[c];
            }
        }
        double diff[16];
        for (int c = 0; c < 16; ++c) diff[c] = t.coefficients[v * 16 + c] - ref[c];
        worst = std::max(worst, norm(diff, 16) / unshadowed);
        EXPECT_LE(norm(diff, 16) / unshadowed, 1e-3) << "vertex " << v << " (T_00 " << t.coefficients[v * 16] << ")";
    }
    std::printf("%s: %zu vertices, %d rays; worst %.2e of the unshadowed norm at 4 sampled vertices\n", FOGMAP_TEST_MESH, mesh.positions.size(), t.rays, worst);
}

// The same transfer at any thread count, bit for bit.
TEST(Prt, DeterministicAcrossThreadCounts) {
    TriangleMesh m = ground_plane(0, 0, 0, 6, 6);
    m.append(uv_sphere({0, kSphereHeight, 0}, 1.0, 12));
    TransferOptions o;
    o.bands = 3;
    o.bounces = 1;
    o.rays = 512;
    set_thread_count(1);
    const Transfer one = compute_transfer(m, o);
    set_thread_count(2);
    const Transfer two = compute_transfer(m, o);
    set_thread_count(0);
    ASSERT_EQ(one.coefficients.size(), two.coefficients.size());
    EXPECT_EQ(std::memcmp(one.coefficients.data(), two.coefficients.data(), one.coefficients.size() * sizeof(float)), 0);
}
