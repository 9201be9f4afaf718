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

#include "pixel/direct.h"
#include "core/image.h"
#include "core/kernel.h"
#include "core/progress.h"
#include "sh/sh_transform.h"

namespace fogmap {


struct AirlightResult {
    Image image;
    int lmax = 0;                   // band of the SH far field
    double near_radius = 0.0;       // radians
    double far_error = 0.0;         // max |K_far,L - K| / K beyond the near radius: the airlight's error estimate
};

// What the airlight's stencil (its fixed-order cell rules around the 1/gamma
// core) reaches however wide the near field: measured 1.7e-5 of the
// bound's scale at the pixels around a sun (tests/test_split.cpp,
// AirlightFollowsATighterTolerance). A --tolerance below it is not met.
constexpr double kAirlightStencilFloor = 3e-5;
// The same for the prefilters (their bright pixels' cell rules and the
// 2-point rows of the pixel-constant analysis): at --tolerance 1e-5 on
// forest and sunset at 1024x512 (fogmap bench --tolerance 1e-5) Phong s=16
// reached 5.9e-5 and s=4 3.3e-5, while their band ladders saw 1e-7.
constexpr double kPrefilterFloor = 1e-4;

// The airlight of `input` (Tsv > 0 kernels; a zero kernel gives a black
// image). A `tolerance` (the per-pixel bound X) below the default width's
// far-field error (6-7e-4) widens the near field until the far kernel is
// within X of K (far_error says what it reached).
// Progress: stage "airlight".
AirlightResult airlight_split(const Image& input, const ZonalKernel& psf, int lmax, const Progress& progress = {}, double tolerance = 1e-3);

// The split of a kernel into a smooth far part K s, through SH at band
// lmax (flat-top taper), and the near field within near.radius, exact in
// pixel space less what the far part gave there (near.far). For a kernel
// with a 1/gamma core (the airlight) or a narrow peak over a heavy tail (GGX).
struct FarSplit {
    bool zero = false;            // a kernel of no energy: nothing to do
    std::vector<double> lambda;   // the far part's multipliers, tapered
    NearField near;
    double far_error = 0.0;       // max |K_far,L - K| / (K + 1e-3 Lambda_0 / 4 pi) beyond near.radius
};
FarSplit make_far_split(const ZonalKernel& kernel, int lmax, int height, double tolerance);
// The band a lobe needs: beyond it every multiplier of `spectrum` (its
// Lambda_0..) is below 1e-3 `tolerance` of Lambda_0.
int needed_band(const std::vector<double>& spectrum, double tolerance);
// A lobe's spectrum and the band it needs, looked for up to 8 cap (the
// most any caller asks): first to 2 cap, which is enough where every
// multiplier past cap is under 1e-2 of the threshold there (a spectrum's
// tail past its peak falls like a power of l: it does not climb back 100x).
// Rough GGX levels need bands far below the cap, and their multipliers to
// 8 cap were most of their cost.
struct LobeSpectrum {
    std::vector<double> spectrum;  // Lambda_0 .. at least to the needed band
    int needed = 0;
};
LobeSpectrum lobe_spectrum(const ZonalKernel& lobe, double tolerance, int cap);

// Whether a bounded lobe is split that way rather than by prefilter_split:
// a heavy tail (GGX) whose spectrum outruns band `cap` while its peak is
// narrower than a quarter of the far transition 19 / (cap + 1), or, where
// the far part's band can be raised (by replicating the map, up to 4 times:
// engine/direction_filter.h), no wider than alpha = 0.05, where the
// horizon's kink is 4 alpha^4 <= 2.5e-5 of the peak and the raised band
// resolves the peak. A broader lobe, whose kink matters: the split.
bool splits_near_far(const ZonalKernel& lobe, double tolerance, int cap, bool band_can_rise = false);

// The same for many maps of one height and one kernel: the kernel's far
// multipliers and near table are made once (most of the cost on small maps).
class AirlightSplitPlan {
public:
    AirlightSplitPlan(const ZonalKernel& psf, int lmax, int height, double tolerance = 1e-3);
    // `analysed`: the input's three channels as analyse_channel_cells(input,
    // c, lmax, RingRule::CellsMidpoint) gives them, shared by many kernels
    // on one map (else each channel is analysed here, one at a time).
    AirlightResult apply(const Image& input, const Progress& progress = {}, const ShCoefficients* analysed = nullptr) const;

private:
    ZonalKernel psf_;
    int lmax_;
    FarSplit split_;
};

struct PrefilterResult {
    Image image;
    int lmax = 0;                   // band of the remainder's SH pass (0 for the stencil)
    std::string method;             // "split" or "stencil"
    size_t bright_pixels = 0;
    double bright_threshold = 0.0;  // tau / mean(M), luminance
    // Largest |out - out at the next band| / (|out| + 1e-3 mean(out)) seen:
    // an estimate (not a bound) of the per-pixel error relative to the
    // bound's scale; -1 where nothing was measured (the stencil, a single rung).
    double error_estimate = -1.0;
    bool met = true;  // error_estimate <= tolerance, or the lobe's whole spectrum taken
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

// Progress: stage "prefilter".
// The lobe convolution of `map` on the smallest grid of at least
// min_height rows that carries the band it needs. `whole_map`, if given,
// is analyse_map(map, L) for some L: lobes whose band fits in it skip their
// own analysis.
// `bright_out`, if given, receives the bright pixels instead of their being
// scattered onto the image (for outputs sampled elsewhere: cube texels).
PrefilterResult prefilter_split(const Image& map, const ZonalKernel& lobe, double tolerance, int cap, int min_height,
                                const Progress& progress = {}, const MapAnalysis* whole_map = nullptr,
                                std::vector<BrightPixel>* bright_out = nullptr);

// The rows below which a map is worked on at a finer grid: fewer carry too
// few bands for the bound (measured against direct quadrature: 16x8 was up
// to 260x over it, 32x16 9x, 64x32 within).
constexpr int kMinWorkingRows = 64;
// The smallest odd factor f with height * f >= kMinWorkingRows (1 for
// maps that tall): each pixel becomes an f x f block, the same function
// on the sphere, and the block centres are the original pixel centres.
inline int replication_factor(int height) {
    int f = 1;
    while (height * f < kMinWorkingRows) f += 2;
    return f;
}

// Mean of each channel over the sphere, each pixel weighted by its solid angle.
void sphere_mean(const Image& image, double mean[3]);

}  // namespace fogmap
