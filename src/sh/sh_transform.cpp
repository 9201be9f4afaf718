#include "sh/sh_transform.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/fft.h"
#include "core/parallel.h"

#include <optional>

extern "C" {
#include <libsharp/sharp.h>
#include <libsharp/sharp_almhelpers.h>
#include <libsharp/sharp_geomhelpers.h>
}

namespace fogmap {
namespace {

// Owner of libsharp's alm descriptor.
struct AlmLayout {
    sharp_alm_info* info = nullptr;
    explicit AlmLayout(int lmax) { sharp_make_triangular_alm_info(lmax, lmax, 1, &info); }
    ~AlmLayout() { sharp_destroy_alm_info(info); }
    AlmLayout(const AlmLayout&) = delete;
    AlmLayout& operator=(const AlmLayout&) = delete;
};

}  // namespace

int max_exact_band(int height) { return std::max(0, (height - 1) / 2); }

namespace {

// Rows of a chunk: north rows [first, last) and their mirrors, so that every
// ring of a chunk has its partner in it.
std::vector<int> chunk_rows(int height, int first, int last) {
    std::vector<int> rows;
    for (int j = first; j < last; ++j) {
        rows.push_back(j);
        if (height - 1 - j != j) rows.push_back(height - 1 - j);
    }
    return rows;
}

// North rows per chunk: about 2^22 doubles (32 MB) of ring values, and at
// least one pair.
int chunk_pairs(int ring_width) { return std::max(1, (1 << 22) / (2 * std::max(ring_width, 1))); }

// One libsharp call over a chunk's rings, in one internal chunk: libsharp
// splits a job of fewer than chunksize_min pairs into pieces of that many and
// prepares its Legendre recursion anew for each (per m, O(lmax)), which at
// 8192x4096 took 4% of the airlight's time. Our chunks already bound the
// memory its phase buffers take; its default (100) is restored after.
void execute_chunk(sharp_jobtype type, void* alm, void* map, const sharp_geom_info* geometry, const sharp_alm_info* layout, int flags, int rings) {
    constexpr int kLibsharpChunksizeMin = 100;
    sharp_set_chunksize_min(std::max(kLibsharpChunksizeMin, rings));
    sharp_execute(type, 0, alm, map, geometry, layout, flags, nullptr, nullptr);
    sharp_set_chunksize_min(kLibsharpChunksizeMin);
}

// The narrowest ring that holds the Fourier terms m <= lmax of a ring of
// `width` without aliasing (W' >= 2 lmax + 2, a power of two), or `width`.
int reduced_width(int width, int lmax) {
    int w = 8;
    while (w < 2 * lmax + 2) w *= 2;
    return w < width ? w : width;
}

// Cap on the exponent of the azimuthal curvature factor below. Beyond the
// turning point m = l sin(theta) the Legendre function is evanescent and
// its product with any bounded factor negligible; before it the exponent
// is at most l (l + 1) eps <= pi^2 / 96 ~ 0.1 (L = H/2).
constexpr double kMaxAzimuthalTerm = 0.25;

// One ring of `width` to `reduced` samples with the same Fourier terms up to
// lmax, scaled by reduced / width (so that a per-pixel weight of 2 pi / reduced
// gives the same sums as 2 pi / width did): FFT, keep, inverse FFT. With
// eps > 0, term m is also scaled by exp((m^2 / sin^2 theta - 1) eps): the
// azimuthal part of the midpoint rule's curvature term (sh_analysis_streamed).
class RingReducer {
public:
    RingReducer(int width, int reduced, int lmax) : fft_(width, reduced), lmax_(lmax) {}

