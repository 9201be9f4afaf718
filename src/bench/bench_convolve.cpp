// fogmap bench, sections "convolve" and "scale": the whole `fogmap convolve`
// job, the split method against --method sh.
// - convolve: every default output per pixel against a direct quadrature
//   over the input's pixels (src/reference/direct_quadrature.h), at sample
//   pixels that include every one near the brightest source and a ring 90
//   degrees from it (where the clamped cosine's kink sits);
// - scale: the whole run at growing sizes in a child process, for its time
//   split into read, compute and write, and its peak memory.
#include "bench/bench_convolve.h"
#include "bench/io_floor.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/cpu_time.h"
#include "core/latlong.h"
#include "core/parallel.h"
#include "io/image_io.h"
#include "core/kernel.h"
#include "pipeline/convolve.h"
#include "pipeline/runtime_output.h"
#include "sh/sh_transform.h"
#include "pixel/split.h"
#include "reference/direct_quadrature.h"
#include "reference/psf_table.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {

constexpr double kPi = std::numbers::pi;

reference::RefKernel psf_reference(double tsv, double hg_g) {
    auto table = std::make_shared<reference::PsfTable>(tsv, hg_g);
    reference::RefKernel k;
    k.k = [table](double g) { return table->psf(g); };
    k.core = hg_g == 0.0 ? tsv * std::exp(-tsv) / 4 : psf_hg_core(tsv, hg_g);  // PSF ~ core / gamma at 0
    if (hg_g > 0.0) k.width = psf_hg_width(hg_g);                              // the forward lobe
    return k;
}

// Integral of K over the sphere: the factor between the input's mean and
// the truth's mean (a zonal convolution keeps the sphere's integral).
double kernel_integral(const reference::RefKernel& k) {
    const int n = 200000;
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
        const double g = kPi * (i + 0.5) / n;
        s += k.k(g) * std::sin(g);
    }
    return 2 * kPi * s * kPi / n;
}

// A sample pixel: (x, y).
using PixelSample = std::pair<int, int>;

// Sample pixels of a w x h output: all within 4 pixels of `bright`, 48 on
// the circle 90 degrees from it, and a stratified grid of about 200.
std::vector<PixelSample> sample_pixels(int w, int h, const Vec3& bright) {
    const LatLongGrid g{w, h};
    std::vector<PixelSample> s;
    std::vector<char> taken(static_cast<size_t>(w) * h, 0);
    auto add = [&](int x, int y) {
        x = ((x % w) + w) % w;
        y = std::clamp(y, 0, h - 1);
        if (!taken[static_cast<size_t>(y) * w + x]) taken[static_cast<size_t>(y) * w + x] = 1, s.emplace_back(x, y);
    };
    const double near = 4.0 * kPi / h;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (angle_between(g.centre(x, y), bright) <= near) add(x, y);
    // A great circle 90 degrees from the source: e1, e2 span its plane.
    Vec3 e1 = std::abs(bright.y) < 0.9 ? Vec3{-bright.z, 0, bright.x} : Vec3{1, 0, 0};
    const double n1 = std::sqrt(dot(e1, e1));
    e1 = {e1.x / n1, e1.y / n1, e1.z / n1};
    const Vec3 e2{bright.y * e1.z - bright.z * e1.y, bright.z * e1.x - bright.x * e1.z, bright.x * e1.y - bright.y * e1.x};
    for (int i = 0; i < 48; ++i) {
        const double a = 2 * kPi * i / 48;
        const Vec3 d{std::cos(a) * e1.x + std::sin(a) * e2.x, std::cos(a) * e1.y + std::sin(a) * e2.y, std::cos(a) * e1.z + std::sin(a) * e2.z};
        const double lon = std::atan2(d.x, d.z), lat = std::asin(std::clamp(d.y, -1.0, 1.0));
        add(static_cast<int>(std::floor((kPi - lon) / (2 * kPi) * w)), static_cast<int>(std::floor((kPi / 2 - lat) / kPi * h)));
    }
    const int step = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(w) * h / 200.0)));
    for (int y = step / 2; y < h; y += step)
        for (int x = step / 2; x < w; x += step) add(x + (y / step) % 2 * (step / 2), y);
    return s;
}

struct Truth {
    std::vector<PixelSample> pixels;
    std::vector<std::array<double, 3>> values;
    double mean[3];  // mean of the truth over the sphere
};

