// The engine layer's units against independent references: the GGX lobe
// (closed-form normalisation, the importance-sampled estimator engines
// use), the cube convention (the GL specification's major-axis table), the
// half conversion (Imath), the DFG table (quadrature in l-space), and the
// KTX2 layout (read back here byte by byte).
#include <Imath/half.h>
#include <OpenEXR/ImfEnvmap.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <cstring>
#include <numbers>
#include <random>

#include "core/error.h"
#include "core/kernel.h"
#include "core/latlong.h"
#include "core/quadrature.h"
#include "core/zonal.h"
#include "engine/cube.h"
#include "engine/cube_exr.h"
#include "engine/dfg.h"
#include "engine/half.h"
#include "engine/ibl_chain.h"
#include "engine/ktx2.h"
#include "reference/direct_quadrature.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

TEST(Ggx, NormalisationIsTheClosedForm) {
    // reference::ggx_normalisation: 1 / (4 alpha^2 integral_{1/2}^1 (2t-1)/(1+at)^2 dt) in closed form.
    for (double r : {0.02, 0.05, 0.1, 0.3, 0.6, 0.9, 0.97, 1.0}) {
        const double alpha = r * r;
        EXPECT_NEAR(ggx_lobe_normalisation(alpha) / reference::ggx_normalisation(alpha), 1.0, 1e-9) << "roughness " << r;
        EXPECT_NEAR(ggx_kernel(r).multipliers(0)[0], 1.0, 1e-12) << "roughness " << r;
    }
}

TEST(Ggx, ValuesAreTheDefinition) {
    for (double r : {0.05, 0.2, 0.5, 1.0}) {
        const ZonalKernel k = ggx_kernel(r);
        const reference::RefKernel ref = reference::ggx(r);
        for (double g : {0.0, 1e-4, 0.01, 0.1, 0.5, 1.0, 1.5, 1.57, 1.6, 3.0})
            EXPECT_NEAR(k.value(g), ref.k(g), 1e-10 * (ref.k(0.0) + 1.0)) << "roughness " << r << " gamma " << g;
    }
}

// Roughness 1: D = 1/pi, the lobe is the clamped cosine over pi (A_l / pi).
TEST(Ggx, RoughnessOneIsTheCosineOverPi) {
    const std::vector<double> lambda = ggx_kernel(1.0).multipliers(40), cosine = zonal_clamped_cosine(40);
    for (int l = 0; l <= 40; ++l) EXPECT_NEAR(lambda[l], cosine[l] / kPi, 1e-12) << "l " << l;
}

// The multipliers are what the engines' estimator converges to:
// Lambda_l = E[P_l(n.l) n.l] / E[n.l] with h drawn from D(h) (n.h) (n = v),
// cos^2 theta_h = (1 - xi) / (1 + (alpha^2 - 1) xi) (Karis 2013). 2e6
// samples: the standard error of each ratio is below 1e-3; 5 of them allowed.
TEST(Ggx, MultipliersAreTheImportanceSampledEstimator) {
    for (double r : {0.1, 0.3, 0.6, 0.9}) {
        const double a2 = std::pow(r, 4);
        std::mt19937_64 rng(17);
        std::uniform_real_distribution<double> uniform(0.0, 1.0);
        constexpr int kBands = 6, kSamples = 2000000;
        double sum_w = 0.0, sum[kBands + 1] = {};
        for (int i = 0; i < kSamples; ++i) {
            const double xi = uniform(rng), c2 = (1.0 - xi) / (1.0 + (a2 - 1.0) * xi);
            const double nl = 2.0 * c2 - 1.0;  // l = 2 (v.h) h - v with n = v: n.l = 2 cos^2 theta_h - 1
            if (nl <= 0.0) continue;
            sum_w += nl;
            double p0 = 1.0, p1 = nl;
            sum[0] += nl, sum[1] += nl * nl;
            for (int l = 2; l <= kBands; ++l) {
                const double p2 = ((2.0 * l - 1.0) * nl * p1 - (l - 1.0) * p0) / l;
                sum[l] += nl * p2;
                p0 = p1, p1 = p2;
            }
        }
        const std::vector<double> lambda = ggx_kernel(r).multipliers(kBands);
        for (int l = 1; l <= kBands; ++l) EXPECT_NEAR(lambda[l], sum[l] / sum_w, 5e-3) << "roughness " << r << " l " << l;
    }
}

