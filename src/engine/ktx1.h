// KTX 1.1 cube maps in the layout Filament's cmgen writes (its --format=ktx
// --deploy output), through Filament's own image::KtxBundle: an _ibl.ktx of
// every mip level with the "sh" key, and a _skybox.ktx of level 0, texels
// GL_R11F_G11F_B10F (three unsigned floats of 6, 6 and 5 mantissa bits:
// negative values become 0, values beyond 65024 clamp to it). A Filament app
// loads them as it loads cmgen's (KtxUtility::createTexture, and the SH
// into IndirectLight::Builder::irradiance(3, sh)).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "engine/cube.h"

namespace fogmap {

// Filament's "pre-scaled" irradiance SH (cmgen --sh-shader): nine RGB
// triples f_i with E(n) / pi = max(0, f0 + f1 n.y + f2 n.z + f3 n.x
// + f4 n.y n.x + f5 n.y n.z + f6 (3 n.z^2 - 1) + f7 n.z n.x + f8 (n.x^2 - n.y^2)),
// n in fogmap's world axes (+y up, longitude 0 = +z), which are those of
// cmgen's default (mirrored) output. From the irradiance E's real SH
// (sh.json's convention, l <= 2: nine triples).
std::vector<std::array<double, 3>> filament_prescaled_sh(const std::vector<std::array<double, 3>>& irradiance_sh);

struct Ktx1Bytes {
    std::vector<uint8_t> bytes;
    size_t clamped = 0;  // values beyond 65024 (or negative) written as the nearest R11G11B10F
};

// `sh`: the nine pre-scaled triples for the "sh" key (empty: no key).
Ktx1Bytes ktx1_cube(const std::vector<CubeLevel>& levels, const std::vector<std::array<double, 3>>& sh);

// IEEE-style unsigned floats of 5 exponent bits and `mantissa` bits (6 or
// 5), round to nearest even: the channels of GL_R11F_G11F_B10F.
uint32_t float_to_unsigned_small_float(float value, int mantissa, bool* clamped = nullptr);

}  // namespace fogmap
