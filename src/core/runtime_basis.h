// Fog at any thickness and any object depth at run time: a low-rank basis
// over (Tsv, Tvp) of the airlight kernels (docs/design.md section 11).
//
// Every airlight kernel here is min(Tvp, Tsv) e^-Tsv M(gamma; Tsv, d), with
// d = Tvp / Tsv = Dvp / Dsv the object's distance over the environment's
// (d = inf: the background, where the factor is Tsv e^-Tsv and M is the
// PSF over it). The basis is R of those kernels, M_k = M(Tsv_k, d_k), chosen
// greedily, and coefficients c_k(Tsv, d) by a least-squares fit, weighted so
// that the fit's error is relative at every angle:
//     M(gamma; Tsv, d) ~ sum_k c_k(Tsv, d) M_k(gamma),
//     |error| <= X (M(gamma) + 1e-3 mean(M))   for gamma >= min_angle.
// For a non-negative map L that bounds every pixel of the airlight by the
// same X, relative to the pixel plus 1e-3 of the map's mean, so
//     fogged(Tsv)      = e^-Tsv X[L] + Tsv e^-Tsv sum_k c_k(Tsv, inf) X[L conv M_k]
//                        (k < column_rank with column_first),
//     La_env(Tsv, Tvp) =     min(Tvp, Tsv) e^-Tsv sum_k c_k(Tsv, Tvp) X[L conv M_k]
// for any filter X (the background itself, irradiance, a specular lobe).
// Rank 1 with M_1 = NPSF and c = 1 is the paper's factorisation (eq. 22).
#pragma once
#include <cmath>
#include <string>
#include <vector>

#include "core/kernel.h"

namespace fogmap {

struct RuntimeBasisOptions {
    double tsv_min = 0.05, tsv_max = 10.0;  // Tsv range; equal for one Tsv
    // Objects up to this optical depth are fitted (and verified); the table
    // spans d in [0, 1] (an object at most as far as the environment) and
    // d = inf either way. inf: every depth.
    double tvp_max = INFINITY;
    double tolerance = 1e-3;       // X of the bound above
    double min_angle = 3e-3;       // smallest gamma the bound is checked at (half a pixel)
    int max_rank = 48;
    // The medium's Henyey-Greenstein asymmetry (0: isotropic, the paper's);
    // every kernel of the basis and of the fit has this phase.
    double hg_g = 0.0;
    // The background column first: members are added for the samples at
    // d = inf until all of them are within X, and those samples keep their
    // fit by these first column_rank members (c_k(Tsv, inf) = 0 beyond);
    // the depth samples then add theirs. The fogged lighting, and so every
    // filter but the background, then needs the first column_rank maps only.
    bool column_first = false;
    // Each node's fit also weighs ridge |d_k c_k| (d_k: member k's largest
    // value over M + floor) against its residual. Without it (0) members
    // with 1/gamma cores fit objects at depth by cancelling over the pixel
    // next to a bright one, by 4.7e5 at the 1024x512 defaults, so that the
    // maps' rounding can pass the bound there; at 1e-3 the cancellation
    // stays under ~5, for a few more members.
    double ridge = 0.0;
};

struct RuntimeBasis {
    RuntimeBasisOptions options;
    // Table axes. Row i: r = ln Tsv + Tsv uniform, r_i = r(tsv_min) + (r(tsv_max) - r(tsv_min)) i / (rows - 1).
    // Column j < depth_columns: s = depth_max j / (depth_columns - 1) with
    // s = depth_scale d - ln(1 - d), d = Tvp / Tsv clamped to [0, 1 - eps];
    // the last column (index depth_columns) is d = inf, the background.
    int rows = 0, depth_columns = 0;
    double eps = 0.0, depth_scale = 0.0, depth_max = 0.0;
    int rank = 0;
    // Members 0..column_rank-1 alone carry the background column (d = inf):
    // c_k(Tsv, inf) = 0 for k >= column_rank (rank without column_first).
    int column_rank = 0;
    // Over the verified samples at Tvp = inf: the fit's error, and
    // max of sum_(k < column_rank) |c_k M_k| / (M + floor) over the fit's
    // entries, by which a relative rounding u of the maps the background
    // column combines (every filter's L and first column_rank maps) adds at
    // most u max(1, amplification) to the bound's X.
    double column_error = 0.0, column_amplification = 0.0;
    // The same over every verified sample: the members' cancellation (over
    // the cap, without options.ridge, members with 1/gamma cores fit bounded
    // kernels by cancelling: 4.7e5 at the 1024x512 defaults; 5.1 with the
    // ridge of 1e-3). A relative rounding u of the maps and table adds at
    // most u max(1, amplification) to max_error (not in met).
    double amplification = 0.0;
    std::vector<double> tsv_k, tvp_k;  // the basis kernels' parameters (tvp_k may be inf)
    // c_k at the nodes (the least-squares fit of each node's own kernel): [(row * (depth_columns + 1) + column) * rank + k].
    std::vector<double> table;
    double max_error = 0.0;        // over nodes and midpoints (interpolated), relative to the bound
    double node_error = 0.0;       // at the nodes alone
    std::vector<double> error_by_rank;  // max error with the first r kernels, r = 1..rank
    double rank1_npsf_error = 0.0;  // the paper's NPSF (c = 1) at d = inf over the Tsv range
    bool met = false;  // max_error <= X

    // c_k at (tsv, tvp), as an engine interpolates them: Catmull-Rom in the
    // row coordinate (rows past the ends extrapolated linearly; Tsv is one
    // number a frame, so this is done once a frame), linear in the column.
    std::vector<double> coefficients(double tsv, double tvp) const;
    // The same Catmull-Rom step for every column at once: c_k(tsv, column j)
    // at [j * rank + k], j = 0..depth_columns (the last: the background). An
    // engine uploads this once a frame and interpolates columns per pixel.
    std::vector<double> row_at(double tsv) const;
    // The weights of fogged(Tsv) = w_0 X[L] + sum_k w_(1+k) X[B_k]:
    // w_0 = e^-Tsv, w_(1+k) = Tsv e^-Tsv c_k(Tsv, inf).
    std::vector<double> background_weights(double tsv) const;
    // Table coordinates (u, column as a real number) of (tsv, tvp).
    double row_coordinate(double tsv) const;
    double depth_coordinate(double tsv, double tvp) const;
};

// M(gamma; Tsv, Tvp) = K_depth / (min(Tvp, Tsv) e^-Tsv), the form the basis
// and its table use (1 / (4 pi) at Tvp = 0, the limit), as a kernel: basis
// map k is L conv runtime_basis_kernel(tsv_k[k], tvp_k[k]).
double runtime_kernel_value(double gamma, double tsv, double tvp, double hg_g = 0.0);
ZonalKernel runtime_basis_kernel(double tsv, double tvp, double hg_g = 0.0);

// Builds the basis. Progress goes to the work-progress reporter (core/progress.h).
RuntimeBasis build_runtime_basis(const RuntimeBasisOptions& options);

// sup over gamma >= min_angle of |sum_k c_k M_k - M| / (M + 1e-3 mean M) at
// one (tsv, tvp), on a denser angle grid than the fit: an independent check.
double runtime_basis_error(const RuntimeBasis& basis, double tsv, double tvp, int angles = 2000);

}  // namespace fogmap
