#include "core/brdf.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/error.h"

namespace fogmap {
namespace {

constexpr double kPi = std::numbers::pi;

// Rotates v about the z axis (then y) by -angle: MERL's change to the half-vector frame.
void rotate_z(double v[3], double angle) {
    const double c = std::cos(angle), s = std::sin(angle), x = v[0], y = v[1];
    v[0] = c * x + s * y, v[1] = -s * x + c * y;
}
void rotate_y(double v[3], double angle) {
    const double c = std::cos(angle), s = std::sin(angle), x = v[0], z = v[2];
    v[0] = c * x - s * z, v[2] = s * x + c * z;
}

}  // namespace

TabulatedBrdf::TabulatedBrdf() {
    for (auto& c : raw) c.assign(kBins, 0.0);
}

void half_difference(const double in[3], const double out[3], double& theta_h, double& theta_d, double& phi_d) {
    double h[3] = {in[0] + out[0], in[1] + out[1], in[2] + out[2]};
    const double n = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    if (n < 1e-300) {  // opposite directions: no half vector (below the horizon anyway)
        theta_h = kPi / 2, theta_d = kPi / 2, phi_d = 0;
        return;
    }
    for (double& v : h) v /= n;
    theta_h = std::acos(std::clamp(h[2], -1.0, 1.0));
    const double phi_h = std::atan2(h[1], h[0]);
    double d[3] = {in[0], in[1], in[2]};
    rotate_z(d, phi_h);
    rotate_y(d, theta_h);
    theta_d = std::acos(std::clamp(d[2], -1.0, 1.0));
    phi_d = std::atan2(d[1], d[0]);
}

int theta_h_bin(double theta_h) {
    if (!(theta_h > 0)) return 0;
    const int i = static_cast<int>(std::sqrt(theta_h / (kPi / 2)) * TabulatedBrdf::kThetaH);
    return std::clamp(i, 0, TabulatedBrdf::kThetaH - 1);
}
int theta_d_bin(double theta_d) {
    const int i = static_cast<int>(theta_d / (kPi / 2) * TabulatedBrdf::kThetaD);
    return std::clamp(i, 0, TabulatedBrdf::kThetaD - 1);
}
int phi_d_bin(double phi_d) {
    if (phi_d < 0) phi_d += kPi;  // reciprocity: phi_d and phi_d + pi are one bin
    const int i = static_cast<int>(phi_d / kPi * TabulatedBrdf::kPhiD);
    return std::clamp(i, 0, TabulatedBrdf::kPhiD - 1);
}
double theta_h_centre(int bin) {
    const double u = (bin + 0.5) / TabulatedBrdf::kThetaH;
    return u * u * (kPi / 2);
}
double theta_d_centre(int bin) { return (bin + 0.5) / TabulatedBrdf::kThetaD * (kPi / 2); }
double phi_d_centre(int bin) { return (bin + 0.5) / TabulatedBrdf::kPhiD * kPi; }

TabulatedBrdf TabulatedBrdf::from_function(const std::function<std::array<double, 3>(double, double, double)>& f) {
    TabulatedBrdf b;
    for (int i = 0; i < kThetaH; ++i)
        for (int j = 0; j < kThetaD; ++j)
            for (int k = 0; k < kPhiD; ++k) {
                const std::array<double, 3> v = f(theta_h_centre(i), theta_d_centre(j), phi_d_centre(k));
                for (int c = 0; c < 3; ++c) b.raw[c][index(i, j, k)] = v[c] / kScale[c];
            }
    return b;
}

std::array<double, 3> TabulatedBrdf::value(const double in[3], const double out[3]) const {
    if (in[2] <= 0 || out[2] <= 0) return {0, 0, 0};
    double th, td, pd;
    half_difference(in, out, th, td, pd);
    const size_t i = index(theta_h_bin(th), theta_d_bin(td), phi_d_bin(pd));
    return {raw[0][i] * kScale[0], raw[1][i] * kScale[1], raw[2][i] * kScale[2]};
}

std::array<double, 3> TabulatedBrdf::value(double theta_i, double phi_i, double theta_o, double phi_o) const {
    const double in[3] = {std::sin(theta_i) * std::cos(phi_i), std::sin(theta_i) * std::sin(phi_i), std::cos(theta_i)};
    const double out[3] = {std::sin(theta_o) * std::cos(phi_o), std::sin(theta_o) * std::sin(phi_o), std::cos(theta_o)};
    return value(in, out);
}

void validate_brdf(const TabulatedBrdf& brdf, const std::string& what) {
    static const char* names[3] = {"red", "green", "blue"};
    for (int c = 0; c < 3; ++c)
        for (size_t i = 0; i < brdf.raw[c].size(); ++i) {
            const double v = brdf.raw[c][i];
            if (std::isfinite(v) && v >= 0 && v * TabulatedBrdf::kScale[c] <= kLargestBrdfValue) continue;
            const int th = static_cast<int>(i / (TabulatedBrdf::kThetaD * TabulatedBrdf::kPhiD)), td = static_cast<int>(i / TabulatedBrdf::kPhiD % TabulatedBrdf::kThetaD),
                      pd = static_cast<int>(i % TabulatedBrdf::kPhiD);
            const char* kind = !std::isfinite(v) ? "non-finite" : v < 0 ? "negative" : "larger than any BRDF (above 1e30; its slices would overflow float)";
            char value[32];
            std::snprintf(value, sizeof value, "%g", v * TabulatedBrdf::kScale[c]);
            throw Error(Error::Kind::BadInput, what + ": " + kind + " " + names[c] + " value " + value +
                                                   " at bin (theta_h " + std::to_string(th) + ", theta_d " + std::to_string(td) + ", phi_d " +
                                                   std::to_string(pd) + ")");
        }
}

namespace {
// The in/out pair of a bin centre (half/difference angles back to the local frame).
void bin_directions(double theta_h, double theta_d, double phi_d, double in[3], double out[3]) {
    // In the half-vector frame the incident direction is d(theta_d, phi_d)
    // and the outgoing one its mirror about the half vector (z).
    double d[3] = {std::sin(theta_d) * std::cos(phi_d), std::sin(theta_d) * std::sin(phi_d), std::cos(theta_d)};
    double o[3] = {-d[0], -d[1], d[2]};
    rotate_y(d, -theta_h);
    rotate_y(o, -theta_h);
    for (int i = 0; i < 3; ++i) in[i] = d[i], out[i] = o[i];
}
}  // namespace

TabulatedBrdf lambertian_brdf(double kd) {
    return TabulatedBrdf::from_function([&](double, double, double) { return std::array<double, 3>{kd, kd, kd}; });
}

TabulatedBrdf phong_brdf(double kd, double ks, double n) {
    return TabulatedBrdf::from_function([&](double th, double td, double pd) {
        double in[3], out[3];
        bin_directions(th, td, pd, in, out);
        if (in[2] <= 1e-6 || out[2] <= 0) return std::array<double, 3>{0, 0, 0};
        const double mirror[3] = {-out[0], -out[1], out[2]};
        const double cos_r = std::max(0.0, in[0] * mirror[0] + in[1] * mirror[1] + in[2] * mirror[2]);
        const double v = kd + ks * std::pow(cos_r, n) / in[2];  // fr cos(theta_i) = ks cos^n(theta_r), eq. 18
        return std::array<double, 3>{v, v, v};
    });
}

TabulatedBrdf ggx_brdf(std::array<double, 3> kd, std::array<double, 3> f0, double alpha) {
    const double a2 = alpha * alpha;
    return TabulatedBrdf::from_function([&](double th, double td, double pd) {
        double in[3], out[3];
        bin_directions(th, td, pd, in, out);
        std::array<double, 3> v{0, 0, 0};
        if (in[2] <= 0 || out[2] <= 0) return v;
        const double ch = std::cos(th), denom = ch * ch * (a2 - 1) + 1;
        const double D = a2 / (kPi * denom * denom);
        auto lambda = [&](double c) { return 0.5 * (-1 + std::sqrt(1 + a2 * (1 - c * c) / (c * c))); };
        const double G = 1 / (1 + lambda(in[2]) + lambda(out[2]));
        const double fresnel = std::pow(1 - std::cos(td), 5);
        for (int c = 0; c < 3; ++c) v[c] = kd[c] + D * G * (f0[c] + (1 - f0[c]) * fresnel) / (4 * in[2] * out[2]);
        return v;
    });
}

}  // namespace fogmap
