#include "sh/sh_transform.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

extern "C" {
#include <libsharp/sharp.h>
#include <libsharp/sharp_almhelpers.h>
#include <libsharp/sharp_geomhelpers.h>
}

namespace fogmap {
namespace {

// Owners of libsharp's C descriptors.
struct Geometry {
    sharp_geom_info* info = nullptr;
    Geometry(int height, int width, double phi0) { sharp_make_fejer1_geom_info(height, width, phi0, 1, width, &info); }
    ~Geometry() { sharp_destroy_geom_info(info); }
    Geometry(const Geometry&) = delete;
    Geometry& operator=(const Geometry&) = delete;
};

struct AlmLayout {
    sharp_alm_info* info = nullptr;
    explicit AlmLayout(int lmax) { sharp_make_triangular_alm_info(lmax, lmax, 1, &info); }
    ~AlmLayout() { sharp_destroy_alm_info(info); }
    AlmLayout(const AlmLayout&) = delete;
    AlmLayout& operator=(const AlmLayout&) = delete;
};

}  // namespace

int max_exact_band(int height) { return std::max(0, (height - 1) / 2); }

std::vector<double> ring_weights(int height, int width) {
    // Fejer's first rule on theta_j = (j + 1/2) pi / n:
    // w_j = (2/n) [1 - 2 sum_{k=1}^{n/2} cos(2 k theta_j) / (4 k^2 - 1)].
    std::vector<double> w(height);
    for (int j = 0; j < height; ++j) {
        const double theta = (j + 0.5) * M_PI / height;
        double s = 0.0;
        for (int k = 1; k <= height / 2; ++k) s += std::cos(2.0 * k * theta) / (4.0 * k * k - 1.0);
        w[j] = 2.0 / height * (1.0 - 2.0 * s) * 2.0 * M_PI / width;
    }
    return w;
}

ShCoefficients sh_analysis(const RingMap& map, int lmax) {
    if (map.width < 1 || map.height < 1 || map.values.size() != static_cast<size_t>(map.width) * map.height)
        throw_invalid("SH analysis: map size mismatch");
    if (lmax < 0) throw_invalid("SH analysis: lmax must be >= 0");
    ShCoefficients out;
    out.lmax = lmax;
    out.alm.assign(ShCoefficients::count(lmax), {0.0, 0.0});
    Geometry geometry(map.height, map.width, map.phi0);
    AlmLayout layout(lmax);
    void* alm_ptr = out.alm.data();
    const void* map_ptr = map.values.data();
    sharp_execute(SHARP_MAP2ALM, 0, &alm_ptr, const_cast<void**>(&map_ptr), geometry.info, layout.info, SHARP_DP, nullptr, nullptr);
    return out;
}

ShCoefficients sh_analysis_cells(const RingMap& map, int lmax) {
    if (map.width < 1 || map.height < 1 || map.values.size() != static_cast<size_t>(map.width) * map.height)
        throw_invalid("SH analysis: map size mismatch");
    const int rings = 2 * map.height;
    std::vector<int> nph(rings, map.width), stride(rings, 1);
    std::vector<ptrdiff_t> ofs(rings);
    std::vector<double> phi0(rings, map.phi0), theta(rings), weight(rings);
    for (int j = 0; j < map.height; ++j) {
        const double u0 = std::cos((j + 1.0) * M_PI / map.height), u1 = std::cos(j * M_PI / map.height);
        const double mid = 0.5 * (u0 + u1), half = 0.5 * (u1 - u0);
        for (int k = 0; k < 2; ++k) {
            const int r = 2 * j + k;
            ofs[r] = static_cast<ptrdiff_t>(j) * map.width;  // both nodes read row j
            theta[r] = std::acos(mid + (k ? 1.0 : -1.0) * half / std::sqrt(3.0));
            weight[r] = half * 2.0 * M_PI / map.width;
        }
    }
    sharp_geom_info* geometry = nullptr;
    sharp_make_geom_info(rings, nph.data(), ofs.data(), stride.data(), phi0.data(), theta.data(), weight.data(), &geometry);
    ShCoefficients out;
    out.lmax = lmax;
    out.alm.assign(ShCoefficients::count(lmax), {0.0, 0.0});
    AlmLayout layout(lmax);
    void* alm_ptr = out.alm.data();
    const void* map_ptr = map.values.data();
    sharp_execute(SHARP_MAP2ALM, 0, &alm_ptr, const_cast<void**>(&map_ptr), geometry, layout.info, SHARP_DP, nullptr, nullptr);
    sharp_destroy_geom_info(geometry);
    // The azimuthal box: the mean of e^{-i m phi} over a pixel is sinc(m pi / W).
    for (int m = 1; m <= lmax; ++m) {
        const double x = m * M_PI / map.width, sinc = std::sin(x) / x;
        for (int l = m; l <= lmax; ++l) out.at(l, m) *= sinc;
    }
    return out;
}

RingMap sh_synthesis(const ShCoefficients& coefficients, int width, int height, double phi0) {
    RingMap map;
    map.width = width;
    map.height = height;
    map.phi0 = phi0;
    map.values.assign(static_cast<size_t>(width) * height, 0.0);
    Geometry geometry(height, width, phi0);
    AlmLayout layout(coefficients.lmax);
    const void* alm_ptr = coefficients.alm.data();
    void* map_ptr = map.values.data();
    sharp_execute(SHARP_ALM2MAP, 0, const_cast<void**>(&alm_ptr), &map_ptr, geometry.info, layout.info, SHARP_DP, nullptr, nullptr);
    return map;
}

ShCoefficients sh_multiply(const ShCoefficients& in, const std::vector<double>& multiplier, int lmax_out) {
    ShCoefficients out;
    out.lmax = lmax_out;
    out.alm.assign(ShCoefficients::count(lmax_out), {0.0, 0.0});
    const int lmax = std::min({in.lmax, lmax_out, static_cast<int>(multiplier.size()) - 1});
    for (int m = 0; m <= lmax; ++m)
        for (int l = m; l <= lmax; ++l) out.at(l, m) = multiplier[l] * in.at(l, m);
    return out;
}

std::vector<double> real_sh(const ShCoefficients& c, int bands) {
    std::vector<double> out;
    const double root2 = std::sqrt(2.0);
    for (int l = 0; l < bands; ++l)
        for (int m = -l; m <= l; ++m) {
            if (l > c.lmax) {
                out.push_back(0.0);
                continue;
            }
            const int am = std::abs(m);
            const double sign = am % 2 ? -1.0 : 1.0;
            const std::complex<double> a = c.at(l, am);
            out.push_back(m == 0 ? a.real() : m > 0 ? root2 * sign * a.real() : -root2 * sign * a.imag());
        }
    return out;
}

ShCoefficients sh_analysis_unwrapped(const RingMap& map, int lmax) {
    ShCoefficients out;
    out.lmax = lmax;
    out.alm.assign(ShCoefficients::count(lmax), {0.0, 0.0});
    sharp_geom_info* geom;
    sharp_alm_info* alm;
    sharp_make_fejer1_geom_info(map.height, map.width, map.phi0, 1, map.width, &geom);
    sharp_make_triangular_alm_info(lmax, lmax, 1, &alm);
    void* a = out.alm.data();
    const void* m = map.values.data();
    sharp_execute(SHARP_MAP2ALM, 0, &a, const_cast<void**>(&m), geom, alm, SHARP_DP, nullptr, nullptr);
    sharp_destroy_alm_info(alm);
    sharp_destroy_geom_info(geom);
    return out;
}

}  // namespace fogmap
