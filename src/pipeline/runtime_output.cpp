#include "pipeline/runtime_output.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace fs = std::filesystem;

namespace fogmap {

std::string runtime_json_text(const RuntimeBasis& basis, double map_error, bool maps_met, const RuntimeStorage& storage,
                              const std::vector<std::pair<std::string, RuntimeFilterFiles>>& maps) {
    using Json = nlohmann::ordered_json;
    auto number_or_inf = [](double v) { return std::isinf(v) ? Json("inf") : Json(v); };
    const int cols = basis.depth_columns + 1;
    Json kernels = Json::array();
    for (int k = 0; k < basis.rank; ++k) kernels.push_back({{"tsv", basis.tsv_k[k]}, {"tvp", number_or_inf(basis.tvp_k[k])}});
    Json table = Json::array();
    for (int i = 0; i < basis.rows; ++i) {
        Json row = Json::array();
        for (int j = 0; j < cols; ++j)
            row.push_back(std::vector<double>(basis.table.begin() + (static_cast<long>(i) * cols + j) * basis.rank,
                                              basis.table.begin() + (static_cast<long>(i) * cols + j + 1) * basis.rank));
        table.push_back(row);
    }
    Json files = Json::object();
    for (const auto& [stem, f] : maps) files[stem] = {{"L", f.L}, {"basis", f.basis}};
    Json j;
    j["formula"] = {
        {"fogged", "X_fogged(Tsv) = e^-Tsv X[L] + Tsv e^-Tsv sum_(k < column_rank) c_k(Tsv, inf) X[B_k]"},
        {"airlight", "La_env(Tsv, Tvp) = min(Tvp, Tsv) e^-Tsv sum_k c_k(Tsv, Tvp) X[B_k]; an object at depth Tvp is e^-Tvp L_surface + La_env"},
        {"rows", "row = (r(Tsv) - r(tsv_min)) / (r(tsv_max) - r(tsv_min)) (rows - 1), r(T) = ln T + T, Tsv clamped to the range; Catmull-Rom across rows (a row past either end is extrapolated linearly: 2 c_0 - c_1)"},
        {"columns", "d = min(Tvp / Tsv, 1 - eps); column = (depth_scale d - ln(1 - d)) / depth_max (depth_columns - 1), linear across columns; Tvp = inf is column depth_columns"}};
    j["tsv_range"] = {basis.options.tsv_min, basis.options.tsv_max};
    j["hg_g"] = basis.options.hg_g;  // the medium's phase (0: isotropic)
    j["tvp_max"] = number_or_inf(basis.options.tvp_max);
    j["tolerance"] = basis.options.tolerance;
    j["min_angle"] = basis.options.min_angle;
    j["rank"] = basis.rank;
    // Members 0..column_rank-1 alone carry Tvp = inf (their coefficients
    // beyond are 0 there): every filter but the background lists those maps only.
    j["column_rank"] = basis.column_rank;
    j["max_error"] = basis.max_error;
    // The coefficients' cancellation, through which the maps' and table's
    // rounding goes (background_rounding, lobe_rounding).
    j["amplification"] = basis.amplification;
    // Met only if the kernels' fit (with the lobes' rounding) and every basis map are within the bound.
    const bool lobes_met = basis.column_error + storage.lobe_rounding <= basis.options.tolerance;
    const bool background_met = basis.max_error + storage.background_rounding <= basis.options.tolerance;
    j["met"] = basis.met && maps_met && lobes_met && background_met;
    j["kernels_met"] = basis.met;
    // The background column (Tvp = inf), which every filter but the background takes alone.
    j["column_error"] = basis.column_error;
    j["column_amplification"] = basis.column_amplification;
    j["lobe_codec"] = storage.lobe_codec;
    j["lobe_rounding"] = storage.lobe_rounding;
    j["lobe_error"] = basis.column_error + storage.lobe_rounding;
    j["background_codec"] = storage.background_codec;
    j["background_rounding"] = storage.background_rounding;
    j["background_error"] = basis.max_error + storage.background_rounding;
    j["error_by_rank"] = basis.error_by_rank;
    j["rank1_npsf_error"] = basis.rank1_npsf_error;
    j["map_error"] = map_error;
    j["rows"] = basis.rows;
    j["depth_columns"] = basis.depth_columns;
    j["eps"] = basis.eps;
    j["depth_scale"] = basis.depth_scale;
    j["depth_max"] = basis.depth_max;
    j["kernels"] = kernels;
    j["maps"] = files;
    j["coefficients_exr"] = "runtime/coefficients.exr";
    j["coefficients"] = table;
    return j.dump(1) + "\n";
}

RuntimeOutput read_runtime_output(const std::string& dir) {
    const std::string path = (fs::path(dir) / "runtime.json").string();
    std::ifstream in(path);
    if (!in) throw Error(Error::Kind::UnreadableInput, path + ": cannot open");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        throw Error(Error::Kind::UnreadableInput, path + ": not JSON: " + e.what());
    }
    auto bad = [&](const std::string& why) { return Error(Error::Kind::BadInput, path + ": " + why); };
    try {
        RuntimeOutput out;
        RuntimeBasis& b = out.basis;
        auto number = [&](const nlohmann::json& v, const char* what) -> double {
            if (v.is_string() && v.get<std::string>() == "inf") return HUGE_VAL;
            const double x = v.get<double>();
            if (!std::isfinite(x)) throw bad(std::string(what) + " is not finite");
            return x;
        };
        b.options.tsv_min = number(j.at("tsv_range").at(0), "tsv_range");
        b.options.tsv_max = number(j.at("tsv_range").at(1), "tsv_range");
        b.options.tvp_max = number(j.at("tvp_max"), "tvp_max");
        if (j.contains("hg_g")) b.options.hg_g = number(j.at("hg_g"), "hg_g");  // files before the phase: isotropic
        b.options.tolerance = number(j.at("tolerance"), "tolerance");
        b.options.min_angle = number(j.at("min_angle"), "min_angle");
        b.rank = j.at("rank").get<int>();
        b.column_rank = j.contains("column_rank") ? j.at("column_rank").get<int>() : b.rank;  // files before it: every filter at full rank
        if (b.column_rank < 1 || b.column_rank > b.rank) throw bad("column_rank is out of range");
        b.rows = j.at("rows").get<int>();
        b.depth_columns = j.at("depth_columns").get<int>();
        b.eps = number(j.at("eps"), "eps");
        b.depth_scale = number(j.at("depth_scale"), "depth_scale");
        b.depth_max = number(j.at("depth_max"), "depth_max");
        b.max_error = number(j.at("max_error"), "max_error");
        b.met = j.at("met").get<bool>();
        b.rank1_npsf_error = number(j.at("rank1_npsf_error"), "rank1_npsf_error");
        for (const auto& e : j.at("error_by_rank")) b.error_by_rank.push_back(number(e, "error_by_rank"));
        out.map_error = number(j.at("map_error"), "map_error");
        if (j.contains("lobe_codec")) out.lobe_codec = j.at("lobe_codec").get<std::string>();
        if (j.contains("background_codec")) out.background_codec = j.at("background_codec").get<std::string>();
        if (b.rank < 1 || b.rows < 1 || b.depth_columns < 2 || !(b.options.tsv_min > 0) || !(b.options.tsv_max >= b.options.tsv_min) || !(b.depth_max > 0))
            throw bad("rank, rows, depth_columns or the axes are out of range");
        for (const auto& k : j.at("kernels")) {
            b.tsv_k.push_back(number(k.at("tsv"), "kernels"));
            b.tvp_k.push_back(number(k.at("tvp"), "kernels"));
        }
        const auto& table = j.at("coefficients");
        if (static_cast<int>(b.tsv_k.size()) != b.rank || static_cast<int>(table.size()) != b.rows) throw bad("kernels or coefficient rows do not match rank and rows");
        for (const auto& row : table) {
            if (static_cast<int>(row.size()) != b.depth_columns + 1) throw bad("a coefficient row does not have depth_columns + 1 columns");
            for (const auto& node : row) {
                if (static_cast<int>(node.size()) != b.rank) throw bad("a coefficient node does not have rank values");
                for (const auto& c : node) b.table.push_back(number(c, "a coefficient"));
            }
        }
        for (const auto& [stem, files] : j.at("maps").items()) {
            RuntimeFilterFiles f;
            f.L = files.at("L").get<std::string>();
            for (const auto& name : files.at("basis")) f.basis.push_back(name.get<std::string>());
            const int listed = stem == "background" ? b.rank : b.column_rank;
            if (static_cast<int>(f.basis.size()) != listed)
                throw bad("maps." + stem + " does not list " + (stem == "background" ? "rank" : "column_rank") + " basis maps");
            out.maps[stem] = f;
        }
        if (!out.maps.count("background")) throw bad("maps has no background");
        return out;
    } catch (const nlohmann::json::exception& e) {
        throw bad(std::string("missing or mistyped field: ") + e.what());
    }
}

}  // namespace fogmap
