// Prints the first zonal multipliers of the exact airlight PSF at Tsv 1, and
// checks Lambda_0 against the kernel's own integral (no airlight is lost or
// made by the zonal form: Lambda_0 = 2 pi int K sin).
#include <fogmap/fogmap.h>

#include <cmath>
#include <cstdio>

int main() {
    const fogmap::ZonalKernel psf = fogmap::make_kernel("psf:tsv=1");
    const std::vector<double> lambda = psf.multipliers(4);
    for (size_t l = 0; l < lambda.size(); ++l) std::printf("Lambda_%zu = %.9g\n", l, lambda[l]);
    // Midpoint rule in gamma; K sin(gamma) is bounded (K ~ core / gamma), so
    // 10^6 nodes give ~1e-6.
    const int n = 1000000;
    double integral = 0.0;
    for (int i = 0; i < n; ++i) {
        const double g = (i + 0.5) * M_PI / n;
        integral += psf.value(g) * std::sin(g);
    }
    integral *= 2.0 * M_PI * M_PI / n;
    std::printf("fogmap %s: Lambda_0 %.9g, 2 pi int K sin %.9g\n", FOGMAP_VERSION, lambda[0], integral);
    return lambda.size() == 5 && std::abs(lambda[0] - integral) < 1e-5 * integral ? 0 : 1;
}
