#include "core/multiple_scattering.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"
#include "core/zonal.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr int kStrata = 16;                       // per dimension of the first collision's (distance, angle)
constexpr int kBatchWalks = kStrata * kStrata;    // one stratified set: the unit of the noise estimate
constexpr int kFirstRoundBatches = 64;
constexpr int kMaxRoundBatches = 2048;
constexpr double kRouletteFraction = 0.02;        // of the walk's first weight
constexpr long kMaxCollisions = 10'000'000;
// The walk tallies the bands while Lambda_l exceeds this many standard
// errors after its first round (the fit sees them all).
constexpr double kResolved = 4.0;

// SplitMix64 (Steele, Lea and Flood 2014): a counter-based stream, one per
// walk, so a walk's numbers do not depend on which thread runs it.
struct Stream {
    std::uint64_t state;
    double next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        z ^= z >> 31;
        return static_cast<double>(z >> 11) * 0x1.0p-53;  // [0, 1)
    }
};

struct Vec {
    double x, y, z;
};

// cos theta of the HG phase at the quantile xi (inversion of its CDF).
double hg_cosine(double g, double xi) {
    if (std::abs(g) < 1e-6) return 2.0 * xi - 1.0;
    const double s = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi);
    return std::clamp((1.0 + g * g - s * s) / (2.0 * g), -1.0, 1.0);
}

