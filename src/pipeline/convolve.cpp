#include "pipeline/convolve.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include "core/cpu_time.h"
#include "core/error.h"
#include "core/multiple_scattering.h"
#include "core/runtime_basis.h"
#include "engine/cube_exr.h"
#include "engine/dfg.h"
#include "engine/ktx1.h"
#include "fogmap_version.h"
#include "pipeline/runtime_output.h"
#include "pixel/split.h"
#include "pipeline/staging.h"
#include "sh/latlong_sh.h"
#include "sh/sh_transform.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace fogmap {
namespace {

using Clock = std::chrono::steady_clock;

// The smallest and largest value of an image, in one pass ({0, 0} if empty).
std::pair<double, double> value_range(const Image& image) {
    if (image.rgb.empty()) return {0.0, 0.0};
    const auto [lo, hi] = std::minmax_element(image.rgb.begin(), image.rgb.end());
    return {*lo, *hi};
}

std::vector<double> product(std::vector<double> a, const std::vector<double>& b) {
    for (size_t l = 0; l < a.size(); ++l) a[l] *= l < b.size() ? b[l] : 0.0;
    return a;
}

// The shortest decimal that reads back as `v` (for stable file names).
std::string shortest(double v) {
    char buf[64];
    if (v == std::floor(v) && std::abs(v) < 1e15) {
        std::snprintf(buf, sizeof buf, "%.0f", v);  // 200, not 2e+02
        return buf;
    }
    for (int digits = 1; digits <= 17; ++digits) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

struct PixelRepairs {
    size_t nonfinite = 0, negative = 0;
};

PixelRepairs repair_pixels(Image& image, const ConvolveOptions& o, const std::string& label) {
    PixelRepairs r;
    size_t first = SIZE_MAX;
    for (size_t i = 0; i < image.rgb.size(); ++i)
        if (!std::isfinite(image.rgb[i])) {
            if (first == SIZE_MAX) first = i;
            ++r.nonfinite;
        }
    if (r.nonfinite && o.nonfinite == NonFinitePolicy::Error) {
        const size_t p = first / 3;
        throw Error(Error::Kind::BadInput, label + ": " + std::to_string(r.nonfinite) + " non-finite (NaN or Inf) values, the first at pixel x=" +
                                               std::to_string(p % image.width) + " y=" + std::to_string(p / image.width) +
                                               "; repair them with the non-finite policy black or neighbors (fogmap convolve --fix-nonfinite)");
    }
    if (r.nonfinite) {
        const PixelBuffer original = image.rgb;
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

// A lobe of the run: its kernel (built once), spec and the stem of its files.
struct Lobe {
    ZonalKernel kernel;
    std::string spec, stem;
    bool cosine = false;  // the clamped cosine: its map is the irradiance
    OutputKind kind() const { return cosine ? OutputKind::Irradiance : OutputKind::Specular; }
};

// Every lobe of `lobes`, parsed; two that would share a file are refused.
std::vector<Lobe> run_lobes(const ConvolveOptions& o) {
    std::vector<Lobe> out;
    for (const std::string& spec : o.lobes) {
        ZonalKernel kernel = [&] {
            try {
                return make_kernel(spec);
            } catch (const Error& e) {
                throw_invalid(std::string("lobes: ") + e.what());
            }
        }();
        Lobe lobe{kernel, kernel.spec(), lobe_stem(kernel), kernel.name() == "cosine"};
        for (const Lobe& other : out)
            if (other.stem == lobe.stem) throw_invalid("lobes: " + lobe.stem + " is asked for twice (" + other.spec + ", " + lobe.spec + ")");
        out.push_back(std::move(lobe));
    }
    return out;
}

void check_options(const ConvolveOptions& o) {
    if (!(o.tsv >= 0.0) || !std::isfinite(o.tsv)) throw_invalid("tsv must be finite and >= 0, got " + shortest(o.tsv));
    if (!(o.tolerance > 0.0 && o.tolerance < 1.0)) throw_invalid("tolerance must lie in (0, 1), got " + shortest(o.tolerance));
    if (!(o.energy_tolerance > 0.0 && o.energy_tolerance < 1.0)) throw_invalid("energy_tolerance must lie in (0, 1), got " + shortest(o.energy_tolerance));
    if (o.outputs.empty()) throw_invalid("outputs: name at least one output");
    if (!(o.hg_g > -1.0 && o.hg_g < 1.0)) throw_invalid("phase: g must lie in (-1, 1), got " + shortest(o.hg_g));
    if (!(o.albedo >= 0.0 && o.albedo <= 1.0)) throw_invalid("albedo must lie in [0, 1], got " + shortest(o.albedo));
    if (o.hg_g != 0.0 || o.albedo != 1.0) {
        // The factorisation (eq. 22) and its basis are the paper's isotropic medium.
        if (o.psf != PsfModel::Exact) throw_invalid("psf: the factorisation npsf is the paper's isotropic medium; phase hg and albedo take the exact PSF");
        if (o.outputs.count(OutputKind::Basis))
            throw_invalid("outputs: basis is the paper's factorisation (eq. 22), isotropic; for phase hg take runtime, whose basis has the phase");
    }
    if (o.scattering != Scattering::Single) {
        if (o.psf != PsfModel::Exact) throw_invalid("scattering: all orders add to the exact PSF; the factorisation npsf is single scattering");
        if (const double n = higher_order_walk_length(o.tsv, o.hg_g, o.albedo); n > kMaxHigherOrderWalk)
            throw_invalid("scattering: all orders at Tsv " + shortest(o.tsv) + " (g " + shortest(o.hg_g) + ", albedo " + shortest(o.albedo) +
                          ") take walks of about " + std::to_string(std::lround(n)) + " collisions, beyond the " +
                          std::to_string(std::lround(kMaxHigherOrderWalk)) +
                          " fogmap walks (the cost grows as Tsv^2); take a smaller Tsv, an albedo below 1, or scattering single");
        for (OutputKind k : {OutputKind::Basis, OutputKind::Runtime, OutputKind::IblRuntime})
            if (o.outputs.count(k))
                throw_invalid(std::string("outputs: ") + to_string(k) + " holds single scattering only (its kernels follow Tsv and depth); use scattering single");
    }
    // The run-time bases' tables hold Tsv e^-Tsv c_k with scattering = extinction.
    if (o.albedo != 1.0)
        for (OutputKind k : {OutputKind::Runtime, OutputKind::IblRuntime})
            if (o.outputs.count(k)) throw_invalid(std::string("outputs: ") + to_string(k) + " is built for albedo 1; scale its airlight terms by the albedo instead");
    const bool engine = o.outputs.count(OutputKind::Ibl) || o.outputs.count(OutputKind::IblKtx1) || o.outputs.count(OutputKind::IblIrradiance) ||
                        o.outputs.count(OutputKind::IblExr) || o.outputs.count(OutputKind::IblRuntime);
    if (engine && o.method != Method::Split) throw_invalid("outputs: the ibl cubes are made by the split method only (method sh cannot hold the bound at a cube's texels)");
    auto power_of_two = [](int n) { return n > 0 && (n & (n - 1)) == 0; };
    if (o.cube_size != 0 && (!power_of_two(o.cube_size) || o.cube_size > 4096))
        throw_invalid("cube_size must be a power of two up to 4096 (0: from the input), got " + std::to_string(o.cube_size));
    if (!power_of_two(o.cube_min_size)) throw_invalid("cube_min_size must be a power of two, got " + std::to_string(o.cube_min_size));
    if (!power_of_two(o.irradiance_cube_size) || o.irradiance_cube_size > 1024)
        throw_invalid("irradiance_cube_size must be a power of two up to 1024, got " + std::to_string(o.irradiance_cube_size));
    if (o.dfg_size < 8 || o.dfg_size > 1024) throw_invalid("dfg_size must lie in [8, 1024], got " + std::to_string(o.dfg_size));
}

// The files of the set already in `folder`: those its report.json lists,
// and, for folders written before report.json listed them, fogmap's own
// names at the top and whatever basis/, runtime/ and ibl_runtime/ hold (nothing else).
// The run's input is never among them, wherever it lies.
std::set<std::string> earlier_set(const fs::path& folder, const std::string& input) {
    std::set<std::string> files;
    std::error_code ec;
    if (std::ifstream in(folder / "report.json"); in) {
        try {
            const auto report = nlohmann::json::parse(in);
            for (const auto& f : report.at("files")) files.insert(f.at("file").get<std::string>());
            files.insert("report.json");
        } catch (const nlohmann::json::exception&) {
            // Not one of ours, or damaged: only the names below.
        }
    }
    static const std::set<std::string> fixed = {"attenuated.exr", "airlight.exr", "fogged.exr", "irradiance.exr", "runtime.json", "sh.json", "report.json",
                                                "ibl.ktx2", "ibl.ktx", "ibl_skybox.ktx", "ibl_irradiance.ktx2", "ibl.exr", "ibl_irradiance.exr",
                                                "dfg.exr", "dfg_multiscatter.exr", "dfg.ktx2", "dfg_multiscatter.ktx2", "ibl_runtime.json"};
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        std::error_code e;
        const bool specular = name.rfind("specular_s", 0) == 0 && name.size() > 14 && name.compare(name.size() - 4, 4, ".exr") == 0;
        if (it->is_regular_file(e) && (fixed.count(name) || specular)) files.insert(name);
        if ((name == "basis" || name == "runtime" || name == "ibl_runtime") && it->is_directory(e) && !it->is_symlink(e))
            for (fs::directory_iterator f(it->path(), e), fend; !e && f != fend; f.increment(e))
                if (std::error_code r; f->is_regular_file(r)) files.insert(name + "/" + f->path().filename().string());
    }
    if (!input.empty()) {
        const fs::path in = fs::weakly_canonical(input, ec);
        for (auto it = files.begin(); it != files.end();)
            it = fs::weakly_canonical(folder / *it, ec) == in ? files.erase(it) : std::next(it);
    }
    return files;
}

Json real_sh_json(const ShCoefficients (&sh)[3], int bands) {
    const std::vector<double> r = real_sh(sh[0], bands), g = real_sh(sh[1], bands), b = real_sh(sh[2], bands);
    Json out = Json::array();
    for (size_t i = 0; i < r.size(); ++i) out.push_back({r[i], g[i], b[i]});
    return out;
}

// One run: the state the producers share (the input, its analysis, the
// kernels, the fogged map while lobes need it) and one method per producer.
class ConvolveJob {
public:
    ConvolveJob(const ConvolveOptions& o, std::vector<Producer> plan) : o_(o), plan_(std::move(plan)), lobes_(run_lobes(o)) {}
    ConvolveResult run(Image input, const ReadInfo& info, double read_seconds, Clock::time_point t_start);

private:
    bool has(ProducerKind kind) const {
        return std::any_of(plan_.begin(), plan_.end(), [&](const Producer& p) { return p.kind == kind; });
    }
    void progress(const std::string& stage, double f) const { report(o_.progress, stage, f); }
    // The kernel of a lobe producer (its spec is one of lobes_').
    const ZonalKernel& kernel_of(const Producer& p) const {
        return std::find_if(lobes_.begin(), lobes_.end(), [&](const Lobe& l) { return l.spec == p.lobe; })->kernel;
    }
    // At the input's size: the image itself unless the run works on a replicated grid.
    const Image& at_input_size(const Image& image) {
        if (replicate_ == 1) return image;
        centres_ = block_centres(image, replicate_);
        return centres_;
    }
    const Image& working_grid(const Image& image) {
        if (replicate_ == 1) return image;
        grid_ = replicate_pixels(image, replicate_);
        return grid_;
    }
    const Image& input_at_size() const { return replicate_ > 1 ? input_pixels_ : input_; }
    int band_for(const std::vector<double>& lambda) const { return choose_band(lambda, power_, o_.energy_tolerance, o_.window, analysis_lmax_); }
    Image filtered(const std::vector<double>& lambda, int width, int height, int lmax) const {
        return filter_image(input_sh_, lambda, o_.window, lmax, width, height);
    }

    void analyse();
    void make_kernels(const ReadInfo& info);
    // Writes `image` as `file`, one of `planned` (or, for a planned folder, a file in it).
    // `compression`: a run-time map's own codec (produce_runtime), else the run's.
    OutputRecord& emit(const PlannedOutput& planned, const std::string& file, const Image& image, int lmax, double error, const std::string& compression = "");
    OutputRecord& emit(const PlannedOutput& planned, const Image& image, int lmax, double error) { return emit(planned, planned.file, image, lmax, error); }

    void produce_attenuated(const Producer& p);
    void produce_airlight(const Producer& p);
    void produce_lobe(const Producer& p, int index, int count);
    void produce_basis(const Producer& p);
    void produce_runtime(const Producer& p);
    double runtime_min_angle() const;
    void produce_ibl_runtime(const Producer& p);
    IblChainOptions chain_options() const;
    void produce_sh(const Producer& p);
    void produce_ibl(const Producer& p);
    // The irradiance E's real SH to l = 2 (sh.json's convention), 9 RGB triples.
    std::vector<std::array<double, 3>> irradiance_triples() const;
    void produce_dfg(const Producer& p);
    void produce_report(const Producer& p, const ReadInfo& info);
    // Records a file a producer wrote itself (not through emit).
    OutputRecord& record_written(OutputRecord record);

    const ConvolveOptions& o_;
    std::vector<Producer> plan_;
    std::vector<Lobe> lobes_;
    bool split_ = true;
    int replicate_ = 1;
    Image input_, input_pixels_, centres_, grid_;
    int input_width_ = 0, input_height_ = 0;
    double input_peak_ = 0.0;
    PixelRepairs repairs_;

    // The SH analysis of the input and the bands of the run.
    int full_lmax_ = 0, analysis_lmax_ = 0, sh_json_lmax_ = 0;
    ShCoefficients input_sh_[3];
    std::vector<double> power_;

    // Kernels (eq. 20-22, 26-27).
    double attenuation_ = 1.0;
    std::optional<ZonalKernel> psf_;
    std::vector<double> npsf_lambda_, psf_lambda_, fogged_lambda_, irradiance_lambda_;
    // The higher scattering orders (asked for: scattering all or auto), and
    // whether the run's airlight holds them.
    std::optional<HigherOrderMultipliers> higher_;
    bool all_orders_ = false;
    double all_to_single_ = 1.0;   // largest ratio of the all-orders airlight to the single one
    double orders_change_ = 0.0;   // largest change the orders make to fogged.exr, relative to the bound's scale
    int orders_lmax_ = 0;
    Image estimate_map_;           // the input averaged to about 128 rows: what the estimates read
    // All orders: the higher orders' multipliers join the PSF's.
    void add_higher_orders();
    // The fogged map's and the irradiance's multipliers from the PSF's (eq. 26).
    void derive_fogged_multipliers();
    std::pair<Image, Image> scattering_estimates();
    ZonalKernel all_orders_kernel() const;
    std::pair<double, double> orders_change(const Image& single, const Image& orders) const;

    // What the lobes of the split method filter: the fogged map on the working grid.
    Image fogged_map_;
    MapAnalysis fogged_analysis_;
    std::optional<PrefilterResult> cosine_result_;  // a lobe that is a multiple of the clamped cosine reuses it
    double cosine_scale_ = 0.0;
    bool prefilter_floor_warned_ = false;

    std::optional<Staging> staging_;
    Metadata meta_;
    ConvolveResult result_;
    size_t clamped_half_ = 0;
    size_t clamped_small_float_ = 0;  // ibl.ktx's R11G11B10F: values beyond 65024 or below 0
    double write_seconds_ = 0.0;
    Json seconds_ = Json::object();
};

void ConvolveJob::analyse() {
    const auto t = Clock::now();
    progress("analysis", 0.0);
    // The split's band is the working grid's; the SH analysis (sh.json, the
    // basis, the SH method) reads the input as it is, at the bands it resolves.
    full_lmax_ = o_.lmax >= 0 ? std::min(o_.lmax, max_exact_band(input_.height)) : max_exact_band(input_.height);
    const int sh_lmax = o_.lmax >= 0 ? std::min(o_.lmax, max_exact_band(input_height_)) : max_exact_band(input_height_);
    sh_json_lmax_ = std::min(sh_lmax, std::max(o_.sh_bands - 1, 0));
    const bool need_full = !split_ || has(ProducerKind::Basis) || o_.psf != PsfModel::Exact;
    // The KTX1's "sh" key holds l <= 2 whatever sh.json's bands.
    const int engine_sh_lmax = o_.outputs.count(OutputKind::IblKtx1) ? std::min(2, sh_lmax) : -1;
    analysis_lmax_ = need_full ? sh_lmax : std::max(sh_json_lmax_, engine_sh_lmax);
    if (need_full || has(ProducerKind::Sh) || o_.outputs.count(OutputKind::IblKtx1)) {
        for (int c = 0; c < 3; ++c) {
            input_sh_[c] = analyse_channel(input_at_size(), c, analysis_lmax_);
            progress("analysis", (c + 1) / 3.0);
        }
        power_ = power_spectrum(input_sh_);
    }
    seconds_["analysis"] = seconds_since(t);
}

void ConvolveJob::make_kernels(const ReadInfo& info) {
    const auto t = Clock::now();
    attenuation_ = std::exp(-o_.tsv);  // eq. 27
    // eq. 20 (with the HG phase and albedo, docs/design.md section 19) or eq. 22
    psf_ = o_.psf == PsfModel::Exact ? psf_hg_kernel(o_.tsv, o_.hg_g, o_.albedo) : psf_factored_kernel(o_.tsv);
    npsf_lambda_ = zonal_npsf(analysis_lmax_);  // the multipliers alone: no table of the kernel
    psf_lambda_ = psf_->multipliers(analysis_lmax_);
    if (o_.scattering != Scattering::Single) {
        HigherOrderOptions ho = higher_order_options(o_.tsv, o_.hg_g, o_.albedo, o_.tolerance);
        ho.progress = [this](double f) { progress("orders", f); };
        higher_ = higher_order_multipliers(ho, psf_->multipliers(0)[0]);
        seconds_["higher_orders"] = higher_->seconds;
        // The SH method: all orders where they change Lambda_0 by more than
        // the tolerance (the split decides in produce_airlight, per pixel).
        if (!split_ && (o_.scattering == Scattering::All || higher_->lambda[0] > o_.tolerance * higher_->scale)) add_higher_orders();
    }
    derive_fogged_multipliers();
    seconds_["kernels"] = seconds_since(t);

    meta_.strings = {{"fogmap:version", FOGMAP_VERSION}, {"fogmap:psf", to_string(o_.psf)}, {"fogmap:kernel", psf_->spec()}, {"fogmap:window", to_string(o_.window)},
                     {"fogmap:input", o_.input}, {"fogmap:colorspace", info.colorspace}, {"oiio:ColorSpace", "Linear Rec.709 (sRGB)"}};
    meta_.floats = {{"fogmap:tsv", static_cast<float>(o_.tsv)}};
    if (o_.hg_g != 0.0) meta_.floats.push_back({"fogmap:hg_g", static_cast<float>(o_.hg_g)});
    if (o_.albedo != 1.0) meta_.floats.push_back({"fogmap:albedo", static_cast<float>(o_.albedo)});
    if (all_orders_) meta_.strings.push_back({"fogmap:scattering", "all"});
    if (o_.beta >= 0) meta_.floats.push_back({"fogmap:beta", static_cast<float>(o_.beta)});
    if (o_.distance >= 0) meta_.floats.push_back({"fogmap:distance", static_cast<float>(o_.distance)});
}

OutputRecord& ConvolveJob::emit(const PlannedOutput& planned, const std::string& file, const Image& image, int lmax, double error, const std::string& compression) {
    if (file != planned.file && !(planned.file.back() == '/' && file.rfind(planned.file, 0) == 0))
        throw std::logic_error(file + " is made but was not planned");
    const auto t_write = Clock::now();
    OutputRecord record;
    record.file = file;
    record.width = image.width;
    record.height = image.height;
    record.lmax = lmax;
    record.truncation_error = error;
    record.lobe = planned.lobe;
    std::tie(record.min_value, record.max_value) = value_range(image);
    Metadata m = meta_;
    m.ints.push_back({"fogmap:lmax", lmax});
    m.strings.push_back({"fogmap:output", to_string(planned.kind)});
    if (!planned.lobe.empty()) m.strings.push_back({"fogmap:lobe", planned.lobe});
    if (planned.lobe == "cosine")
        m.strings.push_back({"fogmap:irradiance", "E (irradiance; divide by pi for the radiance of a white Lambertian surface)"});
    WriteOptions write = o_.write;
    if (planned.kind == OutputKind::Runtime) write.half = false;  // combined with signed coefficients: half would cancel
    if (!compression.empty()) write.compression = compression;
    clamped_half_ += write_exr(staging_->path(file), image, m, write);
    write_seconds_ += seconds_since(t_write);
    // A file made again (a run-time filter at a larger size) replaces its record.
    auto& outputs = result_.outputs;
    outputs.erase(std::remove_if(outputs.begin(), outputs.end(), [&](const OutputRecord& r) { return r.file == file; }), outputs.end());
    outputs.push_back(record);
    return outputs.back();
}

void ConvolveJob::produce_attenuated(const Producer& p) {
    Image att = input_at_size();
    for (float& v : att.rgb) v *= static_cast<float>(attenuation_);
    emit(p.outputs.at(0), att, full_lmax_, 0.0);
}

// airlight.exr and fogged.exr; for the split method also the fogged map
// the lobes filter (docs/design.md section 7: their truth takes fogged.exr as its map).
void ConvolveJob::produce_airlight(const Producer& p) {
    auto planned = [&](OutputKind kind) -> const PlannedOutput* {
        for (const PlannedOutput& out : p.outputs)
            if (out.kind == kind) return &out;
        return nullptr;
    };
    const PlannedOutput* airlight = planned(OutputKind::Airlight);
    const PlannedOutput* fogged_out = planned(OutputKind::Fogged);
    if (!split_) {
        // The airlight keeps every band the input resolves by default:
        // its 1/gamma core makes the spectrum fall only as 1/l.
        const int l = analysis_lmax_;
        Image air = filter_image(input_sh_, psf_lambda_, o_.window, l, input_.width, input_.height, [&](int c) { progress("airlight", (c + 1) / 3.0); });
        const double err = truncation_error(psf_lambda_, power_, l, o_.window);
        if (airlight) emit(*airlight, air, l, err);
        if (fogged_out) {
            for (size_t i = 0; i < air.rgb.size(); ++i) air.rgb[i] += static_cast<float>(attenuation_) * input_.rgb[i];
            emit(*fogged_out, air, l, err);
        }
        return;
    }
    const auto t_air = Clock::now();
    AirlightResult air;
    if (!higher_) {
        air = airlight_split(input_, *psf_, full_lmax_, o_.progress, o_.tolerance);
    } else {
        // All orders, or auto: all orders where the higher orders' estimate
        // changes some pixel of fogged.exr by more than the tolerance.
        const auto t_estimate = Clock::now();
        const auto [single, orders] = scattering_estimates();
        seconds_["orders_estimate"] = seconds_since(t_estimate);
        std::tie(orders_change_, all_to_single_) = orders_change(single, orders);
        const bool all_orders = o_.scattering == Scattering::All || orders_change_ > o_.tolerance;
        air = airlight_split(input_, all_orders ? all_orders_kernel() : *psf_, full_lmax_, o_.progress, o_.tolerance);
        if (all_orders) {
            add_higher_orders();
            derive_fogged_multipliers();
            meta_.strings.push_back({"fogmap:scattering", "all"});
        }
    }
    Image fogged = std::move(air.image);
    const double air_seconds = seconds_since(t_air);
    auto emit_air = [&](const PlannedOutput& out, const Image& image) {
        OutputRecord& rec = emit(out, image, air.lmax, air.far_error);
        rec.method = "split";
        rec.error_estimate = std::max(air.far_error, o_.tolerance < kAirlightStencilFloor ? kAirlightStencilFloor : 0.0);
        rec.bound_met = air.far_error <= o_.tolerance && o_.tolerance >= kAirlightStencilFloor;
        rec.seconds = air_seconds;
    };
    if (o_.tolerance < kAirlightStencilFloor)
        result_.warnings.push_back("airlight.exr: tolerance " + Json(o_.tolerance).dump() + " is below what the airlight's pixel integrals reach (" +
                                   Json(kAirlightStencilFloor).dump() + " of the bound's scale); it and fogged.exr are within that, not within the tolerance");
    else if (air.far_error > o_.tolerance)
        for (const char* file : {"airlight.exr", "fogged.exr"})  // fogged.exr holds the same airlight
            result_.warnings.push_back(std::string(file) + ": the far field reaches " + Json(air.far_error).dump() + " of the kernel, not tolerance " +
                                       Json(o_.tolerance).dump() + ", with the widest near field");
    if (airlight) emit_air(*airlight, at_input_size(fogged));
    for (size_t i = 0; i < fogged.rgb.size(); ++i) fogged.rgb[i] += static_cast<float>(attenuation_) * input_.rgb[i];
    if (fogged_out) emit_air(*fogged_out, at_input_size(fogged));
    // Two statements, not a conditional: working_grid returns a const
    // reference, which would make the conditional copy the fogged map.
    if (has(ProducerKind::Lobe) || has(ProducerKind::Ibl)) {
        if (replicate_ > 1)
            fogged_map_ = working_grid(at_input_size(fogged));
        else
            fogged_map_ = std::move(fogged);
    }
    if (!has(ProducerKind::Basis) && !has(ProducerKind::Runtime) && !has(ProducerKind::IblRuntime)) input_ = Image{};  // no later producer reads the input itself
}

// The single-scattering and higher-order airlights through SH at the band
// the input carries (64 at most, Hann window): the estimates auto decides
// by and report.json's change and ratio read. The outputs themselves take
// the kernel of all orders through the split (all_orders_kernel), right at every pixel.
std::pair<Image, Image> ConvolveJob::scattering_estimates() {
    // On the map averaged over f x f blocks down to about 128 rows (band 64
    // needs no more): the change is that of f x f blocks' means.
    const int f = std::max(1, input_.height / 128);
    estimate_map_ = f > 1 ? block_means(input_, f) : input_;
    orders_lmax_ = std::min(max_exact_band(estimate_map_.height), 64);
    ShCoefficients sh[3];
    for (int c = 0; c < 3; ++c) sh[c] = analyse_channel(estimate_map_, c, orders_lmax_);
    auto filtered = [&](const std::vector<double>& lambda) {
        Image out = filter_image(sh, lambda, Window::Hann, orders_lmax_, estimate_map_.width, estimate_map_.height);
        for (float& v : out.rgb) v = std::max(v, 0.0f);
        return out;
    };
    return {filtered(psf_->multipliers(orders_lmax_)), filtered(higher_->multipliers(orders_lmax_))};
}

void ConvolveJob::add_higher_orders() {
    all_orders_ = true;
    const std::vector<double> h = higher_->multipliers(analysis_lmax_);
    for (int l = 0; l <= analysis_lmax_; ++l) psf_lambda_[l] += h[l];
}

void ConvolveJob::derive_fogged_multipliers() {
    fogged_lambda_ = psf_lambda_;  // attenuated + airlight in SH (eq. 26)
    for (double& v : fogged_lambda_) v += attenuation_;
    irradiance_lambda_ = product(fogged_lambda_, zonal_clamped_cosine(analysis_lmax_));
}

// Single scattering plus the higher orders, one kernel: the PSF's core and
// forward lobe, the orders' smooth lobes (core/kernels/higher_orders.cpp).
ZonalKernel ConvolveJob::all_orders_kernel() const {
    const ZonalKernel higher = higher_orders_kernel(*higher_, o_.tsv, o_.hg_g, o_.albedo);
    KernelFeatures f = psf_->features();
    if (higher.features().width > 0.0) f.width = f.width > 0.0 ? std::min(f.width, higher.features().width) : higher.features().width;
    const ZonalKernel single = *psf_;
    // gamma K tabulated as the PSF's own is (core/kernel.h: relative error < 1e-9):
    // the split reads K at every near-field node, and the orders' lobes cost a root each.
    auto table = std::make_shared<LogGammaTable>([single, higher](double g) { return single.value(g) + higher.value(g); }, 2);
    return ZonalKernel(
        "psf+higher-orders", single.params(), [table](double g) { return (*table)(g); },
        [single, higher](int lmax) {
            std::vector<double> a = single.multipliers(lmax);
            const std::vector<double> b = higher.multipliers(lmax);
            for (int l = 0; l <= lmax; ++l) a[l] += b[l];
            return a;
        },
        f);
}

// The largest change the orders make to fogged.exr against the bound's scale
// |fogged| + 1e-3 mean(fogged), and the largest ratio all / single of the
// airlight where single is at least 1e-3 of its mean, per channel.
std::pair<double, double> ConvolveJob::orders_change(const Image& single, const Image& orders) const {
    double change = 0.0, ratio = 1.0;
    for (int c = 0; c < 3; ++c) {
        double mean_fogged = 0.0, mean_air = 0.0;
        for (size_t i = c; i < single.rgb.size(); i += 3) mean_fogged += single.rgb[i] + attenuation_ * estimate_map_.rgb[i], mean_air += single.rgb[i];
        mean_fogged /= single.rgb.size() / 3.0, mean_air /= single.rgb.size() / 3.0;
        for (size_t i = c; i < single.rgb.size(); i += 3) {
            const double air = single.rgb[i], add = orders.rgb[i];
            change = std::max(change, add / (std::abs(air + attenuation_ * estimate_map_.rgb[i]) + 1e-3 * mean_fogged));
            if (air >= 1e-3 * mean_air && air > 0.0) ratio = std::max(ratio, (air + add) / air);
        }
    }
    return {change, ratio};
}

void ConvolveJob::produce_lobe(const Producer& p, int index, int count) {
    const PlannedOutput& out = p.outputs.at(0);
    const ZonalKernel& lobe = kernel_of(p);
    progress(out.kind == OutputKind::Irradiance ? "irradiance" : "specular", static_cast<double>(index) / count);
    if (!split_) {
        // The fogged lambda times the lobe's, through SH alone.
        const auto lambda = product(fogged_lambda_, lobe.multipliers(analysis_lmax_));
        const int l = band_for(lambda);
        const int h = grid_height(l, input_.height);
        OutputRecord& rec = emit(out, filtered(lambda, 2 * h, h, l), l, truncation_error(lambda, power_, l, o_.window));
        rec.method = "sh";
        return;
    }
    const auto t_lobe = Clock::now();
    if (lobe.features().core > 0.0 || splits_near_far(lobe, o_.tolerance, full_lmax_)) {
        // A kernel with the airlight's 1/gamma core (psf, depth, npsf), or a
        // narrow peak over a heavy tail (GGX): the airlight's split, on the fogged map.
        const AirlightResult r = airlight_split(fogged_map_, lobe, full_lmax_, {}, o_.tolerance);
        OutputRecord& rec = emit(out, at_input_size(r.image), r.lmax, r.far_error);
        rec.method = "split";
        rec.seconds = seconds_since(t_lobe);
        rec.error_estimate = std::max(r.far_error, o_.tolerance < kAirlightStencilFloor ? kAirlightStencilFloor : 0.0);
        rec.bound_met = r.far_error <= o_.tolerance && o_.tolerance >= kAirlightStencilFloor;
        if (!rec.bound_met)
            result_.warnings.push_back(out.file + ": estimated error " + Json(rec.error_estimate).dump() + " of the bound's scale, not tolerance " + Json(o_.tolerance).dump());
        return;
    }
    const double cosine_multiple = lobe.features().clamped_cosine;
    PrefilterResult r;
    if (cosine_multiple > 0.0 && cosine_result_) {
        r = *cosine_result_;
        const float scale = static_cast<float>(cosine_multiple / cosine_scale_);
        for (float& v : r.image.rgb) v *= scale;
    } else {
        // One analysis of the fogged map serves every lobe that sends it through SH whole.
        if (fogged_analysis_.lmax < 0) {
            int band = -1;
            for (const Producer& q : plan_)
                if (q.kind == ProducerKind::Lobe && kernel_of(q).features().core == 0.0)
                    band = std::max(band, whole_map_band(kernel_of(q), o_.tolerance, full_lmax_));
            if (band >= 0) fogged_analysis_ = analyse_map(fogged_map_, band);
        }
        r = prefilter_split(fogged_map_, lobe, o_.tolerance, full_lmax_, o_.min_prefilter_height, {}, &fogged_analysis_);
        if (cosine_multiple > 0.0) cosine_result_ = r, cosine_scale_ = cosine_multiple;
    }
    const double lobe_seconds = seconds_since(t_lobe);
    const int w = r.image.width, h = r.image.height;
    OutputRecord& rec = emit(out, r.image, r.lmax, std::max(r.error_estimate, 0.0));
    rec.seconds = lobe_seconds;
    rec.method = r.method;
    // Below the prefilters' floor the ladder cannot see the error that is left.
    const bool below_floor = o_.tolerance < kPrefilterFloor;
    rec.error_estimate = below_floor ? std::max(r.error_estimate, kPrefilterFloor) : r.error_estimate;
    rec.bound_met = r.met && !below_floor;
    rec.bright_pixels = r.bright_pixels;
    if (below_floor && !prefilter_floor_warned_) {
        prefilter_floor_warned_ = true;
        result_.warnings.push_back(out.file + ": tolerance " + Json(o_.tolerance).dump() + " is below what the prefilters' pixel integrals reach (" +
                                   Json(kPrefilterFloor).dump() + " of the bound's scale, measured); it and the other prefiltered maps are within that");
    } else if (!r.met)
        result_.warnings.push_back(out.file + ": the input's " + std::to_string(full_lmax_) + " bands do not reach tolerance " + Json(o_.tolerance).dump() +
                                   " at every pixel; estimated error " + (r.error_estimate >= 0 ? Json(r.error_estimate).dump() : std::string("not measured")) + " (" +
                                   std::to_string(w) + "x" + std::to_string(h) + ")");
}

// The basis for run-time Tsv: the same filters on L and on L conv NPSF (eq. 22):
// fogged(T) = e^-T X[L] + T e^-T X[L conv NPSF].
void ConvolveJob::produce_basis(const Producer& p) {
    const int full = analysis_lmax_;
    size_t next = 0;
    auto planned = [&]() -> const PlannedOutput& { return p.outputs.at(next++); };
    emit(planned(), input_at_size(), full, 0.0);
    emit(planned(), filtered(npsf_lambda_, input_width_, input_height_, full), full, truncation_error(npsf_lambda_, power_, full, o_.window));
    for (const Lobe& lobe : lobes_) {
        const std::vector<double> lambda = lobe.kernel.multipliers(analysis_lmax_);
        const int l = band_for(product(fogged_lambda_, lambda));
        const int h = grid_height(l, input_height_);
        emit(planned(), filtered(lambda, 2 * h, h, l), l, truncation_error(lambda, power_, l, o_.window));
        const auto with_npsf = product(npsf_lambda_, lambda);
        emit(planned(), filtered(with_npsf, 2 * h, h, l), l, truncation_error(with_npsf, power_, l, o_.window));
    }
}

// The smallest angle the run-time basis's fit holds at: half a pixel of
// the background, where the isotropic kernels are flat below it. The HG
// phase's forward lobe makes the kernel of a ray that stops short of the
// source peak inside that pixel (at g = 0.85, Tsv 0.5, Tvp 0.3: 2.8 % off
// at gamma = 0.01 when fitted from 0.025), so it is fitted 8 times closer.
double ConvolveJob::runtime_min_angle() const {
    const double half_pixel = 0.5 * std::numbers::pi / input_height_;
    return o_.hg_g == 0.0 ? half_pixel : half_pixel / 8.0;
}

// The run-time basis (docs/design.md section 11): R kernels and their
// coefficient table, then each filter of L and of the basis maps
// B_k = L conv M_k, every map made and written one at a time: the
// background of every B_k, the lobes of the background column's
// members (k < column_rank) only.
void ConvolveJob::produce_runtime(const Producer& p) {
    const PlannedOutput& folder = p.outputs.at(0);
    progress("runtime", 0.0);
    RuntimeBasisOptions ro;
    ro.tsv_min = o_.tsv_range_min;
    ro.tsv_max = o_.tsv_range_max;
    ro.tvp_max = o_.tvp_range_max;
    ro.tolerance = o_.tolerance;
    ro.min_angle = runtime_min_angle();
    ro.hg_g = o_.hg_g;
    // The lobes filter the fogged lighting, the background column: only its members' maps.
    ro.column_first = true;
    // Coefficients that do not cancel (design.md section 11): every map's rounding stays small.
    ro.ridge = 1e-3;
    const RuntimeBasis basis = build_runtime_basis(ro);
    if (!basis.met)
        result_.warnings.push_back("runtime: rank " + std::to_string(basis.rank) + " reaches " + Json(basis.max_error).dump() + " of the bound, not tolerance " +
                                   Json(o_.tolerance).dump());
    auto name = [](const std::string& stem, int k) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "_b%02d.exr", k);
        return "runtime/" + stem + buf;
    };
    // With the default codec the maps are PXR24 (float rounded to 15
    // mantissa bits, 2^-16 relative, then deflated: a third of PIZ's bytes
    // or less here) where the fit with that rounding, through the
    // coefficients' cancellation, stays within X. Every filter but the
    // background is combined by the background column alone (its
    // amplification); the background by every member, with coefficients.exr's
    // float rounding besides. Else the run's codec, lossless.
    constexpr double kPxr24Rounding = 0x1p-16, kFloatRounding = 0x1p-24;
    const bool default_codec = o_.write.compression == "piz";
    const double lobe_storage = kPxr24Rounding * std::max(1.0, basis.column_amplification);
    const bool lobes_pxr24 = default_codec && basis.column_error + lobe_storage <= o_.tolerance;
    // The background's maps rounded by `map_rounding`, through every member, with the float table's.
    auto background_storage = [&](double map_rounding) { return map_rounding * std::max(1.0, basis.amplification) + kFloatRounding * basis.amplification; };
    const bool background_pxr24 = default_codec && basis.max_error + background_storage(kPxr24Rounding) <= o_.tolerance;
    const double background_rounding = background_storage(background_pxr24 ? kPxr24Rounding : kFloatRounding);  // as written
    if (basis.met && basis.max_error + background_rounding > o_.tolerance)
        result_.warnings.push_back("runtime: the coefficients cancel by up to " + Json(std::round(basis.amplification)).dump() +
                                   ": the maps' rounding could add up to " + Json(background_rounding).dump() +
                                   " of the bound to the fit's " + Json(basis.max_error).dump() + " (runtime.json: background_error)");
    auto emit_runtime = [&](const std::string& file, const Image& image, int lmax, double error, bool lobe = false) {
        const bool pxr24 = lobe ? lobes_pxr24 : background_pxr24;
        OutputRecord& rec = emit(folder, file, image, lmax, error, pxr24 ? "pxr24" : "");
        rec.method = "runtime";
        rec.error_estimate = error;
    };
    std::vector<std::pair<std::string, RuntimeFilterFiles>> files;  // in the order runtime.json lists them
    emit_runtime("runtime/background_L.exr", input_at_size(), full_lmax_, 0.0);
    // The prefiltered maps of L set each lobe's size; the basis maps' follow it.
    std::vector<std::vector<int>> made_height(lobes_.size());  // per lobe: L's, then each B_k's
    double worst_map_error = 0.0;  // the basis maps' own error estimates
    bool maps_met = true;
    // The lobes of one map share its SH analysis, as the fogged map's do
    // (produce_lobe), at the band of the widest lobe sent through SH whole.
    int analysis_band = -1;
    for (const Lobe& lobe : lobes_)
        if (lobe.kernel.features().core == 0.0) analysis_band = std::max(analysis_band, whole_map_band(lobe.kernel, o_.tolerance, full_lmax_));
    auto analysis_of = [&](const Image& source) { return analysis_band >= 0 ? analyse_map(working_grid(source), analysis_band) : MapAnalysis{}; };
    // Lobe i of L (k < 0) or of B_k (the map at the input's size, as written), on at least `height` rows: made, written, its height noted.
    auto make_lobe_map = [&](size_t i, int k, const Image& source, int height, const MapAnalysis& analysis) {
        const std::string& stem = lobes_[i].stem;
        const ZonalKernel& kernel = lobes_[i].kernel;
        if (kernel.features().core > 0.0) {
            const AirlightResult r = airlight_split(working_grid(source), kernel, full_lmax_, {}, o_.tolerance);
            if (k >= 0) worst_map_error = std::max(worst_map_error, r.far_error), maps_met &= r.far_error <= o_.tolerance;
            const Image image = at_input_size(r.image);
            made_height[i].push_back(image.height);
            emit_runtime(k < 0 ? "runtime/" + stem + "_L.exr" : name(stem, k), image, r.lmax, r.far_error, true);
            return;
        }
        const PrefilterResult r = prefilter_split(working_grid(source), kernel, o_.tolerance, full_lmax_, height, {}, &analysis);
        if (k >= 0) worst_map_error = std::max(worst_map_error, r.error_estimate), maps_met &= r.met;
        made_height[i].push_back(r.image.height);
        emit_runtime(k < 0 ? "runtime/" + stem + "_L.exr" : name(stem, k), r.image, r.lmax, r.error_estimate, true);
    };
    const MapAnalysis input_analysis = analysis_of(input_at_size());
    for (size_t i = 0; i < lobes_.size(); ++i) {
        make_lobe_map(i, -1, input_at_size(), o_.min_prefilter_height, input_analysis);
        files.push_back({lobes_[i].stem, {"runtime/" + lobes_[i].stem + "_L.exr", {}}});
    }
    files.push_back({"background", {"runtime/background_L.exr", {}}});
    // The input's analysis for the basis maps' far fields, made once where
    // its three channels take at most 256 MiB (to band 2900: every map up
    // to 5800x2900), else each map analyses a channel at a time.
    const double analysis_bytes = 3.0 * (full_lmax_ + 1.0) * (full_lmax_ + 2.0) / 2.0 * 16.0;
    std::vector<ShCoefficients> input_far;
    if (analysis_bytes <= 256.0 * 1024 * 1024)
        for (int c = 0; c < 3; ++c) input_far.push_back(analyse_channel_cells(input_, c, full_lmax_, RingRule::CellsMidpoint));
    for (int k = 0; k < basis.rank; ++k) {
        progress("runtime", (k + 0.5) / basis.rank);
        const ZonalKernel kernel = runtime_basis_kernel(basis.tsv_k[k], basis.tvp_k[k], basis.options.hg_g);
        const AirlightSplitPlan plan(kernel, full_lmax_, input_.height, o_.tolerance);
        AirlightResult air = plan.apply(input_, {}, input_far.empty() ? nullptr : input_far.data());
        worst_map_error = std::max(worst_map_error, air.far_error);
        maps_met &= air.far_error <= o_.tolerance;
        const Image background = replicate_ > 1 ? block_centres(air.image, replicate_) : std::move(air.image);
        emit_runtime(name("background", k), background, air.lmax, air.far_error);
        files.back().second.basis.push_back(name("background", k));
        if (k >= basis.column_rank) continue;  // a depth member: the background's alone
        const MapAnalysis analysis = analysis_of(background);
        for (size_t i = 0; i < lobes_.size(); ++i) {
            make_lobe_map(i, k, background, made_height[i].front(), analysis);
            files[i].second.basis.push_back(name(lobes_[i].stem, k));
        }
    }
    // The maps of one filter share a size (an engine's texture array, one
    // uv): where a basis map's band needed a larger grid than L's, the
    // filter is made again at the largest, from the staged B_k.
    for (size_t i = 0; i < lobes_.size(); ++i) {
        int height = *std::max_element(made_height[i].begin(), made_height[i].end());
        while (std::any_of(made_height[i].begin(), made_height[i].end(), [&](int h) { return h != height; })) {
            made_height[i].clear();
            make_lobe_map(i, -1, input_at_size(), height, input_analysis);
            for (int k = 0; k < basis.column_rank; ++k) {
                ReadInfo staged_info;
                const Image staged = read_image(staging_->path(name("background", k)), ColorOptions{}, staged_info);
                make_lobe_map(i, k, staged, height, analysis_of(staged));
            }
            height = *std::max_element(made_height[i].begin(), made_height[i].end());
        }
    }
    if (!maps_met)
        result_.warnings.push_back("runtime: its basis maps reach an estimated " + Json(worst_map_error).dump() + " of the bound's scale, not tolerance " +
                                   Json(o_.tolerance).dump() + " (runtime.json: map_error)");
    // The coefficient table: one channel per k, rows Tsv, columns depth.
    const int cols = basis.depth_columns + 1;
    std::vector<float> coefficients(basis.table.begin(), basis.table.end());
    Metadata tm = meta_;
    tm.strings.push_back({"fogmap:output", "runtime"});
    write_exr_channels(staging_->path("runtime/coefficients.exr"), cols, basis.rows, basis.rank, coefficients, "c", tm);
    RuntimeStorage storage;
    storage.lobe_codec = lobes_pxr24 ? "pxr24" : o_.write.compression;
    storage.lobe_rounding = lobes_pxr24 ? lobe_storage : 0.0;
    storage.background_codec = background_pxr24 ? "pxr24" : o_.write.compression;
    storage.background_rounding = background_rounding;
    write_text_file(staging_->path(p.outputs.at(1).file), runtime_json_text(basis, worst_map_error, maps_met, storage, files));
}

// The chain at any Tsv (docs/design.md section 17): the run-time basis of
// the background column alone (objects lit by the environment, Tvp = 0:
// rank 6 at 1e-3 where every depth takes 15), and the GGX chain of L and
// of each B_k = L conv M_k, so that by linearity
//     chain(fogged(Tsv)) = e^-Tsv chain(L) + Tsv e^-Tsv sum_k c_k(Tsv, inf) chain(B_k),
// with Filament's SH9 of each map for the diffuse term. RGBA32F: the
// signed coefficients would cancel half's rounding.
void ConvolveJob::produce_ibl_runtime(const Producer& p) {
    progress("ibl-runtime", 0.0);
    RuntimeBasisOptions ro;
    ro.tsv_min = o_.tsv_range_min;
    ro.tsv_max = o_.tsv_range_max;
    ro.tvp_max = 1e-6;  // the background column; objects at the viewer
    ro.tolerance = o_.tolerance;
    ro.min_angle = runtime_min_angle();
    ro.hg_g = o_.hg_g;
    const RuntimeBasis basis = build_runtime_basis(ro);
    if (!basis.met)
        result_.warnings.push_back("ibl-runtime: rank " + std::to_string(basis.rank) + " reaches " + Json(basis.max_error).dump() + " of the bound, not tolerance " +
                                   Json(o_.tolerance).dump());
    const IblChainOptions options = chain_options();
    const std::vector<std::pair<std::string, std::string>> kv = {
        {"fogmap:version", FOGMAP_VERSION}, {"fogmap:input", o_.input}, {"fogmap:lobe", "ggx"},
        {"fogmap:roughness_mapping", to_string(o_.roughness_mapping)}, {"fogmap:tolerance", shortest(o_.tolerance)}};
    double worst = 0.0;
    bool met = true;
    Json maps = Json::array();
    // One map's chain and SH9, written as ibl_runtime/NAME.ktx2.
    auto chain_of = [&](const Image& map, const std::string& name) {
        std::vector<IblLevel> levels = make_ibl_chain(map, options);
        std::string roughness;
        std::vector<CubeLevel> cubes;
        OutputRecord rec;
        rec.file = "ibl_runtime/" + name + ".ktx2";
        rec.width = rec.height = levels.front().cube.size;
        rec.lobe = "ggx";
        rec.method = "chain";
        rec.min_value = INFINITY, rec.max_value = -INFINITY;
        for (const IblLevel& l : levels) {
            roughness += (roughness.empty() ? "" : " ") + shortest(l.roughness);
            worst = std::max(worst, l.filter.error_estimate), met &= l.filter.met;
            rec.error_estimate = std::max(rec.error_estimate, l.filter.error_estimate);
            rec.bound_met = rec.bound_met && l.filter.met;
            rec.seconds += l.seconds;
            for (float v : l.cube.rgb) rec.min_value = std::min<double>(rec.min_value, v), rec.max_value = std::max<double>(rec.max_value, v);
            cubes.push_back(std::move(l.cube));
        }
        std::vector<std::pair<std::string, std::string>> keys = kv;
        keys.push_back({"fogmap:roughness", roughness});
        keys.push_back({"fogmap:runtime_map", name});
        const Ktx2Bytes bytes = ktx2_cube(cubes, KtxFormat::Rgba32f, keys);
        const auto t_write = Clock::now();
        write_file(staging_->path(rec.file), bytes.bytes.data(), bytes.bytes.size());
        write_seconds_ += seconds_since(t_write);
        record_written(rec);
        // E/pi's SH9 (Filament's form) of this map: its l <= 2 through the clamped cosine.
        std::vector<std::array<double, 3>> e(9);
        const std::vector<double> cosine = zonal_clamped_cosine(2);
        for (int c = 0; c < 3; ++c) {
            const std::vector<double> v = real_sh(sh_multiply(analyse_channel(map, c, 2), cosine, 2), 3);
            for (int i = 0; i < 9; ++i) e[i][c] = v[i];
        }
        Json sh = Json::array();
        for (const auto& t : filament_prescaled_sh(e)) sh.push_back({t[0], t[1], t[2]});
        maps.push_back({{"name", name}, {"file", rec.file}, {"filament_prescaled_sh", sh}});
    };
    chain_of(input_, "L");
    for (int k = 0; k < basis.rank; ++k) {
        progress("ibl-runtime", (k + 1.0) / (basis.rank + 1.0));
        const AirlightResult air = airlight_split(input_, runtime_basis_kernel(basis.tsv_k[k], basis.tvp_k[k], basis.options.hg_g), full_lmax_, {}, o_.tolerance);
        worst = std::max(worst, air.far_error), met &= air.far_error <= o_.tolerance;
        char name[16];
        std::snprintf(name, sizeof name, "b%02d", k);
        chain_of(air.image, name);
    }
    if (!met)
        result_.warnings.push_back("ibl-runtime: its maps reach an estimated " + Json(worst).dump() + " of the bound's scale, not tolerance " + Json(o_.tolerance).dump());
    // c_k(Tsv, inf) at the table's rows: the background column.
    const int cols = basis.depth_columns + 1;
    Json rows = Json::array();
    for (int r = 0; r < basis.rows; ++r) {
        Json row = Json::array();
        for (int k = 0; k < basis.rank; ++k) row.push_back(basis.table[(static_cast<size_t>(r) * cols + basis.depth_columns) * basis.rank + k]);
        rows.push_back(row);
    }
    Json j;
    j["formula"] = "chain(Tsv) = e^-Tsv chain(L) + Tsv e^-Tsv sum_k c_k(Tsv) chain(b_k), level by level and texel by texel; "
                   "the same with filament_prescaled_sh for E/pi";
    j["rows_formula"] = "row = (r(Tsv) - r(tsv_min)) / (r(tsv_max) - r(tsv_min)) (rows - 1), r(T) = ln T + T, Tsv clamped to the range; "
                        "Catmull-Rom across rows (a row past either end is extrapolated linearly: 2 c_0 - c_1)";
    j["tsv_range"] = {basis.options.tsv_min, basis.options.tsv_max};
    j["hg_g"] = basis.options.hg_g;
    j["tolerance"] = o_.tolerance;
    j["rank"] = basis.rank;
    j["basis_kernels"] = Json::array();
    for (int k = 0; k < basis.rank; ++k) j["basis_kernels"].push_back({{"tsv", basis.tsv_k[k]}, {"tvp", std::isinf(basis.tvp_k[k]) ? Json("inf") : Json(basis.tvp_k[k])}});
    j["basis_error"] = basis.max_error;
    // The RGBA32F texels' rounding (2^-24; the coefficients are JSON doubles) through the coefficients' cancellation.
    j["rounding_bound"] = 0x1p-24 * std::max(1.0, basis.amplification);
    j["map_error"] = worst;
    j["met"] = basis.met && met;
    j["rows"] = basis.rows;
    j["coefficients"] = rows;
    j["maps"] = maps;
    write_text_file(staging_->path(p.outputs.at(1).file), j.dump(2) + "\n");
}

void ConvolveJob::produce_sh(const Producer& p) {
    const int bands = sh_json_lmax_ + 1;
    ShCoefficients fogged_sh[3], irradiance_sh[3];
    for (int c = 0; c < 3; ++c) {
        fogged_sh[c] = sh_multiply(input_sh_[c], fogged_lambda_, sh_json_lmax_);
        irradiance_sh[c] = sh_multiply(input_sh_[c], irradiance_lambda_, sh_json_lmax_);
    }
    Json sh;
    sh["convention"] =
        "real orthonormal SH without Condon-Shortley phase (Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z, Y11 = 0.488603 x), "
        "ordered l = 0.., m = -l..l, RGB per coefficient";
    sh["frame"] = "SH x = +Z, y = +X, z = +Y (up) of the OpenEXR lat-long convention";
    sh["bands"] = bands;
    sh["tsv"] = o_.tsv;
    sh["psf"] = to_string(o_.psf);
    sh["kernel"] = psf_->spec();  // the medium: psf:tsv=T[,g=G][,albedo=A]
    sh["scattering"] = all_orders_ ? "all" : "single";  // all: the kernel plus higher-orders:tsv=T[,g=G][,albedo=A]
    sh["fogged"] = real_sh_json(fogged_sh, bands);
    sh["irradiance"] = real_sh_json(irradiance_sh, bands);
    sh["irradiance_units"] = "E (divide by pi for the radiance of a white Lambertian surface)";
    if (bands >= 3) {
        Json f = Json::array();
        for (const auto& c : filament_prescaled_sh(irradiance_triples())) f.push_back({c[0], c[1], c[2]});
        sh["filament_prescaled"] = f;
        sh["filament_prescaled_convention"] =
            "Filament's pre-scaled irradiance (cmgen --sh-shader, the _ibl.ktx \"sh\" key): E/pi = max(0, f0 + f1 y + f2 z + f3 x + f4 y x + f5 y z + "
            "f6 (3 z^2 - 1) + f7 z x + f8 (x^2 - y^2)) in the lat-long's world axes (+y up, longitude 0 = +z), those of cmgen's default (mirrored) output";
    }
    write_text_file(staging_->path(p.outputs.at(0).file), sh.dump(2) + "\n");
}

std::vector<std::array<double, 3>> ConvolveJob::irradiance_triples() const {
    ShCoefficients e[3];
    for (int c = 0; c < 3; ++c) e[c] = sh_multiply(input_sh_[c], irradiance_lambda_, 2);
    const std::vector<double> r = real_sh(e[0], 3), g = real_sh(e[1], 3), b = real_sh(e[2], 3);
    std::vector<std::array<double, 3>> out;
    for (size_t i = 0; i < r.size(); ++i) out.push_back({r[i], g[i], b[i]});
    return out;
}

OutputRecord& ConvolveJob::record_written(OutputRecord record) {
    auto& outputs = result_.outputs;
    outputs.erase(std::remove_if(outputs.begin(), outputs.end(), [&](const OutputRecord& r) { return r.file == record.file; }), outputs.end());
    outputs.push_back(std::move(record));
    return outputs.back();
}

IblChainOptions ConvolveJob::chain_options() const {
    IblChainOptions c;
    c.base_size = o_.cube_size > 0 ? o_.cube_size : default_cube_size(input_width_);
    c.smallest_size = std::min(o_.cube_min_size, c.base_size);
    c.mapping = o_.roughness_mapping;
    c.tolerance = o_.tolerance;
    c.cap = full_lmax_;
    return c;
}

// The engine cube maps of the fogged map (docs/design.md section 17): the
// GGX chain, made once for ibl.ktx2 and ibl.ktx, and the E/pi cube.
void ConvolveJob::produce_ibl(const Producer& p) {
    const std::string conventions =
        "cube faces +X -X +Y -Y +Z -Z (OpenGL/Vulkan), axes of the input lat-long map (+y up, longitude 0 = +z), radiance (E/pi for the irradiance cube); "
        "level i: the GGX split-sum lobe (n = v = r) of perceptual roughness r_i, alpha = r_i^2, level 0 the map's mean over each texel";
    const std::string exr_conventions =
        "OpenEXR cube map: faces +X -X +Y -Y +Z -Z stacked top to bottom, each in OpenEXR's orientation (Imf::CubeMap), texels at face-cell centres, "
        "axes of the input lat-long map (+y up, longitude 0 = +z), radiance (E/pi for the irradiance cube); mip level i below fogmap:chain_levels: "
        "the GGX split-sum lobe of perceptual roughness r_i (fogmap:roughness), alpha = r_i^2; the levels below: means of the last";
    std::vector<IblLevel> chain;
    auto make_chain = [&]() -> std::vector<IblLevel>& {
        if (chain.empty()) {
            progress("cube", 0.0);
            chain = make_ibl_chain(fogged_map_, chain_options(), o_.progress);
            for (const IblLevel& l : chain)
                if (!l.filter.met)
                    result_.warnings.push_back("ibl: level of size " + std::to_string(l.cube.size) + " (roughness " + shortest(l.roughness) +
                                               "): estimated error " + Json(l.filter.error_estimate).dump() + " of the bound's scale, not tolerance " +
                                               Json(o_.tolerance).dump());
        }
        return chain;
    };
    std::vector<IblLevel> irradiance;
    auto make_irradiance = [&]() -> std::vector<IblLevel>& {
        if (irradiance.empty()) {
            progress("irradiance-cube", 0.0);
            irradiance = {make_irradiance_cube(fogged_map_, o_.irradiance_cube_size, o_.tolerance, full_lmax_)};
            if (!irradiance.front().filter.met)
                result_.warnings.push_back("ibl: the irradiance cube (ibl_irradiance.*): estimated error " + Json(irradiance.front().filter.error_estimate).dump() +
                                           " of the bound's scale, not tolerance " + Json(o_.tolerance).dump());
        }
        return irradiance;
    };
    // A record for a cube file: its levels and what made them.
    auto record_of = [&](const PlannedOutput& out, const std::vector<IblLevel>& levels, const std::string& lobe) {
        OutputRecord rec;
        rec.file = out.file;
        rec.width = rec.height = levels.front().cube.size;
        rec.lobe = lobe;
        rec.method = levels.size() > 1 ? "chain" : levels.front().filter.method;
        rec.min_value = INFINITY, rec.max_value = -INFINITY;
        for (const IblLevel& l : levels) {
            OutputRecord::Level e;
            e.size = l.cube.size;
            e.roughness = l.roughness;
            e.method = l.filter.method;
            e.lmax = l.filter.lmax;
            e.error_estimate = l.filter.error_estimate;
            e.bound_met = l.filter.met;
            e.bright_pixels = l.filter.bright_pixels;
            e.seconds = l.seconds;
            rec.levels.push_back(e);
            rec.lmax = std::max(rec.lmax, e.lmax);
            rec.error_estimate = std::max(rec.error_estimate, e.error_estimate);
            rec.bound_met = rec.bound_met && e.bound_met;
            rec.seconds += e.seconds;
            for (float v : l.cube.rgb) rec.min_value = std::min<double>(rec.min_value, v), rec.max_value = std::max<double>(rec.max_value, v);
        }
        return rec;
    };
    auto cubes_of = [](const std::vector<IblLevel>& levels) {
        std::vector<CubeLevel> cubes;
        for (const IblLevel& l : levels) cubes.push_back(l.cube);
        return cubes;
    };
    auto write_bytes = [&](const PlannedOutput& out, const std::vector<uint8_t>& bytes) {
        const auto t_write = Clock::now();
        write_file(staging_->path(out.file), bytes.data(), bytes.size());
        write_seconds_ += seconds_since(t_write);
    };
    for (const PlannedOutput& out : p.outputs) {
        std::vector<std::pair<std::string, std::string>> kv = {{"fogmap:version", FOGMAP_VERSION}, {"fogmap:tsv", shortest(o_.tsv)},
                                                               {"fogmap:psf", to_string(o_.psf)}, {"fogmap:input", o_.input},
                                                               {"fogmap:conventions", conventions}, {"fogmap:tolerance", shortest(o_.tolerance)}};
        if (all_orders_) kv.push_back({"fogmap:scattering", "all"});
        if (out.kind == OutputKind::Ibl) {
            const std::vector<IblLevel>& levels = make_chain();
            std::string roughness;
            for (const IblLevel& l : levels) roughness += (roughness.empty() ? "" : " ") + shortest(l.roughness);
            kv.push_back({"fogmap:roughness", roughness});
            kv.push_back({"fogmap:roughness_mapping", to_string(o_.roughness_mapping)});
            kv.push_back({"fogmap:lobe", "ggx"});
            const Ktx2Bytes bytes = ktx2_cube(cubes_of(levels), o_.ktx_format, kv);
            clamped_half_ += bytes.clamped_half;
            write_bytes(out, bytes.bytes);
            record_written(record_of(out, levels, "ggx"));
        } else if (out.kind == OutputKind::IblKtx1) {
            // cmgen's pair: the chain with the "sh" key, and level 0 alone as the skybox.
            const std::vector<IblLevel>& levels = make_chain();
            const bool skybox = out.file == "ibl_skybox.ktx";
            const std::vector<IblLevel> written = skybox ? std::vector<IblLevel>{levels.front()} : levels;
            const Ktx1Bytes bytes = ktx1_cube(cubes_of(written), skybox ? std::vector<std::array<double, 3>>{} : filament_prescaled_sh(irradiance_triples()));
            clamped_small_float_ += bytes.clamped;
            write_bytes(out, bytes.bytes);
            record_written(record_of(out, written, skybox ? "" : "ggx"));
        } else if (out.kind == OutputKind::IblExr) {
            // OpenEXR cube maps: the chain as one tiled mip-mapped file, the E/pi cube as one level.
            const bool irradiance = out.lobe == "cosine/pi";
            const std::vector<IblLevel>& levels = irradiance ? make_irradiance() : make_chain();
            Metadata m = meta_;
            m.strings.push_back({"fogmap:output", to_string(out.kind)});
            m.strings.push_back({"fogmap:lobe", out.lobe});
            m.strings.push_back({"fogmap:conventions", exr_conventions});
            m.floats.push_back({"fogmap:tolerance", static_cast<float>(o_.tolerance)});
            // Texels at cell centres: OpenImageIO takes an OpenEXR envmap's
            // border texels to lie on the cube's edges unless told otherwise.
            m.ints.push_back({"oiio:sampleborder", 0});
            WriteOptions write = o_.write;
            write.envmap = Envmap::Cube;
            const auto t_write = Clock::now();
            if (irradiance) {
                clamped_half_ += write_exr(staging_->path(out.file), openexr_cube_image(levels.front().cube), m, write);
            } else {
                std::string roughness;
                for (const IblLevel& l : levels) roughness += (roughness.empty() ? "" : " ") + shortest(l.roughness);
                m.strings.push_back({"fogmap:roughness", roughness});
                m.strings.push_back({"fogmap:roughness_mapping", to_string(o_.roughness_mapping)});
                m.ints.push_back({"fogmap:chain_levels", static_cast<int>(levels.size())});
                clamped_half_ += write_exr_mip_levels(staging_->path(out.file), openexr_cube_mip_levels(cubes_of(levels)), m, write, 64);
            }
            write_seconds_ += seconds_since(t_write);
            OutputRecord rec = record_of(out, levels, out.lobe);
            rec.height = 6 * rec.width;
            record_written(std::move(rec));
        } else {
            const std::vector<IblLevel>& levels = make_irradiance();
            kv.push_back({"fogmap:lobe", "cosine/pi"});
            const Ktx2Bytes bytes = ktx2_cube(cubes_of(levels), o_.ktx_format, kv);
            clamped_half_ += bytes.clamped_half;
            write_bytes(out, bytes.bytes);
            record_written(record_of(out, levels, "cosine/pi"));
        }
    }
}

// The environment-BRDF tables (engine/dfg.h): they depend on no input.
void ConvolveJob::produce_dfg(const Producer& p) {
    const auto t_values = Clock::now();
    // The default size's table ships in data/ (it depends on no input; the
    // tests hold it to dfg_values bit for bit); any other size is computed.
    std::vector<DfgValue> values;
    const std::string data = data_dir();
    const bool shipped = !data.empty() && read_dfg_values(data + "/dfg" + std::to_string(o_.dfg_size) + ".bin", o_.dfg_size, values);
    if (!shipped) values = dfg_values(o_.dfg_size);
    const double value_seconds = seconds_since(t_values);
    for (const PlannedOutput& out : p.outputs) {
        const auto t = Clock::now();
        const bool split = out.file.rfind("dfg.", 0) == 0, ktx = out.file.size() > 5 && out.file.compare(out.file.size() - 5, 5, ".ktx2") == 0;
        const DfgLayout layout = split ? DfgLayout::Split : DfgLayout::Multiscatter;
        const std::vector<float> rg = dfg_table(values, layout);
        Image table{o_.dfg_size, o_.dfg_size, PixelBuffer(static_cast<size_t>(o_.dfg_size) * o_.dfg_size * 3, 0.0f)};
        for (size_t i = 0; i < table.pixels(); ++i) table.rgb[3 * i] = rg[2 * i], table.rgb[3 * i + 1] = rg[2 * i + 1];
        OutputRecord rec;
        rec.file = out.file;
        rec.width = rec.height = o_.dfg_size;
        rec.method = shipped ? "quadrature (data/dfg" + std::to_string(o_.dfg_size) + ".bin)" : "quadrature";
        rec.seconds = seconds_since(t) + value_seconds / static_cast<double>(p.outputs.size());
        std::tie(rec.min_value, rec.max_value) = value_range(table);
        const std::vector<std::pair<std::string, std::string>> described = {
            {"fogmap:version", FOGMAP_VERSION},
            {"fogmap:output", "dfg"},
            {"fogmap:layout", split ? "R = A, G = B: specular = F0 A + B" : "R = B, G = A + B: specular = mix(R, G, F0) (Filament)"},
            {"fogmap:axes", "x = n.v, y = perceptual roughness (row 0 = 1/(2 size)), texel centres (i + 1/2) / size"},
            {"fogmap:brdf", "GGX, height-correlated Smith, Schlick Fresnel"}};
        const auto t_write = Clock::now();
        if (ktx) {
            // The table engines bind: two channels, at the --ktx-format's precision.
            const Ktx2Bytes bytes = ktx2_rg_table(o_.dfg_size, rg, o_.ktx_format, described);
            clamped_half_ += bytes.clamped_half;
            write_file(staging_->path(out.file), bytes.bytes.data(), bytes.bytes.size());
        } else {
            Metadata m;
            m.strings = described;
            WriteOptions write;
            write.half = false;
            write.compression = "zip";
            write.envmap = Envmap::None;
            write_exr(staging_->path(out.file), table, m, write);
        }
        write_seconds_ += seconds_since(t_write);
        record_written(std::move(rec));
    }
}

void ConvolveJob::produce_report(const Producer& p, const ReadInfo& info) {
    Json report;
    report["fogmap_version"] = FOGMAP_VERSION;
    report["input"] = o_.input;
    report["input_size"] = {input_width_, input_height_};
    if (replicate_ > 1) report["working_size"] = {input_width_ * replicate_, input_height_ * replicate_};  // each pixel a replicate x replicate block
    report["colorspace"] = info.colorspace;
    report["colorspace_source"] = info.colorspace_source;
    report["tsv"] = o_.tsv;
    report["psf"] = to_string(o_.psf);
    report["phase"] = o_.hg_g == 0.0 ? "isotropic" : "hg";
    report["g"] = o_.hg_g;
    report["albedo"] = o_.albedo;
    report["scattering"] = all_orders_ ? "all" : "single";
    report["scattering_requested"] = to_string(o_.scattering);
    if (higher_) {
        // The higher orders' kernel and what it did (docs/design.md section 20).
        const HigherOrderMultipliers& h = *higher_;
        Json lobes = Json::array();
        for (size_t k = 0; k < h.lobe_weight.size(); ++k) lobes.push_back({{"weight", h.lobe_weight[k]}, {"rho", h.lobe_rho[k]}});
        report["higher_orders"] = {{"geometry", "ball of fog out to the environment"},
                                   {"lambda0", h.lambda[0]},
                                   {"lambda0_all_orders", h.scale},
                                   {"walks", h.walks},
                                   {"walked_lmax", h.lmax},
                                   {"sigma", h.sigma_max},
                                   {"fit_chi2", h.fit_chi2},
                                   {"fit_error", h.fit_worst},
                                   {"kernel_error", h.stated_error()},
                                   {"converged", h.converged},
                                   {"lobes", lobes},
                                   {"lmax", split_ ? orders_lmax_ : analysis_lmax_},
                                   {"change", split_ ? Json(orders_change_) : Json(nullptr)},
                                   {"all_to_single_max", split_ ? Json(all_to_single_) : Json(nullptr)},
                                   {"seconds", h.seconds}};
    }
    report["method"] = to_string(o_.method);
    report["window"] = to_string(o_.window);
    report["tolerance"] = o_.tolerance;
    if (!split_ || has(ProducerKind::Basis)) report["energy_tolerance"] = o_.energy_tolerance;
    report["analysis_lmax"] = full_lmax_;
    report["nonfinite_values"] = repairs_.nonfinite;
    report["negative_values"] = repairs_.negative;
    report["negative_policy"] = o_.keep_negative ? "kept" : "clamped to 0";
    report["half_clamped_values"] = clamped_half_;
    if (o_.outputs.count(OutputKind::IblKtx1)) report["r11g11b10f_clamped_values"] = clamped_small_float_;
    if (o_.psf != PsfModel::Exact) {
        // What the factorisation costs on this map: energy and relative L2
        // error of the factored airlight against the exact one.
        const auto exact = zonal_psf_exact(o_.tsv, analysis_lmax_);
        double diff = 0, norm = 0;
        for (int l = 0; l <= analysis_lmax_; ++l) {
            diff += std::pow(psf_lambda_[l] - exact[l], 2) * power_[l];
            norm += exact[l] * exact[l] * power_[l];
        }
        report["factorisation_energy_ratio"] = exact[0] > 0 ? psf_lambda_[0] / exact[0] : 1.0;
        report["factorisation_l2_error"] = norm > 0 ? std::sqrt(diff / norm) : 0.0;
    }
    report["seconds"] = seconds_;
    Json outputs = Json::array();
    for (const OutputRecord& r : result_.outputs) {
        Json e;
        e["file"] = r.file;
        e["size"] = {r.width, r.height};
        e["lmax"] = r.lmax;
        e["truncation_error"] = r.truncation_error;
        e["min_value"] = r.min_value;
        if (!r.lobe.empty()) e["lobe"] = r.lobe;
        if (!r.method.empty()) {
            e["method"] = r.method;
            if (r.method != "sh") {
                // The estimate is the run's own reading of its error, not a bound
                // (docs/design.md section 7); the bound is error_bound, where met.
                e["error_estimate"] = r.error_estimate >= 0 ? Json(r.error_estimate) : Json(nullptr);
                e["error_bound"] = r.bound_met ? Json(o_.tolerance) : Json(nullptr);
                e["bright_pixels"] = r.bright_pixels;
                e["seconds"] = r.seconds;
            }
        }
        if (!r.levels.empty()) {
            Json levels = Json::array();
            for (const OutputRecord::Level& l : r.levels)
                levels.push_back({{"size", l.size}, {"roughness", l.roughness}, {"method", l.method}, {"lmax", l.lmax},
                                  {"error_estimate", l.error_estimate >= 0 ? Json(l.error_estimate) : Json(nullptr)},
                                  {"error_bound", l.bound_met && l.method != "footprint" ? Json(o_.tolerance) : Json(nullptr)},
                                  {"bright_pixels", l.bright_pixels}, {"seconds", l.seconds}});
            e["levels"] = levels;
        }
        outputs.push_back(e);
    }
    report["outputs"] = outputs;
    std::vector<std::string> warnings = info.warnings;
    if (std::exp(-o_.tsv) == 0.0)  // Tsv > 745: La <= beta I0 e^-Tsv / (4 Dsv sin gamma) (airlight.h) underflows too
        warnings.push_back("Tsv " + Json(o_.tsv).dump() + ": the environment is extinguished: e^-Tsv and the airlight are below the smallest double, so every output is 0");
    else if (input_peak_ > 0) {
        // Tsv 100-745: e^-Tsv is a double but the maps are float; outputs whose
        // every value is below FLT_MIN have lost all precision, or are 0.
        std::string underflowed;
        for (const OutputRecord& r : result_.outputs)
            if (r.max_value < std::numeric_limits<float>::min() && r.file.rfind("runtime/", 0) != 0 && !(o_.albedo == 0.0 && r.file == "airlight.exr"))
                underflowed += (underflowed.empty() ? "" : ", ") + r.file;  // (albedo 0: no airlight, by the physics)
        if (!underflowed.empty())
            warnings.push_back("Tsv " + Json(o_.tsv).dump() + ": " + underflowed + " underflow float: every value is below 1.2e-38 (e^-Tsv = " +
                               Json(std::exp(-o_.tsv)).dump() + "), so they hold 0 or denormals where the physics says positive");
    }
    warnings.insert(warnings.end(), result_.warnings.begin(), result_.warnings.end());
    report["warnings"] = warnings;
    // The whole set this run wrote (report.json aside), so a consumer can tell it is complete.
    Json files = Json::array();
    for (const auto& [file, bytes] : staging_->manifest()) files.push_back({{"file", file}, {"bytes", bytes}});
    report["files"] = files;
    result_.report_json = report.dump(2) + "\n";
    if (!p.outputs.empty()) write_text_file(staging_->path(p.outputs.at(0).file), result_.report_json);
}

ConvolveResult ConvolveJob::run(Image input, const ReadInfo& info, double read_seconds, Clock::time_point t_start) {
    const std::string label = o_.input.empty() ? std::string("the input map") : o_.input;
    repairs_ = repair_pixels(input, o_, label);
    input_width_ = input.width;
    input_height_ = input.height;
    // A cube whose texels are far finer than the input's pixels holds nothing
    // more and costs the square of its size: refused before any work.
    if ((has(ProducerKind::Ibl) || has(ProducerKind::IblRuntime)) && o_.cube_size > 4 * default_cube_size(input.width))
        throw_invalid("cube_size " + std::to_string(o_.cube_size) + " is more than 4 times what " + label + " (" + std::to_string(input.width) + "x" +
                      std::to_string(input.height) + ") resolves (" + std::to_string(default_cube_size(input.width)) + ")");
    input_peak_ = value_range(input).second;
    // A map of few rows carries too few bands for the per-pixel bound (16x8
    // and 32x16 were 9-260x over it, 64x32 within): it is worked on as the
    // same pixel-constant function on a grid an odd factor finer, and the
    // outputs at the input's size are read back at its pixel centres.
    split_ = o_.method == Method::Split;
    replicate_ = split_ ? replication_factor(input.height) : 1;
    if (replicate_ > 1) {
        input_pixels_ = input;
        input_ = replicate_pixels(input, replicate_);
    } else {
        input_ = std::move(input);
    }
    seconds_["read"] = read_seconds;

    prepare_output_folder(o_.output_dir);
    staging_.emplace(o_.output_dir, earlier_set(o_.output_dir, o_.input));

    analyse();
    make_kernels(info);

    // Producers in plan order; each one's compute time (its writes aside) is
    // added to its stage in report.json's seconds.
    const int lobe_count = static_cast<int>(std::count_if(plan_.begin(), plan_.end(), [](const Producer& p) { return p.kind == ProducerKind::Lobe; }));
    int lobes_done = 0;
    double airlight_seconds = 0.0, prefilter_seconds = 0.0;
    for (const Producer& p : plan_) {
        const auto t = Clock::now();
        const double write_before = write_seconds_;
        switch (p.kind) {
            case ProducerKind::Attenuated: progress("airlight", 0.0), produce_attenuated(p); break;
            case ProducerKind::Airlight: progress("airlight", 0.0), produce_airlight(p); break;
            case ProducerKind::Lobe:
                produce_lobe(p, lobes_done++, lobe_count);
                if (lobes_done == lobe_count) fogged_analysis_ = MapAnalysis{}, cosine_result_.reset();
                if (lobes_done == lobe_count && !has(ProducerKind::Ibl)) fogged_map_ = Image{};
                break;
            case ProducerKind::Ibl: produce_ibl(p), fogged_map_ = Image{}; break;
            case ProducerKind::Dfg: produce_dfg(p); break;
            case ProducerKind::Basis: produce_basis(p); break;
            case ProducerKind::Runtime: produce_runtime(p); break;
            case ProducerKind::IblRuntime: produce_ibl_runtime(p); break;
            case ProducerKind::Sh: produce_sh(p); break;
            case ProducerKind::Report: break;  // last, below: it lists what the others made
        }
        const double compute = seconds_since(t) - (write_seconds_ - write_before);
        if (p.kind == ProducerKind::Attenuated || p.kind == ProducerKind::Airlight) airlight_seconds += compute;
        if (p.kind == ProducerKind::Lobe || p.kind == ProducerKind::Basis) prefilter_seconds += compute;
        if (p.kind == ProducerKind::Runtime) seconds_["runtime"] = compute;
        if (p.kind == ProducerKind::Ibl) seconds_["cube"] = compute;
        if (p.kind == ProducerKind::IblRuntime) seconds_["ibl_runtime"] = compute;
        if (p.kind == ProducerKind::Dfg) seconds_["dfg"] = compute;
        if (p.kind == ProducerKind::Sh) write_seconds_ += compute;  // sh.json is a write
    }
    seconds_["airlight"] = airlight_seconds;
    seconds_["prefilter"] = prefilter_seconds;
    seconds_["write"] = write_seconds_;
    result_.seconds_total = seconds_since(t_start);
    seconds_["total"] = result_.seconds_total;
    // The run's I/O (read and every write) beside its total, and the CPU
    // time of the whole process so far (all threads: user + system), so a
    // user sees how busy the cores were: cpu / (total x cores).
    seconds_["io"] = read_seconds + write_seconds_;
    if (rusage use{}; getrusage(RUSAGE_SELF, &use) == 0) seconds_["cpu"] = cpu_seconds(use);
    for (const Producer& p : plan_)
        if (p.kind == ProducerKind::Report) produce_report(p, info);
    staging_->commit();
    progress("done", 1.0);
    return std::move(result_);
}

// Refuses, before anything is read or written, a plan that would replace the input.
void check_plan_against_input(const ConvolveOptions& o, const std::vector<PlannedOutput>& plan) {
    std::error_code ec;
    const fs::path input_path = fs::weakly_canonical(o.input, ec);
    for (const PlannedOutput& p : plan) {
        const fs::path target = fs::weakly_canonical(fs::path(o.output_dir) / p.file, ec);
        if (target == input_path || (p.file.back() == '/' && input_path.string().rfind(target.string(), 0) == 0))
            throw Error(Error::Kind::OutputFailure, (fs::path(o.output_dir) / p.file).string() + ": would overwrite the input; choose another output folder");
    }
}

}  // namespace