    // values: `width` in, the first `reduced` out. Safe from several threads.
    void reduce(double* values, double sin2_theta = 1.0, double eps = 0.0) const {
        FftBuffer buffer(fft_);
        std::copy(values, values + fft_.n, buffer.real);
        fftw_execute_dft_r2c(fft_.forward, buffer.real, buffer.spec);
        const double scale = 1.0 / fft_.n;  // FFTW's inverse is unnormalised: 1 / W' and W' / W
        for (int m = 0; m <= fft_.inverse_n / 2; ++m) {
            const double keep = m <= lmax_ ? scale * std::exp(std::min((m * static_cast<double>(m) / sin2_theta - 1.0) * eps, kMaxAzimuthalTerm)) : 0.0;
            buffer.spec[m][0] *= keep;
            buffer.spec[m][1] *= keep;
        }
        fftw_execute_dft_c2r(fft_.backward, buffer.spec, buffer.real);
        std::copy(buffer.real, buffer.real + fft_.inverse_n, values);
    }

private:
    RealFft fft_;
    int lmax_;
};

// North rows nearest each pole that keep the two-node rule under
// RingRule::CellsMidpoint: the midpoint expansion drops a term
// (dtheta^3 / 24) cos(theta) dP/dtheta whose size against the row's integral
// is ~ pi / (48 (j + 1/2)) at the top band, 2.6e-4 from row 128 on.
constexpr int kPolarRows = 128;

}  // namespace

std::vector<double> ring_weights(int height, int width) {
    // libsharp's own Fejer-1 geometry (ring j at offset j): O(H log H) where
    // the rule's direct sum is O(H^2).
    sharp_geom_info* info = nullptr;
    sharp_make_fejer1_geom_info(height, width, 0.0, 1, 1, &info);
    std::vector<double> w(height);
    for (int p = 0; p < info->npairs; ++p) {
        const sharp_ringpair& pair = info->pair[p];
        w[pair.r1.ofs] = pair.r1.weight;
        if (pair.r2.nph > 0) w[pair.r2.ofs] = pair.r2.weight;
    }
    sharp_destroy_geom_info(info);
    return w;
}

ShCoefficients sh_analysis_streamed(int width, int height, double phi0, int lmax, RingRule rule, const RingReader& read) {
    if (width < 1 || height < 1) throw_invalid("SH analysis: empty map");
    if (lmax < 0) throw_invalid("SH analysis: lmax must be >= 0");
    ShCoefficients out;
    out.lmax = lmax;
    out.alm.assign(ShCoefficients::count(lmax), {0.0, 0.0});
    AlmLayout layout(lmax);
    const int reduced = reduced_width(width, lmax);
    const bool midpoint = rule == RingRule::CellsMidpoint;
    std::optional<RingReducer> reducer;
    if (reduced < width || midpoint) reducer.emplace(width, reduced, lmax);
    const std::vector<double> fejer = rule == RingRule::Fejer ? ring_weights(height, reduced) : std::vector<double>{};
    const int north = (height + 1) / 2, pairs = chunk_pairs(width);
    const double dtheta = M_PI / height, eps = dtheta * dtheta / 24.0;  // the midpoint rule's curvature term
    LargeVector<double> values;  // a chunk of rings: huge pages at high resolution

    // North rows [begin, end) and their mirrors, each row with `per_row`
    // nodes (curved: one node carrying the midpoint rule's curvature term).
    auto analyse_rows = [&](int begin, int end, int per_row, bool curved) {
        for (int first = begin; first < end; first += pairs) {
            const std::vector<int> rows = chunk_rows(height, first, std::min(end, first + pairs));
            const int n = static_cast<int>(rows.size());
            // Read at full width; a reduced ring keeps its first `reduced` values.
            values.resize(static_cast<size_t>(n) * width);
            parallel_for(n, [&](int i) {
                double* ring = values.data() + static_cast<size_t>(i) * width;
                read(rows[i], ring);
                if (curved) {
                    const double s = std::sin((rows[i] + 0.5) * dtheta);
                    reducer->reduce(ring, s * s, eps);
                } else if (reducer && reduced < width) {
                    reducer->reduce(ring);
                }
            });
            // Ring geometry: one node per row (Fejer, or the midpoint in theta),
            // or the two Gauss nodes in cos(theta) of the row's band, both
            // reading the row (cells).
            std::vector<int> nph(n * per_row, reduced), stride(n * per_row, 1);
            std::vector<ptrdiff_t> ofs(n * per_row);
            std::vector<double> phi(n * per_row, phi0), theta(n * per_row), weight(n * per_row);
            for (int i = 0; i < n; ++i) {
                const int j = rows[i];
                for (int k = 0; k < per_row; ++k) {
                    const int r = per_row * i + k;
                    ofs[r] = static_cast<ptrdiff_t>(i) * width;
                    if (rule == RingRule::Fejer || curved) {
                        theta[r] = (j + 0.5) * dtheta;
                        weight[r] = curved ? dtheta * std::sin(theta[r]) * 2.0 * M_PI / reduced : fejer[j];
                    } else {
                        const double u0 = std::cos((j + 1.0) * dtheta), u1 = std::cos(j * dtheta);
                        const double mid = 0.5 * (u0 + u1), half = 0.5 * (u1 - u0);
                        theta[r] = std::acos(mid + (k ? 1.0 : -1.0) * half / std::sqrt(3.0));
                        weight[r] = half * 2.0 * M_PI / reduced;
                    }
                }
            }
            sharp_geom_info* geometry = nullptr;
            sharp_make_geom_info(n * per_row, nph.data(), ofs.data(), stride.data(), phi.data(), theta.data(), weight.data(), &geometry);
            void* alm_ptr = out.alm.data();
            void* map_ptr = values.data();
            execute_chunk(SHARP_MAP2ALM, &alm_ptr, &map_ptr, geometry, layout.info, SHARP_DP | SHARP_ADD, n * per_row);
            sharp_destroy_geom_info(geometry);
        }
    };
    // The band's part of the curvature term, exp(-l (l + 1) eps), on every coefficient.
    auto scale_by_band = [&](bool inverse) {
        for (int m = 0; m <= lmax; ++m)
            for (int l = m; l <= lmax; ++l) out.at(l, m) *= std::exp((inverse ? 1.0 : -1.0) * l * (l + 1.0) * eps);
    };

    if (rule == RingRule::Fejer) {
        analyse_rows(0, north, 1, false);
    } else if (!midpoint) {
        analyse_rows(0, north, 2, false);
    } else {
        // Polar rows by two nodes; then the others by one, whose band factor
        // must not touch the polar rows' share: divided out before, applied after.
        const int polar = std::min(north, kPolarRows);
        analyse_rows(0, polar, 2, false);
        if (polar < north) {
            scale_by_band(true);
            analyse_rows(polar, north, 1, true);
            scale_by_band(false);
        }
    }
    if (rule != RingRule::Fejer) {
        // The azimuthal box: the mean of e^{-i m phi} over a pixel is sinc(m pi / W).
        for (int m = 1; m <= lmax; ++m) {
            const double x = m * M_PI / width, sinc = std::sin(x) / x;
            for (int l = m; l <= lmax; ++l) out.at(l, m) *= sinc;
        }
    }
    return out;
}

void sh_synthesis_streamed(const ShCoefficients& coefficients, int width, int height, double phi0, const RingWriter& write) {
    if (width < 1 || height < 1) throw_invalid("SH synthesis: empty map");
    AlmLayout layout(coefficients.lmax);
    const int north = (height + 1) / 2, pairs = chunk_pairs(width);
    LargeVector<double> values;  // a chunk of rings: huge pages at high resolution
    for (int first = 0; first < north; first += pairs) {
        const std::vector<int> rows = chunk_rows(height, first, std::min(north, first + pairs));
        const int n = static_cast<int>(rows.size());
        values.assign(static_cast<size_t>(n) * width, 0.0);
        std::vector<int> nph(n, width), stride(n, 1);
        std::vector<ptrdiff_t> ofs(n);
        std::vector<double> phi(n, phi0), theta(n), weight(n, 1.0);
        for (int i = 0; i < n; ++i) {
            ofs[i] = static_cast<ptrdiff_t>(i) * width;
            theta[i] = (rows[i] + 0.5) * M_PI / height;
        }
        sharp_geom_info* geometry = nullptr;
        sharp_make_geom_info(n, nph.data(), ofs.data(), stride.data(), phi.data(), theta.data(), weight.data(), &geometry);
        const void* alm_ptr = coefficients.alm.data();
        void* map_ptr = values.data();
        execute_chunk(SHARP_ALM2MAP, const_cast<void**>(&alm_ptr), &map_ptr, geometry, layout.info, SHARP_DP, n);
        sharp_destroy_geom_info(geometry);
        parallel_for(n, [&](int i) { write(rows[i], values.data() + static_cast<size_t>(i) * width); });
    }
}

namespace {
RingReader ring_map_reader(const RingMap& map) {
    if (map.width < 1 || map.height < 1 || map.values.size() != static_cast<size_t>(map.width) * map.height)
        throw_invalid("SH analysis: map size mismatch");
    return [&map](int ring, double* values) {
        const double* row = map.values.data() + static_cast<size_t>(ring) * map.width;
        std::copy(row, row + map.width, values);
    };
}
}  // namespace

ShCoefficients sh_analysis(const RingMap& map, int lmax) {
    return sh_analysis_streamed(map.width, map.height, map.phi0, lmax, RingRule::Fejer, ring_map_reader(map));
}

ShCoefficients sh_analysis_cells(const RingMap& map, int lmax) {
    return sh_analysis_streamed(map.width, map.height, map.phi0, lmax, RingRule::Cells, ring_map_reader(map));
}

RingMap sh_synthesis(const ShCoefficients& coefficients, int width, int height, double phi0) {
    RingMap map;
    map.width = width;
    map.height = height;
    map.phi0 = phi0;
    map.values.assign(static_cast<size_t>(width) * height, 0.0);
    sh_synthesis_streamed(coefficients, width, height, phi0, [&](int ring, const double* values) {
        std::copy(values, values + width, map.values.data() + static_cast<size_t>(ring) * width);
    });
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

void sh_multiply_in_place(ShCoefficients& coefficients, const std::vector<double>& multiplier) {
    const int lmax = coefficients.lmax;
    if (static_cast<int>(multiplier.size()) <= lmax) throw_invalid("SH multiply: fewer multipliers than bands");
    for (int m = 0; m <= lmax; ++m)
        for (int l = m; l <= lmax; ++l) coefficients.at(l, m) *= multiplier[l];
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