Truth direct_truth(const Image& input, const reference::RefKernel& k, int w, int h, const Vec3& bright, double attenuation) {
    Truth t;
    t.pixels = sample_pixels(w, h, bright);
    t.values = reference::direct_at_pixels(input, k, w, h, t.pixels);
    const double lambda0 = kernel_integral(k);
    double mean[3];
    sphere_mean(input, mean);
    for (int c = 0; c < 3; ++c) t.mean[c] = lambda0 * mean[c];
    if (attenuation > 0) {
        // fogged = e^-T L + airlight: L at the sample pixel (outputs at the input's size).
        for (size_t i = 0; i < t.pixels.size(); ++i)
            for (int c = 0; c < 3; ++c)
                t.values[i][c] += attenuation * input.rgb[3 * (static_cast<size_t>(t.pixels[i].second) * input.width + t.pixels[i].first) + c];
        for (int c = 0; c < 3; ++c) t.mean[c] += attenuation * mean[c];
    }
    return t;
}

struct PixelErrors {
    double max = 0, p99 = 0, median = 0, lowest = 0;
};

// |got - truth| / (|truth| + 1e-3 mean(truth)) over the sample pixels and
// channels; lowest over every pixel.
PixelErrors pixel_errors(const Image& got, const Truth& t) {
    std::vector<double> e;
    for (size_t i = 0; i < t.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const double v = got.rgb[3 * (static_cast<size_t>(t.pixels[i].second) * got.width + t.pixels[i].first) + c], r = t.values[i][c];
            e.push_back(std::abs(v - r) / (std::abs(r) + 1e-3 * t.mean[c] + 1e-300));
        }
    PixelErrors out;
    if (!e.empty()) {
        std::sort(e.begin(), e.end());
        out.max = e.back(), out.p99 = e[e.size() * 99 / 100], out.median = e[e.size() / 2];
    }
    for (float v : got.rgb) out.lowest = std::min(out.lowest, static_cast<double>(v));
    return out;
}

Vec3 brightest_direction(const Image& img) {
    size_t best = 0;
    double lum = -1;
    for (size_t p = 0; p < img.pixels(); ++p) {
        const double v = luminance(img.rgb[3 * p], img.rgb[3 * p + 1], img.rgb[3 * p + 2]);
        if (v > lum) lum = v, best = p;
    }
    return LatLongGrid{img.width, img.height}.centre(static_cast<int>(best % img.width), static_cast<int>(best / img.width));
}

std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return b;
}

}  // namespace

