// Spherical-harmonic analysis and synthesis of lat-long maps. The one place
// that knows libsharp; another engine can replace it behind this interface.
#pragma once
#include <complex>
#include <functional>
#include <vector>

#include "core/buffer.h"

namespace fogmap {

// Complex orthonormal a_lm (Condon-Shortley phase), m >= 0, of one channel,
// index (l, m) -> m (2 lmax + 3 - m) / 2 + (l - m) (libsharp's triangular layout).
struct ShCoefficients {
    int lmax = 0;
    LargeVector<std::complex<double>> alm;  // huge pages at high bands (core/buffer.h)
    std::complex<double>& at(int l, int m) { return alm[index(l, m)]; }
    std::complex<double> at(int l, int m) const { return alm[index(l, m)]; }
    size_t index(int l, int m) const { return static_cast<size_t>(m) * (2 * lmax + 3 - m) / 2 + (l - m); }
    static size_t count(int lmax) { return static_cast<size_t>(lmax + 1) * (lmax + 2) / 2; }
};

// A lat-long map of one channel in the SH frame: H rings from the north
// pole (colatitude (j + 0.5) pi / H, the Fejer-1 grid), W pixels per ring
// at azimuth phi_i = phi0 + 2 pi i / W. Analysis is exact for band limits
// L <= (H - 1) / 2.
struct RingMap {
    int width = 0, height = 0;
    double phi0 = 0.0;
    std::vector<double> values;  // row-major, north first
};

int max_exact_band(int height);  // (H - 1) / 2

// The quadrature weight libsharp's analysis gives each pixel of ring j
// (Fejer's first rule times 2 pi / W): a_lm = sum_j,i weight_j f_ji Y*_lm.
std::vector<double> ring_weights(int height, int width);

// Streamed transforms: the map is read or written a chunk of rings at a
// time (north-south mirror pairs, so libsharp keeps its symmetry), and no
// whole double copy of it is held: one channel of 16384x8192 would be 1.07 GB.
// A reader writes ring j's `width` values, in azimuth order
// phi0 + 2 pi i / width; a writer receives them. Readers and writers are
// called from several threads at once, each call for its own ring.
using RingReader = std::function<void(int ring, double* values)>;
using RingWriter = std::function<void(int ring, const double* values)>;
enum class RingRule {
    Fejer,  // sh_analysis's quadrature: one node per ring, Fejer's first rule
    Cells,  // sh_analysis_cells's: the map constant over each pixel
    // The same integrals with one node per row where the rule allows: the
    // midpoint in theta plus its curvature term (docs/design.md section 4);
    // the 128 rows nearest each pole keep two nodes.
    CellsMidpoint,
};
// Below the ring's own band, each ring is first reduced to its Fourier
// terms m <= lmax (one FFT), so a low band costs no full-width transform.
ShCoefficients sh_analysis_streamed(int width, int height, double phi0, int lmax, RingRule rule, const RingReader& read);
void sh_synthesis_streamed(const ShCoefficients& coefficients, int width, int height, double phi0, const RingWriter& write);

ShCoefficients sh_analysis(const RingMap& map, int lmax);
// The map taken as constant over each pixel (ring j spans colatitude
// [j, j+1] pi / H, pixel i spans 2 pi / W in azimuth):
// a_lm = sum_p f_p integral_p Y*_lm d omega, exactly in azimuth (a sinc(m pi / W)
// factor) and by 2-point Gauss in cos(theta) per ring (error ~ (l pi / H)^4).
ShCoefficients sh_analysis_cells(const RingMap& map, int lmax);
// Synthesis onto a width x height grid with the given phi0.
RingMap sh_synthesis(const ShCoefficients& coefficients, int width, int height, double phi0);
// out_lm = multiplier[l] * in_lm (a zonal filter, by Funk-Hecke).
ShCoefficients sh_multiply(const ShCoefficients& in, const std::vector<double>& multiplier, int lmax_out);
// The same in place, at the coefficients' own band (no second set is held).
void sh_multiply_in_place(ShCoefficients& coefficients, const std::vector<double>& multiplier);

// Real graphics SH (no Condon-Shortley phase, Y_1,-1 ~ y, Y_10 ~ z, Y_11 ~ x
// of the SH frame), ordered l = 0.., m = -l..l:
// c_l0 = a_l0, c_lm = sqrt2 (-1)^m Re a_lm, c_l,-m = -sqrt2 (-1)^m Im a_lm.
std::vector<double> real_sh(const ShCoefficients& coefficients, int bands);

// sh_analysis as one bare libsharp call (no checks, no RAII owners): the
// bench's baseline for what the wrapper costs.
ShCoefficients sh_analysis_unwrapped(const RingMap& map, int lmax);

}  // namespace fogmap
