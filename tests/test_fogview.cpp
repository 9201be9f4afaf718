// fogview's screenshots against the CPU (run under xvfb-run by CTest):
// linear EXR screenshots, centre pixels, known directions and positions.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "../cli/fogview/environment.h"
#include "core/airlight.h"
#include "core/surface.h"
#include "image_files.h"
#include "pipeline/convolve.h"
#include "scratch.h"
#include "spawn.h"

namespace fs = std::filesystem;
using namespace fogmap;
constexpr double kPi = std::numbers::pi;

namespace {

const fs::path& maps_dir() {
    // One fogmap run shared by the tests: the sample map with basis maps.
    static const fs::path dir = [] {
        const fs::path d = test::scratch_dir("fogview");
        ConvolveOptions o;
        o.input = FOGMAP_SAMPLE_MAP;
        o.output_dir = d.string();
        o.tsv = 0.8;
        o.outputs = {"fogged", "irradiance", "specular", "basis"};
        o.phong = {16, 64, 256, 1024};
        run_convolve(o);
        return d;
    }();
    return dir;
}

// Runs fogview to an EXR screenshot and returns the centre pixel (odd size).
std::array<double, 3> centre_pixel(const std::string& args, int size = 33) {
    const fs::path shot = maps_dir() / ("shot_" + std::to_string(std::hash<std::string>{}(args)) + ".exr");
    const std::string cmd = std::string(FOGVIEW_EXE) + " " + args + " --size " + std::to_string(size) + "x" + std::to_string(size) + " --screenshot " + shot.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const fogmap::Image img = test::read_rgb(shot.string());
    if (img.width != size || img.height != size) {
        ADD_FAILURE() << shot << " is not " << size << "x" << size;
        return {0, 0, 0};
    }
    const size_t c = 3 * (static_cast<size_t>(size / 2) * size + size / 2);
    return {img.rgb[c], img.rgb[c + 1], img.rgb[c + 2]};
}

// The orbit camera of fogview: eye = target + dist (cos p sin y, sin p, cos p cos y).
void forward(double yaw_deg, double pitch_deg, double d[3]) {
    const double y = yaw_deg * kPi / 180, p = pitch_deg * kPi / 180;
    d[0] = -std::cos(p) * std::sin(y), d[1] = -std::sin(p), d[2] = -std::cos(p) * std::cos(y);
}

fogmap::Image load(const fs::path& p) { return test::read_rgb(p.string()); }

}  // namespace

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
    const auto got = centre_pixel(maps_dir().string() + " --camera 25,10,6 --target -4.4,0,0");
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / (e[c] / kPi), 1.0, 0.02) << c;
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
}

TEST(Fogview, BadInputFailsCleanly) {
    const std::string exe = FOGVIEW_EXE;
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
        const test::Outcome r = test::spawn(FOGVIEW_EXE, {"--mode", "points", "--size", "320x180", "--screenshot", shot.string()}, {8 * 1024});
        EXPECT_EQ(r.exit_code, 5) << name << ": " << r.stderr_text;
        EXPECT_NE(r.stderr_text.find(shot.string()), std::string::npos) << r.stderr_text;
        EXPECT_TRUE(fs::is_empty(dir)) << name;
    }
    // Unlimited, the same command writes the file.
    const test::Outcome ok = test::spawn(FOGVIEW_EXE, {"--mode", "points", "--size", "320x180", "--screenshot", (dir / "shot.png").string()});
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
    EXPECT_NE(bare.stderr_text.find("has no specular_s*.exr maps"), std::string::npos) << bare.stderr_text;
}
