// Minimal JSON output helpers of fogmap kernel (numbers round-trip: 17 significant digits).
#pragma once
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace fogmap {

inline std::string json_number(double v) {
    if (!std::isfinite(v)) return "null";  // JSON has no Inf/NaN; never expected here
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

inline std::string json_array(const std::vector<double>& values) {
    std::string out = "[";
    for (size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + json_number(values[i]);
    return out + "]";
}

inline std::string json_string(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\', out += c;
        else if (c == '\n') out += "\\n";
        else if (static_cast<unsigned char>(c) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            out += buf;
        } else out += c;
    }
    return out + "\"";
}

}  // namespace fogmap
