// Every default output of `fogmap convolve` against the brute-force truth
// at every pixel (docs/design.md section 8): max error <= 2X and median
// <= X/10 of the bound X (|truth| + 1e-3 mean(truth)), X = the default
// tolerance 1e-3, on maps with a sun and a dark side, at Tsv 0, 0.5 and 3.
// An output outside the bound passes only if report.json warns about it.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <iterator>
#include <numbers>

#include "reference/direct_quadrature.h"
#include "core/latlong.h"
#include "core/multiple_scattering.h"
#include "accuracy_maps.h"
#include "image_files.h"
#include "pipeline/convolve.h"
#include "pixel/split.h"
#include "sh/sh_transform.h"
#include "reference.h"
#include "scratch.h"

namespace fs = std::filesystem;
using namespace fogmap;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr int kW = 128, kH = 64;


// PSF(gamma) = Dsv^2 La / I0 at beta Dsv = Tsv, from brute-force eq. 5
// (with the Henyey-Greenstein phase of asymmetry g in place of 1/(4 pi)
// when g != 0), tabulated in log gamma (linear in log(gamma K), error < 1e-6;
// 4000 nodes for the HG forward lobe, whose log-log curvature is ~1).
reference::RefKernel reference_psf(double tsv, double hg = 0.0) {
    const int n = hg == 0.0 ? 1500 : 4000;
    const double t0 = std::log(1e-7), t1 = std::log(kPi);
    auto table = std::make_shared<std::vector<double>>(n);
    for (int i = 0; i < n; ++i) {
        const double g = std::exp(t0 + (t1 - t0) * i / (n - 1));
        const double x = std::min(g, kPi - 1e-12);
        const double value = hg == 0.0 ? test::airlight_eq5(x, 1.0, INFINITY, tsv)
                                       : test::airlight_eq5_phase(x, 1.0, INFINITY, tsv, [hg](double c) { return test::henyey_greenstein(hg, c); });
        (*table)[i] = std::log(g * value);
    }
    reference::RefKernel k;
    // gamma K -> Tsv e^-Tsv integral_0^pi p(theta) dtheta (1/4 when isotropic).
    std::vector<double> breaks{0.0, kPi};
    for (double s = 1e-4; s < kPi; s *= 1.5) breaks.push_back(s);
    k.core = tsv * std::exp(-tsv) * test::integrate_panels([hg](double th) { return test::henyey_greenstein(hg, std::cos(th)); }, breaks);
    if (hg > 0.0) k.width = 2.0 * (1.0 - hg) / (1.0 + hg);  // the forward lobe (refines the truth's cells there)
    k.k = [table, t0, t1, n, core = k.core](double g) {
        if (g < 1e-7) return core / g;
        const double t = (std::log(g) - t0) / (t1 - t0) * (n - 1);
        const int i = std::min(static_cast<int>(t), n - 2);
        return std::exp((*table)[i] + (t - i) * ((*table)[i + 1] - (*table)[i])) / g;
    };
    return k;
}

std::map<std::string, Image> test_maps() { return test::accuracy_maps(kW, FOGMAP_SAMPLE_MAP); }

void write_exr(const std::string& path, const Image& im) { ASSERT_TRUE(test::write_rgb(path, im)) << path; }

using test::Stats;
using test::compare;

}  // namespace

