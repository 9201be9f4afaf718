#include "core/surface.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/airlight.h"
#include "core/angles.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/psf.h"
#include "core/table2d.h"
#include "core/zonal.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

// k_l(T) = 2 pi int_0^pi J(T, g) P_l(cos g) dg: the spectrum of e^T times
// the airlight kernel J / sin g (sin g of the measure cancels 1/sin g).
std::vector<double> airlight_kernel_spectrum(double tsp, int lmax) {
    return zonal_multipliers([tsp](double g) { return airlight_integral_infinite(tsp, std::max(g, kMinGamma)); }, lmax);
}

// The same spectrum for the Henyey-Greenstein airlight (docs/design.md
// section 19): J = 2 pi sin(gamma) e^T PSF_hg / T, which is the isotropic J
// at g = 0; at T -> 0 its limit, taken at T = 1e-9.
std::vector<double> hg_airlight_kernel_spectrum(double tsp, double hg_g, int lmax) {
    const double t = std::max(tsp, 1e-9);
    const double max_panel = psf_hg_panel(hg_g);
    return zonal_multipliers([t, hg_g](double g) { return 2.0 * kPi * stable_sin(std::max(g, kMinGamma)) * psf_hg_depth_unattenuated(g, t, INFINITY, hg_g) / t; },
                             lmax, kPi, max_panel);
}

// e^T G(T, theta) is the kernel's series with the lobe's multipliers as
// its weights (Funk-Hecke): zonal_reconstruct(kernel, lobe, theta).

void check_exponent(double n) {
    if (!(n >= 0.0) || !std::isfinite(n)) throw_invalid("Phong exponent must be finite and >= 0");
}
}  // namespace

double g_series(double tsp, double theta, double n, int lmax) {
    if (!(tsp >= 0.0) || !std::isfinite(tsp)) throw_invalid("G: Tsp must be finite and >= 0");
    check_exponent(n);
    const auto kernel = airlight_kernel_spectrum(tsp, lmax);
    const auto lobe = zonal_cosine_power(n, lmax);
    return std::exp(-tsp) * std::max(0.0, zonal_reconstruct(kernel, lobe, std::clamp(theta, 0.0, kPi)));
}

SurfaceTables::SurfaceTables(double phong_exponent, int nt, int ntheta, double tmax, double hg_g)
    : n_(phong_exponent), hg_g_(hg_g), nt_(nt), ntheta_(ntheta), tmax_(tmax) {
    if (!(hg_g > -1.0 && hg_g < 1.0)) throw_invalid("G tables: g must lie in (-1, 1)");
    check_exponent(phong_exponent);
    if (nt < 2 || ntheta < 2 || nt > 1024 || ntheta > 1024) throw_invalid("G table size must be between 2 and 1024 per axis");
    if (!(tmax > 0.0) || !std::isfinite(tmax)) throw_invalid("G table tmax must be finite and > 0");
    // Band limit of the series: the Phong lobe's spectrum falls like
    // exp(-l^2 / 2n), the cosine's like l^-5/2; 256 bands leave < 1e-4
    // (measured against 1024 bands: worst 8e-5, at theta = pi/2, n = 1).
    const int lmax = 256;
    const auto lobe0 = zonal_cosine_power(1.0, lmax);
    const auto loben = zonal_cosine_power(phong_exponent, lmax);
    g0_.resize(static_cast<size_t>(nt) * ntheta);
    gn_.resize(g0_.size());
    parallel_for(nt, [&](int i) {
        const double t = tmax * std::pow(static_cast<double>(i) / (nt - 1), 2);
        const auto kernel = hg_g == 0.0 ? airlight_kernel_spectrum(t, lmax) : hg_airlight_kernel_spectrum(t, hg_g, lmax);
        for (int j = 0; j < ntheta; ++j) {
            const double theta = kPi * j / (ntheta - 1);
            const size_t k = static_cast<size_t>(i) * ntheta + j;
            g0_[k] = static_cast<float>(std::max(0.0, zonal_reconstruct(kernel, lobe0, theta)));
            gn_[k] = static_cast<float>(std::max(0.0, zonal_reconstruct(kernel, loben, theta)));
        }
    });
}

double SurfaceTables::lookup(const std::vector<float>& table, double tsp, double theta) const {
    return std::exp(-tsp) * bilinear_lookup(table, nt_, ntheta_, std::sqrt(std::clamp(tsp / tmax_, 0.0, 1.0)), theta / kPi);
}

SurfaceRadiance surface_radiance(const SurfacePoint& p, const SurfaceTables& tables) {
    if (!(p.dsp > 0.0) || !std::isfinite(p.dsp)) throw_invalid("Dsp must be finite and > 0");
    if (!(p.beta >= 0.0) || !std::isfinite(p.beta)) throw_invalid("beta must be finite and >= 0");
    const double tsp = p.beta * p.dsp;
    const double attenuation = std::exp(-tsp) / (p.dsp * p.dsp);
    const double airlight_scale = p.beta / (2.0 * kPi * p.dsp);  // b^2 / (2 pi Tsp), eq. 17-18
    SurfaceRadiance r{};
    r.diffuse_direct = p.i0 * p.kd * attenuation * std::max(0.0, std::cos(p.theta_s));
    r.specular_direct = p.i0 * p.ks * attenuation * std::pow(std::max(0.0, std::cos(p.theta_s_prime)), tables.phong_exponent());
    if (p.beta > 0.0) {
        r.diffuse_airlight = p.i0 * p.kd * airlight_scale * tables.g0(tsp, p.theta_s);
        r.specular_airlight = p.ks == 0.0 ? 0.0 : p.i0 * p.ks * airlight_scale * tables.gn(tsp, p.theta_s_prime);
    }
    return r;
}

}  // namespace fogmap
