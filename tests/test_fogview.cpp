// fogview's screenshots against the CPU (run under xvfb-run by CTest):
// linear EXR screenshots, centre pixels, known directions and positions.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sys/stat.h>
#include <iterator>
#include <limits>
#include <numbers>

#include "../cli/fogview/brdf_material.h"
#include "../cli/fogview/engine_maps.h"
#include "../cli/fogview/environment.h"
#include "core/airlight.h"
#include "core/latlong.h"
#include "core/psf.h"
#include "core/surface.h"
#include "image_files.h"
#include "pipeline/convolve.h"
#include "prt/mesh.h"
#include "prt/transfer.h"
#include "scratch.h"
#include "spawn.h"

namespace fs = std::filesystem;
using namespace fogmap;
constexpr double kPi = std::numbers::pi;

namespace {

// The folders most tests share. Under CTest they are made once, by the
// fixture test FogviewFixture.MakeMaps, in $FOGVIEW_FIXTURE_DIR, and every
// test (each its own process) reads them; run alone, a test makes them in
// its own scratch folder. A folder is complete when its report.json is there
// (the job's commit moves the set into place at once).
fs::path shared_or_scratch(const std::string& name) {
    const char* shared = std::getenv("FOGVIEW_FIXTURE_DIR");
    return shared && *shared ? fs::path(shared) / name : test::scratch_dir(name);
}

// The input of the shared folders: the sample map box-filtered to 512x256
// (its sun a 2x2 block), a quarter of the pixels for every map a fogview
// start loads; the tests compare fogview with the CPU on these maps.
const std::string& fixture_input() {
    static const std::string path = [] {
        const fs::path p = shared_or_scratch("input") / "city512.exr";
        if (fs::exists(p)) return p.string();
        fs::create_directories(p.parent_path());
        const fs::path temp = p.string() + ".tmp.exr";  // renamed into place: no reader sees half a file
        if (!test::write_rgb(temp.string(), test::box_filtered(test::read_rgb(FOGMAP_SAMPLE_MAP), 2))) ADD_FAILURE() << "cannot write " << temp;
        fs::rename(temp, p);
        return p.string();
    }();
    return path;
}

fs::path fixture_folder(const std::string& name, const std::function<void(ConvolveOptions&)>& set) {
    const fs::path d = shared_or_scratch(name);
    if (fs::exists(d / "report.json")) return d;
    ConvolveOptions o;
    o.input = fixture_input();
    o.output_dir = d.string();
    set(o);
    o.outputs.insert(OutputKind::Report);
    run_convolve(o);
    return d;
}

const fs::path& maps_dir() {
    // The sample map with basis and run-time maps.
    static const fs::path dir = fixture_folder("fogview", [](ConvolveOptions& o) {
        o.tsv = 0.8;
        o.outputs = {OutputKind::Fogged, OutputKind::Irradiance, OutputKind::Specular, OutputKind::Basis, OutputKind::Runtime};
        o.lobes = phong_lobes({16, 64});  // two lobes keep the folder (and each fogview start) small
    });
    return dir;
}

// The exact maps at another Tsv (2), what the run-time basis must reproduce there.
constexpr double kOtherTsv = 2.0;
const fs::path& exact_at_other_tsv() {
    static const fs::path dir = fixture_folder("fogview-tsv2", [](ConvolveOptions& o) {
        o.tsv = kOtherTsv;
        o.outputs = {OutputKind::Fogged, OutputKind::Irradiance};
    });
    return dir;
}

// Under CTest the X server is the fixture's (tests/xvfb_fixture.sh wrote its display number).
const bool display_from_fixture = [] {
    const char* shared = std::getenv("FOGVIEW_FIXTURE_DIR");
    if (!shared || !*shared) return false;
    std::ifstream in(fs::path(shared) / "display");
    int display = -1;
    if (!(in >> display)) return false;
    setenv("DISPLAY", (":" + std::to_string(display)).c_str(), 1);
    return true;
}();

// Pixel (x, y) of an EXR screenshot of `args` (w x h).
std::array<double, 3> screenshot_pixel(const std::string& args, int w, int h, int x, int y) {
    static const fs::path shots = test::scratch_dir("fogview-shots");  // this process's own, not the shared folder
    const fs::path shot = shots / ("shot_" + std::to_string(std::hash<std::string>{}(args + std::to_string(w) + "x" + std::to_string(h))) + ".exr");
    const std::string cmd = std::string(FOGVIEW_EXE) + " " + args + " --size " + std::to_string(w) + "x" + std::to_string(h) + " --screenshot " + shot.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const fogmap::Image img = test::read_rgb(shot.string());
    if (img.width != w || img.height != h) {
        ADD_FAILURE() << shot << " is not " << w << "x" << h;
        return {0, 0, 0};
    }
    const size_t c = 3 * (static_cast<size_t>(y) * w + x);
    return {img.rgb[c], img.rgb[c + 1], img.rgb[c + 2]};
}

// Runs fogview to an EXR screenshot and returns the centre pixel (odd size).
std::array<double, 3> centre_pixel(const std::string& args, int size = 33) { return screenshot_pixel(args, size, size, size / 2, size / 2); }

// The orbit camera of fogview: eye = target + dist (cos p sin y, sin p, cos p cos y).
void forward(double yaw_deg, double pitch_deg, double d[3]) {
    const double y = yaw_deg * kPi / 180, p = pitch_deg * kPi / 180;
    d[0] = -std::cos(p) * std::sin(y), d[1] = -std::sin(p), d[2] = -std::cos(p) * std::cos(y);
}

fogmap::Image load(const fs::path& p) { return test::read_rgb(p.string()); }

const fs::path& engine_dir();  // the engine files (below)

}  // namespace

// The CTest fixture: makes the shared folders once, before the other tests
// (anew each time: an earlier build's maps are not this one's).
TEST(FogviewFixture, MakeMaps) {
    if (const char* shared = std::getenv("FOGVIEW_FIXTURE_DIR"); shared && *shared)
        for (const char* name : {"fogview", "fogview-tsv2", "fogview-engine", "fogview-engine-tsv2", "input"}) fs::remove_all(fs::path(shared) / name);
    EXPECT_TRUE(fs::exists(maps_dir() / "runtime.json"));
    EXPECT_TRUE(fs::exists(engine_dir() / "ibl.ktx2"));
    EXPECT_TRUE(fs::exists(exact_at_other_tsv() / "fogged.exr"));
}

