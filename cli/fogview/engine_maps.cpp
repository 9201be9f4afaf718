#include "engine_maps.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "engine/cube.h"

namespace fs = std::filesystem;
using fogmap::Error;

namespace fogview {
namespace {

fogmap::Ktx2Texture read_ktx2_file(const fs::path& path, const std::string& made_by) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(Error::Kind::UnreadableInput, path.string() + ": no such file (made by fogmap convolve MAP -o DIR " + made_by + ")");
    const std::vector<uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    return fogmap::read_ktx2(bytes, path.string());
}

// Bilinear texel lookup in one face of `size` at face coordinates s, t in
// [0, 1], clamped to the face's texel centres.
void face_bilinear(const std::vector<float>& level, int size, int face, double s, double t, double rgb[3]) {
    const double x = std::clamp(s * size - 0.5, 0.0, size - 1.0), y = std::clamp(t * size - 0.5, 0.0, size - 1.0);
    const int x0 = std::min(static_cast<int>(x), size - 1), y0 = std::min(static_cast<int>(y), size - 1);
    const int x1 = std::min(x0 + 1, size - 1), y1 = std::min(y0 + 1, size - 1);
    const double fx = x - x0, fy = y - y0;
    auto at = [&](int i, int j, int c) { return level[4 * ((static_cast<size_t>(face) * size + j) * size + i) + c]; };
    for (int c = 0; c < 3; ++c)
        rgb[c] = (1 - fy) * ((1 - fx) * at(x0, y0, c) + fx * at(x1, y0, c)) + fy * ((1 - fx) * at(x0, y1, c) + fx * at(x1, y1, c));
}

}  // namespace

EngineMaps load_engine_maps(const std::string& dir) {
    EngineMaps m;
    m.chain = read_ktx2_file(fs::path(dir) / "ibl.ktx2", "--outputs ibl or --engine");
    if (m.chain.faces != 6 || m.chain.channels != 4) throw Error(Error::Kind::BadInput, (fs::path(dir) / "ibl.ktx2").string() + ": not an RGBA cube map");
    std::istringstream roughness(m.chain.value("fogmap:roughness"));
    for (double r; roughness >> r;) m.roughness.push_back(r);
    if (m.roughness.size() != m.chain.levels.size())
        throw Error(Error::Kind::BadInput, (fs::path(dir) / "ibl.ktx2").string() + ": fogmap:roughness does not give one roughness per level");
    m.mapping = fogmap::parse_roughness_mapping(m.chain.value("fogmap:roughness_mapping").empty() ? "filament" : m.chain.value("fogmap:roughness_mapping"));
    m.tsv = std::atof(m.chain.value("fogmap:tsv").c_str());
    m.dfg = read_ktx2_file(fs::path(dir) / "dfg.ktx2", "--outputs dfg or --engine");
    if (m.dfg.faces != 1 || m.dfg.channels != 2) throw Error(Error::Kind::BadInput, (fs::path(dir) / "dfg.ktx2").string() + ": not a 2-channel table");
    if (fs::exists(fs::path(dir) / "ibl_irradiance.ktx2")) m.irradiance = read_ktx2_file(fs::path(dir) / "ibl_irradiance.ktx2", "--outputs ibl-irradiance");
    if (std::ifstream js(fs::path(dir) / "sh.json"); js) {
        try {
            const auto json = nlohmann::json::parse(js);
            if (json.contains("filament_prescaled"))
                for (const auto& t : json.at("filament_prescaled")) m.sh.push_back({t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()});
        } catch (const nlohmann::json::exception& e) {
            throw Error(Error::Kind::BadInput, (fs::path(dir) / "sh.json").string() + ": " + e.what());
        }
    }
    if (std::ifstream rj(fs::path(dir) / "ibl_runtime.json"); rj) {
        const fs::path json_path = fs::path(dir) / "ibl_runtime.json";
        EngineMaps::Runtime r;
        try {
            const auto json = nlohmann::json::parse(rj);
            fogmap::RuntimeBasis& b = r.basis;
            b.options.tsv_min = json.at("tsv_range").at(0).get<double>(), b.options.tsv_max = json.at("tsv_range").at(1).get<double>();
            b.rank = json.at("rank").get<int>();
            b.depth_columns = 0;  // the background column alone
            for (const auto& row : json.at("coefficients")) {
                const std::vector<double> c = row.get<std::vector<double>>();
                if (c.size() != static_cast<size_t>(b.rank)) throw Error(Error::Kind::BadInput, json_path.string() + ": a row of coefficients is not rank long");
                b.table.insert(b.table.end(), c.begin(), c.end());
                ++b.rows;
            }
            if (b.rank < 1 || b.rows < 2 || json.at("maps").size() != static_cast<size_t>(b.rank) + 1)
                throw Error(Error::Kind::BadInput, json_path.string() + ": rows or maps do not add up");
            for (const auto& map : json.at("maps")) {
                r.chains.push_back(read_ktx2_file(fs::path(dir) / map.at("file").get<std::string>(), "--outputs ibl-runtime"));
                std::vector<std::array<double, 3>> sh;
                for (const auto& t : map.at("filament_prescaled_sh")) sh.push_back({t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()});
                if (sh.size() != 9) throw Error(Error::Kind::BadInput, json_path.string() + ": a map's SH9 is not 9 coefficients");
                r.sh.push_back(sh);
                const fogmap::Ktx2Texture& c = r.chains.back();
                if (c.size != r.chains.front().size || c.levels.size() != r.chains.front().levels.size() || c.faces != 6 || c.channels != 4)
                    throw Error(Error::Kind::BadInput, json_path.string() + ": its chains differ in size or levels");
            }
        } catch (const nlohmann::json::exception& e) {
            throw Error(Error::Kind::BadInput, json_path.string() + ": " + e.what());
        }
        m.runtime = std::move(r);
    }
    if (!m.irradiance && m.sh.size() != 9)
        throw Error(Error::Kind::UnreadableInput, dir + ": neither ibl_irradiance.ktx2 nor sh.json's filament_prescaled for the diffuse spheres (fogmap convolve --engine)");
    return m;
}

