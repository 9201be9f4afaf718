// The main job: a lat-long map in, fog-convolved and prefiltered maps out
// (paper section 6.4, eq. 25-27), as a plan of typed producers.
//
// A run is a list of producers (plan_job). Each makes its outputs, writes
// them into the run's staging folder and releases them; when every producer
// has succeeded the set is moved into place at once (pipeline/staging.h).
//
//   attenuated  attenuated.exr            e^-Tsv L (eq. 27)
//   airlight    airlight.exr, fogged.exr  L conv PSF, and e^-Tsv L + that (eq. 26)
//   lobe        one prefiltered map       fogged conv K for a registry kernel K
//   basis       basis/                    X[L], X[L conv NPSF] per filter (eq. 22)
//   runtime     runtime/, runtime.json    the run-time basis (docs/design.md section 11)
//   sh          sh.json                   low-order SH of fogged and irradiance
//   ibl         ibl.ktx2, ibl_irradiance.ktx2   engine cube maps: the GGX mip chain and E/pi of fogged (KTX2),
//               ibl.ktx, ibl_skybox.ktx         and the chain as cmgen's KTX1 (Filament)
//   dfg         dfg.exr, dfg_multiscatter.exr   the split sum's environment-BRDF table
//   report      report.json               what was made, its error and its cost
#pragma once
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/kernel.h"
#include "core/progress.h"
#include "core/psf.h"
#include "core/zonal.h"
#include "engine/ibl_chain.h"
#include "engine/ktx2.h"
#include "io/image_io.h"

