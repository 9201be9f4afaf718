#include "pixel/split.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "pixel/direct.h"
#include "core/latlong.h"
#include "core/parallel.h"
#include "core/zonal.h"
#include "sh/latlong_sh.h"
#include "sh/sh_transform.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
// The widest airlight transition, in units of 1/(L + 1): 64 (about 40
// pixels at L = H/2, a stencil 11x the default's taps).
constexpr double kWidestTransition = 64.0;

// C-infinity step, 0 for t <= 0, 1 for t >= 1.
double smooth_step(double t) {
    if (t <= 0.0) return 0.0;
    if (t >= 1.0) return 1.0;
    const double a = std::exp(-1.0 / t), b = std::exp(-1.0 / (1.0 - t));
    return a / (a + b);
}

// Flat-top taper: 1 up to L/2, then cos^2 to 0 at L + 1. It leaves every
// band below L/2 as it is (docs/design.md section 8).
std::vector<double> flat_top(int lmax) {
    std::vector<double> w(lmax + 1, 1.0);
    for (int l = 0; l <= lmax; ++l) {
        const double t = (l - 0.5 * lmax) / (0.5 * lmax + 1.0);
        if (t > 0.0) w[l] = std::pow(std::cos(0.5 * kPi * t), 2);
    }
    return w;
}

Image apply_multipliers(const ShCoefficients (&sh)[3], const std::vector<double>& lambda, int lmax, int width, int height) {
    ShCoefficients out[3];
    for (int c = 0; c < 3; ++c) out[c] = sh_multiply(sh[c], lambda, lmax);
    return synthesize(out, width, height);
}

int grid_rows(int lmax, int min_height, int input_height) {
    int h = std::max(8, min_height);
    while (h < 2 * lmax + 2) h *= 2;
    return std::min(h, input_height);
}

// The bright part of a map, and the remainder left where it was: the map
// itself except at the moved pixels (no copy of the map is made).
struct BrightSplit {
    std::vector<BrightPixel> bright;  // what moved: the map less the remainder
    std::vector<size_t> moved;        // ascending pixel indices where the remainder differs from the map
    std::vector<float> remainder;     // the remainder there, 3 values per pixel
};

// Moves the pixels of luminance above tau out of `map`, leaving in their place
// the background around them (filled inwards from the nearest dim pixels,
// each pass the mean of the already-known 8-neighbours, at most the pixel
// itself), so the remainder has no peak and no hole.
BrightSplit split_bright(const Image& map, double tau) {
    const int w = map.width, h = map.height;
    std::vector<size_t> candidates;  // ascending: found in scan order
    for (size_t p = 0; p < map.pixels(); ++p)
        if (luminance(map.rgb[3 * p], map.rgb[3 * p + 1], map.rgb[3 * p + 2]) > tau) candidates.push_back(p);
    // Each candidate's current value (its original until it is filled) and
    // whether it is known yet; any other pixel is the map's and known.
    std::vector<float> value(3 * candidates.size());
    std::vector<char> known(candidates.size(), 0);
    for (size_t i = 0; i < candidates.size(); ++i)
        for (int c = 0; c < 3; ++c) value[3 * i + c] = map.rgb[3 * candidates[i] + c];
    auto slot = [&](size_t p) -> long {
        const auto it = std::lower_bound(candidates.begin(), candidates.end(), p);
        return it != candidates.end() && *it == p ? static_cast<long>(it - candidates.begin()) : -1;
    };
    std::vector<long> pending_slot(candidates.size());  // the candidates not yet filled
    std::iota(pending_slot.begin(), pending_slot.end(), 0L);
    while (!pending_slot.empty()) {
        std::vector<long> next, filled;
        std::vector<float> values;
        for (long i : pending_slot) {
            const size_t p = candidates[i];
            const int x = static_cast<int>(p % w), y = static_cast<int>(p / w);
            double sum[3] = {0, 0, 0};
            int n = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int yy = y + dy, xx = (x + dx + w) % w;
                    if ((dx == 0 && dy == 0) || yy < 0 || yy >= h) continue;
                    const size_t q = static_cast<size_t>(yy) * w + xx;
                    const long k = slot(q);
                    if (k >= 0 && !known[k]) continue;
                    for (int c = 0; c < 3; ++c) sum[c] += k >= 0 ? value[3 * k + c] : map.rgb[3 * q + c];
                    ++n;
                }
            if (n == 0) {
                next.push_back(i);
                continue;
            }
            filled.push_back(i);
            for (int c = 0; c < 3; ++c) values.push_back(static_cast<float>(std::min<double>(sum[c] / n, value[3 * i + c])));
        }
        if (filled.empty()) {  // no dim pixel anywhere: nothing to fill from
            for (long i : next)
                for (int c = 0; c < 3; ++c) value[3 * i + c] = 0.0f;
            break;
        }
        for (size_t f = 0; f < filled.size(); ++f) {
            for (int c = 0; c < 3; ++c) value[3 * filled[f] + c] = values[3 * f + c];
            known[filled[f]] = 1;
        }
        pending_slot = std::move(next);
    }
    BrightSplit split;
    for (size_t i = 0; i < candidates.size(); ++i) {
        const size_t p = candidates[i];
        const float* before = map.rgb.data() + 3 * p;
        const float* after = value.data() + 3 * i;
        if (before[0] == after[0] && before[1] == after[1] && before[2] == after[2]) continue;
        BrightPixel b{static_cast<int>(p % w), static_cast<int>(p / w), {}};
        for (int c = 0; c < 3; ++c) b.rgb[c] = before[c] - after[c];
        split.bright.push_back(b);
        split.moved.push_back(p);
        split.remainder.insert(split.remainder.end(), after, after + 3);
    }
    return split;
}