// The direction at cos theta = c and azimuth phi about the unit vector n,
// in the branchless orthonormal basis of Duff et al. (JCGT 2017).
Vec turn(Vec n, double c, double phi) {
    const double sign = std::copysign(1.0, n.z);
    const double a = -1.0 / (sign + n.z), b = n.x * n.y * a;
    const Vec t{1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
    const Vec s{b, sign + n.y * n.y * a, -n.y};
    const double sn = std::sqrt(std::max(0.0, 1.0 - c * c)), cp = sn * std::cos(phi), sp = sn * std::sin(phi);
    return {cp * t.x + sp * s.x + c * n.x, cp * t.y + sp * s.y + c * n.y, cp * t.z + sp * s.z + c * n.z};
}

// Distance from x (|x| <= r) along the unit u to the sphere |x| = r, without
// the cancellation of -b + sqrt(b^2 - c) when x is near the sphere and u points out.
double to_sphere(Vec x, Vec u, double r) {
    const double b = x.x * u.x + x.y * u.y + x.z * u.z;
    const double c = std::min(0.0, (x.x * x.x + x.y * x.y + x.z * x.z) - r * r);
    const double root = std::sqrt(b * b - c);
    return b > 0.0 ? -c / (b + root) : root - b;
}

// One stratified batch: the sums over its walks of each order >= 2's
// escaping weight times P_l of the point where it meets the map.
//
// The pencil leaves the viewer along +z. Its first collision is forced into
// the ball (weight 1 - e^-T) at a stratified quantile of e^-t, and scatters
// at a stratified quantile of the phase; its azimuth is 0 (the problem is
// symmetric about z). From there each flight escapes with probability
// e^-s (its expected contribution is tallied, for orders >= 2) and is
// otherwise forced to collide inside, its weight times albedo (1 - e^-s);
// a walk whose weight falls below a fiftieth of its first is played on by
// Russian roulette.
void walk_batch(const HigherOrderOptions& o, std::uint64_t batch, int lmax, double* sums) {
    const double radius = o.tsv, inside = -std::expm1(-o.tsv);
    const double w_first = o.albedo * inside, w_roulette = kRouletteFraction * w_first;
    for (int i = 0; i < kBatchWalks; ++i) {
        Stream rng{o.seed ^ ((batch * kBatchWalks + i + 1) * 0xd1b54a32d192ed03ULL)};
        const double q = (i % kStrata + rng.next()) / kStrata, xi = (i / kStrata + rng.next()) / kStrata;
        const double t1 = -std::log1p(-q * inside);
        Vec x{0.0, 0.0, std::min(t1, radius)};
        const double c1 = hg_cosine(o.g, xi);
        Vec u{std::sqrt(std::max(0.0, 1.0 - c1 * c1)), 0.0, c1};
        double w = w_first;
        for (long order = 1; order < kMaxCollisions; ++order) {
            const double s = to_sphere(x, u, radius), leave = std::exp(-s);
            if (order >= 2) {
                const double z = std::clamp((x.z + s * u.z) / radius, -1.0, 1.0);
                add_legendre(z, w * leave, lmax, sums);
            }
            w *= o.albedo * -std::expm1(-s);
            if (w < w_roulette) {
                if (w <= 0.0 || rng.next() * w_roulette >= w) break;
                w = w_roulette;
            }
            const double t = std::min(-std::log1p(-rng.next() * -std::expm1(-s)), s);  // e^-t truncated to [0, s]
            x = {x.x + t * u.x, x.y + t * u.y, x.z + t * u.z};
            u = turn(u, hg_cosine(o.g, rng.next()), 2.0 * kPi * rng.next());
        }
    }
}

// Least squares min |M x - y| over the columns `cols` of the m x n
// column-major M, by Householder QR (the lobes' columns are close to
// collinear: normal equations would square their condition).
std::vector<double> least_squares(const std::vector<double>& M, int m, const std::vector<int>& cols, std::vector<double> y) {
    const int p = static_cast<int>(cols.size());
    std::vector<double> R(static_cast<size_t>(m) * p);
    for (int j = 0; j < p; ++j) std::copy_n(&M[static_cast<size_t>(cols[j]) * m], m, &R[static_cast<size_t>(j) * m]);
    for (int k = 0; k < p && k < m; ++k) {
        double* c = &R[static_cast<size_t>(k) * m];
        double norm = 0.0;
        for (int i = k; i < m; ++i) norm += c[i] * c[i];
        norm = std::sqrt(norm);
        if (norm == 0.0) continue;
        const double alpha = c[k] > 0 ? -norm : norm;
        std::vector<double> v(c + k, c + m);
        v[0] -= alpha;
        double vv = 0.0;
        for (double e : v) vv += e * e;
        if (vv == 0.0) continue;
        auto reflect = [&](double* col) {
            double d = 0.0;
            for (int i = k; i < m; ++i) d += v[i - k] * col[i];
            d *= 2.0 / vv;
            for (int i = k; i < m; ++i) col[i] -= d * v[i - k];
        };
        for (int j = k; j < p; ++j) reflect(&R[static_cast<size_t>(j) * m]);
        reflect(y.data());
    }
    std::vector<double> x(p, 0.0);
    for (int k = std::min(p, m) - 1; k >= 0; --k) {
        double sum = y[k];
        for (int j = k + 1; j < p; ++j) sum -= R[static_cast<size_t>(j) * m + k] * x[j];
        const double diag = R[static_cast<size_t>(k) * m + k];
        x[k] = diag != 0.0 ? sum / diag : 0.0;
    }
    return x;
}

// The non-negative mixture of HG lobes closest to the walked multipliers in
// the chi-square of their standard errors: non-negative least squares by
// Lawson and Hanson's active set (Solving Least Squares Problems, 1974,
// ch. 23). The lobes' rho: 0 (the uniform kernel), 1 - 2^(-k/6) for
// k = 1..78 (dense where narrow lobes need it) as far as the walked bands
// resolve them, and -0.2 .. -0.9 for backward scattering (below).
void fit_lobes(HigherOrderMultipliers& r, double g) {
    // A lobe must have fallen to 1 % by the last walked band: one narrower
    // would be fitted to the bands' noise and extrapolated unchecked.
    const double rho_max = std::pow(0.01, 1.0 / std::max(1, r.lmax));
    // Backward lobes only as narrow as thrice-scattered light of a backward
    // phase (multipliers g^3l; twice is forward): a backward peak the walk's
    // noise could buy would be a feature at gamma = pi the medium lacks.
    std::vector<double> rho{0.0};
    for (double back : {-0.2, -0.4, -0.6, -0.8, -0.9})
        if (g < 0.0 && back >= g * g * g) rho.push_back(back);
    for (int k = 1; k <= 78; ++k)
        if (1.0 - std::exp2(-k / 6.0) <= rho_max) rho.push_back(1.0 - std::exp2(-k / 6.0));
    const int n = static_cast<int>(rho.size()), m = r.lmax + 1;
    // Rows weighted by 1 / sigma, floored at 1e-7 of the scale (a band known
    // to rounding must not dominate).
    std::vector<double> w(m), M(static_cast<size_t>(n) * m), y(m);
    for (int l = 0; l < m; ++l) {
        w[l] = 1.0 / std::max(r.sigma[l], 1e-7 * r.scale);
        y[l] = w[l] * r.lambda[l];
    }
    for (int k = 0; k < n; ++k)
        for (int l = 0; l < m; ++l) M[static_cast<size_t>(k) * m + l] = w[l] * (l == 0 ? 1.0 : std::pow(rho[k], l));
    std::vector<double> a(n, 0.0);
    std::vector<bool> passive(n, false);
    auto gradient = [&] {  // M^T (y - M a)
        std::vector<double> res(y);
        for (int k = 0; k < n; ++k)
            if (a[k] != 0.0)
                for (int l = 0; l < m; ++l) res[l] -= M[static_cast<size_t>(k) * m + l] * a[k];
        std::vector<double> g(n, 0.0);
        for (int k = 0; k < n; ++k)
            for (int l = 0; l < m; ++l) g[k] += M[static_cast<size_t>(k) * m + l] * res[l];
        return g;
    };
    for (int outer = 0; outer < 3 * n; ++outer) {
        const std::vector<double> g = gradient();
        int best = -1;
        for (int k = 0; k < n; ++k)
            if (!passive[k] && g[k] > 1e-12 * (1.0 + std::abs(g[k])) && (best < 0 || g[k] > g[best])) best = k;
        if (best < 0) break;
        passive[best] = true;
        for (int inner = 0; inner < 3 * n; ++inner) {
            std::vector<int> cols;
            for (int k = 0; k < n; ++k)
                if (passive[k]) cols.push_back(k);
            const std::vector<double> x = least_squares(M, m, cols, y);
            bool feasible = true;
            for (double v : x) feasible = feasible && v > 0.0;
            if (feasible) {
                for (size_t j = 0; j < cols.size(); ++j) a[cols[j]] = x[j];
                break;
            }
            // Step from a towards x until the first weight reaches 0; drop those at 0.
            double step = 1.0;
            for (size_t j = 0; j < cols.size(); ++j)
                if (x[j] <= 0.0) step = std::min(step, a[cols[j]] / (a[cols[j]] - x[j]));
            for (size_t j = 0; j < cols.size(); ++j) {
                a[cols[j]] += step * (x[j] - a[cols[j]]);
                if (a[cols[j]] <= 1e-300) a[cols[j]] = 0.0, passive[cols[j]] = false;
            }
        }
    }
    r.lobe_weight.clear(), r.lobe_rho.clear();
    for (int k = 0; k < n; ++k)
        if (a[k] > 0.0) r.lobe_weight.push_back(a[k]), r.lobe_rho.push_back(rho[k]);
    double chi2 = 0.0, worst = 0.0;
    for (int l = 0; l < m; ++l) {
        const double d = r.multiplier(l) - r.lambda[l];
        chi2 += d * d * w[l] * w[l];
        worst = std::max(worst, std::abs(d));
    }
    r.fit_chi2 = chi2 / m;
    r.fit_worst = r.scale > 0.0 ? worst / r.scale : 0.0;
}
}  // namespace

