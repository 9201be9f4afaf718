// The higher scattering orders (2, 3, ...) of the environment's light in a
// ball of homogeneous fog around the viewer out to the environment's
// distance, as zonal multipliers (docs/design.md section 20).
//
// The fogged environment's airlight at all orders is taken as
//     K_all = PSF (single scattering, the paper's eq. 20 with the phase) + K_higher,
// K_higher the light that scatters twice or more inside the ball |x| <= Tsv
// whose inside face is the map. In that medium a uniform map of radiance 1 at
// albedo 1 gives radiance 1 (a white furnace), and the orders fall fast
// enough to sum; in the paper's unbounded medium they do not (the medium
// past the sources sends light back without bound, Lambda_0 -> 3 (1-g) Tsv).
//
// K_higher is smooth: its multipliers are estimated by a deterministic walk
// (fixed seeds, results identical at any thread count) of the adjoint
// pencil from the viewer, single scattering removed, to the band where they
// fall below their noise.
#pragma once
#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

namespace fogmap {

struct HigherOrderOptions {
    double tsv = 1.0;
    double g = 0.0;       // Henyey-Greenstein asymmetry
    double albedo = 1.0;  // scattering over extinction
    // The walk stops when every Lambda_l's standard error is at most
    // sigma_target times `scale` (Lambda_0 of all orders, single included).
    double sigma_target = 1e-3;
    long long max_walks = 8'000'000;
    int lmax_cap = 256;
    std::uint64_t seed = 0x5eed'f09'3a9ULL;
    // Called after each round of walks with the fraction done (the walks
    // run over the walks the noise target needs, as last estimated); may be empty.
    std::function<void(double)> progress;
};

// The walked multipliers carry noise in every band, which summed into
// K_higher(gamma) would ring and go negative where the kernel is small (the
// backward light of a forward-scattering medium). So the kernel is fitted to
// them as a non-negative mixture of Henyey-Greenstein lobes,
//     Lambda_l = sum_k a_k rho_k^l,  a_k >= 0,  K_higher = sum_k a_k p_HG(rho_k),
// weighted by their standard errors: positive and smooth at every angle,
// with every band (the twice-scattered light, whose multipliers go as
// g^2l, is such a lobe; each order of an unbounded medium is one).
// The walk of a run at per-pixel tolerance X: the noise target max(X, 1e-4)
// (fogmap convolve, and the bench and tests that hold its outputs).
HigherOrderOptions higher_order_options(double tsv, double g, double albedo, double tolerance);

struct HigherOrderMultipliers {
    std::vector<double> lambda;  // Lambda_0..lmax of orders >= 2, as walked
    std::vector<double> sigma;   // their standard errors (from the spread of batch means)
    int lmax = 0;
    long long walks = 0;
    double scale = 0.0;          // Lambda_0 of all orders: single_lambda0 + lambda[0]
    double sigma_max = 0.0;      // max sigma / scale
    double seconds = 0.0;
    bool converged = true;       // sigma_max <= sigma_target (else max_walks was reached)
    // The fitted mixture: weights a_k >= 0 of HG lobes of asymmetry rho_k.
    std::vector<double> lobe_weight, lobe_rho;
    double fit_chi2 = 0.0;       // sum over the walked bands of ((fit - walked) / sigma)^2, over their count
    double fit_worst = 0.0;      // max |fit - walked| / scale

    // The kernel's stated error, over all orders' Lambda_0: the larger of
    // three of the walk's standard errors and the fit's departure from it.
    double stated_error() const { return std::max(3.0 * sigma_max, fit_worst); }
    // Lambda_l of the fitted kernel, any l.
    double multiplier(int l) const;
    std::vector<double> multipliers(int lmax_out) const;  // Lambda_0..lmax_out
    // The band past which every fitted multiplier is below `fraction` of scale.
    int band_for(double fraction) const;
    // K_higher(gamma) of the fitted kernel.
    double value(double gamma) const;
};

// The collisions a walk takes, about: diffusion out of the ball,
// T^2 (1 - g) / 2 + T (the transport path grows each collision's reach by
// 1 / (1 - g)), or fewer where absorption ends it, 4 / (1 - albedo) + T
// (the weight falls below the roulette's fiftieth). The walk's cost goes
// as this times its walks.
double higher_order_walk_length(double tsv, double g, double albedo);
// Longer walks are refused: at Tsv 50 (isotropic, albedo 1: 1300
// collisions) the walk took 54 s on 2 cores; the limit is Tsv ~ 62 there.
constexpr double kMaxHigherOrderWalk = 2000.0;

// single_lambda0: Lambda_0 of the single-scattering kernel the orders are
// added to (the scale of the noise target). Throws InvalidArgument for a
// walk longer than kMaxHigherOrderWalk.
HigherOrderMultipliers higher_order_multipliers(const HigherOrderOptions& options, double single_lambda0);

}  // namespace fogmap
