// An independent Monte Carlo reference for the airlight kernels of every
// scattering order, in the paper's geometry: the viewer at the origin of an
// infinite homogeneous medium (beta = 1), each environment pixel an
// isotropic point source at optical distance Tsv (docs/design.md section 19).
// It shares no code with the kernels (no F, no path integral): a photon
// walk, a phase sampler and a ray-sphere intersection. It also traces the
// other geometry an all-orders model may take, a ball of fog out to the
// environment (Geometry::Ball).
//
// By reciprocity the radiance the viewer sees along w from a source of
// intensity I at S is I psi_w(S), psi_w the track-length density of a
// pencil launched from the viewer along w. Sources of intensity
// L(w') Tsv^2 dw' on the sphere |x| = Tsv make the kernel Tsv^2 psi_w, so
//     Lambda_l = integral over the sphere of psi P_l(w . x/|x|) dA,
// estimated in a shell Tsv +- delta as the track length inside it over
// 2 delta (bias O(delta^2)). Each flight after k collisions is the order-k
// light: k = 0 is the direct e^-Tsv, k = 1 single scattering (the PSF),
// k >= 2 the higher orders. A flight's tally is its expected track length
// in the shell, integral e^-t over the ray (the sampled length only places
// the next collision), so an order costs no extra variance from its own flight.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

