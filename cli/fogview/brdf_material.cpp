#include "brdf_material.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/error.h"
#include "core/latlong.h"
#include "io/brdf_io.h"
#include "pipeline/effective_brdf.h"

namespace fs = std::filesystem;
using fogmap::Error;

namespace fogview {

BrdfMaterial load_brdf_material(const std::string& dir) {
    const fs::path json_path = fs::path(dir) / "brdf.json";
    std::ifstream in(json_path);
    if (!in) throw Error(Error::Kind::UnreadableInput, json_path.string() + ": cannot open (is " + dir + " a fogmap brdf output folder?)");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        throw Error(Error::Kind::UnreadableInput, json_path.string() + ": not JSON: " + e.what());
    }
    BrdfMaterial m;
    auto add = [&](const fs::path& file, double expected_tsp) {
        int count = 0;
        double tsp = -1;
        const fogmap::Image stacked = fogmap::read_slices_exr(file.string(), count, tsp);
        if (m.theta_o_count && count != m.theta_o_count) throw Error(Error::Kind::BadInput, file.string() + ": another theta_o count than slices.exr");
        if (std::abs(tsp - expected_tsp) > 1e-6 * std::max(1.0, expected_tsp)) throw Error(Error::Kind::BadInput, file.string() + ": its Tsp is not brdf.json's");
        const fogmap::BrdfSlices s = fogmap::unstack_slices(stacked, count, file.string());
        m.theta_o_count = count, m.width = stacked.width, m.height = stacked.height / count;
        const double scale = tsp > 0 ? 1.0 / (tsp * std::exp(-tsp)) : 1.0;
        for (fogmap::Image slice : s.slices) {
            for (float& v : slice.rgb) v = static_cast<float>(v * scale);
            m.layers.push_back(std::move(slice));
        }
    };
    try {
        add(fs::path(dir) / j.at("slices").get<std::string>(), 0.0);
        for (const auto& e : j.at("effective")) {
            m.tsp.push_back(e.at("tsp").get<double>());
            add(fs::path(dir) / e.at("file").get<std::string>(), m.tsp.back());
        }
    } catch (const nlohmann::json::exception& e) {
        throw Error(Error::Kind::BadInput, json_path.string() + ": missing or mistyped field: " + e.what());
    }
    if (m.tsp.empty() || m.tsp.size() > 16 || !std::is_sorted(m.tsp.begin(), m.tsp.end()))
        throw Error(Error::Kind::BadInput, json_path.string() + ": needs 1 to 16 effective BRDFs in ascending Tsp");
    return m;
}

void brdf_material_radiance(const BrdfMaterial& m, double theta_o, const double l[3], double tsp, double i0_over_d2, double rgb[3]) {
    constexpr double kPi = std::numbers::pi;
    // The slice map's direction: +Y the normal (local z), +Z the outgoing azimuth (local x), +X local y.
    const double dx = l[1], dy = l[2], dz = l[0];
    const double u = (kPi - std::atan2(dx, dz)) / (2 * kPi), v = (0.5 * kPi - std::asin(std::clamp(dy, -1.0, 1.0))) / kPi;
    const double jf = std::clamp(theta_o / (kPi / 2) * m.theta_o_count - 0.5, 0.0, m.theta_o_count - 1.0);
    const int j0 = std::min(static_cast<int>(jf), m.theta_o_count - 2);
    const double fj = jf - j0;
    auto slice = [&](int group, int c) {
        return (1 - fj) * fogmap::sample_bilinear(m.layers[group * m.theta_o_count + j0], u, v, c) + fj * fogmap::sample_bilinear(m.layers[group * m.theta_o_count + j0 + 1], u, v, c);
    };
    // ln Tsp between nodes, held beyond them.
    const int n = static_cast<int>(m.tsp.size());
    int i0 = 0;
    double ft = 0;
    const double lt = std::log(std::max(tsp, 1e-30));
    if (n > 1 && lt > std::log(m.tsp.front())) {
        i0 = n - 2;
        for (int i = 0; i + 1 < n; ++i)
            if (lt <= std::log(m.tsp[i + 1])) {
                i0 = i;
                break;
            }
        ft = std::clamp((lt - std::log(m.tsp[i0])) / (std::log(m.tsp[i0 + 1]) - std::log(m.tsp[i0])), 0.0, 1.0);
    }
    const int i1 = std::min(i0 + 1, n - 1);
    for (int c = 0; c < 3; ++c) {
        const double eff = tsp * std::exp(-tsp) * ((1 - ft) * slice(1 + i0, c) + ft * slice(1 + i1, c));
        rgb[c] = i0_over_d2 * (std::exp(-tsp) * slice(0, c) + eff);
    }
}

}  // namespace fogview
