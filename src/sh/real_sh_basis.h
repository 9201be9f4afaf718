// The real SH basis of sh.json, evaluated at a direction: orthonormal, no
// Condon-Shortley phase, ordered l = 0.., m = -l..l, in the SH frame
// (x = +Z, y = +X, z = +Y (up) of the lat-long convention):
//   Y_l0 = K_l0 P_l(z),  Y_lm = sqrt2 K_lm P_l^m(z) cos(m phi),
//   Y_l,-m = sqrt2 K_lm P_l^m(z) sin(m phi),  K_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!),
// so that sum_lm c_lm Y_lm(d) is the function whose coefficients
// real_sh() (sh_transform.h) gives.
#pragma once
#include <vector>

#include "core/latlong.h"

namespace fogmap {

// Y_lm(d) for l < bands into out[l * l + l + m] (bands^2 values); d in the
// lat-long convention (+Y up), unit length.
void real_sh_basis(const Vec3& d, int bands, double* out);

}  // namespace fogmap
