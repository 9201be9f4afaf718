// fogmap brdf: the effective BRDF of a tabulated BRDF in fog (paper section
// 6.3, eq. 23-24; src/pipeline/effective_brdf.h).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "args.h"
#include "commands.h"
#include "core/brdf.h"
#include "core/error.h"
#include "core/progress.h"
#include "exit_codes.h"
#include "io/brdf_io.h"
#include "io/image_io.h"
#include "io/output_safety.h"
#include "pipeline/effective_brdf.h"

namespace fs = std::filesystem;

namespace fogmap::cli {
namespace {

const std::vector<OptionSpec>& brdf_options() {
    static const std::vector<OptionSpec> spec = {
        {"output", "DIR", "output folder (created if missing); required", "o"},
        {"tsp", "T1,T2,...", "optical distances source-surface, each in (0, 80] (default 0.1,0.2,0.5,1,2,5,10)"},
        {"theta-o", "N", "outgoing polar angles, at (j + 0.5) / N * 90 degrees (default 32)"},
        {"width", "W", "slice grid W x W/2 over incident directions, even, 16..2048 (default 256: 1.4 degrees)"},
        {"save-table", "FILE", "also write the input table as FILE (.binary MERL or .exr), e.g. a generated one"},
        {"threads", "N", "worker threads (default: all cores); results are identical at any count"},
        {"quiet", "", "no progress and no summary", "q"},
        {"help", "", "show this help", "h"},
    };
    return spec;
}

std::string help() {
    return "usage: fogmap brdf INPUT -o DIR [--tsp T1,T2,...] [--theta-o N] [--width W]\n\n"
           "The effective BRDF of an isotropic tabulated BRDF in fog (paper section 6.3, eq. 23-24).\n"
           "INPUT is a MERL .binary, a fogmap BRDF .exr (180x8100 RGB), or a generator:\n"
           "  lambert:kd=K            Lambertian, fr = K\n"
           "  phong:kd=K,ks=K,n=N     Lambertian plus Phong as eq. 18 (fr cos = ks cos^n)\n"
           "  ggx:kd=K,f0=F,alpha=A   Lambertian plus a GGX microfacet lobe (one value, or R/G/B)\n"
           "DIR gets slices.exr (S = f cos theta_i per outgoing angle, the direct light's), one\n"
           "effective_tT.exr per Tsp (S_eff = S conv PSF(Tsp), the airlight's) and brdf.json:\n"
           "  L(w_o) = I0 / Dsp^2 (e^-Tsp S(w_s) + S_eff(w_s))\n\n"
           "options:\n" + format_options(brdf_options());
}

std::array<double, 3> rgb_value(const std::string& flag, const std::string& text) {
    std::array<double, 3> v{};
    std::stringstream ss(text);
    std::string item;
    int n = 0;
    while (std::getline(ss, item, '/') && n < 3) v[n++] = parse_number(flag, item);
    if (n == 1) v[1] = v[2] = v[0];
    else if (n != 3) throw_invalid(flag + ": expected one value or R/G/B");
    return v;
}

// A generator spec, or "" if `text` names a file.
bool generated(const std::string& text, TabulatedBrdf& out) {
    const auto colon = text.find(':');
    const std::string name = text.substr(0, colon);
    if (colon == std::string::npos || (name != "lambert" && name != "phong" && name != "ggx")) return false;
    std::map<std::string, std::string> params;
    std::stringstream ss(text.substr(colon + 1));
    std::string item;
    while (std::getline(ss, item, ',')) {
        const auto eq = item.find('=');
        if (eq == std::string::npos) throw_invalid(text + ": expected NAME=VALUE, got '" + item + "'");
        params[item.substr(0, eq)] = item.substr(eq + 1);
    }
    auto take = [&](const std::string& key, const std::string& fallback) {
        const auto it = params.find(key);
        const std::string v = it == params.end() ? fallback : it->second;
        if (it != params.end()) params.erase(it);
        return v;
    };
    auto non_negative = [&](const std::string& key, std::array<double, 3> v) {
        for (double x : v)
            if (!(x >= 0) || !std::isfinite(x)) throw_invalid(text + ": " + key + " must be finite and >= 0");
        return v;
    };
    if (name == "lambert") {
        out = lambertian_brdf(non_negative("kd", rgb_value(name + " kd", take("kd", "0.5")))[0]);
    } else if (name == "phong") {
        const double kd = non_negative("kd", rgb_value("phong kd", take("kd", "0.5")))[0], ks = non_negative("ks", rgb_value("phong ks", take("ks", "0.5")))[0],
                     n = non_negative("n", rgb_value("phong n", take("n", "20")))[0];
        out = phong_brdf(kd, ks, n);
    } else {
        const auto kd = non_negative("kd", rgb_value("ggx kd", take("kd", "0.05"))), f0 = non_negative("f0", rgb_value("ggx f0", take("f0", "0.9")));
        const double alpha = rgb_value("ggx alpha", take("alpha", "0.2"))[0];
        if (!(alpha >= 1e-3 && alpha <= 1)) throw_invalid(text + ": alpha must lie in [0.001, 1]");
        out = ggx_brdf(kd, f0, alpha);
    }
    if (!params.empty()) throw_invalid(text + ": unknown parameter '" + params.begin()->first + "'");
    validate_brdf(out, text);  // kd=1e300 and the like: finite, but beyond what the slices can hold
    return true;
}

std::string tsp_name(double tsp) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "effective_t%g.exr", tsp);
    return buf;
}

}  // namespace

