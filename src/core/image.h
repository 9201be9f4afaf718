// The one image type of the library: interleaved float RGB, row-major, top
// row first. The numerics see only this; reading and writing live in io/.
#pragma once
#include <cstddef>
#include <vector>

#include "core/buffer.h"

namespace fogmap {

struct Image {
    int width = 0, height = 0;
    PixelBuffer rgb;  // large maps on huge pages (core/buffer.h)
    size_t pixels() const { return static_cast<size_t>(width) * height; }
};

// Each pixel as a factor x factor block: the same function on the sphere
// for a map read as constant over each pixel (a finer grid of the same
// lat-long cells). With an odd factor the centre of each block is the
// centre of the pixel it came from.
inline Image replicate_pixels(const Image& image, int factor) {
    Image out{image.width * factor, image.height * factor, PixelBuffer(image.rgb.size() * factor * factor)};
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 3; ++c)
                out.rgb[3 * (static_cast<size_t>(y) * out.width + x) + c] = image.rgb[3 * (static_cast<size_t>(y / factor) * image.width + x / factor) + c];
    return out;
}

// The mean of each factor x factor block (rows and columns past the last
// whole block are left out): the map at a coarser grid.
inline Image block_means(const Image& image, int factor) {
    Image out{image.width / factor, image.height / factor, {}};
    out.rgb.assign(out.pixels() * 3, 0.0f);
    for (int y = 0; y < out.height * factor; ++y)
        for (int x = 0; x < out.width * factor; ++x)
            for (int c = 0; c < 3; ++c)
                out.rgb[3 * (static_cast<size_t>(y / factor) * out.width + x / factor) + c] +=
                    image.rgb[3 * (static_cast<size_t>(y) * image.width + x) + c] / static_cast<float>(factor * factor);
    return out;
}

// The centre pixel of each odd factor x factor block: a map evaluated on a
// replicated grid, read back at the original pixels' centres.
inline Image block_centres(const Image& image, int factor) {
    Image out{image.width / factor, image.height / factor, {}};
    out.rgb.resize(out.pixels() * 3);
    const int mid = factor / 2;
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 3; ++c)
                out.rgb[3 * (static_cast<size_t>(y) * out.width + x) + c] =
                    image.rgb[3 * (static_cast<size_t>(y * factor + mid) * image.width + x * factor + mid) + c];
    return out;
}

// Rec. 709 luminance of linear RGB (what "bright" means for a pixel).
inline double luminance(double r, double g, double b) { return 0.2126 * r + 0.7152 * g + 0.0722 * b; }

}  // namespace fogmap
