// The fogmap subcommands. Each takes the arguments after its name and
// returns an exit code (exit_codes.h); errors are thrown as fogmap::Error.
#pragma once
#include <string>
#include <vector>

namespace fogmap::cli {
int run_kernel(const std::vector<std::string>& args);
int run_convolve_command(const std::vector<std::string>& args);
int run_bench_command(const std::vector<std::string>& args);
int run_brdf_command(const std::vector<std::string>& args);
int run_transfer_command(const std::vector<std::string>& args);
}  // namespace fogmap::cli