TEST(Ggx, RejectsRoughnessOutOfRange) {
    EXPECT_THROW(ggx_kernel(0.0), Error);
    EXPECT_THROW(ggx_kernel(1.5), Error);
    EXPECT_THROW(make_kernel("ggx"), Error);
    EXPECT_EQ(make_kernel("ggx:roughness=0.25").spec(), "ggx:roughness=0.25");
}

// The GL specification's table (section 8.13, "Cube Map Texture Selection"):
// the major axis picks the face, then sc, tc and s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2.
void gl_select(const Vec3& r, int& face, double& s, double& t) {
    const double ax = std::abs(r.x), ay = std::abs(r.y), az = std::abs(r.z);
    double sc, tc, ma;
    if (ax >= ay && ax >= az) face = r.x > 0 ? 0 : 1, sc = r.x > 0 ? -r.z : r.z, tc = -r.y, ma = ax;
    else if (ay >= az) face = r.y > 0 ? 2 : 3, sc = r.x, tc = r.y > 0 ? r.z : -r.z, ma = ay;
    else face = r.z > 0 ? 4 : 5, sc = r.z > 0 ? r.x : -r.x, tc = -r.y, ma = az;
    s = 0.5 * (sc / ma + 1.0);
    t = 0.5 * (tc / ma + 1.0);
}

TEST(Cube, TexelDirectionsFollowTheGlTable) {
    const int n = 8;
    for (int f = 0; f < kCubeFaces; ++f)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const Vec3 d = cube_texel_direction(f, i, j, n);
                EXPECT_NEAR(dot(d, d), 1.0, 1e-15);
                int face;
                double s, t;
                gl_select(d, face, s, t);
                EXPECT_EQ(face, f);
                EXPECT_NEAR(s, (i + 0.5) / n, 1e-14);
                EXPECT_NEAR(t, (j + 0.5) / n, 1e-14);
            }
    // Face centres lie on their axes; +Y's row 0 looks towards -Z (t = 0: tc = -1 = rz).
    EXPECT_NEAR(cube_face_direction(0, 0, 0).x, 1.0, 1e-15);
    EXPECT_NEAR(cube_face_direction(5, 0, 0).z, -1.0, 1e-15);
    EXPECT_LT(cube_texel_direction(2, 4, 0, 8).z, 0.0);
}

TEST(Cube, SolidAnglesCoverTheSphere) {
    for (int n : {1, 2, 7, 64}) {
        double sum = 0.0;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) sum += cube_texel_solid_angle(i, j, n);
        EXPECT_NEAR(6.0 * sum, 4.0 * kPi, 1e-12) << n;
    }
    // A texel at a face's centre spans (2/n)^2 to first order; a corner one 3^-3/2 of that.
    EXPECT_NEAR(cube_texel_solid_angle(511, 511, 1024) / std::pow(2.0 / 1024, 2), 1.0, 1e-5);
    EXPECT_NEAR(cube_texel_solid_angle(0, 0, 1024) / std::pow(2.0 / 1024, 2), std::pow(3.0, -1.5), 2e-3);
}

