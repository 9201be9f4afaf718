// IEEE 754 binary16 from float and back, for the KTX2 writer and reader (which does no I/O
// through OpenEXR): round to nearest even, finite values beyond the
// largest half (65504) clamped to it, as the EXR writer does.
#pragma once
#include <cstdint>

namespace fogmap {

// `clamped`, if given, is set when a finite value was clamped to +-65504.
uint16_t float_to_half(float value, bool* clamped = nullptr);
// binary16 to float (exact: every half is a float).
float half_to_float(uint16_t bits);

}  // namespace fogmap
