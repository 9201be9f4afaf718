// Reading and writing small test images with OpenImageIO.
#pragma once
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <string>

#include "core/latlong.h"
#include "io/image_io.h"
#include "sh/latlong_sh.h"

namespace fogmap::test {

// Float RGB of any image file (the first three channels).
inline Image read_rgb(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << path;
    Image img;
    if (!in) return img;
    img.width = in->spec().width;
    img.height = in->spec().height;
    img.rgb.resize(img.pixels() * 3);
    in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, img.rgb.data());
    return img;
}

// Writes `image` as a float RGB file (OpenImageIO, not the library's writer);
// false if it cannot.
inline bool write_rgb(const std::string& path, const Image& image) {
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::FLOAT);
    return out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::FLOAT, image.rgb.data()) && out->close();
}

// `image` box-filtered by `factor`: each factor x factor block's mean.
inline Image box_filtered(const Image& image, int factor) { return block_means(image, factor); }

// Writes a grey float EXR whose pixel (x, y) is f(direction of its centre).
template <class F>
std::string write_latlong(const std::filesystem::path& dir, const std::string& name, int w, int h, F f) {
    std::vector<float> px(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Vec3 d = latlong_centre(x, y, w, h);
            const double xyz[3] = {d.x, d.y, d.z};
            const float v = static_cast<float>(f(xyz));
            for (int c = 0; c < 3; ++c) px[3 * (static_cast<size_t>(y) * w + x) + c] = v;
        }
    const std::string path = (dir / name).string();
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::FLOAT);
    EXPECT_TRUE(out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::FLOAT, px.data()) && out->close());
    return path;
}

}  // namespace fogmap::test
