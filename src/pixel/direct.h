// Zonal convolution in pixel space, exact for a map taken as constant over
// each pixel (docs/design.md section 8): the near field of every pixel as a
// per-row stencil, and the bright pixels of a map scattered onto any grid.
#pragma once
#include <functional>
#include <optional>
#include <vector>

#include "core/image.h"
#include "core/kernel.h"
#include "core/latlong.h"

namespace fogmap {

// The near field, on the input's own grid. For output pixel o and every
// input pixel p whose centre lies within `radius` of o's centre, adds
//     L_p [ integral over p of K(angle(o, omega)) d omega  -  subtract(p, o) ]
// where subtract(p, o) = integral over p of far(angle(o, omega)) d omega is
// what an SH pass with the band-limited far kernel already gave that pixel
// (no `far` when there is no SH pass). A lat-long grid is
// invariant under rotation in longitude, so the weights depend only on the
// output row and the offset: one stencil per row, mirrored north-south.
struct NearField {
    double radius = 0.0;
    std::optional<ZonalKernel> far;
};
Image stencil_convolve(const Image& input, const ZonalKernel& kernel, const NearField& near);
// The same, added into `out` (same size as `input`), so no second image is held.
void stencil_accumulate(const Image& input, const ZonalKernel& kernel, const NearField& near, Image& out);

// Number of taps the stencil of `radius` has on this grid (for planning).
size_t stencil_taps(int width, int height, double radius);

// A pixel of a map to be convolved exactly (the compact bright part).
struct BrightPixel {
    int x, y;
    float rgb[3];
};

// The bright pixels in clusters (those of each 16 x 16 tile), for lobes that
// are a multiple of the clamped cosine, linear in omega where a cluster lies
// wholly above a normal's horizon: there the cluster acts through its
// moment sum L_p integral_p omega d omega; sin_radius bounds its cap
// (within pi/4: a wider tile is one cluster per pixel).
struct BrightCluster {
    struct Source {
        Cell cell;
        Vec3 centre, moment;  // moment = integral of omega over the cell
        double radius, sin_radius;  // sin of the cell's radius, at most 1
        double rgb[3];
    };
    Vec3 centre{0, 0, 0};  // unit vector
    double sin_radius = 0.0;
    Vec3 moment[3] = {};   // per channel
    std::vector<Source> sources;
};
std::vector<BrightCluster> cluster_bright(const std::vector<BrightPixel>& pixels, int width, int height);
// Adds to sum[3] the clusters' light through `kernel` (c times the clamped
// cosine, c = its features' clamped_cosine) at unit direction n: a cluster
// wholly above n's horizon through its moment, wholly below none, one the
// horizon crosses pixel by pixel (exact).
void clusters_at(const std::vector<BrightCluster>& clusters, const ZonalKernel& kernel, const Vec3& n, double sum[3]);

// Adds to `out` (a lat-long grid of any size) the convolution of the given
// pixels of a width x height input with the kernel, each pixel's value taken
// as constant over its cell: sum_p L_p integral_p K(angle(o, omega)) d omega.
void scatter_bright(const std::vector<BrightPixel>& pixels, int width, int height, const ZonalKernel& kernel, Image& out);

}  // namespace fogmap