// Ring reader of one channel of the remainder: the map's ring with the moved
// pixels' remainder put in.
RingReader remainder_reader(const Image& map, const BrightSplit& split, int channel) {
    return [&map, &split, channel, base = image_ring_reader(map, channel)](int ring, double* values) {
        base(ring, values);
        const size_t first = static_cast<size_t>(ring) * map.width;
        for (auto it = std::lower_bound(split.moved.begin(), split.moved.end(), first); it != split.moved.end() && *it < first + map.width; ++it)
            values[map.width - 1 - static_cast<int>(*it - first)] = split.remainder[3 * static_cast<size_t>(it - split.moved.begin()) + channel];
    };
}


// The band ladder's top: for a lobe without a kink, one doubling past
// `needed`, so that the last band that matters is confirmed by the next
// (beyond `needed` its spectrum falls faster than geometrically).
int ladder_top(const ZonalKernel& lobe, int needed, int cap) {
    return lobe.features().kink < 0.0 ? std::min(cap, 2 * needed) : std::min(cap, needed);
}
}  // namespace

namespace {
// The multiplier below which a band is not needed: 1e-3 tolerance of Lambda_0.
double band_threshold(const std::vector<double>& spectrum, double tolerance) { return 1e-3 * tolerance * spectrum[0]; }
}  // namespace

int needed_band(const std::vector<double>& spectrum, double tolerance) {
    int needed = static_cast<int>(spectrum.size()) - 1;
    while (needed > 0 && std::abs(spectrum[needed]) < band_threshold(spectrum, tolerance)) --needed;
    return needed;
}

LobeSpectrum lobe_spectrum(const ZonalKernel& lobe, double tolerance, int cap) {
    const int far = std::max(8 * cap, 64), near = std::max(2 * cap, 64);
    LobeSpectrum s;
    if (near < far) {
        s.spectrum = lobe.multipliers(near);
        const double quiet = 1e-2 * band_threshold(s.spectrum, tolerance);
        bool tail_quiet = true;
        for (int l = cap + 1; l <= near && tail_quiet; ++l) tail_quiet = std::abs(s.spectrum[l]) < quiet;
        if (tail_quiet) {
            s.needed = needed_band(s.spectrum, tolerance);
            return s;
        }
    }
    s.spectrum = lobe.multipliers(far);
    s.needed = needed_band(s.spectrum, tolerance);
    return s;
}

int whole_map_band(const ZonalKernel& lobe, double tolerance, int cap) {
    const int needed = lobe_spectrum(lobe, tolerance, cap).needed;
    if (lobe.features().kink >= 0.0 || needed > cap) return -1;  // split or stencil: never the whole map
    return ladder_top(lobe, needed, cap);
}

