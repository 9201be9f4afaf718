// The one image type of the library: interleaved float RGB, row-major, top
// row first. The numerics see only this; reading and writing live in io/.
#pragma once
#include <cstddef>
#include <vector>

namespace fogmap {

struct Image {
    int width = 0, height = 0;
    std::vector<float> rgb;
    size_t pixels() const { return static_cast<size_t>(width) * height; }
};

// Rec. 709 luminance of linear RGB (what "bright" means for a pixel).
inline double luminance(double r, double g, double b) { return 0.2126 * r + 0.7152 * g + 0.0722 * b; }

}  // namespace fogmap
