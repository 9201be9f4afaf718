// A zonal convolution of a lat-long map evaluated at any set of directions
// (cube texels), right at every one of them (docs/design.md section 17).
// "Truth" is the same as for the lat-long outputs: the exact integral of
// the map, taken as constant over each pixel, with the kernel, at the
// direction itself.
//
//   near-far  a narrow lobe over a heavy tail (GGX beyond the band the map
//             carries): the tail through SH at the input's band or that of
//             the map replicated up to 4 times, the peak by exact pixel
//             integrals around each direction, as the airlight's split does
//             (pixel/split.h, make_far_split).
//   split     a lobe the band carries: the bright pixels by exact pixel
//             integrals at each direction, the clipped remainder through SH
//             (prefilter_split) on a lat-long grid fine for the lobe, read
//             at the direction by bicubic interpolation.
//   stencil   a compact lobe narrower than the band: exact pixel integrals
//             over its support.
#pragma once
#include <string>
#include <vector>

#include "core/image.h"
#include "core/kernel.h"
#include "core/latlong.h"
#include "core/progress.h"
#include "pixel/split.h"

namespace fogmap {

struct DirectionFilterResult {
    std::vector<float> rgb;       // 3 values per direction
    std::string method;           // near-far, split or stencil
    int lmax = 0;                 // the SH band of the smooth part
    size_t bright_pixels = 0;
    double near_radius = 0.0;     // near-far: radians
    // The method's own estimate of its error relative to the bound's scale
    // (split: the band ladder's; near-far: the far kernel's), -1 for none.
    double error_estimate = -1.0;
    bool met = true;
};

// The convolution of `map` with `lobe` at each of `dirs`, within
// `tolerance` of the bound's scale (|truth| + 1e-3 mean), SH bands capped
// at `cap`. Progress: stage "cube", fraction of the work.
DirectionFilterResult filter_at_directions(const Image& map, const ZonalKernel& lobe, const std::vector<Vec3>& dirs, double tolerance, int cap,
                                           const Progress& progress = {});

// sum over pixels p within near.radius of d of L_p [integral_p K - integral_p K_far],
// added to acc (3 per direction). Directions related by the lat-long grid's
// symmetries (quarter turns about +y when the width is a multiple of 4,
// the mirrors x -> -x and y -> -y) share one set of weights.
void near_field_at_directions(const Image& map, const ZonalKernel& kernel, const NearField& near, const std::vector<Vec3>& dirs,
                              std::vector<double>& acc, const Progress& progress = {});

// sum over the bright pixels of L_p integral_p K(angle(d, omega)) d omega, added to acc.
void bright_at_directions(const std::vector<BrightPixel>& pixels, int width, int height, const ZonalKernel& kernel, const std::vector<Vec3>& dirs,
                          std::vector<double>& acc);

// Channel c of a lat-long image at direction d, by 4 x 4 Lagrange
// interpolation between pixel centres (wrapping in longitude, across a
// pole by half a turn).
double interpolate_latlong(const Image& image, const Vec3& d, int c);

}  // namespace fogmap
