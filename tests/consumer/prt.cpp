// fogmap::prt from an installed prefix: the transfer of a convex sphere
// (nothing shadows it) against the exact unshadowed transfer of each vertex,
// (albedo / pi) A_l Y_lm(n). Band 0 at 1024 rays per vertex: within 1e-5
// (measured 5.2e-8)
// (tests/test_prt.cpp holds the estimator's accuracy; this checks that the
// installed library links, runs Embree and agrees with its closed form).
#include <fogmap/prt/transfer.h>

#include <cmath>
#include <cstdio>

int main() {
    const fogmap::TriangleMesh sphere = fogmap::uv_sphere({0, 0, 0}, 1.0, 8);
    fogmap::TransferOptions o;
    o.bands = 2;
    o.rays = 1024;
    const fogmap::Transfer t = fogmap::compute_transfer(sphere, o);
    double worst = 0.0;
    for (size_t v = 0; v < sphere.positions.size(); ++v) {
        const double exact = fogmap::unshadowed_transfer(sphere.normals[v], o.bands, o.albedo)[0];
        worst = std::max(worst, std::abs(t.coefficients[v * 4] - exact) / exact);
    }
    std::printf("prt: %zu vertices, band 0 within %.2e of the unshadowed transfer\n", sphere.positions.size(), worst);
    return worst < 1e-5 ? 0 : 1;
}
