#include "pixel/direct.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <optional>

#include "core/parallel.h"
#include "core/quadrature.h"

#include "core/fft.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;

struct Tap {
    int row;     // input row
    int offset;  // input column minus output column, in [0, W)
    double weight;
};

// Columns d (0 <= d <= W/2) whose centre lies within `radius` of a point at
// latitude lat_o, for an input row at latitude lat_p: the largest |d|.
int max_column_offset(double lat_o, double lat_p, double radius, int width) {
    const double reach = longitude_reach(lat_o, lat_p, radius);
    if (reach < 0.0) return -1;
    if (reach >= kPi) return width / 2;
    return std::min(width / 2, static_cast<int>(std::floor(reach * width / (2.0 * kPi) + 1e-9)));
}

// Visits the (row, offset) pairs of one output row's disc of `radius`.
template <class F>
void for_each_tap(const LatLongGrid& g, int y, double radius, const F& visit) {
    const double lat_o = g.lat_of_row_edge(y + 0.5);
    for (int row = 0; row < g.height; ++row) {
        const double lat_p = g.lat_of_row_edge(row + 0.5);
        if (std::abs(lat_p - lat_o) > radius) continue;
        const int dmax = max_column_offset(lat_o, lat_p, radius, g.width);
        if (dmax < 0) continue;
        if (2 * dmax + 1 >= g.width) {
            for (int d = 0; d < g.width; ++d) visit(row, d);
        } else {
            for (int d = -dmax; d <= dmax; ++d) visit(row, (d + g.width) % g.width);
        }
    }
}

// The cells of a stencil away from a 1/gamma kernel's core take a fixed
// Gauss rule whose geometry is shared: along a row every cell is the same
// cell rotated in longitude, so the nodes' sin/cos of latitude are per row,
// those of longitude per column offset, and the distance to the output
// centre is a chord s = |o - omega| from a handful of products. The kernel,
// less the far field the SH pass gave, is read from a table of s D(s)
// (bounded: D ~ core / gamma), cubic in s. The rule is 3x3 Gauss beyond 8
// cell radii, 4x4 beyond 3.5; cells nearer the core are halved or
// quartered, and the one holding it is mapped by Duffy's transform (no
// cell_integral: its 2^-16 refinement is slow). On forest at 2048x1024
// the airlight's stencil took 3.0 s and takes 0.75 s.
class FastStencil {
public:
    // A cell nearer than this many of its radii to o is refined: at 3.5
    // radii 4x4 Gauss keeps every weight within 4.6e-6 of an independent
    // quadrature (tests/test_latlong.cpp); at 2.5, cell_integral's choice,
    // with nodes still in u, a pole's long thin cells were 3e-5 off.
    static constexpr double kRuleReach = 3.5;
    // A 1/gamma core, or a peak whose tail falls as a power of gamma (the
    // airlight at a depth, the HG phase: KernelFeatures::power_law). Beyond
    // its width such a peak varies on the scale of gamma, more slowly than
    // the core, so the same rules hold; cells that a peak narrower than two
    // cell radii reaches are refined to it (reaches_narrow_peak), and the
    // cell holding it takes Gauss panels in t graded from its width.
    static bool applies(const ZonalKernel& kernel, const NearField& near) {
        const KernelFeatures& f = kernel.features();
        if (!(f.core > 0.0 || f.power_law) || f.kink >= 0.0 || (f.width > 0.0 && !f.power_law) || f.support < kPi) return false;
        if (!near.far) return true;
        const KernelFeatures& g = near.far->features();
        return g.core == 0.0 && g.kink < 0.0 && g.support >= kPi;
    }