double HigherOrderMultipliers::multiplier(int l) const {
    double v = 0.0;
    for (size_t k = 0; k < lobe_weight.size(); ++k) v += lobe_weight[k] * (l == 0 ? 1.0 : std::pow(lobe_rho[k], l));
    return v;
}

std::vector<double> HigherOrderMultipliers::multipliers(int lmax_out) const {
    std::vector<double> out(lmax_out + 1);
    for (int l = 0; l <= lmax_out; ++l) out[l] = multiplier(l);
    return out;
}

int HigherOrderMultipliers::band_for(double fraction) const {
    int band = 0;
    for (size_t k = 0; k < lobe_weight.size(); ++k) {
        const double floor = fraction * scale, a = lobe_weight[k], rho = std::abs(lobe_rho[k]);
        if (a > floor && rho > 0.0) band = std::max(band, static_cast<int>(std::ceil(std::log(floor / a) / std::log(rho))));
    }
    return band;
}

double HigherOrderMultipliers::value(double gamma) const {
    // Each lobe's (1 - rho^2) / (4 pi (1 + rho^2 - 2 rho cos gamma)^1.5), with
    // 1 - cos = 2 sin^2(gamma/2) so a narrow peak loses no digits.
    const double s = std::sin(0.5 * gamma);
    double v = 0.0;
    for (size_t k = 0; k < lobe_weight.size(); ++k) {
        const double rho = lobe_rho[k], d = (1.0 - rho) * (1.0 - rho) + 4.0 * rho * s * s;
        v += lobe_weight[k] * (1.0 - rho * rho) / (4 * kPi * d * std::sqrt(d));
    }
    return v;
}

HigherOrderOptions higher_order_options(double tsv, double g, double albedo, double tolerance) {
    HigherOrderOptions o;
    o.tsv = tsv, o.g = g, o.albedo = albedo;
    o.sigma_target = std::max(tolerance, 1e-4);
    return o;
}

double higher_order_walk_length(double tsv, double g, double albedo) {
    const double diffusion = 0.5 * tsv * tsv * (1.0 - g) + tsv;
    return albedo < 1.0 ? std::min(diffusion, 4.0 / (1.0 - albedo) + tsv) : diffusion;
}

