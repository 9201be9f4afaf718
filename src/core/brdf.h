// Isotropic tabulated BRDFs (paper section 6.3) on the half-angle grid of
// the MERL measurements: theta_h (90 bins, sqrt-spaced), theta_d (90) and
// phi_d (180, reciprocity folds it to [0, pi)), RGB. Values are stored as
// the MERL file holds them ("raw") and scaled on lookup, so a file read and
// written back is bit-identical. Lookups are nearest-bin, as MERL's
// reference reader does.
#pragma once
#include <array>
#include <functional>
#include <string>
#include <vector>

namespace fogmap {

class TabulatedBrdf {
public:
    static constexpr int kThetaH = 90, kThetaD = 90, kPhiD = 180;
    static constexpr size_t kBins = static_cast<size_t>(kThetaH) * kThetaD * kPhiD;
    // MERL's channel scales: value = raw * scale.
    static constexpr double kScale[3] = {1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0};

    TabulatedBrdf();  // all zero
    // Fills every bin from f(theta_h, theta_d, phi_d) -> RGB, at the bin's
    // centre (theta_h at the centre of its sqrt-spaced bin).
    static TabulatedBrdf from_function(const std::function<std::array<double, 3>(double theta_h, double theta_d, double phi_d)>& f);

    // The BRDF (1/sr) for incident (theta_i, phi_i) and outgoing (theta_o,
    // phi_o), polar angles from the normal; 0 below the horizon.
    std::array<double, 3> value(double theta_i, double phi_i, double theta_o, double phi_o) const;
    // The same for unit vectors in the local frame (z = the normal).
    std::array<double, 3> value(const double in[3], const double out[3]) const;

    static size_t index(int theta_h_bin, int theta_d_bin, int phi_d_bin) { return (static_cast<size_t>(theta_h_bin) * kThetaD + theta_d_bin) * kPhiD + phi_d_bin; }
    // raw[c][index]: the file's numbers.
    std::array<std::vector<double>, 3> raw;
    // Bins the file marked unmeasured (MERL writes -1 there), read as 0.
    size_t unmeasured_bins = 0;
};

// The largest BRDF value (1/sr) a table may hold: beyond any physical
// material, and small enough that its slices and their convolutions stay
// finite in the float EXRs they are written to (FLT_MAX is 3.4e38).
constexpr double kLargestBrdfValue = 1e30;

// Half/difference angles of a pair of local directions (Rusinkiewicz).
void half_difference(const double in[3], const double out[3], double& theta_h, double& theta_d, double& phi_d);
// The bins MERL's reader uses.
int theta_h_bin(double theta_h);
int theta_d_bin(double theta_d);
int phi_d_bin(double phi_d);
// Bin centres (theta_h: the angle whose sqrt-index is the bin's centre).
double theta_h_centre(int bin);
double theta_d_centre(int bin);
double phi_d_centre(int bin);

// Throws fogmap::Error(BadInput) naming `what` (a file) at the first NaN,
// infinite, negative or larger than kLargestBrdfValue value (read_merl
// has already turned MERL's unmeasured bins, marked negative, into 0).
void validate_brdf(const TabulatedBrdf& brdf, const std::string& what);

// Analytic BRDFs as tables, for tests and demos.
// Lambertian: fr = kd (fogmap's surface model, eq. 17).
TabulatedBrdf lambertian_brdf(double kd);
// Phong as eq. 18: fr cos(theta_i) = ks cos^n(theta_r) (theta_r from the
// mirror direction), plus the Lambertian kd.
TabulatedBrdf phong_brdf(double kd, double ks, double n);
// Lambertian plus a GGX microfacet lobe (Cook-Torrance, Smith G, Schlick F):
// kd + D G F / (4 cos_i cos_o), roughness alpha, normal-incidence f0.
TabulatedBrdf ggx_brdf(std::array<double, 3> kd, std::array<double, 3> f0, double alpha);

}  // namespace fogmap
