#include "core/direct.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>

#include "core/parallel.h"

#include <fftw3.h>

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

std::vector<Tap> build_stencil(const LatLongGrid& g, int y, const ZonalKernel& kernel, const NearField& near) {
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
            const Cell cell = pixel_cell(g, distance, row);
            double w = cell_integral(kernel, o, cell);
            if (near.far) w -= cell_integral(*near.far, o, cell);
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
// Measured on forest at 2048x1024: the airlight's near field 4.5 s -> 1.7 s.
constexpr size_t kFftTaps = 24;

// FFTW plans and buffers of one row length. Plans are made once, before the
// parallel loops (FFTW's planner is not thread-safe); fftw_execute_dft_* on
// other arrays of the same alignment (all come from fftw_malloc) is.
struct RowFft {
    int n = 0, bins = 0;
    fftw_plan forward = nullptr, backward = nullptr;
    explicit RowFft(int width) : n(width), bins(width / 2 + 1) {
        double* real = fftw_alloc_real(n);
        fftw_complex* spec = fftw_alloc_complex(bins);
        forward = fftw_plan_dft_r2c_1d(n, real, spec, FFTW_ESTIMATE);
        backward = fftw_plan_dft_c2r_1d(n, spec, real, FFTW_ESTIMATE);
        fftw_free(real);
        fftw_free(spec);
    }
    ~RowFft() {
        fftw_destroy_plan(forward);
        fftw_destroy_plan(backward);
    }
    RowFft(const RowFft&) = delete;
    RowFft& operator=(const RowFft&) = delete;
};

struct FftBuffer {
    double* real;
    fftw_complex* spec;
    explicit FftBuffer(const RowFft& f) : real(fftw_alloc_real(f.n)), spec(fftw_alloc_complex(f.bins)) {}
    ~FftBuffer() {
        fftw_free(real);
        fftw_free(spec);
    }
    FftBuffer(const FftBuffer&) = delete;
    FftBuffer& operator=(const FftBuffer&) = delete;
};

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
    std::vector<std::vector<Tap>> stencils(north);
    parallel_for(north, [&](int y) { stencils[y] = build_stencil(g, y, kernel, near); });

    // Input rows with many taps in a stencil leave its tap list: they are
    // applied as correlations through the FFT.
    std::vector<std::vector<SpectralRow>> spectral(north);
    for (int y = 0; y < north; ++y) {
        std::vector<Tap>& taps = stencils[y];
        std::vector<Tap> kept;
        for (size_t i = 0; i < taps.size();) {
            size_t j = i;
            while (j < taps.size() && taps[j].row == taps[i].row) ++j;
            // Only with a far field: a stencil alone (a non-negative kernel on a
            // non-negative map) must stay exactly non-negative, which rounding
            // in the FFT (~1e-16 of the row's largest term) would not keep.
            if (j - i < kFftTaps || !near.far) kept.insert(kept.end(), taps.begin() + i, taps.begin() + j);
            else spectral[y].push_back({taps[i].row, std::vector<Tap>(taps.begin() + i, taps.begin() + j)});
            i = j;
        }
        taps = std::move(kept);
    }
    const RowFft fft(w);
    const size_t stride = 3 * static_cast<size_t>(w);

    // Output rows in runs of consecutive rows, so that the spectra of the
    // input rows a run reads are made once for it (a sliding window: input
    // rows behind the current output row's reach are dropped).
    constexpr int kRun = 16;
    parallel_for((h + kRun - 1) / kRun, [&](int item) {
        FftBuffer buffer(fft);
        std::map<int, std::vector<std::complex<double>>> spectra;  // input row -> 3 channels x bins
        auto spectrum_of = [&](int row) -> const std::vector<std::complex<double>>& {
            auto it = spectra.find(row);
            if (it != spectra.end()) return it->second;
            std::vector<std::complex<double>> sp(3 * static_cast<size_t>(fft.bins));
            const float* in = input.rgb.data() + row * stride;
            for (int c = 0; c < 3; ++c) {
                for (int x = 0; x < w; ++x) buffer.real[x] = in[3 * x + c];
                fftw_execute_dft_r2c(fft.forward, buffer.real, buffer.spec);
                for (int k = 0; k < fft.bins; ++k) sp[c * fft.bins + k] = {buffer.spec[k][0], buffer.spec[k][1]};
            }
            return spectra.emplace(row, std::move(sp)).first->second;
        };
        std::vector<std::complex<double>> sum(3 * static_cast<size_t>(fft.bins)), weights(fft.bins);
        for (int y = item * kRun; y < std::min(h, (item + 1) * kRun); ++y) {
            const bool mirrored = y >= north;
            const int sy = mirrored ? h - 1 - y : y;
            const std::vector<Tap>& taps = stencils[sy];
            float* o = out.rgb.data() + y * stride;
            // out(x) += w L(x + offset), wrapping in longitude. The row is done in
            // blocks of columns whose sums stay in the first-level cache while
            // every tap passes over them.
            constexpr size_t kBlock = 768;  // values: 6 KB of doubles
            double acc[kBlock];
            for (size_t k0 = 0; k0 < stride; k0 += kBlock) {
                const size_t n = std::min(kBlock, stride - k0);
                std::fill(acc, acc + n, 0.0);
                for (const Tap& t : taps) {
                    const int row = mirrored ? h - 1 - t.row : t.row;
                    const float* in = input.rgb.data() + row * stride;
                    const size_t shift = 3 * static_cast<size_t>(t.offset);
                    const double wt = t.weight;
                    // Source index (k + shift) mod stride, in at most two runs.
                    size_t k = 0, src = (k0 + shift) % stride;
                    while (k < n) {
                        const size_t run = std::min(n - k, stride - src);
                        const float* s = in + src;
                        for (size_t i = 0; i < run; ++i) acc[k + i] += wt * s[i];
                        k += run;
                        src = 0;
                    }
                }
                for (size_t i = 0; i < n; ++i) o[k0 + i] = static_cast<float>(o[k0 + i] + acc[i]);
            }
            if (spectral[sy].empty()) continue;
            // The correlation out(x) = sum_d w(d) L(x + d) is conj(W(k)) L(k) in
            // the DFT; summed over the spectral rows, then one inverse per channel.
            int lowest = h;
            for (const SpectralRow& sr : spectral[sy]) lowest = std::min(lowest, mirrored ? h - 1 - sr.row : sr.row);
            spectra.erase(spectra.begin(), spectra.lower_bound(lowest));
            std::fill(sum.begin(), sum.end(), 0.0);
            for (const SpectralRow& sr : spectral[sy]) {
                std::fill(buffer.real, buffer.real + w, 0.0);
                for (const Tap& t : sr.taps) buffer.real[t.offset] = t.weight;
                fftw_execute_dft_r2c(fft.forward, buffer.real, buffer.spec);
                for (int k = 0; k < fft.bins; ++k) weights[k] = {buffer.spec[k][0], -buffer.spec[k][1]};  // conjugated
                const std::vector<std::complex<double>>& f = spectrum_of(mirrored ? h - 1 - sr.row : sr.row);
                for (int c = 0; c < 3; ++c)
                    for (int k = 0; k < fft.bins; ++k) sum[c * fft.bins + k] += weights[k] * f[c * fft.bins + k];
            }
            for (int c = 0; c < 3; ++c) {
                for (int k = 0; k < fft.bins; ++k) buffer.spec[k][0] = sum[c * fft.bins + k].real(), buffer.spec[k][1] = sum[c * fft.bins + k].imag();
                fftw_execute_dft_c2r(fft.backward, buffer.spec, buffer.real);
                for (int x = 0; x < w; ++x) o[3 * x + c] = static_cast<float>(o[3 * x + c] + buffer.real[x] / w);
            }
        }
    });
}

