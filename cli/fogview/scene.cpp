#include "scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "sh/latlong_sh.h"
#include "sh/sh_transform.h"

namespace fs = std::filesystem;
using fogmap::Error;

namespace fogview {
namespace {

std::vector<Rgb> sh_of(const fogmap::Image& map, int bands) {
    std::vector<Rgb> out(static_cast<size_t>(bands) * bands);
    for (int c = 0; c < 3; ++c) {
        const std::vector<double> r = fogmap::real_sh(fogmap::analyse_channel(map, c, bands - 1), bands);
        for (size_t j = 0; j < out.size(); ++j) out[j][c] = r[j];
    }
    return out;
}

}  // namespace

Scene load_scene(const std::string& transfer_file, const std::string& folder, const EnvironmentMaps& maps) {
    Scene s;
    std::ifstream probe(transfer_file, std::ios::binary);
    char magic[8] = {};
    probe.read(magic, 8);
    if (probe && std::string(magic, 7) == "FOGPRT1") {
        fogmap::read_transfer(transfer_file, s.mesh, s.transfer);
    } else {
        // A mesh itself: its transfer is made now, on a ground plane, as
        // `fogmap transfer MESH --ground --error 3e-3` would (4096 rays a vertex).
        s.mesh = fogmap::load_mesh(transfer_file);
        fogmap::Vec3 lo, hi;
        fogmap::mesh_bounds(s.mesh, lo, hi);
        s.mesh.append(fogmap::ground_plane(0.5 * (lo.x + hi.x), 0.5 * (lo.z + hi.z), lo.y, 4 * std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}), 64));
        fogmap::TransferOptions o;
        o.error = 3e-3;
        std::fprintf(stderr, "fogview: %s is a mesh: making its transfer (fogmap transfer MESH --ground -o FILE saves it)\n", transfer_file.c_str());
        s.transfer = fogmap::compute_transfer(s.mesh, o);
    }
    s.bands = s.transfer.bands;
    if (maps.has_runtime()) {
        const std::vector<fogmap::Image>& background = maps.runtime.front();  // {L, B_0, ...}
        s.bands = std::min(s.bands, fogmap::max_exact_band(background.front().height) + 1);
        s.sh_L = sh_of(background.front(), s.bands);
        for (size_t k = 1; k < background.size(); ++k) s.sh_B.push_back(sh_of(background[k], s.bands));
        return s;
    }
    const fs::path sh_path = fs::path(folder) / "sh.json";
    std::ifstream in(sh_path);
    if (!in) throw Error(Error::Kind::UnreadableInput, sh_path.string() + ": scene mode needs runtime/ or sh.json (fogmap convolve --outputs ...,runtime or ...,sh)");
    try {
        const auto j = nlohmann::json::parse(in);
        s.sh_fixed_tsv = j.at("tsv").get<double>();
        const int bands = j.at("bands").get<int>();
        s.bands = std::min(s.bands, bands);
        for (int i = 0; i < s.bands * s.bands; ++i) {
            const auto& v = j.at("fogged").at(i);
            s.sh_fixed.push_back({v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>()});
        }
    } catch (const nlohmann::json::exception& e) {
        throw Error(Error::Kind::BadInput, sh_path.string() + ": " + e.what());
    }
    if (maps.has_rank1()) s.sh_L = sh_of(maps.rank1.front().front(), s.bands);  // basis/L.exr: clear day
    return s;
}

std::vector<Rgb> scene_lighting(const Scene& s, const EnvironmentMaps& maps, double tsv, bool clear) {
    if (clear) return s.sh_L.empty() ? s.sh_fixed : s.sh_L;
    if (s.sh_B.empty()) return s.sh_fixed;
    const std::vector<double> w = maps.runtime_table->basis.background_weights(tsv);
    std::vector<Rgb> out(s.sh_L.size());
    for (size_t j = 0; j < out.size(); ++j)
        for (int c = 0; c < 3; ++c) {
            double v = w[0] * s.sh_L[j][c];
            for (size_t k = 0; k < s.sh_B.size(); ++k) v += w[1 + k] * s.sh_B[k][j][c];
            out[j][c] = v;
        }
    return out;
}

std::vector<float> vertex_radiance(const Scene& s, const std::vector<Rgb>& lighting) {
    const size_t nv = s.mesh.positions.size();
    const int k = s.transfer.bands * s.transfer.bands, used = s.bands * s.bands;
    std::vector<float> out(nv * 3);
    for (size_t v = 0; v < nv; ++v)
        for (int c = 0; c < 3; ++c) {
            double sum = 0;
            for (int j = 0; j < used; ++j) sum += lighting[j][c] * s.transfer.coefficients[v * k + j];
            out[3 * v + c] = static_cast<float>(std::max(sum, 0.0));  // a radiance; SH ringing may dip below 0
        }
    return out;
}

}  // namespace fogview
