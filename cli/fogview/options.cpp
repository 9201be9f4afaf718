#include "options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "../args.h"
#include "core/error.h"
#include "core/psf.h"

namespace fs = std::filesystem;
using namespace fogmap::cli;

namespace fogview {
namespace {

const std::vector<OptionSpec>& options() {
    static const std::vector<OptionSpec> spec = {
        {"mode", "env|points|scene|engine", "environment maps (default), the point-light model, a mesh with PRT (--mesh), or the engine files shaded by the split sum (ibl.ktx2, dfg.ktx2: fogmap convolve --engine)"},
        {"roughness", "R", "engine mode: perceptual roughness of the specular spheres, 0..1 (default 0.5)"},
        {"mesh", "FILE", "scene mode: a fogmap transfer file (fogmap transfer MESH --ground -o FILE), or a mesh (its transfer made first)"},
        {"tsv", "T", "environment and engine modes: optical thickness (default: fogged.exr's or ibl.ktx2's; 0.5 for an input map); any Tsv needs runtime/ or ibl_runtime/"},
 {"scattering", "MODEL", "environment mode's convolution of an input map: single (default, the paper's) or all (single + the higher orders of fog out to the environment)"},
 {"phase", "NAME", "the medium's phase, isotropic (default, the paper's) or hg:g=G (Henyey-Greenstein, -1 < G < 1): points mode's glows and surfaces, environment mode's convolution of an input map"},
        {"model", "NAME", "environment mode: clear, glfog, lighting (fog lighting only) or paper (default: fog lighting and airlight in front)"},
        {"basis", "NAME", "environment mode: the lighting at Tsv from runtime (default), rank1 (the paper's NPSF) or exact (fogged.exr's Tsv only)"},
        {"env-distance", "D", "environment and scene modes: the environment's distance in scene units, so Tvp = Tsv * distance / D (default 25, scene mode 10 mesh extents; inf: none)"},
        {"split", "", "environment mode: clear day | OpenGL fog | this model; points mode: no fog | fog (figure 14)"},
        {"split-depth", "", "environment mode, the paper's figure 16: clear | fog lighting only | fog lighting and airlight in front"},
        {"exposure", "E", "exposure multiplier before the display transform (default 1)"},
        {"ocio-config", "FILE", "OpenColorIO config of the display transform (default: $OCIO, else fogmap's bundled one)"},
        {"display", "NAME", "OCIO display (default: the config's default)"},
        {"view", "NAME", "OCIO view (default: the display's default)"},
        {"camera", "YAW,PITCH,DIST", "orbit camera in degrees and scene units"},
        {"target", "X,Y,Z", "point the camera orbits"},
        {"beta", "B", "points mode: scattering coefficient (default 0.15)"},
        {"kd", "K", "points mode: Lambertian BRDF value (default 0.5)"},
        {"ks", "K", "points mode: Phong coefficient (default 0.5)"},
        {"phong", "N", "points mode: Phong exponent (default 20)"},
        {"lights", "X,Y,Z,I;...", "points mode: light positions and intensities (default: four lamps)"},
        {"brdf", "DIR", "points mode: shade the spheres with a tabulated BRDF, a fogmap brdf output folder (section 6.3)"},
        {"screenshot", "FILE", "render one frame offscreen to FILE (.png display-referred, .exr scene-linear) and exit"},
        {"size", "WxH", "window or screenshot size (default 1280x720)"},
        {"time-frames", "N", "render N frames (offscreen with --screenshot, else in the window), print the median frame time (in the window also the first frame's delay from start) and exit"},
        {"help", "", "show this help", "h"},
        {"version", "", "print the version"},
    };
    return spec;
}

std::string help_text() {
    return "usage: fogview [OUTDIR | INPUT.exr] [--mode env|points] [--tsv T] [--screenshot FILE --size WxH] ...\n\n"
           "Shows fogmap's maps on a row of spheres (white diffuse, Phong, near-mirror) in front of the\n"
           "fogged environment, at any Tsv through the run-time basis (runtime/) and with the airlight\n"
           "between the viewer and the spheres, or renders the paper's point-light model (glows and\n"
           "surface radiance), or a mesh with precomputed radiance transfer in fog (--mode scene), or\n"
           "the engine files (--mode engine: the GGX chain, the DFG table and SH9 by the split sum).\n"
           "Given an input map instead of a fogmap output folder, it runs the convolve pipeline first.\n\n"
           "options:\n" + format_options(options()) +
           "\nkeys: 1 environment, 2 points, 3 scene, 4 engine, S split view, D figure 16 split, B next basis, +/- exposure, [ ] Tsv,\n"
           "     , . environment distance, R reset camera, Esc quit;\n"
           "mouse: drag to orbit, wheel to zoom.\n";
}

std::vector<float> parse_floats(const std::string& flag, const std::string& text, char sep = ',') {
    std::vector<float> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, sep)) v.push_back(static_cast<float>(parse_number(flag, item)));
    return v;
}

