#include "pipeline/runtime_output.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace fs = std::filesystem;

namespace fogmap {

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
        b.options.tolerance = number(j.at("tolerance"), "tolerance");
        b.options.min_angle = number(j.at("min_angle"), "min_angle");
        b.rank = j.at("rank").get<int>();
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
            if (static_cast<int>(f.basis.size()) != b.rank) throw bad("maps." + stem + " does not list rank basis maps");
            out.maps[stem] = f;
        }
        if (!out.maps.count("background")) throw bad("maps has no background");
        return out;
    } catch (const nlohmann::json::exception& e) {
        throw bad(std::string("missing or mistyped field: ") + e.what());
    }
}

}  // namespace fogmap