// The background at the view centre equals fogged.exr in that direction (1%).
TEST(Fogview, BackgroundMatchesFoggedMap) {
    const auto fogged = load(maps_dir() / "fogged.exr");
    for (double yaw : {30.0, 200.0}) {
        double d[3], expected[3];
        forward(yaw, -20.0, d);  // looking up, over the spheres
        fogview::sample_latlong(fogged, d, expected);
        const std::string camera = " --camera " + std::to_string(yaw) + ",-20,6 --target 0,8,0";
        const auto got = centre_pixel(maps_dir().string() + camera);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / expected[c], 1.0, 0.01) << "yaw " << yaw << " channel " << c;
    }
}

// A white diffuse sphere, where its normal faces the camera, shows the
// irradiance for that normal over pi (2%).
TEST(Fogview, DiffuseSphereShowsIrradianceOverPi) {
    const auto irradiance = load(maps_dir() / "irradiance.exr");
    double d[3], e[3];
    forward(25.0, 10.0, d);
    const double n[3] = {-d[0], -d[1], -d[2]};
    fogview::sample_latlong(irradiance, n, e);
    const auto got = centre_pixel(maps_dir().string() + " --camera 25,10,6 --target -4.4,0,0 --env-distance inf");
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / (e[c] / kPi), 1.0, 0.02) << c;
}

// Any registry lobe is a sphere: fogview takes the maps from report.json
// (vmf_kappa200.exr has no Phong name) and orders them by sharpness (vMF
// kappa 200 reads as Phong 198: after Phong 64). Head-on, the centre pixel
// of a pure-specular sphere reflects the view ray back: it shows its lobe's
// map at the normal (2%, as the diffuse sphere).
TEST(Fogview, RegistryLobesAreSpheresFromTheReport) {
    const fs::path dir = test::scratch_dir("fogview-lobes");
    ConvolveOptions o;
    o.input = fixture_input();
    o.output_dir = dir.string();
    o.tsv = 0.5;
    o.outputs = {OutputKind::Fogged, OutputKind::Irradiance, OutputKind::Specular, OutputKind::Report};
    o.lobes = {"cosine", "vmf:kappa=200", "phong:s=64"};
    run_convolve(o);
    const std::pair<const char*, const char*> spheres[] = {{"specular_s0064.exr", "-2.2"}, {"vmf_kappa200.exr", "0"}};
    for (const auto& [file, x] : spheres) {
        const auto map = load(dir / file);
        double d[3], e[3];
        forward(25.0, 10.0, d);
        const double n[3] = {-d[0], -d[1], -d[2]};
        fogview::sample_latlong(map, n, e);
        const auto got = centre_pixel(dir.string() + " --camera 25,10,6 --target " + x + ",0,0 --env-distance inf");
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / e[c], 1.0, 0.02) << file << " channel " << c;
    }
}

namespace {

// La_env in direction d by brute force over the input map's pixels: each
// pixel's radiance times the depth kernel psf_depth (eq. 5 at finite Dvp,
// itself tested against quadrature of eq. 5) at its centre, times its solid
// angle. Independent of the run-time basis, its table and the split method.
std::array<double, 3> depth_airlight_quadrature(const Image& input, const double d[3], double tsv, double tvp) {
    std::array<double, 3> sum{0, 0, 0};
    const Vec3 axis{d[0], d[1], d[2]};
    for (int y = 0; y < input.height; ++y) {
        const double solid_angle = 2 * kPi / input.width * (std::cos(kPi * y / input.height) - std::cos(kPi * (y + 1) / input.height));
        for (int x = 0; x < input.width; ++x) {
            const double k = psf_depth(angle_between(latlong_centre(x, y, input.width, input.height), axis), tsv, tvp) * solid_angle;
            for (int c = 0; c < 3; ++c) sum[c] += k * input.rgb[3 * (static_cast<size_t>(y) * input.width + x) + c];
        }
    }
    return sum;
}

// The per-pixel bound of --tolerance X (docs/design.md): X (|truth| + 1e-3 mean),
// plus 1e-5 |truth| for the GPU's float arithmetic.
double pixel_bound(double truth, double mean, double x = 1e-3) { return x * (std::abs(truth) + 1e-3 * mean) + 1e-5 * std::abs(truth); }

}  // namespace

namespace {

// A folder with the exact maps at Tsv 2 beside the run-time basis of
// maps_dir(): the two renderings of Tsv 2 go through the same GPU path (the
// same texture sizes, so the same bilinear weights), and differ by the basis.
const fs::path& exact_and_runtime_at_other_tsv() {
    static const fs::path dir = [] {
        const fs::path d = test::scratch_dir("fogview-tsv2-runtime");
        for (const char* f : {"fogged.exr", "irradiance.exr"}) fs::copy_file(exact_at_other_tsv() / f, d / f);
        fs::copy_file(maps_dir() / "runtime.json", d / "runtime.json");
        fs::create_directory_symlink(maps_dir() / "runtime", d / "runtime");
        return d;
    }();
    return dir;
}

PixelBuffer screenshot(const std::string& args, const std::string& name, int w, int h) {
    const fs::path shot = exact_and_runtime_at_other_tsv() / (name + ".exr");
    const std::string cmd = std::string(FOGVIEW_EXE) + " " + args + " --size " + std::to_string(w) + "x" + std::to_string(h) + " --screenshot " + shot.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return test::read_rgb(shot.string()).rgb;
}

}  // namespace