MapAnalysis analyse_map(const Image& map, int lmax) {
    MapAnalysis a;
    a.lmax = lmax;
    for (int c = 0; c < 3; ++c) a.sh[c] = analyse_channel_cells(map, c, lmax);
    return a;
}

void sphere_mean(const Image& image, double mean[3]) {
    const LatLongGrid g{image.width, image.height};
    double sum[3] = {0, 0, 0};
    for (int y = 0; y < image.height; ++y) {
        double row[3] = {0, 0, 0};
        for (int x = 0; x < image.width; ++x)
            for (int c = 0; c < 3; ++c) row[c] += image.rgb[3 * (static_cast<size_t>(y) * image.width + x) + c];
        for (int c = 0; c < 3; ++c) sum[c] += row[c] * g.cell_solid_angle(y);
    }
    for (int c = 0; c < 3; ++c) mean[c] = sum[c] / (4.0 * kPi);
}

FarSplit make_far_split(const ZonalKernel& kernel, int lmax, int height, double tolerance) {
    FarSplit split;
    split.zero = kernel.multipliers(0)[0] == 0.0;  // Tsv = 0 (beta = 0), or no path: exactly no airlight
    if (split.zero) return split;
    // Transition end gamma_b = 19 / (L + 1): 12 pixels when L = H/2. With it
    // the far kernel's band-limited form is within 6e-4 of K beyond 1.5 gamma_b
    // (measured for Tsv 0.1-10, H 64-4096; the bench and tests check it).
    // A tolerance below that widens the transition (a larger stencil) until
    // the far kernel is within the tolerance, or gamma_b reaches 64/(L+1)
    // (a far kernel within X of K has put pixels within 0.15 X: the bench).
    // The error is relative to K + 1e-3 Lambda_0 / (4 pi), the bound's scale
    // for a point source, which a kernel that reaches 0 (GGX at the horizon) needs.
    const std::vector<double> taper = flat_top(lmax);
    const std::vector<double> ones(lmax + 1, 1.0);
    const double floor = 1e-3 * kernel.multipliers(0)[0] / (4.0 * kPi);
    const double end = std::min(kPi, kernel.features().support);
    double gb = 0.0;
    for (double width = 19.0;; width *= 1.25) {
        gb = std::min(kPi, width / (lmax + 1.0));
        auto far_times_sin = [&](double g) { return kernel.value(g) * std::sin(g) * smooth_step(g / gb); };
        split.lambda = zonal_multipliers(far_times_sin, lmax, end);
        for (int l = 0; l <= lmax; ++l) split.lambda[l] *= taper[l];
        split.near.radius = std::min(kPi, 1.5 * gb);
        // What the far field still misses beyond the near disc, relative to K.
        // The angles as the serial loop stepped them (g += step), each
        // point's error on its own thread; their maximum is the same.
        std::vector<double> angles;
        for (double g = split.near.radius; g < kPi; g += kPi / (8.0 * (lmax + 1))) angles.push_back(g);
        std::vector<double> errors(angles.size(), 0.0);
        parallel_for(static_cast<int>(angles.size()), [&](int i) {
            const double k = kernel.value(angles[i]);
            if (k > 0.0 || kernel.features().heavy_tail) errors[i] = std::abs(zonal_reconstruct(split.lambda, ones, angles[i]) - k) / (k + floor);
        });
        split.far_error = 0.0;
        for (double e : errors) split.far_error = std::max(split.far_error, e);
        if (split.far_error <= tolerance || width * 1.25 > kWidestTransition || gb >= kPi) break;
    }

    // K_far,L on a fine grid over the near disc (it is band-limited at L:
    // linear interpolation at 64 nodes per wavelength is exact to ~1e-4 of its
    // curvature term, far below what the stencil needs).
    const int nodes = 4096;
    const double step = (split.near.radius + 4.0 * kPi / height) / (nodes - 1);
    auto table = std::make_shared<std::vector<double>>(nodes);
    parallel_for(nodes, [&](int i) { (*table)[i] = zonal_reconstruct(split.lambda, ones, i * step); });
    auto far = [table, step, nodes](double g) {
        const double t = g / step;
        const int i = std::min(static_cast<int>(t), nodes - 2);
        return (*table)[i] + (t - i) * ((*table)[i + 1] - (*table)[i]);
    };
    // Its scale is gamma_b: the cell rules resolve it as they would a lobe that wide.
    split.near.far = ZonalKernel("far", {}, far, {}, KernelFeatures{0.0, -1.0, gb, kPi});
    return split;
}