namespace fogmap::reference {

struct OrderMultipliers {
    // [order][l]: Lambda_l of the order-k light and its standard error.
    std::vector<std::vector<double>> mean, sigma;
    // [l]: the orders 2..max_order together (each walk's sum over them), and its standard error.
    std::vector<double> higher_mean, higher_sigma;
};

// Where the environment's light comes from:
//   PointSources  the paper's: isotropic point sources at optical distance
//                 Tsv in a medium that goes on past them (Dvp = inf);
//   Ball          fog out to the environment only: a sphere of radius Tsv
//                 whose inside face emits the map's radiance, no medium past
//                 it. A uniform map of radiance 1 in a medium of albedo 1
//                 gives radiance 1 (the white furnace: e^-Tsv + sum of the
//                 orders' Lambda_0 = 1).
enum class Geometry { PointSources, Ball };

struct PhotonTracerOptions {
    Geometry geometry = Geometry::PointSources;
    double tsv = 1.0;
    double g = 0.0;          // Henyey-Greenstein asymmetry
    double albedo = 1.0;
    int lmax = 8;
    int max_order = 2;       // orders 0..max_order are tallied; a walk stops after max_order collisions
    long long walks = 100000;
    double delta = 0.005;    // half the shell's thickness (optical units)
    std::uint64_t seed = 1;
};

namespace detail {
struct V3 {
    double x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// A direction at angle theta from u (cos theta drawn from the HG phase), uniform in azimuth.
inline V3 scatter(V3 u, double g, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    const double xi = uniform(rng), phi = 2.0 * std::numbers::pi * uniform(rng);
    double c;
    if (std::abs(g) < 1e-6) {
        c = 2.0 * xi - 1.0;
    } else {
        const double s = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi);
        c = std::clamp((1.0 + g * g - s * s) / (2.0 * g), -1.0, 1.0);
    }
    const double sn = std::sqrt(std::max(0.0, 1.0 - c * c));
    // A frame around u.
    const V3 a = std::abs(u.x) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
    V3 e1{u.y * a.z - u.z * a.y, u.z * a.x - u.x * a.z, u.x * a.y - u.y * a.x};
    const double n1 = std::sqrt(dot(e1, e1));
    e1 = (1.0 / n1) * e1;
    const V3 e2{u.y * e1.z - u.z * e1.y, u.z * e1.x - u.x * e1.z, u.x * e1.y - u.y * e1.x};
    return (sn * std::cos(phi)) * e1 + (sn * std::sin(phi)) * e2 + c * u;
}

// acc[l] += w P_l(z), l = 0..lmax, by the Legendre recurrence (the
// reference's own, not the library's).
inline void add_legendre(double z, double w, int lmax, std::vector<double>& acc) {
    double p0 = 1.0, p1 = z;
    acc[0] += w;
    if (lmax >= 1) acc[1] += w * z;
    for (int l = 2; l <= lmax; ++l) {
        const double p2 = ((2.0 * l - 1.0) * z * p1 - (l - 1.0) * p0) / l;
        acc[l] += w * p2;
        p0 = p1;
        p1 = p2;
    }
}

// Adds to acc[l] integral over t of the ray p + t u (t >= 0) inside the shell
// r0 <= |x| <= r1 of e^-t P_l(z . x/|x|) dt: the shell's one or two chords,
// each by 8-point Gauss.
inline void shell_tally(V3 p, V3 u, double r0, double r1, int lmax, std::vector<double>& acc) {
    static constexpr double x8[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                                     0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
    static constexpr double w8[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                                     0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
    // |p + t u|^2 = r^2: t = -b +- sqrt(b^2 - c), b = p.u, c = |p|^2 - r^2.
    const double b = dot(p, u), pp = dot(p, p);
    auto roots = [&](double r, double& lo, double& hi) {
        const double disc = b * b - (pp - r * r);
        if (disc <= 0.0) return false;
        const double s = std::sqrt(disc);
        lo = -b - s, hi = -b + s;
        return true;
    };
    double o0, o1, i0, i1;
    if (!roots(r1, o0, o1)) return;          // misses the outer sphere
    std::vector<std::pair<double, double>> chords;
    if (roots(r0, i0, i1)) {
        chords.push_back({o0, i0});           // in through the outer, out through the inner
        chords.push_back({i1, o1});
    } else {
        chords.push_back({o0, o1});           // grazes the shell without reaching the inner sphere
    }
    for (auto [a, c] : chords) {
        a = std::max(a, 0.0);
        if (!(c > a)) continue;
        const double half = 0.5 * (c - a), mid = 0.5 * (a + c);
        for (int i = 0; i < 8; ++i) {
            const double t = mid + half * x8[i];
            const V3 x = p + t * u;
            add_legendre(x.z / std::sqrt(dot(x, x)), w8[i] * half * std::exp(-t), lmax, acc);
        }
    }
}
}  // namespace detail

namespace detail {
// Distance along u from p (inside) to the sphere of radius r.
inline double exit_distance(V3 p, V3 u, double r) {
    const double b = dot(p, u), c = dot(p, p) - r * r;
    return -b + std::sqrt(std::max(0.0, b * b - c));
}
}  // namespace detail

// Lambda_l of each order 0..max_order, from o.walks pencils along +z
// (deterministic for a seed).
inline OrderMultipliers trace_orders(const PhotonTracerOptions& o) {
    using namespace detail;
    const int orders = o.max_order + 1;
    std::vector<std::vector<double>> sum(orders, std::vector<double>(o.lmax + 1, 0.0)), sum2 = sum;
    std::mt19937_64 rng(o.seed);
    std::exponential_distribution<double> flight(1.0);
    const double r0 = std::max(0.0, o.tsv - o.delta), r1 = o.tsv + o.delta;
    std::vector<double> acc(o.lmax + 1), higher(o.lmax + 1), hsum(o.lmax + 1, 0.0), hsum2(o.lmax + 1, 0.0);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (long long n = 0; n < o.walks; ++n) {
        V3 p{0, 0, 0}, u{0, 0, 1};
        double w = 1.0;
        std::fill(higher.begin(), higher.end(), 0.0);
        for (int k = 0; k < orders; ++k) {
            std::fill(acc.begin(), acc.end(), 0.0);
            // Ball: the flight leaves the ball uncollided with probability e^-s
            // and then sees the map where it meets the sphere; else it collides
            // inside (drawn from the exponential truncated to [0, s], the weight
            // carrying 1 - e^-s): every flight ends inside, none is lost.
            // Point sources: the flight's track length in the shell, over its thickness.
            const bool ball = o.geometry == Geometry::Ball;
            const double s = ball ? exit_distance(p, u, o.tsv) : 0.0, leave = ball ? std::exp(-s) : 0.0;
            if (ball) {
                const V3 x = p + s * u;
                add_legendre(x.z / std::sqrt(dot(x, x)), leave, o.lmax, acc);
            } else {
                shell_tally(p, u, r0, r1, o.lmax, acc);
            }
            const double per = ball ? 1.0 : 2.0 * o.delta;
            for (int l = 0; l <= o.lmax; ++l) {
                const double v = w * acc[l] / per;
                sum[k][l] += v;
                sum2[k][l] += v * v;
                if (k >= 2) higher[l] += v;
            }
            if (k + 1 == orders) break;
            if (ball) {
                const double t = -std::log1p(-uniform(rng) * (1.0 - leave));  // inverse of the truncated exponential
                p = p + std::min(t, s) * u;
            } else {
                p = p + flight(rng) * u;  // the next collision
            }
            u = scatter(u, o.g, rng);
            w *= ball ? o.albedo * (1.0 - leave) : o.albedo;
        }
        for (int l = 0; l <= o.lmax; ++l) hsum[l] += higher[l], hsum2[l] += higher[l] * higher[l];
    }
    OrderMultipliers r;
    r.mean = sum;
    r.sigma = sum;
    for (int k = 0; k < orders; ++k)
        for (int l = 0; l <= o.lmax; ++l) {
            const double m = sum[k][l] / o.walks, m2 = sum2[k][l] / o.walks;
            r.mean[k][l] = m;
            r.sigma[k][l] = std::sqrt(std::max(0.0, m2 - m * m) / o.walks);
        }
    r.higher_mean.resize(o.lmax + 1);
    r.higher_sigma.resize(o.lmax + 1);
    for (int l = 0; l <= o.lmax; ++l) {
        const double m = hsum[l] / o.walks, m2 = hsum2[l] / o.walks;
        r.higher_mean[l] = m;
        r.higher_sigma[l] = std::sqrt(std::max(0.0, m2 - m * m) / o.walks);
    }
    return r;
}

}  // namespace fogmap::reference