// The run-time basis at a Tsv other than fogged.exr's: every pixel of the
// background equals the exact per-Tsv map's within the tolerance's bound
// |diff| <= X (|truth| + 1e-3 mean) (X = 1e-3, the basis's --tolerance).
TEST(Fogview, RuntimeBasisBackgroundMatchesExactMapAtAnyTsv) {
    const fs::path& dir = exact_and_runtime_at_other_tsv();
    float mean[3];
    fogview::mean_radiance(load(dir / "fogged.exr"), mean);
    // Sky and buildings, and the ground; no sphere in either frame.
    const char* views[2] = {" --camera 30,-20,6 --target 0,8,0", " --camera 0,30,6 --target 0,2,-40"};
    std::vector<double> ratios;
    for (int v = 0; v < 2; ++v) {
        const auto runtime = screenshot(dir.string() + " --basis runtime --tsv 2" + views[v], "runtime" + std::to_string(v), 160, 90);
        const auto exact = screenshot(dir.string() + " --basis exact" + views[v], "exact" + std::to_string(v), 160, 90);
        ASSERT_EQ(runtime.size(), exact.size());
        for (size_t i = 0; i < exact.size(); ++i) {
            const double bound = pixel_bound(exact[i], mean[i % 3]);
            ratios.push_back(std::abs(runtime[i] - exact[i]) / (std::abs(exact[i]) + 1e-3 * mean[i % 3]));
            ASSERT_LE(std::abs(runtime[i] - exact[i]), bound) << "view " << v << " value " << i << ": " << runtime[i] << " against " << exact[i];
        }
    }
    std::sort(ratios.begin(), ratios.end());
    std::printf("run-time basis at Tsv 2 against the exact maps, %zu values: max %.2e, p99 %.2e, median %.2e of |truth| + 1e-3 mean\n", ratios.size(),
                ratios.back(), ratios[ratios.size() * 99 / 100], ratios[ratios.size() / 2]);
}

// The rank-1 toggle shows the paper's factorisation, e^-T X[L] + T e^-T X[NPSF]
// from basis/, and so its error against the exact map. 1e-3: the GPU's
// bilinear weights are quantised (8 bits on llvmpipe) where the CPU's are
// exact, and the map varies within a texel; the rank-1 error is ~40% here.
TEST(Fogview, RankOneToggleShowsThePapersFactorisation) {
    const auto L = load(maps_dir() / "basis" / "L.exr"), npsf = load(maps_dir() / "basis" / "npsf.exr");
    const auto exact = load(exact_at_other_tsv() / "fogged.exr");
    double d[3], l[3], n[3], e[3];
    forward(30, -20, d);
    fogview::sample_latlong(L, d, l);
    fogview::sample_latlong(npsf, d, n);
    fogview::sample_latlong(exact, d, e);
    const auto got = centre_pixel(maps_dir().string() + " --basis rank1 --tsv 2 --camera 30,-20,6 --target 0,8,0");
    const double T = kOtherTsv;
    for (int c = 0; c < 3; ++c) {
        const double rank1 = std::exp(-T) * l[c] + T * std::exp(-T) * n[c];
        EXPECT_NEAR(got[c] / rank1, 1.0, 1e-3) << c;
        EXPECT_GT(std::abs(got[c] / e[c] - 1), 0.1) << c;  // the error the toggle is there to show
        std::printf("rank-1 NPSF basis at Tsv 2, channel %d: %.4f%% from the exact map\n", c, 100 * (got[c] / e[c] - 1));
    }
}

// A sphere at a known depth: its pixel equals e^-Tvp L_surface + La_env, with
// L_surface the exact irradiance at that Tsv over pi and La_env by brute
// force (2%: the bound; the basis itself is within 1e-3).
TEST(Fogview, SpherePixelAtDepthMatchesCpu) {
    const auto irradiance = load(exact_at_other_tsv() / "irradiance.exr");
    const auto input = load(fixture_input());
    double d[3], e[3];
    forward(25.0, 10.0, d);
    const double n[3] = {-d[0], -d[1], -d[2]};  // the ray meets the diffuse sphere head-on, 5 units out
    fogview::sample_latlong(irradiance, n, e);
    for (double env_distance : {10.0, 50.0}) {
        const double tvp = kOtherTsv * 5.0 / env_distance;
        const auto la = depth_airlight_quadrature(input, d, kOtherTsv, tvp);
        const auto got = centre_pixel(maps_dir().string() + " --tsv 2 --camera 25,10,6 --target -4.4,0,0 --env-distance " + std::to_string(env_distance));
        for (int c = 0; c < 3; ++c) {
            const double expected = std::exp(-tvp) * e[c] / kPi + la[c];
            EXPECT_NEAR(got[c] / expected, 1.0, 0.02) << "Tvp " << tvp << " channel " << c << ": La_env " << la[c];
            std::printf("sphere at Tvp %.2f, channel %d: %.4f%% from the CPU (La_env %.1f%% of the pixel)\n", tvp, c, 100 * (got[c] / expected - 1),
                        100 * la[c] / expected);
        }
    }
}

// Tvp = 0 (no environment distance) is the rendering without airlight in front,
// a vanishing Tvp tends to it, and at fogged.exr's Tsv it equals the exact maps'.
TEST(Fogview, ZeroDepthIsTheFogLightingOnlyRendering) {
    const std::string sphere = maps_dir().string() + " --camera 25,10,6 --target -4.4,0,0";
    const auto none = centre_pixel(sphere + " --env-distance inf");
    const auto lighting_only = centre_pixel(sphere + " --model lighting");
    const auto tiny = centre_pixel(sphere + " --env-distance 1e7");  // Tvp = 4e-7
    const auto exact = centre_pixel(sphere + " --basis exact --env-distance inf");
    for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(none[c], lighting_only[c]) << c;
        EXPECT_NEAR(tiny[c] / none[c], 1.0, 1e-5) << c;
        EXPECT_NEAR(none[c] / exact[c], 1.0, 2e-3) << c;
    }
}

// The figure 16 split view: its thirds are the clear-day, fog-lighting-only
// and full renderings of the same camera.
TEST(Fogview, FigureSixteenSplitShowsTheThreeRenderings) {
    const std::string sphere = maps_dir().string() + " --tsv 2 --camera 25,10,6 --target -4.4,0,0";
    const std::string models[3] = {"clear", "lighting", "paper"};
    for (int m = 0; m < 3; ++m) {
        const auto third = screenshot_pixel(sphere + " --split-depth", 99, 33, 33 * m + 16, 16);
        const auto single = centre_pixel(sphere + " --model " + models[m]);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(third[c], single[c], 1e-6 * std::abs(single[c])) << models[m] << " channel " << c;
    }
}

