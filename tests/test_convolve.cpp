// The convolve pipeline end to end, on maps the tests make themselves.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "bench/io_floor.h"
#include "core/zonal.h"
#include "image_files.h"
#include "scratch.h"
#include "pipeline/convolve.h"
#include "pipeline/runtime_output.h"
#include "pixel/split.h"
#include "sh/latlong_sh.h"
#include "core/kernel.h"

namespace fs = std::filesystem;
using namespace fogmap;
constexpr double kPi = std::numbers::pi;

namespace {

fs::path scratch(const std::string& name) { return test::scratch_dir(name); }

using test::write_latlong;

PixelBuffer read_pixels(const std::string& path, int& w, int& h) {
    Image img = test::read_rgb(path);
    w = img.width;
    h = img.height;
    return img.rgb;
}

std::string slurp(const fs::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

}  // namespace

// White furnace: constant radiance 1 in, so the airlight is the PSF's
// integral Lambda_0 everywhere, fogged = e^-T + Lambda_0, the normalised
// Phong maps equal fogged, and irradiance = pi * fogged (E of uniform radiance).
TEST(Convolve, WhiteFurnace) {
    const fs::path dir = scratch("furnace");
    ConvolveOptions o;
    o.input = write_latlong(dir, "white.exr", 64, 32, [](const double*) { return 1.0; });
    o.output_dir = (dir / "out").string();
    o.tsv = 0.7;
    o.lobes = phong_lobes({1, 16});
    run_convolve(o);
    const double lambda0 = zonal_psf_exact(0.7, 0)[0], fogged = std::exp(-0.7) + lambda0;
    const std::pair<const char*, double> expected[] = {{"airlight.exr", lambda0}, {"fogged.exr", fogged}, {"irradiance.exr", kPi * fogged},
                                                       {"specular_s0001.exr", fogged}, {"specular_s0016.exr", fogged}};
    for (const auto& [file, value] : expected) {
        int w, h;
        // 5e-5: the split method's far kernel, band-limited, leaves a residual
        // beyond the near disc (docs/design.md section 8), 1.6e-5 measured here.
        for (float v : read_pixels((dir / "out" / file).string(), w, h)) ASSERT_NEAR(v / value, 1.0, 5e-5) << file;
    }
}

// With Tsv = 0 fogged is the input; sh.json then holds the map's own real SH.
// L = z (longitude 0, the SH frame's x) has c_11 = sqrt(4 pi / 3) and nothing else.
TEST(Convolve, ShJsonConventionAndClearDay) {
    const fs::path dir = scratch("sh");
    ConvolveOptions o;
    o.input = write_latlong(dir, "z.exr", 64, 32, [](const double* d) { return d[2]; });
    o.output_dir = (dir / "out").string();
    o.tsv = 0.0;
    o.keep_negative = true;
    o.outputs = {OutputKind::Fogged, OutputKind::Sh};
    run_convolve(o);
    const auto json = nlohmann::json::parse(slurp(dir / "out" / "sh.json"));
    ASSERT_EQ(json["bands"], 3);
    std::vector<double> red;
    for (const auto& rgb : json["fogged"]) red.push_back(rgb[0]);
    ASSERT_EQ(red.size(), 9u);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(red[i], i == 3 ? std::sqrt(4 * kPi / 3) : 0.0, 1e-6) << i;
    int w, h;
    const auto in = read_pixels(o.input, w, h), out = read_pixels((dir / "out" / "fogged.exr").string(), w, h);
    for (size_t i = 0; i < in.size(); ++i) ASSERT_NEAR(out[i], in[i], 1e-6);
}

// The same input and options give the same bits at any thread count.
TEST(Convolve, DeterministicAcrossThreadCounts) {
    const fs::path dir = scratch("threads");
    const std::string exe = FOGMAP_EXE;
    const std::string in = write_latlong(dir, "lobe.exr", 128, 64, [](const double* d) { return std::exp(8 * (d[0] - 1)) * 500 + 0.1; });
    for (int t : {1, 2})
        ASSERT_EQ(std::system((exe + " convolve " + in + " -o " + (dir / ("t" + std::to_string(t))).string() + " --tsv 1.3 -q --threads " + std::to_string(t)).c_str()), 0);
    for (const char* f : {"fogged.exr", "irradiance.exr", "specular_s0064.exr"})
        EXPECT_EQ(slurp(dir / "t1" / f), slurp(dir / "t2" / f)) << f;
}

// docs/design.md section 3, fact 4: a sun of 33952 (city.exr). With the default window every
// output stays non-negative without clamping.
TEST(Convolve, BrightSunStaysNonNegative) {
    const fs::path city = fs::path(FOGMAP_SHARED_HDRI) / "city.exr";
    if (!fs::exists(city)) GTEST_SKIP() << "no " << city;
    const fs::path dir = scratch("city");
    ConvolveOptions o;
    o.input = city.string();
    o.output_dir = (dir / "out").string();
    o.tsv = 0.5;
    const ConvolveResult r = run_convolve(o);
    for (const auto& out : r.outputs) EXPECT_GE(out.min_value, 0.0) << out.file;
}

// Bad input: a clear message, its exit code, and no output file left behind.
TEST(Convolve, BadInputsFailCleanly) {
    const fs::path dir = scratch("bad");
    const std::string exe = FOGMAP_EXE;
    auto run = [&](const std::string& args) {
        const int status = std::system((exe + " " + args + " 2>" + (dir / "err.txt").string()).c_str());
        return std::pair<int, std::string>{WEXITSTATUS(status), slurp(dir / "err.txt")};
    };
    const std::string square = write_latlong(dir, "square.exr", 32, 32, [](const double*) { return 1.0; });
    auto [rc1, err1] = run("convolve " + square + " -o " + (dir / "o1").string() + " --tsv 1");
    EXPECT_EQ(rc1, 4);
    EXPECT_NE(err1.find("square.exr: is 32x32"), std::string::npos) << err1;
    EXPECT_TRUE(!fs::exists(dir / "o1") || fs::is_empty(dir / "o1"));

    const std::string nan = write_latlong(dir, "nan.exr", 32, 16, [](const double* d) { return d[1] > 0.99 ? NAN : 1.0; });
    auto [rc2, err2] = run("convolve " + nan + " -o " + (dir / "o2").string() + " --tsv 1");
    EXPECT_EQ(rc2, 4);
    EXPECT_NE(err2.find("non-finite"), std::string::npos) << err2;
    EXPECT_NE(err2.find("first at pixel x="), std::string::npos) << err2;
    EXPECT_TRUE(!fs::exists(dir / "o2") || fs::is_empty(dir / "o2"));
    auto [rc3, err3] = run("convolve " + nan + " -o " + (dir / "o3").string() + " --tsv 1 --fix-nonfinite neighbors -q");
    EXPECT_EQ(rc3, 0) << err3;

    auto [rc4, err4] = run("convolve " + (dir / "missing.exr").string() + " -o " + (dir / "o4").string() + " --tsv 1");
    EXPECT_EQ(rc4, 3);
    EXPECT_NE(err4.find("missing.exr: no such file"), std::string::npos) << err4;

    auto [rc5, err5] = run("convolve " + square + " -o " + (dir / "o5").string());
    EXPECT_EQ(rc5, 2);
    EXPECT_NE(err5.find("--tsv"), std::string::npos) << err5;

    const std::string good = write_latlong(dir, "good.exr", 32, 16, [](const double*) { return 1.0; });
    std::ofstream(dir / "file_in_the_way") << "x";
    auto [rc6, err6] = run("convolve " + good + " -o " + (dir / "file_in_the_way").string() + " --tsv 1");
    EXPECT_EQ(rc6, 5) << err6;

    auto [rc7, err7] = run("convolve " + good + " -o " + (dir / "o7").string() + " --tsv 1 --window boxcar");
    EXPECT_EQ(rc7, 2);
    EXPECT_NE(err7.find("--window"), std::string::npos) << err7;

    // A cube map (OpenEXR envmap = cube) is refused by its attribute.
    const std::string cube = (dir / "cube.exr").string();
    {
        std::vector<float> px(16 * 96 * 3, 1.0f);
        OIIO::ImageSpec spec(16, 96, 3, OIIO::TypeDesc::FLOAT);
        spec.attribute("textureformat", "CubeFace Environment");
        auto out = OIIO::ImageOutput::create(cube);
        ASSERT_TRUE(out->open(cube, spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close());
    }
    auto [rc8, err8] = run("convolve " + cube + " -o " + (dir / "o8").string() + " --tsv 1");
    EXPECT_EQ(rc8, 4);
    EXPECT_NE(err8.find("is a cube map"), std::string::npos) << err8;
}

// An 8-bit PNG is sRGB by default: 128/255 decodes to 0.2158605 (the sRGB
// EOTF), which at Tsv = 0 comes out unchanged. --colorspace overrides it.
TEST(Convolve, EightBitInputIsDecodedFromSrgb) {
    const fs::path dir = scratch("png");
    const std::string png = (dir / "grey.png").string();
    std::vector<unsigned char> px(32 * 16 * 3, 128);
    auto out = OIIO::ImageOutput::create(png);
    OIIO::ImageSpec spec(32, 16, 3, OIIO::TypeDesc::UINT8);
    ASSERT_TRUE(out->open(png, spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) && out->close());
    const double srgb = std::pow((128 / 255.0 + 0.055) / 1.055, 2.4);
    for (const std::string colorspace : {"", "Raw"}) {
        ConvolveOptions o;
        o.input = png;
        o.output_dir = (dir / ("out" + colorspace)).string();
        o.tsv = 0.0;
        o.outputs = {OutputKind::Fogged};
        o.color.colorspace = colorspace;
        run_convolve(o);
        int w, h;
        const double expected = colorspace.empty() ? srgb : 128 / 255.0;
        for (float v : read_pixels((dir / ("out" + colorspace) / "fogged.exr").string(), w, h)) ASSERT_NEAR(v, expected, 1e-5) << colorspace;
    }
}

// --half clamps values beyond 65504 (never Inf) and counts them.
TEST(Convolve, HalfOutputClampsAndCounts) {
    const fs::path dir = scratch("half");
    ConvolveOptions o;
    o.input = write_latlong(dir, "bright.exr", 32, 16, [](const double* d) { return d[1] > 0.9 ? 1e6 : 1.0; });
    o.output_dir = (dir / "out").string();
    o.tsv = 0.1;
    o.outputs = {OutputKind::Fogged, OutputKind::Report};
    o.write.half = true;
    const ConvolveResult r = run_convolve(o);
    const auto report = nlohmann::json::parse(r.report_json);
    EXPECT_GT(report.at("half_clamped_values").get<int>(), 0) << r.report_json;
    // Its times: the I/O within the total, the process's CPU seconds positive.
    const auto& seconds = report.at("seconds");
    EXPECT_GE(seconds.at("io").get<double>(), seconds.at("write").get<double>());
    EXPECT_LE(seconds.at("io").get<double>(), seconds.at("total").get<double>() + seconds.at("read").get<double>());
    EXPECT_GT(seconds.at("cpu").get<double>(), 0.0);
    int w, h;
    for (float v : read_pixels((dir / "out" / "fogged.exr").string(), w, h)) ASSERT_TRUE(std::isfinite(v) && v <= 65504.0f);
}

// Several inputs: one subfolder each; an input inside the output folder
// under an output's name is refused before anything is written.
TEST(Convolve, BatchSubfoldersAndInputProtection) {
    const fs::path dir = scratch("batch");
    const std::string exe = FOGMAP_EXE;
    const std::string a = write_latlong(dir, "a.exr", 32, 16, [](const double*) { return 1.0; });
    const std::string b = write_latlong(dir, "b.exr", 32, 16, [](const double*) { return 2.0; });
    ASSERT_EQ(std::system((exe + " convolve " + a + " " + b + " -o " + (dir / "out").string() + " --tsv 1 -q").c_str()), 0);
    EXPECT_TRUE(fs::exists(dir / "out" / "a" / "fogged.exr"));
    EXPECT_TRUE(fs::exists(dir / "out" / "b" / "fogged.exr"));

    fs::create_directories(dir / "inplace");
    const std::string victim = write_latlong(dir / "inplace", "fogged.exr", 32, 16, [](const double*) { return 3.0; });
    const std::string before = slurp(victim);
    const int status = std::system((exe + " convolve " + victim + " -o " + (dir / "inplace").string() + " --tsv 1 -q 2>/dev/null").c_str());
    EXPECT_EQ(WEXITSTATUS(status), 5);
    EXPECT_EQ(slurp(victim), before);
    EXPECT_FALSE(fs::exists(dir / "inplace" / "airlight.exr"));
}

// Specular file names are stable for every exponent --phong accepts.
TEST(Convolve, SpecularNamesAreStable) {
    EXPECT_EQ(specular_name(16), "specular_s0016");
    EXPECT_EQ(specular_name(1e6), "specular_s1000000");
    EXPECT_EQ(specular_name(2.5), "specular_s2.5");
}

namespace {

// The run-time formulas exactly as runtime.json documents them: rows
// Catmull-Rom in r = ln T + T, columns linear in s = A d - ln(1 - d).
std::vector<double> documented_coefficients(const nlohmann::json& rt, double tsv, double tvp) {
    const int rows = rt["rows"], columns = rt["depth_columns"], rank = rt["rank"];
    const double lo = rt["tsv_range"][0], hi = rt["tsv_range"][1];
    auto r = [](double t) { return std::log(t) + t; };
    const double t = std::clamp(tsv, lo, hi);
    const double y = rows == 1 ? 0.0 : (r(t) - r(lo)) / (r(hi) - r(lo)) * (rows - 1);
    double x = columns;
    if (std::isfinite(tvp)) {
        const double d = std::min(tvp / tsv, 1.0 - static_cast<double>(rt["eps"]));
        x = (static_cast<double>(rt["depth_scale"]) * d - std::log1p(-d)) / static_cast<double>(rt["depth_max"]) * (columns - 1);
    }
    const int x0 = std::isfinite(tvp) ? std::min(static_cast<int>(x), columns - 2) : columns;
    const double fx = std::isfinite(tvp) ? x - x0 : 0.0;
    auto node = [&](int i, int k) {
        auto at = [&](int row) {
            const auto& cell = rt["coefficients"][row];
            return (1 - fx) * static_cast<double>(cell[x0][k]) + fx * static_cast<double>(cell[std::min(x0 + 1, columns)][k]);
        };
        if (i < 0) return 2 * at(0) - at(1);
        if (i >= rows) return 2 * at(rows - 1) - at(rows - 2);
        return at(i);
    };
    const int i = std::min(static_cast<int>(y), rows - 2);
    const double f = y - i, f2 = f * f, f3 = f2 * f;
    const double w[4] = {0.5 * (-f3 + 2 * f2 - f), 0.5 * (3 * f3 - 5 * f2 + 2), 0.5 * (-3 * f3 + 4 * f2 + f), 0.5 * (f3 - f2)};
    std::vector<double> c(rank, 0.0);
    for (int k = 0; k < rank; ++k)
        for (int j = 0; j < 4; ++j) c[k] += w[j] * node(i - 1 + j, k);
    return c;
}

// sum_k c_k map_k + a L, per pixel.
std::vector<double> combine_maps(const fs::path& dir, const nlohmann::json& files, const std::vector<double>& c, double scale, double l_weight,
                                 int& w, int& h) {
    PixelBuffer l = read_pixels((dir / files["L"].get<std::string>()).string(), w, h);
    std::vector<double> out(l.size());
    for (size_t i = 0; i < l.size(); ++i) out[i] = l_weight * l[i];
    for (size_t k = 0; k < c.size(); ++k) {
        if (k >= files["basis"].size()) {  // a lobe lists the background column's members only
            EXPECT_EQ(c[k], 0.0) << "member " << k;
            continue;
        }
        int wk, hk;
        const PixelBuffer b = read_pixels((dir / files["basis"][k].get<std::string>()).string(), wk, hk);
        EXPECT_EQ(wk, w) << files["basis"][k];
        if (wk != w) return out;
        for (size_t i = 0; i < b.size(); ++i) out[i] += scale * c[k] * b[i];
    }
    return out;
}

// Worst |got - truth| / (|truth| + 1e-3 mean truth) over the pixels.
double worst_relative(const std::vector<double>& got, const PixelBuffer& truth) {
    double mean = 0.0, worst = 0.0;
    for (float v : truth) mean += std::abs(v) / truth.size();
    for (size_t i = 0; i < got.size(); ++i) worst = std::max(worst, std::abs(got[i] - truth[i]) / (std::abs(truth[i]) + 1e-3 * mean));
    return worst;
}

}  // namespace

// The run-time basis on a map with a sun (1e4, one pixel) over a sky
// gradient: at Tsv = 0.5, the documented formula fogged(T) = e^-T L +
// T e^-T sum_k c_k(T, inf) X[B_k] gives fogged.exr and irradiance.exr,
// made for that Tsv alone, to 2X at every pixel (X = 1e-3 the basis, plus
// each map's own split error); Tvp = 0 gives no airlight.
// The run-time basis's maps combined at Tsv 0.5 against the run's own
// maps at that Tsv, for the medium of HG asymmetry `hg` (0: isotropic).
void runtime_gives_the_exact_maps(double hg, const std::string& folder) {
    const fs::path dir = scratch(folder);
    ConvolveOptions o;
    o.hg_g = hg;
    o.input = write_latlong(dir, "sun.exr", 128, 64, [](const double* d) {
        const double sun = d[0] * 0.8 + d[1] * 0.6 > std::cos(0.03) ? 1e4 : 0.0;
        return sun + 0.2 + 0.8 * std::max(d[1], 0.0);
    });
    o.output_dir = (dir / "out").string();
    o.tsv = 0.5;
    o.lobes = phong_lobes({16});
    o.outputs = {OutputKind::Fogged, OutputKind::Irradiance, OutputKind::Specular, OutputKind::Runtime, OutputKind::Report};
    o.tsv_range_min = 0.2;
    o.tsv_range_max = 2.0;
    run_convolve(o);
    const nlohmann::json rt = nlohmann::json::parse(slurp(dir / "out" / "runtime.json"));
    ASSERT_TRUE(rt["met"].get<bool>());
    EXPECT_LE(rt["max_error"].get<double>(), 1e-3);
    // The lobes hold the background column's members only, the background every member.
    const int column_rank = rt["column_rank"], rank = rt["rank"];
    EXPECT_LT(column_rank, rank);
    EXPECT_EQ(rt["maps"]["background"]["basis"].size(), static_cast<size_t>(rank));
    EXPECT_EQ(rt["maps"]["irradiance"]["basis"].size(), static_cast<size_t>(column_rank));
    // The lobes' maps in PXR24 (2^-16 rounding) where the column's fit with
    // it stays within X.
    EXPECT_EQ(rt["lobe_codec"], "pxr24");
    EXPECT_LE(rt["lobe_error"].get<double>(), 1e-3);
    EXPECT_NEAR(rt["lobe_rounding"].get<double>(), std::ldexp(1.0, -16) * std::max(1.0, rt["column_amplification"].get<double>()), 1e-15);
    auto codec = [&](const std::string& file) {
        auto in = OIIO::ImageInput::open((dir / "out" / file).string());
        return in ? std::string(in->spec().get_string_attribute("compression")) : std::string("unreadable");
    };
    EXPECT_EQ(codec(rt["maps"]["irradiance"]["basis"][0]), "pxr24");
    EXPECT_EQ(codec(rt["maps"]["irradiance"]["L"]), "pxr24");
    // The background's as runtime.json states (PXR24 where its fit with that
    // rounding, through the coefficients kept from cancelling by the fit's
    // ridge, is within X: isotropic here), within the bound either way.
    if (hg == 0.0) {
        EXPECT_EQ(rt["background_codec"], "pxr24");
    }
    EXPECT_LE(rt["background_error"].get<double>(), 1e-3);
    EXPECT_EQ(codec(rt["maps"]["background"]["basis"][0]), rt["background_codec"].get<std::string>());
    std::printf("runtime (g %g): background %s, error %.3g with its rounding; lobes %s, %.3g\n", hg, rt["background_codec"].get<std::string>().c_str(),
                rt["background_error"].get<double>(), rt["lobe_codec"].get<std::string>().c_str(), rt["lobe_error"].get<double>());
    const fs::path out = dir / "out";
    const std::vector<double> c = documented_coefficients(rt, 0.5, INFINITY);
    const double t = 0.5, e = std::exp(-t);
    for (const auto& [stem, file] : {std::pair{"background", "fogged.exr"}, std::pair{"irradiance", "irradiance.exr"}, std::pair{"specular_s0016", "specular_s0016.exr"}}) {
        int w, h, tw, th;
        const std::vector<double> got = combine_maps(out, rt["maps"][stem], c, t * e, e, w, h);
        const PixelBuffer truth = read_pixels((out / file).string(), tw, th);
        ASSERT_EQ(w, tw) << stem;
        const double worst = worst_relative(got, truth);
        EXPECT_LE(worst, 2e-3) << stem;
        std::printf("runtime (g %g) %s at Tsv 0.5: worst %.3g of the bound\n", hg, stem, worst);
    }
    // An object at Tvp = 0.3: La_env = min(Tvp, Tsv) e^-Tsv sum_k c_k B_k
    // against the depth kernel's own airlight (the split method), per pixel,
    // within X: the pixels next to the sun take each member's integral over
    // the cap of half a pixel, which the fit matches (measured 4.6e-5 of the
    // bound; 1.75e-3 when the fit took the angles from half a pixel only, a
    // member with a peak narrower than a pixel holding its energy inside it).
    {
        const Image input = test::read_rgb(o.input);
        const Image exact = airlight_split(input, depth_kernel(0.5, 0.3, hg), max_exact_band(input.height)).image;
        for (double tvp : {0.3}) {
            int w, h;
            const std::vector<double> got = combine_maps(out, rt["maps"]["background"], documented_coefficients(rt, 0.5, tvp), tvp * e, 0.0, w, h);
            const double worst = worst_relative(got, exact.rgb);
            EXPECT_LE(worst, 1e-3);
            std::printf("runtime (g %g) La_env at Tsv 0.5, Tvp %g: worst %.3g of the bound\n", hg, tvp, worst);
        }
    }
    // Tvp = 0: min(Tvp, Tsv) = 0, no airlight; the coefficients stay finite.
    for (double v : documented_coefficients(rt, 0.5, 0.0)) EXPECT_TRUE(std::isfinite(v));
    EXPECT_EQ(rt["hg_g"].get<double>(), hg);
}

TEST(Convolve, RuntimeBasisGivesTheExactMapsAtAnyTsv) { runtime_gives_the_exact_maps(0.0, "runtime"); }
// docs/design.md section 19: the basis of a forward-scattering medium.
TEST(Convolve, RuntimeBasisOfAForwardScatteringMedium) { runtime_gives_the_exact_maps(0.85, "runtime-hg"); }

// Each filter's run-time maps share one size (an engine binds them as one
// texture array). On a one-pixel sun over black the basis maps (glows) need a larger
// irradiance grid than L's own (the sun alone goes to the exact scatter), so
// the filter is made again at the larger size.
TEST(Convolve, RuntimeMapsOfOneFilterShareASize) {
    const fs::path dir = scratch("runtime-sizes");
    ConvolveOptions o;
    // One pixel of 1e5 on black, as the bench's "sun".
    const double sun[3] = {0.3, 0.5, std::sqrt(1 - 0.34)}, cos_half_pixel = std::cos(0.5 * std::numbers::pi / 128);
    o.input = write_latlong(dir, "sun.exr", 256, 128, [&](const double* d) { return d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2] > cos_half_pixel ? 1e5 : 0.0; });
    o.output_dir = (dir / "out").string();
    o.tsv = 1.0;
    o.outputs = {OutputKind::Runtime};
    o.lobes = phong_lobes({64});
    run_convolve(o);
    const RuntimeOutput table = read_runtime_output(o.output_dir);
    ASSERT_EQ(table.maps.size(), 3u);
    for (const auto& [stem, files] : table.maps) {
        const Image first = test::read_rgb((dir / "out" / files.L).string());
        for (const std::string& f : files.basis) {
            const Image b = test::read_rgb((dir / "out" / f).string());
            EXPECT_EQ(b.width, first.width) << f;
            EXPECT_EQ(b.height, first.height) << f;
        }
    }
}

// The bench's I/O floor (src/bench/io_floor.h) rereads the input and
// rewrites every scanline EXR a run made, each with its own header: as many
// files as the folder holds (counted here through OpenImageIO), to within 1 %
// of their bytes (the same pixels, channels, types and compression), with the
// tiled cube chain (ibl-exr's ibl.exr) named as skipped and its scratch removed.
TEST(BenchIoFloor, RewritesEveryScanlineExrOfARun) {
    const fs::path dir = scratch("io-floor");
    ConvolveOptions o;
    o.input = write_latlong(dir, "sky.exr", 64, 32, [](const double* d) { return 1.0 + 0.5 * d[1] + (d[1] > 0.95 ? 100.0 : 0.0); });
    o.output_dir = (dir / "out").string();
    o.tsv = 0.5;
    o.outputs = {OutputKind::Fogged, OutputKind::Irradiance, OutputKind::Specular, OutputKind::IblExr, OutputKind::Report};
    o.lobes = phong_lobes({16});
    run_convolve(o);
    int scanline = 0, tiled = 0;
    std::uintmax_t bytes = 0;
    for (const auto& entry : fs::recursive_directory_iterator(o.output_dir)) {
        if (entry.path().extension() != ".exr") continue;
        auto in = OIIO::ImageInput::open(entry.path().string());
        ASSERT_TRUE(in) << entry.path();
        if (in->spec().tile_width > 0) {
            ++tiled;
        } else {
            ++scanline;
            bytes += fs::file_size(entry.path());
        }
    }
    ASSERT_GE(scanline, 3);
    ASSERT_GE(tiled, 1);
    const fs::path floor_scratch = dir / "floor";
    const IoFloor f = measure_io_floor(o.input, o.output_dir, floor_scratch.string());
    EXPECT_EQ(f.files, scanline);
    EXPECT_EQ(static_cast<int>(f.skipped.size()), tiled);
    EXPECT_NEAR(static_cast<double>(f.bytes), static_cast<double>(bytes), 0.01 * static_cast<double>(bytes));
    EXPECT_GT(f.read_seconds, 0.0);
    EXPECT_GT(f.write_seconds, 0.0);
    EXPECT_FALSE(fs::exists(floor_scratch));
}