void bench_convolve_accuracy(const std::vector<std::pair<std::string, Image>>& maps, const std::string& scratch, double tsv, double tolerance, double hg_g,
                             std::vector<BenchRow>& rows, std::vector<std::string>& failed, const std::function<void(const std::string&)>& say) {
    const reference::RefKernel psf = psf_reference(tsv, hg_g);
    const std::string medium = "Tsv " + fmt(tsv) + (hg_g != 0.0 ? ", g " + fmt(hg_g) : "");
    for (const auto& [name, map] : maps) {
        say("convolve split and sh on " + name + " (" + std::to_string(map.width) + "x" + std::to_string(map.height) + "), per pixel");
        const fs::path dir = fs::path(scratch) / name;
        fs::create_directories(dir);
        const std::string input = (dir / "input.exr").string();
        write_exr(input, map, Metadata{}, WriteOptions{});
        const Vec3 bright = brightest_direction(map);
        std::map<std::string, Image> split_outputs;
        std::map<std::string, Truth> truths;  // per output file and size, shared by both methods
        for (Method method : {Method::Split, Method::Sh}) {
            ConvolveOptions o;
            o.input = input;
            o.output_dir = (dir / to_string(method)).string();
            o.tsv = tsv;
            o.hg_g = hg_g;
            o.tolerance = tolerance;
            o.energy_tolerance = tolerance;  // what the SH method's bands are chosen for
            o.method = method;
            o.outputs = {OutputKind::Airlight, OutputKind::Fogged, OutputKind::Irradiance, OutputKind::Specular, OutputKind::Report};
            const ConvolveResult r = run_convolve(o);
            const auto report = nlohmann::json::parse(r.report_json);
            const auto& s = report.at("seconds");
            const double io = s.at("read").get<double>() + s.at("write").get<double>();
            rows.push_back({name, std::string("convolve ") + to_string(method) + " (whole run)", medium, r.seconds_total, 0, 0, 0, 0.0,
                            "compute " + fmt(r.seconds_total - io) + " s, read + write " + fmt(io) + " s"});
            // Truth: the airlight and fogged from the input; each lobe from the
            // split method's fogged.exr (itself measured here), so that both
            // methods' lobes are held to one truth.
            ReadInfo info;
            if (method == Method::Split) split_outputs["fogged"] = read_image((fs::path(o.output_dir) / "fogged.exr").string(), ColorOptions{}, info);
            for (const OutputRecord& out : r.outputs) {
                const Image got = read_image((fs::path(o.output_dir) / out.file).string(), ColorOptions{}, info);
                const std::string stem = fs::path(out.file).stem().string();
                reference::RefKernel k;
                const Image* source = &map;
                double attenuation = 0;
                if (stem == "airlight" || stem == "fogged") {
                    if (tsv == 0) continue;  // exactly 0 and exactly the input: nothing to measure
                    k = psf;
                    attenuation = stem == "fogged" ? std::exp(-tsv) : 0.0;
                } else {
                    k = stem == "irradiance" ? reference::clamped_cosine() : reference::phong(std::stod(stem.substr(stem.find("_s") + 2)));
                    source = &split_outputs["fogged"];
                }
                const std::string key = out.file + " " + std::to_string(got.width) + "x" + std::to_string(got.height);
                if (!truths.count(key)) truths[key] = direct_truth(*source, k, got.width, got.height, bright, attenuation);
                const Truth& truth = truths[key];
                const PixelErrors e = pixel_errors(got, truth);
                // The run's own estimate beside what it measures here (report.json's error_estimate is not a bound).
                const std::string estimate = out.error_estimate < 0 ? ""
                                             : out.error_estimate == 0 ? ", its estimate 0"
                                                                       : ", its estimate " + fmt(out.error_estimate) + " (" + fmt(e.max / out.error_estimate) + "x)";
                BenchRow row{name, std::string("convolve ") + to_string(method), out.file, 0.0, e.median, e.max, e.lowest, 0.0,
                             "per pixel over the bound: max " + fmt(e.max) + ", p99 " + fmt(e.p99) + ", median " + fmt(e.median) + " (" +
                                 std::to_string(truth.pixels.size()) + " pixels of " + std::to_string(got.width) + "x" + std::to_string(got.height) + ")" + estimate};
                row.p99 = e.p99;
                rows.push_back(row);
                const bool warned = std::any_of(r.warnings.begin(), r.warnings.end(), [&](const std::string& w) { return w.rfind(out.file + ":", 0) == 0; });
                if (method == Method::Split && ((e.max > 2 * tolerance || e.median > tolerance / 10) && !warned))
                    failed.push_back(name + " " + out.file + ": per-pixel error max " + fmt(e.max) + ", median " + fmt(e.median) + " of the bound, without a warning");
                if (e.lowest < 0 && method == Method::Split) failed.push_back(name + " " + out.file + ": negative pixel " + fmt(e.lowest));
            }
        }
    }
}

namespace {

Image read_float(const fs::path& path) {
    ReadInfo info;
    return read_image(path.string(), ColorOptions{}, info);
}

// sum_k w_k maps[k], pixel by pixel (maps of one size).
Image combine(const Image& first, double w0, const std::vector<Image>& maps, const std::vector<double>& w) {
    Image out = first;
    for (const Image& m : maps)
        if (m.width != first.width || m.height != first.height) return Image{};  // the caller reports the size
    for (size_t i = 0; i < out.rgb.size(); ++i) {
        double v = w0 * first.rgb[i];
        for (size_t k = 0; k < maps.size(); ++k) v += w[k] * maps[k].rgb[i];
        out.rgb[i] = static_cast<float>(v);
    }
    return out;
}

// Every pixel: |got - truth| / (|truth| + 1e-3 mean(truth)).
PixelErrors every_pixel_errors(const Image& got, const Image& truth) {
    double mean[3];
    sphere_mean(truth, mean);
    std::vector<double> e;
    e.reserve(truth.rgb.size());
    for (size_t i = 0; i < truth.rgb.size(); ++i)
        e.push_back(std::abs(static_cast<double>(got.rgb[i]) - truth.rgb[i]) / (std::abs(truth.rgb[i]) + 1e-3 * mean[i % 3] + 1e-300));
    PixelErrors out;
    std::sort(e.begin(), e.end());
    out.max = e.back(), out.p99 = e[e.size() * 99 / 100], out.median = e[e.size() / 2];
    for (float v : got.rgb) out.lowest = std::min(out.lowest, static_cast<double>(v));
    return out;
}

}  // namespace

