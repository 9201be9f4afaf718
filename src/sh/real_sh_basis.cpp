#include "sh/real_sh_basis.h"

#include <cmath>
#include <numbers>

namespace fogmap {

void real_sh_basis(const Vec3& d, int bands, double* out) {
    // The SH frame: x = +Z, y = +X, z = +Y.
    const double x = d.z, y = d.x, z = d.y;
    const double r_xy = std::sqrt(x * x + y * y);
    const double c = r_xy > 0 ? x / r_xy : 1.0, s = r_xy > 0 ? y / r_xy : 0.0;  // cos, sin of phi
    // Associated Legendre P_l^m(z) without the Condon-Shortley phase, by the
    // stable recurrences in l at fixed m; sin(theta)^m = r_xy^m.
    std::vector<double> p(static_cast<size_t>(bands) * bands, 0.0);  // p[l * bands + m]
    double pmm = 1.0;
    for (int m = 0; m < bands; ++m) {
        if (m > 0) pmm *= (2 * m - 1) * r_xy;
        p[m * bands + m] = pmm;
        if (m + 1 < bands) p[(m + 1) * bands + m] = z * (2 * m + 1) * pmm;
        for (int l = m + 2; l < bands; ++l) p[l * bands + m] = ((2 * l - 1) * z * p[(l - 1) * bands + m] - (l + m - 1) * p[(l - 2) * bands + m]) / (l - m);
    }
    // cos(m phi), sin(m phi) by the angle-sum recurrence.
    std::vector<double> cm(bands), sm(bands);
    cm[0] = 1, sm[0] = 0;
    for (int m = 1; m < bands; ++m) cm[m] = cm[m - 1] * c - sm[m - 1] * s, sm[m] = sm[m - 1] * c + cm[m - 1] * s;
    for (int l = 0; l < bands; ++l) {
        double ratio = 1.0;  // (l - m)! / (l + m)!
        for (int m = 0; m <= l; ++m) {
            if (m > 0) ratio /= static_cast<double>(l + m) * (l - m + 1);
            const double k = std::sqrt((2 * l + 1) / (4 * std::numbers::pi) * ratio);
            const double v = k * p[l * bands + m];
            if (m == 0) out[l * l + l] = v;
            else {
                out[l * l + l + m] = std::numbers::sqrt2 * v * cm[m];
                out[l * l + l - m] = std::numbers::sqrt2 * v * sm[m];
            }
        }
    }
}

}  // namespace fogmap
