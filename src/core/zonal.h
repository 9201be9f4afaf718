// Zonal multipliers: every filter here depends only on the angle gamma to
// its axis, so by Funk-Hecke it scales SH band l by
//     Lambda_l = 2 pi integral_0^pi K(gamma) P_l(cos gamma) sin(gamma) dgamma.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace fogmap {

// acc[l] += w P_l(x), l = 0..lmax, by the Legendre recurrence
// l P_l = (2l-1) x P_(l-1) - (l-1) P_(l-2).
inline void add_legendre(double x, double w, int lmax, double* acc) {
    double p0 = 1.0, p1 = x;
    acc[0] += w;
    if (lmax >= 1) acc[1] += w * x;
    for (int l = 2; l <= lmax; ++l) {
        const double p2 = ((2.0 * l - 1.0) * x * p1 - (l - 1.0) * p0) / l;
        acc[l] += w * p2;
        p0 = p1;
        p1 = p2;
    }
}

// Lambda_0..lmax of any zonal kernel, given K(gamma) sin(gamma) (bounded).
// Composite 20-point Gauss-Legendre: one panel per wavelength of P_lmax and
// geometric panels towards gamma = 0, where a 1/gamma kernel gives a
// gamma log(gamma) term in K sin gamma. Relative error ~1e-10 for the PSF.
// A kernel that vanishes beyond `upper` (a clamped lobe: pi/2) is
// integrated over [0, upper] only, so that its kink there is a panel edge.
// `max_panel` caps the panels' width for a kernel with a feature narrower
// than pi/16 away from gamma = 0 (the HG phase's forward lobe).
std::vector<double> zonal_multipliers(const std::function<double(double)>& kernel_times_sin, int lmax, double upper = 3.141592653589793,
                                      double max_panel = 3.141592653589793 / 16);

std::vector<double> zonal_psf_exact(double tsv, int lmax);
std::vector<double> zonal_npsf(int lmax);
std::vector<double> zonal_psf_factored(double tsv, int lmax);  // Tsv e^-Tsv * zonal_npsf
// Clamped cosine max(cos, 0) (Ramamoorthi-Hanrahan 2001): A_0 = pi, A_1 = 2pi/3, ...
std::vector<double> zonal_clamped_cosine(int lmax);
// Normalised Phong lobe (s+1)/(2 pi) max(cos, 0)^s, s >= 0: Lambda_0 = 1.
std::vector<double> zonal_phong(double exponent, int lmax);
// Unnormalised lobe max(cos, 0)^s: 2 pi integral_0^1 x^s P_l(x) dx.
std::vector<double> zonal_cosine_power(double exponent, int lmax);

// Band-limit tapers w_l (l = 0..lmax) that damp the ringing of a truncated
// series (docs/design.md section 3, fact 4). None: all 1. Hann: cos^2(pi l / (2 (lmax+1))).
// Lanczos: sinc(l / (lmax+1)).
enum class Window { None, Hann, Lanczos };
Window parse_window(const std::string& name);
const char* to_string(Window window);
std::vector<double> window_weights(Window window, int lmax);

// The kernel itself, reconstructed from Lambda_l: K(gamma) =
// sum_l (2l+1)/(4 pi) Lambda_l w_l P_l(cos gamma). What a band-limited
// convolution actually applies; used to measure ringing.
double zonal_reconstruct(const std::vector<double>& lambda, const std::vector<double>& weights, double gamma);

}  // namespace fogmap
