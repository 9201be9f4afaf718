// The streamed SH transforms (chunks of rings, rings reduced to their low
// Fourier terms) against libsharp called once on the whole map, and against
// closed forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "sh/sh_transform.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

RingMap random_map(int width, int height, unsigned seed) {
    RingMap map;
    map.width = width;
    map.height = height;
    map.phi0 = -kPi + kPi / width;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    map.values.resize(static_cast<size_t>(width) * height);
    for (double& v : map.values) v = u(rng);
    return map;
}

double max_abs(const ShCoefficients& c) {
    double m = 0.0;
    for (const auto& a : c.alm) m = std::max(m, std::abs(a));
    return m;
}

// 4096x2048 is two chunks of ring pairs (2^22 values each); band 8 reduces
// every ring from 4096 to 32 samples before libsharp sees it. The reference
// is one bare libsharp call on the whole map (sh_analysis_unwrapped): same
// quadrature, no chunks, no reduction. Rounding alone separates them
// (measured up to 2.7e-16 of the largest coefficient; allowed 1e-13).
TEST(ShStreamed, ChunkedReducedAnalysisIsTheWholeMapTransform) {
    const RingMap map = random_map(4096, 2048, 7);
    for (int lmax : {8, 200}) {
        const ShCoefficients streamed = sh_analysis(map, lmax);
        const ShCoefficients whole = sh_analysis_unwrapped(map, lmax);
        double worst = 0.0;
        for (size_t i = 0; i < whole.alm.size(); ++i) worst = std::max(worst, std::abs(streamed.alm[i] - whole.alm[i]));
        EXPECT_LE(worst, 1e-13 * max_abs(whole)) << "lmax " << lmax;
    }
}

// Synthesis in two chunks against the closed forms
// Y_10 = sqrt(3 / 4 pi) cos theta and 2 Re Y_11 = -sqrt(3 / 2 pi) sin theta cos phi,
// at every pixel centre (colatitude (j + 1/2) pi / H, azimuth phi0 + 2 pi i / W):
// measured 5.6e-16, allowed 1e-13.
TEST(ShStreamed, ChunkedSynthesisMatchesClosedForms) {
    const int width = 4096, height = 2048;
    ShCoefficients c;
    c.lmax = 1;
    c.alm.assign(ShCoefficients::count(1), {0.0, 0.0});
    c.at(1, 0) = 0.5;
    c.at(1, 1) = 1.0;
    const double phi0 = -kPi + kPi / width;
    const RingMap map = sh_synthesis(c, width, height, phi0);
    double worst = 0.0;
    for (int j = 0; j < height; j += 7)
        for (int i = 0; i < width; i += 13) {
            const double theta = (j + 0.5) * kPi / height, phi = phi0 + 2.0 * kPi * i / width;
            const double expected = 0.5 * std::sqrt(3.0 / (4.0 * kPi)) * std::cos(theta) - std::sqrt(3.0 / (2.0 * kPi)) * std::sin(theta) * std::cos(phi);
            worst = std::max(worst, std::abs(map.values[static_cast<size_t>(j) * width + i] - expected));
        }
    EXPECT_LE(worst, 1e-13);
}

// The pixel-constant reading at a low band (reduced rings) and at a band
// where the rings stay whole must agree on the bands both hold: the
// reduction keeps every Fourier term m <= lmax (measured 1.3e-16 of the
// largest coefficient, allowed 1e-13: rounding).
TEST(ShStreamed, ReducedCellsAnalysisKeepsItsBands) {
    const RingMap map = random_map(1024, 512, 11);
    const ShCoefficients low = sh_analysis_cells(map, 12);    // rings reduced to 32 samples
    const ShCoefficients high = sh_analysis_cells(map, 511);  // rings whole
    double worst = 0.0;
    for (int m = 0; m <= 12; ++m)
        for (int l = m; l <= 12; ++l) worst = std::max(worst, std::abs(low.at(l, m) - high.at(l, m)));
    EXPECT_LE(worst, 1e-13 * max_abs(low));
}

// The one-node pixel-constant reading (RingRule::CellsMidpoint: the midpoint
// in theta with its curvature term, two nodes on the 128 rows nearest each
// pole) against the exact pixel integrals. The reference repeats each row 8
// times and reads the sub-rows with two Gauss nodes each: the integral over
// a row is the sum over its sub-rows, and that rule's error, ~ (l dtheta / 8)^4
// / 4320, is below 4e-7 at the top band here. The map: uniform noise with
// two suns of 1e4 in one-node rows (130 and 311 of 512), the first next to
// the polar rows. Measured: 1.9e-5 of the largest coefficient up to band 127
// (the far field's flat part, L/2) and 2.0e-4 up to 255, where the
// two-node rule gives 8.0e-6 and 1.4e-4; allowed 4e-5 and 4e-4. Without
// the curvature term (the bare midpoint) the error is ~2.6 % at band 127.
TEST(ShStreamed, MidpointCellsAnalysisIsThePixelIntegral) {
    const int width = 1024, height = 512, lmax = 255, split = 8;
    RingMap map = random_map(width, height, 5);
    map.values[130 * width + 300] = 1e4;
    map.values[(height - 1 - 200) * width + 800] = 1e4;
    RingMap fine = map;
    fine.height = split * height;
    fine.values.resize(static_cast<size_t>(width) * fine.height);
    for (int j = 0; j < fine.height; ++j)
        std::copy_n(map.values.data() + static_cast<size_t>(j / split) * width, width, fine.values.data() + static_cast<size_t>(j) * width);
    const ShCoefficients reference = sh_analysis_cells(fine, lmax);
    const ShCoefficients two_node = sh_analysis_cells(map, lmax);
    const ShCoefficients midpoint = sh_analysis_streamed(width, height, map.phi0, lmax, RingRule::CellsMidpoint, [&](int ring, double* values) {
        std::copy_n(map.values.data() + static_cast<size_t>(ring) * width, width, values);
    });
    auto worst = [&](const ShCoefficients& c, int band) {
        double w = 0.0;
        for (int m = 0; m <= band; ++m)
            for (int l = m; l <= band; ++l) w = std::max(w, std::abs(c.at(l, m) - reference.at(l, m)));
        return w / max_abs(reference);
    };
    EXPECT_LE(worst(midpoint, lmax / 2), 4e-5) << "two nodes: " << worst(two_node, lmax / 2);
    EXPECT_LE(worst(midpoint, lmax), 4e-4) << "two nodes: " << worst(two_node, lmax);
}

}  // namespace
}  // namespace fogmap
