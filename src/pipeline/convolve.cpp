#include "pipeline/convolve.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/kernel.h"
#include "pipeline/split.h"
#include "fogmap_version.h"
#include "pipeline/latlong_sh.h"
#include "sh/sh_transform.h"
#include "util/json.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string num(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", std::isfinite(v) ? v : 0.0);
    return buf;
}

void scale_and_add(Image& into, const Image& from, float scale) {
    for (size_t i = 0; i < into.rgb.size(); ++i) into.rgb[i] += scale * from.rgb[i];
}

double min_value(const Image& image) {
    double m = INFINITY;
    for (float v : image.rgb) m = std::min(m, static_cast<double>(v));
    return image.rgb.empty() ? 0.0 : m;
}

struct PixelRepairs {
    size_t nonfinite = 0, negative = 0;
};

PixelRepairs repair_pixels(Image& image, const ConvolveOptions& o) {
    PixelRepairs r;
    size_t first = SIZE_MAX;
    for (size_t i = 0; i < image.rgb.size(); ++i)
        if (!std::isfinite(image.rgb[i])) {
            if (first == SIZE_MAX) first = i;
            ++r.nonfinite;
        }
    if (r.nonfinite && o.nonfinite == NonFinitePolicy::Error) {
        const size_t p = first / 3;
        throw Error(Error::Kind::BadInput, o.input + ": " + std::to_string(r.nonfinite) + " non-finite (NaN or Inf) values, the first at pixel x=" +
                                               std::to_string(p % image.width) + " y=" + std::to_string(p / image.width) +
                                               "; repair them with --fix-nonfinite black|neighbors");
    }
    if (r.nonfinite) {
        const std::vector<float> original = image.rgb;
        for (size_t i = 0; i < image.rgb.size(); ++i) {
            if (std::isfinite(original[i])) continue;
            double sum = 0.0;
            int count = 0;
            if (o.nonfinite == NonFinitePolicy::Neighbors) {
                // Mean of the finite 4-neighbours (wrapping in longitude).
                const long p = static_cast<long>(i / 3), c = static_cast<long>(i % 3), w = image.width, h = image.height;
                const long x = p % w, y = p / w;
                const long nx[4] = {(x + 1) % w, (x + w - 1) % w, x, x}, ny[4] = {y, y, y - 1, y + 1};
                for (int k = 0; k < 4; ++k) {
                    if (ny[k] < 0 || ny[k] >= h) continue;
                    const float v = original[3 * (ny[k] * w + nx[k]) + c];
                    if (std::isfinite(v)) sum += v, ++count;
                }
            }
            image.rgb[i] = count ? static_cast<float>(sum / count) : 0.0f;
        }
    }
    for (float& v : image.rgb)
        if (v < 0.0f) {
            ++r.negative;
            if (!o.keep_negative) v = 0.0f;
        }
    return r;
}

}  // namespace

Method parse_method(const std::string& name) {
    if (name == "split") return Method::Split;
    if (name == "sh") return Method::Sh;
    throw_invalid("--method: expected split or sh, got '" + name + "'");
}

const char* to_string(Method method) { return method == Method::Split ? "split" : "sh"; }

const std::set<std::string>& known_outputs() {
    static const std::set<std::string> names = {"attenuated", "airlight", "fogged", "irradiance", "specular", "basis", "sh", "report"};
    return names;
}

std::string specular_name(double exponent) {
    char buf[64];
    if (exponent == std::floor(exponent) && exponent < 1e6) std::snprintf(buf, sizeof buf, "specular_s%04d", static_cast<int>(exponent));
    else std::snprintf(buf, sizeof buf, "specular_s%g", exponent);
    return buf;
}