// Tsv = 0 in environment mode is the clear-day render; in point mode beta = 0 too.
TEST(Fogview, ZeroThicknessIsClearDay) {
    const std::string camera = " --camera 70,-15,6 --target 0,6,0";
    const auto zero = centre_pixel(maps_dir().string() + " --tsv 0" + camera);
    const auto clear = centre_pixel(maps_dir().string() + " --model clear" + camera);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(zero[c], clear[c], 1e-6 * std::max(1.0, std::abs(clear[c])));
    const std::string scene = " --mode points --camera 0,45,5 --target 0,0,4 --lights 1,2,3,40";
    const auto p0 = centre_pixel(scene + " --beta 0");
    // Clear day on the plane: the direct term I0 kd cos / d^2 (eq. 14) only.
    const double to[3] = {1.0, 2.0, -1.0}, dist = std::sqrt(6.0);
    const double direct = 40.0 * 0.5 * (to[1] / dist) / (dist * dist);
    double rd[3];
    forward(0, 45, rd);
    const double r[3] = {rd[0], -rd[1], rd[2]};  // reflection off the plane y = 0
    const double cos_r = (r[0] * to[0] + r[1] * to[1] + r[2] * to[2]) / dist;
    const double spec = 40.0 * 0.5 * std::pow(std::max(0.0, cos_r), 20.0) / (dist * dist);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p0[c] / (direct + spec), 1.0, 0.01) << c;
}

// Point-light mode: the pixel where the centre ray meets the plane equals the
// core library's La + e^-Tvp Lp there (eq. 19), with La from the reference (2%).
TEST(Fogview, PointLightPixelMatchesCoreLibrary) {
    const double beta = 0.2, kd = 0.5, ks = 0.5, n = 20.0, intensity = 40.0;
    const double light[3] = {1.0, 2.0, 3.0}, target[3] = {0.0, 0.0, 4.0};
    double d[3];
    forward(0, 45, d);
    const double eye[3] = {target[0] - 5 * d[0], target[1] - 5 * d[1], target[2] - 5 * d[2]};
    auto sub = [](const double* a, const double* b, double* o) { for (int i = 0; i < 3; ++i) o[i] = a[i] - b[i]; };
    auto len = [](const double* a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); };
    auto angle = [&](const double* a, const double* b) {
        const double cr[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
        return std::atan2(len(cr), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
    };
    double to_light[3], to_light_p[3];
    sub(light, eye, to_light);
    sub(light, target, to_light_p);
    const double dvp = 5.0, dsv = len(to_light), dsp = len(to_light_p);
    const double la = airlight_reference({angle(d, to_light), dsv, dvp, beta, intensity});
    const double normal[3] = {0, 1, 0}, reflected[3] = {d[0], -d[1], d[2]};
    const SurfaceTables tables(n);
    const SurfacePoint p{dsp, beta, intensity, angle(normal, to_light_p), angle(reflected, to_light_p), kd, ks};
    const double expected = la + std::exp(-beta * dvp) * surface_radiance(p, tables).total();
    const auto got = centre_pixel(" --mode points --camera 0,45,5 --target 0,0,4 --lights 1,2,3,40 --beta 0.2 --kd 0.5 --ks 0.5 --phong 20");
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / expected, 1.0, 0.02) << c;
    // In a forward-scattering medium (docs/design.md section 19): the glow
    // along the segment is psf_hg_depth over psf_depth times the isotropic
    // one, the surface's airlight term from the HG G0/Gn tables.
    const double g = 0.85, tvp = beta * dvp, tsv = beta * dsv;
    const double la_hg = la * psf_hg_depth(angle(d, to_light), tsv, tvp, g) / psf_depth(angle(d, to_light), tsv, tvp);
    const SurfaceTables hg_tables(n, 64, 128, 20.0, g);
    const double expected_hg = la_hg + std::exp(-beta * dvp) * surface_radiance(p, hg_tables).total();
    const auto got_hg = centre_pixel(" --mode points --camera 0,45,5 --target 0,0,4 --lights 1,2,3,40 --beta 0.2 --kd 0.5 --ks 0.5 --phong 20 --phase hg:g=0.85");
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got_hg[c] / expected_hg, 1.0, 0.02) << "g 0.85 channel " << c;
}

// Points mode in a forward-scattering medium (--phase hg:g=G): a sky pixel
// shows the light's glow alone, eq. 5 with the HG phase at Dvp = inf,
// which is the isotropic glow times psf_hg / psf_exact (both checked
// against brute-force eq. 5 in tests/test_hg.cpp); within 2 % (the two
// tables' bilinear reads), at g 0.85 and -0.5 (the isotropic glow is
// PointLightPixelMatchesCoreLibrary's).
TEST(Fogview, HgGlowPixelIsTheHgAirlight) {
    const double beta = 0.3, intensity = 40.0, light[3] = {0.5, 3.5, -3.0}, target[3] = {0.0, 3.0, 0.0};
    double d[3];
    forward(0, -10, d);
    ASSERT_GT(d[1], 0.0);  // upwards from above the spheres: nothing is hit
    const double eye[3] = {target[0] - 5 * d[0], target[1] - 5 * d[1], target[2] - 5 * d[2]};
    const double to[3] = {light[0] - eye[0], light[1] - eye[1], light[2] - eye[2]};
    const double dsv = std::sqrt(to[0] * to[0] + to[1] * to[1] + to[2] * to[2]);
    const double gamma = std::acos((d[0] * to[0] + d[1] * to[1] + d[2] * to[2]) / dsv), tsv = beta * dsv;
    const double iso = airlight_reference({gamma, dsv, INFINITY, beta, intensity});
    for (double g : {0.85, -0.5}) {
        const double expected = iso * psf_hg(gamma, tsv, g) / psf_exact(gamma, tsv);
        char phase[32];
        std::snprintf(phase, sizeof phase, "hg:g=%g", g);
        const auto got = centre_pixel(std::string(" --mode points --camera 0,-10,5 --target 0,3,0 --lights 0.5,3.5,-3,40 --beta 0.3 --phase ") + phase);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / expected, 1.0, 0.02) << "g " << g << " channel " << c;
    }
    // Forward scattering brightens the glow towards the light (gamma ~ 0.2 here).
    EXPECT_GT(psf_hg(gamma, tsv, 0.85), 1.5 * psf_exact(gamma, tsv));
}