    FastStencil(const LatLongGrid& g, const ZonalKernel& kernel, const NearField& near)
        : kernel_(&kernel), far_(near.far ? &*near.far : nullptr), width_(g.width), peak_(kernel.features().width) {
        const int w = g.width, h = g.height;
        rows_.resize(h);
        out_u_.resize(h);
        out_c_.resize(h);
        for (int y = 0; y < h; ++y) {
            const double lat = g.lat_of_row_edge(y + 0.5);
            out_u_[y] = std::sin(lat);
            out_c_[y] = std::cos(lat);
            const Cell cell = pixel_cell(g, 0, y);
            Row& r = rows_[y];
            r.hu = 0.5 * (cell.u1 - cell.u0);
            const double mu = 0.5 * (cell.u1 + cell.u0);
            r.u = mu;
            r.c = std::sqrt(std::max(0.0, 1.0 - mu * mu));
            r.radius = cell_radius(cell, cell_point(mu, 0.5 * (cell.lon0 + cell.lon1)));
            set_nodes(cell.u0, cell.u1, kGauss3Nodes, kGauss3Weights, r.u3, r.c3, r.w3);
            set_nodes(cell.u0, cell.u1, kGauss4Nodes, kGauss4Weights, r.u4, r.c4, r.w4);
        }
        hl_ = kPi / w;  // half a column
        const int half = w / 2;
        columns_.resize(half + 1);
        for (int d = 0; d <= half; ++d) {
            Column& c = columns_[d];
            const double ml = 2.0 * kPi * d / w;
            c.cos_mid = std::cos(ml);
            for (int j = 0; j < 3; ++j) c.s3[j] = std::sin(ml + hl_ * kGauss3Nodes[j]), c.k3[j] = std::cos(ml + hl_ * kGauss3Nodes[j]);
            for (int j = 0; j < 4; ++j) c.s4[j] = std::sin(ml + hl_ * kGauss4Nodes[j]), c.k4[j] = std::cos(ml + hl_ * kGauss4Nodes[j]);
        }
        // s D(s) on uniform nodes of the chord, up to the farthest node a
        // stencil cell can hold. The nearest node of a fixed rule lies at
        // least kRuleReach - 1 cell radii (over a row) from the core, and at
        // 32 nodes per row the cubic's error there is ~(1/32)^4 of the
        // curvature: far below 1e-6.
        double max_radius = 0.0;
        for (const Row& r : rows_) max_radius = std::max(max_radius, r.radius);
        pixel_radius_ = max_radius;
        const double reach = std::min(kPi, near.radius + 2.0 * max_radius);
        const double s_max = 2.0 * std::sin(0.5 * reach) + 1e-12;
        step_ = kPi / h / 32.0;
        const int n = static_cast<int>(std::ceil(s_max / step_)) + 4;
        table_.resize(n);
        for (int k = 0; k < n; ++k) {
            const double s = std::max(k * step_, 1e-12), gamma = 2.0 * std::asin(std::min(1.0, 0.5 * s));
            double d = kernel.value(gamma);
            if (near.far) d -= near.far->value(gamma);
            table_[k] = s * d;
        }
    }

    struct Row {
        double u, c, hu, radius;
        // Gauss nodes in u, cos(latitude) there, and weights (du included).
        double u3[3], c3[3], w3[3], u4[4], c4[4], w4[4];
    };

    // The weight of the cell of `row` at column offset `d` (0 <= d <= W/2)
    // seen from the centre of column 0 of output row `y`, or NaN when the
    // cell is too near the core for the fixed rule.
    double weight(int y, int row, int d) const {
        const Row& p = rows_[row];
        const Column& col = columns_[d];
        // The output centre o is at longitude 0 of this frame (column 0's
        // centre), at its pixel centre's latitude (as LatLongGrid::centre).
        const double ou = out_u_[y], oc = out_c_[y];
        // Distance to the cell's centre (mid-u, as cell_integral takes it).
        const double dist = std::acos(std::clamp(ou * p.u + oc * p.c * col.cos_mid, -1.0, 1.0));
        if (!(dist >= kRuleReach * p.radius) || reaches_narrow_peak(dist, p.radius, p.radius)) {
            const double u0 = p.u - p.hu, u1 = p.u + p.hu, l0 = 2.0 * kPi * d / width_ - hl_, l1 = l0 + 2.0 * hl_;
            if (row == y && d == 0) return holding_core(ou, oc, u0, u1, l0, l1);
            return near_core(ou, oc, u0, u1, l0, l1, 0);
        }
        if (dist > 8.0 * p.radius) return rule<3>(ou, oc, p.u3, p.c3, p.w3, col.s3, col.k3, kGauss3Weights) * hl_;
        return rule<4>(ou, oc, p.u4, p.c4, p.w4, col.s4, col.k4, kGauss4Weights) * hl_;
    }

private:
    // |o - omega| for omega at (u, lon), o at (ou, lon 0), without the
    // cancellation of cos lon c - oc when omega is next to o.
    static double chord(double ou, double oc, double u, double lon) {
        const double c = std::sqrt(std::max(0.0, 1.0 - u * u)), sh = std::sin(0.5 * lon);
        const double x = std::sin(lon) * c, du = u - ou, dz = -2.0 * sh * sh * c + (ou - u) * (ou + u) / (c + oc);
        return std::sqrt(x * x + du * du + dz * dz);
    }
    // K - far at chord s, evaluated directly (for the few nodes next to the core).
    double direct(double s) const {
        const double gamma = 2.0 * std::asin(std::min(1.0, 0.5 * s));
        return kernel_->value(gamma) - (far_ ? far_->value(gamma) : 0.0);
    }