namespace {

// A lobe of the run (its registry spec) and its truth's kernel, written
// from its definition here (not the registry's).
struct LobeCheck {
    std::string spec;
    reference::RefKernel truth;
};

std::vector<LobeCheck> default_lobe_checks() {
    std::vector<LobeCheck> lobes = {{"cosine", reference::clamped_cosine()}};
    for (double s : {1.0, 4.0, 16.0, 64.0, 256.0, 1024.0}) lobes.push_back({phong_kernel(s).spec(), reference::phong(s)});
    return lobes;
}

// The von Mises-Fisher lobe kappa / (4 pi sinh kappa) e^(kappa cos gamma).
reference::RefKernel reference_vmf(double kappa) {
    reference::RefKernel k;
    k.k = [kappa](double g) { return kappa / (2 * kPi * (1 - std::exp(-2 * kappa))) * std::exp(kappa * (std::cos(g) - 1)); };
    k.width = 1 / std::sqrt(kappa);
    return k;
}

// Runs `fogmap convolve` on `map` at `tsv` and checks every output
// (airlight, fogged and a prefiltered map per lobe) against the
// brute-force truth at every pixel; returns the failures.
int check_default_outputs(const Image& map, const std::string& name, double tsv, const fs::path& dir, double X,
                          const std::vector<LobeCheck>& lobe_checks = default_lobe_checks(), double hg = 0.0,
                          Scattering scattering = Scattering::Single) {
    std::vector<std::pair<std::string, reference::RefKernel>> lobes;
    std::vector<std::string> specs;
    for (const LobeCheck& l : lobe_checks) lobes.emplace_back(lobe_stem(make_kernel(l.spec)), l.truth), specs.push_back(l.spec);
    const reference::RefKernel psf = reference_psf(std::max(tsv, 1e-9), hg);
    const std::string in = (dir / (name + ".exr")).string();
    write_exr(in, map);
    ConvolveOptions o;
    o.input = in;
    o.output_dir = (dir / (name + "_out")).string();
    o.tsv = tsv;
    o.tolerance = X;
    o.lobes = specs;
    o.hg_g = hg;
    o.scattering = scattering;
    const ConvolveResult result = run_convolve(o);
    auto warned = [&](const std::string& file) {
        for (const auto& w : result.warnings)
            if (w.rfind(file + ":", 0) == 0) return true;
        return false;
    };
    // Truth: fogged = e^-T L + PSF (x) L; the lobes see fogged.exr as constant per pixel.
    const int w = map.width, h = map.height;
    // The cell weights of each kernel on each pair of grids are made once and
    // serve every map (they do not depend on the map).
    static reference::WeightCache weights;
    Image air = tsv > 0 ? reference::brute_force_convolution(map, psf, w, h, &weights, "psf:tsv=" + std::to_string(tsv) + ",g=" + std::to_string(hg)) : Image{w, h, PixelBuffer(map.rgb.size(), 0.0f)};
    if (scattering == Scattering::All) {
        // All orders: the truth adds the higher orders' kernel, the one the
        // run's walk makes (the same seeds and noise target: deterministic),
        // integrated over each input pixel like the PSF.
        const HigherOrderMultipliers orders = higher_order_multipliers(higher_order_options(tsv, hg, 1.0, X), psf_hg_kernel(tsv, hg).multipliers(0)[0]);
        const ZonalKernel kernel = higher_orders_kernel(orders, tsv, hg, 1.0);
        reference::RefKernel higher;
        higher.k = [kernel](double g) { return kernel.value(g); };
        higher.width = 1.0;  // the truth's sub-sampling resolves the narrowest lobe, declared or not
        for (double rho : orders.lobe_rho)
            if (rho > 0.0) higher.width = std::min(higher.width, 1.0 - rho);
        const Image add = reference::brute_force_convolution(map, higher, w, h);
        for (size_t i = 0; i < air.rgb.size(); ++i) air.rgb[i] += add.rgb[i];
    }
    Image fogged = air;
    for (size_t i = 0; i < fogged.rgb.size(); ++i) fogged.rgb[i] += static_cast<float>(std::exp(-tsv)) * map.rgb[i];
    int failures = 0;
    auto check = [&](const std::string& file, const Image& truth) {
        const Image got = test::read_rgb((fs::path(o.output_dir) / file).string());
        const Stats s = compare(got, truth);
        float lowest = INFINITY;
        for (float v : got.rgb) lowest = std::min(lowest, v);
        std::printf("  g %-4g Tsv %-3g %-14s %-20s %4dx%-4d max %.2e p99 %.2e median %.2e%s\n", hg, tsv, name.c_str(), file.c_str(), got.width, got.height, s.max,
                    s.p99, s.median, lowest < 0 ? "  NEGATIVE" : "");
        // An output the input's bands cannot bring within the bound must say so.
        const bool within = s.max <= 2 * X && s.median <= X / 10;
        const bool ok = (within || warned(file)) && lowest >= 0.0f;
        if (!within) {
            std::printf("    (outside the bound; report.json warns: %s)\n", warned(file) ? "yes" : "NO");
            for (const auto& w : result.warnings)
                if (w.rfind(file + ":", 0) == 0) std::printf("    %s\n", w.c_str());
        }
        EXPECT_TRUE(ok) << name << " Tsv " << tsv << " " << file << ": max " << s.max << " median " << s.median << " min " << lowest;
        failures += !ok;
    };
    if (tsv > 0) check("airlight.exr", air);
    check("fogged.exr", fogged);
    Image irradiance_truth;
    for (size_t i = 0; i < lobes.size(); ++i) {
        const auto& [stem, lobe] = lobes[i];
        const Image got = test::read_rgb((fs::path(o.output_dir) / (stem + ".exr")).string());
        // Phong s = 1 is (2/(2 pi)) cos = the clamped cosine over pi: the irradiance's truth over pi.
        if (stem == "specular_s0001" && irradiance_truth.width == got.width && irradiance_truth.height == got.height) {
            Image truth = irradiance_truth;
            for (float& v : truth.rgb) v = static_cast<float>(v / kPi);
            check(stem + ".exr", truth);
            continue;
        }
        // The reference sums input pixels onto an output grid no finer than
        // them: a finer output (a tiny map's) gets fogged.exr as the same
        // function on its own grid, each pixel a block.
        const int finer = std::max(1, got.width / w);
        EXPECT_EQ(got.width % w == 0 || got.width < w, true) << stem << " " << got.width;
        const Image truth = reference::brute_force_convolution(finer > 1 ? replicate_pixels(fogged, finer) : fogged, lobe, got.width, got.height, &weights, specs[i]);
        if (stem == "irradiance") irradiance_truth = truth;
        check(stem + ".exr", truth);
    }
    return failures;
}

// A map of w x w/2: a sun of 1e4 in one pixel over a sky gradient and a dark ground.
Image small_sky(int w) {
    const int h = w / 2;
    Image im{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3)};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double up = std::cos((y + 0.5) * kPi / h);
            const double v = (up > 0 ? 0.3 + 0.7 * up : 0.02) + (y == h / 4 && x == w / 3 ? 1e4 : 0.0);
            for (int c = 0; c < 3; ++c) im.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = static_cast<float>(v * (c == 2 ? 1.2 : 1.0));
        }
    return im;
}

}  // namespace

