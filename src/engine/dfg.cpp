#include "engine/dfg.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/parallel.h"
#include "core/quadrature.h"

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

DfgValue dfg_integral(double nv, double roughness) {
    const double a = std::max(roughness * roughness, 1e-4), a2 = a * a;
    nv = std::clamp(nv, 1e-4, 1.0);
    const double sv = std::sqrt(std::max(0.0, 1.0 - nv * nv));  // v = (sv, 0, nv)
    const GaussRule& rule = gauss_legendre_20();
    double scale = 0.0, bias = 0.0;
    // xi in 8 panels (finer towards xi = 1, where theta_h grows fastest),
    // phi in one panel of its arc, 20 points each: within 1e-7 of 4 times
    // as many panels (tests/test_engine.cpp).
    constexpr int kXiPanels = 8, kPhiPanels = 1;
    for (int p = 0; p < kXiPanels; ++p) {
        const double x0 = 1.0 - std::pow(1.0 - static_cast<double>(p) / kXiPanels, 2.0);
        const double x1 = 1.0 - std::pow(1.0 - static_cast<double>(p + 1) / kXiPanels, 2.0);
        for (size_t i = 0; i < rule.nodes.size(); ++i) {
            const double xi = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * rule.nodes[i], wxi = 0.5 * (x1 - x0) * rule.weights[i];
            const double c2 = (1.0 - xi) / (1.0 + (a2 - 1.0) * xi);
            const double ch = std::sqrt(std::clamp(c2, 0.0, 1.0)), sh = std::sqrt(std::max(0.0, 1.0 - c2));
            // n.l = 2 (v.h)(n.h) - n.v > 0, v.h = sv sh cos phi + nv ch: cos phi > c*.
            const double cstar = sv * sh > 0.0 ? (nv / (2.0 * ch) - nv * ch) / (sv * sh) : (2.0 * nv * ch * ch > nv ? -2.0 : 2.0);
            if (cstar >= 1.0) continue;
            const double arc = cstar <= -1.0 ? kPi : std::acos(cstar);
            double s = 0.0, b = 0.0;
            for (int q = 0; q < kPhiPanels; ++q) {
                const double p0 = arc * q / kPhiPanels, p1 = arc * (q + 1) / kPhiPanels;
                for (size_t j = 0; j < rule.nodes.size(); ++j) {
                    const double phi = 0.5 * (p0 + p1) + 0.5 * (p1 - p0) * rule.nodes[j], wphi = 0.5 * (p1 - p0) * rule.weights[j];
                    const double vh = sv * sh * std::cos(phi) + nv * ch;
                    const double nl = 2.0 * vh * ch - nv;
                    if (!(nl > 0.0) || !(vh > 0.0)) continue;
                    const double v = 0.5 / (nl * std::sqrt(nv * nv * (1.0 - a2) + a2) + nv * std::sqrt(nl * nl * (1.0 - a2) + a2));
                    const double gvis = 4.0 * v * nl * vh / ch;
                    const double fc = std::pow(1.0 - vh, 5.0);
                    s += wphi * (1.0 - fc) * gvis;
                    b += wphi * fc * gvis;
                }
            }
            // phi over [-arc, arc] of 2 pi: twice the half-arc, over 2 pi.
            scale += wxi * s / kPi;
            bias += wxi * b / kPi;
        }
    }
    return {scale, bias};
}

std::vector<DfgValue> dfg_values(int size) {
    std::vector<DfgValue> values(static_cast<size_t>(size) * size);
    parallel_for(size, [&](int y) {
        for (int x = 0; x < size; ++x) values[static_cast<size_t>(y) * size + x] = dfg_integral((x + 0.5) / size, (y + 0.5) / size);
    });
    return values;
}

std::vector<float> dfg_table(const std::vector<DfgValue>& values, DfgLayout layout) {
    std::vector<float> rg(2 * values.size());
    for (size_t i = 0; i < values.size(); ++i) {
        const DfgValue& d = values[i];
        if (layout == DfgLayout::Split) rg[2 * i] = static_cast<float>(d.scale), rg[2 * i + 1] = static_cast<float>(d.bias);
        else rg[2 * i] = static_cast<float>(d.bias), rg[2 * i + 1] = static_cast<float>(d.scale + d.bias);
    }
    return rg;
}

}  // namespace fogmap
