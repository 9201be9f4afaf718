// The per-pixel truth of a zonal convolution, by direct quadrature over the
// input's pixels (no SH, none of the library's integrators): the reference
// of the tests and of fogmap bench.
//     out(o) = sum over input pixels p of L_p * integral_p K(angle(o, omega)) d omega,
// the map taken as constant over each pixel (docs/design.md section 8).
// Uniform sub-cells of each cell in (sin lat, lon), n x n with n from the
// cell's distance to o, a 2x2 Gauss rule in each (quartered 6 levels deep
// where the kernel's kink crosses; the midpoint alone for a cell small
// against its distance); for the cell that contains o, the kernel's 1/gamma
// core integrated in polar coordinates around o (ray lengths by bisection).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <mutex>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/image.h"
#include "core/parallel.h"

namespace fogmap::reference {

struct RefKernel {
    std::function<double(double)> k;  // K(gamma)
    double core = 0.0;                // K ~ core / gamma at 0
    double width = 1.0;               // narrowest feature (rad), sets the sub-sampling
    double kink = -1.0;               // angle of a kink in K (pi/2 for a clamped lobe), -1 if none
    // The feature scale at gamma where it grows away from the axis (a power
    // tail: GGX), in place of `width` there; empty: `width` everywhere.
    std::function<double(double)> width_at;
    double support = 3.141592653589793;  // K = 0 beyond this angle (a clamped lobe: pi/2)
};

namespace detail {
constexpr double kPi = std::numbers::pi;
struct V3 {
    double x, y, z;
};
inline V3 dir(double u, double lon) {
    const double c = std::sqrt(std::max(0.0, 1 - u * u));
    return {std::sin(lon) * c, u, std::cos(lon) * c};
}
inline double ang(const V3& a, const V3& b) {
    const V3 c{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
    return std::atan2(std::sqrt(c.x * c.x + c.y * c.y + c.z * c.z), a.x * b.x + a.y * b.y + a.z * b.z);
}
inline double lon_of(double x, int w) { return kPi - 2 * kPi * x / w; }
inline double u_of(double y, int h) { return std::sin(kPi / 2 - kPi * y / h); }

inline bool in_cell(const V3& p, double u0, double u1, double lon0, double lon1) {
    double l = std::atan2(p.x, p.z);
    while (l < lon0) l += 2 * kPi;
    while (l - 2 * kPi >= lon0) l -= 2 * kPi;
    return p.y >= u0 && p.y <= u1 && l <= lon1;
}

// integral over the cell of 1/gamma d omega, for o inside the cell.
inline double core_integral(const V3& o, double u0, double u1, double lon0, double lon1) {
    // Tangent frame at o.
    V3 e1 = std::abs(o.y) < 0.9 ? V3{-o.z, 0, o.x} : V3{1, 0, 0};
    double n = std::sqrt(e1.x * e1.x + e1.y * e1.y + e1.z * e1.z);
    e1 = {e1.x / n, e1.y / n, e1.z / n};
    const V3 e2{o.y * e1.z - o.z * e1.y, o.z * e1.x - o.x * e1.z, o.x * e1.y - o.y * e1.x};
    auto inside = [&](const V3& p) { return in_cell(p, u0, u1, lon0, lon1); };
    const int rays = 2048;
    double sum = 0.0;
    for (int i = 0; i < rays; ++i) {
        const double psi = (i + 0.5) * 2 * kPi / rays, cp = std::cos(psi), sp = std::sin(psi);
        auto at = [&](double g) {
            const double s = std::sin(g), c = std::cos(g);
            return V3{c * o.x + s * (cp * e1.x + sp * e2.x), c * o.y + s * (cp * e1.y + sp * e2.y), c * o.z + s * (cp * e1.z + sp * e2.z)};
        };
        double lo = 0.0, hi = 1e-6;
        while (inside(at(hi)) && hi < 1.0) lo = hi, hi *= 2;
        for (int k = 0; k < 60; ++k) {
            const double m = 0.5 * (lo + hi);
            (inside(at(m)) ? lo : hi) = m;
        }
        // integral_0^rho sin(g)/g dg = Si(rho), rho small: rho - rho^3/18 + rho^5/600.
        const double r = lo;
        sum += r - r * r * r / 18 + std::pow(r, 5) / 600;
    }
    return sum * 2 * kPi / rays;
}

// 2x2 Gauss over [u0, u1] x [lon0, lon1]; where the kink crosses and depth
// remains, the four quarters instead (the kink cuts only O(2^depth) of the
// 4^depth sub-cells, so the error falls as 4^-depth at linear cost).
template <class F>
double gauss_2x2(const F& f, double u0, double u1, double lon0, double lon1, int kink_depth, const RefKernel& k, const V3& o) {
    const double g2[2] = {0.5 - 0.5 / std::sqrt(3.0), 0.5 + 0.5 / std::sqrt(3.0)};
    if (kink_depth > 0) {
        const double um = 0.5 * (u0 + u1), lm = 0.5 * (lon0 + lon1);
        const double size = std::max(ang(dir(u0, lon0), dir(u1, lon1)), ang(dir(u0, lon1), dir(u1, lon0)));
        if (std::abs(ang(o, dir(um, lm)) - k.kink) < size)
            return gauss_2x2(f, u0, um, lon0, lm, kink_depth - 1, k, o) + gauss_2x2(f, um, u1, lon0, lm, kink_depth - 1, k, o) +
                   gauss_2x2(f, u0, um, lm, lon1, kink_depth - 1, k, o) + gauss_2x2(f, um, u1, lm, lon1, kink_depth - 1, k, o);
    }
    double sum = 0.0;
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) sum += f(dir(u0 + g2[a] * (u1 - u0), lon0 + g2[b] * (lon1 - lon0)));
    return sum * (u1 - u0) * (lon1 - lon0) / 4.0;
}

inline double cell_truth(const RefKernel& k, const V3& o, double u0, double u1, double lon0, double lon1) {
    const double um = 0.5 * (u0 + u1), lm = 0.5 * (lon0 + lon1);
    const V3 c = dir(um, lm);
    const double size = std::max(ang(dir(u0, lon0), dir(u1, lon1)), ang(dir(u0, lon1), dir(u1, lon0)));
    const double d = ang(o, c);
    if (d - size > k.support) return 0.0;  // wholly beyond the lobe's horizon
    const bool contains = k.core > 0 && d < size && in_cell(o, u0, u1, lon0, lon1);
    const bool at_kink = k.kink >= 0.0 && std::abs(d - k.kink) < size;
    const double width = k.width_at ? k.width_at(std::max(d - size, 0.0)) : k.width;
    // Small against its distance to o and the kernel's narrowest feature:
    // the midpoint rule (error about (size / scale)^2 / 24 of the cell's
    // curvature term, below 4e-5 here).
    if (!at_kink && d > 32.0 * size && 32.0 * size < width) return k.k(d) * (u1 - u0) * (lon1 - lon0);
    // n x n sub-cells, each with a 2 x 2 Gauss rule (error ~ (sub-cell / scale)^4):
    // enough that each spans a small part of the distance to o and of the
    // kernel's narrowest feature.
    const double scale = std::min(width, std::max(d - size, 0.25 * size));
    const int n = std::clamp(static_cast<int>(std::ceil(4.0 * size / scale)), 1, 64);
    // A cell the kink crosses: a smooth rule errs by O(sub-cell^2) on the
    // sub-cells it cuts, so those are cut in four, 6 levels deep.
    const int kink_depth = at_kink ? 6 : 0;
    auto f = [&](const V3& p) {
        const double g = ang(o, p);
        return contains ? k.k(g) - k.core / g : k.k(g);
    };
    double sum = 0.0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            sum += gauss_2x2(f, u0 + i * (u1 - u0) / n, u0 + (i + 1) * (u1 - u0) / n, lon0 + j * (lon1 - lon0) / n, lon0 + (j + 1) * (lon1 - lon0) / n,
                             kink_depth, k, o);
    if (contains) sum += k.core * core_integral(o, u0, u1, lon0, lon1);
    return sum;
}
}  // namespace detail

namespace detail {
// Each input cell's weight for output row yo of an out_w x out_h grid, at
// its column 0 (the grid is invariant under rotation by whole input
// columns, so column xo is these weights shifted by xo * W / out_w). The
// output pixel's meridian is a mirror of the grid: cell x and cell
// step - 1 - x (mod W), step = W / out_w, have one weight, made once.
inline std::vector<double> row_weights(const Image& in, const RefKernel& k, int out_w, int out_h, int yo) {
    const int w = in.width, h = in.height, step = w / out_w;
    const V3 o = dir(u_of(yo + 0.5, out_h), lon_of(0.5, out_w));
    std::vector<double> weight(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int mirror = ((step - 1 - x) % w + w) % w;
            if (mirror < x) continue;  // made with its mirror
            const double v = cell_truth(k, o, u_of(y + 1, h), u_of(y, h), lon_of(x + 1, w), lon_of(x, w));
            weight[static_cast<size_t>(y) * w + x] = v;
            weight[static_cast<size_t>(y) * w + mirror] = v;
        }
    return weight;
}

// sum over cells of weight * L, the map shifted by `shift` input columns;
// `mirrored`: the weights of the row mirrored in the equator, read upside
// down (a zonal kernel on a grid symmetric about the equator).
inline std::array<double, 3> weighted_sum(const Image& in, const std::vector<double>& weight, int shift, bool mirrored = false) {
    const int w = in.width, h = in.height;
    shift %= w;
    std::array<double, 3> acc{0, 0, 0};
    for (int y = 0; y < h; ++y) {
        const double* row = &weight[static_cast<size_t>(mirrored ? h - 1 - y : y) * w];
        const float* pixels = &in.rgb[3 * static_cast<size_t>(y) * w];
        // Cells x < w - shift read pixel x + shift; the rest wrap to x + shift - w.
        for (int x = 0; x < w; ++x) {
            const double wt = row[x];
            const float* p = pixels + 3 * (x < w - shift ? x + shift : x + shift - w);
            for (int c = 0; c < 3; ++c) acc[c] += wt * p[c];
        }
    }
    return acc;
}
}  // namespace detail

// The cell weights of one kernel on one pair of grids, kept for every map
// convolved with them (they do not depend on the map): key them by
// something that names the kernel ("phong:s=64"), one cache per kernel
// definition.
struct WeightCache {
    std::map<std::tuple<std::string, int, int, int, int>, std::vector<std::vector<double>>> rows;  // (key, out_w, out_h, in_w, in_h) -> weights of rows 0..(out_h+1)/2-1
    std::mutex mutex;
};

// The truth at chosen pixels (x, y) of an out_w x out_h grid whose width
// divides the input's: one set of cell weights per output row holding a
// chosen pixel.
inline std::vector<std::array<double, 3>> direct_at_pixels(const Image& in, const RefKernel& k, int out_w, int out_h,
                                                           const std::vector<std::pair<int, int>>& pixels) {
    const int step = in.width / out_w;
    std::vector<std::array<double, 3>> values(pixels.size(), {0, 0, 0});
    std::vector<int> rows;
    for (const auto& p : pixels) rows.push_back(p.second);
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    fogmap::parallel_for(static_cast<int>(rows.size()), [&](int r) {
        const std::vector<double> weight = detail::row_weights(in, k, out_w, out_h, rows[r]);
        for (size_t i = 0; i < pixels.size(); ++i)
            if (pixels[i].second == rows[r]) values[i] = detail::weighted_sum(in, weight, pixels[i].first * step);
    });
    return values;
}

// The truth on an out_w x out_h grid whose width divides the input's. Only
// the northern rows' weights are made: a southern row is its mirror image's
// read upside down. With a cache and a key, weights made for an earlier map
// are used again.
inline Image brute_force_convolution(const Image& in, const RefKernel& k, int out_w, int out_h, WeightCache* cache = nullptr, const std::string& key = "") {
    const int step = in.width / out_w;
    const int north = (out_h + 1) / 2;
    std::vector<std::vector<double>> made;
    std::vector<std::vector<double>>* weights = &made;
    std::unique_lock<std::mutex> lock;
    if (cache && !key.empty()) {
        lock = std::unique_lock<std::mutex>(cache->mutex);
        weights = &cache->rows[{key, out_w, out_h, in.width, in.height}];
    }
    if (weights->empty()) {
        weights->resize(north);
        fogmap::parallel_for(north, [&](int yo) { (*weights)[yo] = detail::row_weights(in, k, out_w, out_h, yo); });
    }
    Image out{out_w, out_h, PixelBuffer(static_cast<size_t>(out_w) * out_h * 3)};
    fogmap::parallel_for(out_h, [&](int yo) {
        const bool mirrored = yo >= north;
        const std::vector<double>& weight = (*weights)[mirrored ? out_h - 1 - yo : yo];
        for (int xo = 0; xo < out_w; ++xo) {
            const std::array<double, 3> v = detail::weighted_sum(in, weight, xo * step, mirrored);
            for (int c = 0; c < 3; ++c) out.rgb[3 * (static_cast<size_t>(yo) * out_w + xo) + c] = static_cast<float>(v[c]);
        }
    });
    return out;
}

// The prefiltering lobes, from their definitions: the clamped cosine
// max(cos, 0) and the normalised Phong lobe (s+1)/(2 pi) max(cos, 0)^s.
inline RefKernel clamped_cosine() {
    RefKernel k;
    k.k = [](double g) { return std::max(std::cos(g), 0.0); };
    k.kink = detail::kPi / 2;
    k.support = detail::kPi / 2;
    return k;
}

inline RefKernel phong(double s) {
    RefKernel k;
    k.k = [s](double g) { return std::cos(g) > 0 ? (s + 1) / (2 * detail::kPi) * std::pow(std::cos(g), s) : 0.0; };
    k.width = std::min(1.0, 1.0 / std::sqrt(std::max(s, 1.0)));
    if (s < 2) k.kink = detail::kPi / 2;  // cos^s is C^1 at the horizon for s >= 2
    return k;
}

// The GGX split-sum lobe from its definition, N D(gamma/2) max(cos gamma, 0)
// with D = alpha^2 / (pi (1 + (alpha^2 - 1) cos^2(gamma/2))^2), alpha =
// roughness^2. N from the closed form of integral D (n.l) d omega =
// 4 alpha^2 integral_{1/2}^1 (2t - 1) / (1 + a t)^2 dt, a = alpha^2 - 1
// (t = cos^2 of the half angle), = (4 alpha^2 / a^2) [2 ln(u1/u0) + (1 + alpha^2)(1/u1 - 1/u0)],
// u0 = (1 + alpha^2) / 2, u1 = alpha^2; by Simpson's rule in t where a -> 0 cancels it.
inline double ggx_normalisation(double alpha) {
    const double a2 = alpha * alpha, a = a2 - 1.0;
    double integral = 0.0;
    if (std::abs(a) > 0.05) {
        const double u0 = 0.5 * (1.0 + a2), u1 = a2;
        integral = 4.0 * a2 / (a * a) * (2.0 * std::log(u1 / u0) + (1.0 + a2) * (1.0 / u1 - 1.0 / u0));
    } else {
        const int n = 20000;
        auto f = [&](double t) { return (2.0 * t - 1.0) / ((1.0 + a * t) * (1.0 + a * t)); };
        double sum = f(0.5) + f(1.0);
        for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(0.5 + 0.5 * i / n);
        integral = 4.0 * a2 * sum * (0.5 / n) / 3.0;
    }
    return 1.0 / integral;
}

inline RefKernel ggx(double roughness) {
    const double alpha = roughness * roughness, norm = ggx_normalisation(alpha);
    RefKernel k;
    k.k = [alpha, norm](double g) {
        if (!(std::cos(g) > 0)) return 0.0;
        const double c = std::cos(0.5 * g);
        const double den = 1.0 + (alpha * alpha - 1.0) * c * c;
        return norm * alpha * alpha / (detail::kPi * den * den) * std::cos(g);
    };
    k.kink = detail::kPi / 2;
    k.support = detail::kPi / 2;
    // (alpha^2 + gamma^2/4)^-2 changes by its own size over sqrt(alpha^2 + gamma^2/4) / 2.
    k.width = 0.5 * alpha;
    k.width_at = [alpha](double g) { return 0.5 * std::sqrt(alpha * alpha + 0.25 * g * g); };
    return k;
}

// The truth at any direction o: every input pixel's cell integral.
inline std::array<double, 3> direct_at_direction(const Image& in, const RefKernel& k, double ox, double oy, double oz) {
    const int w = in.width, h = in.height;
    const detail::V3 o{ox, oy, oz};
    std::array<double, 3> acc{0, 0, 0};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float* p = &in.rgb[3 * (static_cast<size_t>(y) * w + x)];
            if (p[0] == 0.0f && p[1] == 0.0f && p[2] == 0.0f) continue;
            const double v = detail::cell_truth(k, o, detail::u_of(y + 1, h), detail::u_of(y, h), detail::lon_of(x + 1, w), detail::lon_of(x, w));
            for (int c = 0; c < 3; ++c) acc[c] += v * p[c];
        }
    return acc;
}

}  // namespace fogmap::reference
