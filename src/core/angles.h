// Angles near pi without losing digits.
#pragma once
#include <cmath>
#include <numbers>

namespace fogmap {

// pi - double(pi): restores the digits of pi - gamma lost when gamma ~ pi.
constexpr double kPiLow = 1.2246467991473532e-16;

// pi - gamma, to full precision even as gamma -> pi.
inline double supplement(double gamma) { return (std::numbers::pi - gamma) + kPiLow; }

// sin(gamma) from whichever of gamma and pi - gamma is smaller.
inline double stable_sin(double gamma) { return gamma <= std::numbers::pi / 2 ? std::sin(gamma) : std::sin(supplement(gamma)); }

}  // namespace fogmap
