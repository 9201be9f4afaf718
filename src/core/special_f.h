// The paper's special function F(u, v) (eq. 10) and its tabulated form.
#pragma once
#include <string>
#include <vector>

namespace fogmap {

// F(u, v) = integral_0^v exp(-u tan x) dx, eq. 10, in double by adaptive
// Gauss-Legendre quadrature (relative error ~1e-14). Domain: u >= 0,
// v in [0, pi/2]; F(0, v) = v exactly. Throws Error outside the domain.
double special_f(double u, double v);

enum class Interpolation { Nearest, Bilinear };
Interpolation parse_interpolation(const std::string& name);  // "nearest" | "bilinear"
const char* to_string(Interpolation interpolation);

// F sampled on a regular grid, as a shader's 2D texture holds it: nu x nv
// samples at the grid nodes u_i = i umax/(nu-1), v_j = j (pi/2)/(nv-1).
// Lookups clamp to the grid (u > umax reads the edge), as a texture with
// clamp-to-edge does. The paper uses 64 x 64 over u in [0, 10] (section 5).
class FTable {
public:
    FTable(int nu = 64, int nv = 64, double umax = 10.0, Interpolation interpolation = Interpolation::Bilinear);
    double operator()(double u, double v) const;
    int nu() const { return nu_; }
    int nv() const { return nv_; }
    double umax() const { return umax_; }
    Interpolation interpolation() const { return interpolation_; }
    const std::vector<float>& samples() const { return samples_; }  // row-major, v fastest

private:
    int nu_, nv_;
    double umax_;
    Interpolation interpolation_;
    std::vector<float> samples_;  // float, as the texture would hold it
};

}  // namespace fogmap