// The OpenEXR cube layout against OpenEXR's own functions: each pixel's
// direction, put through Imf::CubeMap::faceAndPixelPosition and
// pixelPosition (the library's inverse), lands on that pixel (at the
// cell-centre position (i + 1/2)(N - 1)/N of ImfEnvmap.h's 0 .. N - 1
// face coordinates), and holds the GL texel of the same direction.
TEST(CubeExr, LayoutIsOpenExrsOwn) {
    for (int n : {1, 2, 5, 16}) {
        const OpenExrCubeLayout layout = openexr_cube_layout(n);
        const Imath::Box2i window(Imath::V2i(0, 0), Imath::V2i(n - 1, 6 * n - 1));
        std::vector<int> seen(layout.gl_texel.size(), 0);
        for (size_t p = 0; p < layout.gl_texel.size(); ++p) {
            const Vec3 d = layout.direction[p];
            ++seen.at(layout.gl_texel[p]);
            const size_t t = layout.gl_texel[p];
            const Vec3 gl = cube_texel_direction(static_cast<int>(t / (n * n)), static_cast<int>(t % n), static_cast<int>(t / n % n), n);
            EXPECT_NEAR(angle_between(d, gl), 0.0, 1e-6) << "n " << n << " pixel " << p;
            Imf::CubeMapFace face;
            Imath::V2f in_face;
            Imf::CubeMap::faceAndPixelPosition(Imath::V3f(static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z)), window, face, in_face);
            if (n > 1) in_face = in_face * (static_cast<float>(n) / (n - 1)) - Imath::V2f(0.5f, 0.5f);  // back to texel indices
            const Imath::V2f at = Imf::CubeMap::pixelPosition(face, window, Imath::V2f(std::round(in_face.x), std::round(in_face.y)));
            EXPECT_EQ(static_cast<size_t>(std::lround(at.y)) * n + static_cast<size_t>(std::lround(at.x)), p) << "n " << n;
        }
        for (int count : seen) EXPECT_EQ(count, 1) << "n " << n;  // a permutation of the GL texels
    }
    // The faces mirrored: OpenEXR's +X face (rows 0 .. N-1) runs +z to the
    // right, GL's -z; its +Y face (rows 2N .. 3N-1) starts at +z, GL's at -z.
    const OpenExrCubeLayout l = openexr_cube_layout(4);
    EXPECT_GT(l.direction[4 * 1 + 3].z, 0.0);  // +X, row 1, rightmost pixel
    EXPECT_LT(cube_texel_direction(0, 3, 1, 4).z, 0.0);
    EXPECT_GT(l.direction[4 * 8 + 1].z, 0.0);  // +Y, row 0
    EXPECT_LT(cube_texel_direction(2, 1, 0, 4).z, 0.0);
}

TEST(CubeExr, MipLevelsAreOpenExrsRoundedDownChain) {
    // A chain of 8 and 4, then OpenEXR's 2, 1, 1 x 3, 1 x 1 (floor(log2 48) + 1 = 6 levels).
    std::vector<CubeLevel> chain;
    for (int size : {8, 4}) {
        CubeLevel l{size, std::vector<float>(static_cast<size_t>(kCubeFaces) * size * size * 3, 0.0f)};
        const std::vector<Vec3> dirs = cube_directions(size);
        for (size_t t = 0; t < dirs.size(); ++t)
            for (int c = 0; c < 3; ++c) l.rgb[3 * t + c] = static_cast<float>(2.0 + dirs[t].y + c);  // mean over the sphere: 2 + c
        chain.push_back(l);
    }
    const std::vector<Image> levels = openexr_cube_mip_levels(chain);
    ASSERT_EQ(levels.size(), 6u);
    const int heights[6] = {48, 24, 12, 6, 3, 1};
    for (int k = 0; k < 6; ++k) {
        EXPECT_EQ(levels[k].height, heights[k]);
        EXPECT_EQ(levels[k].width, std::max(1, 8 >> k));
    }
    EXPECT_EQ(levels[1].rgb, openexr_cube_image(chain[1]).rgb);
    // The 1 x 1 level is the mean over the sphere of level 1 (y's mean is 0
    // over whole faces: the 2 x 2 means are solid-angle weighted).
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(levels[5].rgb[c], 2.0 + c, 1e-6);
}

