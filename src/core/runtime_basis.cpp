#include "core/runtime_basis.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>

#include "core/airlight.h"
#include "core/angles.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/psf.h"
#include "core/quadrature.h"
#include "core/zonal.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kFloor = 1e-3;  // the bound's floor, a fraction of the kernel's mean

}  // namespace

// M = K / (min(Tvp, Tsv) e^-Tsv) = J / (2 pi sin gamma min(d, 1)) (psf.h): no
// underflow at large Tsv, and at d -> 0 the limit 1 / (4 pi) (the phase
// p(gamma) for HG).
double runtime_kernel_value(double gamma, double tsv, double tvp, double hg_g) {
    const double d = tvp / tsv;
    // A short segment at the viewer scatters the source's light by gamma into the view.
    if (hg_g != 0.0) return d == 0.0 ? hg_phase(hg_g, std::cos(gamma)) : psf_hg_depth_unattenuated(gamma, tsv, tvp, hg_g) / std::min(tvp, tsv);
    if (d == 0.0) return 1.0 / (4.0 * kPi);
    const double g = std::max(gamma, kMinGamma);
    // The closed form: the fit takes ~3e6 of these (to 1e-10, against the 1e-3 it fits to).
    const double j = airlight_integral_closed(tsv, g, std::isinf(tvp) ? INFINITY : airlight_half_angle(tsv, tvp, g));
    return j / (2.0 * kPi * stable_sin(g) * std::min(d, 1.0));
}

ZonalKernel runtime_basis_kernel(double tsv, double tvp, double hg_g) {
    if (!(tsv > 0.0) || !std::isfinite(tsv) || !(tvp >= 0.0)) throw_invalid("runtime basis kernel: needs tsv > 0 and tvp >= 0");
    std::vector<std::pair<std::string, double>> params{{"tsv", tsv}, {"tvp", tvp}};
    if (hg_g != 0.0) params.emplace_back("g", hg_g);
    if (tvp == 0.0 && hg_g != 0.0) {  // the limit: the phase itself, Lambda_l = g^l
        KernelFeatures f;
        f.support = kPi;
        f.power_law = true;  // the HG phase: gamma^-3 beyond its forward lobe
        if (hg_g > 0.0) f.width = psf_hg_width(hg_g);
        return ZonalKernel("runtime", std::move(params), [hg_g](double gamma) { return hg_phase(hg_g, std::cos(gamma)); },
                           [hg_g](int lmax) {
                               std::vector<double> lambda(lmax + 1, 1.0);
                               for (int l = 1; l <= lmax; ++l) lambda[l] = lambda[l - 1] * hg_g;
                               return lambda;
                           },
                           f);
    }
    if (tvp == 0.0) {  // the limit: a uniform kernel of integral 1
        KernelFeatures f;
        f.support = kPi;
        f.power_law = true;  // a constant: smooth on every scale
        return ZonalKernel("runtime", std::move(params), [](double) { return 1.0 / (4.0 * kPi); },
                           [](int lmax) {
                               std::vector<double> lambda(lmax + 1, 0.0);
                               lambda[0] = 1.0;
                               return lambda;
                           },
                           f);
    }
    // The depth kernel over the factor the table takes out of it.
    return scaled_kernel(depth_kernel(tsv, tvp, hg_g), 1.0 / (std::min(tvp, tsv) * std::exp(-tsv)), "runtime", std::move(params));
}

