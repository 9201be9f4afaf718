// Tabulated BRDF files (core/brdf.h):
// - MERL binary (.binary): three int32 (90, 90, 180), then the red, green
//   and blue tables as float64, little-endian, theta_h slowest, phi_d fastest;
//   value = raw * (1, 1.15, 1.66) / 1500.
// - fogmap's float EXR (.exr): 180 x 8100 pixels RGB float32, pixel (x, y)
//   the bin phi_d = x, theta_h = y / 90, theta_d = y % 90, holding the value
//   (already scaled); attribute fogmap:brdf = "merl-grid".
// Bad files (wrong size or header, NaN, negative values) throw fogmap::Error
// naming the file.
#pragma once
#include <string>

#include "core/brdf.h"
#include "core/image.h"

namespace fogmap {

TabulatedBrdf read_brdf(const std::string& path);  // by extension: .binary (MERL) or .exr
void write_brdf(const std::string& path, const TabulatedBrdf& brdf);  // through a temporary file, renamed into place

TabulatedBrdf read_merl(const std::string& path);
void write_merl(const std::string& path, const TabulatedBrdf& brdf);

// Stacked BRDF slices (pipeline/effective_brdf.h) as a float RGB EXR with
// attributes fogmap:theta_o_count and fogmap:tsp (0: the original slices).
void write_slices_exr(const std::string& path, const Image& stacked, int theta_o_count, double tsp);
Image read_slices_exr(const std::string& path, int& theta_o_count, double& tsp);

}  // namespace fogmap
