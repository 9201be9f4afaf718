// IEEE 754 binary16 from float, for the KTX2 writer (which does no I/O
// through OpenEXR): round to nearest even, finite values beyond the
// largest half (65504) clamped to it, as the EXR writer does.
#pragma once
#include <cstdint>

namespace fogmap {

// `clamped`, if given, is set when a finite value was clamped to +-65504.
uint16_t float_to_half(float value, bool* clamped = nullptr);

}  // namespace fogmap