TEST(Half, MatchesImath) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> exponent(-30.0f, 17.0f), sign(-1.0f, 1.0f);
    std::vector<float> values = {0.0f, -0.0f, 1.0f, 65504.0f, 65519.0f, 6.1035156e-05f, 5.9604645e-08f, 2.98e-08f, 1e-10f, 0.1f, 1.0f / 3.0f};
    for (int i = 0; i < 200000; ++i) values.push_back(std::copysign(std::exp2(exponent(rng)), sign(rng)));
    for (float v : values) {
        if (std::abs(v) >= 65520.0f) continue;  // Imath rounds those to inf; fogmap clamps (below)
        bool clamped = true;
        const uint16_t h = float_to_half(v, &clamped);
        EXPECT_EQ(h, Imath::half(v).bits()) << v;
        EXPECT_FALSE(clamped);
    }
    bool clamped = false;
    EXPECT_EQ(float_to_half(1e5f, &clamped), 0x7bffu);  // 65504, counted
    EXPECT_TRUE(clamped);
    EXPECT_EQ(float_to_half(INFINITY), 0x7c00u);
    // And back: every one of the 65536 patterns as Imath reads it (NaNs as NaN).
    for (uint32_t bits = 0; bits < 65536; ++bits) {
        Imath::half h;
        h.setBits(static_cast<uint16_t>(bits));
        const float want = h, got = half_to_float(static_cast<uint16_t>(bits));
        if (std::isnan(want)) EXPECT_TRUE(std::isnan(got)) << bits;
        else EXPECT_EQ(got, want) << bits;
    }
}

// The DFG integrals against a direct quadrature over l: the hemisphere in
// (cos theta_l, phi_l), f_r / F = D(h) V with the height-correlated V, a
// 20-point Gauss rule in each of 16 x 16 panels (smooth at these roughnesses).
DfgValue dfg_over_l(double nv, double r) {
    const double a2 = std::pow(r, 4);
    const GaussRule& g = gauss_legendre_20();
    const Vec3 v{std::sqrt(1.0 - nv * nv), 0.0, nv};
    double scale = 0.0, bias = 0.0;
    const int panels = 16;
    for (int pu = 0; pu < panels; ++pu)
        for (int pp = 0; pp < panels; ++pp)
            for (size_t i = 0; i < g.nodes.size(); ++i)
                for (size_t j = 0; j < g.nodes.size(); ++j) {
                    const double nl = (pu + 0.5 + 0.5 * g.nodes[i]) / panels;
                    const double phi = kPi * (pp + 0.5 + 0.5 * g.nodes[j]) / panels;  // half the hemisphere: symmetric in phi
                    const double w = g.weights[i] * g.weights[j] * 0.25 / (panels * panels) * kPi * 2.0;
                    const double sl = std::sqrt(1.0 - nl * nl);
                    const Vec3 l{sl * std::cos(phi), sl * std::sin(phi), nl};
                    Vec3 h{v.x + l.x, v.y + l.y, v.z + l.z};
                    const double hn = std::sqrt(dot(h, h));
                    h = {h.x / hn, h.y / hn, h.z / hn};
                    const double nh = h.z, vh = dot(v, h);
                    const double d = a2 / (kPi * std::pow(nh * nh * (a2 - 1.0) + 1.0, 2));
                    const double vis = 0.5 / (nl * std::sqrt(nv * nv * (1 - a2) + a2) + nv * std::sqrt(nl * nl * (1 - a2) + a2));
                    const double fc = std::pow(1.0 - vh, 5);
                    scale += w * d * vis * nl * (1.0 - fc);
                    bias += w * d * vis * nl * fc;
                }
    return {scale, bias};
}

