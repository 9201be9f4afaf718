#include "pipeline/effective_brdf.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/error.h"
#include "core/kernel.h"
#include "core/latlong.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "pixel/split.h"
#include "sh/sh_transform.h"

namespace fogmap {

double BrdfSlices::theta_o_node(int j) const { return (j + 0.5) / theta_o_count * std::numbers::pi / 2; }

BrdfSlices brdf_slices(const TabulatedBrdf& brdf, int theta_o_count, int width) {
    if (theta_o_count < 2 || width < 8 || width % 2) throw_invalid("BRDF slices: theta_o_count >= 2 and an even width >= 8");
    BrdfSlices s;
    s.theta_o_count = theta_o_count;
    s.slices.resize(theta_o_count);
    const int height = width / 2;
    parallel_for(theta_o_count, [&](int j) {
        const double to = s.theta_o_node(j);
        const double out[3] = {std::sin(to), 0.0, std::cos(to)};
        Image& img = s.slices[j];
        img.width = width, img.height = height;
        img.rgb.assign(img.pixels() * 3, 0.0f);
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                const Vec3 d = latlong_centre(x, y, width, height);
                const double in[3] = {d.z, d.x, d.y};  // local frame: x = longitude 0 (+Z), y = +X, z = the normal (+Y)
                if (in[2] <= 0) continue;
                const std::array<double, 3> f = brdf.value(in, out);
                for (int c = 0; c < 3; ++c) img.rgb[3 * (static_cast<size_t>(y) * width + x) + c] = static_cast<float>(f[c] * in[2]);
            }
    });
    return s;
}

BrdfSlices effective_slices(const BrdfSlices& slices, double tsp) {
    if (!(tsp > 0) || !std::isfinite(tsp)) throw_invalid("tsp must be finite and > 0");
    BrdfSlices out;
    out.theta_o_count = slices.theta_o_count;
    const int height = slices.slices.front().height;
    const AirlightSplitPlan plan(psf_kernel(tsp), max_exact_band(height), height);
    for (int j = 0; j < slices.theta_o_count; ++j) {
        report_work_progress("effective BRDF", static_cast<double>(j) / slices.theta_o_count);
        out.slices.push_back(plan.apply(slices.slices[j]).image);
    }
    report_work_progress("effective BRDF", 1.0);
    return out;
}

std::string slice_resolution_warning(const BrdfSlices& slices) {
    for (int j = 0; j < slices.theta_o_count; ++j) {
        const Image& s = slices.slices[j];
        size_t best = 0;
        float peak = 0;
        for (size_t p = 0; p < s.pixels(); ++p)
            if (s.rgb[3 * p + 1] > peak) peak = s.rgb[3 * p + 1], best = p;
        if (peak <= 0) continue;
        const int bx = static_cast<int>(best % s.width), by = static_cast<int>(best / s.width);
        double sum = 0;
        int n = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int y = by + dy, x = ((bx + dx) % s.width + s.width) % s.width;
                if ((dx || dy) && y >= 0 && y < s.height) sum += s.rgb[3 * (static_cast<size_t>(y) * s.width + x) + 1], ++n;
            }
        if (n && sum / n < 0.5 * peak) {
            char buf[200];
            std::snprintf(buf, sizeof buf, "the lobe at theta_o %.1f degrees is narrower than the %dx%d grid's pixels: raise the slice width (fogmap brdf --width)", slices.theta_o_node(j) * 180 / std::numbers::pi,
                          s.width, s.height);
            return buf;
        }
    }
    return "";
}

Image stack_slices(const BrdfSlices& s) {
    Image out;
    out.width = s.slices.front().width;
    out.height = s.slices.front().height * s.theta_o_count;
    for (const Image& slice : s.slices) out.rgb.insert(out.rgb.end(), slice.rgb.begin(), slice.rgb.end());
    return out;
}

BrdfSlices unstack_slices(const Image& stacked, int theta_o_count, const std::string& what) {
    if (theta_o_count < 2 || stacked.height % theta_o_count || stacked.width != 2 * (stacked.height / theta_o_count))
        throw Error(Error::Kind::BadInput, what + ": " + std::to_string(stacked.width) + "x" + std::to_string(stacked.height) + " is not " +
                                               std::to_string(theta_o_count) + " stacked 2:1 slices");
    BrdfSlices s;
    s.theta_o_count = theta_o_count;
    const int h = stacked.height / theta_o_count;
    const size_t n = static_cast<size_t>(stacked.width) * h * 3;
    for (int j = 0; j < theta_o_count; ++j) {
        Image slice;
        slice.width = stacked.width, slice.height = h;
        slice.rgb.assign(stacked.rgb.begin() + j * n, stacked.rgb.begin() + (j + 1) * n);
        s.slices.push_back(std::move(slice));
    }
    return s;
}

}  // namespace fogmap
