// Lat-long images in the SH frame, and the band-limit rule shared by
// convolve and bench.
#pragma once
#include <functional>
#include <numbers>
#include <vector>

#include "core/zonal.h"
#include "core/image.h"
#include "sh/sh_transform.h"

namespace fogmap {

// The SH frame has z = +y (up), x = +z (longitude 0), y = +x; its azimuth
// is OpenEXR's longitude, which decreases to the right (column x is at
// longitude pi - 2 pi (x + 0.5) / W), so rings run right to left with
// phi0 = -pi + pi / W.
RingMap to_ring_map(const Image& image, int channel);
inline double ring_phi0(int width) { return -std::numbers::pi + std::numbers::pi / width; }

// Ring j's values read straight from the image (no ring map is made).
RingReader image_ring_reader(const Image& image, int channel);
// The image's channel through sh_analysis's quadrature, and through
// sh_analysis_cells's pixel-constant reading (the split method's truth:
// a_lm = sum_p f_p integral_p Y*_lm d omega, so an SH pass applies
// sum_p f_p integral_p K_L(angle) d omega; docs/design.md section 8); both streamed.
ShCoefficients analyse_channel(const Image& image, int channel, int lmax);
// `rule` is RingRule::Cells or RingRule::CellsMidpoint.
ShCoefficients analyse_channel_cells(const Image& image, int channel, int lmax, RingRule rule = RingRule::Cells);
// Synthesis straight into channel `channel` of `image` (its size).
void synthesize_channel(const ShCoefficients& coefficients, int channel, Image& image);
// on_channel(c), if given, is called as each channel is done (progress).
Image synthesize(const ShCoefficients (&rgb)[3], int width, int height, const std::function<void(int)>& on_channel = {});
// Writes a ring map (to_ring_map's frame) into channel `channel` of `image`
// (same size): the inverse of to_ring_map.
void copy_from_ring_map(const RingMap& map, int channel, Image& image);

// Power per band, summed over the channels: S_l = sum_m |a_lm|^2, m = -l..l.
std::vector<double> power_spectrum(const ShCoefficients (&rgb)[3]);

// Energy fraction lost when the filter `lambda` is applied at band limit
// L with the window's taper, relative to the filter applied to every band
// the input resolves: [sum_{l<=L} (1 - w_l)^2 + sum_{l>L}] lambda_l^2 S_l / sum lambda_l^2 S_l.
double truncation_error(const std::vector<double>& lambda, const std::vector<double>& power, int lmax, Window window);

// The band-limit rule: the smallest L whose truncation error meets the tolerance (capped).
int choose_band(const std::vector<double>& lambda, const std::vector<double>& power, double tolerance, Window window, int cap);

// Grid for band limit L: H >= 2L + 2 rows (a power of two, at least 8, at
// most the input's), W = 2H.
int grid_height(int lmax, int input_height);

// out_lm = lambda_l w_l in_lm up to lmax, for the three channels, synthesized on width x height.
Image filter_image(const ShCoefficients (&input)[3], const std::vector<double>& lambda, Window window, int lmax, int width, int height,
                   const std::function<void(int)>& on_channel = {});

}  // namespace fogmap
