// fogmap transfer: per-vertex PRT transfer vectors of a mesh (paper section
// 6.5 with Sloan et al. 2002; src/prt/transfer.h).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "args.h"
#include "commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "exit_codes.h"
#include "io/output_safety.h"
#include "prt/mesh.h"
#include "prt/transfer.h"

namespace fs = std::filesystem;

namespace fogmap::cli {
namespace {

const std::vector<OptionSpec>& transfer_options() {
    static const std::vector<OptionSpec> spec = {
        {"output", "FILE", "the transfer file to write (transfer.bin; format in man fogmap); required", "o"},
        {"bands", "N", "SH bands of the transfer vectors, 1..16 (default 6: 36 coefficients)"},
        {"bounces", "N", "interreflection bounces, 0..8 (default 0: shadows only)"},
        {"albedo", "A", "diffuse albedo of every surface, 0..1 (default 1)"},
        {"error", "X", "error target of each vertex's transfer, relative to the unshadowed norm (default 1e-3); sets the ray count"},
        {"rays", "N", "rays per vertex (instead of --error)"},
        {"ground", "", "add a ground plane under the mesh (4x its extent, 64x64 cells) that it shadows"},
        {"threads", "N", "worker threads (default: all cores); results are identical at any count"},
        {"quiet", "", "no progress and no summary", "q"},
        {"help", "", "show this help", "h"},
    };
    return spec;
}

}  // namespace

int run_transfer_command(const std::vector<std::string>& args) {
    const ParsedArgs a = parse_args(args, transfer_options());
    if (a.has("help")) {
        std::cout << "usage: fogmap transfer MESH -o transfer.bin [--bands N] [--bounces N] [--error X] [--ground]\n\n"
                     "Diffuse shadowed (and interreflected) transfer vectors per vertex, by ray casting with Embree,\n"
                     "for lighting by fogmap's fogged SH (sh.json): exit radiance = sum_lm L_lm T_lm. MESH is any\n"
                     "format assimp reads; all its meshes are merged.\n\noptions:\n"
                  << format_options(transfer_options());
        return kExitOk;
    }
    if (a.positional().size() != 1) throw_invalid("give one MESH");
    const auto out = a.value("output");
    if (!out) throw_invalid("--output FILE is required");
    TransferOptions o;
    o.bands = a.integer("bands").value_or(6);
    o.bounces = a.integer("bounces").value_or(0);
    o.albedo = a.number("albedo").value_or(1.0);
    o.error = a.number("error").value_or(1e-3);
    if (a.has("rays") && a.has("error")) throw_invalid("give --rays or --error, not both");
    o.rays = a.integer("rays").value_or(0);
    if (a.has("rays") && o.rays < 1) throw_invalid("--rays must lie in [1, 1048576]");
    apply_threads_option(a);
    const std::string input = a.positional()[0];
    if (fs::exists(*out) && fs::exists(input) && fs::equivalent(*out, input)) throw_invalid(*out + ": the input would be overwritten");
    output_file_target(*out);  // a folder, device or FIFO is refused before the work, not after
    std::vector<std::string> mesh_warnings;
    TriangleMesh mesh = load_mesh(input, &mesh_warnings);
    for (const std::string& w : mesh_warnings) std::fprintf(stderr, "fogmap transfer: warning: %s\n", w.c_str());
    if (a.has("ground")) {
        Vec3 lo, hi;
        mesh_bounds(mesh, lo, hi);
        const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
        mesh.append(ground_plane(0.5 * (lo.x + hi.x), 0.5 * (lo.z + hi.z), lo.y, 4 * extent, 64));
    }
    const bool quiet = a.has("quiet");
    // Progress: what the job is, up front; then a line rewritten on a
    // terminal (at most 10 times a second), else a line per tenth (logs).
    const bool tty = isatty(STDERR_FILENO);
    if (!quiet) {
        const int rays = o.rays > 0 ? o.rays : rays_for_error(o.bands, o.error);
        const double total = static_cast<double>(mesh.positions.size()) * rays * (o.bounces + 1);
        std::fprintf(stderr, "fogmap transfer: %zu vertices x %d rays x %d pass%s = %.3g rays\n", mesh.positions.size(), rays, o.bounces + 1,
                     o.bounces ? "es" : "", total);
    }
    if (!quiet)
        set_work_progress([tty, last = std::string(), tenth = -1, shown = std::chrono::steady_clock::time_point()](const std::string& what, double f) mutable {
            if (tty) {
                const auto now = std::chrono::steady_clock::now();
                if (f < 1.0 && now - shown < std::chrono::milliseconds(100)) return;
                shown = now;
                return void(std::fprintf(stderr, "\rfogmap transfer: %-16s %5.1f%%", what.c_str(), 100 * f));
            }
            const int t = static_cast<int>(10 * f);
            if (what != last) last = what, tenth = -1;
            if (t > tenth) tenth = t, std::fprintf(stderr, "fogmap transfer: %s %d%%\n", what.c_str(), 10 * t);
        });
    Transfer t;
    try {
        t = compute_transfer(mesh, o);
    } catch (...) {
        rethrow_naming_flags(transfer_options());
    }
    set_work_progress(nullptr);
    if (!quiet && tty) std::fputc('\n', stderr);
    write_transfer(*out, mesh, t);
    if (!quiet)
        std::fprintf(stderr, "fogmap transfer: %s -> %s: %zu vertices, %zu triangles, %d bands, %d bounces, %d rays a vertex, %.1f s (%.2f Mrays/s)\n",
                     input.c_str(), out->c_str(), mesh.positions.size(), mesh.triangles(), t.bands, t.bounces, t.rays, t.seconds,
                     t.rays_cast / std::max(t.seconds, 1e-9) / 1e6);
    return kExitOk;
}

}  // namespace fogmap::cli