HigherOrderMultipliers higher_order_multipliers(const HigherOrderOptions& o, double single_lambda0) {
    if (!(o.tsv >= 0.0) || !std::isfinite(o.tsv)) throw_invalid("higher orders: tsv must be finite and >= 0");
    if (!(o.g > -1.0 && o.g < 1.0)) throw_invalid("higher orders: g must lie in (-1, 1)");
    if (!(o.albedo >= 0.0 && o.albedo <= 1.0)) throw_invalid("higher orders: albedo must lie in [0, 1]");
    if (const double n = higher_order_walk_length(o.tsv, o.g, o.albedo); n > kMaxHigherOrderWalk) {
        char what[320];
        std::snprintf(what, sizeof what,
                      "higher orders: at Tsv %g (g %g, albedo %g) a walk takes about %.0f collisions, beyond the %.0f fogmap walks "
                      "(the cost grows as Tsv^2): take a smaller Tsv, an albedo below 1, or single scattering",
                      o.tsv, o.g, o.albedo, n, kMaxHigherOrderWalk);
        throw_invalid(what);
    }
    const auto t0 = std::chrono::steady_clock::now();
    HigherOrderMultipliers r;
    r.lmax = 0;
    r.lambda = {0.0};
    r.sigma = {0.0};
    r.scale = single_lambda0;
    if (o.tsv == 0.0 || o.albedo == 0.0) return r;  // no medium, or nothing scatters twice

    int lmax = std::max(0, o.lmax_cap);
    std::vector<double> sum, sum2;             // over batches of the batch sums, and their squares
    long long batches = 0;
    int round_batches = kFirstRoundBatches;
    for (int round = 0;; ++round) {
        std::vector<std::vector<double>> b(round_batches, std::vector<double>(lmax + 1, 0.0));
        parallel_for(round_batches, [&](int k) { walk_batch(o, static_cast<std::uint64_t>(batches + k), lmax, b[k].data()); });
        sum.resize(lmax + 1, 0.0);
        sum2.resize(lmax + 1, 0.0);
        for (int k = 0; k < round_batches; ++k)  // in batch order: the same sums at any thread count
            for (int l = 0; l <= lmax; ++l) sum[l] += b[k][l], sum2[l] += b[k][l] * b[k][l];
        batches += round_batches;
        // Lambda_l = mean over walks; its standard error from the spread of the batch means.
        const double n = static_cast<double>(batches);
        r.lambda.assign(lmax + 1, 0.0);
        r.sigma.assign(lmax + 1, 0.0);
        for (int l = 0; l <= lmax; ++l) {
            const double mean = sum[l] / n, var = std::max(0.0, sum2[l] / n - mean * mean) / std::max(1.0, n - 1.0);
            r.lambda[l] = mean / kBatchWalks;
            r.sigma[l] = std::sqrt(var) / kBatchWalks;
        }
        r.scale = single_lambda0 + r.lambda[0];
        if (round == 0) {
            // The band: the last multiplier above kResolved standard errors (and
            // above 1e-6 of the scale); past it the tail.
            int last = 0;
            for (int l = 0; l <= lmax; ++l)
                if (r.lambda[l] > std::max(kResolved * r.sigma[l], 1e-6 * r.scale)) last = l;
                else break;
            lmax = std::min(lmax, last + last / 2 + 8);  // the walk's noise falls: room for the bands it will resolve
            r.lambda.resize(lmax + 1), r.sigma.resize(lmax + 1), sum.resize(lmax + 1), sum2.resize(lmax + 1);
        }
        double worst = 0.0;
        for (int l = 0; l <= lmax; ++l) worst = std::max(worst, r.sigma[l]);
        r.sigma_max = r.scale > 0.0 ? worst / r.scale : 0.0;
        r.walks = batches * kBatchWalks;
        r.converged = r.sigma_max <= o.sigma_target;
        if ((round >= 1 && r.converged) || r.walks >= o.max_walks) break;
        // The walks the target needs, at the noise measured (sigma ~ 1/sqrt(walks)).
        const double need = n * std::pow(r.sigma_max / o.sigma_target, 2.0) * 1.1 - n;
        if (o.progress) o.progress(std::min(0.99, n / std::max(n, n + need)));
        round_batches = static_cast<int>(std::clamp(need, static_cast<double>(kFirstRoundBatches), static_cast<double>(kMaxRoundBatches)));
        round_batches = static_cast<int>(std::min<long long>(round_batches, std::max<long long>(1, (o.max_walks - r.walks + kBatchWalks - 1) / kBatchWalks)));
    }
    r.lmax = lmax;
    fit_lobes(r, o.g);
    if (o.progress) o.progress(1.0);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace fogmap
