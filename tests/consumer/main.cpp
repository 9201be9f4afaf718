// A program outside fogmap, built against an installed (and then moved)
// prefix. It checks:
//  - Lambda_0 of the exact airlight PSF at Tsv 1 against the kernel's own
//    integral (no airlight is lost or made by the zonal form:
//    Lambda_0 = 2 pi int K sin, midpoint rule, ~1e-6);
//  - the whole job on a map in memory: a uniform sky of 1 through fog of
//    Tsv 0.5 is uniform, e^-T + Lambda_0(T) (a white furnace), and its
//    irradiance is pi times that;
//  - the job on the installed sample map, which needs the data folder (the
//    OCIO config) found beside the installed library.
// Usage: consumer OUTPUT_FOLDER
#include <fogmap/fogmap.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

int main(int argc, char** argv) {
    if (argc != 2) return 2;
    const std::filesystem::path out = argv[1];
    const fogmap::ZonalKernel psf = fogmap::make_kernel("psf:tsv=1");
    const std::vector<double> lambda = psf.multipliers(4);
    const int n = 1000000;
    double integral = 0.0;
    for (int i = 0; i < n; ++i) {
        const double g = (i + 0.5) * M_PI / n;
        integral += psf.value(g) * std::sin(g);
    }
    integral *= 2.0 * M_PI * M_PI / n;
    std::printf("fogmap %s: Lambda_0 %.9g, 2 pi int K sin %.9g\n", FOGMAP_VERSION, lambda[0], integral);
    if (!(lambda.size() == 5 && std::abs(lambda[0] - integral) < 1e-5 * integral)) return 1;

    const double tsv = 0.5;
    fogmap::Image sky{128, 64, {}};
    sky.rgb.assign(sky.pixels() * 3, 1.0f);
    fogmap::ConvolveOptions o;
    o.output_dir = (out / "memory").string();
    o.tsv = tsv;
    o.lobes = {"cosine", "vmf:kappa=200"};
    const fogmap::ConvolveResult memory = fogmap::run_convolve(sky, o);
    const double expected = std::exp(-tsv) + fogmap::make_kernel("psf:tsv=0.5").multipliers(0)[0];
    double fogged_min = 1e30, fogged_max = 0, irradiance = 0;
    for (const fogmap::OutputRecord& r : memory.outputs) {
        if (r.file == "fogged.exr") fogged_min = r.min_value, fogged_max = r.max_value;
        if (r.file == "irradiance.exr") irradiance = r.max_value;
    }
    std::printf("in memory: %zu outputs, fogged %.7g..%.7g (expected %.7g), irradiance %.7g (expected %.7g)\n", memory.outputs.size(), fogged_min,
                fogged_max, expected, irradiance, M_PI * expected);
    // 1e-3: the per-pixel bound of the split method; float storage adds 1e-7.
    if (!(std::abs(fogged_min - expected) < 1e-3 * expected && std::abs(fogged_max - expected) < 1e-3 * expected)) return 1;
    if (!(std::abs(irradiance - M_PI * expected) < 1e-3 * M_PI * expected)) return 1;
    if (!std::filesystem::exists(out / "memory" / "vmf_kappa200.exr")) return 1;

    const std::string sample = fogmap::data_dir() + "/city.exr";
    o.input = sample;
    o.output_dir = (out / "file").string();
    const fogmap::ConvolveResult file = fogmap::run_convolve(o);
    std::printf("data folder %s: %s made %zu outputs\n", fogmap::data_dir().c_str(), sample.c_str(), file.outputs.size());
    return file.outputs.empty() ? 1 : 0;
}
