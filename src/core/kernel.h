// One concept for every filter fogmap applies: a zonal kernel K(gamma), a
// function of the angle to its axis only, with the zonal multipliers that
// apply it to spherical harmonics (Funk-Hecke, docs/design.md section 1):
//     Lambda_l = 2 pi integral_0^pi K(gamma) P_l(cos gamma) sin(gamma) dgamma.
// The CLI, the pipeline, the bench and the tests all build kernels from one
// registry, by a spec string such as "psf:tsv=0.5" or "phong:s=64".
#pragma once
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace fogmap {

struct HigherOrderMultipliers;  // core/multiple_scattering.h

// What the pixel-space integrator must know about a kernel's shape so that
// it resolves it (src/core/latlong.h, cell_integral).
struct KernelFeatures {
    double core = 0.0;       // K ~ core / gamma as gamma -> 0 (0: bounded)
    double kink = -1.0;      // angle of a kink in K (clamped cosine: pi/2), < 0 if none
    double width = 0.0;      // angular scale of the narrowest feature at gamma = 0 (0: none)
    double support = 0.0;    // K(gamma) = 0 (or below 1e-12 of its peak) beyond this angle
    double clamped_cosine = 0.0;  // > 0: K(gamma) is exactly this times max(cos gamma, 0)
    // A narrow peak over a tail that falls as a power of gamma out to the
    // support's end (GGX): a stencil over the support would cover half the
    // sphere, so a lobe too narrow for the SH band is split as the airlight is.
    bool heavy_tail = false;
    // Beyond its width the kernel varies on the scale of gamma itself: a
    // bounded peak (or none) over a tail that falls as a power of gamma, as
    // the PSF's 1/gamma core does (the airlight at a depth, the HG phase).
    // Fixed cell rules that resolve a 1/gamma core at some distance resolve
    // it there too (pixel/direct.cpp, FastStencil).
    bool power_law = false;
};

class ZonalKernel {
public:
    using Value = std::function<double(double gamma)>;
    using Multipliers = std::function<std::vector<double>(int lmax)>;

    ZonalKernel(std::string name, std::vector<std::pair<std::string, double>> params, Value value, Multipliers multipliers,
                KernelFeatures features);

    const std::string& name() const { return name_; }
    const std::vector<std::pair<std::string, double>>& params() const { return params_; }
    // "name:key=value,..." (what parse accepts).
    std::string spec() const;
    // K(gamma) for gamma in [0, pi]; finite for gamma > 0.
    double value(double gamma) const { return value_(gamma); }
    // Lambda_0..lmax.
    std::vector<double> multipliers(int lmax) const { return multipliers_(lmax); }
    const KernelFeatures& features() const { return features_; }

private:
    std::string name_;
    std::vector<std::pair<std::string, double>> params_;
    Value value_;
    Multipliers multipliers_;
    KernelFeatures features_;
};

// `factor` times `kernel`, under a new name and parameters: value,
// multipliers, the 1/gamma core and a clamped cosine's factor scaled, the shape features kept.
ZonalKernel scaled_kernel(const ZonalKernel& kernel, double factor, std::string name, std::vector<std::pair<std::string, double>> params);

// One entry of the registry. A kernel lives in one file of src/core/kernels/
// that defines its KernelInfo, and one line of src/core/kernels/list.h.
struct KernelInfo {
    struct Param {
        std::string name, description;
        std::optional<double> default_value = {};  // none: required
    };
    std::string name;
    std::vector<Param> params;  // in this order
    std::string description;
    // Builds the kernel from values in the order of `params` (already named
    // and counted by make_kernel; make checks their ranges).
    std::function<ZonalKernel(const std::vector<double>& values)> make;
};

// Every kernel: psf (exact airlight PSF, eq. 20; with the HG phase and an albedo), depth (its finite-Dvp
// form, the airlight in front of a surface), psf-factored (eq. 22),
// npsf (eq. 21), cosine (clamped cosine, irradiance), phong (normalised
// lobe), vmf (von Mises-Fisher lobe), ggx (the split-sum GGX lobe), in the
// order of kernels/list.h.
const std::vector<KernelInfo>& kernel_registry();

// Builds a kernel from "name" or "name:key=value,...". Throws Error
// (InvalidArgument) naming the spec for an unknown name or a bad parameter.
ZonalKernel make_kernel(const std::string& spec);

// Direct constructors (what the registry's entries build).
ZonalKernel psf_kernel(double tsv);
// Single scattering with the Henyey-Greenstein phase of asymmetry g and a
// single-scattering albedo (scattering over extinction): psf_kernel(tsv)
// itself at g = 0, albedo = 1 (docs/design.md section 19).
ZonalKernel psf_hg_kernel(double tsv, double g, double albedo = 1.0);
// The light scattered twice or more in a ball of fog out to the environment
// (core/multiple_scattering.h): from a walk run here, or from one already run.
ZonalKernel higher_orders_kernel(double tsv, double g = 0.0, double albedo = 1.0);
ZonalKernel higher_orders_kernel(const HigherOrderMultipliers& orders, double tsv, double g, double albedo);
// The airlight in front of a surface at optical depth tvp (with the HG phase of asymmetry hg_g).
ZonalKernel depth_kernel(double tsv, double tvp, double hg_g = 0.0);
ZonalKernel psf_factored_kernel(double tsv);
ZonalKernel npsf_kernel();
ZonalKernel cosine_kernel();
ZonalKernel phong_kernel(double exponent);
ZonalKernel vmf_kernel(double kappa);
// The GGX split-sum lobe of perceptual roughness r (alpha = r^2), n = v = r.
ZonalKernel ggx_kernel(double roughness);
// Its N: 1 / integral D_ggx(gamma/2) max(cos gamma, 0) d omega.
double ggx_lobe_normalisation(double alpha);

// A fast, accurate K(gamma) for the airlight kernels: gamma K(gamma), which is
// bounded and smooth in log gamma, tabulated on 2048 nodes of log gamma in
// [1e-9, pi] (and 512 uniform nodes of gamma in [1, pi], where log gamma's
// are sparse) and interpolated by cubic Lagrange (relative error < 1e-9).
// `density` multiplies both node counts, for a kernel with a narrower
// feature (the HG phase's forward lobe: 2 keeps it below 1e-9).
class LogGammaTable {
public:
    explicit LogGammaTable(const std::function<double(double)>& kernel, int density = 1);
    double operator()(double gamma) const;

private:
    double t0_, dt_, far_step_;
    std::vector<double> g_times_k_, far_;
};

}  // namespace fogmap
