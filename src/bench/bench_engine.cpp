#include "bench/bench_engine.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <random>

#include "core/latlong.h"
#include "core/parallel.h"
#include "engine/cube.h"
#include "engine/ibl_chain.h"
#include "io/image_io.h"
#include "pipeline/convolve.h"
#include "reference/direct_quadrature.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

double seconds_of(const std::function<void()>& run, int repeats) {
    std::vector<double> t;
    for (int i = 0; i < repeats; ++i) {
        const auto start = std::chrono::steady_clock::now();
        run();
        t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

std::string find_in_path(const std::string& name) {
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "";
    for (size_t start = 0; start <= dirs.size();) {
        const size_t end = std::min(dirs.find(':', start), dirs.size());
        const fs::path candidate = fs::path(dirs.substr(start, end - start)) / name;
        std::error_code ec;
        if (!candidate.empty() && fs::is_regular_file(candidate, ec) && access(candidate.c_str(), X_OK) == 0) return candidate.string();
        start = end + 1;
    }
    return "";
}

// The levels of fogmap's RGBA32F ibl.ktx2 (engine/ktx2.h).
std::vector<CubeLevel> read_ktx2_levels(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    const std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    uint32_t count, width;
    std::memcpy(&width, b.data() + 20, 4);
    std::memcpy(&count, b.data() + 40, 4);
    std::vector<CubeLevel> levels(count);
    for (uint32_t i = 0; i < count; ++i) {
        uint64_t at;
        std::memcpy(&at, b.data() + 80 + 24 * i, 8);
        levels[i].size = static_cast<int>(std::max<uint32_t>(1, width >> i));
        const size_t texels = static_cast<size_t>(kCubeFaces) * levels[i].size * levels[i].size;
        levels[i].rgb.resize(3 * texels);
        for (size_t t = 0; t < texels; ++t) std::memcpy(&levels[i].rgb[3 * t], b.data() + at + 16 * t, 12);
    }
    return levels;
}

// cmgen's --ibl-ld faces, m<level>_<face>.exr: the GL convention (row j at t), as fogmap's.
bool read_cmgen_level(const fs::path& dir, int level, CubeLevel& out) {
    static const char* faces[kCubeFaces] = {"px", "nx", "py", "ny", "pz", "nz"};
    out.rgb.clear();
    for (int f = 0; f < kCubeFaces; ++f) {
        auto in = OIIO::ImageInput::open((dir / ("m" + std::to_string(level) + "_" + faces[f] + ".exr")).string());
        if (!in) return false;
        const OIIO::ImageSpec& spec = in->spec();
        out.size = spec.width;
        std::vector<float> px(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
        if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data())) return false;
        for (int t = 0; t < spec.width * spec.height; ++t)
            for (int c = 0; c < 3; ++c) out.rgb.push_back(px[static_cast<size_t>(t) * spec.nchannels + std::min(c, spec.nchannels - 1)]);
    }
    return true;
}

struct Errors {
    double max = 0, p99 = 0, median = 0;
};

Errors errors_at(const CubeLevel& got, const std::vector<size_t>& texels, const std::vector<std::array<double, 3>>& truth, const double mean[3]) {
    std::vector<double> e;
    for (size_t k = 0; k < texels.size(); ++k)
        for (int c = 0; c < 3; ++c) {
            const double t = truth[k][c];
            e.push_back(std::abs(got.rgb[3 * texels[k] + c] - t) / (std::abs(t) + 1e-3 * mean[c] + 1e-30));
        }
    std::sort(e.begin(), e.end());
    return {e.back(), e[e.size() * 99 / 100], e[e.size() / 2]};
}
}  // namespace

