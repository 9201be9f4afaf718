// fogmap bench: speed against error (see src/bench/bench.h).
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "args.h"
#include "commands.h"
#include "core/error.h"
#include "core/psf.h"
#include "exit_codes.h"
#include "io/image_io.h"
#include "io/output_safety.h"
#include "bench/bench.h"

namespace fogmap::cli {
namespace {

const std::vector<OptionSpec>& bench_options() {
    static const std::vector<OptionSpec> spec = {
        {"output", "DIR", "folder for bench.csv, bench.md and bench.svg; required", "o"},
        {"quick", "", "small maps and settings, under a minute; exits 7 if a claim fails"},
        {"repeats", "N", "timing runs per measurement, median reported (default 5, 3 with --quick)"},
        {"no-bundled", "", "leave out the bundled sample map"},
        {"tolerance", "X", "the per-pixel bound of the convolve and runtime sections' runs (default 1e-3, convolve's)"},
        {"phase", "NAME", "convolve: the medium's phase, isotropic (default) or hg:g=G, in the runs and their direct quadrature"},
        {"sections", "LIST", "comma list of sh,io,point,psf,runtime,convolve,scale,engine,orders (default all; scale, runtime, engine and orders are left out of --quick)"},
        {"cmgen", "PATH", "engine: Filament's cmgen to run side by side (default: cmgen in PATH, if any)"},
        {"engine-samples", "N", "engine: texels per level held to the direct quadrature (default 64)"},
        {"scale-widths", "LIST", "widths of the scale section's whole runs, of the first map resampled (default 2048,8192)"},
        {"quiet", "", "no progress on stderr", "q"},
        {"help", "", "show this help", "h"},
    };
    return spec;
}

std::string bench_help() {
    return "usage: fogmap bench [INPUT...] [--quick] -o DIR\n\n"
           "Measures speed against error on the given maps, the bundled one and synthetic hard cases\n"
           "(a one-pixel sun of 1e5 on black, a white furnace, a sharp bright horizon, a 16x8 map and,\n"
           "without --quick, an 8192x4096 one):\n"
           "the airlight over band limits, windows and PSF models against a direct quadrature of the\n"
           "exact PSF; prefiltered maps against their full-band versions; SH stages against libsharp\n"
           "called directly and I/O against plain OpenImageIO; point-light formulations and F tables;\n"
           "the whole convolve job, split against --method sh, every output per pixel against a direct\n"
           "quadrature (Tsv 0 and 0.5), and its time, compute over I/O and peak memory at 2048 and 8192 wide;\n"
           "the engine set (GGX chain, E/pi cube, SH9, DFG) beside Filament's cmgen, texels against a direct quadrature.\n"
           "Writes bench.csv, bench.md and bench.svg into DIR and prints the recommendations.\n\n"
           "options:\n" + format_options(bench_options());
}

}  // namespace

int run_bench_command(const std::vector<std::string>& args) {
    const ParsedArgs a = parse_args(args, bench_options());
    if (a.has("help")) {
        std::cout << bench_help();
        return kExitOk;
    }
    if (!a.value("output")) throw_invalid("-o/--output DIR is required");
    BenchOptions o;
    o.inputs = a.positional();
    o.output_dir = *a.value("output");
    if (o.output_dir.empty()) throw_invalid("-o/--output: the folder name is empty");
    prepare_output_folder(o.output_dir);  // before minutes of measuring, not after
    o.quick = a.has("quick");
    o.repeats = a.integer("repeats").value_or(o.quick ? 3 : 5);
    if (o.repeats < 1 || o.repeats > 1000) throw_invalid("--repeats must lie in [1, 1000]");
    o.verbose = !a.has("quiet");
    o.tolerance = a.number("tolerance").value_or(1e-3);
    try {
        if (auto v = a.value("phase")) o.hg_g = parse_phase(*v);
    } catch (...) {
        rethrow_naming_flags(bench_options());
    }
    if (!(o.tolerance > 0 && o.tolerance < 1)) throw_invalid("--tolerance must lie in (0, 1)");
    for (const std::string& s : a.string_list("sections")) {
        if (!bench_sections().count(s)) throw_invalid("--sections: unknown section '" + s + "' (expected sh, io, point, psf, runtime, convolve, scale, engine, orders)");
        o.sections.insert(s);
    }
    if (a.has("scale-widths")) {
        o.scale_widths.clear();
        for (double w : a.number_list("scale-widths")) {
            if (!(w >= 16 && w <= 65536 && w == std::floor(w) && static_cast<long>(w) % 2 == 0)) {
                char text[32];
                std::snprintf(text, sizeof text, "%g", w);
                throw_invalid(std::string("--scale-widths: ") + text + " is not an even width in [16, 65536]");
            }
            o.scale_widths.push_back(static_cast<int>(w));
        }
    }
    o.cmgen = a.value("cmgen").value_or("");
    o.engine_samples = a.integer("engine-samples").value_or(64);
    if (o.engine_samples < 4 || o.engine_samples > 100000) throw_invalid("--engine-samples must lie in [4, 100000]");
    std::error_code ec;
    o.executable = std::filesystem::read_symlink("/proc/self/exe", ec).string();
    if (!a.has("no-bundled")) {
        const std::string data = data_dir();
        o.bundled = data.empty() ? "" : data + "/city.exr";
    }
    const BenchResult r = run_bench(o);
    const auto cut = r.markdown.find("## All measurements");
    std::cout << r.markdown.substr(0, cut);
    std::cout << "## Baselines (same process)\n\n";
    for (const auto& row : r.rows)
        if (row.baseline_ratio > 0)
        {
            // A ratio of errors (no time of its own) or of times.
            if (row.seconds > 0)
                std::printf("- %s, %s (%s): %.3g s, %.3gx %s\n", row.map.c_str(), row.family.c_str(), row.setting.c_str(), row.seconds, row.baseline_ratio, row.note.c_str());
            else
                std::printf("- %s, %s (%s): %.3gx %s\n", row.map.c_str(), row.family.c_str(), row.setting.c_str(), row.baseline_ratio, row.note.c_str());
        }
    std::cout << "\nAll rows: " << o.output_dir << "/bench.md, bench.csv; plot: " << o.output_dir << "/bench.svg\n";
    if (!r.failed_checks.empty()) {
        for (const auto& f : r.failed_checks) std::cerr << "fogmap bench: check failed: " << f << "\n";
        return 7;
    }
    return kExitOk;
}

}  // namespace fogmap::cli