namespace {
// The x in [lo, hi] where the increasing f(x) reaches `target`, by bisection.
template <class F>
double solve_increasing(const F& f, double target, double lo, double hi) {
    for (int it = 0; it < 200 && hi - lo > 1e-16 * std::max(1.0, hi); ++it) {
        const double mid = 0.5 * (lo + hi);
        (f(mid) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// The angles the fit and its error are taken at: 6 per e-folding from
// min_angle to 0.5 (the kernels are smooth in log gamma there), then steps
// of at most 0.06 to pi (runtime_basis_error checks between them).
std::vector<double> fit_angles(double min_angle) {
    std::vector<double> g;
    const int logs = std::max(1, static_cast<int>(std::ceil(6.0 * std::log(0.5 / min_angle))));
    for (int i = 0; i < logs; ++i) g.push_back(min_angle * std::exp(std::log(0.5 / min_angle) * i / logs));
    const int uniform = static_cast<int>(std::ceil((kPi - 0.5) / 0.06));
    for (int i = 0; i <= uniform; ++i) g.push_back(0.5 + (kPi - 0.5) * i / uniform);
    return g;
}

// Mean of a kernel M over the sphere, 1/2 integral M sin gamma d gamma, by the
// trapezoid rule on the fit angles (to ~1e-3: it only sets the floor),
// with M sin gamma taken as constant below the first angle.
double kernel_mean(const std::vector<double>& angles, const std::vector<double>& n) {
    double integral = n[0] * std::sin(angles[0]) * angles[0];
    for (size_t i = 0; i + 1 < angles.size(); ++i)
        integral += 0.5 * (angles[i + 1] - angles[i]) * (n[i] * std::sin(angles[i]) + n[i + 1] * std::sin(angles[i + 1]));
    return 0.5 * integral;
}

// The mean of M over the cap gamma < a (a = min_angle, half a pixel):
// integral_0^a M sin gamma d gamma / (1 - cos a), in ln gamma by 8-point
// Gauss per 2 e-folds down to g0 = a e^-8; below g0, where the kernel goes
// as a power gamma^-p (p = 1 for a 1/gamma core, 0 below a bounded peak;
// p from M at g0 and g0 / e), integral_0^g0 M gamma d gamma =
// M(g0) g0^2 / (2 - p). That part is under 3e-4 of the cap (a 1/gamma
// core), and a peak narrower than g0 holds under (g0 / a)^2 of it. A pixel
// next to a bright one takes the kernel's integral over the cap, not its
// values at the angles, and a member whose peak is narrower than a pixel
// (an object all but at the environment) holds its energy there: the fit
// matches this mean as one more angle.
double cap_mean(double a, const std::function<double(double)>& m) {
    double sum = 0.0;
    for (int panel = 0; panel < 4; ++panel) {
        const double hi = std::log(a) - 2.0 * panel, lo = hi - 2.0;
        for (int i = 0; i < 8; ++i) {
            const double t = 0.5 * (lo + hi) + 0.5 * (hi - lo) * kGauss8Nodes[i], g = std::exp(t);
            sum += 0.5 * (hi - lo) * kGauss8Weights[i] * m(g) * std::sin(g) * g;
        }
    }
    const double g0 = a * std::exp(-8.0), m0 = m(g0), m1 = m(g0 / std::numbers::e);
    const double p = m0 > 0.0 && m1 > 0.0 ? std::clamp(std::log(m1 / m0), 0.0, 1.5) : 0.0;
    sum += m0 * g0 * g0 / (2.0 - p);
    return sum / (1.0 - std::cos(a));
}

// A kernel at the fit angles, then its cap mean (the last entry).
std::vector<double> fit_values(const std::vector<double>& angles, double min_angle, const std::function<double(double)>& m) {
    std::vector<double> n(angles.size() + 1);
    for (size_t a = 0; a < angles.size(); ++a) n[a] = m(angles[a]);
    n.back() = cap_mean(min_angle, m);
    return n;
}

// One (Tsv, Tvp): its kernel M at the fit angles and its cap mean, and its floor.
struct Sample {
    double tsv, tvp;
    bool node, verified;
    std::vector<double> n;
    double floor = 0.0;
};

std::vector<double> combine(const std::vector<std::vector<double>>& basis_n, const std::vector<double>& c) {
    std::vector<double> fit(basis_n[0].size(), 0.0);
    for (size_t k = 0; k < c.size(); ++k)
        for (size_t g = 0; g < fit.size(); ++g) fit[g] += c[k] * basis_n[k][g];
    return fit;
}

// The coefficients of one kernel: least squares weighted by 1 / (M + floor),
// so that the residual is the relative error at each angle (modified
// Gram-Schmidt, twice; a basis column this kernel cannot tell from the
// others gets 0). With `ridge` > 0 each member k adds a row ridge d_k c_k,
// d_k its largest weighted value: the coefficients' cancellation, which
// the maps' rounding goes through, is weighed against the residual.
std::vector<double> fit_sample(const Sample& s, const std::vector<std::vector<double>>& basis_n, double ridge) {
    const size_t m0 = s.n.size(), rank = basis_n.size();
    const size_t m = m0 + (ridge > 0.0 ? rank : 0);
    std::vector<double> c(rank, 0.0);
    std::vector<double> w(m0);
    for (size_t g = 0; g < m0; ++g) w[g] = s.n[g] + s.floor > 0.0 ? 1.0 / (s.n[g] + s.floor) : 0.0;
    std::vector<std::vector<double>> q;
    std::vector<double> r(rank * rank, 0.0), y(rank, 0.0);
    std::vector<double> residual(m, 0.0);
    for (size_t g = 0; g < m0; ++g) residual[g] = w[g] * s.n[g];
    std::vector<size_t> kept;
    for (size_t k = 0; k < rank; ++k) {
        std::vector<double> a(m, 0.0);
        double largest = 0.0;
        for (size_t g = 0; g < m0; ++g) a[g] = w[g] * basis_n[k][g], largest = std::max(largest, std::abs(a[g]));
        if (ridge > 0.0) a[m0 + k] = ridge * largest;
        double norm0 = 0.0;
        for (double v : a) norm0 += v * v;
        for (int pass = 0; pass < 2; ++pass)
            for (size_t j = 0; j < q.size(); ++j) {
                double dot = 0.0;
                for (size_t g = 0; g < m; ++g) dot += q[j][g] * a[g];
                for (size_t g = 0; g < m; ++g) a[g] -= dot * q[j][g];
                r[j * rank + k] += dot;
            }
        double norm = 0.0;
        for (double v : a) norm += v * v;
        if (!(norm > 1e-24 * norm0) || norm == 0.0) continue;
        norm = std::sqrt(norm);
        for (double& v : a) v /= norm;
        r[q.size() * rank + k] = norm;
        double dot = 0.0;
        for (size_t g = 0; g < m; ++g) dot += a[g] * residual[g];
        for (size_t g = 0; g < m; ++g) residual[g] -= dot * a[g];
        y[q.size()] = dot;
        q.push_back(std::move(a));
        kept.push_back(k);
    }
    // Back-substitution over the kept columns: row j of r holds q_j's
    // components of every column; column kept[i] is the i-th pivot.
    for (size_t i = kept.size(); i-- > 0;) {
        double v = y[i];
        for (size_t j = i + 1; j < kept.size(); ++j) v -= r[i * rank + kept[j]] * c[kept[j]];
        c[kept[i]] = v / r[i * rank + kept[i]];
    }
    return c;
}

// sup |fit - M| / (M + floor) over the angles.
double relative_error(const Sample& s, const std::vector<double>& fit) {
    double worst = 0.0;
    for (size_t i = 0; i < s.n.size(); ++i) {
        const double bound = s.n[i] + s.floor, e = std::abs(fit[i] - s.n[i]);
        worst = std::max(worst, bound > 0.0 ? e / bound : e > 0.0 ? 1.0 : 0.0);
    }
    return worst;
}
}  // namespace

double RuntimeBasis::row_coordinate(double tsv) const {
    if (rows == 1) return 0.0;
    const double t = std::clamp(tsv, options.tsv_min, options.tsv_max);
    const double lo = std::log(options.tsv_min) + options.tsv_min, hi = std::log(options.tsv_max) + options.tsv_max;
    return std::clamp((std::log(t) + t - lo) / (hi - lo), 0.0, 1.0) * (rows - 1);
}

double RuntimeBasis::depth_coordinate(double tsv, double tvp) const {
    if (std::isinf(tvp)) return depth_columns;
    const double d = std::min(tvp / tsv, 1.0 - eps);
    const double s = depth_scale * d - std::log1p(-d);
    return std::clamp(s / depth_max, 0.0, 1.0) * (depth_columns - 1);
}

namespace {
// Catmull-Rom weights and first row of the row coordinate y: the value at y is
// sum_j w[j] row(first + j), rows past either end extrapolated linearly.
struct RowWeights {
    int first = 0;
    double w[4] = {1, 0, 0, 0};
};
RowWeights row_weights(double y, int rows) {
    RowWeights r;
    if (rows == 1) return r;
    const int i = std::min(static_cast<int>(y), rows - 2);
    const double t = y - i, t2 = t * t, t3 = t2 * t;
    r.first = i - 1;
    r.w[0] = 0.5 * (-t3 + 2 * t2 - t), r.w[1] = 0.5 * (3 * t3 - 5 * t2 + 2), r.w[2] = 0.5 * (-3 * t3 + 4 * t2 + t), r.w[3] = 0.5 * (t3 - t2);
    return r;
}

// Table entry n (= column * rank + k) of row r; rows past either end are
// extrapolated linearly (2 c_0 - c_1), as runtime.json documents.
double table_entry(const RuntimeBasis& b, int r, size_t n) {
    const size_t row_size = static_cast<size_t>(b.depth_columns + 1) * b.rank;
    auto at = [&](int i) { return b.table[static_cast<size_t>(i) * row_size + n]; };
    if (r < 0) return 2.0 * at(0) - at(std::min(1, b.rows - 1));
    if (r >= b.rows) return 2.0 * at(b.rows - 1) - at(std::max(b.rows - 2, 0));
    return at(r);
}
}  // namespace

std::vector<double> RuntimeBasis::coefficients(double tsv, double tvp) const {
    const double y = row_coordinate(tsv), x = depth_coordinate(tsv, tvp);
    const bool background = std::isinf(tvp);
    const int x0 = background ? depth_columns : std::min(static_cast<int>(x), depth_columns - 2);
    const int x1 = background ? depth_columns : x0 + 1;
    const double fx = background ? 0.0 : x - x0;
    const RowWeights rw = row_weights(y, rows);
    std::vector<double> c(rank, 0.0);
    for (int k = 0; k < rank; ++k)
        for (int j = 0; j < (rows == 1 ? 1 : 4); ++j) {
            const int r = rw.first + j;  // linear in the column, Catmull-Rom across rows
            c[k] += rw.w[j] * ((1 - fx) * table_entry(*this, r, static_cast<size_t>(x0) * rank + k) + fx * table_entry(*this, r, static_cast<size_t>(x1) * rank + k));
        }
    return c;
}

std::vector<double> RuntimeBasis::row_at(double tsv) const {
    const RowWeights rw = row_weights(row_coordinate(tsv), rows);
    std::vector<double> row(static_cast<size_t>(depth_columns + 1) * rank, 0.0);
    for (size_t n = 0; n < row.size(); ++n)
        for (int j = 0; j < (rows == 1 ? 1 : 4); ++j) row[n] += rw.w[j] * table_entry(*this, rw.first + j, n);
    return row;
}

std::vector<double> RuntimeBasis::background_weights(double tsv) const {
    const std::vector<double> c = coefficients(tsv, INFINITY);
    std::vector<double> w(1 + rank);
    w[0] = std::exp(-tsv);
    for (int k = 0; k < rank; ++k) w[1 + k] = tsv * std::exp(-tsv) * c[k];
    return w;
}

namespace {
// max over the verified samples (at Tvp = inf only, for `column_only`) and
// the fit's entries of sum_(k < members) |c_k M_k| / (M + floor).
double amplification_of(const std::vector<Sample>& samples, const RuntimeBasis& b, const std::vector<std::vector<double>>& basis_n, int members,
                        bool column_only = false) {
    std::vector<double> worst(samples.size(), 0.0);
    parallel_for(static_cast<int>(samples.size()), [&](int i) {
        const Sample& s = samples[i];
        if (!s.verified || (column_only && !std::isinf(s.tvp))) return;
        const std::vector<double> c = s.node ? std::vector<double>(b.table.begin() + static_cast<long>(i) * b.rank, b.table.begin() + static_cast<long>(i + 1) * b.rank)
                                             : b.coefficients(s.tsv, s.tvp);
        for (size_t g = 0; g < s.n.size(); ++g) {
            double sum = 0.0;
            for (int k = 0; k < members; ++k) sum += std::abs(c[k] * basis_n[k][g]);
            worst[i] = std::max(worst[i], sum / (s.n[g] + s.floor));
        }
    });
    return *std::max_element(worst.begin(), worst.end());
}
}  // namespace

RuntimeBasis build_runtime_basis(const RuntimeBasisOptions& o) {
    if (!(o.tsv_min > 0.0 && o.tsv_max >= o.tsv_min && o.tsv_max <= 700.0))
        throw_invalid("tsv_range: expected 0 < A <= B <= 700, got " + std::to_string(o.tsv_min) + ":" + std::to_string(o.tsv_max));
    if (!(o.tvp_max > 0.0)) throw_invalid("tvp_range: the largest Tvp must be > 0 (or inf)");
    if (!(o.tolerance > 0.0 && o.tolerance < 1.0)) throw_invalid("tolerance must lie in (0, 1)");
    if (!(o.min_angle > 0.0 && o.min_angle < 0.5)) throw_invalid("runtime basis: min_angle must lie in (0, 0.5)");
    if (o.max_rank < 1 || o.max_rank > 256) throw_invalid("runtime basis: max_rank must lie in [1, 256]");

    RuntimeBasis b;
    b.options = o;
    // Within eps of d = 1 the kernel differs from d = 1 by less than X at
    // every angle >= min_angle (its peak is (1 - d) wide), so d is clamped there.
    b.eps = 0.5 * o.tolerance * o.min_angle;
    // Depth axis s = A d - ln(1 - d): steps of A d are steps of Tvp (up to
    // A = 2 tsv_max), through which the kernels change like e^-Tvp; steps of
    // ln(1 - d) follow the peak of width 1 - d as the object nears the
    // environment. Linear interpolation errs by ~h^2/8 of the curvature in
    // either, so h ~ 0.09 sqrt(X / 1e-3) keeps it near X/10 (the fit checks
    // every midpoint).
    const double h = 0.09 * std::sqrt(o.tolerance / 1e-3);
    b.depth_scale = 2.0 * o.tsv_max;  // the shapes change like e^(-Tvp (1 - cos gamma)): up to e^(-2 Tvp)
    b.depth_max = b.depth_scale * (1.0 - b.eps) - std::log(b.eps);
    b.depth_columns = 1 + std::max(8, static_cast<int>(std::ceil(b.depth_max / h)));
    // Tsv axis r = ln Tsv + Tsv: steps of ln Tsv where Tsv is small, of Tsv
    // itself (through which the kernels' shapes change like e^-Tsv) where it
    // is large; Catmull-Rom interpolation there errs by ~h^4.
    const double r_lo = std::log(o.tsv_min) + o.tsv_min, r_hi = std::log(o.tsv_max) + o.tsv_max;
    const double h_row = 0.3 * std::pow(o.tolerance / 1e-3, 0.25);
    b.rows = o.tsv_max == o.tsv_min ? 1 : 1 + std::max(3, static_cast<int>(std::ceil((r_hi - r_lo) / h_row)));
    const int cols = b.depth_columns + 1;
    const std::vector<double> angles = fit_angles(o.min_angle);

    auto tsv_at = [&](double row) {
        if (b.rows == 1) return o.tsv_min;
        if (row == 0 || row == b.rows - 1) return row == 0 ? o.tsv_min : o.tsv_max;
        const double r = r_lo + (r_hi - r_lo) * row / (b.rows - 1);
        return solve_increasing([](double t) { return std::log(t) + t; }, r, o.tsv_min, o.tsv_max);
    };
    auto d_at = [&](double column) {
        if (column == 0.0) return 0.0;
        const double s = b.depth_max * column / (b.depth_columns - 1);
        return solve_increasing([&](double d) { return b.depth_scale * d - std::log1p(-d); }, s, 0.0, 1.0 - b.eps);
    };
    std::vector<Sample> samples;
    auto add = [&](double row, double column, bool node) {
        Sample s;
        s.node = node;
        s.tsv = tsv_at(row);
        s.tvp = column >= b.depth_columns ? INFINITY : s.tsv * d_at(column);
        s.verified = std::isinf(s.tvp) || s.tvp <= o.tvp_max * (1 + 1e-12);
        samples.push_back(std::move(s));
    };
    for (int i = 0; i < b.rows; ++i)
        for (int j = 0; j < cols; ++j) add(i, j, true);
    const size_t nodes = samples.size();
    // Midpoints: cell centres and the background column's.
    for (int i = 0; i + 1 < b.rows || (b.rows == 1 && i == 0); ++i)
        for (int j = 0; j < cols; ++j) {
            const double row = b.rows == 1 ? 0.0 : i + 0.5;
            if (j + 1 < b.depth_columns) add(row, j + 0.5, false);
            else if (j == b.depth_columns && b.rows > 1) add(row, j, false);
        }
    parallel_for(static_cast<int>(samples.size()), [&](int i) {
        Sample& s = samples[i];
        s.n = fit_values(angles, o.min_angle, [&](double g) { return runtime_kernel_value(g, s.tsv, s.tvp, o.hg_g); });
        s.floor = kFloor * kernel_mean(angles, s.n);
    });

    // The paper's rank 1: NPSF (N at Tsv = 1, d = inf) with c = 1 (for HG,
    // the same kernel with the phase).
    const std::vector<double> npsf = fit_values(angles, o.min_angle, [&](double g) { return runtime_kernel_value(g, 1.0, INFINITY, o.hg_g); });
    for (const Sample& s : samples)
        if (std::isinf(s.tvp)) b.rank1_npsf_error = std::max(b.rank1_npsf_error, relative_error(s, npsf));

    // Greedy: start from the NPSF, then add the kernel of the sample the
    // basis fits worst, until every verified sample is within X. Each node's
    // coefficients are its own kernel's fit; each midpoint's come from the
    // interpolated table, as at run time. With column_first, the samples at
    // d = inf are taken first, and once they are all within X (column_rank
    // members) their fit keeps to those members.
    std::vector<std::vector<double>> basis_n{npsf};
    b.tsv_k = {1.0};
    b.tvp_k = {INFINITY};
    std::vector<double> errors(samples.size(), 0.0);
    int column_rank = o.column_first ? 0 : -1;  // 0: the column's members still being chosen; -1: no column phase
    for (;;) {
        b.rank = static_cast<int>(basis_n.size());
        b.table.assign(nodes * b.rank, 0.0);
        const std::vector<std::vector<double>> column_n(basis_n.begin(), basis_n.begin() + (column_rank > 0 ? column_rank : b.rank));
        parallel_for(static_cast<int>(nodes), [&](int i) {
            const std::vector<double> c = fit_sample(samples[i], std::isinf(samples[i].tvp) ? column_n : basis_n, o.ridge);
            std::copy(c.begin(), c.end(), b.table.begin() + static_cast<long>(i) * b.rank);
        });
        parallel_for(static_cast<int>(samples.size()), [&](int i) {
            const Sample& s = samples[i];
            const std::vector<double> c = s.node ? std::vector<double>(b.table.begin() + static_cast<long>(i) * b.rank,
                                                                       b.table.begin() + static_cast<long>(i + 1) * b.rank)
                                                 : b.coefficients(s.tsv, s.tvp);
            errors[i] = relative_error(s, combine(basis_n, c));
        });
        // While the column's members are chosen, the worst sample is the column's.
        size_t worst = SIZE_MAX, worst_column = SIZE_MAX;
        b.max_error = b.node_error = 0.0;
        for (size_t i = 0; i < samples.size(); ++i) {
            if (!samples[i].verified) continue;
            if (worst == SIZE_MAX || errors[i] > errors[worst]) worst = i;
            if (std::isinf(samples[i].tvp) && (worst_column == SIZE_MAX || errors[i] > errors[worst_column])) worst_column = i;
            b.max_error = std::max(b.max_error, errors[i]);
            if (samples[i].node) b.node_error = std::max(b.node_error, errors[i]);
        }
        if (column_rank == 0) {
            if (worst_column == SIZE_MAX || errors[worst_column] <= o.tolerance || b.rank == o.max_rank) column_rank = b.rank;
            else worst = worst_column;
        }
        b.error_by_rank.push_back(b.max_error);
        if (work_progress_wanted())
            report_work_progress("runtime basis", std::clamp(std::log(b.error_by_rank.front() / b.max_error) / std::log(b.error_by_rank.front() / o.tolerance), 0.0, 1.0));
        b.met = b.max_error <= o.tolerance;
        // Stop when met, at the rank cap, or when eight more kernels have not
        // helped (the table's interpolation, not the basis, is what is left).
        const size_t n = b.error_by_rank.size();
        const bool stalled = column_rank != 0 && n > 8 && b.error_by_rank[n - 1] >= 0.99 * b.error_by_rank[n - 9];
        if ((b.met && column_rank != 0) || b.rank == o.max_rank || stalled) break;
        basis_n.push_back(samples[worst].n);
        b.tsv_k.push_back(samples[worst].tsv);
        b.tvp_k.push_back(samples[worst].tvp);
    }
    b.column_rank = column_rank > 0 ? column_rank : b.rank;
    for (size_t i = 0; i < samples.size(); ++i)
        if (samples[i].verified && std::isinf(samples[i].tvp)) b.column_error = std::max(b.column_error, errors[i]);
    b.column_amplification = amplification_of(samples, b, basis_n, b.column_rank, true);
    b.amplification = amplification_of(samples, b, basis_n, b.rank);
    return b;
}

double runtime_basis_error(const RuntimeBasis& basis, double tsv, double tvp, int angles) {
    std::vector<double> g;
    const double lo = basis.options.min_angle;
    for (int i = 0; i < angles; ++i) {
        const double t = static_cast<double>(i) / (angles - 1);
        g.push_back(t < 0.5 ? lo * std::pow(1.0 / lo, 2.0 * t) : 1.0 + (kPi - 1.0) * (2.0 * t - 1.0));
    }
    std::sort(g.begin(), g.end());
    g.erase(std::unique(g.begin(), g.end()), g.end());
    Sample s;
    const double hg = basis.options.hg_g;
    s.n = fit_values(g, lo, [&](double x) { return runtime_kernel_value(x, tsv, tvp, hg); });
    s.floor = kFloor * kernel_mean(g, s.n);
    std::vector<std::vector<double>> basis_n(basis.rank);
    for (int k = 0; k < basis.rank; ++k) basis_n[k] = fit_values(g, lo, [&](double x) { return runtime_kernel_value(x, basis.tsv_k[k], basis.tvp_k[k], hg); });
    return relative_error(s, combine(basis_n, basis.coefficients(tsv, tvp)));
}

}  // namespace fogmap