// One test per Tsv, so that ctest runs them side by side.
void every_default_output_at(double tsv, const std::string& folder) {
    const fs::path dir = test::scratch_dir(folder);
    int failures = 0;
    for (const auto& [name, map] : test_maps()) failures += check_default_outputs(map, name, tsv, dir, 1e-3);
    EXPECT_EQ(failures, 0);
}
TEST(SplitAccuracy, EveryDefaultOutputAtEveryPixelClearDay) { every_default_output_at(0.0, "split-tsv0"); }
TEST(SplitAccuracy, EveryDefaultOutputAtEveryPixelThinFog) { every_default_output_at(0.5, "split-tsv0.5"); }
TEST(SplitAccuracy, EveryDefaultOutputAtEveryPixelThickFog) { every_default_output_at(3.0, "split-tsv3"); }

// Any registry kernel is a prefiltered output (--lobes): the vMF lobe, a
// Phong lobe and, with the airlight's 1/gamma core, the PSF of Tsv 1 as a
// lobe, on the fogged map of the maps with a sun, within the bound at every pixel.
// The Henyey-Greenstein airlight (docs/design.md section 19) through the
// same split: its 1/gamma core and forward lobe in the near field, at the
// g of mist and fog, against eq. 5 with the phase integrated in x.
// Two of the accuracy maps each, to keep the suite short (all four were
// measured: docs/design.md section 19).
void hg_outputs_at(double hg, double tsv, const std::string& folder, const std::vector<std::string>& names, Scattering scattering = Scattering::Single) {
    const fs::path dir = test::scratch_dir(folder);
    const std::vector<LobeCheck> lobes = {{"cosine", reference::clamped_cosine()}, {phong_kernel(64.0).spec(), reference::phong(64.0)}};
    int failures = 0;
    const auto maps = test_maps();
    for (const std::string& name : names) failures += check_default_outputs(maps.at(name), name, tsv, dir, 1e-3, lobes, hg, scattering);
    EXPECT_EQ(failures, 0);
}