Scattering parse_scattering(const std::string& name) {
    if (name == "single") return Scattering::Single;
    if (name == "all") return Scattering::All;
    if (name == "auto") return Scattering::Auto;
    throw_invalid("scattering: unknown model '" + name + "' (single, all or auto)");
}

const char* to_string(Scattering scattering) {
    switch (scattering) {
        case Scattering::Single: return "single";
        case Scattering::All: return "all";
        case Scattering::Auto: return "auto";
    }
    return "single";
}

Method parse_method(const std::string& name) {
    if (name == "split") return Method::Split;
    if (name == "sh") return Method::Sh;
    throw_invalid("method: expected split or sh, got '" + name + "'");
}

const char* to_string(Method method) { return method == Method::Split ? "split" : "sh"; }

const std::vector<OutputKind>& all_output_kinds() {
    static const std::vector<OutputKind> kinds = {OutputKind::Attenuated, OutputKind::Airlight, OutputKind::Fogged, OutputKind::Irradiance, OutputKind::Specular,
                                                  OutputKind::Basis,      OutputKind::Runtime,  OutputKind::Sh,     OutputKind::Ibl,
                                                  OutputKind::IblKtx1, OutputKind::IblIrradiance, OutputKind::IblExr, OutputKind::IblRuntime, OutputKind::Dfg, OutputKind::Report};
    return kinds;
}