    // The cell holding o: four rectangles in (u, lon) with o at a corner.
    // Each is cut along its long side into near-square parts (in angle: du
    // spans du / cos lat, dlon spans cos lat dlon; a cell near a pole is
    // long and thin); the part at o is two triangles under Duffy's map
    // (point = o + t (a, q b), Jacobian t |a b|), which cancels the 1/gamma
    // core, so that 12x12 Gauss points per triangle suffice; the other
    // parts do not hold o and go to near_core.
    double holding_core(double ou, double oc, double u0, double u1, double l0, double l1) const {
        double sum = 0.0;
        for (double a : {u0 - ou, u1 - ou})
            for (double b : {l0, l1}) {
                const double along_u = std::abs(a) / oc, along_lon = std::abs(b) * oc;
                const int ku = std::clamp(static_cast<int>(std::lround(along_u / along_lon)), 1, 4096);
                const int kl = std::clamp(static_cast<int>(std::lround(along_lon / along_u)), 1, 4096);
                const double pa = a / ku, pb = b / kl;  // the part at o: [0, pa] x [0, pb]
                // Gauss panels in t: one, or, where a bounded peak is narrower
                // than the part, graded by doubling from the peak's width.
                const double extent = std::hypot(std::abs(pa) / oc, std::abs(pb) * oc);
                std::vector<double> edges{0.0};
                for (double e = peak_ / extent; peak_ > 0.0 && e < 0.5; e *= 2.0) edges.push_back(e);
                edges.push_back(1.0);
                for (int tri = 0; tri < 2; ++tri)
                    for (size_t panel = 0; panel + 1 < edges.size(); ++panel) {
                        const double t0 = edges[panel], span = edges[panel + 1] - t0;
                        for (int i = 0; i < 12; ++i) {
                            const double t = t0 + span * (0.5 * (1.0 + kGauss12Nodes[i]));
                            for (int j = 0; j < 12; ++j) {
                                const double q = 0.5 * (1.0 + kGauss12Nodes[j]);
                                const double du = tri == 0 ? t * pa : t * q * pa, dl = tri == 0 ? t * q * pb : t * pb;
                                const double s = chord(ou, oc, ou + du, dl);
                                sum += 0.25 * span * kGauss12Weights[i] * kGauss12Weights[j] * t * std::abs(pa * pb) * (s > 0.0 ? direct(s) : 0.0);
                            }
                        }
                    }
                // The rest of the rectangle: the strip beyond the part, along its long side.
                if (ku > 1) sum += near_core(ou, oc, std::min(ou + pa, ou + a), std::max(ou + pa, ou + a), std::min(0.0, b), std::max(0.0, b), 0);
                if (kl > 1) sum += near_core(ou, oc, std::min(ou, ou + a), std::max(ou, ou + a), std::min(pb, b), std::max(pb, b), 0);
            }
        return sum;
    }

    // Whether a cell of radius r at distance dist from o lies within reach
    // of a peak narrower than two radii of the row's pixels (`pixel`): such
    // a cell is refined until its parts are under 0.3 of the peak's width,
    // as cell_integral refines, but with its nodes placed in latitude.
    bool reaches_narrow_peak(double dist, double r, double pixel) const {
        return peak_ > 0.0 && peak_ < 2.0 * pixel && r > 0.3 * peak_ && dist - r < 8.0 * peak_;
    }

