#include "sh/latlong_sh.h"

#include "core/error.h"
#include "core/latlong.h"

#include <cmath>
#include <numbers>

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
}

RingMap to_ring_map(const Image& image, int channel) {
    RingMap map;
    map.width = image.width;
    map.height = image.height;
    map.phi0 = ring_phi0(image.width);
    map.values.resize(image.pixels());
    for (int j = 0; j < image.height; ++j)
        for (int i = 0; i < image.width; ++i)
            map.values[static_cast<size_t>(j) * image.width + i] = image.rgb[3 * (static_cast<size_t>(j) * image.width + (image.width - 1 - i)) + channel];
    return map;
}

RingReader image_ring_reader(const Image& image, int channel) {
    return [&image, channel](int ring, double* values) {
        const float* row = image.rgb.data() + 3 * static_cast<size_t>(ring) * image.width;
        for (int i = 0; i < image.width; ++i) values[i] = row[3 * (image.width - 1 - i) + channel];
    };
}

ShCoefficients analyse_channel(const Image& image, int channel, int lmax) {
    return sh_analysis_streamed(image.width, image.height, ring_phi0(image.width), lmax, RingRule::Fejer, image_ring_reader(image, channel));
}

ShCoefficients analyse_channel_cells(const Image& image, int channel, int lmax, RingRule rule) {
    if (rule == RingRule::Fejer) throw_invalid("analyse_channel_cells: a cells rule is needed");
    return sh_analysis_streamed(image.width, image.height, ring_phi0(image.width), lmax, rule, image_ring_reader(image, channel));
}

void synthesize_channel(const ShCoefficients& coefficients, int channel, Image& image) {
    const int width = image.width;
    sh_synthesis_streamed(coefficients, width, image.height, ring_phi0(width), [&image, channel, width](int ring, const double* values) {
        float* row = image.rgb.data() + 3 * static_cast<size_t>(ring) * width;
        for (int x = 0; x < width; ++x) row[3 * x + channel] = static_cast<float>(values[width - 1 - x]);
    });
}

void copy_from_ring_map(const RingMap& map, int channel, Image& image) {
    const int width = image.width;
    for (int j = 0; j < image.height; ++j)
        for (int x = 0; x < width; ++x)
            image.rgb[3 * (static_cast<size_t>(j) * width + x) + channel] = static_cast<float>(map.values[static_cast<size_t>(j) * width + (width - 1 - x)]);
}

Image synthesize(const ShCoefficients (&rgb)[3], int width, int height, const std::function<void(int)>& on_channel) {
    Image image;
    image.width = width;
    image.height = height;
    image.rgb.resize(image.pixels() * 3);
    for (int c = 0; c < 3; ++c) {
        synthesize_channel(rgb[c], c, image);
        if (on_channel) on_channel(c);
    }
    return image;
}

std::vector<double> power_spectrum(const ShCoefficients (&rgb)[3]) {
    std::vector<double> s(rgb[0].lmax + 1, 0.0);
    for (const auto& c : rgb)
        for (int m = 0; m <= c.lmax; ++m)
            for (int l = m; l <= c.lmax; ++l) s[l] += (m == 0 ? 1.0 : 2.0) * std::norm(c.at(l, m));
    return s;
}

double truncation_error(const std::vector<double>& lambda, const std::vector<double>& power, int lmax, Window window) {
    const auto w = window_weights(window, std::max(lmax, 0));
    double lost = 0.0, total = 0.0;
    for (size_t l = 0; l < power.size() && l < lambda.size(); ++l) {
        const double e = lambda[l] * lambda[l] * power[l];
        total += e;
        if (static_cast<int>(l) > lmax) lost += e;
        else lost += (1.0 - w[l]) * (1.0 - w[l]) * e;
    }
    return total > 0.0 ? lost / total : 0.0;
}

int choose_band(const std::vector<double>& lambda, const std::vector<double>& power, double tolerance, Window window, int cap) {
    for (int l = 0; l < cap; ++l)
        if (truncation_error(lambda, power, l, window) <= tolerance) return l;
    return cap;
}

int grid_height(int lmax, int input_height) {
    int h = 8;
    while (h < 2 * lmax + 2) h *= 2;
    return std::min(h, std::max(8, input_height));
}

Image filter_image(const ShCoefficients (&input)[3], const std::vector<double>& lambda, Window window, int lmax, int width, int height,
                   const std::function<void(int)>& on_channel) {
    const auto w = window_weights(window, lmax);
    std::vector<double> weighted(lmax + 1);
    for (int l = 0; l <= lmax; ++l) weighted[l] = (l < static_cast<int>(lambda.size()) ? lambda[l] : 0.0) * w[l];
    ShCoefficients out[3];
    for (int c = 0; c < 3; ++c) out[c] = sh_multiply(input[c], weighted, lmax);
    return synthesize(out, width, height, on_channel);
}

}  // namespace fogmap
