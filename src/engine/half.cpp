#include "engine/half.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace fogmap {

uint16_t float_to_half(float value, bool* clamped) {
    if (clamped) *clamped = false;
    uint32_t bits;
    std::memcpy(&bits, &value, 4);
    const uint16_t sign = static_cast<uint16_t>((bits >> 16) & 0x8000u);
    if (std::isnan(value)) return sign | 0x7e00u;
    if (std::isinf(value)) return sign | 0x7c00u;
    const uint32_t magnitude = bits & 0x7fffffffu;
    if (magnitude >= 0x477ff000u) {  // rounds to 65520 or more: beyond the largest half
        if (clamped) *clamped = true;
        return sign | 0x7bffu;
    }
    if (magnitude < 0x38800000u) {  // below 2^-14: a subnormal half (or 0)
        if (magnitude < 0x33000000u) return sign;  // below half the smallest subnormal: 0
        // value = m * 2^(e-150); the half subnormal step is 2^-24.
        const uint32_t e = magnitude >> 23, m = (magnitude & 0x7fffffu) | 0x800000u;
        const int shift = static_cast<int>(126 - e);  // 2^-24 / 2^(e-150) = 2^(126-e)
        uint32_t h = m >> shift;
        const uint32_t rest = m & ((1u << shift) - 1u), half_way = 1u << (shift - 1);
        if (rest > half_way || (rest == half_way && (h & 1u))) ++h;
        return sign | static_cast<uint16_t>(h);
    }
    // Normal: rebias the exponent (127 -> 15) and round the mantissa's low 13 bits.
    uint32_t h = ((magnitude >> 13) - (112u << 10));
    const uint32_t rest = magnitude & 0x1fffu;
    if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;
    return sign | static_cast<uint16_t>(h);
}

float half_to_float(uint16_t h) {
    const float sign = h & 0x8000u ? -1.0f : 1.0f;
    const int e = (h >> 10) & 0x1f, m = h & 0x3ff;
    if (e == 0) return sign * std::ldexp(static_cast<float>(m), -24);
    if (e == 31) return m ? std::numeric_limits<float>::quiet_NaN() : sign * std::numeric_limits<float>::infinity();
    return sign * std::ldexp(1.0f + static_cast<float>(m) / 1024.0f, e - 15);
}

}  // namespace fogmap
