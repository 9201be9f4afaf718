#include "engine/ibl_chain.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "core/cpu_time.h"
#include "core/error.h"
#include "core/parallel.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
// GGX lobes are made from roughness 0.01 (alpha 1e-4) up; level 1 of any
// chain is far above that (Filament's 5 levels: 0.134; 12 levels: 0.047).
constexpr double kMinLevelRoughness = 0.01;

bool power_of_two(int n) { return n > 0 && (n & (n - 1)) == 0; }
}  // namespace

RoughnessMapping parse_roughness_mapping(const std::string& name) {
    if (name == "filament") return RoughnessMapping::Filament;
    if (name == "linear") return RoughnessMapping::Linear;
    throw_invalid("roughness_mapping: expected filament or linear, got '" + name + "'");
}

const char* to_string(RoughnessMapping mapping) { return mapping == RoughnessMapping::Filament ? "filament" : "linear"; }

double level_roughness(int level, int levels, RoughnessMapping mapping) {
    if (levels <= 1 || level <= 0) return 0.0;
    const double x = std::min(1.0, static_cast<double>(level) / (levels - 1));
    return mapping == RoughnessMapping::Linear ? x : 1.0 - std::sqrt(1.0 - x);  // inverse of x = r (2 - r)
}

int default_cube_size(int input_width) {
    const double quarter = std::max(1.0, input_width / 4.0);
    const int size = 1 << static_cast<int>(std::lround(std::log2(quarter)));
    return std::clamp(size, 16, 2048);
}

int chain_levels(int base, int smallest) {
    if (!power_of_two(base) || !power_of_two(smallest) || smallest > base) throw_invalid("cube sizes: the base and smallest sizes must be powers of two, smallest <= base");
    int n = 1;
    for (int s = base; s > smallest; s /= 2) ++n;
    return n;
}

