// The fogmap subcommands. Each takes the arguments after its name and
// returns an exit code (exit_codes.h); errors are thrown as fogmap::Error.
#pragma once
#include <string>
#include <vector>

namespace fogmap::cli {
int run_kernel(const std::vector<std::string>& args);
std::string kernel_help();
int run_convolve_command(const std::vector<std::string>& args);
std::string convolve_help();
int run_bench_command(const std::vector<std::string>& args);
std::string bench_help();
}  // namespace fogmap::cli