TEST(Dfg, MatchesQuadratureOverL) {
    for (double r : {0.4, 0.7, 1.0})
        for (double nv : {0.05, 0.3, 0.7, 1.0}) {
            const DfgValue a = dfg_integral(nv, r), b = dfg_over_l(nv, r);
            EXPECT_NEAR(a.scale, b.scale, 5e-6) << "roughness " << r << " n.v " << nv;
            EXPECT_NEAR(a.bias, b.bias, 5e-6) << "roughness " << r << " n.v " << nv;
        }
}

// The default DFG table ships in data/ (convolve reads it instead of
// computing it): it must be this build's quadrature to the bit. When the
// quadrature changes, the test writes the new file beside itself and says
// where to copy it.
TEST(Dfg, ShippedTableIsTheQuadrature) {
    const std::vector<DfgValue> computed = dfg_values(128);
    std::vector<DfgValue> shipped;
    const bool read = read_dfg_values(FOGMAP_DATA_DIR "/dfg128.bin", 128, shipped);
    bool same = read && shipped.size() == computed.size();
    for (size_t i = 0; same && i < computed.size(); ++i) same = shipped[i].scale == computed[i].scale && shipped[i].bias == computed[i].bias;
    if (!same) {
        const std::vector<unsigned char> bytes = dfg_values_bytes(computed, 128);
        std::ofstream("dfg128.bin", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        ADD_FAILURE() << FOGMAP_DATA_DIR "/dfg128.bin is " << (read ? "another quadrature's" : "missing or damaged")
                      << ": copy the fresh one, dfg128.bin in the test's working folder, over it";
    }
    // A damaged or other-size file is refused, the values left alone.
    std::vector<DfgValue> untouched{{0.5, 0.25}};
    EXPECT_FALSE(read_dfg_values(FOGMAP_DATA_DIR "/dfg128.bin", 64, untouched));
    EXPECT_FALSE(read_dfg_values(FOGMAP_DATA_DIR "/no-such-file.bin", 128, untouched));
    EXPECT_EQ(untouched.size(), 1u);
}

TEST(Dfg, IsBoundedAndSmoothWhereLobesAreSharp) {
    // Energy: A + B <= 1 (single scattering loses some); a mirror at normal
    // incidence reflects F0 exactly (A -> 1, B -> 0).
    for (double r : {0.02, 0.1, 0.5, 1.0})
        for (double nv : {0.01, 0.2, 0.6, 1.0}) {
            const DfgValue d = dfg_integral(nv, r);
            EXPECT_GE(d.scale, 0.0);
            EXPECT_GE(d.bias, 0.0);
            EXPECT_LE(d.scale + d.bias, 1.0 + 1e-9) << r << " " << nv;
        }
    const DfgValue mirror = dfg_integral(1.0, 0.02);
    EXPECT_NEAR(mirror.scale, 1.0, 2e-3);
    EXPECT_NEAR(mirror.bias, 0.0, 1e-6);
    // The tables hold the integrals in the layouts dfg.h states.
    const std::vector<DfgValue> table = dfg_values(16);
    EXPECT_EQ(table.size(), 256u);
    const std::vector<float> split = dfg_table(table, DfgLayout::Split), multi = dfg_table(table, DfgLayout::Multiscatter);
    for (size_t i = 0; i < table.size(); ++i) {
        EXPECT_FLOAT_EQ(split[2 * i], static_cast<float>(table[i].scale));
        EXPECT_FLOAT_EQ(multi[2 * i], static_cast<float>(table[i].bias));
        EXPECT_FLOAT_EQ(multi[2 * i + 1], static_cast<float>(table[i].scale + table[i].bias));
    }
}

TEST(Chain, RoughnessMappings) {
    // Filament: lod / (N - 1) = r (2 - r); cmgen's 5 levels print r = 0, 0.134, 0.293, 0.5, 1.
    const double filament[5] = {0.0, 0.1339746, 0.2928932, 0.5, 1.0};
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(level_roughness(i, 5, RoughnessMapping::Filament), filament[i], 1e-7);
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(level_roughness(i, 5, RoughnessMapping::Linear), i / 4.0, 1e-15);
    EXPECT_EQ(chain_levels(256, 16), 5);
    EXPECT_EQ(chain_levels(16, 16), 1);
    EXPECT_THROW(chain_levels(200, 16), Error);
    EXPECT_EQ(default_cube_size(1024), 256);
    EXPECT_EQ(default_cube_size(2048), 512);
    EXPECT_EQ(default_cube_size(64), 16);
}

TEST(Chain, FootprintMeanKeepsTheEnergy) {
    // A one-pixel sun and a sky: sum over texels of value x solid angle is
    // the map's integral, to the k x k sampling of each footprint.
    const int w = 128, h = 64;
    Image map{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3, 0.0f)};
    const LatLongGrid g{w, h};
    double energy = 0.0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float v = (x == 40 && y == 20) ? 1e5f : 0.5f + 0.01f * y;
            for (int c = 0; c < 3; ++c) map.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = v;
            energy += v * g.cell_solid_angle(y);
        }
    const CubeLevel level = cube_footprint_mean(map, 16);
    double sum = 0.0;
    for (int f = 0; f < kCubeFaces; ++f)
        for (int j = 0; j < 16; ++j)
            for (int i = 0; i < 16; ++i) sum += level.rgb[3 * ((static_cast<size_t>(f) * 16 + j) * 16 + i)] * cube_texel_solid_angle(i, j, 16);
    EXPECT_NEAR(sum / energy, 1.0, 3e-3);
}