CubeLevel cube_footprint_mean(const Image& map, int size) {
    CubeLevel level;
    level.size = size;
    level.rgb.assign(static_cast<size_t>(kCubeFaces) * size * size * 3, 0.0f);
    const LatLongGrid grid{map.width, map.height};
    auto pixel_of = [&](const Vec3& d, int& x, int& y) {
        const double lon = std::atan2(d.x, d.z), lat = std::asin(std::clamp(d.y, -1.0, 1.0));
        x = std::clamp(static_cast<int>(std::floor((kPi - lon) * map.width / (2.0 * kPi))), 0, map.width - 1);
        y = std::clamp(static_cast<int>(std::floor((kPi / 2 - lat) * map.height / kPi)), 0, map.height - 1);
    };
    // The bright pixels (suns: luminance above 30 times the mean) are
    // scattered, 16 x 16 parts of each to the texels their centres fall in,
    // so their energy is kept exactly; the rest is gathered.
    double mean[3];
    sphere_mean(map, mean);
    const double threshold = 30.0 * luminance(mean[0], mean[1], mean[2]);
    std::vector<char> bright(map.pixels(), 0);
    for (size_t p = 0; p < map.pixels(); ++p)
        bright[p] = threshold > 0.0 && luminance(map.rgb[3 * p], map.rgb[3 * p + 1], map.rgb[3 * p + 2]) > threshold;

    // Gather: k x k points per texel weighted by their solid angle, k enough
    // that a point is at most a third of an input pixel across (a face-centre
    // texel spans 2 / size radians, an input pixel pi / H).
    const int k = std::clamp(static_cast<int>(std::ceil(3.0 * (2.0 / size) / (kPi / map.height))), 2, 64);
    parallel_for(kCubeFaces * size, [&](int row) {
        const int face = row / size, j = row % size;
        for (int i = 0; i < size; ++i) {
            double sum[3] = {0, 0, 0}, weight = 0.0;
            for (int b = 0; b < k; ++b)
                for (int a = 0; a < k; ++a) {
                    const double sc = 2.0 * (i + (a + 0.5) / k) / size - 1.0, tc = 2.0 * (j + (b + 0.5) / k) / size - 1.0;
                    const double w = std::pow(1.0 + sc * sc + tc * tc, -1.5);  // d omega / d(sc) d(tc)
                    int x, y;
                    pixel_of(cube_face_direction(face, sc, tc), x, y);
                    const size_t p = static_cast<size_t>(y) * map.width + x;
                    weight += w;
                    if (bright[p]) continue;
                    for (int c = 0; c < 3; ++c) sum[c] += w * map.rgb[3 * p + c];
                }
            float* o = level.rgb.data() + 3 * ((static_cast<size_t>(face) * size + j) * size + i);
            for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(sum[c] / weight);
        }
    });
    // Scatter: each part's energy L d omega into its texel, over the texel's solid angle.
    constexpr int kParts = 16;
    for (size_t p = 0; p < map.pixels(); ++p) {
        if (!bright[p]) continue;
        const int x = static_cast<int>(p % map.width), y = static_cast<int>(p / map.width);
        const Cell cell = pixel_cell(grid, x, y);
        const double part = (cell.u1 - cell.u0) * (cell.lon1 - cell.lon0) / (kParts * kParts);
        for (int b = 0; b < kParts; ++b)
            for (int a = 0; a < kParts; ++a) {
                const Vec3 d = cell_point(cell.u0 + (b + 0.5) * (cell.u1 - cell.u0) / kParts, cell.lon0 + (a + 0.5) * (cell.lon1 - cell.lon0) / kParts);
                int face;
                double sc, tc;
                cube_face_of(d, face, sc, tc);
                const int i = std::clamp(static_cast<int>(std::floor(0.5 * (sc + 1.0) * size)), 0, size - 1);
                const int j = std::clamp(static_cast<int>(std::floor(0.5 * (tc + 1.0) * size)), 0, size - 1);
                float* o = level.rgb.data() + 3 * ((static_cast<size_t>(face) * size + j) * size + i);
                const double omega = cube_texel_solid_angle(i, j, size);
                for (int c = 0; c < 3; ++c) o[c] += static_cast<float>(map.rgb[3 * p + c] * part / omega);
            }
    }
    return level;
}

std::vector<IblLevel> make_ibl_chain(const Image& map, const IblChainOptions& o, const Progress& progress) {
    const int levels = chain_levels(o.base_size, o.smallest_size);
    std::vector<IblLevel> chain(levels);
    for (int i = 0; i < levels; ++i) {
        const auto t = std::chrono::steady_clock::now();
        const int size = o.base_size >> i;
        IblLevel& level = chain[i];
        level.roughness = level_roughness(i, levels, o.mapping);
        auto stage = [&](const std::string&, double f) { report(progress, "cube", (i + f) / levels); };
        if (i == 0) {
            level.cube = cube_footprint_mean(map, size);
            level.filter.method = "footprint";
        } else {
            const ZonalKernel lobe = ggx_kernel(std::max(level.roughness, kMinLevelRoughness));
            level.filter = filter_at_directions(map, lobe, cube_directions(size), o.tolerance, o.cap, stage);
            level.cube.size = size;
            level.cube.rgb = std::move(level.filter.rgb);
            level.filter.rgb.clear();
        }
        level.seconds = seconds_since(t);
    }
    report(progress, "cube", 1.0);
    return chain;
}

IblLevel make_irradiance_cube(const Image& map, int size, double tolerance, int cap, const Progress& progress) {
    const auto t = std::chrono::steady_clock::now();
    IblLevel level;
    const ZonalKernel lobe = scaled_kernel(cosine_kernel(), 1.0 / kPi, "cosine-over-pi", {});
    level.filter = filter_at_directions(map, lobe, cube_directions(size), tolerance, cap, progress);
    level.cube.size = size;
    level.cube.rgb = std::move(level.filter.rgb);
    level.filter.rgb.clear();
    level.seconds = seconds_since(t);
    return level;
}

}  // namespace fogmap
