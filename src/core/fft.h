// FFTW plans for real rows: a forward transform of one length and an
// inverse of another (the same, or shorter to cut a row to its low terms).
// Plans are made once, before the parallel loops (FFTW's planner is not
// thread-safe); fftw_execute_dft_* on other arrays of the same alignment
// (all from fftw_alloc_*, as FftBuffer's) is, from any thread.
#pragma once

#include <fftw3.h>

namespace fogmap {

struct RealFft {
    int n = 0, bins = 0;  // forward length and its bins n / 2 + 1
    int inverse_n = 0;    // inverse length (at most n)
    fftw_plan forward = nullptr, backward = nullptr;
    explicit RealFft(int length, int inverse_length = 0)
        : n(length), bins(length / 2 + 1), inverse_n(inverse_length > 0 ? inverse_length : length) {
        double* real = fftw_alloc_real(n);
        fftw_complex* spec = fftw_alloc_complex(bins);
        forward = fftw_plan_dft_r2c_1d(n, real, spec, FFTW_ESTIMATE);
        backward = fftw_plan_dft_c2r_1d(inverse_n, spec, real, FFTW_ESTIMATE);
        fftw_free(real);
        fftw_free(spec);
    }
    ~RealFft() {
        fftw_destroy_plan(forward);
        fftw_destroy_plan(backward);
    }
    RealFft(const RealFft&) = delete;
    RealFft& operator=(const RealFft&) = delete;
};

// A row and its spectrum, aligned as FFTW's plans need.
struct FftBuffer {
    double* real;
    fftw_complex* spec;
    explicit FftBuffer(const RealFft& f) : real(fftw_alloc_real(f.n)), spec(fftw_alloc_complex(f.bins)) {}
    ~FftBuffer() {
        fftw_free(real);
        fftw_free(spec);
    }
    FftBuffer(const FftBuffer&) = delete;
    FftBuffer& operator=(const FftBuffer&) = delete;
};

}  // namespace fogmap