// All orders (docs/design.md section 20): single scattering through the
// split, the higher orders' smooth kernel through SH, against the same two
// kernels integrated over every input pixel; isotropic in thick fog, where
// the higher orders are most of the airlight, and at the g of mist and fog.
TEST(SplitAccuracy, AllOrdersThickFog) { hg_outputs_at(0.0, 2.0, "split-all-iso", {"city", "one-pixel-sun"}, Scattering::All); }
TEST(SplitAccuracy, AllOrdersMist) { hg_outputs_at(0.85, 0.5, "split-all-hg0.85", {"city", "one-pixel-sun"}, Scattering::All); }
TEST(SplitAccuracy, AllOrdersFog) { hg_outputs_at(0.95, 3.0, "split-all-hg0.95", {"one-pixel-sun"}, Scattering::All); }  // disc-sun: 6.3e-5 (docs/design.md section 20)
TEST(SplitAccuracy, HgPhaseMist) { hg_outputs_at(0.85, 0.5, "split-hg0.85", {"city", "one-pixel-sun"}); }
TEST(SplitAccuracy, HgPhaseFog) { hg_outputs_at(0.95, 3.0, "split-hg0.95", {"disc-sun", "one-pixel-sun"}); }

TEST(SplitAccuracy, RegistryLobesAtEveryPixel) {
    const fs::path dir = test::scratch_dir("split-lobes");
    const std::vector<LobeCheck> lobes = {{"cosine", reference::clamped_cosine()},
                                          {"vmf:kappa=200", reference_vmf(200)},
                                          {"phong:s=64", reference::phong(64)},
                                          {"psf:tsv=1", reference_psf(1.0)}};
    const auto maps = test_maps();
    int failures = 0;
    for (const char* name : {"disc-sun", "city"}) failures += check_default_outputs(maps.at(name), name, 0.5, dir, 1e-3, lobes);
    EXPECT_EQ(failures, 0);
    // Each map holds its spec, under a file name made from it.
    const Image vmf = test::read_rgb((dir / "city_out" / "vmf_kappa200.exr").string());
    EXPECT_GT(vmf.width, 0);
    std::ifstream in(dir / "city_out" / "report.json");
    const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const char* spec : {"cosine", "vmf:kappa=200", "phong:s=64", "psf:tsv=1"})
        EXPECT_NE(report.find(std::string("\"lobe\": \"") + spec + "\""), std::string::npos) << spec << "\n" << report;
    for (const char* file : {"irradiance.exr", "vmf_kappa200.exr", "specular_s0064.exr", "psf_tsv1.exr"})
        EXPECT_TRUE(fs::exists(dir / "city_out" / file)) << file;
}

// Maps of 8 to 32 rows carry too few bands for the bound (16x8 was up to
// 260x over it, with an error of 0.0 stated): they are worked on replicated
// to at least 64 rows, and every output must then meet the bound as the
// 128x64 maps do (or say that it does not).
TEST(SplitAccuracy, TinyMapsMeetTheBound16x8) {
    const fs::path dir = test::scratch_dir("split-tiny16");
    EXPECT_EQ(check_default_outputs(small_sky(16), "sky16", 0.0, dir, 1e-3), 0);  // Tsv 0: where 16x8 was 260x over the bound
}
TEST(SplitAccuracy, TinyMapsMeetTheBound32x16) {
    const fs::path dir = test::scratch_dir("split-tiny32");
    EXPECT_EQ(check_default_outputs(small_sky(32), "sky32", 0.5, dir, 1e-3), 0);  // in fog: the airlight on the replicated grid too
}

namespace {
// Largest |got - truth| / (|truth| + 1e-3 mean(got)) over `pixels` (x, y)
// and channels; `where` gets the index of its pixel.
double worst_at_pixels(const Image& got, const std::vector<std::pair<int, int>>& pixels, const std::vector<std::array<double, 3>>& truth,
                       size_t* where = nullptr) {
    double mean[3];
    sphere_mean(got, mean);
    double worst = 0.0;
    for (size_t i = 0; i < pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const double v = got.rgb[3 * (static_cast<size_t>(pixels[i].second) * got.width + pixels[i].first) + c];
            const double e = std::abs(v - truth[i][c]) / (std::abs(truth[i][c]) + 1e-3 * mean[c]);
            if (e > worst && where) *where = i;
            worst = std::max(worst, e);
        }
    return worst;
}
}  // namespace

