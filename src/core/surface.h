// Surface radiance of a point-lit surface in the medium (section 4):
// Lambertian and Phong, eq. 13-18, through the tabulated G0 and Gn (eq. 16).
#pragma once
#include <vector>

namespace fogmap {

// G_n(T, theta), eq. 16, by Funk-Hecke: the airlight reaching the surface
// (a zonal kernel around the source direction, K = e^-T J(T, g) / sin g)
// seen through the lobe max(cos, 0)^n around the normal (n = 1, G0) or the
// reflected view direction (Phong, Gn):
//     G_n(T, theta) = e^-T sum_l (2l+1)/(4pi) k_l(T) c_l(n) P_l(cos theta),
// k_l = 2pi int J(T, g) P_l(cos g) dg, c_l = 2pi int_0^1 x^n P_l(x) dx.
// Series truncated at band `lmax`; the lobe's spectrum makes it converge.
double g_series(double tsp, double theta, double n, int lmax = 512);

// G0 (n = 1) and Gn tables as a shader holds them: e^T G sampled at
// T_i = tmax (i/(nt-1))^2 (dense near T = 0, where G changes fastest) and
// theta_j = pi j/(ntheta-1). Lookups are bilinear in (sqrt(T/tmax), theta/pi);
// beyond tmax, e^T G is held at its edge value (the e^-T factor stays exact).
class SurfaceTables {
public:
    // hg_g: the medium's Henyey-Greenstein asymmetry (0: isotropic, the paper's):
    // the airlight reaching the surface is then the HG PSF around the source.
    explicit SurfaceTables(double phong_exponent, int nt = 64, int ntheta = 128, double tmax = 20.0, double hg_g = 0.0);
    double g0(double tsp, double theta_s) const { return lookup(g0_, tsp, theta_s); }
    double gn(double tsp, double theta_s_prime) const { return lookup(gn_, tsp, theta_s_prime); }
    double phong_exponent() const { return n_; }
    double hg_g() const { return hg_g_; }
    int nt() const { return nt_; }
    int ntheta() const { return ntheta_; }
    double tmax() const { return tmax_; }
    // e^T G, row-major over T, theta fastest.
    const std::vector<float>& g0_samples() const { return g0_; }
    const std::vector<float>& gn_samples() const { return gn_; }

private:
    double lookup(const std::vector<float>& table, double tsp, double theta) const;
    double n_, hg_g_;
    int nt_, ntheta_;
    double tmax_;
    std::vector<float> g0_, gn_;
};

// One surface point lit by one isotropic point source.
struct SurfacePoint {
    double dsp;            // source-surface distance, > 0
    double beta;           // scattering coefficient, >= 0
    double i0 = 1.0;       // source intensity
    double theta_s;        // angle between the normal and the source direction
    double theta_s_prime;  // angle between the reflected view direction and the source direction
    double kd = 1.0;       // Lambertian BRDF value (fr = kd, as in eq. 17)
    double ks = 0.0;       // Phong coefficient (fr cos = ks cos^n, eq. 18)
};

struct SurfaceRadiance {
    double diffuse_direct, diffuse_airlight, specular_direct, specular_airlight;
    double total() const { return diffuse_direct + diffuse_airlight + specular_direct + specular_airlight; }
};

// Lp of eq. 17-18; the airlight terms are b^2 G / (2 pi T) = b G / (2 pi Dsp),
// which is exactly 0 at beta = 0.
SurfaceRadiance surface_radiance(const SurfacePoint& p, const SurfaceTables& tables);

}  // namespace fogmap