namespace fogmap {

enum class NonFinitePolicy { Error, Black, Neighbors };

// Which scattering orders the airlight holds (docs/design.md section 20):
// single (the paper's), all (single + the higher orders of a ball of fog out
// to the environment), or auto: all where the higher orders change some
// pixel of fogged.exr by more than the tolerance, single otherwise.
enum class Scattering { Single, All, Auto };
Scattering parse_scattering(const std::string& name);  // "single" | "all" | "auto"; throws InvalidArgument
const char* to_string(Scattering scattering);

// split: exact pixel-space treatment of the near field and of bright sources,
// SH for the rest (docs/design.md section 8), right at every pixel.
// sh: every output through SH alone at a band from the energy tolerance
// (the earlier method, kept for comparison).
enum class Method { Split, Sh };
Method parse_method(const std::string& name);  // "split" | "sh"; throws InvalidArgument
const char* to_string(Method method);

// What a run can be asked for. Irradiance is the prefiltered map of the
// clamped-cosine lobe, Specular that of every other lobe of `lobes`.
// Ibl is the GGX mip chain cube (KTX2), IblKtx1 the same chain and a
// skybox as Filament's cmgen writes them (KTX1), IblIrradiance the E/pi
// cube, IblExr the chain and the E/pi cube as OpenEXR cube maps, Dfg the
// environment-BRDF tables (engine/ibl_chain.h, engine/cube_exr.h,
// engine/dfg.h).
// IblRuntime the chain at any Tsv: the chains of L and of the run-time
// basis maps of the background (docs/design.md section 17).
enum class OutputKind { Attenuated, Airlight, Fogged, Irradiance, Specular, Basis, Runtime, Sh, Ibl, IblKtx1, IblIrradiance, IblExr, IblRuntime, Dfg, Report };
using OutputSet = std::set<OutputKind>;
const char* to_string(OutputKind kind);
// "attenuated" ... "report"; throws InvalidArgument naming the unknown name.
OutputKind parse_output_kind(const std::string& name);
const std::vector<OutputKind>& all_output_kinds();

// The lobes of the default run: the clamped cosine and Phong 1..1024.
std::vector<std::string> default_lobes();
// The cosine and a normalised Phong lobe per exponent (the --phong shorthand).
std::vector<std::string> phong_lobes(const std::vector<double>& exponents);

// The file stem of a lobe's prefiltered map, stable for a spec: cosine ->
// irradiance, phong:s=16 -> specular_s0016, vmf:kappa=200 -> vmf_kappa200,
// psf:tsv=0.5 -> psf_tsv0.5.
std::string lobe_stem(const ZonalKernel& lobe);
// Name of a specular output for exponent s: specular_s0016.
std::string specular_name(double exponent);

struct ConvolveOptions {
    std::string input;          // the map's file; with run_convolve(image, ...) only its name in the metadata
    std::string output_dir;
    double tsv = 0.0;           // optical thickness of the medium to the environment, Tsv = beta D
    double beta = -1.0;         // recorded in metadata when given (with distance)
    double distance = -1.0;
    PsfModel psf = PsfModel::Exact;  // Exact, or Factored: the paper's Tsv e^-Tsv NPSF (eq. 22)
    // The medium's phase function: Henyey-Greenstein of asymmetry hg_g (0:
    // isotropic, the paper's), and its single-scattering albedo
    // (docs/design.md section 19). Exact PSF, single scattering.
    double hg_g = 0.0;
    double albedo = 1.0;
    Scattering scattering = Scattering::Single;
    OutputSet outputs = {OutputKind::Airlight, OutputKind::Fogged, OutputKind::Irradiance, OutputKind::Specular, OutputKind::Sh, OutputKind::Report};
    // Registry kernel specs (core/kernel.h) of the prefiltered maps, in the
    // order they are made; the basis and the run-time basis filter with all of them.
    std::vector<std::string> lobes = default_lobes();
    Method method = Method::Split;
    // Split: the per-pixel bound |out - truth| <= tolerance (|truth| + 1e-3 mean(truth)).
    double tolerance = 1e-3;
    // Sh: the fraction of each output's energy band limiting may lose.
    double energy_tolerance = 1e-3;
    int min_prefilter_height = 32;  // smallest prefiltered map (rows)
    int lmax = -1;              // cap on every band limit; -1 = from the tolerance
    Window window = Window::Hann;
    int sh_bands = 3;
    // Runtime: the basis covers Tsv in [tsv_range_min, tsv_range_max] and
    // objects up to optical depth tvp_range_max (docs/design.md section 11).
    double tsv_range_min = 0.05, tsv_range_max = 10.0;
    double tvp_range_max = INFINITY;
    // Engine outputs (docs/design.md section 17): the chain's base size (0:
    // from the input, default_cube_size), its smallest level, the roughness
    // of each level, the irradiance cube's size, the texel format, the DFG table's size.
    int cube_size = 0;
    int cube_min_size = 16;
    RoughnessMapping roughness_mapping = RoughnessMapping::Filament;
    int irradiance_cube_size = 32;
    KtxFormat ktx_format = KtxFormat::Rgba16f;
    int dfg_size = 128;
    WriteOptions write;
    ColorOptions color;
    NonFinitePolicy nonfinite = NonFinitePolicy::Error;
    bool keep_negative = false;
    size_t max_pixels = kDefaultMaxPixels;  // larger inputs are refused before they are read
    // The run's progress (core/progress.h): stages read, analysis, orders (the higher orders' walk), airlight,
    // irradiance, specular, runtime, done; may be empty.
    Progress progress;
};

struct OutputRecord {
    std::string file;      // path relative to the output folder
    int width = 0, height = 0, lmax = 0;
    double truncation_error = 0.0;  // estimated energy fraction lost to band limit + window
    double min_value = 0.0;
    std::string method;             // split, stencil, sh or runtime
    double error_estimate = -1.0;   // split: the run's own estimate of its per-pixel error, relative to the bound's scale (-1: none)
    bool bound_met = true;          // split: within the per-pixel bound by construction (else a warning says so)
    double max_value = 0.0;
    size_t bright_pixels = 0;
    double seconds = 0.0;           // compute time of this output (not its writing)
    std::string lobe;               // the kernel spec of a prefiltered map
    // A cube map: each level's roughness and what made it (report.json "levels").
    struct Level {
        int size = 0;
        double roughness = 0.0;
        std::string method;
        int lmax = 0;
        double error_estimate = -1.0;
        bool bound_met = true;
        size_t bright_pixels = 0;
        double seconds = 0.0;
    };
    std::vector<Level> levels;
};

struct ConvolveResult {
    std::vector<OutputRecord> outputs;
    double seconds_total = 0.0;
    std::string report_json;  // what report.json holds
    std::vector<std::string> warnings;
};

// One file a run makes: its path in the output folder, what it is and, for
// prefiltered lighting, the kernel spec of its lobe ("cosine", "phong:s=16").
// A path ending in '/' is a folder whose files the producer names as it goes.
struct PlannedOutput {
    std::string file;
    OutputKind kind;
    std::string lobe;
};

enum class ProducerKind { Attenuated, Airlight, Lobe, Basis, Runtime, Sh, Ibl, IblRuntime, Dfg, Report };
const char* to_string(ProducerKind kind);

struct Producer {
    ProducerKind kind;
    std::string lobe;                     // Lobe: the kernel spec
    std::vector<PlannedOutput> outputs;   // empty for the airlight producer when only the lobes need the fogged map
};

// The producers `options` asks for, in the order a run makes them. Throws
// InvalidArgument for a bad option (naming it: "tsv", "lobes", ...).
std::vector<Producer> plan_job(const ConvolveOptions& options);
// Every file of the plan, in order: what a run checks against its input
// before it starts, and what it emits.
std::vector<PlannedOutput> plan_outputs(const ConvolveOptions& options);

// Runs the whole job on options.input. Throws Error; on failure no output
// file is left half-written and the folder keeps its earlier set.
ConvolveResult run_convolve(const ConvolveOptions& options);
// The same on a map in memory, scene-linear Rec.709 (options.input, if
// set, names it in the metadata; nothing is read).
ConvolveResult run_convolve(const Image& map, const ConvolveOptions& options);

}  // namespace fogmap