void bench_engine(const std::vector<std::pair<std::string, Image>>& maps, const std::string& scratch, const EngineBenchOptions& o,
                  std::vector<BenchRow>& rows, std::vector<std::string>& failed, const std::function<void(const std::string&)>& say) {
    const std::string cmgen = o.cmgen.empty() ? find_in_path("cmgen") : o.cmgen;
    if (cmgen.empty()) say("engine: cmgen not found (apt install libfilament-tools): fogmap alone");
    for (const auto& [name, map] : maps) {
        const fs::path dir = fs::path(scratch) / name;
        fs::create_directories(dir);
        const std::string input = (dir / (name + ".exr")).string();
        WriteOptions plain;
        plain.compression = "zip";  // cmgen 1.9 reads no DWA, PIZ or half
        write_exr(input, map, Metadata{}, plain);
        const int size = default_cube_size(map.width);
        const int levels = chain_levels(size, std::min(16, size));

        say("engine: " + name + ": fogmap");
        ConvolveOptions c;
        c.input = input;
        c.output_dir = (dir / "fogmap").string();
        c.tsv = 0.0;  // cmgen knows no fog
        c.tolerance = o.tolerance;
        c.outputs = {OutputKind::Ibl, OutputKind::IblIrradiance, OutputKind::Dfg, OutputKind::Sh, OutputKind::Report};
        c.cube_size = size;
        c.ktx_format = KtxFormat::Rgba32f;
        ConvolveResult result;
        const double fogmap_seconds = seconds_of([&] { result = run_convolve(c); }, o.repeats);
        const std::vector<CubeLevel> ours = read_ktx2_levels(fs::path(c.output_dir) / "ibl.ktx2");

        double cmgen_seconds = 0.0;
        bool have_cmgen = false;
        if (!cmgen.empty()) {
            say("engine: " + name + ": cmgen");
            const fs::path out = dir / "cmgen";
            fs::create_directories(out);
            // The same set: the chain, the irradiance cube, SH3 and the DFG table (its own run).
            const std::string chain = cmgen + " --quiet --format=exr --size=" + std::to_string(size) + " --ibl-ld=" + out.string() + " --ibl-irradiance=" +
                                      out.string() + " --sh=3 --sh-shader --sh-output=" + (out / "sh.txt").string() + " " + input + " > /dev/null 2>&1";
            const std::string dfg = cmgen + " --quiet --size=128 --ibl-dfg=" + (out / "dfg.exr").string() + " --ibl-dfg-multiscatter " + input + " > /dev/null 2>&1";
            int rc = 0;
            cmgen_seconds = seconds_of([&] { rc |= std::system(chain.c_str()) | std::system(dfg.c_str()); }, o.repeats);
            have_cmgen = rc == 0;
            if (!have_cmgen) failed.push_back(name + ": cmgen failed: " + chain);
        }
        rows.push_back({name, "engine time", "fogmap (chain, E/pi cube, SH9, DFG)", fogmap_seconds, 0.0, 0.0, 0.0,
                        have_cmgen ? fogmap_seconds / cmgen_seconds : 0.0, have_cmgen ? "baseline: cmgen's wall time for the same set" : "no cmgen"});
        if (have_cmgen) rows.push_back({name, "engine time", "cmgen (same set)", cmgen_seconds, 0.0, 0.0, 0.0, 0.0, ""});

        double mean[3];
        sphere_mean(map, mean);
        for (int level = 1; level < levels; ++level) {
            const double r = level_roughness(level, levels, RoughnessMapping::Filament);
            const CubeLevel& mine = ours.at(level);
            // The brightest quarter of the samples by fogmap's values, the rest at random (fixed seed).
            std::vector<size_t> order(mine.rgb.size() / 3);
            for (size_t i = 0; i < order.size(); ++i) order[i] = i;
            std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return mine.rgb[3 * a] + mine.rgb[3 * a + 1] + mine.rgb[3 * a + 2] > mine.rgb[3 * b] + mine.rgb[3 * b + 1] + mine.rgb[3 * b + 2]; });
            std::vector<size_t> texels(order.begin(), order.begin() + std::min<size_t>(order.size(), o.samples / 4));
            std::mt19937 rng(1234 + level);
            while (texels.size() < std::min<size_t>(order.size(), o.samples)) texels.push_back(order[rng() % order.size()]);
            const std::vector<Vec3> dirs = cube_directions(mine.size);
            std::vector<std::array<double, 3>> truth(texels.size());
            const reference::RefKernel k = reference::ggx(r);
            parallel_for(static_cast<int>(texels.size()), [&](int i) {
                const Vec3& d = dirs[texels[i]];
                truth[i] = reference::direct_at_direction(map, k, d.x, d.y, d.z);
            });
            char setting[64];
            std::snprintf(setting, sizeof setting, "level %d (%d^2, r %.3f)", level, mine.size, r);
            const Errors e = errors_at(mine, texels, truth, mean);
            rows.push_back({name, "engine fogmap", setting, 0.0, e.median, e.max, 0.0, 0.0, std::to_string(texels.size()) + " texels", e.p99});
            bool warned = false;
            for (const std::string& w : result.warnings) warned |= w.find("level of size " + std::to_string(mine.size) + " ") != std::string::npos;
            if ((e.max > 2 * o.tolerance || e.median > o.tolerance / 10) && !warned)
                failed.push_back(name + " ibl " + setting + ": max " + std::to_string(e.max) + " median " + std::to_string(e.median) + " without a warning");
            CubeLevel theirs;
            if (have_cmgen && read_cmgen_level(dir / "cmgen" / name, level, theirs) && theirs.size == mine.size) {
                const Errors t = errors_at(theirs, texels, truth, mean);
                rows.push_back({name, "engine cmgen", setting, 0.0, t.median, t.max, 0.0, t.max > 0 ? e.max / t.max : 0.0, "baseline_ratio: fogmap's max over cmgen's", t.p99});
            }
        }
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
}

}  // namespace fogmap
