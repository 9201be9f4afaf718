// fogmap: fog, mist and haze for image-based lighting (Sun et al. 2005).
#include <filesystem>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "commands.h"
#include "core/error.h"
#include "exit_codes.h"
#include "fogmap_version.h"
#include "io/output_safety.h"

namespace {

const char* kUsage =
    "usage: fogmap <command> [options]\n\n"
    "commands:\n"
    "  convolve   lat-long HDR maps to fog-convolved, attenuated and prefiltered EXRs\n"
    "  bench      speed against error on your maps and hard cases (bench.csv, bench.md, bench.svg)\n"
    "  kernel     print zonal multipliers and values of the PSF, NPSF, cosine and Phong kernels,\n"
    "             or the airlight of one point-light ray\n"
    "  brdf       the effective BRDF of a tabulated (MERL) or generated BRDF in fog\n"
    "  transfer   per-vertex PRT transfer vectors of a mesh (shadows, interreflections) for fogged SH\n\n"
    "  fogmap <command> --help   options of one command\n"
    "  fogmap --version          print the version\n";

}  // namespace

int main(int argc, char** argv) {
    // Before any thread: Ctrl-C and SIGTERM remove partial outputs, exit 130 / 143.
    fogmap::install_interrupt_cleanup("fogmap");
    std::vector<std::string> args(argv + 1, argv + argc);
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
        std::cout << kUsage;
        return args.empty() ? fogmap::cli::kExitUsage : fogmap::cli::kExitOk;
    }
    if (args[0] == "--version") {
        std::cout << "fogmap " << FOGMAP_VERSION << "\n";
        return fogmap::cli::kExitOk;
    }
    const std::string command = args[0];
    args.erase(args.begin());
    int code = fogmap::cli::kExitInternal;
    try {
        if (command == "kernel") code = fogmap::cli::run_kernel(args);
        else if (command == "convolve") code = fogmap::cli::run_convolve_command(args);
        else if (command == "bench") code = fogmap::cli::run_bench_command(args);
        else if (command == "brdf") code = fogmap::cli::run_brdf_command(args);
        else if (command == "transfer") code = fogmap::cli::run_transfer_command(args);
        else {
            std::cerr << "fogmap: unknown command '" << command << "' (see fogmap --help)\n";
            return fogmap::cli::kExitUsage;
        }
    } catch (const fogmap::Error& e) {
        std::cerr << "fogmap " << command << ": " << e.what() << "\n";
        code = fogmap::cli::exit_code_for(e.kind());
    } catch (const std::bad_alloc&) {
        // The headers were checked against the memory available; this is what is left.
        std::string inputs;
        for (const std::string& a : args)
            if (std::error_code ec; !a.empty() && a[0] != '-' && std::filesystem::is_regular_file(a, ec)) inputs += (inputs.empty() ? " " : ", ") + a;
        std::cerr << "fogmap " << command << ": out of memory" << (inputs.empty() ? "" : " working on" + inputs)
                  << ": the input or the options ask for more memory than this process can have (try a smaller map, fewer outputs, or a lower band, width or ray count)\n";
        code = fogmap::cli::kExitBadInput;
    } catch (const std::exception& e) {
        std::cerr << "fogmap " << command << ": internal error: " << e.what() << "\n";
        code = fogmap::cli::kExitInternal;
    }
    // What went to stdout (kernel's JSON, bench's tables) must have arrived whole.
    if (!fogmap::cli::flush_stdout("fogmap " + command) && code == fogmap::cli::kExitOk) code = fogmap::cli::kExitOutput;
    return code;
}