namespace {

// The point-light scene's camera ray hitting the middle sphere (0, 1, 0)
// off-centre, and what the shader computes there: the hit distance, the
// normal, theta_o, the light's direction in the tangent frame (as
// tabulated_radiance builds it), Dsp and the glow along the ray.
struct SphereHit {
    double t, theta_o, local[3], dsp, glow, theta_s, theta_r;
};
SphereHit hit_middle_sphere(double yaw, double pitch, double dist, const double target[3], const double light[3], double intensity, double beta) {
    double d[3];
    forward(yaw, pitch, d);
    const double eye[3] = {target[0] - dist * d[0], target[1] - dist * d[1], target[2] - dist * d[2]};
    auto dot = [](const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
    auto len = [&](const double* a) { return std::sqrt(dot(a, a)); };
    const double oc[3] = {eye[0], eye[1] - 1.0, eye[2]};
    const double b = dot(oc, d), c = dot(oc, oc) - 1.0;
    SphereHit h{};
    h.t = -b - std::sqrt(b * b - c);
    const double p[3] = {eye[0] + h.t * d[0], eye[1] + h.t * d[1], eye[2] + h.t * d[2]};
    const double n[3] = {p[0], p[1] - 1.0, p[2]}, v[3] = {-d[0], -d[1], -d[2]};
    const double cos_o = dot(n, v);
    h.theta_o = std::acos(cos_o);
    double t[3] = {v[0] - cos_o * n[0], v[1] - cos_o * n[1], v[2] - cos_o * n[2]};
    const double tl = len(t);
    for (double& x : t) x /= tl;
    const double bt[3] = {n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]};
    double s[3] = {light[0] - p[0], light[1] - p[1], light[2] - p[2]};
    h.dsp = len(s);
    for (double& x : s) x /= h.dsp;
    h.local[0] = dot(s, t), h.local[1] = dot(s, bt), h.local[2] = dot(s, n);
    h.theta_s = std::acos(std::clamp(h.local[2], -1.0, 1.0));
    const double r[3] = {d[0] - 2 * dot(d, n) * n[0], d[1] - 2 * dot(d, n) * n[1], d[2] - 2 * dot(d, n) * n[2]};
    h.theta_r = std::acos(std::clamp(dot(r, s), -1.0, 1.0));
    const double to_light[3] = {light[0] - eye[0], light[1] - eye[1], light[2] - eye[2]};
    const double dsv = len(to_light);
    h.glow = airlight_reference({std::acos(std::clamp(dot(d, to_light) / dsv, -1.0, 1.0)), dsv, h.t, beta, intensity});
    return h;
}

fs::path brdf_folder(const std::string& spec, const std::string& name) {
    const fs::path dir = test::scratch_dir("fogview-brdf") / name;
    const std::string cmd = std::string(FOGMAP_EXE) + " brdf " + spec + " -o " + dir.string() + " --theta-o 16 --width 128 --tsp 0.2,0.5,1,2 -q";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return dir;
}

}  // namespace

// Points mode, tabulated material (paper section 6.3): a Lambertian table on
// the spheres gives the core's Lambertian surface (eq. 17 through G0) plus
// the glow (1%); a GGX table gives the CPU's I0/Dsp^2 (e^-Tsp S + S_eff)
// from the same files and interpolation (1%), both attenuated by e^-Tvp.
TEST(Fogview, TabulatedMaterialMatchesCpu) {
    const double target[3] = {0.45, 1.35, 0.0}, light[3] = {1.5, 3.0, 2.5}, intensity = 40, beta = 0.25;
    const std::string scene = " --mode points --camera 20,12,6 --target 0.45,1.35,0 --lights 1.5,3,2.5,40 --beta 0.25";
    const SphereHit h = hit_middle_sphere(20, 12, 6, target, light, intensity, beta);
    const double attenuation = std::exp(-beta * h.t);

    const fs::path lambert = brdf_folder("lambert:kd=0.5", "lambert");
    const SurfaceTables tables(20);
    const SurfacePoint p{h.dsp, beta, intensity, h.theta_s, h.theta_r, 0.5, 0.0};
    const double expected_lambert = h.glow + attenuation * surface_radiance(p, tables).total();
    const auto got_lambert = centre_pixel(scene + " --brdf " + lambert.string());
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got_lambert[c] / expected_lambert, 1.0, 0.01) << c;
    std::printf("Lambertian table in fogview: %.3f%% from eq. 17 (glow %.0f%% of the pixel)\n", 100 * (got_lambert[1] / expected_lambert - 1),
                100 * h.glow / expected_lambert);

    const fs::path ggx = brdf_folder("ggx:kd=0.05,f0=0.9/0.7/0.5,alpha=0.25", "ggx");
    const fogview::BrdfMaterial m = fogview::load_brdf_material(ggx.string());
    double lp[3];
    fogview::brdf_material_radiance(m, h.theta_o, h.local, beta * h.dsp, intensity / (h.dsp * h.dsp), lp);
    const auto got = centre_pixel(scene + " --brdf " + ggx.string());
    for (int c = 0; c < 3; ++c) {
        const double expected = h.glow + attenuation * lp[c];
        EXPECT_NEAR(got[c] / expected, 1.0, 0.01) << c;
        std::printf("GGX table in fogview, channel %d: %.3f%% from the CPU\n", c, 100 * (got[c] / expected - 1));
    }
}

// Scene mode (paper section 6.5): an open plane's PRT pixel under the
// run-time lighting equals irradiance.exr / pi at +Y (2%: 16 SH bands of a
// map with a sun), and with the airlight in front e^-Tvp E/pi + La_env by
// brute force (2%).
TEST(Fogview, ScenePixelMatchesCpu) {
    const fs::path file = test::scratch_dir("fogview-scene") / "plane.bin";
    const TriangleMesh plane = ground_plane(0, 0, 0, 4, 8);
    TransferOptions o;
    o.bands = 16;
    o.rays = 4096;  // an open plane: the unshadowed transfer to 1e-4
    write_transfer(file.string(), plane, compute_transfer(plane, o));
    const auto irradiance = load(maps_dir() / "irradiance.exr");
    double e = 0;  // E at +Y: the top row, half a pixel from the pole
    for (int x = 0; x < irradiance.width; ++x) e += irradiance.rgb[3 * x + 1] / irradiance.width;
    const std::string scene = maps_dir().string() + " --mode scene --mesh " + file.string() + " --camera 0,60,4 --target 0.3,0,0.2";
    const auto lit = centre_pixel(scene + " --model lighting");
    EXPECT_NEAR(lit[1] / (e / kPi), 1.0, 0.02);
    std::printf("scene mode, open plane: %.3f%% from irradiance.exr / pi\n", 100 * (lit[1] / (e / kPi) - 1));
    double d[3];
    forward(0, 60, d);
    const double tvp = 0.8 * 4.0 / 10.0;  // Tsv 0.8, 4 units out, environment at 10
    const auto la = depth_airlight_quadrature(load(fixture_input()), d, 0.8, tvp);
    const auto full = centre_pixel(scene + " --env-distance 10");
    const double expected = std::exp(-tvp) * lit[1] + la[1];
    EXPECT_NEAR(full[1] / expected, 1.0, 0.02);
    std::printf("scene mode with the airlight in front (Tvp %.2f): %.3f%% from the CPU\n", tvp, 100 * (full[1] / expected - 1));
}