Image stencil_convolve(const Image& input, const ZonalKernel& kernel, const NearField& near) {
    Image out{input.width, input.height, std::vector<float>(input.rgb.size(), 0.0f)};
    stencil_accumulate(input, kernel, near, out);
    return out;
}

namespace {

// The clamped cosine c max(n . omega, 0) is linear in omega wherever a cell
// lies wholly above the normal's horizon, so there a whole cluster of bright
// pixels acts through one vector: c n . sum_p L_p integral_p omega d omega.
// Only the normals whose horizon crosses a cluster's bounding cap (a band
// about as wide as the cap) take its pixels one by one. On forest at
// 2048x1024 (891 bright pixels, 512x256 irradiance) this is what takes the
// bright part from seconds to milliseconds.
void scatter_bright_cosine(const std::vector<BrightPixel>& pixels, int width, int height, const ZonalKernel& kernel, Image& out) {
    const LatLongGrid in{width, height}, og{out.width, out.height};
    const double cosine = kernel.features().clamped_cosine;
    struct Source {
        Cell cell;
        Vec3 centre, moment;
        double radius;
        double rgb[3];
    };
    struct Cluster {
        Vec3 centre;             // unit vector
        double sin_radius = 0;   // sin of the cap's angular radius (cap within pi/2)
        Vec3 moment[3];          // per channel: sum L_p integral_p omega
        std::vector<Source> sources;
    };
    // Clusters: the bright pixels of each tile of kTile x kTile input pixels
    // (a tile wider than 0.5 rad in longitude, near a pole, is split further).
    constexpr int kTile = 16;
    std::map<std::pair<int, int>, Cluster> tiles;
    for (const BrightPixel& p : pixels) {
        Source s;
        s.cell = pixel_cell(in, p.x, p.y);
        s.centre = in.centre(p.x, p.y);
        s.moment = cell_vector_integral(s.cell);
        s.radius = cell_radius(s.cell, s.centre);
        for (int c = 0; c < 3; ++c) s.rgb[c] = p.rgb[c];
        tiles[{p.y / kTile, p.x / kTile}].sources.push_back(s);
    }
    std::vector<Cluster> clusters;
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
                Cluster one;
                one.centre = s.centre;
                one.sin_radius = std::sin(std::min(s.radius, 0.5 * kPi));
                for (int c = 0; c < 3; ++c) one.moment[c] = {s.rgb[c] * s.moment.x, s.rgb[c] * s.moment.y, s.rgb[c] * s.moment.z};
                one.sources.push_back(s);
                clusters.push_back(std::move(one));
            }
        }
    }
    const size_t stride = 3 * static_cast<size_t>(out.width);
    parallel_for(out.height, [&](int y) {
        std::vector<double> acc(stride, 0.0);
        for (int x = 0; x < out.width; ++x) {
            const Vec3 n = og.centre(x, y);
            double* a = acc.data() + 3 * static_cast<size_t>(x);
            for (const Cluster& cl : clusters) {
                const double c = dot(n, cl.centre);
                if (c <= -cl.sin_radius) continue;  // wholly below the horizon
                if (c > cl.sin_radius) {             // wholly above: linear
                    for (int k = 0; k < 3; ++k) a[k] += cosine * dot(n, cl.moment[k]);
                    continue;
                }
                for (const Source& s : cl.sources) {  // the horizon crosses the cap
                    const double cs = dot(n, s.centre), sr = std::sin(std::min(s.radius, 0.5 * kPi));
                    if (cs <= -sr) continue;
                    const double w = cs > sr ? cosine * dot(n, s.moment) : cell_integral(kernel, n, s.cell);
                    for (int k = 0; k < 3; ++k) a[k] += w * s.rgb[k];
                }
            }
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
