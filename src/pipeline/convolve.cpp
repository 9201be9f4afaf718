#include "pipeline/convolve.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/kernel.h"
#include "fogmap_version.h"
#include "io/output_safety.h"
#include "sh/latlong_sh.h"
#include "pipeline/split.h"
#include "core/runtime_basis.h"
#include "sh/sh_transform.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace fogmap {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The smallest and largest value of an image, in one pass ({0, 0} if empty).
std::pair<double, double> value_range(const Image& image) {
    if (image.rgb.empty()) return {0.0, 0.0};
    const auto [lo, hi] = std::minmax_element(image.rgb.begin(), image.rgb.end());
    return {*lo, *hi};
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

// The lobes of a run as (file stem, kernel spec), in the order they are
// made: the cosine (irradiance), then a Phong lobe per --phong exponent.
// The basis has all of them; the prefiltered outputs those --outputs asks for.
std::vector<std::pair<std::string, std::string>> all_lobes(const ConvolveOptions& o) {
    std::vector<std::pair<std::string, std::string>> out{{"irradiance", "cosine"}};
    for (double s : o.phong) out.emplace_back(specular_name(s), phong_kernel(s).spec());
    return out;
}

std::vector<std::pair<std::string, std::string>> lobes(const ConvolveOptions& o) {
    std::vector<std::pair<std::string, std::string>> out;
    for (auto& lobe : all_lobes(o))
        if (o.outputs.count(lobe.first == "irradiance" ? "irradiance" : "specular")) out.push_back(std::move(lobe));
    return out;
}

}  // namespace

std::vector<PlannedOutput> plan_outputs(const ConvolveOptions& o) {
    auto wants = [&](const char* name) { return o.outputs.count(name) > 0; };
    std::vector<PlannedOutput> plan;
    if (wants("attenuated")) plan.push_back({"attenuated.exr", "attenuated", ""});
    if (wants("airlight")) plan.push_back({"airlight.exr", "airlight", ""});
    if (wants("fogged")) plan.push_back({"fogged.exr", "fogged", ""});
    for (const auto& [stem, spec] : lobes(o)) plan.push_back({stem + ".exr", stem == "irradiance" ? "irradiance" : "specular", spec});
    if (wants("basis")) {
        plan.push_back({"basis/L.exr", "basis", ""});
        plan.push_back({"basis/npsf.exr", "basis", ""});
        for (const auto& [stem, spec] : all_lobes(o)) {
            plan.push_back({"basis/" + stem + "_L.exr", "basis", spec});
            plan.push_back({"basis/" + stem + "_npsf.exr", "basis", spec});
        }
    }
    // The run-time basis: its rank comes from the fit, so its maps are
    // planned as a folder (every file under runtime/).
    if (wants("runtime")) {
        plan.push_back({"runtime/", "runtime", ""});
        plan.push_back({"runtime.json", "runtime", ""});
    }
    if (wants("sh")) plan.push_back({"sh.json", "sh", ""});
    if (wants("report")) plan.push_back({"report.json", "report", ""});
    return plan;
}

