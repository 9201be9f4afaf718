// Numerical integration used by the reference evaluators and table builders.
#pragma once
#include <cmath>
#include <vector>

namespace fogmap {

// Gauss-Legendre rule on [-1, 1].
struct GaussRule {
    std::vector<double> nodes;
    std::vector<double> weights;
};

// Small rules as constants, for fixed cell integrals in hot paths
// (cell_integral in latlong.cpp, the stencil weights in direct.cpp).
constexpr double kGauss2Nodes[2] = {-0.5773502691896258, 0.5773502691896258};
constexpr double kGauss2Weights[2] = {1.0, 1.0};
constexpr double kGauss3Nodes[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
constexpr double kGauss3Weights[3] = {0.5555555555555556, 0.8888888888888888, 0.5555555555555556};
constexpr double kGauss4Nodes[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
constexpr double kGauss4Weights[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
constexpr double kGauss12Nodes[12] = {-0.9815606342467192, -0.9041172563704749, -0.7699026741943047, -0.5873179542866175,
                                      -0.3678314989981802, -0.1252334085114689, 0.1252334085114689,  0.3678314989981802,
                                      0.5873179542866175,  0.7699026741943047,  0.9041172563704749,  0.9815606342467192};
constexpr double kGauss12Weights[12] = {0.0471753363865118, 0.1069393259953184, 0.1600783285433462, 0.2031674267230659,
                                        0.2334925365383548, 0.2491470458134028, 0.2491470458134028, 0.2334925365383548,
                                        0.2031674267230659, 0.1600783285433462, 0.1069393259953184, 0.0471753363865118};
// The 8-point rule as constants, for fixed small integrals in hot paths.
constexpr double kGauss8Nodes[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                                     0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
constexpr double kGauss8Weights[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                                      0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

// n-point Gauss-Legendre rule, nodes by Newton iteration on P_n (exact to
// rounding). Rules of 15 and 20 points are cached; others are computed.
const GaussRule& gauss_legendre_15();
const GaussRule& gauss_legendre_20();
GaussRule make_gauss_legendre(int n);

// Integral of f over [a, b] with a fixed rule.
template <class F>
double integrate_fixed(const F& f, double a, double b, const GaussRule& rule) {
    const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
    double sum = 0.0;
    for (size_t i = 0; i < rule.nodes.size(); ++i) sum += rule.weights[i] * f(mid + half * rule.nodes[i]);
    return sum * half;
}

// Adaptive bisection with a 15-point Gauss-Legendre rule: an interval is
// accepted when the rule on it and on its two halves agree to `tolerance`,
// shared among intervals by width. Deterministic (depth-first, fixed order).
// The integrands here are smooth on each interval but may be sharply
// concentrated; bisection finds the concentration.
template <class F>
double integrate_adaptive(const F& f, double a, double b, double rel_tol = 1e-13, double abs_tol = 0.0) {
    if (!(b > a)) return 0.0;
    const GaussRule& rule = gauss_legendre_15();
    struct Interval { double a, b, estimate; int depth; };
    // The tolerance is relative to the first estimate of the whole; an
    // integrand so concentrated that this estimate misses it only makes the
    // tolerance tighter (more work, not a wrong answer).
    const double whole = integrate_fixed(f, a, b, rule);
    const double magnitude = std::abs(whole);
    const double tol = std::max(abs_tol, rel_tol * magnitude);
    const double width = b - a;
    std::vector<Interval> stack;
    stack.push_back({a, b, whole, 0});
    double total = 0.0;
    int processed = 0;  // a cap keeps a noisy integrand from subdividing without end
    while (!stack.empty()) {
        Interval iv = stack.back();
        stack.pop_back();
        const double m = 0.5 * (iv.a + iv.b);
        const double left = integrate_fixed(f, iv.a, m, rule);
        const double right = integrate_fixed(f, m, iv.b, rule);
        const double refined = left + right;
        const double allowed = tol * (iv.b - iv.a) / width;
        if (std::abs(refined - iv.estimate) <= allowed || iv.depth >= 60 || ++processed > 20000 || !(m > iv.a && m < iv.b)) {
            total += refined;
        } else {
            stack.push_back({m, iv.b, right, iv.depth + 1});
            stack.push_back({iv.a, m, left, iv.depth + 1});
        }
    }
    return total;
}

}  // namespace fogmap