void bench_runtime_maps(const std::vector<std::pair<std::string, Image>>& maps, const std::string& scratch, double tolerance, std::vector<BenchRow>& rows,
                        std::vector<std::string>& failed, const std::function<void(const std::string&)>& say) {
    for (const auto& [name, map] : maps) {
        say("runtime basis on " + name + " (" + std::to_string(map.width) + "x" + std::to_string(map.height) + "), per pixel at several Tsv");
        const fs::path dir = fs::path(scratch) / name;
        fs::create_directories(dir);
        const std::string input = (dir / "input.exr").string();
        write_exr(input, map, Metadata{}, WriteOptions{});
        ConvolveOptions o;
        o.input = input;
        o.output_dir = (dir / "out").string();
        o.tsv = 1.0;
        o.tolerance = tolerance;
        o.outputs = {OutputKind::Runtime};
        o.lobes = phong_lobes({64});
        const ConvolveResult r = run_convolve(o);
        const RuntimeOutput table = read_runtime_output(o.output_dir);
        const RuntimeBasis& basis = table.basis;
        // Its cost against the default run on the same map at the same Tsv, and its folder.
        ConvolveOptions plain = o;
        plain.output_dir = (dir / "default").string();
        plain.outputs = ConvolveOptions{}.outputs;
        plain.lobes = ConvolveOptions{}.lobes;
        const ConvolveResult d = run_convolve(plain);
        std::uintmax_t bytes = 0;
        int files = 0;
        for (const auto& entry : fs::recursive_directory_iterator(fs::path(o.output_dir) / "runtime"))
            if (entry.is_regular_file()) bytes += entry.file_size(), ++files;
        rows.push_back({name, "runtime basis cost", "against the default run", r.seconds_total, 0, 0, 0, r.seconds_total / d.seconds_total,
                        "whole run (irradiance, s64) " + fmt(r.seconds_total) + " s against the default run's " + fmt(d.seconds_total) + " s; runtime/: " +
                            fmt(static_cast<double>(bytes) / 1e6) + " MB in " + std::to_string(files) + " files (background " + table.background_codec + ", lobes " + table.lobe_codec + ")"});
        auto stack = [&](const std::string& stem) {
            std::vector<Image> b;
            for (const std::string& f : table.maps.at(stem).basis) b.push_back(read_float(fs::path(o.output_dir) / f));
            return b;
        };
        const Image L = read_float(fs::path(o.output_dir) / table.maps.at("background").L);
        const std::vector<Image> background = stack("background");
        const int full_lmax = max_exact_band(map.height);
        rows.push_back({name, "runtime basis maps", "rank " + std::to_string(basis.rank), r.seconds_total, 0, basis.max_error, 0, 0.0,
                        "convolve --outputs runtime (irradiance, s64), whole run; max_rel: the fit's error over the bound"});
        for (double tsv : {0.1, 1.0, 4.0}) {
            const std::vector<double> inf = basis.coefficients(tsv, INFINITY), half = basis.coefficients(tsv, 0.5 * tsv);
            const double a = std::exp(-tsv), b = tsv * std::exp(-tsv);
            std::vector<double> w_inf(basis.rank), w_half(basis.rank);
            for (int k = 0; k < basis.rank; ++k) w_inf[k] = b * inf[k], w_half[k] = std::min(0.5 * tsv, tsv) * std::exp(-tsv) * half[k];
            Image fogged = airlight_split(map, psf_kernel(tsv), full_lmax).image;
            for (size_t i = 0; i < fogged.rgb.size(); ++i) fogged.rgb[i] += static_cast<float>(a * map.rgb[i]);
            auto record = [&](const std::string& what, const Image& got, const Image& truth) {
                if (got.width != truth.width || got.height != truth.height) {
                    failed.push_back(name + " runtime " + what + ": the maps are " + std::to_string(got.width) + "x" + std::to_string(got.height) + ", the truth " +
                                     std::to_string(truth.width) + "x" + std::to_string(truth.height));
                    return;
                }
                const PixelErrors e = every_pixel_errors(got, truth);
                BenchRow row{name, "runtime basis maps", what + ", Tsv " + fmt(tsv), 0.0, e.median, e.max, e.lowest, 0.0,
                             "every pixel over the bound: max " + fmt(e.max) + ", p99 " + fmt(e.p99) + ", median " + fmt(e.median) + " (" +
                                 std::to_string(truth.width) + "x" + std::to_string(truth.height) + ")"};
                row.p99 = e.p99;
                rows.push_back(row);
                if (e.max > tolerance) failed.push_back(name + " runtime " + what + " at Tsv " + fmt(tsv) + ": max " + fmt(e.max) + " of the bound");
            };
            record("fogged", combine(L, a, background, w_inf), fogged);
            const Image depth_truth = airlight_split(map, depth_kernel(tsv, 0.5 * tsv), full_lmax).image;
            record("La_env at Tvp = Tsv/2", combine(L, 0.0, background, w_half), depth_truth);
            for (const auto& [stem, lobe] : std::vector<std::pair<std::string, ZonalKernel>>{{"irradiance", cosine_kernel()}, {specular_name(64), phong_kernel(64)}}) {
                const Image lobe_L = read_float(fs::path(o.output_dir) / table.maps.at(stem).L);
                Image truth = prefilter_split(fogged, lobe, tolerance, full_lmax, lobe_L.height).image;
                if (truth.height != lobe_L.height && fogged.width % lobe_L.width == 0) {
                    // The exact fogged map's own ladder took a larger grid than the
                    // run-time maps': the truth at their pixels by direct quadrature
                    // of that map over its pixels instead.
                    std::vector<std::pair<int, int>> pixels;
                    for (int y = 0; y < lobe_L.height; ++y)
                        for (int x = 0; x < lobe_L.width; ++x) pixels.emplace_back(x, y);
                    const reference::RefKernel k = stem == "irradiance" ? reference::clamped_cosine() : reference::phong(64);
                    const auto values = reference::direct_at_pixels(fogged, k, lobe_L.width, lobe_L.height, pixels);
                    truth = Image{lobe_L.width, lobe_L.height, PixelBuffer(values.size() * 3)};
                    for (size_t i = 0; i < values.size(); ++i)
                        for (int c = 0; c < 3; ++c) truth.rgb[3 * i + c] = static_cast<float>(values[i][c]);
                }
                record(stem, combine(lobe_L, a, stack(stem), w_inf), truth);
            }
        }
    }
}

