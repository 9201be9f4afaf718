// Airlight point-spread functions (section 6.1-6.2).
#pragma once
#include <string>

namespace fogmap {

// PSF(gamma) for Dvp = inf (eq. 20): Dsv^2 La / I0, a function of gamma and
// Tsv only: Tsv e^-Tsv J(Tsv, gamma) / (2 pi sin gamma). Exact for every
// Tsv >= 0 (0 at Tsv = 0); tends to Tsv e^-Tsv / (4 gamma) as gamma -> 0.
double psf_exact(double gamma, double tsv);
// NPSF(gamma), eq. 21: the PSF at Tsv = 1 over e^-1.
double npsf(double gamma);
// The paper's factorisation, eq. 22: Tsv e^-Tsv NPSF(gamma). Exact only at Tsv = 1.
double psf_factored(double gamma, double tsv);

// The airlight between the viewer and a surface point at optical depth Tvp
// (eq. 5 at finite Dvp) from a unit source at optical distance Tsv, scaled
// like the PSF: Dsv^2 La / I0 = Tsv e^-Tsv J(Tsv, gamma, umax) / (2 pi sin gamma).
// Tvp = inf is psf_exact; Tvp -> 0 gives Tvp e^-Tsv / (4 pi), the light one
// short segment at the viewer scatters towards it (docs/design.md section 11).
// Bounded at gamma -> 0 for Tvp < Tsv (the segment stops short of the
// source); for Tvp > Tsv it has the PSF's core, for Tvp = Tsv half of it.
double psf_depth(double gamma, double tsv, double tvp);
double psf_depth_times_sin(double gamma, double tsv, double tvp);

// The same kernels times sin(gamma): bounded on [0, pi], what zonal
// quadrature integrates.
double psf_exact_times_sin(double gamma, double tsv);
double npsf_times_sin(double gamma);

// The Henyey-Greenstein phase function, normalised over the sphere.
double hg_phase(double g, double cos_theta);

// Single scattering with the Henyey-Greenstein phase function
//     p(theta) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos theta)^1.5)
// in place of the isotropic 1 / (4 pi): eq. 5 with the phase inside the
// integral, Dvp = inf, scaled like the PSF (docs/design.md section 19).
// g in (-1, 1); g = 0 is psf_exact to rounding. Tends to
// psf_hg_core(tsv, g) / gamma as gamma -> 0.
double psf_hg(double gamma, double tsv, double g);
double psf_hg_times_sin(double gamma, double tsv, double g);
// lim gamma PSF_hg: Tsv e^-Tsv E(g) / (2 pi (1 - g)), E the complete
// elliptic integral of the second kind of the phase's scale c = (1-g)/(1+g).
double psf_hg_core(double tsv, double g);
// The HG airlight in front of a surface at optical depth Tvp (eq. 5 at
// finite Dvp with the phase; Tvp = inf is psf_hg), and its 1/gamma core:
// psf_hg_core past the source (Tvp > Tsv), the scattering angles 0..pi/2
// of it for a ray ending at the source, none short of it.
double psf_hg_depth(double gamma, double tsv, double tvp, double g);
double psf_hg_depth_times_sin(double gamma, double tsv, double tvp, double g);
double psf_hg_core_at_depth(double tsv, double tvp, double g);
// psf_hg_depth times e^Tsv (no underflow at large Tsv: what the run-time basis fits).
double psf_hg_depth_unattenuated(double gamma, double tsv, double tvp, double g);
// The forward lobe's angular scale in gamma, 2 (1 - g) / (1 + g) (0 for g <= 0).
double psf_hg_width(double g);
// The widest panel zonal_multipliers may take over an HG kernel: half the
// forward lobe's width (its 20-point rule then resolves the lobe, Lambda_l
// to ~1e-12 of Lambda_0), at most the default pi / 16.
double psf_hg_panel(double g);

// A phase function by name: "isotropic" (g = 0) or "hg:g=G", -1 < G < 1.
// Returns g; throws InvalidArgument ("phase: ...") for anything else.
double parse_phase(const std::string& text);

// The airlight PSF a run uses: the exact one for its Tsv (eq. 20), or the
// paper's factorisation Tsv e^-Tsv NPSF (eq. 22), named "factored" or, as
// the paper names its kernel, "npsf".
enum class PsfModel { Exact, Factored };
PsfModel parse_psf_model(const std::string& name);  // exact | factored | npsf; throws InvalidArgument
const char* to_string(PsfModel model);

}  // namespace fogmap
