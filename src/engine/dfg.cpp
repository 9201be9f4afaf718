#include "engine/dfg.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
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
    auto half_angle = [&](double xi, double& ch, double& sh) {
        const double c2 = std::clamp((1.0 - xi) / (1.0 + (a2 - 1.0) * xi), 0.0, 1.0);
        ch = std::sqrt(c2), sh = std::sqrt(1.0 - c2);
    };
    // n.l = 2 (v.h)(n.h) - n.v > 0 with v.h = sv sh cos phi + nv ch: cos phi > c*(xi).
    auto cstar = [&](double xi) {
        double ch, sh;
        half_angle(xi, ch, sh);
        if (!(ch > 0.0)) return 2.0;
        const double num = nv / (2.0 * ch) - nv * ch, den = sv * sh;
        return den > 0.0 ? num / den : (num < 0.0 ? -2.0 : 2.0);
    };
    // c* rises with xi: below xi_a every phi is lit, above xi_b none. The
    // integrand in xi has kinks there, so they are panel edges (found by bisection).
    auto crossing = [&](double level) {
        double lo = 0.0, hi = 1.0;
        if (cstar(lo) >= level) return 0.0;
        if (cstar(hi) < level) return 1.0;
        for (int k = 0; k < 60; ++k) {
            const double mid = 0.5 * (lo + hi);
            (cstar(mid) < level ? lo : hi) = mid;
        }
        return 0.5 * (lo + hi);
    };
    // In w with xi = sin^2 w (tan w = tan theta_h / alpha), which undoes
    // xi's square-root crowding of theta_h towards xi = 1: 2 panels over
    // [0, w_a], 6 over [w_a, w_b] graded towards both ends (edges at
    // (1 - cos)/2), where the lit arc opens from pi and closes to 0 as
    // square roots; 16 points each, and 16 in phi: within 2e-6 of 64 x 8
    // panels of 20 points and of a quadrature over l (tests/test_engine.cpp, Dfg).
    const double w_a = std::asin(std::sqrt(crossing(-1.0))), w_b = std::asin(std::sqrt(crossing(1.0)));
    std::vector<double> edges;
    for (int p = 0; p <= 2; ++p) edges.push_back(w_a * p / 2.0);
    for (int p = 1; p <= 6; ++p) edges.push_back(w_a + (w_b - w_a) * 0.5 * (1.0 - std::cos(kPi * p / 6.0)));
    static const GaussRule rule = make_gauss_legendre(16);
    double scale = 0.0, bias = 0.0;
    for (size_t e = 0; e + 1 < edges.size(); ++e) {
        const double x0 = edges[e], x1 = edges[e + 1];
        if (!(x1 > x0)) continue;
        for (size_t i = 0; i < rule.nodes.size(); ++i) {
            const double w = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * rule.nodes[i];
            const double xi = std::pow(std::sin(w), 2), wxi = 0.5 * (x1 - x0) * rule.weights[i] * std::sin(2.0 * w);
            double ch, sh;
            half_angle(xi, ch, sh);
            const double c = cstar(xi);
            if (c >= 1.0) continue;
            const double arc = c <= -1.0 ? kPi : std::acos(c);
            double s = 0.0, b = 0.0;
            for (size_t j = 0; j < rule.nodes.size(); ++j) {
                const double phi = 0.5 * arc * (1.0 + rule.nodes[j]), wphi = 0.5 * arc * rule.weights[j];
                const double vh = sv * sh * std::cos(phi) + nv * ch;
                const double nl = 2.0 * vh * ch - nv;
                if (!(nl > 0.0) || !(vh > 0.0)) continue;
                const double v = 0.5 / (nl * std::sqrt(nv * nv * (1.0 - a2) + a2) + nv * std::sqrt(nl * nl * (1.0 - a2) + a2));
                const double gvis = 4.0 * v * nl * vh / ch;
                const double m = 1.0 - vh, fc = m * m * m * m * m;
                s += wphi * (1.0 - fc) * gvis;
                b += wphi * fc * gvis;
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

namespace {
constexpr char kDfgTag[16] = "fogmap dfg v1";
}  // namespace

std::vector<unsigned char> dfg_values_bytes(const std::vector<DfgValue>& values, int size) {
    std::vector<unsigned char> bytes(kDfgTag, kDfgTag + 16);
    const uint32_t n = static_cast<uint32_t>(size);
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<unsigned char>(n >> (8 * i)));
    bytes.insert(bytes.end(), 4, 0);
    for (const DfgValue& v : values)
        for (double d : {v.scale, v.bias}) {
            uint64_t bits;
            std::memcpy(&bits, &d, 8);
            for (int i = 0; i < 8; ++i) bytes.push_back(static_cast<unsigned char>(bits >> (8 * i)));
        }
    return bytes;
}

bool read_dfg_values(const std::string& path, int size, std::vector<DfgValue>& values) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    const std::vector<unsigned char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const size_t texels = static_cast<size_t>(size) * size;
    if (bytes.size() != 24 + 16 * texels || std::memcmp(bytes.data(), kDfgTag, 16) != 0) return false;
    uint32_t n = 0;
    for (int i = 0; i < 4; ++i) n |= static_cast<uint32_t>(bytes[16 + i]) << (8 * i);
    if (n != static_cast<uint32_t>(size)) return false;
    std::vector<DfgValue> out(texels);
    for (size_t t = 0; t < texels; ++t)
        for (int k = 0; k < 2; ++k) {
            uint64_t bits = 0;
            for (int i = 0; i < 8; ++i) bits |= static_cast<uint64_t>(bytes[24 + 16 * t + 8 * k + i]) << (8 * i);
            double d;
            std::memcpy(&d, &bits, 8);
            if (!std::isfinite(d) || d < 0.0 || d > 1.0) return false;
            (k == 0 ? out[t].scale : out[t].bias) = d;
        }
    values = std::move(out);
    return true;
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