ConvolveResult run_convolve(const ConvolveOptions& o) {
    const auto t_start = Clock::now();
    auto progress = [&](const std::string& stage, double f) {
        if (o.progress) o.progress(stage, f);
    };
    auto wants = [&](const char* name) { return o.outputs.count(name) > 0; };
    if (!(o.tsv >= 0.0) || !std::isfinite(o.tsv)) throw_invalid("--tsv must be finite and >= 0");
    if (!(o.tolerance > 0.0 && o.tolerance < 1.0)) throw_invalid("--tolerance must lie in (0, 1)");
    for (const auto& name : o.outputs)
        if (!known_outputs().count(name)) throw_invalid("--outputs: unknown output '" + name + "'");

    std::ostringstream stages;
    // 1. Read, to scene-linear.
    auto t = Clock::now();
    progress("read", 0.0);
    ReadInfo info;
    Image input = read_image(o.input, o.color, info);
    const PixelRepairs repairs = repair_pixels(input, o);
    stages << "\"read\": " << num(seconds_since(t));

    std::error_code ec;
    fs::create_directories(o.output_dir, ec);
    if (ec || !fs::is_directory(o.output_dir)) throw Error(Error::Kind::OutputFailure, o.output_dir + ": cannot create the output folder: " + ec.message());
    const fs::path input_path = fs::weakly_canonical(o.input, ec);

    // 2. Analysis once, at the highest band the input resolves exactly (or --lmax).
    t = Clock::now();
    progress("analysis", 0.0);
    const int analysis_lmax = o.lmax >= 0 ? std::min(o.lmax, max_exact_band(input.height)) : max_exact_band(input.height);
    ShCoefficients input_sh[3];
    for (int c = 0; c < 3; ++c) {
        input_sh[c] = analyse_channel(input, c, analysis_lmax);
        progress("analysis", (c + 1) / 3.0);
    }
    const std::vector<double> power = power_spectrum(input_sh);
    stages << ", \"analysis\": " << num(seconds_since(t));

    // 3. Kernels. The airlight PSF: exact for this Tsv, or the factorisation.
    t = Clock::now();
    const double attenuation = std::exp(-o.tsv);  // eq. 27
    const std::vector<double> npsf_lambda = zonal_npsf(analysis_lmax);
    std::vector<double> psf_lambda = o.psf == PsfModel::Exact ? zonal_psf_exact(o.tsv, analysis_lmax) : npsf_lambda;
    if (o.psf != PsfModel::Exact)
        for (double& v : psf_lambda) v *= o.tsv * std::exp(-o.tsv);  // eq. 22
    std::vector<double> fogged_lambda(psf_lambda);  // attenuated + airlight in SH (eq. 26)
    for (double& v : fogged_lambda) v += attenuation;
    stages << ", \"kernels\": " << num(seconds_since(t));

    ConvolveResult result;
    std::vector<std::pair<std::string, Image>> pending;  // written together at the end
    std::vector<std::pair<std::string, std::string>> kinds;

    auto filtered = [&](const std::vector<double>& lambda, int width, int height, int lmax) {
        return filter_image(input_sh, lambda, o.window, lmax, width, height);
    };
    auto add_output = [&](const std::string& file, Image image, int lmax, double error, const std::string& kind) {
        OutputRecord record;
        record.file = file;
        record.width = image.width;
        record.height = image.height;
        record.lmax = lmax;
        record.truncation_error = error;
        record.min_value = min_value(image);
        result.outputs.push_back(record);
        kinds.emplace_back(file, kind);
        pending.emplace_back(file, std::move(image));
    };
    auto product = [](std::vector<double> a, const std::vector<double>& b) {
        for (size_t l = 0; l < a.size(); ++l) a[l] *= l < b.size() ? b[l] : 0.0;
        return a;
    };
    auto band_for = [&](const std::vector<double>& lambda) {
        return choose_band(lambda, power, o.tolerance, o.window, analysis_lmax);
    };

    // 4. Full-resolution outputs.
    t = Clock::now();
    progress("airlight", 0.0);
    const bool need_airlight = wants("airlight") || wants("fogged");
    if (wants("attenuated")) {
        Image att = input;
        for (float& v : att.rgb) v *= static_cast<float>(attenuation);
        add_output("attenuated.exr", std::move(att), analysis_lmax, 0.0, "attenuated");
    }
    const bool split = o.method == Method::Split;
    const bool need_prefilter = wants("irradiance") || wants("specular");
    Image fogged_map;  // what the prefiltered outputs of the split method see
    if (split && (need_airlight || need_prefilter)) {
        const ZonalKernel psf = o.psf == PsfModel::Exact ? psf_kernel(o.tsv) : psf_factored_kernel(o.tsv);
        AirlightResult air = airlight_split(input, psf, analysis_lmax, {[&](double f) { progress("airlight", f); }});
        Image fogged = std::move(air.image);
        Image airlight;
        if (wants("airlight")) airlight = fogged;
        for (size_t i = 0; i < fogged.rgb.size(); ++i) fogged.rgb[i] += static_cast<float>(attenuation) * input.rgb[i];
        auto add_air = [&](const std::string& file, Image image, const std::string& kind) {
            add_output(file, std::move(image), air.lmax, air.far_error, kind);
            result.outputs.back().method = "split";
            result.outputs.back().estimated_error = air.far_error;
        };
        if (wants("fogged")) add_air("fogged.exr", fogged, "fogged");
        if (wants("airlight")) add_air("airlight.exr", std::move(airlight), "airlight");
        fogged_map = std::move(fogged);
    } else if (need_airlight) {
        // The airlight keeps every band the input resolves by default:
        // its 1/gamma core makes the spectrum fall only as 1/l.
        const int l = analysis_lmax;
        Image air = filter_image(input_sh, psf_lambda, o.window, l, input.width, input.height,
                                 [&](int c) { progress("airlight", (c + 1) / 3.0); });
        const double err = truncation_error(psf_lambda, power, l, o.window);
        if (wants("fogged")) {
            Image fogged = air;
            scale_and_add(fogged, input, static_cast<float>(attenuation));
            add_output("fogged.exr", std::move(fogged), l, err, "fogged");
        }
        if (wants("airlight")) add_output("airlight.exr", std::move(air), l, err, "airlight");
    }
    stages << ", \"airlight\": " << num(seconds_since(t));

    // 5. Prefiltered lighting: irradiance and Phong lobes of the fogged map.
    t = Clock::now();
    auto add_prefiltered = [&](const std::string& file, const ZonalKernel& lobe, const std::string& kind) {
        PrefilterResult r = prefilter_split(fogged_map, lobe, o.tolerance, analysis_lmax, o.min_prefilter_height);
        const int w = r.image.width, h = r.image.height;
        add_output(file, std::move(r.image), r.lmax, r.estimated_error, kind);
        OutputRecord& rec = result.outputs.back();
        rec.method = r.method;
        rec.estimated_error = r.estimated_error;
        rec.bright_pixels = r.bright_pixels;
        if (!r.met)
            result.warnings.push_back(file + ": the input's " + std::to_string(analysis_lmax) + " bands do not reach --tolerance " + num(o.tolerance) +
                                      " at every pixel; estimated error " + num(r.estimated_error) + " of the bound (" + std::to_string(w) + "x" +
                                      std::to_string(h) + ")");
    };
    const auto cosine = zonal_clamped_cosine(analysis_lmax);
    ShCoefficients irradiance_sh[3];
    if (wants("irradiance") || wants("sh")) {
        progress("irradiance", 0.0);
        const auto lambda = product(fogged_lambda, cosine);
        const int l = band_for(lambda);
        const int h = grid_height(l, input.height);
        if (wants("irradiance") && split) add_prefiltered("irradiance.exr", cosine_kernel(), "irradiance");
        else if (wants("irradiance"))
            add_output("irradiance.exr", filtered(lambda, 2 * h, h, l), l, truncation_error(lambda, power, l, o.window), "irradiance");
        for (int c = 0; c < 3; ++c) irradiance_sh[c] = sh_multiply(input_sh[c], lambda, std::min(analysis_lmax, std::max(o.sh_bands - 1, 0)));
    }
    if (wants("specular")) {
        for (size_t i = 0; i < o.phong.size(); ++i) {
            progress("specular", static_cast<double>(i) / o.phong.size());
            if (split) {
                add_prefiltered(specular_name(o.phong[i]) + ".exr", phong_kernel(o.phong[i]), "specular");
                continue;
            }
            const auto lambda = product(fogged_lambda, zonal_phong(o.phong[i], analysis_lmax));
            const int l = band_for(lambda);
            const int h = grid_height(l, input.height);
            add_output(specular_name(o.phong[i]) + ".exr", filtered(lambda, 2 * h, h, l), l, truncation_error(lambda, power, l, o.window), "specular");
        }
    }
    // Basis for run-time Tsv: the same filters on L and on L conv NPSF (eq. 22):
    // fogged(T) = e^-T X[L] + T e^-T X[L conv NPSF].
    if (wants("basis")) {
        fs::create_directories(fs::path(o.output_dir) / "basis", ec);
        const int full = analysis_lmax;
        add_output("basis/L.exr", Image(input), full, 0.0, "basis");
        add_output("basis/npsf.exr", filtered(npsf_lambda, input.width, input.height, full), full, truncation_error(npsf_lambda, power, full, o.window), "basis");
        auto both = [&](const std::string& stem, const std::vector<double>& lobe) {
            const int l = band_for(product(fogged_lambda, lobe));
            const int h = grid_height(l, input.height);
            add_output("basis/" + stem + "_L.exr", filtered(lobe, 2 * h, h, l), l, truncation_error(lobe, power, l, o.window), "basis");
            const auto with_npsf = product(npsf_lambda, lobe);
            add_output("basis/" + stem + "_npsf.exr", filtered(with_npsf, 2 * h, h, l), l, truncation_error(with_npsf, power, l, o.window), "basis");
        };
        both("irradiance", cosine);
        for (double s : o.phong) both(specular_name(s), zonal_phong(s, analysis_lmax));
    }
    stages << ", \"prefilter\": " << num(seconds_since(t));

    // 6. Write: every image, then sh.json and report.json.
    t = Clock::now();
    Metadata meta;
    meta.strings = {{"fogmap:version", FOGMAP_VERSION}, {"fogmap:psf", to_string(o.psf)}, {"fogmap:window", to_string(o.window)},
                    {"fogmap:input", o.input}, {"fogmap:colorspace", info.colorspace}, {"oiio:ColorSpace", "Linear Rec.709 (sRGB)"}};
    meta.floats = {{"fogmap:tsv", static_cast<float>(o.tsv)}};
    if (o.beta >= 0) meta.floats.push_back({"fogmap:beta", static_cast<float>(o.beta)});
    if (o.distance >= 0) meta.floats.push_back({"fogmap:distance", static_cast<float>(o.distance)});
    // Refuse before writing anything if an output would replace the input.
    for (const std::string name : {"sh.json", "report.json"})
        if (fs::weakly_canonical(fs::path(o.output_dir) / name, ec) == input_path)
            throw Error(Error::Kind::OutputFailure, (fs::path(o.output_dir) / name).string() + ": would overwrite the input; choose another output folder");
    for (const auto& [file, image] : pending)
        if (fs::weakly_canonical(fs::path(o.output_dir) / file, ec) == input_path)
            throw Error(Error::Kind::OutputFailure, (fs::path(o.output_dir) / file).string() + ": would overwrite the input; choose another output folder");
    size_t clamped_half = 0;
    for (size_t i = 0; i < pending.size(); ++i) {
        progress("write", static_cast<double>(i) / pending.size());
        const fs::path target = fs::path(o.output_dir) / pending[i].first;
        Metadata m = meta;
        m.ints.push_back({"fogmap:lmax", result.outputs[i].lmax});
        m.strings.push_back({"fogmap:output", kinds[i].second});
        if (kinds[i].second == "irradiance" || pending[i].first.find("irradiance") != std::string::npos)
            m.strings.push_back({"fogmap:irradiance", "E (irradiance; divide by pi for the radiance of a white Lambertian surface)"});
        clamped_half += write_exr(target.string(), pending[i].second, m, o.write);
    }

    auto write_text = [&](const std::string& name, const std::string& text) {
        const fs::path target = fs::path(o.output_dir) / name;
        const fs::path temp = fs::path(o.output_dir) / ("." + name + ".tmp");
        FILE* f = std::fopen(temp.c_str(), "wb");
        const bool ok = f && std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fclose(f) == 0;
        if (!ok) {
            fs::remove(temp, ec);
            throw Error(Error::Kind::OutputFailure, target.string() + ": cannot write");
        }
        fs::rename(temp, target, ec);
        if (ec) throw Error(Error::Kind::OutputFailure, target.string() + ": cannot move into place: " + ec.message());
    };
    if (wants("sh")) {
        const int bands = std::min(o.sh_bands, analysis_lmax + 1);
        ShCoefficients fogged_sh[3];
        for (int c = 0; c < 3; ++c) fogged_sh[c] = sh_multiply(input_sh[c], fogged_lambda, std::max(bands - 1, 0));
        auto block = [&](const ShCoefficients (&sh)[3]) {
            std::vector<double> r = real_sh(sh[0], bands), g = real_sh(sh[1], bands), b = real_sh(sh[2], bands);
            std::string s = "[";
            for (size_t i = 0; i < r.size(); ++i) s += (i ? ", " : "") + std::string("[") + num(r[i]) + ", " + num(g[i]) + ", " + num(b[i]) + "]";
            return s + "]";
        };
        std::string json = "{\n  \"convention\": \"real orthonormal SH without Condon-Shortley phase (Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z, Y11 = 0.488603 x), ordered l = 0.., m = -l..l, RGB per coefficient\",\n"
                           "  \"frame\": \"SH x = +Z, y = +X, z = +Y (up) of the OpenEXR lat-long convention\",\n"
                           "  \"bands\": " + std::to_string(bands) + ",\n  \"tsv\": " + num(o.tsv) + ",\n  \"psf\": \"" + to_string(o.psf) + "\",\n"
                           "  \"fogged\": " + block(fogged_sh) + ",\n"
                           "  \"irradiance\": " + block(irradiance_sh) + ",\n  \"irradiance_units\": \"E (divide by pi for the radiance of a white Lambertian surface)\"\n}\n";
        write_text("sh.json", json);
    }
    stages << ", \"write\": " << num(seconds_since(t));
    result.seconds_total = seconds_since(t_start);

    std::ostringstream report;
    report << "{\n  \"fogmap_version\": \"" << FOGMAP_VERSION << "\",\n  \"input\": " << json_string(o.input) << ",\n"
           << "  \"input_size\": [" << input.width << ", " << input.height << "],\n"
           << "  \"colorspace\": \"" << info.colorspace << "\", \"colorspace_source\": \"" << info.colorspace_source << "\",\n"
           << "  \"tsv\": " << num(o.tsv) << ", \"psf\": \"" << to_string(o.psf) << "\", \"method\": \"" << to_string(o.method) << "\", \"window\": \"" << to_string(o.window) << "\",\n"
           << "  \"tolerance\": " << num(o.tolerance) << ", \"analysis_lmax\": " << analysis_lmax << ",\n"
           << "  \"nonfinite_values\": " << repairs.nonfinite << ", \"negative_values\": " << repairs.negative
           << ", \"negative_policy\": \"" << (o.keep_negative ? "kept" : "clamped to 0") << "\", \"half_clamped_values\": " << clamped_half << ",\n";
    if (o.psf != PsfModel::Exact) {
        // What the factorisation costs on this map: energy and relative L2
        // error of the factored airlight against the exact one.
        const auto exact = zonal_psf_exact(o.tsv, analysis_lmax);
        double diff = 0, norm = 0;
        for (int l = 0; l <= analysis_lmax; ++l) {
            diff += std::pow(psf_lambda[l] - exact[l], 2) * power[l];
            norm += exact[l] * exact[l] * power[l];
        }
        report << "  \"factorisation_energy_ratio\": " << num(exact[0] > 0 ? psf_lambda[0] / exact[0] : 1.0)
               << ", \"factorisation_l2_error\": " << num(norm > 0 ? std::sqrt(diff / norm) : 0.0) << ",\n";
    }
    report << "  \"seconds\": {" << stages.str() << ", \"total\": " << num(result.seconds_total) << "},\n  \"outputs\": [";
    for (size_t i = 0; i < result.outputs.size(); ++i) {
        const auto& r = result.outputs[i];
        report << (i ? ",\n    " : "\n    ") << "{\"file\": \"" << r.file << "\", \"size\": [" << r.width << ", " << r.height << "], \"lmax\": " << r.lmax
               << ", \"truncation_error\": " << num(r.truncation_error) << ", \"min_value\": " << num(r.min_value);
        if (!r.method.empty())
            report << ", \"method\": \"" << r.method << "\", \"estimated_error\": " << num(r.estimated_error) << ", \"bright_pixels\": " << r.bright_pixels;
        report << "}";
    }
    report << "\n  ],\n  \"warnings\": [";
    std::vector<std::string> warnings = info.warnings;
    warnings.insert(warnings.end(), result.warnings.begin(), result.warnings.end());
    for (size_t i = 0; i < warnings.size(); ++i) report << (i ? ", " : "") << json_string(warnings[i]);
    report << "]\n}\n";
    result.report_json = report.str();
    if (wants("report")) write_text("report.json", result.report_json);
    progress("done", 1.0);
    return result;
}

}  // namespace fogmap