// The 128x64 maps above have no row that the far field's analysis reads by
// one node (RingRule::CellsMidpoint keeps two on the 128 rows nearest each
// pole). At 1024x512 rows 128-383 take one: suns there, one just past the
// polar rows, against the direct quadrature at the pixels around them
// (both sides of the near disc's edge, 18 pixels out) and far from them.
// Bound: X = 1e-3 of |truth| + 1e-3 mean(truth) at every chosen pixel.
TEST(SplitAccuracy, AirlightWhereTheFarFieldReadsOneNodePerRow) {
    const double X = 1e-3;
    const int w = 1024, h = 512;
    Image map{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3)};
    for (int y = 0; y < h; ++y) {
        const double up = std::cos((y + 0.5) * kPi / h);  // sin latitude
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) map.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = static_cast<float>(up > 0 ? 0.3 + 0.7 * up : 0.02);
    }
    const std::vector<std::pair<int, int>> suns = {{300, 130}, {700, 250}};  // (x, y)
    for (const auto& [x, y] : suns)
        for (int c = 0; c < 3; ++c) map.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = y == 130 ? 1e5f : 3e4f;
    std::vector<std::pair<int, int>> pixels = {{0, 20}, {512, 256}, {100, 490}};
    for (const auto& [x, y] : suns)
        for (const auto& [dx, dy] : std::vector<std::pair<int, int>>{{0, 0}, {1, 0}, {0, 1}, {-1, -1}, {2, -2}, {0, 3}, {5, 0}, {0, -8}, {0, 17}, {0, 19}, {24, 0}, {0, -40}})
            pixels.push_back({(x + dx + w) % w, y + dy});
    for (double tsv : {0.5, 3.0}) {
        const AirlightResult air = airlight_split(map, psf_kernel(tsv), max_exact_band(h));
        const std::vector<std::array<double, 3>> truth = reference::direct_at_pixels(map, reference_psf(tsv), w, h, pixels);
        size_t at = 0;
        const double worst = worst_at_pixels(air.image, pixels, truth, &at);
        EXPECT_LE(worst, X) << "Tsv " << tsv << " pixel (" << pixels[at].first << ", " << pixels[at].second << ")";
        std::printf("  Tsv %g: worst of %zu pixels %.2e of the bound's scale\n", tsv, pixels.size(), worst);
    }
}

// --tolerance below the default reaches the airlight too (it was the same
// bytes as at 1e-3, measured 9e-5): the near field widens until the far
// kernel is within X of K, and the pixels around a sun and far from it are
// then within X of the direct quadrature, down to the stencil's own floor
// (kAirlightStencilFloor: below it the run warns that X is not reached,
// and the floor still holds).
TEST(SplitAccuracy, AirlightFollowsATighterTolerance) {
    const int w = 256, h = 128;
    Image map{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3)};
    for (int y = 0; y < h; ++y) {
        const double up = std::cos((y + 0.5) * kPi / h);
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) map.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = static_cast<float>(up > 0 ? 0.3 + 0.7 * up : 0.02);
    }
    const int sx = 90, sy = 40;
    for (int c = 0; c < 3; ++c) map.rgb[3 * (static_cast<size_t>(sy) * w + sx) + c] = 3e4f;
    std::vector<std::pair<int, int>> pixels = {{0, 5}, {128, 64}, {30, 120}};
    for (const auto& [dx, dy] : std::vector<std::pair<int, int>>{{0, 0}, {1, 0}, {0, 1}, {-2, 2}, {0, 5}, {9, 0}, {0, -20}, {30, 10}, {0, 40}})
        pixels.push_back({(sx + dx + w) % w, sy + dy});
    for (double tsv : {0.5, 3.0}) {
        const reference::RefKernel ref = reference_psf(tsv);
        const std::vector<std::array<double, 3>> truth = reference::direct_at_pixels(map, ref, w, h, pixels);
        for (double X : {1e-3, 1e-4, 1e-5}) {
            const AirlightResult air = airlight_split(map, psf_kernel(tsv), max_exact_band(h), {}, X);
            const double worst = worst_at_pixels(air.image, pixels, truth);
            std::printf("  Tsv %g, X %g: far field within %.2e of K, near radius %.1f pixels; worst of %zu pixels %.2e\n", tsv, X, air.far_error,
                        air.near_radius * h / kPi, pixels.size(), worst);
            EXPECT_LE(air.far_error, X) << tsv << " " << X;
            EXPECT_LE(worst, std::max(X, kAirlightStencilFloor)) << tsv << " " << X;
        }
    }
}