bool splits_near_far(const ZonalKernel& lobe, double tolerance, int cap, bool band_can_rise) {
    const KernelFeatures& f = lobe.features();
    if (!f.heavy_tail) return false;
    const bool narrow = 4.0 * f.width * (cap + 1) < 19.0 || (band_can_rise && f.width <= 0.05);
    return narrow && lobe_spectrum(lobe, tolerance, cap).needed > cap;
}

AirlightSplitPlan::AirlightSplitPlan(const ZonalKernel& psf, int lmax, int height, double tolerance)
    : psf_(psf), lmax_(lmax), split_(make_far_split(psf, lmax, height, tolerance)) {}

AirlightResult AirlightSplitPlan::apply(const Image& input, const Progress& progress, const ShCoefficients* analysed) const {
    AirlightResult r;
    r.lmax = lmax_;
    r.near_radius = split_.near.radius;
    r.far_error = split_.far_error;
    if (split_.zero) {
        r.image = Image{input.width, input.height, PixelBuffer(input.rgb.size(), 0.0f)};
        return r;
    }
    report(progress, "airlight", 0.2);
    // One channel at a time, so that a single channel's coefficients (134 MB
    // at 16384x8192) are held, not six sets; analysis and synthesis stream
    // rings from and into the float images (no double copy of the map).
    Image far_image{input.width, input.height, PixelBuffer(input.rgb.size())};
    for (int c = 0; c < 3; ++c) {
        // One node per row (the far kernel is smooth over its 12-pixel scale; docs/design.md section 4).
        ShCoefficients far = analysed ? analysed[c] : analyse_channel_cells(input, c, lmax_, RingRule::CellsMidpoint);
        sh_multiply_in_place(far, split_.lambda);
        synthesize_channel(far, c, far_image);
        report(progress, "airlight", 0.2 + 0.1 * (c + 1));
    }
    stencil_accumulate(input, psf_, split_.near, far_image);
    r.image = std::move(far_image);
    report(progress, "airlight", 1.0);
    return r;
}

AirlightResult airlight_split(const Image& input, const ZonalKernel& psf, int lmax, const Progress& progress, double tolerance) {
    const AirlightSplitPlan plan(psf, lmax, input.height, tolerance);
    report(progress, "airlight", 0.2);
    return plan.apply(input, progress);
}