    // A cell within kRuleReach of its radii of o that does not hold it:
    // halved or quartered until each part lies that far (and, for a narrow
    // peak, is small beside it), then 4x4 Gauss.
    double near_core(double ou, double oc, double u0, double u1, double l0, double l1, int depth) const {
        const double um = 0.5 * (u0 + u1), lm = 0.5 * (l0 + l1);
        const double dist = chord(ou, oc, um, lm);
        double r = 0.0;
        const Vec3 centre = cell_point(um, lm);
        for (double u : {u0, u1})
            for (double l : {l0, lm, l1}) {
                const Vec3 q = cell_point(u, l);
                const double dx = q.x - centre.x, dy = q.y - centre.y, dz = q.z - centre.z;
                r = std::max(r, std::sqrt(dx * dx + dy * dy + dz * dz));
            }
        if ((dist < kRuleReach * r || reaches_narrow_peak(dist, r, pixel_radius_)) && depth < 24) {
            // Halve the long side only (a cell near a pole is long and thin), both when near-square.
            const double c = std::sqrt(std::max(1e-300, 1.0 - um * um)), along_u = (u1 - u0) / c, along_lon = (l1 - l0) * c;
            if (along_u > 2.0 * along_lon) return near_core(ou, oc, u0, um, l0, l1, depth + 1) + near_core(ou, oc, um, u1, l0, l1, depth + 1);
            if (along_lon > 2.0 * along_u) return near_core(ou, oc, u0, u1, l0, lm, depth + 1) + near_core(ou, oc, u0, u1, lm, l1, depth + 1);
            return near_core(ou, oc, u0, um, l0, lm, depth + 1) + near_core(ou, oc, u0, um, lm, l1, depth + 1) +
                   near_core(ou, oc, um, u1, l0, lm, depth + 1) + near_core(ou, oc, um, u1, lm, l1, depth + 1);
        }
        const double hl = 0.5 * (l1 - l0);
        double u[4], c[4], wu[4];
        set_nodes(u0, u1, kGauss4Nodes, kGauss4Weights, u, c, wu);
        double sum = 0.0;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
                const double s = chord(ou, oc, u[i], lm + hl * kGauss4Nodes[j]);
                sum += wu[i] * kGauss4Weights[j] * (s > 0.0 ? direct(s) : 0.0);
            }
        return sum * hl;
    }

    struct Column {
        double cos_mid;
        double s3[3], k3[3], s4[4], k4[4];
    };

    double chord_kernel(double s) const {
        // Cubic Lagrange on the four nodes around s.
        const double t = s / step_;
        const int i = std::clamp(static_cast<int>(t) - 1, 0, static_cast<int>(table_.size()) - 4);
        const double x = t - i;  // in [1, 2) away from the ends
        const double* f = table_.data() + i;
        const double a = x - 1.0, b = x - 2.0, c = x - 3.0;
        const double v = -f[0] * a * b * c / 6.0 + f[1] * x * b * c / 2.0 - f[2] * x * a * c / 2.0 + f[3] * x * a * b / 6.0;
        return v / s;
    }

    // Gauss nodes over [u0, u1], placed in latitude (du = cos lat dlat):
    // cos(latitude) = sqrt(1 - u^2) has a square-root end at u = +-1, which
    // Gauss nodes in u resolve poorly near a pole (3e-5 of a weight one row
    // from it, 5e-4 in the pole's row); in latitude all is smooth.
    template <int N>
    static void set_nodes(double u0, double u1, const double (&x)[N], const double (&wx)[N], double (&u)[N], double (&c)[N], double (&w)[N]) {
        const double a = std::asin(std::clamp(u0, -1.0, 1.0)), b = std::asin(std::clamp(u1, -1.0, 1.0));
        const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
        for (int i = 0; i < N; ++i) {
            const double lat = mid + half * x[i];
            u[i] = std::sin(lat);
            c[i] = std::cos(lat);
            w[i] = half * wx[i] * c[i];
        }
    }

    template <int N>
    double rule(double ou, double oc, const double (&u)[N], const double (&c)[N], const double (&wu)[N], const double (&sl)[N],
                const double (&cl)[N], const double (&w)[N]) const {
        double sum = 0.0;
        for (int i = 0; i < N; ++i) {
            double row = 0.0;
            const double du = u[i] - ou;
            for (int j = 0; j < N; ++j) {
                // omega = (sin dlon c, u, cos dlon c), o = (0, ou, oc).
                const double x = sl[j] * c[i], z = cl[j] * c[i] - oc;
                row += w[j] * chord_kernel(std::sqrt(x * x + du * du + z * z));
            }
            sum += wu[i] * row;
        }
        return sum;
    }

    const ZonalKernel* kernel_;
    const ZonalKernel* far_;
    int width_;
    double peak_;  // the kernel's peak width (0: a 1/gamma core, or none)
    double pixel_radius_ = 0.0;  // the largest pixel radius of the grid (near_core's narrow-peak test)
    std::vector<Row> rows_;
    std::vector<Column> columns_;
    std::vector<double> out_u_, out_c_;
    double hl_ = 0.0, step_ = 0.0;
    std::vector<double> table_;
};

std::vector<Tap> build_stencil(const LatLongGrid& g, int y, const ZonalKernel& kernel, const NearField& near, const FastStencil* fast) {
    std::vector<Tap> taps;
    const Vec3 o = g.centre(0, y);
    // Columns d and W - d are mirror images about the meridian of the output
    // centre (column 0), so a zonal kernel gives them one weight: each is
    // integrated once, by its distance min(d, W - d).
    std::vector<double> by_distance(g.width / 2 + 1);
    std::vector<char> known(g.width / 2 + 1);
    int current_row = -1;
    for_each_tap(g, y, near.radius, [&](int row, int offset) {
        if (row != current_row) std::fill(known.begin(), known.end(), 0), current_row = row;
        const int distance = std::min(offset, g.width - offset);
        if (!known[distance]) {
            double w = fast ? fast->weight(y, row, distance) : std::nan("");
            if (std::isnan(w)) {
                const Cell cell = pixel_cell(g, distance, row);
                w = cell_integral(kernel, o, cell);
                if (near.far) w -= cell_integral(*near.far, o, cell);
            }
            by_distance[distance] = w;
            known[distance] = 1;
        }
        taps.push_back({row, offset, by_distance[distance]});
    });
    return taps;
}
}  // namespace

size_t stencil_taps(int width, int height, double radius) {
    const LatLongGrid g{width, height};
    size_t n = 0;
    for (int y = 0; y < height; ++y) for_each_tap(g, y, radius, [&](int, int) { ++n; });
    return n;
}

