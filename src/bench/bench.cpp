// fogmap bench. Every error is measured against a reference that does not
// share the path under test:
// - the airlight against a direct spherical quadrature of the exact PSF
//   over the input's pixels (no SH), with the 1/gamma core integrated in
//   polar coordinates over the pixel that contains the output direction;
// - prefiltered outputs against the same filter at the highest band the
//   input resolves, without a window, in double;
// - point-light formulations against the stable reference (itself checked
//   against brute-force quadrature of eq. 5 by the test suite).
#include "bench/bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <sstream>

#include <OpenImageIO/imageio.h>

#include "core/airlight.h"
#include "core/error.h"
#include "core/latlong.h"
#include "core/psf.h"
#include "core/special_f.h"
#include "core/zonal.h"
#include "core/runtime_basis.h"
#include "bench/bench_convolve.h"
#include "bench/bench_engine.h"
#include "bench/bench_orders.h"
#include "io/image_io.h"
#include "sh/latlong_sh.h"
#include "reference/psf_table.h"


namespace fs = std::filesystem;

namespace fogmap {
namespace {

constexpr double kPi = std::numbers::pi;
using Clock = std::chrono::steady_clock;

double median_seconds(int repeats, const std::function<void()>& fn) {
    fn();  // warm-up: first-touch allocations and caches are not the stage's cost
    std::vector<double> t;
    for (int i = 0; i < repeats; ++i) {
        const auto t0 = Clock::now();
        fn();
        t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}


// Synthetic hard cases.
Image synthetic(const std::string& name, int w, int h) {
    Image img;
    img.width = w;
    img.height = h;
    img.rgb.assign(img.pixels() * 3, 0.0f);
    const Vec3 sun = latlong_centre(w * 3 / 8, h / 3, w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Vec3 d = latlong_centre(x, y, w, h);
            float v = 0.0f;
            if (name == "furnace") v = 1.0f;
            else if (name == "horizon" || name == "tiny" || name == "large") v = d.y > 0 ? 10.0f : 0.2f;  // a sharp bright horizon
            else if (name == "sun") v = (d.x * sun.x + d.y * sun.y + d.z * sun.z > std::cos(0.5 * kPi / h)) ? 1e5f : 0.0f;  // one pixel of 1e5
            for (int c = 0; c < 3; ++c) img.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = v;
        }
    return img;
}

using reference::PsfTable;

// Direct airlight at input pixel (xo, yo): sum over pixels of L_p times the
// PSF integrated over the pixel: polar for the pixel itself (tangent plane,
// 512 azimuths), 4x4 sub-samples within 16 pixel heights, centre beyond.
std::array<double, 3> direct_airlight(const Image& img, const PsfTable& psf, int xo, int yo) {
    const int w = img.width, h = img.height;
    const Vec3 o = latlong_centre(xo, yo, w, h);
    std::array<double, 3> sum{0, 0, 0};
    const double dlat = kPi / h, dlon = 2 * kPi / w, near = 16 * dlat;
    for (int y = 0; y < h; ++y) {
        const double lat_top = kPi / 2 - kPi * y / h, lat_bottom = lat_top - dlat;
        const double solid = dlon * (std::sin(lat_top) - std::sin(lat_bottom));
        for (int x = 0; x < w; ++x) {
            const float* l = &img.rgb[3 * (static_cast<size_t>(y) * w + x)];
            if (l[0] == 0 && l[1] == 0 && l[2] == 0) continue;
            double weight;
            if (x == xo && y == yo) {
                const double hx = 0.5 * dlon * std::cos(0.5 * (lat_top + lat_bottom)), hy = 0.5 * dlat;
                double s = 0;
                const int m = 512;
                for (int k = 0; k < m; ++k) {
                    const double psi = 2 * kPi * (k + 0.5) / m;
                    const double r = std::min(hx / std::max(std::abs(std::cos(psi)), 1e-300), hy / std::max(std::abs(std::sin(psi)), 1e-300));
                    s += psf.cumulative(r);
                }
                weight = s * 2 * kPi / m;
            } else {
                const double g = angle_between(o, latlong_centre(x, y, w, h));
                if (g < near) {
                    weight = 0;
                    for (int sy = 0; sy < 4; ++sy)
                        for (int sx = 0; sx < 4; ++sx) {
                            const double lat = lat_top - dlat * (sy + 0.5) / 4, lon = kPi - dlon * (x + (sx + 0.5) / 4);
                            const Vec3 d = direction(lon, lat);
                            const double lt = lat_top - dlat * sy / 4;
                            weight += psf.psf(angle_between(o, d)) * (dlon / 4) * (std::sin(lt) - std::sin(lt - dlat / 4));
                        }
                } else {
                    weight = psf.psf(g) * solid;
                }
            }
            for (int c = 0; c < 3; ++c) sum[c] += weight * l[c];
        }
    }
    return sum;
}

struct Sample {
    int x, y;
    std::array<double, 3> value;
};

struct ErrorStats {
    double rel_l2, max_rel, most_negative;
};

ErrorStats compare(const Image& got, const std::vector<Sample>& ref) {
    double num = 0, den = 0, max_diff = 0, max_ref = 0;
    for (const auto& s : ref)
        for (int c = 0; c < 3; ++c) {
            const double g = got.rgb[3 * (static_cast<size_t>(s.y) * got.width + s.x) + c];
            num += (g - s.value[c]) * (g - s.value[c]);
            den += s.value[c] * s.value[c];
            max_diff = std::max(max_diff, std::abs(g - s.value[c]));
            max_ref = std::max(max_ref, std::abs(s.value[c]));
        }
    double neg = 0;
    for (float v : got.rgb) neg = std::min(neg, static_cast<double>(v));
    return {den > 0 ? std::sqrt(num / den) : std::sqrt(num), max_ref > 0 ? max_diff / max_ref : max_diff, neg};
}

std::string fmt(double v, const char* f = "%.3g") {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

// Log-log SVG: one polyline per family.
std::string svg_plot(const std::map<std::string, std::vector<std::pair<double, double>>>& curves, const std::string& x_label,
                     const std::string& y_label, const std::string& title, int ox, int oy) {
    const double W = 520, H = 340;
    double x0 = 1e300, x1 = 0, y0 = 1e300, y1 = 0;
    for (const auto& [k, pts] : curves)
        for (auto [x, y] : pts)
            if (x > 0 && y > 0) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    if (x1 <= 0) return "";
    x0 = std::pow(10, std::floor(std::log10(x0))), x1 = std::pow(10, std::ceil(std::log10(x1)));
    y0 = std::pow(10, std::floor(std::log10(y0))), y1 = std::pow(10, std::ceil(std::log10(y1)));
    if (x1 <= x0) x1 = 10 * x0;
    if (y1 <= y0) y1 = 10 * y0;
    auto px = [&](double x) { return ox + 70 + (W - 90) * (std::log10(x) - std::log10(x0)) / (std::log10(x1) - std::log10(x0)); };
    auto py = [&](double y) { return oy + 30 + (H - 80) * (1 - (std::log10(y) - std::log10(y0)) / (std::log10(y1) - std::log10(y0))); };
    std::ostringstream s;
    s << "<text x='" << ox + W / 2 << "' y='" << oy + 18 << "' text-anchor='middle' font-size='14'>" << title << "</text>\n";
    s << "<rect x='" << px(x0) << "' y='" << py(y1) << "' width='" << px(x1) - px(x0) << "' height='" << py(y0) - py(y1) << "' fill='none' stroke='black'/>\n";
    const double x_step = std::pow(10.0, std::ceil((std::log10(x1) - std::log10(x0)) / 8));
    const double y_step = std::pow(10.0, std::ceil((std::log10(y1) - std::log10(y0)) / 8));
    for (double d = x0; d <= x1 * 1.0001; d *= x_step)
        s << "<line x1='" << px(d) << "' y1='" << py(y0) << "' x2='" << px(d) << "' y2='" << py(y0) + 5 << "' stroke='black'/><text x='" << px(d) << "' y='" << py(y0) + 18
          << "' text-anchor='middle' font-size='11'>" << fmt(d, "%g") << "</text>\n";
    for (double d = y0; d <= y1 * 1.0001; d *= y_step)
        s << "<line x1='" << px(x0) - 5 << "' y1='" << py(d) << "' x2='" << px(x0) << "' y2='" << py(d) << "' stroke='black'/><text x='" << px(x0) - 8 << "' y='" << py(d) + 4
          << "' text-anchor='end' font-size='11'>" << fmt(d, "%g") << "</text>\n";
    s << "<text x='" << ox + W / 2 << "' y='" << oy + H - 12 << "' text-anchor='middle' font-size='12'>" << x_label << "</text>\n";
    s << "<text x='" << ox + 14 << "' y='" << oy + H / 2 << "' text-anchor='middle' font-size='12' transform='rotate(-90 " << ox + 14 << " " << oy + H / 2 << ")'>" << y_label << "</text>\n";
    const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
    int i = 0, legend_y = oy + 40;
    for (const auto& [name, pts] : curves) {
        const char* c = colours[i++ % 8];
        s << "<polyline fill='none' stroke='" << c << "' stroke-width='1.5' points='";
        for (auto [x, y] : pts)
            if (x > 0 && y > 0) s << px(x) << "," << py(y) << " ";
        s << "'/>\n";
        for (auto [x, y] : pts)
            if (x > 0 && y > 0) s << "<circle cx='" << px(x) << "' cy='" << py(y) << "' r='2.5' fill='" << c << "'/>\n";
        s << "<text x='" << ox + W - 25 << "' y='" << legend_y << "' text-anchor='end' font-size='11' fill='" << c << "'>" << name << "</text>\n";
        legend_y += 14;
    }
    return s.str();
}

}  // namespace

const std::set<std::string>& bench_sections() {
    static const std::set<std::string> names = {"sh", "io", "point", "psf", "runtime", "convolve", "scale", "engine", "orders"};
    return names;
}

BenchResult run_bench(const BenchOptions& o) {
    for (const auto& s : o.sections)
        if (!bench_sections().count(s)) throw_invalid("--sections: unknown section '" + s + "'");
    auto wants = [&](const char* section) { return o.sections.empty() || o.sections.count(section) > 0; };
    BenchResult result;
    auto& rows = result.rows;
    auto say = [&](const std::string& m) {
        if (o.verbose) std::fprintf(stderr, "bench: %s\n", m.c_str());
    };
    const int repeats = std::max(1, o.repeats);
    fs::create_directories(o.output_dir);
    const double tsv = 0.5;  // the airlight families use this medium; PSF checks sweep Tsv

    // Maps: synthetic hard cases, the bundled map, the user's.
    std::vector<std::pair<std::string, Image>> maps;
    const int sw = o.quick ? 128 : 512;
    maps.emplace_back("sun", synthetic("sun", sw, sw / 2));
    maps.emplace_back("furnace", synthetic("furnace", o.quick ? 64 : 256, o.quick ? 32 : 128));
    maps.emplace_back("horizon", synthetic("horizon", sw, sw / 2));
    maps.emplace_back("tiny", synthetic("tiny", 16, 8));
    if (!o.quick && wants("sh")) maps.emplace_back("large", synthetic("large", 8192, 4096));  // timing only: no direct reference
    std::vector<std::string> files = o.inputs;
    if (!o.bundled.empty()) files.insert(files.begin(), o.bundled);
    for (const auto& f : files) {
        ReadInfo info;
        Image img = read_image(f, ColorOptions{}, info);
        for (float& v : img.rgb) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
        if (o.quick && img.width > 256) img = block_means(img, img.width / 256);  // --quick: box-downsample to 256 wide
        maps.emplace_back(fs::path(f).stem().string(), std::move(img));
    }

    // --- 1. Airlight on each map: lmax x window x PSF model, against the direct quadrature.
    const PsfTable psf_table(tsv);
    for (const auto& [name, img] : maps) {
        if (!wants("sh")) break;
        say("airlight on " + name + " (" + std::to_string(img.width) + "x" + std::to_string(img.height) + ")");
        const int lmax_all = max_exact_band(img.height);
        if (name == "large") {
            Image out;
            const double secs = median_seconds(std::min(repeats, 3), [&] {
                ShCoefficients a[3];
                for (int c = 0; c < 3; ++c) a[c] = analyse_channel(img, c, lmax_all);
                out = filter_image(a, zonal_psf_exact(tsv, lmax_all), Window::Hann, lmax_all, img.width, img.height);
            });
            double neg = 0;
            for (float v : out.rgb) neg = std::min(neg, static_cast<double>(v));
            rows.push_back({name, "airlight exact hann (timing)", "lmax " + std::to_string(lmax_all), secs, 0, 0, neg, 0.0, "8192x4096, no reference"});
            const RingMap map = to_ring_map(img, 0);
            const double a = median_seconds(std::min(repeats, 3), [&] { sh_analysis(map, lmax_all); });
            rows.push_back({name, "sh analysis", "lmax " + std::to_string(lmax_all) + ", one channel", a, 0, 0, 0, 0.0, ""});
            continue;
        }
        std::vector<Sample> ref;
        const int step = std::max(1, img.height / 16);
        for (int y = step / 2; y < img.height; y += step)
            for (int x = step / 2; x < img.width; x += step) ref.push_back({x, y, direct_airlight(img, psf_table, x, y)});
        ShCoefficients sh[3];
        for (int c = 0; c < 3; ++c) sh[c] = analyse_channel(img, c, lmax_all);
        const auto exact = zonal_psf_exact(tsv, lmax_all), factored = zonal_psf_factored(tsv, lmax_all);
        std::vector<int> bands;
        for (int l : {4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048})
            if (l < lmax_all) bands.push_back(l);
        bands.push_back(lmax_all);
        for (const char* model : {"exact", "npsf"})
            for (Window window : {Window::Hann, Window::None, Window::Lanczos}) {
                if (o.quick && window == Window::Lanczos) continue;
                if (std::string(model) == "npsf" && window != Window::Hann) continue;
                for (int l : bands) {
                    const auto& lambda = std::string(model) == "exact" ? exact : factored;
                    Image out;
                    const double secs = median_seconds(repeats, [&] {
                        ShCoefficients a[3];
                        for (int c = 0; c < 3; ++c) a[c] = analyse_channel(img, c, l);
                        out = filter_image(a, lambda, window, l, img.width, img.height);
                    });
                    const ErrorStats e = compare(out, ref);
                    rows.push_back({name, std::string("airlight ") + model + " " + to_string(window), "lmax " + std::to_string(l), secs, e.rel_l2, e.max_rel,
                                    e.most_negative, 0.0, ""});
                }
            }

        // --- 2. Prefiltered lighting: irradiance and Phong 64 of the fogged map, against
        // the same filter at every band the input resolves, no window.
        std::vector<double> fogged = exact;
        for (double& v : fogged) v += std::exp(-tsv);
        for (const char* family : {"irradiance", "specular s64"}) {
            std::vector<double> lambda = std::string(family) == "irradiance" ? zonal_clamped_cosine(lmax_all) : zonal_phong(64, lmax_all);
            for (int l = 0; l <= lmax_all; ++l) lambda[l] *= fogged[l];
            const Image reference = filter_image(sh, lambda, Window::None, lmax_all, img.width, img.height);
            std::vector<Sample> ref2;
            for (int y = 0; y < img.height; y += std::max(1, img.height / 32))
                for (int x = 0; x < img.width; x += std::max(1, img.height / 32)) {
                    const float* p = &reference.rgb[3 * (static_cast<size_t>(y) * img.width + x)];
                    ref2.push_back({x, y, {p[0], p[1], p[2]}});
                }
            const auto power = power_spectrum(sh);
            for (int l : bands) {
                Image out;
                const double secs = median_seconds(repeats, [&] {
                    ShCoefficients a[3];
                    for (int c = 0; c < 3; ++c) a[c] = analyse_channel(img, c, l);
                    out = filter_image(a, lambda, Window::Hann, l, img.width, img.height);
                });
                const ErrorStats e = compare(out, ref2);
                rows.push_back({name, std::string(family) + " hann", "lmax " + std::to_string(l), secs, e.rel_l2, e.max_rel, e.most_negative, 0.0,
                                "predicted energy loss " + fmt(truncation_error(lambda, power, l, Window::Hann))});
            }
            // What convolve --tolerance picks, and what it costs in measured error.
            for (double tol : {1e-2, 1e-3, 1e-4}) {
                const int l = choose_band(lambda, power, tol, Window::Hann, lmax_all);
                ShCoefficients a[3];
                for (int c = 0; c < 3; ++c) a[c] = analyse_channel(img, c, l);
                const ErrorStats e = compare(filter_image(a, lambda, Window::Hann, l, img.width, img.height), ref2);
                rows.push_back({name, std::string(family) + " convolve rule", "tolerance " + fmt(tol), 0.0, e.rel_l2, e.max_rel, e.most_negative, 0.0,
                                "lmax " + std::to_string(l) + ", measured energy error " + fmt(e.rel_l2 * e.rel_l2)});
                if (o.quick && l < lmax_all && e.rel_l2 * e.rel_l2 > 2 * tol && name != "tiny")
                    result.failed_checks.push_back(name + " " + family + ": convolve's band for tolerance " + fmt(tol) + " measures " + fmt(e.rel_l2 * e.rel_l2));
            }
        }

        // --- 3. SH engine against libsharp called directly, same map, same band.
        {
            const RingMap map = to_ring_map(img, 0);
            const double wrapped = median_seconds(repeats, [&] { sh_analysis(map, lmax_all); });
            const double direct = median_seconds(repeats, [&] { sh_analysis_unwrapped(map, lmax_all); });
            rows.push_back({name, "sh analysis", "lmax " + std::to_string(lmax_all) + ", one channel", wrapped, 0, 0, 0, wrapped / direct, "over libsharp direct"});
            const ShCoefficients c = sh_analysis(map, lmax_all);
            const double synth = median_seconds(repeats, [&] { sh_synthesis(c, map.width, map.height, map.phi0); });
            rows.push_back({name, "sh synthesis", "lmax " + std::to_string(lmax_all) + ", one channel", synth, 0, 0, 0, 0.0, ""});
        }
    }

    // --- 4. I/O against plain OpenImageIO on the same file.
    if (!files.empty() && wants("io")) {
        say("I/O");
        const std::string f = files.front();
        ReadInfo info;
        Image img;
        const double ours = median_seconds(repeats, [&] { img = read_image(f, ColorOptions{}, info); });
        const double plain = median_seconds(repeats, [&] {
            auto in = OIIO::ImageInput::open(f);
            std::vector<float> px(static_cast<size_t>(in->spec().width) * in->spec().height * 3);
            in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data());
        });
        rows.push_back({fs::path(f).stem().string(), "io", "read (OIIO + OCIO)", ours, 0, 0, 0, ours / plain, "over plain OIIO read"});
        const fs::path tmp = fs::path(o.output_dir) / "bench_write.exr", tmp2 = fs::path(o.output_dir) / "bench_write_oiio.exr";
        const double write_ours = median_seconds(repeats, [&] { write_exr(tmp.string(), img, Metadata{}, WriteOptions{}); });
        const double write_plain = median_seconds(repeats, [&] {
            auto out = OIIO::ImageOutput::create(tmp2.string());
            OIIO::ImageSpec spec(img.width, img.height, 3, OIIO::TypeDesc::FLOAT);
            spec.attribute("compression", "piz");
            out->open(tmp2.string(), spec);
            out->write_image(OIIO::TypeDesc::FLOAT, img.rgb.data());
            out->close();
        });
        std::error_code ec;
        fs::remove(tmp, ec), fs::remove(tmp2, ec);
        rows.push_back({fs::path(f).stem().string(), "io", "write float piz (OpenEXR)", write_ours, 0, 0, 0, write_ours / write_plain, "over plain OIIO write"});
    }

    // --- 5. Point-light airlight: formulations and F tables, over the domain.
    if (wants("point")) {
        say("point-light formulations");
        std::mt19937_64 rng(2005);
        std::uniform_real_distribution<double> u01(0, 1);
        std::vector<AirlightQuery> qi, qf;
        std::vector<double> ri, rf;
        const int n = o.quick ? 2000 : 20000;
        for (int i = 0; i < n; ++i) {
            const double g = 0.01 + (kPi - 0.02) * u01(rng), t = 0.25 * std::pow(100.0, u01(rng)), tvp = 0.5 * std::pow(100.0, u01(rng));
            qi.push_back({g, t / 0.1, INFINITY, 0.1});
            qf.push_back({g, t / 0.1, tvp / 0.1, 0.1});
            ri.push_back(airlight_reference(qi.back()));
            rf.push_back(airlight_reference(qf.back()));
        }
        auto measure = [&](const std::string& setting, const std::function<double(const AirlightQuery&)>& fn) {
            double worst_i = 0, worst_f = 0, neg = 0;
            for (int i = 0; i < n; ++i) {
                const double a = fn(qi[i]), b = fn(qf[i]);
                worst_i = std::max(worst_i, std::abs(a - ri[i]) / ri[i]);
                worst_f = std::max(worst_f, std::abs(b - rf[i]) / ri[i]);
                neg = std::min({neg, a, b});
            }
            volatile double sink = 0;
            const double secs = median_seconds(repeats, [&] {
                for (int i = 0; i < n; ++i) sink = sink + fn(qf[i]);
            });
            rows.push_back({"-", "point airlight", setting, secs / n, worst_i, worst_f, neg, 0.0, "seconds per evaluation; errors: max rel (Tvp inf), max over La(inf) (finite)"});
            return worst_f;
        };
        measure("reference (stable, adaptive)", [](const AirlightQuery& q) { return airlight_reference(q); });
        measure("paper eq. 11, exact F", [](const AirlightQuery& q) { return airlight_paper(q, special_f); });
        for (int size : {32, 64, 128, 256}) {
            const AirlightTable t(size, size);
            const double e = measure("fast, " + std::to_string(size) + "x" + std::to_string(size) + " table", [&](const AirlightQuery& q) { return t(q); });
            if (o.quick && size == 128 && e > 1e-3) result.failed_checks.push_back("fast airlight (128x128) error " + fmt(e) + " exceeds 1e-3");
        }
        for (Interpolation interp : {Interpolation::Nearest, Interpolation::Bilinear})
            for (int size : {16, 32, 64, 128, 256}) {
                if (o.quick && size > 64) continue;
                const FTable table(size, size, 10.0, interp);
                measure(std::string("paper eq. 11, F ") + std::to_string(size) + "x" + std::to_string(size) + " " + to_string(interp),
                        [&](const AirlightQuery& q) { return airlight_paper(q, [&](double u, double v) { return table(u, v); }); });
                // The table's own error in F, u in [0, 10], v in [0, pi/2].
                double worst = 0;
                for (int i = 0; i < 2000; ++i) {
                    const double u = 10 * u01(rng), v = kPi / 2 * u01(rng), f = special_f(u, v);
                    if (f > 0) worst = std::max(worst, std::abs(table(u, v) - f) / f);
                }
                rows.push_back({"-", "F table", std::to_string(size) + "x" + std::to_string(size) + " " + to_string(interp), 0.0, 0.0, worst, 0.0, 0.0, "max rel error in F"});
            }
    }

    // --- 6. PSF model against the exact PSF over Tsv: the factorisation's error.
    for (double t : {0.1, 0.25, 0.5, 1.0, 2.0, 3.1, 10.0}) {
        if (!wants("psf")) break;
        const auto e = zonal_psf_exact(t, 64), f = zonal_psf_factored(t, 64);
        double num = 0, den = 0;
        for (int l = 0; l <= 64; ++l) num += (2 * l + 1) * (f[l] - e[l]) * (f[l] - e[l]), den += (2 * l + 1) * e[l] * e[l];
        rows.push_back({"-", "npsf vs exact", "Tsv " + fmt(t), 0.0, std::sqrt(num / den), f[0] / e[0], 0.0, 0.0, "rel L2 of the kernel (bands <= 64); max_rel column: Lambda_0 ratio"});
    }

    // --- 6b. The run-time basis over Tsv 0.05-10 and every object depth
    // (docs/design.md section 11): what each rank buys, beside the paper's
    // rank 1 (NPSF, c = 1, at Tvp = inf only), relative to the per-pixel
    // bound at angles from half a pixel of a 1024x512 map.
    if (wants("runtime") && !o.quick) {
        RuntimeBasisOptions ro;
        ro.min_angle = 0.5 * kPi / 512;
        RuntimeBasis basis;
        const double secs = median_seconds(1, [&] { basis = build_runtime_basis(ro); });
        const std::string range = "Tsv 0.05-10, Tvp 0-inf, X 1e-3";
        rows.push_back({"-", "runtime basis", "rank 1: paper's NPSF, c = 1", 0.0, 0.0, basis.rank1_npsf_error, 0.0, 0.0, range + "; max_rel: error / bound at Tvp = inf"});
        for (size_t r = 0; r < basis.error_by_rank.size(); ++r)
            rows.push_back({"-", "runtime basis", "rank " + std::to_string(r + 1), r + 1 == basis.error_by_rank.size() ? secs : 0.0, 0.0, basis.error_by_rank[r], 0.0, 0.0,
                            range + "; max_rel: error / bound over the whole range (fitted kernels)"});
        // The same basis on the real maps, every pixel, against exact maps.
        std::vector<std::pair<std::string, Image>> real_maps;
        for (const auto& [name, img] : maps)
            if (name != "furnace" && name != "tiny" && name != "large") real_maps.emplace_back(name, img);
        const std::string scratch = (fs::path(o.output_dir) / "runtime-runs").string();
        bench_runtime_maps(real_maps, scratch, o.tolerance, rows, result.failed_checks, say);
        std::error_code ec;
        fs::remove_all(scratch, ec);
    }

    // --- 7. The whole convolve job per pixel, split against sh, on the real
    // maps and the hard synthetic ones (the furnace and the 16x8 map aside:
    // the tests hold those), at Tsv 0 and in fog; --quick: city at Tsv 0.5
    // (tests/test_split.cpp covers the synthetic cases per pixel).
    if (wants("convolve")) {
        std::vector<std::pair<std::string, Image>> job_maps;
        for (const auto& [name, img] : maps)
            if (name != "furnace" && name != "tiny" && name != "large" && (!o.quick || name == "city")) job_maps.emplace_back(name, img);
        const std::string scratch = (fs::path(o.output_dir) / "convolve-runs").string();
        for (double t : o.quick ? std::vector<double>{0.5} : std::vector<double>{0.0, 0.5})
            bench_convolve_accuracy(job_maps, scratch, t, o.tolerance, o.hg_g, rows, result.failed_checks, say);
        std::error_code ec;
        fs::remove_all(scratch, ec);
    }
    // --- 8. The whole job at scale, in child processes.
    if (wants("scale") && !o.quick && !o.executable.empty() && !files.empty()) {
        ReadInfo info;
        Image base = read_image(files.front(), ColorOptions{}, info);
        for (float& v : base.rgb) v = std::isfinite(v) ? std::max(v, 0.0f) : 0.0f;
        bench_convolve_scale(o.executable, base, o.scale_widths, (fs::path(o.output_dir) / "scale-runs").string(), tsv, rows, say);
    }

    // --- 9. The engine set beside cmgen, on the real maps (not --quick).
    // The real maps among them (the bundled and the user's), for the sections that compare whole runs on them.
    auto real_maps = [&] {
        std::vector<std::pair<std::string, Image>> real;
        for (const auto& [name, img] : maps)
            if (name != "furnace" && name != "tiny" && name != "large" && name != "sun" && name != "horizon") real.emplace_back(name, img);
        return real;
    };
    if (wants("engine") && !o.quick) {
        EngineBenchOptions eo;
        eo.cmgen = o.cmgen;
        eo.samples = o.engine_samples;
        eo.repeats = std::min(repeats, 3);
        eo.tolerance = o.tolerance;
        bench_engine(real_maps(), (fs::path(o.output_dir) / "engine-runs").string(), eo, rows, result.failed_checks, say);
        std::error_code ec;
        fs::remove_all(fs::path(o.output_dir) / "engine-runs", ec);
    }

    // --- All scattering orders (bench/bench_orders.h): the bundled and the user's maps.
    std::string orders_md;
    if (wants("orders") && !o.quick) {
        OrdersBenchOptions oo;
        oo.repeats = std::min(repeats, 3);
        oo.tolerance = o.tolerance;
        bench_orders(real_maps(), (fs::path(o.output_dir) / "orders-runs").string(), oo, rows, result.failed_checks, orders_md, say);
        std::error_code ec;
        fs::remove_all(fs::path(o.output_dir) / "orders-runs", ec);
    }

    // --- Checks of --quick, from the rows above.
    if (o.quick) {
        // Error falls as lmax rises: from the lowest to the highest band on
        // every map, and step by step (within 5%) on the smooth horizon. Near
        // a one-pixel sun the last bands can trade places: the sample pixels
        // next to it sit inside the band-limited 1/gamma core at any band.
        for (const auto& [name, img] : maps) {
            if (name == "furnace" || name == "tiny") continue;  // furnace: exact at any band; tiny: two bands
            std::vector<double> errors;
            for (const auto& r : rows)
                if (r.map == name && r.family == "airlight exact hann") errors.push_back(r.rel_l2);
            if (errors.size() >= 2 && !(errors.back() < errors.front()))
                result.failed_checks.push_back(name + ": airlight error does not fall from the lowest to the highest band");
            if (name == "horizon")
                for (size_t i = 1; i < errors.size(); ++i)
                    if (errors[i] > errors[i - 1] * 1.05) result.failed_checks.push_back("horizon: airlight error rises with lmax");
        }
        for (const auto& r : rows)
            if (r.family == "npsf vs exact" && r.setting != "Tsv 1" && !(r.rel_l2 > 1e-3))
                result.failed_checks.push_back("npsf is not worse than the exact PSF at " + r.setting);
        // On the maps the exact PSF must beat npsf at the full band (not on the
        // one-pixel sun, whose error is the band limit's, whatever the model).
        for (const auto& [name, img] : maps) {
            if (name == "sun") continue;
            double exact = -1, npsf = -1;
            for (const auto& r : rows)
                if (r.map == name && r.setting == "lmax " + std::to_string(max_exact_band(img.height))) {
                    if (r.family == "airlight exact hann") exact = r.rel_l2;
                    if (r.family == "airlight npsf hann") npsf = r.rel_l2;
                }
            if (exact >= 0 && npsf >= 0 && !(exact < npsf)) result.failed_checks.push_back(name + ": exact PSF does not beat npsf at Tsv 0.5");
        }
    }

    // --- Recommendations: the cheapest airlight settings within each tolerance.
    std::ostringstream md;
    md << "# fogmap bench" << (o.quick ? " (--quick)" : "") << "\n\nAirlight at Tsv = " << tsv << "; errors against a direct quadrature of the exact PSF "
       << "(rel L2 over sample pixels; max: largest error over the largest reference value; neg: most negative pixel). Times are medians of " << repeats
       << " runs (analysis + filter + synthesis, three channels).\n\n";
    md << "## Recommended settings\n\n| map | tolerance (rel L2) | cheapest setting | time (s) | rel L2 | most negative |\n| --- | --- | --- | --- | --- | --- |\n";
    for (const auto& [name, img] : maps)
        for (double tol : {1e-1, 3e-2, 1e-2}) {
            if (name == "large") break;  // timing only
            // Cheapest = the smallest band that meets the tolerance without a
            // negative pixel (time grows with the band; differences between
            // windows at one band are noise), then the default window.
            auto band = [](const BenchRow& r) { return std::stoi(r.setting.substr(r.setting.find(' ') + 1)); };
            auto window_rank = [](const BenchRow& r) { return r.family.find("hann") != std::string::npos ? 0 : r.family.find("lanczos") != std::string::npos ? 1 : 2; };
            const BenchRow* best = nullptr;
            for (const auto& r : rows)
                if (r.map == name && r.family.rfind("airlight", 0) == 0 && r.family.find("(timing)") == std::string::npos && r.rel_l2 <= tol &&
                    r.most_negative >= 0.0 &&
                    (!best || band(r) < band(*best) || (band(r) == band(*best) && window_rank(r) < window_rank(*best))))
                    best = &r;
            md << "| " << name << " | " << fmt(tol) << " | " << (best ? best->family + ", " + best->setting : "none meets it") << " | "
               << (best ? fmt(best->seconds) : "-") << " | " << (best ? fmt(best->rel_l2) : "-") << " | " << (best ? fmt(best->most_negative) : "-") << " |\n";
        }
    md << "\nFor prefiltered outputs `fogmap convolve --tolerance X` keeps the smallest band whose predicted energy loss (window included) is at most X; "
          "the rows `convolve rule` below measure what that choice costs.\n";
    md << "\n## All measurements\n\n| map | family | setting | time (s) | rel L2 | max | most negative | ratio | note |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& r : rows)
        md << "| " << r.map << " | " << r.family << " | " << r.setting << " | " << fmt(r.seconds) << " | " << fmt(r.rel_l2) << " | " << fmt(r.max_rel) << " | "
           << fmt(r.most_negative) << " | " << (r.baseline_ratio > 0 ? fmt(r.baseline_ratio, r.baseline_ratio < 0.1 ? "%.2g" : "%.2f") : "") << " | " << r.note << " |\n";
    md << orders_md;
    if (!result.failed_checks.empty()) {
        md << "\n## Failed checks\n\n";
        for (const auto& f : result.failed_checks) md << "- " << f << "\n";
    }
    result.markdown = md.str();

    // --- Files.
    fs::create_directories(o.output_dir);
    {
        std::ostringstream csv;
        csv << "map,family,setting,seconds,rel_l2,max_rel,most_negative,baseline_ratio,note\n";
        for (const auto& r : rows)
            csv << r.map << "," << r.family << ",\"" << r.setting << "\"," << fmt(r.seconds, "%.6g") << "," << fmt(r.rel_l2, "%.6g") << "," << fmt(r.max_rel, "%.6g") << ","
                << fmt(r.most_negative, "%.6g") << "," << fmt(r.baseline_ratio, "%.4g") << ",\"" << r.note << "\"\n";
        // Checked, flushed and renamed into place (io/image_io.h): a full disk fails, it leaves no half file.
        write_text_file((fs::path(o.output_dir) / "bench.csv").string(), csv.str());
        write_text_file((fs::path(o.output_dir) / "bench.md").string(), result.markdown);
    }
    {
        // The plot shows the first real map (the bundled one), else the horizon.
        const std::string plot_map = files.empty() ? "horizon" : fs::path(files.front()).stem().string();
        std::map<std::string, std::vector<std::pair<double, double>>> sh_curves, point_curves;
        for (const auto& r : rows) {
            if (r.map == plot_map && (r.family.rfind("airlight", 0) == 0 || r.family == "irradiance hann" || r.family == "specular s64 hann"))
                sh_curves[r.family].push_back({r.seconds, r.rel_l2});
            if (r.family == "point airlight") {
                const std::string fam = r.setting.rfind("fast", 0) == 0 ? "fast (table size)" : r.setting.find(" F ") != std::string::npos
                                            ? std::string("eq. 11, F table ") + (r.setting.find("nearest") != std::string::npos ? "nearest" : "bilinear")
                                            : r.setting;
                point_curves[fam].push_back({r.seconds, std::max(r.max_rel, 1e-17)});
            }
        }
        std::ostringstream svg;
        svg << "<svg xmlns='http://www.w3.org/2000/svg' width='1060' height='360' font-family='sans-serif'>\n<rect width='1060' height='360' fill='white'/>\n"
            << svg_plot(sh_curves, "time (s, median)", "relative L2 error", "SH outputs on " + plot_map + " (curve: lmax sweep)", 0, 0)
            << svg_plot(point_curves, "time per evaluation (s)", "max error / La(inf)", "point-light airlight", 530, 0) << "</svg>\n";
        write_text_file((fs::path(o.output_dir) / "bench.svg").string(), svg.str());
    }
    return result;
}

}  // namespace fogmap
