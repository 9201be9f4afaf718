#include "engine/ktx1.h"

#include <image/KtxBundle.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
// The values cmgen writes into its KTX header for R11F_G11F_B10F texels.
constexpr uint32_t kGlR11fG11fB10f = 0x8C3A, kGlRgb = 0x1907;
}  // namespace

std::vector<std::array<double, 3>> filament_prescaled_sh(const std::vector<std::array<double, 3>>& e) {
    if (e.size() < 9) throw std::invalid_argument("filament_prescaled_sh: needs the 9 coefficients of l <= 2");
    // sh.json's basis in world axes (X, Y, Z): Y00 = 0.282095, Y1-1 = 0.488603 X,
    // Y10 = 0.488603 Y, Y11 = 0.488603 Z, Y2-2 = 1.092548 Z X, Y2-1 = 1.092548 X Y,
    // Y20 = 0.315392 (3 Y^2 - 1), Y21 = 1.092548 Z Y, Y22 = 0.546274 (Z^2 - X^2).
    // Filament's polynomials in the same axes; the two quadratic diagonals
    // c (3Y^2 - 1) + d (Z^2 - X^2) = f6 (3Z^2 - 1) + f8 (X^2 - Y^2) on the
    // sphere give f6 = (d - c) / 2, f8 = -(3c + d) / 2.
    std::vector<std::array<double, 3>> f(9);
    for (int k = 0; k < 3; ++k) {
        const double c = 0.315392 * e[6][k] / kPi, d = 0.546274 * e[8][k] / kPi;
        f[0][k] = 0.282095 * e[0][k] / kPi;
        f[1][k] = 0.488603 * e[2][k] / kPi;  // n.y
        f[2][k] = 0.488603 * e[3][k] / kPi;  // n.z
        f[3][k] = 0.488603 * e[1][k] / kPi;  // n.x
        f[4][k] = 1.092548 * e[5][k] / kPi;  // n.y n.x
        f[5][k] = 1.092548 * e[7][k] / kPi;  // n.y n.z
        f[6][k] = 0.5 * (d - c);             // 3 n.z^2 - 1
        f[7][k] = 1.092548 * e[4][k] / kPi;  // n.z n.x
        f[8][k] = -0.5 * (3.0 * c + d);      // n.x^2 - n.y^2
    }
    return f;
}

uint32_t float_to_unsigned_small_float(float value, int mantissa, bool* clamped) {
    if (clamped) *clamped = false;
    const uint32_t largest = (30u << mantissa) | ((1u << mantissa) - 1u);  // 65024 for 6 bits, 64512 for 5
    if (std::isnan(value)) return (31u << mantissa) | 1u;
    if (!(value > 0.0f)) {  // 0, negative, -inf: no sign bit
        if (clamped && value < 0.0f) *clamped = true;
        return 0;
    }
    uint32_t bits;
    std::memcpy(&bits, &value, 4);
    const int exponent = static_cast<int>((bits >> 23) & 0xffu) - 127;
    const int drop = 23 - mantissa;
    uint32_t out;
    if (exponent < -14) {  // subnormal: value = m 2^(-14 - mantissa)
        const double scaled = std::ldexp(static_cast<double>(value), 14 + mantissa);
        out = static_cast<uint32_t>(std::nearbyint(scaled));  // ties to even
    } else {
        const uint32_t m = bits & 0x7fffffu, rest = m & ((1u << drop) - 1u), half_way = 1u << (drop - 1);
        out = (static_cast<uint32_t>(exponent + 15) << mantissa) | (m >> drop);
        if (rest > half_way || (rest == half_way && (out & 1u))) ++out;
    }
    if (out > largest) {
        if (clamped) *clamped = true;
        return largest;
    }
    return out;
}

Ktx1Bytes ktx1_cube(const std::vector<CubeLevel>& levels, const std::vector<std::array<double, 3>>& sh) {
    if (levels.empty()) throw std::invalid_argument("ktx1_cube: no levels");
    image::KtxBundle bundle(static_cast<uint32_t>(levels.size()), 1, true);
    image::KtxInfo& info = bundle.info();
    info.endianness = 0x04030201;
    info.glType = kGlR11fG11fB10f;
    info.glTypeSize = 1;
    info.glFormat = kGlRgb;
    info.glInternalFormat = kGlR11fG11fB10f;
    info.glBaseInternalFormat = kGlR11fG11fB10f;
    info.pixelWidth = static_cast<uint32_t>(levels[0].size);
    info.pixelHeight = static_cast<uint32_t>(levels[0].size);
    info.pixelDepth = 0;
    Ktx1Bytes result;
    for (size_t level = 0; level < levels.size(); ++level) {
        const CubeLevel& l = levels[level];
        const size_t face_texels = static_cast<size_t>(l.size) * l.size;
        std::vector<uint32_t> packed(face_texels);
        for (int face = 0; face < kCubeFaces; ++face) {
            for (size_t t = 0; t < face_texels; ++t) {
                const float* rgb = l.rgb.data() + 3 * (face * face_texels + t);
                bool c0 = false, c1 = false, c2 = false;
                packed[t] = float_to_unsigned_small_float(rgb[0], 6, &c0) | float_to_unsigned_small_float(rgb[1], 6, &c1) << 11 |
                            float_to_unsigned_small_float(rgb[2], 5, &c2) << 22;
                result.clamped += c0 + c1 + c2;
            }
            bundle.setBlob({static_cast<uint32_t>(level), 0, static_cast<uint32_t>(face)}, reinterpret_cast<const uint8_t*>(packed.data()),
                           static_cast<uint32_t>(4 * face_texels));
        }
    }
    if (!sh.empty()) {
        // As cmgen writes it: one "r g b" line per coefficient.
        std::string text;
        for (const auto& c : sh) {
            char line[160];
            std::snprintf(line, sizeof line, "%.9g %.9g %.9g\n", c[0], c[1], c[2]);
            text += line;
        }
        bundle.setMetadata("sh", text.c_str());
    }
    result.bytes.resize(bundle.getSerializedLength());
    if (!bundle.serialize(result.bytes.data(), static_cast<uint32_t>(result.bytes.size()))) throw std::runtime_error("ktx1_cube: KtxBundle did not serialize");
    return result;
}

}  // namespace fogmap