namespace {

// A stencil's taps in one input row, when there are at least this many
// (all but the rim of the disc; near the poles whole rows), are applied as a
// circular correlation through the FFT: O(W log W) instead of O(W taps).
// Measured on forest at 2048x1024 (stencil built and applied, before
// mirrored rows shared their weight spectra): 4, 12, 24 and 48 taps gave
// 0.89, 0.85, 1.31 and 2.8 s.
constexpr size_t kFftTaps = 12;

// The inner loops of the stencil, compiled also for AVX2 and picked at run
// time: the same operations in wider registers (no FMA), so every clone
// rounds alike and the results do not depend on the CPU's vector width.
// sum[i] += w[i] f[i], n doubles (complex spectra as re, im pairs; w repeats each real weight).
__attribute__((target_clones("avx2", "default"))) void accumulate_product(double* __restrict sum, const double* __restrict w,
                                                                         const double* __restrict f, size_t n) {
    for (size_t i = 0; i < n; ++i) sum[i] += w[i] * f[i];
}
// acc[i] += weight in[i], n values.
__attribute__((target_clones("avx2", "default"))) void accumulate_tap(double* __restrict acc, const float* __restrict in, double weight, size_t n) {
    for (size_t i = 0; i < n; ++i) acc[i] += weight * in[i];
}

// The taps of one input row of a stencil, applied through the FFT.
struct SpectralRow {
    int row;
    std::vector<Tap> taps;
};

}  // namespace