int run_brdf_command(const std::vector<std::string>& args) {
    const ParsedArgs a = parse_args(args, brdf_options());
    if (a.has("help")) return std::cout << help(), kExitOk;
    if (a.positional().size() != 1) throw_invalid("give one INPUT (a .binary, a .exr or a generator such as ggx:alpha=0.2); see --help");
    const auto out_dir = a.value("output");
    if (!out_dir) throw_invalid("--output DIR is required");
    std::vector<double> tsps = a.has("tsp") ? a.number_list("tsp") : std::vector<double>{0.1, 0.2, 0.5, 1, 2, 5, 10};
    for (double t : tsps)
        if (!(t > 0) || !std::isfinite(t) || t > 80) throw_invalid("--tsp: each value must lie in (0, 80] (beyond, e^-Tsp is below the float range of the EXR files)");
    std::sort(tsps.begin(), tsps.end());
    tsps.erase(std::unique(tsps.begin(), tsps.end()), tsps.end());
    const int theta_o = a.integer("theta-o").value_or(32);
    if (theta_o < 2 || theta_o > 90) throw_invalid("--theta-o must lie in [2, 90]");
    const int width = a.integer("width").value_or(256);
    if (width < 16 || width > 2048 || width % 2) throw_invalid("--width must be even and lie in [16, 2048]");
    apply_threads_option(a);
    const bool quiet = a.has("quiet");
    const std::string input = a.positional()[0];

    const auto t0 = std::chrono::steady_clock::now();
    TabulatedBrdf brdf;
    const bool is_generated = generated(input, brdf);
    if (!is_generated) brdf = read_brdf(input);
    const fs::path dir(*out_dir);
    if (auto save = a.value("save-table")) output_file_target(*save);  // a folder, device or FIFO is refused before the work
    for (const fs::path& p : {dir / "slices.exr", dir / "brdf.json"})
        if (!is_generated && fs::exists(p) && fs::equivalent(p, input)) throw_invalid(input + ": the input would be overwritten by the output");
    prepare_output_folder(dir);
    if (!quiet && isatty(STDERR_FILENO))
        set_work_progress([](const std::string& what, double f) { std::fprintf(stderr, "\rfogmap brdf: %-16s %3d%%", what.c_str(), static_cast<int>(std::lround(100 * f))); });

    const BrdfSlices slices = brdf_slices(brdf, theta_o, width);
    std::vector<std::string> warnings;
    if (const std::string resolution = slice_resolution_warning(slices); !resolution.empty()) warnings.push_back(resolution);
    if (brdf.unmeasured_bins)
        warnings.push_back(input + ": " + std::to_string(brdf.unmeasured_bins) + " of " + std::to_string(TabulatedBrdf::kBins) +
                           " bins are marked unmeasured (negative) and were read as 0");
    for (const std::string& w : warnings) std::fprintf(stderr, "fogmap brdf: warning: %s\n", w.c_str());
    std::vector<BrdfSlices> effective;
    for (size_t i = 0; i < tsps.size(); ++i) {
        if (!quiet && !isatty(STDERR_FILENO)) std::fprintf(stderr, "fogmap brdf: Tsp %g (%zu of %zu)\n", tsps[i], i + 1, tsps.size());
        effective.push_back(effective_slices(slices, tsps[i]));
    }
    if (!quiet && isatty(STDERR_FILENO)) std::fputc('\n', stderr);
    set_work_progress(nullptr);
    const double compute = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    // Everything is made; now the files, each written whole and renamed into place.
    std::vector<fs::path> written;
    try {
        if (auto save = a.value("save-table")) {
            if (!is_generated && fs::exists(*save) && fs::equivalent(*save, input)) throw_invalid("--save-table: " + *save + " is the input");
            write_brdf(*save, brdf);
            written.emplace_back(*save);
        }
        write_slices_exr((dir / "slices.exr").string(), stack_slices(slices), theta_o, 0.0);
        written.push_back(dir / "slices.exr");
        nlohmann::ordered_json files = nlohmann::ordered_json::array();
        for (size_t i = 0; i < tsps.size(); ++i) {
            write_slices_exr((dir / tsp_name(tsps[i])).string(), stack_slices(effective[i]), theta_o, tsps[i]);
            written.push_back(dir / tsp_name(tsps[i]));
            files.push_back({{"tsp", tsps[i]}, {"file", tsp_name(tsps[i])}});
        }
        nlohmann::ordered_json j;
        j["input"] = input;
        j["formula"] = "L(w_o) = I0 / Dsp^2 (e^-Tsp S(w_s; theta_o) + S_eff(w_s; theta_o)), S = f cos(theta_i), S_eff = S conv PSF(Tsp) (eq. 24)";
        j["layout"] = "slice j (theta_o = (j + 0.5) / theta_o_count * 90 degrees) in rows j H .. (j + 1) H - 1 of a W x H theta_o_count image, H = W / 2; "
                      "each slice a lat-long map over incident directions whose up (+Y) is the normal and whose longitude 0 (+Z) is the outgoing azimuth";
        j["theta_o_count"] = theta_o;
        j["width"] = width;
        j["slices"] = "slices.exr";
        j["effective"] = files;
        j["unmeasured_bins"] = brdf.unmeasured_bins;
        j["warnings"] = warnings;  // no timings here: identical runs write identical files
        write_text_file((dir / "brdf.json").string(), j.dump(1) + "\n");
        written.push_back(dir / "brdf.json");
    } catch (...) {
        for (const fs::path& p : written) {
            std::error_code ec;
            fs::remove(p, ec);
        }
        throw;
    }
    // A folder holds one set: effective BRDFs of an earlier run at other Tsp go.
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        const bool effective = name.rfind("effective_t", 0) == 0 && it->path().extension() == ".exr";
        if (std::error_code e; effective && it->is_regular_file(e) && std::find(written.begin(), written.end(), dir / name) == written.end()) fs::remove(it->path(), e);
    }
    if (!quiet)
        std::fprintf(stderr, "fogmap brdf: %s -> %s (%.2f s): slices.exr and %zu effective BRDFs, %d outgoing angles on %dx%d\n", input.c_str(), dir.c_str(),
                     compute, tsps.size(), theta_o, width, width / 2);
    return kExitOk;
}

}  // namespace fogmap::cli