const char* to_string(OutputKind kind) {
    switch (kind) {
        case OutputKind::Attenuated: return "attenuated";
        case OutputKind::Airlight: return "airlight";
        case OutputKind::Fogged: return "fogged";
        case OutputKind::Irradiance: return "irradiance";
        case OutputKind::Specular: return "specular";
        case OutputKind::Basis: return "basis";
        case OutputKind::Runtime: return "runtime";
        case OutputKind::Sh: return "sh";
        case OutputKind::Ibl: return "ibl";
        case OutputKind::IblKtx1: return "ibl-ktx1";
        case OutputKind::IblIrradiance: return "ibl-irradiance";
        case OutputKind::IblExr: return "ibl-exr";
        case OutputKind::IblRuntime: return "ibl-runtime";
        case OutputKind::Dfg: return "dfg";
        case OutputKind::Report: return "report";
    }
    return "?";
}

OutputKind parse_output_kind(const std::string& name) {
    for (OutputKind kind : all_output_kinds())
        if (name == to_string(kind)) return kind;
    throw_invalid("outputs: unknown output '" + name + "'");
}

const char* to_string(ProducerKind kind) {
    switch (kind) {
        case ProducerKind::Attenuated: return "attenuated";
        case ProducerKind::Airlight: return "airlight";
        case ProducerKind::Lobe: return "lobe";
        case ProducerKind::Basis: return "basis";
        case ProducerKind::Runtime: return "runtime";
        case ProducerKind::Sh: return "sh";
        case ProducerKind::Ibl: return "ibl";
        case ProducerKind::IblRuntime: return "ibl-runtime";
        case ProducerKind::Dfg: return "dfg";
        case ProducerKind::Report: return "report";
    }
    return "?";
}