PrefilterResult prefilter_split(const Image& map, const ZonalKernel& lobe, double tolerance, int cap, int min_height,
                                const Progress& progress, const MapAnalysis* whole_map, std::vector<BrightPixel>* bright_out) {
    PrefilterResult result;
    double mean[3];
    sphere_mean(map, mean);
    const double mean_lum = luminance(mean[0], mean[1], mean[2]);
    const LobeSpectrum lobe_band = lobe_spectrum(lobe, tolerance, cap);
    const std::vector<double>& spectrum = lobe_band.spectrum;
    const int needed = lobe_band.needed;

    if (needed > cap && lobe.features().kink < 0.0) {
        // A lobe narrower than the input's bands: exact pixel sums at the input's resolution.
        NearField near;
        near.radius = std::min(kPi, lobe.features().support + 2.0 * kPi / map.height);
        result.image = stencil_convolve(map, lobe, near);
        result.method = "stencil";
        report(progress, "prefilter", 1.0);
        return result;
    }

    const double floor_scale = 1e-3 * spectrum[0];
    // Bright pixels: luminance above k times the mean; k falls until the
    // remainder converges within the cap (or the bright set grows too big).
    // The mean includes the bright pixels, so a map that is one sun on black
    // has its sun moved out whole.
    const size_t max_bright = std::max<size_t>(4096, map.pixels() / 64);
    // A lobe without a kink whose spectrum ends within the cap may need no
    // split at all: try the whole map through SH first (k = inf), and keep it
    // if it converges within the bound; else move the bright pixels out.
    std::vector<double> thresholds{30.0, 10.0, 3.0};
    if (lobe.features().kink < 0.0 && needed <= cap) thresholds.insert(thresholds.begin(), INFINITY);
    const int top = ladder_top(lobe, needed, cap);
    for (double k : thresholds) {
        const double tau = k * mean_lum;
        // The whole map (k = inf) is analysed as it is; else the remainder,
        // read through the split (no copy of the map).
        const bool whole = std::isinf(k);
        const BrightSplit split = whole ? BrightSplit{} : split_bright(map, tau);
        const std::vector<BrightPixel>& bright = split.bright;
        const bool last = k == 3.0 || bright.size() > max_bright;
        // The whole map's analysis may be shared by every lobe (a_lm do not
        // depend on the band they are computed to). Else the analysis is
        // made as the ladder climbs: to band 64 first, then 4 times higher
        // each time a rung needs more (most lobes stop far below their top).
        const bool shared = whole && whole_map && whole_map->lmax >= top;
        ShCoefficients own[3];
        int analysed = -1;
        auto coefficients = [&](int band) -> const ShCoefficients(&)[3] {
            if (shared) return whole_map->sh;
            if (analysed < band) {
                analysed = std::min(top, std::max(band, analysed < 0 ? 64 : 4 * analysed));
                for (int c = 0; c < 3; ++c)
                    own[c] = sh_analysis_streamed(map.width, map.height, ring_phi0(map.width), analysed, RingRule::Cells,
                                                  whole ? image_ring_reader(map, c) : remainder_reader(map, split, c));
            }
            return own;
        };
        const std::vector<double> lambda(spectrum.begin(), spectrum.begin() + top + 1);

        std::vector<int> bands;
        // Rungs at 1 and 1.5 times the powers of two: the output's grid is
        // the power of two that carries its band (grid_rows), so a band just
        // above one (e.g. 256, 514 rows -> 1024) costs four times the pixels
        // of one just below (192 -> 512).
        for (int b = 8; b < top; b *= 2) {
            bands.push_back(b);
            if (b + b / 2 < top) bands.push_back(b + b / 2);
        }
        bands.push_back(top);
        int chosen = bands.back();
        double error = 0.0;
        Image out;
        Image carried;  // the previous step's "next", when it is this step's band on this step's grid
        for (size_t i = 0; i < bands.size(); ++i) {
            const int h = grid_rows(bands[i], min_height, map.height);
            Image at_band = carried.height == h ? std::move(carried) : apply_multipliers(coefficients(bands[i]), lambda, bands[i], 2 * h, h);
            carried = Image{};
            if (i + 1 == bands.size()) {
                out = std::move(at_band);
                break;
            }
            Image next = apply_multipliers(coefficients(bands[i + 1]), lambda, bands[i + 1], 2 * h, h);
            double worst = 0.0;
            for (size_t q = 0; q < at_band.rgb.size(); ++q) {
                const double bound = std::abs(next.rgb[q]) + floor_scale * mean[q % 3];
                const double e = std::abs(at_band.rgb[q] - next.rgb[q]) / std::max(bound, 1e-300);
                worst = std::max(worst, at_band.rgb[q] < 0.0f ? std::max(e, tolerance) : e);
            }
            error = worst;
            if (worst <= 0.5 * tolerance) {
                chosen = bands[i];
                out = std::move(at_band);
                break;
            }
            if (grid_rows(bands[i + 1], min_height, map.height) == h) carried = std::move(next);
        }
        if (chosen == bands.back() && bands.size() > 1 && error > 0.5 * tolerance && !last) continue;  // try a lower tau
        if (bright_out) *bright_out = bright;
        else scatter_bright(bright, map.width, map.height, lobe, out);
        result.image = std::move(out);
        result.lmax = chosen;
        result.method = "split";
        result.bright_pixels = bright.size();
        result.bright_threshold = k;
        // A single rung compares with nothing: no estimate, and the bound is
        // claimed only where that rung holds the lobe's whole spectrum.
        const bool measured = bands.size() > 1;
        result.error_estimate = measured ? error : -1.0;
        result.met = measured ? error <= tolerance : top >= needed;
        report(progress, "prefilter", 1.0);
        return result;
    }
    return result;  // not reached: the last threshold always returns
}

}  // namespace fogmap
