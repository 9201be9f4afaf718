// The maps of the accuracy suites (tests/test_split.cpp, test_engine_accuracy.cpp)
// and their error statistics relative to the per-pixel bound.
#pragma once
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/latlong.h"
#include "image_files.h"

namespace fogmap::test {

// A w x w/2 map of pixel values from a function of direction, sub-sampled
// 8x8 so that a sun smaller than a pixel gives its covered fraction.
template <class F>
Image make_map(int w, F radiance) {
    constexpr double kPi = std::numbers::pi;
    const int h = w / 2;
    Image im{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3)};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double sum = 0;
            for (int i = 0; i < 8; ++i)
                for (int j = 0; j < 8; ++j) {
                    const double lon = kPi - 2 * kPi * (x + (j + 0.5) / 8) / w, lat = kPi / 2 - kPi * (y + (i + 0.5) / 8) / h;
                    sum += radiance(direction(lon, lat));
                }
            for (int c = 0; c < 3; ++c) im.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = static_cast<float>(sum / 64 * (c == 2 ? 1.2 : c == 0 ? 0.9 : 1.0));
        }
    return im;
}

// The hard cases at w x w/2: a one-pixel sun of 1e5 on black, a 0.5 degree
// disc sun of 3e4 over a sky gradient and a dark ground, a sharp horizon,
// and the sample map `city` box-filtered.
inline std::map<std::string, Image> accuracy_maps(int w, const std::string& city_file) {
    constexpr double kPi = std::numbers::pi;
    const int h = w / 2;
    std::map<std::string, Image> maps;
    const Vec3 sun = direction(0.7, 0.12);  // a low sun
    Image one{w, h, PixelBuffer(static_cast<size_t>(w) * h * 3, 0.0f)};
    for (int c = 0; c < 3; ++c) one.rgb[3 * (static_cast<size_t>(h * 20 / 64) * w + w * 45 / 128) + c] = 1e5f;
    maps["one-pixel-sun"] = one;
    maps["disc-sun"] = make_map(w, [&](const Vec3& d) {
        const double sky = d.y > 0 ? 0.3 + 0.7 * d.y : 0.02;
        return sky + (angle_between(d, sun) < 0.25 * kPi / 180 ? 3e4 : 0.0);
    });
    maps["horizon"] = make_map(w, [](const Vec3& d) { return d.y > 0 ? 1.0 : 0.03; });
    const Image city = read_rgb(city_file);
    maps["city"] = box_filtered(city, city.width / w);
    return maps;
}

struct Stats {
    double max = 0, p99 = 0, median = 0;
};

inline Stats stats_of(std::vector<double> e) {
    std::sort(e.begin(), e.end());
    if (e.empty()) return {};
    return {e.back(), e[e.size() * 99 / 100], e[e.size() / 2]};
}

// The mean of each channel over the sphere.
inline void latlong_mean(const Image& image, double mean[3]) {
    constexpr double kPi = std::numbers::pi;
    mean[0] = mean[1] = mean[2] = 0.0;
    const LatLongGrid g{image.width, image.height};
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            for (int c = 0; c < 3; ++c) mean[c] += image.rgb[3 * (static_cast<size_t>(y) * image.width + x) + c] * g.cell_solid_angle(y) / (4 * kPi);
}

// Errors relative to the bound |truth| + 1e-3 mean(truth), per pixel and channel.
inline Stats compare(const Image& got, const Image& truth) {
    EXPECT_EQ(got.width, truth.width);
    EXPECT_EQ(got.height, truth.height);
    double mean[3];
    latlong_mean(truth, mean);
    std::vector<double> e;
    for (size_t i = 0; i < truth.rgb.size() && i < got.rgb.size(); ++i)
        e.push_back(std::abs(got.rgb[i] - truth.rgb[i]) / (std::abs(truth.rgb[i]) + 1e-3 * mean[i % 3] + 1e-30));
    return stats_of(std::move(e));
}

}  // namespace fogmap::test