std::vector<std::string> phong_lobes(const std::vector<double>& exponents) {
    std::vector<std::string> lobes{"cosine"};
    for (double s : exponents) lobes.push_back(phong_kernel(s).spec());
    return lobes;
}

std::vector<std::string> default_lobes() { return phong_lobes({1, 4, 16, 64, 256, 1024}); }

std::string specular_name(double exponent) {
    char buf[64];
    if (exponent == std::floor(exponent) && exponent <= 1e15) std::snprintf(buf, sizeof buf, "specular_s%04.0f", exponent);
    else std::snprintf(buf, sizeof buf, "specular_s%g", exponent);
    return buf;
}

std::string lobe_stem(const ZonalKernel& lobe) {
    if (lobe.name() == "cosine") return "irradiance";
    if (lobe.name() == "phong") return specular_name(lobe.params().at(0).second);
    std::string stem = lobe.name();
    for (const auto& [key, value] : lobe.params()) stem += "_" + key + shortest(value);
    return stem;
}

std::vector<Producer> plan_job(const ConvolveOptions& o) {
    check_options(o);
    const std::vector<Lobe> lobes = run_lobes(o);
    auto wants = [&](OutputKind kind) { return o.outputs.count(kind) > 0; };
    std::vector<Producer> plan;
    if (wants(OutputKind::Attenuated)) plan.push_back({ProducerKind::Attenuated, "", {{"attenuated.exr", OutputKind::Attenuated, ""}}});
    std::vector<Producer> lobe_producers;
    for (const Lobe& lobe : lobes)
        if (wants(lobe.kind())) lobe_producers.push_back({ProducerKind::Lobe, lobe.spec, {{lobe.stem + ".exr", lobe.kind(), lobe.spec}}});
    Producer ibl{ProducerKind::Ibl, "", {}};
    if (wants(OutputKind::Ibl)) ibl.outputs.push_back({"ibl.ktx2", OutputKind::Ibl, "ggx"});
    if (wants(OutputKind::IblKtx1)) {
        ibl.outputs.push_back({"ibl.ktx", OutputKind::IblKtx1, "ggx"});
        ibl.outputs.push_back({"ibl_skybox.ktx", OutputKind::IblKtx1, ""});
    }
    if (wants(OutputKind::IblIrradiance)) ibl.outputs.push_back({"ibl_irradiance.ktx2", OutputKind::IblIrradiance, "cosine/pi"});
    if (wants(OutputKind::IblExr)) {
        ibl.outputs.push_back({"ibl.exr", OutputKind::IblExr, "ggx"});
        ibl.outputs.push_back({"ibl_irradiance.exr", OutputKind::IblExr, "cosine/pi"});
    }
    // The split method's lobes and cubes filter the fogged map the airlight producer makes.
    if (wants(OutputKind::Airlight) || wants(OutputKind::Fogged) || (o.method == Method::Split && (!lobe_producers.empty() || !ibl.outputs.empty()))) {
        Producer air{ProducerKind::Airlight, "", {}};
        if (wants(OutputKind::Airlight)) air.outputs.push_back({"airlight.exr", OutputKind::Airlight, ""});
        if (wants(OutputKind::Fogged)) air.outputs.push_back({"fogged.exr", OutputKind::Fogged, ""});
        plan.push_back(std::move(air));
    }
    plan.insert(plan.end(), lobe_producers.begin(), lobe_producers.end());
    if (!ibl.outputs.empty()) plan.push_back(std::move(ibl));
    if (wants(OutputKind::Dfg))
        plan.push_back({ProducerKind::Dfg,
                        "",
                        {{"dfg.exr", OutputKind::Dfg, ""},
                         {"dfg_multiscatter.exr", OutputKind::Dfg, ""},
                         {"dfg.ktx2", OutputKind::Dfg, ""},
                         {"dfg_multiscatter.ktx2", OutputKind::Dfg, ""}}});
    if (wants(OutputKind::Basis)) {
        Producer basis{ProducerKind::Basis, "", {{"basis/L.exr", OutputKind::Basis, ""}, {"basis/npsf.exr", OutputKind::Basis, ""}}};
        for (const Lobe& lobe : lobes) {
            basis.outputs.push_back({"basis/" + lobe.stem + "_L.exr", OutputKind::Basis, lobe.spec});
            basis.outputs.push_back({"basis/" + lobe.stem + "_npsf.exr", OutputKind::Basis, lobe.spec});
        }
        plan.push_back(std::move(basis));
    }
    // The run-time basis: its rank comes from the fit, so its maps are
    // planned as a folder (every file under runtime/).
    if (wants(OutputKind::Runtime)) plan.push_back({ProducerKind::Runtime, "", {{"runtime/", OutputKind::Runtime, ""}, {"runtime.json", OutputKind::Runtime, ""}}});
    if (wants(OutputKind::IblRuntime))
        plan.push_back({ProducerKind::IblRuntime, "", {{"ibl_runtime/", OutputKind::IblRuntime, "ggx"}, {"ibl_runtime.json", OutputKind::IblRuntime, ""}}});
    if (wants(OutputKind::Sh)) plan.push_back({ProducerKind::Sh, "", {{"sh.json", OutputKind::Sh, ""}}});
    // report.json's text is made for every run (ConvolveResult::report_json); the file only when asked for.
    Producer report{ProducerKind::Report, "", {}};
    if (wants(OutputKind::Report)) report.outputs.push_back({"report.json", OutputKind::Report, ""});
    plan.push_back(std::move(report));
    return plan;
}