void stencil_accumulate(const Image& input, const ZonalKernel& kernel, const NearField& near, Image& out) {
    const LatLongGrid g{input.width, input.height};
    const int w = input.width, h = input.height;
    // The stencils of the northern rows; row h-1-y mirrors row y.
    const int north = (h + 1) / 2;
    std::optional<FastStencil> fast;
    if (FastStencil::applies(kernel, near)) fast.emplace(g, kernel, near);
    // A north row's stencil serves that row and its mirror only, so each is
    // built where it is applied and dropped after (at 16384x8192 all of them
    // together would hold ~0.3 GB). Input rows with many taps in a stencil
    // leave its tap list: they are applied as correlations through the FFT.
    auto make_stencil = [&](int y, std::vector<Tap>& kept, std::vector<SpectralRow>& spectral) {
        const std::vector<Tap> taps = build_stencil(g, y, kernel, near, fast ? &*fast : nullptr);
        kept.clear();
        spectral.clear();
        for (size_t i = 0; i < taps.size();) {
            size_t j = i;
            while (j < taps.size() && taps[j].row == taps[i].row) ++j;
            // Only with a far field: a stencil alone (a non-negative kernel on a
            // non-negative map) must stay exactly non-negative, which rounding
            // in the FFT (~1e-16 of the row's largest term) would not keep.
            if (j - i < kFftTaps || !near.far) kept.insert(kept.end(), taps.begin() + i, taps.begin() + j);
            else spectral.push_back({taps[i].row, std::vector<Tap>(taps.begin() + i, taps.begin() + j)});
            i = j;
        }
    };
    const RealFft fft(w);
    const size_t stride = 3 * static_cast<size_t>(w);

    // North rows in runs of consecutive rows, each with its mirror h-1-y,
    // which reads the mirrored input rows with the same weights: one weight
    // spectrum serves both. The spectra of the input rows a run reads are
    // made once for it (two sliding windows, north and south).
    constexpr int kRun = 8;
    parallel_for((north + kRun - 1) / kRun, [&](int item) {
        FftBuffer buffer(fft);
        // Input row -> 3 channels x bins; rows behind the window are dropped.
        struct Window {
            std::map<int, std::vector<std::complex<double>>> spectra;
        } windows[2];
        auto spectrum_of = [&](Window& win, int row) -> const std::vector<std::complex<double>>& {
            auto it = win.spectra.find(row);
            if (it != win.spectra.end()) return it->second;
            std::vector<std::complex<double>> sp(3 * static_cast<size_t>(fft.bins));
            const float* in = input.rgb.data() + row * stride;
            for (int c = 0; c < 3; ++c) {
                for (int x = 0; x < w; ++x) buffer.real[x] = in[3 * x + c];
                fftw_execute_dft_r2c(fft.forward, buffer.real, buffer.spec);
                for (int k = 0; k < fft.bins; ++k) sp[c * fft.bins + k] = {buffer.spec[k][0], buffer.spec[k][1]};
            }
            return win.spectra.emplace(row, std::move(sp)).first->second;
        };
        std::vector<std::complex<double>> sums[2] = {std::vector<std::complex<double>>(3 * static_cast<size_t>(fft.bins)),
                                                     std::vector<std::complex<double>>(3 * static_cast<size_t>(fft.bins))};
        std::vector<double> weights(2 * static_cast<size_t>(fft.bins));  // each real weight twice: re, im
        constexpr size_t kBlock = 768;  // values: 6 KB of doubles
        std::vector<double> acc(kBlock);
        for (int y = item * kRun; y < std::min(north, (item + 1) * kRun); ++y) {
            const int mirror = h - 1 - y;
            const int outputs = mirror == y ? 1 : 2;  // the middle row of an odd height is its own mirror
            auto input_row = [&](int side, int row) { return side == 0 ? row : h - 1 - row; };
            std::vector<Tap> taps;
            std::vector<SpectralRow> spectral;
            make_stencil(y, taps, spectral);
            for (int side = 0; side < outputs; ++side) {
                float* o = out.rgb.data() + (side == 0 ? y : mirror) * stride;
                // out(x) += w L(x + offset), wrapping in longitude. The row is done in
                // blocks of columns whose sums stay in the first-level cache while
                // every tap passes over them.
                for (size_t k0 = 0; k0 < stride; k0 += kBlock) {
                    const size_t n = std::min(kBlock, stride - k0);
                    std::fill(acc.begin(), acc.begin() + n, 0.0);
                    for (const Tap& t : taps) {
                        const float* in = input.rgb.data() + input_row(side, t.row) * stride;
                        const size_t shift = 3 * static_cast<size_t>(t.offset);
                        const double wt = t.weight;
                        // Source index (k + shift) mod stride, in at most two runs.
                        size_t k = 0, src = (k0 + shift) % stride;
                        while (k < n) {
                            const size_t run = std::min(n - k, stride - src);
                            accumulate_tap(acc.data() + k, in + src, wt, run);
                            k += run;
                            src = 0;
                        }
                    }
                    for (size_t q = 0; q < n; ++q) o[k0 + q] = static_cast<float>(o[k0 + q] + acc[q]);
                }
            }
            if (spectral.empty()) continue;
            // The correlation out(x) = sum_d w(d) L(x + d) is conj(W(k)) L(k) in
            // the DFT, and W is real: the taps are symmetric, w(d) = w(W - d).
            // Summed over the spectral rows, then one inverse per channel.
            for (int side = 0; side < outputs; ++side) {
                int lowest = h, highest = -1;
                for (const SpectralRow& sr : spectral) {
                    lowest = std::min(lowest, input_row(side, sr.row));
                    highest = std::max(highest, input_row(side, sr.row));
                }
                auto& sp = windows[side].spectra;
                // North rows advance southwards, their mirrors northwards.
                if (side == 0) sp.erase(sp.begin(), sp.lower_bound(lowest));
                else sp.erase(sp.upper_bound(highest), sp.end());
                std::fill(sums[side].begin(), sums[side].end(), 0.0);
            }
            for (const SpectralRow& sr : spectral) {
                std::fill(buffer.real, buffer.real + w, 0.0);
                for (const Tap& t : sr.taps) buffer.real[t.offset] = t.weight;
                fftw_execute_dft_r2c(fft.forward, buffer.real, buffer.spec);
                for (int k = 0; k < fft.bins; ++k) weights[2 * k] = weights[2 * k + 1] = buffer.spec[k][0];
                for (int side = 0; side < outputs; ++side) {
                    // std::complex<double> is an array of two doubles (re, im).
                    const double* f = reinterpret_cast<const double*>(spectrum_of(windows[side], input_row(side, sr.row)).data());
                    double* sum = reinterpret_cast<double*>(sums[side].data());
                    for (int c = 0; c < 3; ++c) accumulate_product(sum + 2 * c * fft.bins, weights.data(), f + 2 * c * fft.bins, 2 * static_cast<size_t>(fft.bins));
                }
            }
            for (int side = 0; side < outputs; ++side) {
                float* o = out.rgb.data() + (side == 0 ? y : mirror) * stride;
                for (int c = 0; c < 3; ++c) {
                    for (int k = 0; k < fft.bins; ++k)
                        buffer.spec[k][0] = sums[side][c * fft.bins + k].real(), buffer.spec[k][1] = sums[side][c * fft.bins + k].imag();
                    fftw_execute_dft_c2r(fft.backward, buffer.spec, buffer.real);
                    for (int x = 0; x < w; ++x) o[3 * x + c] = static_cast<float>(o[3 * x + c] + buffer.real[x] / w);
                }
            }
        }
    });
}

Image stencil_convolve(const Image& input, const ZonalKernel& kernel, const NearField& near) {
    Image out{input.width, input.height, PixelBuffer(input.rgb.size(), 0.0f)};
    stencil_accumulate(input, kernel, near, out);
    return out;
}