namespace {

// Where the outputs go while the job runs: a hidden folder inside the
// output folder. Each output is written there as soon as it is made (and
// its pixels released); only when the whole job has succeeded are they
// moved into place, so a failure leaves no partial output behind.
// The folder is locked for the run (a second run into it refuses), the
// partial folders of runs that died are removed, and this run's is removed
// if it is interrupted (io/output_safety.h).
class Staging {
public:
    explicit Staging(const fs::path& folder)
        : lock_(folder), folder_(folder), stage_(folder / (kPartialPrefix + std::to_string(getpid()))), remove_on_interrupt_(stage_) {
        remove_stale_partials(folder, kPartialPrefix);
        std::error_code ec;
        fs::remove_all(stage_, ec);
        fs::create_directories(stage_, ec);
        if (ec) throw Error(Error::Kind::OutputFailure, folder.string() + ": cannot write to the output folder: " + ec.message());
    }
    Staging(const Staging&) = delete;
    Staging& operator=(const Staging&) = delete;
    ~Staging() {
        std::error_code ec;
        fs::remove_all(stage_, ec);
    }
    // The staged path of `file` (relative to the output folder).
    std::string path(const std::string& file) {
        const fs::path p = stage_ / file;
        std::error_code ec;
        fs::create_directories(p.parent_path(), ec);
        if (std::find(files_.begin(), files_.end(), file) == files_.end()) files_.push_back(file);  // a file made again is staged once
        return p.string();
    }
    // The files staged so far, with their sizes in bytes.
    Json manifest() const {
        Json files = Json::array();
        for (const std::string& file : files_) {
            std::error_code ec;
            const auto bytes = fs::file_size(stage_ / file, ec);
            files.push_back({{"file", file}, {"bytes", ec ? 0 : bytes}});
        }
        return files;
    }
    // Moves the staged set into place and removes what an earlier run's set
    // has that this one does not: a folder holds one set. A signal waits for
    // it to finish (DeferInterrupts), so it never leaves a mixed folder.
    void commit() {
        const DeferInterrupts defer;
        for (const std::string& file : files_) {
            const fs::path target = folder_ / file;
            std::error_code ec;
            fs::create_directories(target.parent_path(), ec);
            fs::rename(stage_ / file, target, ec);
            if (ec) throw Error(Error::Kind::OutputFailure, target.string() + ": cannot move into place: " + ec.message());
            if (target.parent_path() != folder_) sync_folder(target.parent_path());
        }
        remove_previous_set();
        sync_folder(folder_);
        files_.clear();
    }

private:
    // Names only fogmap's convolve writes at the top of an output folder; the
    // basis/ and runtime/ subfolders hold nothing else.
    static bool is_set_file(const std::string& name) {
        static const std::set<std::string> fixed = {"attenuated.exr", "airlight.exr", "fogged.exr", "irradiance.exr", "runtime.json", "sh.json", "report.json"};
        const bool specular = name.rfind("specular_s", 0) == 0 && name.size() > 14 && name.compare(name.size() - 4, 4, ".exr") == 0;
        return fixed.count(name) || specular;
    }
    void remove_previous_set() const {
        const std::set<std::string> made(files_.begin(), files_.end());
        std::error_code ec;
        for (fs::directory_iterator it(folder_, ec), end; !ec && it != end; it.increment(ec)) {
            const std::string name = it->path().filename().string();
            std::error_code rm;
            if (it->is_regular_file(rm) && is_set_file(name) && !made.count(name)) fs::remove(it->path(), rm);
            if ((name == "basis" || name == "runtime") && it->is_directory(rm) && !it->is_symlink(rm)) {
                for (fs::directory_iterator f(it->path(), rm), fend; !rm && f != fend; f.increment(rm))
                    if (std::error_code e; f->is_regular_file(e) && !made.count(name + "/" + f->path().filename().string())) fs::remove(f->path(), e);
                if (fs::is_empty(it->path(), rm)) fs::remove(it->path(), rm);
            }
        }
    }

    static constexpr const char* kPartialPrefix = ".fogmap-partial-";
    FolderLock lock_;
    fs::path folder_, stage_;
    RemoveOnInterrupt remove_on_interrupt_;
    std::vector<std::string> files_;
};

Json real_sh_json(const ShCoefficients (&sh)[3], int bands) {
    const std::vector<double> r = real_sh(sh[0], bands), g = real_sh(sh[1], bands), b = real_sh(sh[2], bands);
    Json out = Json::array();
    for (size_t i = 0; i < r.size(); ++i) out.push_back({r[i], g[i], b[i]});
    return out;
}

}  // namespace

Method parse_method(const std::string& name) {
    if (name == "split") return Method::Split;
    if (name == "sh") return Method::Sh;
    throw_invalid("--method: expected split or sh, got '" + name + "'");
}

const char* to_string(Method method) { return method == Method::Split ? "split" : "sh"; }

const std::set<std::string>& known_outputs() {
    static const std::set<std::string> names = {"attenuated", "airlight", "fogged", "irradiance", "specular", "basis", "runtime", "sh", "report"};
    return names;
}