double roughness_lod(const EngineMaps& maps, double r) {
    const double levels = static_cast<double>(maps.chain.levels.size()) - 1.0;
    r = std::clamp(r, 0.0, 1.0);
    return levels * (maps.mapping == fogmap::RoughnessMapping::Filament ? r * (2.0 - r) : r);
}

void cube_lookup(const fogmap::Ktx2Texture& cube, const double d[3], double lod, double rgb[3]) {
    int face = 0;
    double sc = 0, tc = 0;
    fogmap::cube_face_of({d[0], d[1], d[2]}, face, sc, tc);
    const double s = 0.5 * (sc + 1.0), t = 0.5 * (tc + 1.0);
    const int top = static_cast<int>(cube.levels.size()) - 1;
    lod = std::clamp(lod, 0.0, static_cast<double>(top));
    const int l0 = std::min(static_cast<int>(lod), top), l1 = std::min(l0 + 1, top);
    const double f = lod - l0;
    double a[3], b[3];
    face_bilinear(cube.levels[l0], std::max(1, cube.size >> l0), face, s, t, a);
    face_bilinear(cube.levels[l1], std::max(1, cube.size >> l1), face, s, t, b);
    for (int c = 0; c < 3; ++c) rgb[c] = (1 - f) * a[c] + f * b[c];
}

void dfg_lookup(const EngineMaps& maps, double n_dot_v, double roughness, double ab[2]) {
    const int n = maps.dfg.size;
    const std::vector<float>& t = maps.dfg.levels.front();
    const double x = std::clamp(n_dot_v * n - 0.5, 0.0, n - 1.0), y = std::clamp(roughness * n - 0.5, 0.0, n - 1.0);
    const int x0 = std::min(static_cast<int>(x), n - 1), y0 = std::min(static_cast<int>(y), n - 1), x1 = std::min(x0 + 1, n - 1), y1 = std::min(y0 + 1, n - 1);
    const double fx = x - x0, fy = y - y0;
    for (int c = 0; c < 2; ++c) {
        auto at = [&](int i, int j) { return t[2 * (static_cast<size_t>(j) * n + i) + c]; };
        ab[c] = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
    }
}

std::vector<std::array<double, 3>> sh9_at(const EngineMaps& maps, double tsv) {
    if (tsv < 0.0 || !maps.runtime) return maps.sh;
    const std::vector<double> w = maps.runtime->basis.background_weights(tsv);
    std::vector<std::array<double, 3>> sh(9, {0, 0, 0});
    for (size_t m = 0; m < w.size(); ++m)
        for (int i = 0; i < 9; ++i)
            for (int c = 0; c < 3; ++c) sh[i][c] += w[m] * maps.runtime->sh[m][i][c];
    return sh;
}

void sh_irradiance_over_pi(const EngineMaps& maps, const double n[3], double rgb[3], double tsv) {
    const double x = n[0], y = n[1], z = n[2];
    const double basis[9] = {1, y, z, x, y * x, y * z, 3 * z * z - 1, z * x, x * x - y * y};
    const std::vector<std::array<double, 3>> sh = sh9_at(maps, tsv);
    for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (int i = 0; i < 9; ++i) sum += sh[i][c] * basis[i];
        rgb[c] = std::max(sum, 0.0);
    }
}

void split_sum_specular(const EngineMaps& maps, const double n[3], const double v[3], double roughness, double f0, double rgb[3], double tsv) {
    const double nv = n[0] * v[0] + n[1] * v[1] + n[2] * v[2];
    const double r[3] = {2 * nv * n[0] - v[0], 2 * nv * n[1] - v[1], 2 * nv * n[2] - v[2]};
    double prefiltered[3] = {0, 0, 0}, ab[2];
    if (tsv >= 0.0 && maps.runtime) {
        const std::vector<double> w = maps.runtime->basis.background_weights(tsv);
        for (size_t m = 0; m < w.size(); ++m) {
            double one[3];
            cube_lookup(maps.runtime->chains[m], r, roughness_lod(maps, roughness), one);
            for (int c = 0; c < 3; ++c) prefiltered[c] += w[m] * one[c];
        }
    } else {
        cube_lookup(maps.chain, r, roughness_lod(maps, roughness), prefiltered);
    }
    dfg_lookup(maps, std::clamp(nv, 0.0, 1.0), roughness, ab);
    for (int c = 0; c < 3; ++c) rgb[c] = prefiltered[c] * (f0 * ab[0] + ab[1]);
}

}  // namespace fogview
