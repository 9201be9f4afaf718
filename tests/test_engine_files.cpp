// The engine files through real readers: Filament's image::KtxBundle reads
// ibl.ktx (cmgen's KTX1 layout) and its "sh" key; the SH agree with what
// cmgen itself computes from the same map (its --sh-shader form, no
// window); ibl.ktx's texels are ibl.ktx2's at R11G11B10F precision.
// OpenImageIO reads the OpenEXR cubes (ibl.exr, every mip level) and their
// texels are ibl.ktx2's, and the lat-long lobe's in the same direction.
#include <gtest/gtest.h>
#include <image/KtxBundle.h>
#include <OpenEXR/ImfEnvmap.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <OpenImageIO/imageio.h>

#include "core/error.h"
#include "engine/cube.h"
#include "engine/cube_exr.h"
#include "engine/direction_filter.h"
#include "engine/ibl_chain.h"
#include "engine/ktx2.h"
#include "image_files.h"
#include "pipeline/convolve.h"
#include "scratch.h"

namespace fs = std::filesystem;
using namespace fogmap;

namespace {

std::vector<uint8_t> bytes_of(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// An unsigned float of 5 exponent bits and `mantissa` bits.
float small_float(uint32_t v, int mantissa) {
    const int e = static_cast<int>(v >> mantissa) & 0x1f, m = static_cast<int>(v & ((1u << mantissa) - 1));
    if (e == 0) return std::ldexp(static_cast<float>(m), -14 - mantissa);
    return std::ldexp(1.0f + static_cast<float>(m) / (1 << mantissa), e - 15);
}

std::vector<std::array<double, 3>> parse_triples(const std::string& text) {
    std::vector<std::array<double, 3>> out;
    std::istringstream in(text);
    std::array<double, 3> t;
    while (in >> t[0] >> t[1] >> t[2]) out.push_back(t);
    return out;
}

// cmgen's lines: "( r, g, b); // L00, irradiance, pre-scaled base".
std::vector<std::array<double, 3>> parse_cmgen_sh(const fs::path& path) {
    std::ifstream in(path);
    std::vector<std::array<double, 3>> out;
    for (std::string line; std::getline(in, line);) {
        std::array<double, 3> t;
        if (std::sscanf(line.c_str(), " ( %lf , %lf , %lf )", &t[0], &t[1], &t[2]) == 3) out.push_back(t);
    }
    return out;
}

// The sample map box-filtered to `width` x width/2, written into `dir`: the input of a test's run.
std::string city_input(const fs::path& dir, int width) {
    const Image city = test::read_rgb(FOGMAP_SAMPLE_MAP);
    const std::string input = (dir / ("city" + std::to_string(width) + ".exr")).string();
    EXPECT_TRUE(test::write_rgb(input, test::box_filtered(city, city.width / width)));
    return input;
}

TEST(EngineFiles, KtxBundleReadsTheKtx1AndItsSh) {
    const fs::path dir = test::scratch_dir("engine-files");
    const std::string input = city_input(dir, 256);
    ConvolveOptions o;
    o.input = input;
    o.output_dir = (dir / "out").string();
    o.tsv = 0.0;
    o.outputs = {OutputKind::Ibl, OutputKind::IblKtx1, OutputKind::Sh, OutputKind::Report};
    o.cube_size = 32;
    o.ktx_format = KtxFormat::Rgba32f;
    run_convolve(o);

    const std::vector<uint8_t> ktx = bytes_of(dir / "out" / "ibl.ktx");
    image::KtxBundle bundle(ktx.data(), static_cast<uint32_t>(ktx.size()));
    EXPECT_TRUE(bundle.isCubemap());
    EXPECT_EQ(bundle.getNumMipLevels(), 2u);  // 32, 16: down to cmgen's smallest, 16
    EXPECT_EQ(bundle.getInfo().pixelWidth, 32u);
    EXPECT_EQ(bundle.getInfo().glInternalFormat, 0x8C3Au);  // GL_R11F_G11F_B10F, as cmgen
    const std::vector<uint8_t> skybox = bytes_of(dir / "out" / "ibl_skybox.ktx");
    image::KtxBundle sky(skybox.data(), static_cast<uint32_t>(skybox.size()));
    EXPECT_EQ(sky.getNumMipLevels(), 1u);

    // Texels: ibl.ktx2 (RGBA32F, its layout checked by ktx-parse) at R11G11B10F precision.
    const std::vector<uint8_t> k2 = bytes_of(dir / "out" / "ibl.ktx2");
    auto u64 = [&](size_t at) {
        uint64_t v = 0;
        std::memcpy(&v, k2.data() + at, 8);
        return v;
    };
    for (uint32_t level = 0; level < 2; ++level) {
        const int size = 32 >> level;
        const size_t at = u64(80 + 24 * level);
        for (uint32_t face = 0; face < 6; ++face) {
            uint8_t* data = nullptr;
            uint32_t length = 0;
            ASSERT_TRUE(bundle.getBlob({level, 0, face}, &data, &length));
            ASSERT_EQ(length, static_cast<uint32_t>(4 * size * size));
            for (int t = 0; t < size * size; ++t) {
                uint32_t packed;
                std::memcpy(&packed, data + 4 * t, 4);
                const float got[3] = {small_float(packed & 0x7ff, 6), small_float((packed >> 11) & 0x7ff, 6), small_float(packed >> 22, 5)};
                for (int c = 0; c < 3; ++c) {
                    float want;
                    std::memcpy(&want, k2.data() + at + 16 * (static_cast<size_t>(face) * size * size + t) + 4 * c, 4);
                    // 6 mantissa bits (5 for blue): within 2^-6 (2^-5) of the value, rounded.
                    EXPECT_NEAR(got[c], want, std::ldexp(std::abs(want), c == 2 ? -6 : -7) + 1e-6f) << "level " << level << " face " << face << " texel " << t;
                }
            }
        }
    }

    // The "sh" key is sh.json's Filament form.
    const char* sh_text = bundle.getMetadata("sh");
    ASSERT_NE(sh_text, nullptr);
    const std::vector<std::array<double, 3>> sh = parse_triples(sh_text);
    ASSERT_EQ(sh.size(), 9u);
    std::ifstream js(dir / "out" / "sh.json");
    const auto json = nlohmann::json::parse(js);
    for (int i = 0; i < 9; ++i)
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(sh[i][c], json.at("filament_prescaled").at(i).at(c).get<double>(), 1e-7) << i;

    // cmgen on the same map (its resampling to a cube and its own SH
    // quadrature: a few percent apart, the same signs and orientation; an
    // axis or sign wrong would be off by the whole coefficient).
    const fs::path cmgen_sh = dir / "cmgen_sh.txt";
    const std::string command = std::string(CMGEN) + " --quiet --sh=3 --sh-shader --sh-window=no --sh-output=" + cmgen_sh.string() + " " + input + " > /dev/null 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    const std::vector<std::array<double, 3>> theirs = parse_cmgen_sh(cmgen_sh);
    ASSERT_EQ(theirs.size(), 9u);
    for (int i = 0; i < 9; ++i)
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(sh[i][c], theirs[i][c], 0.05 * std::abs(theirs[0][c]) + 0.05 * std::abs(theirs[i][c])) << "coefficient " << i;
}

// A float RGB level of an EXR, read by OpenImageIO.
std::vector<float> read_level(OIIO::ImageInput& in, int level, OIIO::ImageSpec& spec) {
    EXPECT_TRUE(in.seek_subimage(0, level));
    spec = in.spec(0, level);
    std::vector<float> rgb(static_cast<size_t>(spec.width) * spec.height * 3);
    EXPECT_TRUE(in.read_image(0, level, 0, 3, OIIO::TypeDesc::FLOAT, rgb.data()));
    return rgb;
}

TEST(EngineFiles, CubeExrIsTheChainAndTheLatLongLobesInOpenExrsLayout) {
    const fs::path dir = test::scratch_dir("engine-cube-exr");
    const std::string input = city_input(dir, 128);
    // A chain 16 .. 2 at the linear mapping (r = 0, 1/3, 2/3, 1), and the
    // lat-long maps of the same GGX lobes to compare in each direction.
    char r23[64];
    std::snprintf(r23, sizeof r23, "ggx:roughness=%.17g", level_roughness(2, 4, RoughnessMapping::Linear));
    ConvolveOptions o;
    o.input = input;
    o.output_dir = (dir / "out").string();
    o.tsv = 0.5;
    o.outputs = {OutputKind::Ibl, OutputKind::IblExr, OutputKind::Specular, OutputKind::Report};
    o.lobes = {r23, "ggx:roughness=1"};
    o.cube_size = 16;
    o.cube_min_size = 2;
    o.roughness_mapping = RoughnessMapping::Linear;
    o.ktx_format = KtxFormat::Rgba32f;
    o.write.compression = "zip";
    const ConvolveResult result = run_convolve(o);

    auto in = OIIO::ImageInput::open((dir / "out" / "ibl.exr").string());
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& top = in->spec(0, 0);
    EXPECT_EQ(top.width, 16);
    EXPECT_EQ(top.height, 96);
    EXPECT_EQ(top.get_string_attribute("textureformat"), "CubeFace Environment");  // OpenImageIO's name for envmap = cube
    EXPECT_EQ(top.get_int_attribute("oiio:sampleborder", -1), 0);                  // texels at cell centres
    EXPECT_EQ(top.get_int_attribute("fogmap:chain_levels"), 4);
    int levels = 0;
    while (in->seek_subimage(0, levels)) ++levels;
    EXPECT_EQ(levels, 7);  // 16 .. 1, then 1 x 3 and 1 x 1 (OpenEXR's rounded-down mip levels of 16 x 96)

    // Each chain level is ibl.ktx2's RGBA32F level, texel for texel.
    const std::vector<uint8_t> k2 = bytes_of(dir / "out" / "ibl.ktx2");
    for (int level = 0; level < 4; ++level) {
        OIIO::ImageSpec spec;
        const std::vector<float> rgb = read_level(*in, level, spec);
        const int size = 16 >> level;
        ASSERT_EQ(spec.width, size);
        uint64_t at = 0;
        std::memcpy(&at, k2.data() + 80 + 24 * level, 8);
        const OpenExrCubeLayout layout = openexr_cube_layout(size);
        for (size_t p = 0; p < layout.gl_texel.size(); ++p)
            for (int c = 0; c < 3; ++c) {
                float want;
                std::memcpy(&want, k2.data() + at + 16 * layout.gl_texel[p] + 4 * c, 4);
                ASSERT_EQ(rgb[3 * p + c], want) << "level " << level << " pixel " << p;
            }
    }

    // Levels 2 and 3 against the lat-long maps of their lobes, read
    // bicubically at each pixel's direction: equal within the reading
    // (smooth lobes on a 128 x 64 map: measured 3e-4 of the level's
    // maximum; allowed 3e-3). A face mirrored (z negated) is 30x further off.
    for (int level : {2, 3}) {
        OIIO::ImageSpec spec;
        const std::vector<float> rgb = read_level(*in, level, spec);
        // The lobes' maps, in the order asked for, after ibl.ktx2 and ibl.exr's two.
        std::vector<std::string> lobe_files;
        for (const OutputRecord& r : result.outputs)
            if (r.file.rfind("ggx", 0) == 0) lobe_files.push_back(r.file);
        ASSERT_EQ(lobe_files.size(), 2u);
        const std::string stem = lobe_files[level - 2];
        const Image lobe = test::read_rgb((dir / "out" / stem).string());
        const OpenExrCubeLayout layout = openexr_cube_layout(spec.width);
        double peak = 0, worst = 0, mirrored = 0;
        for (float v : rgb) peak = std::max<double>(peak, v);
        for (size_t p = 0; p < layout.direction.size(); ++p) {
            const Vec3 d = layout.direction[p], flipped{d.x, d.y, -d.z};
            for (int c = 0; c < 3; ++c) {
                worst = std::max(worst, std::abs(rgb[3 * p + c] - interpolate_latlong(lobe, d, c)));
                mirrored = std::max(mirrored, std::abs(rgb[3 * p + c] - interpolate_latlong(lobe, flipped, c)));
            }
        }
        EXPECT_LT(worst, 3e-3 * peak) << "level " << level;
        EXPECT_GT(mirrored, 10 * 3e-3 * peak) << "level " << level;
        std::printf("level %d: worst %.3g of the peak, mirrored %.3g\n", level, worst / peak, mirrored / peak);
    }

    // OpenImageIO's environment() takes every map as lat-long (2.4's
    // environment.cpp sets LayoutLatLong whatever the file holds), so a
    // cube is checked through its pixels above, and fogmap itself refuses
    // it as an input.
    o.input = (dir / "out" / "ibl.exr").string();
    o.output_dir = (dir / "again").string();
    EXPECT_THROW(run_convolve(o), Error);
}

// The chain at any Tsv (--outputs ibl-runtime): e^-T chain(L) + T e^-T
// sum_k c_k(T) chain(b_k), with c_k read from ibl_runtime.json by its
// documented Catmull-Rom, against the chain made directly at T, texel by
// texel (the bound's scale |truth| + 1e-3 mean): max within 2X and median
// X/10, the engine chain's own acceptance, at Tsv off the table's rows
// (levels above 0; level 0 below).
TEST(EngineFiles, RuntimeChainIsTheChainAtAnyTsv) {
    const fs::path dir = test::scratch_dir("engine-ibl-runtime");
    const std::string input = city_input(dir, 256);
    ConvolveOptions o;
    o.input = input;
    o.output_dir = (dir / "runtime").string();
    o.outputs = {OutputKind::IblRuntime, OutputKind::Report};
    o.cube_size = 16;
    o.cube_min_size = 4;
    run_convolve(o);
    std::ifstream js(dir / "runtime" / "ibl_runtime.json");
    const auto json = nlohmann::json::parse(js);
    const int rank = json.at("rank"), rows = json.at("rows");
    EXPECT_LE(rank, 8);  // "a few maps": the background column alone (every depth takes 15)
    {
        std::ifstream rj(dir / "runtime" / "report.json");
        EXPECT_TRUE(json.at("met").get<bool>()) << nlohmann::json::parse(rj).at("warnings").dump();
    }
    auto read = [](const fs::path& p) { return read_ktx2(bytes_of(p), p.string()); };
    const Ktx2Texture L = read(dir / "runtime" / "ibl_runtime" / "L.ktx2");
    std::vector<Ktx2Texture> b;
    for (int k = 0; k < rank; ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "b%02d.ktx2", k);
        b.push_back(read(dir / "runtime" / "ibl_runtime" / name));
    }
    const double lo = json.at("tsv_range").at(0), hi = json.at("tsv_range").at(1);
    for (double T : {0.3, 2.2, 7.0}) {
        // c_k(T): Catmull-Rom across rows in r = ln T + T (ibl_runtime.json's rows_formula).
        auto r = [](double t) { return std::log(t) + t; };
        const double u = (r(std::clamp(T, lo, hi)) - r(lo)) / (r(hi) - r(lo)) * (rows - 1);
        const int i = std::min(static_cast<int>(u), rows - 2);
        const double f = u - i;
        auto row = [&](int n, int k) -> double {
            const auto& c = json.at("coefficients");
            if (n < 0) return 2.0 * c.at(0).at(k).get<double>() - c.at(1).at(k).get<double>();
            if (n >= rows) return 2.0 * c.at(rows - 1).at(k).get<double>() - c.at(rows - 2).at(k).get<double>();
            return c.at(n).at(k).get<double>();
        };
        std::vector<double> coefficient(rank);
        for (int k = 0; k < rank; ++k) {
            const double p0 = row(i - 1, k), p1 = row(i, k), p2 = row(i + 1, k), p3 = row(i + 2, k);
            coefficient[k] = 0.5 * (2 * p1 + (p2 - p0) * f + (2 * p0 - 5 * p1 + 4 * p2 - p3) * f * f + (3 * p1 - p0 - 3 * p2 + p3) * f * f * f);
        }
        ConvolveOptions d = o;
        d.tsv = T;
        d.outputs = {OutputKind::Ibl};
        d.ktx_format = KtxFormat::Rgba32f;
        d.output_dir = (dir / ("direct" + std::to_string(T))).string();
        run_convolve(d);
        const Ktx2Texture truth = read(fs::path(d.output_dir) / "ibl.ktx2");
        ASSERT_EQ(truth.levels.size(), L.levels.size());
        for (size_t level = 0; level < L.levels.size(); ++level) {
            const std::vector<float>& t = truth.levels[level];
            const size_t texels = t.size() / 4;
            double mean[3] = {0, 0, 0};
            for (size_t q = 0; q < texels; ++q)
                for (int c = 0; c < 3; ++c) mean[c] += t[4 * q + c] / texels;
            std::vector<double> errors;
            for (size_t q = 0; q < texels; ++q)
                for (int c = 0; c < 3; ++c) {
                    double v = std::exp(-T) * L.levels[level][4 * q + c];
                    for (int k = 0; k < rank; ++k) v += T * std::exp(-T) * coefficient[k] * b[k].levels[level][4 * q + c];
                    errors.push_back(std::abs(v - t[4 * q + c]) / (std::abs(t[4 * q + c]) + 1e-3 * mean[c]));
                }
            std::sort(errors.begin(), errors.end());
            const double worst = errors.back(), median = errors[errors.size() / 2];
            // Level 0, the footprint mean, is not held to the bound (docs/design.md
            // section 17) and is not linear in the map: each map's own bright
            // pixels are scattered, the rest sampled, and at Tsv 7 the fogged
            // map's sun (e^-7 of the clear one's) falls below the threshold. Measured 1e-2.
            EXPECT_LE(worst, level == 0 ? 3e-2 : 2e-3) << "Tsv " << T << " level " << level;
            EXPECT_LE(median, 1e-4) << "Tsv " << T << " level " << level;
            std::printf("ibl-runtime at Tsv %.2f, level %zu: max %.3g, median %.3g of the bound\n", T, level, worst, median);
        }
    }
}

}  // namespace
