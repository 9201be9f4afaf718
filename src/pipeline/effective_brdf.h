// The effective BRDF of a tabulated BRDF in a scattering medium (paper
// section 6.3, eq. 23-24; docs/design.md section 12).
//
// For each outgoing polar angle theta_o the cosine-weighted slice
// S(w_i; theta_o) = f(w_i, w_o) max(cos theta_i, 0) is a function on the
// sphere of incident directions. A point source at distance Dsp in
// direction w_s lights the surface with
//     L(w_o) = I0 / Dsp^2 (e^-Tsp S(w_s; theta_o) + S_eff(w_s; theta_o)),
//     S_eff = S conv PSF(Tsp)  (eq. 24: S's coefficients times the PSF's),
// the first term the directly transmitted light, the second the airlight
// around the source reflected by the surface. S_eff is not zero below the
// horizon: a source below it still lights the fog above.
//
// Slices are lat-long maps (fogmap's convention) in the surface's frame:
// the map's up (+Y, the pole) is the normal, longitude 0 (+Z) the
// outgoing azimuth, +X the third axis. The convolution is the split method
// (pixel/split.h: the PSF's core directly, the rest through libsharp), so
// S_eff is right per pixel like any airlight map, however wide the lobe's
// spectrum.
#pragma once
#include <string>
#include <vector>

#include "core/brdf.h"
#include "core/image.h"

namespace fogmap {

struct BrdfSlices {
    int theta_o_count = 0;
    std::vector<Image> slices;  // slice j at theta_o = theta_o_node(j)
    double theta_o_node(int j) const;  // (j + 0.5) / count * pi / 2
};

// The slices S of `brdf` on width x width/2 grids, sampled at pixel centres.
BrdfSlices brdf_slices(const TabulatedBrdf& brdf, int theta_o_count, int width);

// S conv PSF(tsp) of every slice (tsp > 0). Progress goes to core/progress.h.
BrdfSlices effective_slices(const BrdfSlices& slices, double tsp);

// "" if every slice's brightest pixel has neighbours of at least half its
// value; else what to raise: a lobe narrower than the grid's pixels is
// sampled, not resolved, and its S_eff is only as right as that sampling.
std::string slice_resolution_warning(const BrdfSlices& slices);

// The slices stacked into one image (slice j in rows j H .. (j + 1) H - 1)
// and back: the layout of brdf/slices.exr and brdf/effective_*.exr.
Image stack_slices(const BrdfSlices& s);
BrdfSlices unstack_slices(const Image& stacked, int theta_o_count, const std::string& what);

}  // namespace fogmap