std::string specular_name(double exponent) {
    char buf[64];
    if (exponent == std::floor(exponent) && exponent <= 1e15) std::snprintf(buf, sizeof buf, "specular_s%04.0f", exponent);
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

    // 0. Plan: refuse before reading or writing anything if an output would
    //    replace the input.
    std::error_code ec;
    const fs::path input_path = fs::weakly_canonical(o.input, ec);
    const std::vector<PlannedOutput> plan = plan_outputs(o);
    for (const PlannedOutput& p : plan)
        if (fs::weakly_canonical(fs::path(o.output_dir) / p.file, ec) == input_path ||
            (p.file.back() == '/' && input_path.string().rfind(fs::weakly_canonical(fs::path(o.output_dir) / p.file, ec).string(), 0) == 0))
            throw Error(Error::Kind::OutputFailure, (fs::path(o.output_dir) / p.file).string() + ": would overwrite the input; choose another output folder");

    Json seconds = Json::object();
    // 1. Read, to scene-linear.
    auto t = Clock::now();
    progress("read", 0.0);
    ReadInfo info;
    Image input = read_image(o.input, o.color, info, o.max_pixels);
    const PixelRepairs repairs = repair_pixels(input, o);
    const int input_width = input.width, input_height = input.height;
    const double input_peak = value_range(input).second;
    // A map of few rows carries too few bands for the per-pixel bound (16x8
    // and 32x16 were 9-260x over it, 64x32 within): it is worked on as the
    // same pixel-constant function on a grid an odd factor finer, and the
    // outputs at the input's size are read back at its pixel centres.
    const bool split = o.method == Method::Split;
    const int replicate = split ? replication_factor(input.height) : 1;
    Image input_pixels;  // the input at its own size, when it is replicated
    if (replicate > 1) {
        input_pixels = input;
        input = replicate_pixels(input, replicate);
    }
    // Without replication both hand back the image itself: no copy of a full-size map.
    Image centres;  // at_input_size's result, valid until its next call
    auto at_input_size = [&](const Image& image) -> const Image& {
        if (replicate == 1) return image;
        centres = block_centres(image, replicate);
        return centres;
    };
    Image grid;  // working_grid's result, valid until its next call
    auto working_grid = [&](const Image& image) -> const Image& {
        if (replicate == 1) return image;
        grid = replicate_pixels(image, replicate);
        return grid;
    };
    const Image& input_at_size = replicate > 1 ? input_pixels : input;
    seconds["read"] = seconds_since(t);

    prepare_output_folder(o.output_dir);
    Staging staging(o.output_dir);

    // 2. SH analysis of the input, once, where an output needs it: every band
    //    the input resolves for the SH method, the basis and the factorisation
    //    report; only sh.json's bands for the split method.
    t = Clock::now();
    progress("analysis", 0.0);
    // The split's band is the working grid's; the SH analysis (sh.json, the
    // basis, --method sh) reads the input as it is, at the bands it resolves.
    const int full_lmax = o.lmax >= 0 ? std::min(o.lmax, max_exact_band(input.height)) : max_exact_band(input.height);
    const int sh_lmax = o.lmax >= 0 ? std::min(o.lmax, max_exact_band(input_height)) : max_exact_band(input_height);
    const int sh_json_lmax = std::min(sh_lmax, std::max(o.sh_bands - 1, 0));
    const bool need_full = !split || wants("basis") || o.psf != PsfModel::Exact;
    const int analysis_lmax = need_full ? sh_lmax : sh_json_lmax;
    const bool need_analysis = need_full || wants("sh");
    ShCoefficients input_sh[3];
    std::vector<double> power;
    if (need_analysis) {
        for (int c = 0; c < 3; ++c) {
            input_sh[c] = analyse_channel(input_at_size, c, analysis_lmax);
            progress("analysis", (c + 1) / 3.0);
        }
        power = power_spectrum(input_sh);
    }
    seconds["analysis"] = seconds_since(t);

    // 3. Kernels. The airlight PSF: exact for this Tsv, or the factorisation.
    t = Clock::now();
    const double attenuation = std::exp(-o.tsv);  // eq. 27
    const ZonalKernel psf = o.psf == PsfModel::Exact ? psf_kernel(o.tsv) : psf_factored_kernel(o.tsv);  // eq. 20 or 22
    const std::vector<double> npsf_lambda = zonal_npsf(analysis_lmax);  // the multipliers alone: no table of the kernel
    const std::vector<double> psf_lambda = psf.multipliers(analysis_lmax);
    std::vector<double> fogged_lambda(psf_lambda);  // attenuated + airlight in SH (eq. 26)
    for (double& v : fogged_lambda) v += attenuation;
    seconds["kernels"] = seconds_since(t);

    Metadata meta;
    meta.strings = {{"fogmap:version", FOGMAP_VERSION}, {"fogmap:psf", to_string(o.psf)}, {"fogmap:kernel", psf.spec()}, {"fogmap:window", to_string(o.window)},
                    {"fogmap:input", o.input}, {"fogmap:colorspace", info.colorspace}, {"oiio:ColorSpace", "Linear Rec.709 (sRGB)"}};
    meta.floats = {{"fogmap:tsv", static_cast<float>(o.tsv)}};
    if (o.beta >= 0) meta.floats.push_back({"fogmap:beta", static_cast<float>(o.beta)});
    if (o.distance >= 0) meta.floats.push_back({"fogmap:distance", static_cast<float>(o.distance)});

    ConvolveResult result;
    size_t clamped_half = 0;
    double write_seconds = 0.0;
    // Each output is written the moment it is made; the image is released.
    // Each output is one of the plan's; its kind and metadata come from there.
    auto emit = [&](const std::string& file, const Image& image, int lmax, double error) -> OutputRecord& {
        auto planned = std::find_if(plan.begin(), plan.end(), [&](const PlannedOutput& p) {
            return p.file == file || (p.file.back() == '/' && file.rfind(p.file, 0) == 0);
        });
        if (planned == plan.end()) throw std::logic_error(file + " is made but was not planned");
        const std::string& kind = planned->kind;
        const auto t_write = Clock::now();
        OutputRecord record;
        record.file = file;
        record.width = image.width;
        record.height = image.height;
        record.lmax = lmax;
        record.truncation_error = error;
        std::tie(record.min_value, record.max_value) = value_range(image);
        Metadata m = meta;
        m.ints.push_back({"fogmap:lmax", lmax});
        m.strings.push_back({"fogmap:output", kind});
        if (!planned->lobe.empty()) m.strings.push_back({"fogmap:lobe", planned->lobe});
        if (planned->lobe == "cosine")
            m.strings.push_back({"fogmap:irradiance", "E (irradiance; divide by pi for the radiance of a white Lambertian surface)"});
        WriteOptions write = o.write;
        if (kind == "runtime") write.half = false;  // combined with signed coefficients: half would cancel
        clamped_half += write_exr(staging.path(file), image, m, write);
        write_seconds += seconds_since(t_write);
        // A file made again (a run-time filter at a larger size) replaces its record.
        result.outputs.erase(std::remove_if(result.outputs.begin(), result.outputs.end(), [&](const OutputRecord& r) { return r.file == file; }),
                             result.outputs.end());
        result.outputs.push_back(record);
        return result.outputs.back();
    };
    auto filtered = [&](const std::vector<double>& lambda, int width, int height, int lmax) {
        return filter_image(input_sh, lambda, o.window, lmax, width, height);
    };
    auto product = [](std::vector<double> a, const std::vector<double>& b) {
        for (size_t l = 0; l < a.size(); ++l) a[l] *= l < b.size() ? b[l] : 0.0;
        return a;
    };
    auto band_for = [&](const std::vector<double>& lambda) { return choose_band(lambda, power, o.tolerance, o.window, analysis_lmax); };

    // 4. Full-resolution outputs.
    t = Clock::now();
    progress("airlight", 0.0);
    const bool need_airlight = wants("airlight") || wants("fogged");
    if (wants("attenuated")) {
        Image att = input_at_size;
        for (float& v : att.rgb) v *= static_cast<float>(attenuation);
        emit("attenuated.exr", att, full_lmax, 0.0);
    }
    const bool need_prefilter = wants("irradiance") || wants("specular");
    Image fogged_map;  // what the prefiltered outputs of the split method see
    if (split && (need_airlight || need_prefilter)) {
        const auto t_air = Clock::now();
        AirlightResult air = airlight_split(input, psf, full_lmax, {[&](double f) { progress("airlight", f); }}, o.tolerance);
        const double air_seconds = seconds_since(t_air);
        Image fogged = std::move(air.image);
        auto emit_air = [&](const std::string& file, const Image& image) {
            OutputRecord& rec = emit(file, image, air.lmax, air.far_error);
            rec.method = "split";
            rec.error_estimate = std::max(air.far_error, o.tolerance < kAirlightStencilFloor ? kAirlightStencilFloor : 0.0);
            rec.bound_met = air.far_error <= o.tolerance && o.tolerance >= kAirlightStencilFloor;
            rec.seconds = air_seconds;
        };
        if (o.tolerance < kAirlightStencilFloor)
            result.warnings.push_back("airlight.exr: --tolerance " + Json(o.tolerance).dump() + " is below what the airlight's pixel integrals reach (" +
                                      Json(kAirlightStencilFloor).dump() + " of the bound's scale); it and fogged.exr are within that, not within the tolerance");
        else if (air.far_error > o.tolerance)
            result.warnings.push_back("airlight.exr: the far field reaches " + Json(air.far_error).dump() + " of the kernel, not --tolerance " +
                                      Json(o.tolerance).dump() + ", with the widest near field (fogged.exr too)");
        if (wants("airlight")) emit_air("airlight.exr", at_input_size(fogged));
        for (size_t i = 0; i < fogged.rgb.size(); ++i) fogged.rgb[i] += static_cast<float>(attenuation) * input.rgb[i];
        if (wants("fogged")) emit_air("fogged.exr", at_input_size(fogged));
        // The prefilters' truth takes fogged.exr as its map (docs/design.md section 7).
        fogged_map = replicate > 1 ? working_grid(at_input_size(fogged)) : std::move(fogged);
        if (!wants("basis") && !wants("runtime")) input = Image{};  // no later output reads the input itself
    } else if (need_airlight) {
        // The airlight keeps every band the input resolves by default:
        // its 1/gamma core makes the spectrum fall only as 1/l.
        const int l = analysis_lmax;
        Image air = filter_image(input_sh, psf_lambda, o.window, l, input.width, input.height, [&](int c) { progress("airlight", (c + 1) / 3.0); });
        const double err = truncation_error(psf_lambda, power, l, o.window);
        if (wants("airlight")) emit("airlight.exr", air, l, err);
        if (wants("fogged")) {
            for (size_t i = 0; i < air.rgb.size(); ++i) air.rgb[i] += static_cast<float>(attenuation) * input.rgb[i];
            emit("fogged.exr", air, l, err);
        }
    }
    seconds["airlight"] = seconds_since(t) - write_seconds;

    // 5. Prefiltered lighting: irradiance and Phong lobes of the fogged map.
    t = Clock::now();
    const double write_before_prefilter = write_seconds;
    // A lobe that is a multiple of the clamped cosine (Phong s = 1 is the
    // cosine over pi) is that multiple of the first such output: computed once.
    std::optional<PrefilterResult> cosine_result;
    MapAnalysis fogged_analysis;
    double cosine_scale = 0.0;
    bool prefilter_floor_warned = false;
    auto emit_prefiltered = [&](const std::string& file, const ZonalKernel& lobe) {
        const auto t_lobe = Clock::now();
        const double cosine_multiple = lobe.features().clamped_cosine;
        PrefilterResult r;
        if (cosine_multiple > 0.0 && cosine_result) {
            r = *cosine_result;
            const float scale = static_cast<float>(cosine_multiple / cosine_scale);
            for (float& v : r.image.rgb) v *= scale;
        } else {
            // One analysis of the fogged map serves every lobe that sends it through SH whole.
            if (fogged_analysis.lmax < 0) {
                int band = -1;
                for (const auto& [stem, spec] : lobes(o)) band = std::max(band, whole_map_band(make_kernel(spec), o.tolerance, full_lmax));
                if (band >= 0) fogged_analysis = analyse_map(fogged_map, band);
            }
            r = prefilter_split(fogged_map, lobe, o.tolerance, full_lmax, o.min_prefilter_height, {}, &fogged_analysis);
            if (cosine_multiple > 0.0) cosine_result = r, cosine_scale = cosine_multiple;
        }
        const double lobe_seconds = seconds_since(t_lobe);
        const int w = r.image.width, h = r.image.height;
        OutputRecord& rec = emit(file, r.image, r.lmax, std::max(r.error_estimate, 0.0));
        rec.seconds = lobe_seconds;
        rec.method = r.method;
        // Below the prefilters' floor the ladder cannot see the error that is left.
        const bool below_floor = o.tolerance < kPrefilterFloor;
        rec.error_estimate = below_floor ? std::max(r.error_estimate, kPrefilterFloor) : r.error_estimate;
        rec.bound_met = r.met && !below_floor;
        rec.bright_pixels = r.bright_pixels;
        if (below_floor && !prefilter_floor_warned) {
            prefilter_floor_warned = true;
            result.warnings.push_back(file + ": --tolerance " + Json(o.tolerance).dump() + " is below what the prefilters' pixel integrals reach (" +
                                      Json(kPrefilterFloor).dump() + " of the bound's scale, measured); it and the other prefiltered maps are within that");
        } else if (!r.met)
            result.warnings.push_back(file + ": the input's " + std::to_string(full_lmax) + " bands do not reach --tolerance " + Json(o.tolerance).dump() +
                                      " at every pixel; estimated error " + (r.error_estimate >= 0 ? Json(r.error_estimate).dump() : std::string("not measured")) + " (" + std::to_string(w) + "x" +
                                      std::to_string(h) + ")");
    };
    const auto cosine = zonal_clamped_cosine(analysis_lmax);
    const auto irradiance_lambda = product(fogged_lambda, cosine);
    // Every prefiltered output of the plan: its lobe through the split method,
    // or the fogged lambda times the lobe's through SH alone.
    const std::vector<std::pair<std::string, std::string>> prefiltered = lobes(o);
    for (size_t i = 0; i < prefiltered.size(); ++i) {
        const auto& [stem, spec] = prefiltered[i];
        progress(stem == "irradiance" ? "irradiance" : "specular", static_cast<double>(i) / prefiltered.size());
        const ZonalKernel lobe = make_kernel(spec);
        if (split) {
            emit_prefiltered(stem + ".exr", lobe);
            continue;
        }
        const auto lambda = product(fogged_lambda, lobe.multipliers(analysis_lmax));
        const int l = band_for(lambda);
        const int h = grid_height(l, input.height);
        emit(stem + ".exr", filtered(lambda, 2 * h, h, l), l, truncation_error(lambda, power, l, o.window));
    }
    fogged_map = Image{};
    fogged_analysis = MapAnalysis{};
    // Basis for run-time Tsv: the same filters on L and on L conv NPSF (eq. 22):
    // fogged(T) = e^-T X[L] + T e^-T X[L conv NPSF].
    if (wants("basis")) {
        const int full = analysis_lmax;
        emit("basis/L.exr", input_at_size, full, 0.0);
        emit("basis/npsf.exr", filtered(npsf_lambda, input_width, input_height, full), full, truncation_error(npsf_lambda, power, full, o.window));
        auto both = [&](const std::string& stem, const std::vector<double>& lobe) {
            const int l = band_for(product(fogged_lambda, lobe));
            const int h = grid_height(l, input_height);
            emit("basis/" + stem + "_L.exr", filtered(lobe, 2 * h, h, l), l, truncation_error(lobe, power, l, o.window));
            const auto with_npsf = product(npsf_lambda, lobe);
            emit("basis/" + stem + "_npsf.exr", filtered(with_npsf, 2 * h, h, l), l, truncation_error(with_npsf, power, l, o.window));
        };
        for (const auto& [stem, spec] : all_lobes(o)) both(stem, make_kernel(spec).multipliers(analysis_lmax));
    }
    seconds["prefilter"] = seconds_since(t) - (write_seconds - write_before_prefilter);

    // 5b. The run-time basis (docs/design.md section 11): R kernels and their
    // coefficient table, then each filter of L and of each basis map
    // B_k = L conv M_k, every map made and written one at a time.
    if (wants("runtime")) {
        t = Clock::now();
        const double write_before_runtime = write_seconds;
        progress("runtime", 0.0);
        RuntimeBasisOptions ro;
        ro.tsv_min = o.tsv_range_min;
        ro.tsv_max = o.tsv_range_max;
        ro.tvp_max = o.tvp_range_max;
        ro.tolerance = o.tolerance;
        ro.min_angle = 0.5 * std::numbers::pi / input_height;  // half a pixel of the background
        const RuntimeBasis basis = build_runtime_basis(ro);
        if (!basis.met)
            result.warnings.push_back("runtime: rank " + std::to_string(basis.rank) + " reaches " + Json(basis.max_error).dump() +
                                      " of the bound, not --tolerance " + Json(o.tolerance).dump());
        Json files = Json::object();
        auto name = [](const std::string& stem, int k) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "_b%02d.exr", k);
            return "runtime/" + stem + buf;
        };
        auto emit_runtime = [&](const std::string& file, const Image& image, int lmax, double error) {
            OutputRecord& rec = emit(file, image, lmax, error);
            rec.method = "runtime";
            rec.error_estimate = error;
        };
        emit_runtime("runtime/background_L.exr", input_at_size, full_lmax, 0.0);
        // The prefiltered maps of L set each lobe's size; the basis maps' follow it.
        const std::vector<std::pair<std::string, std::string>> runtime_lobes = all_lobes(o);
        std::vector<ZonalKernel> lobe_kernels;
        for (const auto& lobe : runtime_lobes) lobe_kernels.push_back(make_kernel(lobe.second));
        std::vector<std::vector<int>> made_height(runtime_lobes.size());  // per lobe: L's, then each B_k's
        double worst_map_error = 0.0;  // the basis maps' own error estimates
        bool maps_met = true;
        // Lobe i of L (k < 0) or of B_k (the map at the input's size, as written), on at least `height` rows: made, written, its height noted.
        auto make_lobe_map = [&](size_t i, int k, const Image& source, int height) {
            const std::string& stem = runtime_lobes[i].first;
            const PrefilterResult r = prefilter_split(working_grid(source), lobe_kernels[i], o.tolerance, full_lmax, height);
            if (k >= 0) worst_map_error = std::max(worst_map_error, r.error_estimate), maps_met &= r.met;
            made_height[i].push_back(r.image.height);
            emit_runtime(k < 0 ? "runtime/" + stem + "_L.exr" : name(stem, k), r.image, r.lmax, r.error_estimate);
        };
        for (size_t i = 0; i < runtime_lobes.size(); ++i) {
            const std::string& stem = runtime_lobes[i].first;
            make_lobe_map(i, -1, input_at_size, o.min_prefilter_height);
            files[stem] = {{"L", "runtime/" + stem + "_L.exr"}, {"basis", Json::array()}};
        }
        files["background"] = {{"L", "runtime/background_L.exr"}, {"basis", Json::array()}};
        for (int k = 0; k < basis.rank; ++k) {
            progress("runtime", (k + 0.5) / basis.rank);
            const ZonalKernel kernel = runtime_basis_kernel(basis.tsv_k[k], basis.tvp_k[k]);
            AirlightResult air = airlight_split(input, kernel, full_lmax, {}, o.tolerance);
            worst_map_error = std::max(worst_map_error, air.far_error);
            maps_met &= air.far_error <= o.tolerance;
            const Image background = replicate > 1 ? block_centres(air.image, replicate) : std::move(air.image);
            emit_runtime(name("background", k), background, air.lmax, air.far_error);
            files["background"]["basis"].push_back(name("background", k));
            for (size_t i = 0; i < runtime_lobes.size(); ++i) {
                make_lobe_map(i, k, background, made_height[i].front());
                files[runtime_lobes[i].first]["basis"].push_back(name(runtime_lobes[i].first, k));
            }
        }
        // The maps of one filter share a size (an engine's texture array, one
        // uv): where a basis map's band needed a larger grid than L's, the
        // filter is made again at the largest, from the staged B_k.
        for (size_t i = 0; i < runtime_lobes.size(); ++i) {
            int height = *std::max_element(made_height[i].begin(), made_height[i].end());
            while (std::any_of(made_height[i].begin(), made_height[i].end(), [&](int h) { return h != height; })) {
                made_height[i].clear();
                make_lobe_map(i, -1, input_at_size, height);
                for (int k = 0; k < basis.rank; ++k) {
                    ReadInfo staged_info;
                    make_lobe_map(i, k, read_image(staging.path(name("background", k)), ColorOptions{}, staged_info), height);
                }
                height = *std::max_element(made_height[i].begin(), made_height[i].end());
            }
        }
        if (!maps_met)
            result.warnings.push_back("runtime: its basis maps reach an estimated " + Json(worst_map_error).dump() + " of the bound's scale, not --tolerance " +
                                      Json(o.tolerance).dump() + " (runtime.json: map_error)");
        // The coefficient table: one channel per k, rows Tsv, columns depth.
        const int cols = basis.depth_columns + 1;
        std::vector<float> coefficients(basis.table.begin(), basis.table.end());
        Metadata tm = meta;
        tm.strings.push_back({"fogmap:output", "runtime"});
        write_exr_channels(staging.path("runtime/coefficients.exr"), cols, basis.rows, basis.rank, coefficients, "c", tm);
        Json kernels = Json::array();
        for (int k = 0; k < basis.rank; ++k)
            kernels.push_back({{"tsv", basis.tsv_k[k]}, {"tvp", std::isinf(basis.tvp_k[k]) ? Json("inf") : Json(basis.tvp_k[k])}});
        Json table = Json::array();
        for (int i = 0; i < basis.rows; ++i) {
            Json row = Json::array();
            for (int j = 0; j < cols; ++j)
                row.push_back(std::vector<double>(basis.table.begin() + (static_cast<long>(i) * cols + j) * basis.rank,
                                                  basis.table.begin() + (static_cast<long>(i) * cols + j + 1) * basis.rank));
            table.push_back(row);
        }
        Json runtime_json;
        runtime_json["formula"] = {
            {"fogged", "X_fogged(Tsv) = e^-Tsv X[L] + Tsv e^-Tsv sum_k c_k(Tsv, inf) X[B_k]"},
            {"airlight", "La_env(Tsv, Tvp) = min(Tvp, Tsv) e^-Tsv sum_k c_k(Tsv, Tvp) X[B_k]; an object at depth Tvp is e^-Tvp L_surface + La_env"},
            {"rows", "row = (r(Tsv) - r(tsv_min)) / (r(tsv_max) - r(tsv_min)) (rows - 1), r(T) = ln T + T, Tsv clamped to the range; Catmull-Rom across rows (a row past either end is extrapolated linearly: 2 c_0 - c_1)"},
            {"columns", "d = min(Tvp / Tsv, 1 - eps); column = (depth_scale d - ln(1 - d)) / depth_max (depth_columns - 1), linear across columns; Tvp = inf is column depth_columns"}};
        runtime_json["tsv_range"] = {o.tsv_range_min, o.tsv_range_max};
        runtime_json["tvp_max"] = std::isinf(o.tvp_range_max) ? Json("inf") : Json(o.tvp_range_max);
        runtime_json["tolerance"] = o.tolerance;
        runtime_json["min_angle"] = ro.min_angle;
        runtime_json["rank"] = basis.rank;
        runtime_json["max_error"] = basis.max_error;
        // Met only if the kernels' fit and every basis map are within the bound.
        runtime_json["met"] = basis.met && maps_met;
        runtime_json["kernels_met"] = basis.met;
        runtime_json["error_by_rank"] = basis.error_by_rank;
        runtime_json["rank1_npsf_error"] = basis.rank1_npsf_error;
        runtime_json["map_error"] = worst_map_error;
        runtime_json["rows"] = basis.rows;
        runtime_json["depth_columns"] = basis.depth_columns;
        runtime_json["eps"] = basis.eps;
        runtime_json["depth_scale"] = basis.depth_scale;
        runtime_json["depth_max"] = basis.depth_max;
        runtime_json["kernels"] = kernels;
        runtime_json["maps"] = files;
        runtime_json["coefficients_exr"] = "runtime/coefficients.exr";
        runtime_json["coefficients"] = table;
        write_text_file(staging.path("runtime.json"), runtime_json.dump(1) + "\n");
        seconds["runtime"] = seconds_since(t) - (write_seconds - write_before_runtime);
    }

    // 6. sh.json and report.json, then every file into place.
    t = Clock::now();
    if (wants("sh")) {
        const int bands = sh_json_lmax + 1;
        ShCoefficients fogged_sh[3], irradiance_sh[3];
        for (int c = 0; c < 3; ++c) {
            fogged_sh[c] = sh_multiply(input_sh[c], fogged_lambda, sh_json_lmax);
            irradiance_sh[c] = sh_multiply(input_sh[c], irradiance_lambda, sh_json_lmax);
        }
        Json sh;
        sh["convention"] =
            "real orthonormal SH without Condon-Shortley phase (Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z, Y11 = 0.488603 x), "
            "ordered l = 0.., m = -l..l, RGB per coefficient";
        sh["frame"] = "SH x = +Z, y = +X, z = +Y (up) of the OpenEXR lat-long convention";
        sh["bands"] = bands;
        sh["tsv"] = o.tsv;
        sh["psf"] = to_string(o.psf);
        sh["fogged"] = real_sh_json(fogged_sh, bands);
        sh["irradiance"] = real_sh_json(irradiance_sh, bands);
        sh["irradiance_units"] = "E (divide by pi for the radiance of a white Lambertian surface)";
        write_text_file(staging.path("sh.json"), sh.dump(2) + "\n");
    }
    seconds["write"] = write_seconds + seconds_since(t);
    result.seconds_total = seconds_since(t_start);
    seconds["total"] = result.seconds_total;

    Json report;
    report["fogmap_version"] = FOGMAP_VERSION;
    report["input"] = o.input;
    report["input_size"] = {input_width, input_height};
    if (replicate > 1) report["working_size"] = {input_width * replicate, input_height * replicate};  // each pixel a replicate x replicate block
    report["colorspace"] = info.colorspace;
    report["colorspace_source"] = info.colorspace_source;
    report["tsv"] = o.tsv;
    report["psf"] = to_string(o.psf);
    report["method"] = to_string(o.method);
    report["window"] = to_string(o.window);
    report["tolerance"] = o.tolerance;
    report["analysis_lmax"] = full_lmax;
    report["nonfinite_values"] = repairs.nonfinite;
    report["negative_values"] = repairs.negative;
    report["negative_policy"] = o.keep_negative ? "kept" : "clamped to 0";
    report["half_clamped_values"] = clamped_half;
    if (o.psf != PsfModel::Exact) {
        // What the factorisation costs on this map: energy and relative L2
        // error of the factored airlight against the exact one.
        const auto exact = zonal_psf_exact(o.tsv, analysis_lmax);
        double diff = 0, norm = 0;
        for (int l = 0; l <= analysis_lmax; ++l) {
            diff += std::pow(psf_lambda[l] - exact[l], 2) * power[l];
            norm += exact[l] * exact[l] * power[l];
        }
        report["factorisation_energy_ratio"] = exact[0] > 0 ? psf_lambda[0] / exact[0] : 1.0;
        report["factorisation_l2_error"] = norm > 0 ? std::sqrt(diff / norm) : 0.0;
    }
    report["seconds"] = seconds;
    Json outputs = Json::array();
    for (const OutputRecord& r : result.outputs) {
        Json e;
        e["file"] = r.file;
        e["size"] = {r.width, r.height};
        e["lmax"] = r.lmax;
        e["truncation_error"] = r.truncation_error;
        e["min_value"] = r.min_value;
        if (!r.method.empty()) {
            e["method"] = r.method;
            // The estimate is the run's own reading of its error, not a bound
            // (docs/design.md section 7); the bound is error_bound, where met.
            e["error_estimate"] = r.error_estimate >= 0 ? Json(r.error_estimate) : Json(nullptr);
            e["error_bound"] = r.bound_met ? Json(o.tolerance) : Json(nullptr);
            e["bright_pixels"] = r.bright_pixels;
            e["seconds"] = r.seconds;
        }
        outputs.push_back(e);
    }
    report["outputs"] = outputs;
    std::vector<std::string> warnings = info.warnings;
    if (std::exp(-o.tsv) == 0.0)  // Tsv > 745: La <= beta I0 e^-Tsv / (4 Dsv sin gamma) (airlight.h) underflows too
        warnings.push_back("Tsv " + Json(o.tsv).dump() + ": the environment is extinguished: e^-Tsv and the airlight are below the smallest double, so every output is 0");
    else if (input_peak > 0) {
        // Tsv 100-745: e^-Tsv is a double but the maps are float; outputs whose
        // every value is below FLT_MIN have lost all precision, or are 0.
        std::string underflowed;
        for (const OutputRecord& r : result.outputs)
            if (r.max_value < std::numeric_limits<float>::min() && r.file.rfind("runtime/", 0) != 0) underflowed += (underflowed.empty() ? "" : ", ") + r.file;
        if (!underflowed.empty())
            warnings.push_back("Tsv " + Json(o.tsv).dump() + ": " + underflowed + " underflow float: every value is below 1.2e-38 (e^-Tsv = " +
                               Json(std::exp(-o.tsv)).dump() + "), so they hold 0 or denormals where the physics says positive");
    }
    warnings.insert(warnings.end(), result.warnings.begin(), result.warnings.end());
    report["warnings"] = warnings;
    // The whole set this run wrote (report.json aside), so a consumer can tell it is complete.
    report["files"] = staging.manifest();
    result.report_json = report.dump(2) + "\n";
    if (wants("report")) write_text_file(staging.path("report.json"), result.report_json);
    staging.commit();
    progress("done", 1.0);
    return result;
}

}  // namespace fogmap