std::vector<BrightCluster> cluster_bright(const std::vector<BrightPixel>& pixels, int width, int height) {
    const LatLongGrid in{width, height};
    using Source = BrightCluster::Source;
    // Clusters: the bright pixels of each tile of kTile x kTile input pixels
    // (a tile whose cap is pi/4 or wider, near a pole, becomes one cluster
    // per pixel).
    constexpr int kTile = 16;
    std::map<std::pair<int, int>, BrightCluster> tiles;
    for (const BrightPixel& p : pixels) {
        Source s;
        s.cell = pixel_cell(in, p.x, p.y);
        s.centre = in.centre(p.x, p.y);
        s.moment = cell_vector_integral(s.cell);
        s.radius = cell_radius(s.cell, s.centre);
        s.sin_radius = std::sin(std::min(s.radius, 0.5 * kPi));
        for (int c = 0; c < 3; ++c) s.rgb[c] = p.rgb[c];
        tiles[{p.y / kTile, p.x / kTile}].sources.push_back(s);
    }
    std::vector<BrightCluster> clusters;
    for (auto& [key, cluster] : tiles) {
        Vec3 sum{0, 0, 0};
        for (const Source& s : cluster.sources) sum = {sum.x + s.centre.x, sum.y + s.centre.y, sum.z + s.centre.z};
        const double norm = std::sqrt(dot(sum, sum));
        cluster.centre = {sum.x / norm, sum.y / norm, sum.z / norm};
        double radius = 0.0;
        for (const Source& s : cluster.sources) radius = std::max(radius, angle_between(cluster.centre, s.centre) + s.radius);
        for (int c = 0; c < 3; ++c) {
            Vec3 m{0, 0, 0};
            for (const Source& s : cluster.sources)
                m = {m.x + s.rgb[c] * s.moment.x, m.y + s.rgb[c] * s.moment.y, m.z + s.rgb[c] * s.moment.z};
            cluster.moment[c] = m;
        }
        if (radius < 0.25 * kPi) {
            cluster.sin_radius = std::sin(radius);
            clusters.push_back(std::move(cluster));
        } else {  // too wide to bound usefully: every source its own cluster
            for (const Source& s : cluster.sources) {
                BrightCluster one;
                one.centre = s.centre;
                one.sin_radius = s.sin_radius;
                for (int c = 0; c < 3; ++c) one.moment[c] = {s.rgb[c] * s.moment.x, s.rgb[c] * s.moment.y, s.rgb[c] * s.moment.z};
                one.sources.push_back(s);
                clusters.push_back(std::move(one));
            }
        }
    }
    return clusters;
}

void clusters_at(const std::vector<BrightCluster>& clusters, const ZonalKernel& kernel, const Vec3& n, double sum[3]) {
    const double cosine = kernel.features().clamped_cosine;
    for (const BrightCluster& cl : clusters) {
        const double c = dot(n, cl.centre);
        if (c <= -cl.sin_radius) continue;  // wholly below the horizon
        if (c > cl.sin_radius) {             // wholly above: linear
            for (int k = 0; k < 3; ++k) sum[k] += cosine * dot(n, cl.moment[k]);
            continue;
        }
        for (const BrightCluster::Source& s : cl.sources) {  // the horizon crosses the cap
            const double cs = dot(n, s.centre);
            if (cs <= -s.sin_radius) continue;
            const double w = cs > s.sin_radius ? cosine * dot(n, s.moment) : cell_integral(kernel, n, s.cell);
            for (int k = 0; k < 3; ++k) sum[k] += w * s.rgb[k];
        }
    }
}

namespace {

// The clamped cosine c max(n . omega, 0) is linear in omega wherever a cell
// lies wholly above the normal's horizon, so there a whole cluster of bright
// pixels acts through one vector: c n . sum_p L_p integral_p omega d omega.
// Only the normals whose horizon crosses a cluster's bounding cap (a band
// about as wide as the cap) take its pixels one by one. On forest at
// 2048x1024 (891 bright pixels, 512x256 irradiance) the irradiance took
// 2.58 s and takes 0.63 s.
void scatter_bright_cosine(const std::vector<BrightPixel>& pixels, int width, int height, const ZonalKernel& kernel, Image& out) {
    const LatLongGrid og{out.width, out.height};
    const std::vector<BrightCluster> clusters = cluster_bright(pixels, width, height);
    const size_t stride = 3 * static_cast<size_t>(out.width);
    parallel_for(out.height, [&](int y) {
        std::vector<double> acc(stride, 0.0);
        for (int x = 0; x < out.width; ++x) {
            const Vec3 n = og.centre(x, y);
            double* a = acc.data() + 3 * static_cast<size_t>(x);
            clusters_at(clusters, kernel, n, a);
        }
        float* o = out.rgb.data() + y * stride;
        for (size_t k = 0; k < stride; ++k) o[k] += static_cast<float>(acc[k]);
    });
}
}  // namespace