namespace {
// `exe convolve input -o out --tsv T [extra]` in a child process.
pid_t start_convolve(const std::string& exe, const std::string& input, const std::string& out, double tsv, const std::vector<std::string>& extra = {}) {
    const std::string tsv_text = fmt(tsv);
    std::vector<std::string> args{exe, "convolve", input, "-o", out, "--tsv", tsv_text, "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const pid_t pid = fork();
    if (pid == 0) {
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        execv(exe.c_str(), argv.data());
        _exit(127);
    }
    return pid;
}

// N default runs one after the other, then N started together, each into
// its own folder: the time of all N either way (a farm or `xargs -P`
// batching maps on one machine).
void bench_concurrent_runs(const std::string& exe, const std::string& input, const fs::path& dir, double tsv, const std::string& size, std::vector<BenchRow>& rows,
                           const std::function<void(const std::string&)>& say) {
    for (int n : {2, 4}) {
        say(std::to_string(n) + " default runs at " + size + ": one after the other, then together");
        auto folder = [&](int i) { return (dir / ("run" + std::to_string(i))).string(); };
        bool ok = true;
        auto wait_ok = [&](pid_t pid) {
            int status = 0;
            waitpid(pid, &status, 0);
            ok &= WIFEXITED(status) && WEXITSTATUS(status) == 0;
        };
        const auto t_seq = std::chrono::steady_clock::now();
        for (int i = 0; i < n; ++i) wait_ok(start_convolve(exe, input, folder(i), tsv));
        const double sequential = seconds_since(t_seq);
        for (int i = 0; i < n; ++i) {
            std::error_code ec;
            fs::remove_all(folder(i), ec);
        }
        const auto t_par = std::chrono::steady_clock::now();
        std::vector<pid_t> pids;
        for (int i = 0; i < n; ++i) pids.push_back(start_convolve(exe, input, folder(n + i), tsv));
        for (pid_t pid : pids) wait_ok(pid);
        const double together = seconds_since(t_par);
        BenchRow row{"scaled", "concurrent runs", std::to_string(n) + " at once, " + size, together, 0, 0, 0, together / sequential,
                     ok ? std::to_string(n) + " started together: " + fmt(together) + " s; one after the other: " + fmt(sequential) + " s (baseline)"
                        : "a run failed"};
        rows.push_back(row);
        for (int i = 0; i < 2 * n; ++i) {
            std::error_code ec;
            fs::remove_all(folder(i), ec);
        }
    }
}
}  // namespace

void bench_convolve_scale(const std::string& exe, const Image& base, const std::vector<int>& widths, const std::string& scratch, double tsv,
                          std::vector<BenchRow>& rows, const std::function<void(const std::string&)>& say) {
    const int cores = thread_count();
    for (int w : widths) {
        const int h = w / 2;
        // The base map resampled (nearest) to w x h: the same scene at every size.
        Image img{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3)};
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c)
                    img.rgb[3 * (static_cast<size_t>(y) * w + x) + c] =
                        base.rgb[3 * (static_cast<size_t>(y * base.height / h) * base.width + x * base.width / w) + c];
        const fs::path dir = fs::path(scratch) / ("scale_" + std::to_string(w));
        fs::create_directories(dir);
        const std::string input = (dir / "input.exr").string();
        write_exr(input, img, Metadata{}, WriteOptions{});
        img = Image{};
        const std::string size = std::to_string(w) + "x" + std::to_string(h);
        for (const char* method : {"split", "sh"}) {
            say("whole run at " + size + ", --method " + method);
            const std::string out = (dir / method).string();
            const auto t_run = std::chrono::steady_clock::now();
            const pid_t pid = start_convolve(exe, input, out, tsv, {"--method", method});
            int status = 0;
            rusage usage{};
            wait4(pid, &status, 0, &usage);
            const double wall = seconds_since(t_run);
            const double cpu = cpu_seconds(usage);
            const double rss_gb = usage.ru_maxrss / 1048576.0;  // ru_maxrss is in KiB: GiB
            BenchRow row{"scaled", std::string("convolve ") + method + " (whole run)", std::to_string(w) + "x" + std::to_string(h), 0, 0, 0, 0, 0.0, ""};
            if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
                row.note = "failed (exit " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + "), peak RSS " + fmt(rss_gb) + " GiB";
            } else {
                std::ifstream f(fs::path(out) / "report.json");
                const auto report = nlohmann::json::parse(f);
                const auto& s = report.at("seconds");
                const double total = s.at("total").get<double>(), io = s.at("read").get<double>() + s.at("write").get<double>();
                row.seconds = total;
                row.baseline_ratio = (total - io) / io;
                row.note = "compute " + fmt(total - io) + " s, read + write " + fmt(io) + " s, compute/io " + fmt((total - io) / io) + ", peak RSS " +
                           fmt(rss_gb) + " GiB; process " + fmt(wall) + " s wall, " + fmt(cpu) + " CPU-s, wall / (CPU / " + std::to_string(cores) +
                           " cores) " + fmt(wall / (cpu / cores));
            }
            rows.push_back(row);
            if (std::string(method) == "split" && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
                // The yardstick: the same read and writes by OpenEXR alone.
                say("I/O floor at " + size + ": the run's read and writes by OpenEXR alone");
                const IoFloor f = measure_io_floor(input, out, (dir / "floor").string());
                BenchRow floor_row{"scaled", "I/O floor (OpenEXR alone)", size, f.read_seconds + f.write_seconds, 0, 0, 0, (f.read_seconds + f.write_seconds) / wall,
                                   "read " + fmt(f.read_seconds) + " s, " + std::to_string(f.files) + " writes " + fmt(f.write_seconds) + " s (" +
                                       fmt(f.bytes / 1e6) + " MB), " + fmt(f.cpu_seconds) + " CPU-s; baseline_ratio: over the split run's wall"};
                if (!f.skipped.empty()) floor_row.note += "; " + std::to_string(f.skipped.size()) + " tiled files not rewritten";
                rows.push_back(floor_row);
            }
            std::error_code ec;
            fs::remove_all(out, ec);
        }
        if (w == widths.front()) bench_concurrent_runs(exe, input, dir / "together", tsv, size, rows, say);
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
}

}  // namespace fogmap