TEST(Fogview, BadInputFailsCleanly) {
    const std::string exe = FOGVIEW_EXE;
    // A folder without runtime/: the options that need it say so (exit 2).
    const fs::path bare = test::scratch_dir("fogview-bare");
    for (const char* f : {"fogged.exr", "irradiance.exr"}) fs::copy_file(maps_dir() / f, bare / f, fs::copy_options::overwrite_existing);
    const std::vector<std::vector<std::string>> refused = {{"--basis", "runtime"}, {"--basis", "rank1"}, {"--split-depth"}, {"--tsv", "3"},
                                                            {"--env-distance", "-1"}, {"--basis", "nope"}, {"--split", "--split-depth"}};
    for (const auto& flags : refused) {
        std::vector<std::string> args = {bare.string(), "--size", "33x33", "--screenshot", (bare / "x.png").string()};
        args.insert(args.end(), flags.begin(), flags.end());
        const test::Outcome r = test::spawn(FOGVIEW_EXE, args);
        EXPECT_EQ(r.exit_code, 2) << flags[0] << ": " << r.stderr_text;
        EXPECT_NE(r.stderr_text.find(flags[0]), std::string::npos) << r.stderr_text;
        EXPECT_FALSE(fs::exists(bare / "x.png")) << flags[0];
    }
    EXPECT_EQ(WEXITSTATUS(std::system((exe + " /nonexistent/folder.exr --screenshot " + (test::scratch_dir("bad-folder") / "x.png").string() + " 2>/dev/null").c_str())), 3);
    EXPECT_EQ(WEXITSTATUS(std::system((exe + " --mode bogus 2>/dev/null").c_str())), 2);
    EXPECT_EQ(WEXITSTATUS(std::system((exe + " --mode points --screenshot /tmp/x.jpg 2>/dev/null").c_str())), 2);
    EXPECT_EQ(WEXITSTATUS(std::system((exe + " " + fs::temp_directory_path().string() + " --screenshot " + (test::scratch_dir("bad-folder") / "x.png").string() + " 2>/dev/null").c_str())), 3);
}

// A screenshot that cannot be written whole (writes fail past 8 KB, as on a
// full disk) exits 5 naming the file, and leaves neither it nor a temp file.
TEST(Fogview, FullDiskScreenshotFailsWithoutAFile) {
    const fs::path dir = test::scratch_dir("fogview-full");
    for (const char* name : {"shot.png", "shot.exr"}) {
        const fs::path shot = dir / name;
        const test::Outcome r = test::spawn(FOGVIEW_EXE, {maps_dir().string(), "--size", "320x180", "--screenshot", shot.string()}, {8 * 1024});
        EXPECT_EQ(r.exit_code, 5) << name << ": " << r.stderr_text;
        EXPECT_NE(r.stderr_text.find(shot.string()), std::string::npos) << r.stderr_text;
        EXPECT_TRUE(fs::is_empty(dir)) << name;
    }
    // Unlimited, the same command writes the file.
    const test::Outcome ok = test::spawn(FOGVIEW_EXE, {maps_dir().string(), "--size", "320x180", "--screenshot", (dir / "shot.png").string()});
    EXPECT_EQ(ok.exit_code, 0) << ok.stderr_text;
    EXPECT_GT(fs::file_size(dir / "shot.png"), 8u * 1024);
}

// A folder fogview did not quite expect still shows: a stray specular_s*.exr
// that is not one of fogmap's names is skipped, an incomplete basis/ falls
// back to the exact maps, and both are said on stderr.
TEST(Fogview, OddFoldersFallBackWithAWarning) {
    const fs::path dir = test::scratch_dir("fogview-odd");
    for (const char* f : {"fogged.exr", "irradiance.exr", "specular_s0016.exr"}) fs::copy_file(maps_dir() / f, dir / f);
    fs::copy_file(maps_dir() / "specular_s0016.exr", dir / "specular_s1e+06.exr");
    fs::create_directories(dir / "basis");
    fs::copy_file(maps_dir() / "basis" / "L.exr", dir / "basis" / "L.exr");
    const fs::path shot = dir / "shot.exr";
    const test::Outcome r = test::spawn(FOGVIEW_EXE, {dir.string(), "--size", "33x33", "--screenshot", shot.string()});
    EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find("basis is incomplete"), std::string::npos) << r.stderr_text;
    EXPECT_TRUE(fs::exists(shot));
    fs::remove_all(dir / "basis");
    fs::remove(dir / "specular_s0016.exr");
    const test::Outcome bare = test::spawn(FOGVIEW_EXE, {dir.string(), "--size", "33x33", "--screenshot", shot.string()});
    EXPECT_EQ(bare.exit_code, 0) << bare.stderr_text;
    EXPECT_NE(bare.stderr_text.find("has no prefiltered maps but the irradiance"), std::string::npos) << bare.stderr_text;
}