void scatter_bright(const std::vector<BrightPixel>& pixels, int width, int height, const ZonalKernel& kernel, Image& out) {
    if (pixels.empty()) return;
    if (kernel.features().clamped_cosine > 0.0) return scatter_bright_cosine(pixels, width, height, kernel, out);
    const LatLongGrid in{width, height}, og{out.width, out.height};
    const KernelFeatures& f = kernel.features();
    const double cosine = f.clamped_cosine;  // > 0: K = cosine max(cos, 0)
    struct Source {
        int x;
        Cell cell;
        Vec3 centre, moment;  // moment = integral of omega over the cell
        double lon, radius;
        double rgb[3];
    };
    // The sources by input row.
    struct Row {
        int y;
        double lat, radius;  // radius: the largest of its cells
        std::vector<Source> sources;
    };
    std::vector<Row> rows;
    {
        std::vector<BrightPixel> sorted = pixels;
        std::stable_sort(sorted.begin(), sorted.end(), [](const BrightPixel& a, const BrightPixel& b) { return a.y < b.y; });
        for (const BrightPixel& p : sorted) {
            if (rows.empty() || rows.back().y != p.y) rows.push_back({p.y, in.lat_of_row_edge(p.y + 0.5), 0.0, {}});
            Source s;
            s.x = p.x;
            s.cell = pixel_cell(in, p.x, p.y);
            s.centre = in.centre(p.x, p.y);
            s.moment = cell_vector_integral(s.cell);
            s.lon = in.lon_of_column_edge(p.x + 0.5);
            s.radius = cell_radius(s.cell, s.centre);
            for (int c = 0; c < 3; ++c) s.rgb[c] = p.rgb[c];
            rows.back().radius = std::max(rows.back().radius, s.radius);
            rows.back().sources.push_back(s);
        }
    }
    // A lat-long grid is invariant under rotation in longitude: when the
    // output's columns are whole multiples of the input's, the weight of
    // source column xs at output column x depends only on xs - ratio x, so
    // within one (output row, input row) pair each weight is computed once
    // and shared by every source of the row that needs it.
    const bool invariant = width % out.width == 0;
    const int ratio = invariant ? width / out.width : 0;
    const size_t stride = 3 * static_cast<size_t>(out.width);
    parallel_for(out.height, [&](int y) {
        const double lat_o = og.lat_of_row_edge(y + 0.5);
        std::vector<double> acc(stride, 0.0);
        std::vector<double> cache(invariant ? width : 0, std::nan(""));
        std::vector<int> cached;
        for (const Row& row : rows) {
            if (std::abs(lat_o - row.lat) > f.support + row.radius) continue;
            for (const Source& s : row.sources) {
                const double reach = f.support + s.radius;
                // Output columns within reach of the source: |lon_o - lon_s| <= dlon.
                const double dlon = longitude_reach(lat_o, row.lat, reach);
                if (dlon < 0.0) continue;
                int x0 = 0, x1 = out.width - 1;
                if (dlon < kPi) {
                    // Column x has centre longitude pi - 2 pi (x + 0.5) / W.
                    const double xc = (kPi - s.lon) * out.width / (2.0 * kPi) - 0.5, dx = dlon * out.width / (2.0 * kPi);
                    x0 = static_cast<int>(std::floor(xc - dx)) - 1;
                    x1 = static_cast<int>(std::ceil(xc + dx)) + 1;
                    if (x1 - x0 + 1 >= out.width) x0 = 0, x1 = out.width - 1;
                }
                for (int xx = x0; xx <= x1; ++xx) {
                    const int x = ((xx % out.width) + out.width) % out.width;
                    auto weight = [&] {
                        const Vec3 axis = og.centre(x, y);
                        const double d = angle_between(axis, s.centre);
                        if (d - s.radius > f.support) return 0.0;
                        // Wholly above the horizon of the axis: the clamped cosine is linear there.
                        return cosine > 0.0 && d + s.radius < kPi / 2 ? cosine * dot(axis, s.moment) : cell_integral(kernel, axis, s.cell);
                    };
                    double w;
                    if (invariant) {
                        const int delta = ((s.x - ratio * x) % width + width) % width;
                        if (std::isnan(cache[delta])) cache[delta] = weight(), cached.push_back(delta);
                        w = cache[delta];
                    } else {
                        w = weight();
                    }
                    if (w != 0.0)
                        for (int c = 0; c < 3; ++c) acc[3 * x + c] += w * s.rgb[c];
                }
            }
            for (int delta : cached) cache[delta] = std::nan("");
            cached.clear();
        }
        float* o = out.rgb.data() + y * stride;
        for (size_t k = 0; k < stride; ++k) o[k] += static_cast<float>(acc[k]);
    });
}

}  // namespace fogmap
