// fogmap convolve: the pipeline step (see src/pipeline/convolve.h).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>

#include "args.h"
#include "commands.h"
#include "core/error.h"
#include "core/parallel.h"
#include "exit_codes.h"
#include "pipeline/convolve.h"

namespace fs = std::filesystem;

namespace fogmap::cli {
namespace {

const std::vector<OptionSpec>& convolve_options() {
    static const std::vector<OptionSpec> spec = {
        {"output", "DIR", "output folder (created if missing); required", "o"},
        {"tsv", "T", "optical thickness to the environment, Tsv = beta * distance"},
        {"beta", "B", "scattering coefficient (with --distance, instead of --tsv)"},
        {"distance", "D", "distance to the environment (with --beta)"},
        {"psf", "MODEL", "exact (default: the exact PSF for this Tsv) or npsf (the paper's factorisation, eq. 22)"},
        {"phase", "NAME", "phase function of the medium: isotropic (default, the paper's) or hg:g=G (Henyey-Greenstein, -1 < G < 1; haze 0.7-0.8, fog 0.85-0.9)"},
        {"albedo", "A", "single-scattering albedo, scattering over extinction, in [0, 1] (default 1)"},
        {"scattering", "MODEL", "single (default, the paper's), all (single + the higher orders of fog out to the environment) or auto (all where they change some pixel by more than the tolerance)"},
        {"outputs", "LIST", "comma list of attenuated,airlight,fogged,irradiance,specular,basis,runtime,sh,ibl,ibl-ktx1,ibl-irradiance,ibl-exr,ibl-runtime,dfg,report (default airlight,fogged,irradiance,specular,sh,report)"},
        {"engine", "", "the engine set: ibl (ibl.ktx2), ibl-irradiance (ibl_irradiance.ktx2), dfg (dfg.exr, dfg_multiscatter.exr, dfg.ktx2, dfg_multiscatter.ktx2), sh, report (added to --outputs if given)"},
        {"cube-size", "N", "ibl: base size of the GGX chain's cube, a power of two (default: nearest a quarter of the input's width, 16..2048)"},
        {"cube-min-size", "N", "ibl: smallest level of the chain (default 16, as cmgen)"},
        {"roughness-mapping", "NAME", "ibl: level i of N holds roughness r with i/(N-1) = r(2-r) (filament, default) or = r (linear, the glTF IBL sampler)"},
        {"irradiance-cube-size", "N", "ibl-irradiance: face size of the E/pi cube (default 32)"},
        {"ktx-format", "NAME", "ibl, ibl-irradiance, dfg: KTX2 texels rgba16f (default) or rgba32f (the DFG table: RG of the same precision)"},
        {"dfg-size", "N", "dfg: table size (default 128)"},
        {"tsv-range", "A:B", "runtime, ibl-runtime: the Tsv range of the run-time basis, 0 < A <= B <= 20 (default 0.05:10)"},
        {"tvp-range", "0:C", "runtime: objects up to optical depth C are fitted, C > 0 or inf (default 0:inf)"},
        {"lobes", "SPEC,...", "kernels of the prefiltered maps, any of fogmap kernel --list (default cosine,phong:s=1,...,phong:s=1024)"},
        {"phong", "S1,S2,...", "shorthand for --lobes cosine,phong:s=S1,phong:s=S2,..."},
        {"method", "NAME", "split (default: exact near field and bright sources, SH for the rest) or sh (SH alone)"},
        {"tolerance", "X", "per-pixel bound |out - truth| <= X (|truth| + 1e-3 mean) of the split method and the run-time basis (default 1e-3)"},
        {"energy-tolerance", "X", "energy fraction band limiting may lose: --method sh and basis/ (default 1e-3)"},
        {"lmax", "L", "cap on every band limit (default: from --tolerance and the input's resolution)"},
        {"window", "NAME", "band-limit taper: hann (default), lanczos or none"},
        {"sh-bands", "N", "SH bands in sh.json, 1..16 (default 3: 9 coefficients)"},
        {"half", "", "write 16-bit half EXRs (values beyond 65504 clamp to 65504, counted in the report)"},
        {"compression", "NAME", "EXR compression: piz (default; the run-time maps PXR24 where the bound allows, runtime.json: lobe_codec, background_codec), zip, none, ... (named, it is every run-time map's)"},
        {"colorspace", "NAME", "input colour space (default: file metadata, else scene-linear for float, sRGB for 8-bit)"},
        {"ocio-config", "FILE", "OpenColorIO config (default: $OCIO, else the bundled one)"},
        {"fix-nonfinite", "HOW", "repair NaN/Inf pixels: black or neighbors (default: refuse the input)"},
        {"keep-negative", "", "keep negative pixels (default: clamp them to 0 and count them)"},
        {"max-pixels", "N", "refuse inputs of more pixels (default 134217728 = 16384x8192)"},
        {"threads", "N", "worker threads (default: all cores); results are identical at any count"},
        {"quiet", "", "no progress and no summary", "q"},
        {"help", "", "show this help", "h"},
    };
    return spec;
}

OutputSet parse_outputs(const std::vector<std::string>& items) {
    OutputSet out;
    for (const std::string& item : items) {
        try {
            out.insert(parse_output_kind(item));
        } catch (const Error& e) {
            throw_invalid(std::string("--") + e.what());
        }
    }
    if (out.empty()) throw_invalid("--outputs: name at least one output");
    return out;
}

std::string convolve_help() {
    return "usage: fogmap convolve INPUT... -o DIR (--tsv T | --beta B --distance D) [options]\n\n"
           "Reads lat-long HDR environment maps and writes, into DIR, the map seen through fog\n"
           "(fogged.exr = e^-Tsv L + L conv PSF), its airlight, and the irradiance and a prefiltered\n"
           "map of the fogged lighting per lobe of --lobes, with sh.json and report.json. Several inputs go into one\n"
           "subfolder each, named after the input.\n\n"
           "options:\n" + format_options(convolve_options());
}

}  // namespace

int run_convolve_command(const std::vector<std::string>& args) {
    const ParsedArgs a = parse_args(args, convolve_options());
    if (a.has("help")) {
        std::cout << convolve_help();
        return kExitOk;
    }
    const auto& inputs = a.positional();
    if (inputs.empty()) throw_invalid("name at least one INPUT map (see fogmap convolve --help)");
    if (!a.value("output")) throw_invalid("-o/--output DIR is required");

    ConvolveOptions o;
    o.output_dir = *a.value("output");
    if (o.output_dir.empty()) throw_invalid("-o/--output: the folder name is empty");
    if (a.has("tsv") && (a.has("beta") || a.has("distance"))) throw_invalid("give either --tsv or --beta with --distance, not both");
    if (a.has("tsv")) {
        o.tsv = *a.number("tsv");
        if (!(o.tsv >= 0.0) || !std::isfinite(o.tsv)) throw_invalid("--tsv must be finite and >= 0");
    } else if (a.has("beta") || a.has("distance")) {
        if (!a.has("beta") || !a.has("distance")) throw_invalid("--beta and --distance go together");
        o.beta = *a.number("beta");
        o.distance = *a.number("distance");
        if (!(o.beta >= 0.0) || !std::isfinite(o.beta)) throw_invalid("--beta must be finite and >= 0");
        if (!(o.distance > 0.0) || !std::isfinite(o.distance)) throw_invalid("--distance must be finite and > 0");
        o.tsv = o.beta * o.distance;
        if (!std::isfinite(o.tsv)) throw_invalid("--beta times --distance overflows (Tsv = beta * distance must be finite)");
    } else {
        throw_invalid("give the medium: --tsv T, or --beta B --distance D");
    }
    if (auto v = a.value("psf")) {
        if (*v == "exact") o.psf = PsfModel::Exact;
        else if (*v == "npsf" || *v == "factored") o.psf = PsfModel::Factored;
        else throw_invalid("--psf: expected exact or npsf, got '" + *v + "'");
    }
    try {
        if (auto v = a.value("phase")) o.hg_g = parse_phase(*v);
    } catch (...) {
        rethrow_naming_flags(convolve_options());
    }
    if (a.has("albedo")) {
        o.albedo = *a.number("albedo");
        if (!(o.albedo >= 0.0 && o.albedo <= 1.0)) throw_invalid("--albedo must lie in [0, 1]");
    }
    if (auto v = a.value("scattering")) {
        if (*v == "single" || *v == "all" || *v == "auto") o.scattering = parse_scattering(*v);
        else throw_invalid("--scattering: expected single, all or auto, got '" + *v + "'");
    }
    if (a.has("outputs")) o.outputs = parse_outputs(a.string_list("outputs"));
    if (a.has("engine")) {
        const OutputSet engine = {OutputKind::Ibl, OutputKind::IblIrradiance, OutputKind::Dfg, OutputKind::Sh, OutputKind::Report};
        if (a.has("outputs")) o.outputs.insert(engine.begin(), engine.end());
        else o.outputs = engine;
    }
    if (auto v = a.integer("cube-size")) o.cube_size = *v;
    if (auto v = a.integer("cube-min-size")) o.cube_min_size = *v;
    if (auto v = a.integer("irradiance-cube-size")) o.irradiance_cube_size = *v;
    if (auto v = a.integer("dfg-size")) o.dfg_size = *v;
    // The parsers name their parameter (roughness_mapping, ktx_format): said as the flag.
    try {
        if (auto v = a.value("roughness-mapping")) o.roughness_mapping = parse_roughness_mapping(*v);
        if (auto v = a.value("ktx-format")) o.ktx_format = parse_ktx_format(*v);
    } catch (...) {
        rethrow_naming_flags(convolve_options());
    }
    if (a.has("phong") && a.has("lobes")) throw_invalid("give either --lobes or its shorthand --phong, not both");
    if (a.has("phong")) {
        const std::vector<double> exponents = a.number_list("phong");
        for (double s : exponents)
            if (!(s >= 0.0 && s <= 1e6)) throw_invalid("--phong: exponents must lie in [0, 1e6]");
        o.lobes = phong_lobes(exponents);
    }
    if (a.has("lobes")) {
        o.lobes = a.string_list("lobes");
        if (o.lobes.empty()) throw_invalid("--lobes: name at least one kernel");
    }
    if (auto v = a.value("tsv-range")) {
        const size_t colon = v->find(':');
        char* end_a = nullptr;
        char* end_b = nullptr;
        const std::string first = v->substr(0, colon), second = colon == std::string::npos ? "" : v->substr(colon + 1);
        const double lo = std::strtod(first.c_str(), &end_a), hi = std::strtod(second.c_str(), &end_b);
        if (colon == std::string::npos || first.empty() || second.empty() || *end_a || *end_b || !(lo > 0.0 && hi >= lo && hi <= 20.0))
            throw_invalid("--tsv-range: expected A:B with 0 < A <= B <= 20, got '" + *v + "'");
        o.tsv_range_min = lo;
        o.tsv_range_max = hi;
    }
    if (auto v = a.value("tvp-range")) {
        char* end = nullptr;
        const std::string upper = v->rfind("0:", 0) == 0 ? v->substr(2) : "";
        const double hi = upper == "inf" ? INFINITY : std::strtod(upper.c_str(), &end);
        if (upper.empty() || (upper != "inf" && *end) || !(hi > 0.0))
            throw_invalid("--tvp-range: expected 0:C with C > 0, or 0:inf, got '" + *v + "'");
        o.tvp_range_max = hi;
    }
    if (auto v = a.value("method")) {
        try {
            o.method = parse_method(*v);
        } catch (const Error& e) {
            throw_invalid(std::string("--") + e.what());
        }
    }
    // One meaning each: --tolerance is the per-pixel bound, --energy-tolerance the SH method's.
    if (o.method == Method::Sh && a.has("tolerance") && !a.has("energy-tolerance"))
        throw_invalid("--tolerance is the split method's per-pixel bound; --method sh takes --energy-tolerance X");
    if (auto v = a.number("tolerance")) {
        if (!(*v > 0.0 && *v < 1.0)) throw_invalid("--tolerance must lie in (0, 1)");
        o.tolerance = *v;
    }
    if (auto v = a.number("energy-tolerance")) {
        if (!(*v > 0.0 && *v < 1.0)) throw_invalid("--energy-tolerance must lie in (0, 1)");
        o.energy_tolerance = *v;
    }
    if (auto v = a.integer("lmax")) {
        if (*v < 0 || *v > 65535) throw_invalid("--lmax must lie in [0, 65535]");
        o.lmax = *v;
    }
    if (auto v = a.value("window")) {
        try {
            o.window = parse_window(*v);
        } catch (const Error& e) {
            throw_invalid(std::string("--window: ") + e.what());
        }
    }
    if (auto v = a.integer("sh-bands")) {
        if (*v < 1 || *v > 16) throw_invalid("--sh-bands must lie in [1, 16]");
        o.sh_bands = *v;
    }
    o.write.half = a.has("half");
    if (auto v = a.value("compression")) {
        static const std::set<std::string> known = {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"};
        if (!known.count(*v)) throw_invalid("--compression: unknown EXR compression '" + *v + "'");
        o.write.compression = *v;
    }
    o.color.colorspace = a.value("colorspace").value_or("");
    o.color.ocio_config = a.value("ocio-config").value_or("");
    if (!o.color.ocio_config.empty() && !fs::is_regular_file(o.color.ocio_config))
        throw_invalid("--ocio-config: " + o.color.ocio_config + ": no such file");
    if (auto v = a.value("fix-nonfinite")) {
        if (*v == "black") o.nonfinite = NonFinitePolicy::Black;
        else if (*v == "neighbors") o.nonfinite = NonFinitePolicy::Neighbors;
        else throw_invalid("--fix-nonfinite: expected black or neighbors, got '" + *v + "'");
    }
    o.keep_negative = a.has("keep-negative");
    if (auto v = a.number("max-pixels")) {
        if (!(*v >= 1.0 && *v <= 1e15) || *v != std::floor(*v)) throw_invalid("--max-pixels must be a whole number in [1, 1e15]");
        o.max_pixels = static_cast<size_t>(*v);
    }
    // The library names its parameters ("lobes: ...", "energy_tolerance must ..."):
    // checked here, before any work, they are said as the flags that set them.
    try {
        (void)plan_job(o);
    } catch (...) {
        rethrow_naming_flags(convolve_options(), a.has("phong") ? std::map<std::string, std::string>{{"lobes", "phong"}} : std::map<std::string, std::string>{});
    }
    apply_threads_option(a);
    const bool quiet = a.has("quiet");
    const bool show_progress = !quiet && isatty(STDERR_FILENO);

    // One subfolder per input when there are several; their names must differ.
    std::set<std::string> stems;
    for (const auto& in : inputs)
        if (inputs.size() > 1 && !stems.insert(fs::path(in).stem().string()).second)
            throw_invalid("two inputs are both named '" + fs::path(in).stem().string() + "'; their output folders would collide");

    // A batch checks every input's file and header before it writes any set,
    // so a bad third input does not leave two sets made (each set is atomic;
    // a fault found only in the pixels, such as NaN, still stops the batch there).
    if (inputs.size() > 1)
        for (const auto& in : inputs) check_image(in, o.max_pixels);

    for (const auto& in : inputs) {
        ConvolveOptions job = o;
        job.input = in;
        job.output_dir = inputs.size() > 1 ? (fs::path(o.output_dir) / fs::path(in).stem()).string() : o.output_dir;
        if (show_progress)
            job.progress = [&](const std::string& stage, double f) {
                std::fprintf(stderr, "\r%s: %-10s %3d%%", fs::path(in).filename().c_str(), stage.c_str(), static_cast<int>(std::lround(100 * f)));
                if (stage == "done") std::fputc('\n', stderr);
                std::fflush(stderr);
            };
        ConvolveResult r;
        try {
            r = run_convolve(job);
        } catch (...) {
            rethrow_naming_flags(convolve_options());
        }
        if (!quiet) {
            std::fprintf(stderr, "fogmap: %s -> %s/ (%.2f s):", in.c_str(), job.output_dir.c_str(), r.seconds_total);
            for (const auto& out : r.outputs) std::fprintf(stderr, " %s", out.file.c_str());
            if (job.outputs.count(OutputKind::Sh)) std::fprintf(stderr, " sh.json");
            if (job.outputs.count(OutputKind::Report)) std::fprintf(stderr, " report.json");
            std::fputc('\n', stderr);
        }
    }
    return kExitOk;
}

}  // namespace fogmap::cli