// Damaged inputs are refused (exit 4), not drawn: a NaN in a map of the
// folder, a NaN position in a transfer file (both were accepted silently).
// A screenshot target that is a FIFO is refused (exit 5) and left a FIFO.
TEST(Fogview, DamagedInputsAndSpecialTargetsAreRefused) {
    const fs::path dir = test::scratch_dir("fogview-damaged");
    for (const char* f : {"fogged.exr", "irradiance.exr"}) fs::copy_file(maps_dir() / f, dir / f);
    {
        fogmap::Image fogged = load(dir / "fogged.exr");
        fogged.rgb[3 * 100 + 1] = std::nanf("");
        ASSERT_TRUE(test::write_rgb((dir / "fogged.exr").string(), fogged));
    }
    const fs::path shot = dir / "shot.png";
    const test::Outcome nan_map = test::spawn(FOGVIEW_EXE, {dir.string(), "--size", "33x33", "--screenshot", shot.string()});
    EXPECT_EQ(nan_map.exit_code, 4) << nan_map.stderr_text;
    EXPECT_NE(nan_map.stderr_text.find("NaN or infinite values"), std::string::npos) << nan_map.stderr_text;
    EXPECT_FALSE(fs::exists(shot));

    const fs::path transfer = dir / "plane.bin";
    const TriangleMesh plane = ground_plane(0, 0, 0, 4, 2);
    TransferOptions o;
    o.bands = 2;
    o.rays = 64;
    write_transfer(transfer.string(), plane, compute_transfer(plane, o));
    {
        std::fstream f(transfer, std::ios::in | std::ios::out | std::ios::binary);
        const float nan = std::nanf("");
        f.seekp(8 + 5 * 4 + 4);  // magic, header, albedo: the first position's x
        f.write(reinterpret_cast<const char*>(&nan), sizeof nan);
    }
    const test::Outcome nan_mesh = test::spawn(FOGVIEW_EXE, {maps_dir().string(), "--mode", "scene", "--mesh", transfer.string(), "--size", "33x33", "--screenshot", shot.string()});
    EXPECT_EQ(nan_mesh.exit_code, 4) << nan_mesh.stderr_text;
    EXPECT_NE(nan_mesh.stderr_text.find("NaN or infinite positions"), std::string::npos) << nan_mesh.stderr_text;

    const fs::path fifo = dir / "fifo.png";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
    const test::Outcome special = test::spawn(FOGVIEW_EXE, {"--mode", "points", "--size", "33x33", "--screenshot", fifo.string()});
    EXPECT_EQ(special.exit_code, 5) << special.stderr_text;
    EXPECT_TRUE(fs::is_fifo(fifo));
}

namespace {
// Engine mode (the split sum from the engine files, docs/design.md
// section 17) against its CPU twin (engine_maps.cpp) from the same files,
// and against the exact reflection of the fogged map by the GGX BRDF.
const fs::path& engine_dir() {
    static const fs::path dir = fixture_folder("fogview-engine", [](ConvolveOptions& o) {
        o.tsv = 0.5;
        o.outputs = {OutputKind::Fogged, OutputKind::Ibl, OutputKind::IblIrradiance, OutputKind::IblRuntime, OutputKind::Dfg, OutputKind::Sh};
        o.cube_size = 64;  // 64, 32, 16: Filament's r = 0, 0.293, 1
        o.ktx_format = KtxFormat::Rgba32f;
    });
    return dir;
}

// The radiance a metal (F0 = 1) GGX surface reflects towards v, by
// quadrature over the map's pixels: sum L D(h) V (n.l) dOmega, with the
// height-correlated Smith V of engine/dfg.h. No split: the truth the
// split sum approximates.
std::array<double, 3> ggx_reflection(const fogmap::Image& map, const double n[3], const double v[3], double roughness) {
    const double a = roughness * roughness, a2 = a * a, nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
    std::array<double, 3> sum{0, 0, 0};
    for (int y = 0; y < map.height; ++y) {
        const double lat0 = kPi / 2 - kPi * y / map.height, lat1 = kPi / 2 - kPi * (y + 1) / map.height;
        const double omega = 2 * kPi / map.width * (std::sin(lat0) - std::sin(lat1));
        for (int x = 0; x < map.width; ++x) {
            const Vec3 l = latlong_centre(x, y, map.width, map.height);
            const double nl = n[0] * l.x + n[1] * l.y + n[2] * l.z;
            if (nl <= 0) continue;
            double h[3] = {l.x + v[0], l.y + v[1], l.z + v[2]};
            const double hn = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
            const double nh = (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hn;
            const double q = nh * nh * (a2 - 1) + 1, D = a2 / (kPi * q * q);
            const double V = 0.5 / (nl * std::sqrt(nv * nv * (1 - a2) + a2) + nv * std::sqrt(nl * nl * (1 - a2) + a2));
            const size_t p = 3 * (static_cast<size_t>(y) * map.width + x);
            for (int c = 0; c < 3; ++c) sum[c] += map.rgb[p + c] * D * V * nl * omega;
        }
    }
    return sum;
}

// The centre pixel's ray from fogview's orbit camera (yaw, pitch, distance
// about `target`) and where it meets the sphere at `centre` (radius 1): n, v.
bool sphere_hit(double yaw, double pitch, double dist, const double target[3], const double centre[3], double n[3], double v[3]) {
    double d[3];
    forward(yaw, pitch, d);
    const double eye[3] = {target[0] - dist * d[0], target[1] - dist * d[1], target[2] - dist * d[2]};
    double oc[3], b = 0, c = -1;
    for (int i = 0; i < 3; ++i) oc[i] = eye[i] - centre[i], b += oc[i] * d[i], c += oc[i] * oc[i];
    if (b * b - c < 0) return false;
    const double t = -b - std::sqrt(b * b - c);
    for (int i = 0; i < 3; ++i) n[i] = eye[i] + t * d[i] - centre[i], v[i] = -d[i];
    return true;
}
}  // namespace

// Each sphere's centre pixel, head-on and oblique, equals the CPU's split
// sum from the same files (2%: the GPU's filtering and float arithmetic;
// measured below 0.1%), and the metal's differs from the exact GGX
// reflection by no more than the split sum's own error, which the CPU
// measures from the same map (plus those 2%).
TEST(Fogview, EnginePixelIsTheSplitSumOfTheFiles) {
    const fogview::EngineMaps maps = fogview::load_engine_maps(engine_dir().string());
    const fogmap::Image fogged = load(engine_dir() / "fogged.exr");
    ASSERT_EQ(maps.chain.levels.size(), 3u);
    const double centres[5][3] = {{-4.4, 0, 0}, {-2.2, 0, 0}, {0, 0, 0}, {2.2, 0, 0}, {4.4, 0, 0}};
    struct View {
        double yaw, pitch, offset;  // the target's offset from the sphere's centre, up: an oblique hit
    };
    for (const View view : {View{25, 10, 0.0}, View{-40, 5, 0.55}})
        for (double roughness : {0.2928932188134524, 0.6, 1.0})
            for (int sphere : {0, 1, 2}) {
                const double target[3] = {centres[sphere][0], centres[sphere][1] + view.offset, centres[sphere][2]};
                double n[3], v[3];
                ASSERT_TRUE(sphere_hit(view.yaw, view.pitch, 6.0, target, centres[sphere], n, v));
                double want[3];
                if (sphere == 0) fogview::cube_lookup(*maps.irradiance, n, 0.0, want);
                else if (sphere == 1) fogview::sh_irradiance_over_pi(maps, n, want);
                else fogview::split_sum_specular(maps, n, v, roughness, 1.0, want);
                char args[256];
                std::snprintf(args, sizeof args, " --mode engine --roughness %.17g --camera %g,%g,6 --target %g,%g,%g", roughness, view.yaw, view.pitch, target[0],
                              target[1], target[2]);
                const auto got = centre_pixel(engine_dir().string() + args);
                const double nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / want[c], 1.0, 0.02) << "sphere " << sphere << " r " << roughness << " n.v " << nv << " channel " << c;
                if (sphere != 2) continue;
                const auto exact = ggx_reflection(fogged, n, v, roughness);
                for (int c = 0; c < 3; ++c) {
                    const double split_error = std::abs(want[c] / exact[c] - 1);
                    EXPECT_LE(std::abs(got[c] / exact[c] - 1), split_error + 0.02) << "r " << roughness << " n.v " << nv << " channel " << c;
                }
                std::printf("engine metal, r %.3f, n.v %.3f: GPU/CPU split sum - 1 = %+.4f%%, split sum/exact GGX - 1 = %+.2f%% (green)\n", roughness, nv,
                            100 * (got[1] / want[1] - 1), 100 * (want[1] / exact[1] - 1));
            }
}

