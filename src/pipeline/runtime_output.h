// Reading back what `fogmap convolve --outputs runtime` wrote: runtime.json's
// table and the file names of each filter's maps, for a viewer or an engine's
// asset step (the GLSL in README.md evaluates the same formulas).
#pragma once
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/runtime_basis.h"

namespace fogmap {

struct RuntimeFilterFiles {
    std::string L;                   // X[L], relative to the output folder
    std::vector<std::string> basis;  // X[B_k], k = 0..rank-1
};

struct RuntimeOutput {
    RuntimeBasis basis;              // axes, rank, the coefficient table and the fit's errors
    double map_error = 0.0;          // the basis maps' own split error (runtime.json)
    std::string lobe_codec = "piz", background_codec = "piz";  // how the filters are stored (runtime.json)
    // "background", "irradiance", "specular_sNNNN": the filter's maps.
    std::map<std::string, RuntimeFilterFiles> maps;
};

// Reads DIR/runtime.json. Throws fogmap::Error naming the file: UnreadableInput
// when it is missing or not JSON, BadInput when its table does not add up
// (sizes against rank, rows and columns; non-finite numbers).
RuntimeOutput read_runtime_output(const std::string& dir);

// How the maps are stored: the codec of every filter but the background
// and the background's, and what their rounding adds to the bound's X
// where they combine (lobes: 0 lossless, PXR24 2^-16 max(1,
// column_amplification); the background: its maps' rounding and
// coefficients.exr's through the whole basis's amplification).
struct RuntimeStorage {
    std::string lobe_codec = "piz", background_codec = "piz";
    double lobe_rounding = 0.0, background_rounding = 0.0;
};

// What runtime.json holds, as the convolve job writes it: the basis, the
// worst error estimate of its maps (and whether each met the bound), how
// the lobes' maps are stored, and each filter's files in the order given
// ("background" among them).
std::string runtime_json_text(const RuntimeBasis& basis, double map_error, bool maps_met, const RuntimeStorage& storage,
                              const std::vector<std::pair<std::string, RuntimeFilterFiles>>& maps);

}  // namespace fogmap
