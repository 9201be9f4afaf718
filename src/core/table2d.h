// Bilinear lookup of a node-aligned 2D table, as a GPU texture with
// clamp-to-edge and texel centres at the nodes samples it.
#pragma once
#include <algorithm>
#include <vector>

namespace fogmap {

// `table` is row-major with `rows` x `cols` samples; (x, y) in [0, 1] map to
// row x (rows - 1) and column y (cols - 1). Coordinates outside clamp.
inline double bilinear_lookup(const std::vector<float>& table, int rows, int cols, double x, double y) {
    const double fx = std::clamp(x, 0.0, 1.0) * (rows - 1), fy = std::clamp(y, 0.0, 1.0) * (cols - 1);
    const int i = std::min(static_cast<int>(fx), rows - 2), j = std::min(static_cast<int>(fy), cols - 2);
    const double ax = fx - i, ay = fy - j;
    auto at = [&](int a, int b) { return static_cast<double>(table[static_cast<size_t>(a) * cols + b]); };
    return (1 - ax) * ((1 - ay) * at(i, j) + ay * at(i, j + 1)) + ax * ((1 - ay) * at(i + 1, j) + ay * at(i + 1, j + 1));
}

}  // namespace fogmap
