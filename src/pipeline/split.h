// The default method: every output right at every pixel (docs/design.md
// section 8). "Truth" is the exact integral of the map taken as constant
// over each pixel's solid angle, with the output's kernel.
//
// Airlight (kernel with a 1/gamma core): K = K s + K (1 - s), s a smooth step
// from 0 at gamma = 0 to 1 at gamma_b. The smooth far part goes through SH
// (band L, flat-top taper above L/2, which no longer touches the bands that
// carry the answer); the near part, and what the SH pass gave the pixels
// within 1.5 gamma_b, are replaced by exact pixel integrals (a stencil).
//
// Prefiltered lighting (clamped cosine, Phong lobes): the map is split into a
// compact bright part B (the few pixels far above the mean: suns, lamps),
// convolved exactly in pixel space, and the clipped remainder R = min(M, tau),
// sent through SH at the smallest band whose next rung (8, 12, 16, 24, ...) changes no pixel
// by more than half the tolerance. Lobes narrower than the input's bands can
// carry use the stencil alone.
#pragma once
#include <functional>
#include <string>

#include <vector>

#include "core/direct.h"
#include "core/image.h"
#include "core/kernel.h"
#include "sh/sh_transform.h"

namespace fogmap {

struct SplitProgress {
    std::function<void(double fraction)> report;  // may be empty
    void operator()(double f) const {
        if (report) report(f);
    }
};

struct AirlightResult {
    Image image;
    int lmax = 0;                   // band of the SH far field
    double near_radius = 0.0;       // radians
    double far_error = 0.0;         // max |K_far,L - K_far| / K beyond the near radius
};

// The airlight of `input` (Tsv > 0 kernels; a zero kernel gives a black image).
AirlightResult airlight_split(const Image& input, const ZonalKernel& psf, int lmax, const SplitProgress& progress = {});

// The same for many maps of one height and one kernel: the kernel's far
// multipliers and near table are made once (most of the cost on small maps).
class AirlightSplitPlan {
public:
    AirlightSplitPlan(const ZonalKernel& psf, int lmax, int height);
    AirlightResult apply(const Image& input, const SplitProgress& progress = {}) const;

private:
    ZonalKernel psf_;
    int lmax_;
    bool zero_ = false;
    double near_radius_ = 0.0, far_error_ = 0.0;
    std::vector<double> lambda_;
    NearField near_;
};

struct PrefilterResult {
    Image image;
    int lmax = 0;                   // band of the remainder's SH pass (0 for the stencil)
    std::string method;             // "split" or "stencil"
    size_t bright_pixels = 0;
    double bright_threshold = 0.0;  // tau / mean(M), luminance
    // Largest |out - out at the next band| / (|out| + 1e-3 mean(out)) seen:
    // an estimate of the per-pixel error relative to the tolerance's bound.
    double estimated_error = 0.0;
    bool met = true;                // estimated_error <= tolerance
};

// The pixel-constant SH analysis of a map's three channels (the truth's
// own reading of it), to share among the lobes that filter one map.
struct MapAnalysis {
    int lmax = -1;
    ShCoefficients sh[3];
};
MapAnalysis analyse_map(const Image& map, int lmax);
// The band to which prefilter_split analyses the whole map for this lobe
// (-1 when it never does: a kink, or a lobe narrower than the cap).
int whole_map_band(const ZonalKernel& lobe, double tolerance, int cap);

// The lobe convolution of `map` on the smallest grid of at least
// min_height rows that carries the band it needs. `whole_map`, if given,
// is analyse_map(map, L) for some L: lobes whose band fits in it skip their
// own analysis.
PrefilterResult prefilter_split(const Image& map, const ZonalKernel& lobe, double tolerance, int cap, int min_height,
                                const SplitProgress& progress = {}, const MapAnalysis* whole_map = nullptr);

// Mean of each channel over the sphere, each pixel weighted by its solid angle.
void sphere_mean(const Image& image, double mean[3]);

}  // namespace fogmap
