// The engine cubes (ibl.ktx2's GGX chain, ibl_irradiance.ktx2) against
// direct quadrature at every texel of every level above 0 and every face:
// max error <= 2X and median <= X/10 of the bound X (|truth| + 1e-3 mean),
// no negative texel, on the hard maps at Tsv 0, 0.5 and 3. The truth is the
// lobe's definition (reference::ggx, the clamped cosine over pi) integrated
// over the pixels of fogged.exr, the map the cubes filter.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>

#include "accuracy_maps.h"
#include "core/parallel.h"
#include "engine/cube.h"
#include "engine/ibl_chain.h"
#include "image_files.h"
#include "pipeline/convolve.h"
#include "reference/direct_quadrature.h"
#include "scratch.h"

namespace fs = std::filesystem;
using namespace fogmap;

namespace {
constexpr double kPi = std::numbers::pi;
// 32x16 inputs (worked on 5 times finer, a band of 39): every texel's truth
// sums 512 cells, and the near-far split still takes roughness 0.293.
constexpr int kW = 32;

// The levels of an RGBA32F KTX2 cube (layout: engine/ktx2.h, checked by
// tests/test_engine.cpp and by ktx-parse in tests/ktx_parse.cmake).
std::vector<CubeLevel> read_ktx2(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    const std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto u32 = [&](size_t at) { return b[at] | b[at + 1] << 8 | b[at + 2] << 16 | static_cast<uint32_t>(b[at + 3]) << 24; };
    EXPECT_EQ(u32(12), 109u) << path << ": not RGBA32F";
    std::vector<CubeLevel> levels(u32(40));
    for (size_t i = 0; i < levels.size(); ++i) {
        const size_t at = u32(80 + 24 * i);
        levels[i].size = static_cast<int>(std::max<uint32_t>(1, u32(20) >> i));
        const size_t texels = static_cast<size_t>(kCubeFaces) * levels[i].size * levels[i].size;
        for (size_t t = 0; t < texels; ++t) {
            float rgba[4];
            std::memcpy(rgba, b.data() + at + 16 * t, 16);
            levels[i].rgb.insert(levels[i].rgb.end(), rgba, rgba + 3);
        }
    }
    return levels;
}

// The truth at each direction. A zonal kernel on a lat-long grid of width
// 4n gives the same weights to directions related by the grid's symmetries
// (y -> -y, quarter turns about +y, x -> -x), with the pixels moved alike:
// each orbit's weights are integrated once, for its member in 0 <= x <= z, y >= 0.
std::vector<std::array<double, 3>> truth_at(const Image& map, const reference::RefKernel& k, const std::vector<Vec3>& dirs) {
    EXPECT_EQ(map.width % 4, 0);
    const int w = map.width, h = map.height;
    struct Image_of {
        bool flip = false, mirror = false;
        int turns = 0;
    };
    std::map<std::array<long long, 3>, std::vector<std::pair<size_t, Image_of>>> orbits;
    for (size_t i = 0; i < dirs.size(); ++i) {
        Vec3 d = dirs[i];
        Image_of g;
        if (d.y < 0) d.y = -d.y, g.flip = true;
        while (!(d.z >= std::abs(d.x))) d = {d.z, d.y, -d.x}, ++g.turns;  // lon + pi/2
        if (d.x < 0) d.x = -d.x, g.mirror = true;
        orbits[{std::llround(d.x * 1e9), std::llround(d.y * 1e9), std::llround(d.z * 1e9)}].push_back({i, g});
    }
    std::vector<const std::vector<std::pair<size_t, Image_of>>*> list;
    for (const auto& [key, members] : orbits) list.push_back(&members);
    std::vector<std::array<double, 3>> truth(dirs.size());
    parallel_for(static_cast<int>(list.size()), [&](int o) {
        const auto& members = *list[o];
        // The canonical member's weights over every cell.
        Vec3 d = dirs[members.front().first];
        const Image_of& g0 = members.front().second;
        if (g0.flip) d.y = -d.y;
        for (int t = 0; t < g0.turns; ++t) d = {d.z, d.y, -d.x};
        if (g0.mirror) d.x = -d.x;
        std::vector<double> weight(static_cast<size_t>(w) * h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                weight[static_cast<size_t>(y) * w + x] = reference::detail::cell_truth(k, {d.x, d.y, d.z}, reference::detail::u_of(y + 1, h),
                                                                                       reference::detail::u_of(y, h), reference::detail::lon_of(x + 1, w),
                                                                                       reference::detail::lon_of(x, w));
        for (const auto& [i, g] : members) {
            std::array<double, 3> sum{0, 0, 0};
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    // Pixel (x, y) of this member is pixel (gx, gy) of the canonical one.
                    const int gy = g.flip ? h - 1 - y : y;
                    int gx = ((x - g.turns * (w / 4)) % w + w) % w;  // a quarter turn: lon + pi/2, column - W/4
                    if (g.mirror) gx = w - 1 - gx;
                    const double wt = weight[static_cast<size_t>(gy) * w + gx];
                    for (int c = 0; c < 3; ++c) sum[c] += wt * map.rgb[3 * (static_cast<size_t>(y) * w + x) + c];
                }
            truth[i] = sum;
        }
    });
    return truth;
}

// Truth at every texel of a level, and the errors.
test::Stats check_level(const CubeLevel& got, const Image& fogged, const reference::RefKernel& k, float& lowest) {
    const std::vector<Vec3> dirs = cube_directions(got.size);
    const std::vector<std::array<double, 3>> truth = truth_at(fogged, k, dirs);
    // The bound's floor: 1e-3 of the output's mean, which for a lobe of unit
    // integral is the map's mean (the cosine over pi's is the map's too).
    double mean[3];
    test::latlong_mean(fogged, mean);
    std::vector<double> e;
    lowest = INFINITY;
    for (size_t i = 0; i < dirs.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const double v = got.rgb[3 * i + c];
            lowest = std::min(lowest, static_cast<float>(v));
            e.push_back(std::abs(v - truth[i][c]) / (std::abs(truth[i][c]) + 1e-3 * mean[c] + 1e-30));
        }
    return test::stats_of(std::move(e));
}

reference::RefKernel cosine_over_pi() {
    reference::RefKernel k = reference::clamped_cosine();
    k.k = [](double g) { return std::max(std::cos(g), 0.0) / kPi; };
    return k;
}

void cubes_at(double tsv, const std::string& folder) {
    const double X = 1e-3;
    const fs::path dir = test::scratch_dir(folder);
    int failures = 0;
    for (const auto& [name, map] : test::accuracy_maps(kW, FOGMAP_SAMPLE_MAP)) {
        ConvolveOptions o;
        o.input = name;
        o.output_dir = (dir / name).string();
        o.tsv = tsv;
        o.outputs = {OutputKind::Fogged, OutputKind::Ibl, OutputKind::IblIrradiance, OutputKind::Report};
        o.cube_size = 16;   // levels 16 (the footprint), 8 (roughness 0.293: the near-far split), 4 (roughness 1)
        o.cube_min_size = 4;
        o.irradiance_cube_size = 4;
        o.ktx_format = KtxFormat::Rgba32f;
        const ConvolveResult result = run_convolve(map, o);
        const Image fogged = test::read_rgb((fs::path(o.output_dir) / "fogged.exr").string());
        const std::vector<CubeLevel> chain = read_ktx2((fs::path(o.output_dir) / "ibl.ktx2").string());
        ASSERT_EQ(chain.size(), 3u);
        // A level outside the bound passes only if report.json warns about it
        // (its own estimate may be higher than what is measured, never lower).
        auto warned = [&](const std::string& what) {
            for (const std::string& w : result.warnings)
                if (w.find(what) != std::string::npos) return true;
            return false;
        };
        auto report = [&](const std::string& what, const test::Stats& s, float lowest, const std::string& warning_key) {
            const bool within = s.max <= 2 * X && s.median <= X / 10;
            const bool ok = (within || warned(warning_key)) && lowest >= 0.0f;
            std::printf("  Tsv %-3g %-14s %-24s max %.2e p99 %.2e median %.2e%s\n", tsv, name.c_str(), what.c_str(), s.max, s.p99, s.median,
                        lowest < 0 ? "  NEGATIVE" : "");
            EXPECT_TRUE(ok) << name << " Tsv " << tsv << " " << what << ": max " << s.max << " median " << s.median << " min " << lowest;
            failures += !ok;
        };
        for (size_t level = 1; level < chain.size(); ++level) {
            const double r = level_roughness(static_cast<int>(level), static_cast<int>(chain.size()), RoughnessMapping::Filament);
            float lowest;
            const test::Stats s = check_level(chain[level], fogged, reference::ggx(r), lowest);
            char what[64];
            std::snprintf(what, sizeof what, "ibl level %zu (r %.3f)", level, r);
            report(what, s, lowest, "level of size " + std::to_string(chain[level].size) + " ");
        }
        float lowest;
        const test::Stats s = check_level(read_ktx2((fs::path(o.output_dir) / "ibl_irradiance.ktx2").string()).at(0), fogged, cosine_over_pi(), lowest);
        report("ibl_irradiance (E/pi)", s, lowest, "the irradiance cube");
        for (const std::string& w : result.warnings) std::printf("    warning: %s\n", w.c_str());
    }
    EXPECT_EQ(failures, 0);
}

}  // namespace

TEST(EngineAccuracy, EveryTexelClearDay) { cubes_at(0.0, "engine-tsv0"); }
TEST(EngineAccuracy, EveryTexelThinFog) { cubes_at(0.5, "engine-tsv0.5"); }
TEST(EngineAccuracy, EveryTexelThickFog) { cubes_at(3.0, "engine-tsv3"); }