namespace {
std::vector<PlannedOutput> files_of(const std::vector<Producer>& plan) {
    std::vector<PlannedOutput> files;
    for (const Producer& p : plan) files.insert(files.end(), p.outputs.begin(), p.outputs.end());
    return files;
}
}  // namespace

std::vector<PlannedOutput> plan_outputs(const ConvolveOptions& o) { return files_of(plan_job(o)); }

ConvolveResult run_convolve(const ConvolveOptions& o) {
    const auto t_start = Clock::now();
    std::vector<Producer> plan = plan_job(o);
    check_plan_against_input(o, files_of(plan));
    const auto t = Clock::now();
    if (o.progress) o.progress("read", 0.0);
    ReadInfo info;
    Image input = read_image(o.input, o.color, info, o.max_pixels);
    ConvolveJob job(o, std::move(plan));
    return job.run(std::move(input), info, seconds_since(t), t_start);
}

ConvolveResult run_convolve(const Image& map, const ConvolveOptions& o) {
    const auto t_start = Clock::now();
    const std::string label = o.input.empty() ? std::string("the input map") : o.input;
    if (map.width < 2 || map.height < 1 || map.width != 2 * map.height)
        throw Error(Error::Kind::BadInput, label + ": is " + std::to_string(map.width) + "x" + std::to_string(map.height) +
                                               "; a lat-long environment map must be twice as wide as it is high");
    if (map.rgb.size() != map.pixels() * 3)
        throw Error(Error::Kind::BadInput, label + ": holds " + std::to_string(map.rgb.size()) + " values, not 3 per pixel of " + std::to_string(map.width) + "x" +
                                               std::to_string(map.height));
    if (map.pixels() > o.max_pixels)
        throw Error(Error::Kind::BadInput, label + ": " + std::to_string(map.pixels()) + " pixels, more than max_pixels " + std::to_string(o.max_pixels));
    std::vector<Producer> plan = plan_job(o);
    ReadInfo info;
    info.colorspace = "Linear Rec.709 (sRGB)";
    info.colorspace_source = "in-memory image (scene-linear Rec.709)";
    ConvolveJob job(o, std::move(plan));
    return job.run(map, info, 0.0, t_start);
}

}  // namespace fogmap
