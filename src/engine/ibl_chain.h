// The split-sum environment of real-time engines (docs/design.md section 17):
// a cube map whose mip level i holds the map filtered by the GGX lobe of
// roughness r_i, level 0 the map itself (each texel the map's mean over
// its footprint), and the irradiance E / pi as a small cube.
#pragma once
#include <string>
#include <vector>

#include "core/image.h"
#include "core/progress.h"
#include "engine/cube.h"
#include "engine/direction_filter.h"

namespace fogmap {

// Mip level i of N <-> perceptual roughness r (level 0: r = 0, the mirror).
//   filament: i / (N - 1) = r (2 - r)  (Filament's perceptualRoughnessToLod)
//   linear:   i / (N - 1) = r          (the glTF IBL sampler, three.js's PMREM-free path)
enum class RoughnessMapping { Filament, Linear };
RoughnessMapping parse_roughness_mapping(const std::string& name);  // "filament" | "linear"
const char* to_string(RoughnessMapping mapping);
double level_roughness(int level, int levels, RoughnessMapping mapping);

// The base size an input deserves: the power of two nearest a quarter of
// its width (a face spans a quarter turn), 16 to 2048.
int default_cube_size(int input_width);
// Levels from `base` halving down to `smallest` (both powers of two).
int chain_levels(int base, int smallest);

struct IblLevel {
    CubeLevel cube;
    double roughness = 0.0;
    DirectionFilterResult filter;  // what made it (level 0: method "footprint")
    double seconds = 0.0;
};

struct IblChainOptions {
    int base_size = 256;
    int smallest_size = 16;
    RoughnessMapping mapping = RoughnessMapping::Filament;
    double tolerance = 1e-3;
    int cap = 0;  // the map's SH band
};

// Progress: stage "cube", over the levels.
std::vector<IblLevel> make_ibl_chain(const Image& map, const IblChainOptions& options, const Progress& progress = {});

// Level 0: each texel the mean of the map over its footprint on the
// sphere, by k x k sample points weighted by their solid angle, k enough
// that a sample is at most a third of an input pixel across; the bright
// pixels (above 30 times the mean luminance) scattered instead, in 16 x 16
// parts, so that a sun keeps its energy exactly.
CubeLevel cube_footprint_mean(const Image& map, int size);

// The irradiance over pi (the radiance a white Lambertian surface reflects),
// E(n) / pi = (1/pi) integral L max(n . omega, 0) d omega, on a size^2 cube.
IblLevel make_irradiance_cube(const Image& map, int size, double tolerance, int cap, const Progress& progress = {});

}  // namespace fogmap