uint32_t u32(const std::vector<uint8_t>& b, size_t at) { return b[at] | b[at + 1] << 8 | b[at + 2] << 16 | static_cast<uint32_t>(b[at + 3]) << 24; }
uint64_t u64(const std::vector<uint8_t>& b, size_t at) { return u32(b, at) | static_cast<uint64_t>(u32(b, at + 4)) << 32; }

TEST(Ktx2, LayoutIsTheSpecification) {
    std::vector<CubeLevel> levels;
    for (int size : {4, 2, 1}) {
        CubeLevel l;
        l.size = size;
        for (int t = 0; t < kCubeFaces * size * size; ++t)
            for (int c = 0; c < 3; ++c) l.rgb.push_back(static_cast<float>(size * 1000 + t * 3 + c));
        levels.push_back(l);
    }
    for (KtxFormat format : {KtxFormat::Rgba16f, KtxFormat::Rgba32f}) {
        const std::vector<uint8_t> b = ktx2_cube(levels, format, {{"fogmap:roughness", "0 0.5 1"}}).bytes;
        const uint8_t id[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n'};
        ASSERT_EQ(std::memcmp(b.data(), id, 12), 0);
        EXPECT_EQ(u32(b, 12), format == KtxFormat::Rgba16f ? 97u : 109u);
        EXPECT_EQ(u32(b, 20), 4u);   // width
        EXPECT_EQ(u32(b, 36), 6u);   // faces
        EXPECT_EQ(u32(b, 40), 3u);   // levels
        const uint32_t texel = format == KtxFormat::Rgba16f ? 8 : 16;
        // Level 2 (the smallest) comes first in the file, level 0 last.
        EXPECT_LT(u64(b, 80 + 24 * 2), u64(b, 80 + 24 * 1));
        EXPECT_LT(u64(b, 80 + 24 * 1), u64(b, 80));
        for (int level = 0; level < 3; ++level) {
            const size_t at = u64(b, 80 + 24 * level), length = u64(b, 80 + 24 * level + 8);
            const int size = 4 >> level;
            EXPECT_EQ(at % texel, 0u);
            EXPECT_EQ(length, static_cast<size_t>(6) * size * size * texel);
            // Face 5's last texel, channel B: value size * 1000 + t * 3 + 2; alpha 1.
            const size_t t = static_cast<size_t>(6) * size * size - 1;
            float blue, alpha;
            if (format == KtxFormat::Rgba32f) {
                std::memcpy(&blue, b.data() + at + 16 * t + 8, 4);
                std::memcpy(&alpha, b.data() + at + 16 * t + 12, 4);
            } else {
                Imath::half hb, ha;
                hb.setBits(static_cast<uint16_t>(b[at + 8 * t + 4] | b[at + 8 * t + 5] << 8));
                ha.setBits(static_cast<uint16_t>(b[at + 8 * t + 6] | b[at + 8 * t + 7] << 8));
                blue = hb, alpha = ha;
            }
            const float exact = static_cast<float>(size * 1000 + t * 3 + 2);
            EXPECT_EQ(blue, format == KtxFormat::Rgba32f ? exact : static_cast<float>(Imath::half(exact))) << "level " << level;
            EXPECT_EQ(alpha, 1.0f);
        }
        // Key/value data: KTXwriter and ours, sorted by key.
        const std::string kvd(b.begin() + u32(b, 56), b.begin() + u32(b, 56) + u32(b, 60));
        EXPECT_LT(kvd.find("KTXwriter"), kvd.find("fogmap:roughness"));  // 'K' < 'f'
        EXPECT_NE(kvd.find(std::string("0 0.5 1\0", 8)), std::string::npos);
    }
}

// The reader fogview uses takes back what the writer wrote (the writer's
// layout is checked above and by ktx-parse): values, faces, levels, keys;
// a damaged file is refused with its name.
TEST(Ktx2, ReaderTakesBackTheWritersFiles) {
    std::vector<CubeLevel> levels;
    for (int size : {4, 2, 1}) {
        CubeLevel l{size, {}};
        for (int t = 0; t < kCubeFaces * size * size; ++t)
            for (int c = 0; c < 3; ++c) l.rgb.push_back(0.37f * static_cast<float>(size * 100 + t * 3 + c));
        levels.push_back(l);
    }
    for (KtxFormat format : {KtxFormat::Rgba16f, KtxFormat::Rgba32f}) {
        const Ktx2Texture t = read_ktx2(ktx2_cube(levels, format, {{"fogmap:roughness", "0 0.5 1"}}).bytes, "cube.ktx2");
        EXPECT_EQ(t.size, 4);
        EXPECT_EQ(t.faces, 6);
        EXPECT_EQ(t.channels, 4);
        ASSERT_EQ(t.levels.size(), 3u);
        EXPECT_EQ(t.value("fogmap:roughness"), "0 0.5 1");
        for (size_t level = 0; level < 3; ++level)
            for (size_t i = 0; i < levels[level].rgb.size() / 3; ++i)
                for (int c = 0; c < 4; ++c) {
                    const float want = c == 3 ? 1.0f : levels[level].rgb[3 * i + c];
                    EXPECT_EQ(t.levels[level][4 * i + c], format == KtxFormat::Rgba32f ? want : static_cast<float>(Imath::half(want)));
                }
    }
    const std::vector<float> rg = {0.25f, 0.5f, 0.75f, 1.0f, 0.1f, 0.2f, 0.3f, 0.4f};
    const Ktx2Texture table = read_ktx2(ktx2_rg_table(2, rg, KtxFormat::Rgba32f, {}).bytes, "dfg.ktx2");
    EXPECT_EQ(table.vk_format, 103u);
    EXPECT_EQ(table.faces, 1);
    EXPECT_EQ(table.levels.at(0), rg);
    std::vector<uint8_t> damaged = ktx2_cube(levels, KtxFormat::Rgba16f, {}).bytes;
    damaged.resize(damaged.size() / 2);
    try {
        read_ktx2(damaged, "cut.ktx2");
        ADD_FAILURE() << "a truncated file was read";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("cut.ktx2"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace fogmap