// With ibl_runtime/ the engine spheres follow Tsv: at Tsv 2 (the folder's
// ibl.ktx2 is at 0.5) the metal's and the SH9 sphere's centre pixels equal
// the split sum of a chain and an sh.json made directly at Tsv 2 (2%, as
// above; the runtime chains are within 2.6e-4 of the bound of it), and the
// CPU's combination of the runtime chains.
TEST(Fogview, EngineTsvFollowsTheRuntimeChains) {
    const fogview::EngineMaps maps = fogview::load_engine_maps(engine_dir().string());
    ASSERT_TRUE(maps.runtime);
    const fs::path direct = fixture_folder("fogview-engine-tsv2", [](ConvolveOptions& o) {
        o.tsv = 2.0;
        o.outputs = {OutputKind::Ibl, OutputKind::Dfg, OutputKind::Sh};
        o.cube_size = 64;
        o.ktx_format = KtxFormat::Rgba32f;
    });
    const fogview::EngineMaps at2 = fogview::load_engine_maps(direct.string());
    const double centres[2][3] = {{-2.2, 0, 0}, {0, 0, 0}};
    for (int sphere : {1, 2}) {
        const double* centre = centres[sphere - 1];
        double n[3], v[3];
        ASSERT_TRUE(sphere_hit(25, 10, 6.0, centre, centre, n, v));
        double combined[3], made[3];
        if (sphere == 1) {
            fogview::sh_irradiance_over_pi(maps, n, combined, 2.0);
            fogview::sh_irradiance_over_pi(at2, n, made);
        } else {
            fogview::split_sum_specular(maps, n, v, 0.6, 1.0, combined, 2.0);
            fogview::split_sum_specular(at2, n, v, 0.6, 1.0, made);
        }
        char args[256];
        std::snprintf(args, sizeof args, " --mode engine --tsv 2 --roughness 0.6 --camera 25,10,6 --target %g,%g,%g", centre[0], centre[1], centre[2]);
        const auto got = centre_pixel(engine_dir().string() + args);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(got[c] / combined[c], 1.0, 0.02) << "sphere " << sphere << " channel " << c;
            EXPECT_NEAR(got[c] / made[c], 1.0, 0.02) << "sphere " << sphere << " channel " << c;
        }
        std::printf("engine sphere %d at Tsv 2: GPU / CPU combination - 1 = %+.4f%%, GPU / the chain made at Tsv 2 - 1 = %+.4f%% (green)\n", sphere,
                    100 * (got[1] / combined[1] - 1), 100 * (got[1] / made[1] - 1));
    }
}

// On an input map in a window, the first frame comes before the run-time
// basis (made on a thread of its own); closing the window cancels that
// thread and the work folder goes with the viewer.
TEST(Fogview, InputMapDrawsBeforeTheRuntimeBasis) {
    const fs::path out = test::scratch_dir("fogview-first-frame") / "stdout.txt";
    const std::string cmd = std::string(FOGVIEW_EXE) + " " + fixture_input() + " --time-frames 3 --size 64x36 > " + out.string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream in(out);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    EXPECT_NE(text.find("fogview: first frame"), std::string::npos) << text;
    EXPECT_EQ(text.find("run-time basis is ready"), std::string::npos) << "the basis came before three frames: " << text;
    // fogview's work folder is TMP/fogview-PID: none may remain whose viewer has exited.
    for (const auto& entry : fs::directory_iterator(fs::temp_directory_path())) {
        const std::string name = entry.path().filename().string();
        const bool work_folder = name.rfind("fogview-", 0) == 0;
        EXPECT_FALSE(work_folder && !fs::exists("/proc/" + name.substr(8))) << entry.path() << " left behind";
    }
}

// An input map with --scattering all (docs/design.md section 20): fogview's
// own run convolves with all orders, so its background is fogmap's fogged.exr
// of all orders (1 %), and not the single-scattering one (the orders add
// more than 5 % there at Tsv 1).
TEST(Fogview, AllOrdersBackgroundIsTheAllOrdersMap) {
    auto fogged_of = [](Scattering scattering, const std::string& name) {
        ConvolveOptions o;
        o.input = fixture_input();
        o.output_dir = (test::scratch_dir(name) / "out").string();
        o.tsv = 1.0;
        o.scattering = scattering;
        o.lobes = phong_lobes({16, 64, 256, 1024});  // fogview's own run
        o.outputs = {OutputKind::Fogged};
        run_convolve(o);
        return load(fs::path(o.output_dir) / "fogged.exr");
    };
    const fogmap::Image all = fogged_of(Scattering::All, "fogview-all-orders"), single = fogged_of(Scattering::Single, "fogview-single-order");
    double d[3], want[3], alone[3];
    forward(30.0, -20.0, d);
    fogview::sample_latlong(all, d, want);
    fogview::sample_latlong(single, d, alone);
    const auto got = centre_pixel(fixture_input() + " --tsv 1 --scattering all --camera 30,-20,6 --target 0,8,0");
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(got[c] / want[c], 1.0, 0.01) << "channel " << c;
        EXPECT_GT(want[c] / alone[c], 1.05) << "channel " << c;
    }
}