std::vector<Light> default_lights() {
    return {{{-4.0f, 2.5f, 2.5f}, {30, 24, 16}}, {{3.5f, 3.0f, -2.0f}, {16, 22, 30}}, {{0.0f, 4.0f, -5.0f}, {25, 25, 25}}, {{1.5f, 1.2f, 3.0f}, {30, 18, 10}}};
}

}  // namespace

std::string viewer_help() { return help_text(); }

ViewerOptions parse_viewer_options(const std::vector<std::string>& argv) {
    const ParsedArgs a = parse_args(argv, options());
    if (a.has("help") || a.has("version")) {
        ViewerOptions o;
        o.help = a.has("help"), o.version = a.has("version");
        return o;
    }
    if (a.positional().size() > 1) fogmap::throw_invalid("give one OUTDIR or INPUT map");

    ViewerOptions o;
    ViewState& s = o.state;
    s.lights = default_lights();
    const std::string mode = a.value("mode").value_or(a.positional().empty() ? "points" : "env");
    if (mode == "points") s.mode = ViewState::Mode::Points, s.yaw = 20, s.pitch = 20, s.distance = 14, s.target = {0, 1, 0};
    else if (mode == "scene") s.mode = ViewState::Mode::Scene, s.yaw = 30, s.pitch = 20;
    else if (mode == "engine") s.mode = ViewState::Mode::Engine;
    else if (mode != "env") fogmap::throw_invalid("--mode: expected env, points, scene or engine, got '" + mode + "'");
    if (s.mode != ViewState::Mode::Points && a.positional().empty()) fogmap::throw_invalid("environment and scene modes need an OUTDIR or INPUT map");
    o.mesh = a.value("mesh").value_or("");
    if (s.mode == ViewState::Mode::Scene && o.mesh.empty()) fogmap::throw_invalid("--mode scene needs --mesh FILE (fogmap transfer MESH --ground -o FILE)");
    if (s.mode != ViewState::Mode::Scene && !o.mesh.empty()) fogmap::throw_invalid("--mesh is for --mode scene");
    if (auto v = a.value("model")) {
        if (*v == "clear") s.model = 0;
        else if (*v == "glfog") s.model = 1;
        else if (*v == "paper") s.model = 2;
        else if (*v == "lighting") s.model = 3;
        else fogmap::throw_invalid("--model: expected clear, glfog, lighting or paper, got '" + *v + "'");
    }
    if (auto v = a.value("basis")) {
        if (*v == "runtime") o.basis = ViewState::Basis::Runtime;
        else if (*v == "rank1") o.basis = ViewState::Basis::Rank1;
        else if (*v == "exact") o.basis = ViewState::Basis::Exact;
        else fogmap::throw_invalid("--basis: expected runtime, rank1 or exact, got '" + *v + "'");
    }
    if (auto v = a.value("env-distance")) {
        if (*v == "inf") s.env_distance = INFINITY;
        else {
            const double d = parse_number("--env-distance", *v);
            if (!(d > 0) || !std::isfinite(d)) fogmap::throw_invalid("--env-distance must be > 0 (or inf)");
            s.env_distance = static_cast<float>(d);
        }
    }
    if (a.has("split") && a.has("split-depth")) fogmap::throw_invalid("give --split or --split-depth, not both");
    if (a.has("split")) s.split = ViewState::Split::Models;
    if (a.has("split-depth")) s.split = ViewState::Split::Depth;
    if (auto v = a.number("exposure")) {
        if (!(*v > 0) || !std::isfinite(*v)) fogmap::throw_invalid("--exposure must be > 0");
        s.exposure = static_cast<float>(*v);
    }
    o.camera_given = a.has("camera") || a.has("target");
    o.env_distance_given = a.has("env-distance");
    if (auto v = a.value("camera")) {
        auto c = parse_floats("--camera", *v);
        if (c.size() != 3 || !(c[2] > 0)) fogmap::throw_invalid("--camera: expected YAW,PITCH,DIST with DIST > 0");
        s.yaw = c[0], s.pitch = std::clamp(c[1], -89.0f, 89.0f), s.distance = c[2];
    }
    if (auto v = a.value("target")) {
        auto c = parse_floats("--target", *v);
        if (c.size() != 3) fogmap::throw_invalid("--target: expected X,Y,Z");
        s.target = {c[0], c[1], c[2]};
    }
    auto non_negative = [&](const char* name, float& field) {
        if (auto v = a.number(name)) {
            if (!(*v >= 0) || !std::isfinite(*v)) fogmap::throw_invalid(std::string("--") + name + " must be finite and >= 0");
            field = static_cast<float>(*v);
        }
    };
    non_negative("beta", s.beta);
    non_negative("kd", s.kd);
    non_negative("ks", s.ks);
    non_negative("phong", s.phong_n);
    if (auto v = a.number("roughness")) {
        if (!(*v >= 0 && *v <= 1)) fogmap::throw_invalid("--roughness must lie in [0, 1]");
        if (s.mode != ViewState::Mode::Engine) fogmap::throw_invalid("--roughness is for --mode engine");
        s.roughness = static_cast<float>(*v);
    }
    if (auto v = a.value("lights")) {
        s.lights.clear();
        std::stringstream ss(*v);
        std::string item;
        while (std::getline(ss, item, ';')) {
            auto c = parse_floats("--lights", item);
            if (c.size() != 4 || !(c[3] >= 0) || !std::all_of(c.begin(), c.end(), [](float x) { return std::isfinite(x); }))
                fogmap::throw_invalid("--lights: expected X,Y,Z,I;... finite, with I >= 0");
            s.lights.push_back({{c[0], c[1], c[2]}, {c[3], c[3], c[3]}});
        }
        if (s.lights.empty() || s.lights.size() > 8) fogmap::throw_invalid("--lights: give 1 to 8 lights");
    }
    if (auto v = a.value("size")) {
        int used = 0;
        if (std::sscanf(v->c_str(), "%dx%d%n", &o.width, &o.height, &used) != 2 || used != static_cast<int>(v->size()) || o.width < 1 || o.height < 1 ||
            o.width > 16384 || o.height > 16384)
            fogmap::throw_invalid("--size: expected WxH, got '" + *v + "'");
    }
    o.screenshot = a.value("screenshot").value_or("");
    if (!o.screenshot.empty()) {
        const std::string ext = fs::path(o.screenshot).extension().string();
        if (ext != ".png" && ext != ".exr") fogmap::throw_invalid("--screenshot: FILE must end in .png or .exr");
    }

    if (auto v = a.number("tsv")) {
        if (!(*v >= 0) || !std::isfinite(*v)) fogmap::throw_invalid("--tsv must be finite and >= 0");
        o.tsv = *v;
    }
    try {
        if (auto v = a.value("phase")) s.hg_g = fogmap::parse_phase(*v);
    } catch (...) {
        fogmap::cli::rethrow_naming_flags(options());
    }
    if (auto v = a.value("scattering")) {
        if (*v != "single" && *v != "all") fogmap::throw_invalid("--scattering: expected single or all, got '" + *v + "'");
        s.all_orders = *v == "all";
    }
    if (auto frames = a.integer("time-frames")) {
        if (*frames < 1 || *frames > 100000) fogmap::throw_invalid("--time-frames must lie in [1, 100000]");
        o.time_frames = *frames;
    }
    if (!a.positional().empty()) o.source = a.positional()[0];
    o.brdf = a.value("brdf").value_or("");
    if (!o.brdf.empty() && s.mode != ViewState::Mode::Points) fogmap::throw_invalid("--brdf: the tabulated material is for --mode points");
    o.ocio_config = a.value("ocio-config").value_or("");
    o.display = a.value("display").value_or("");
    o.view = a.value("view").value_or("");
    return o;
}

}  // namespace fogview
