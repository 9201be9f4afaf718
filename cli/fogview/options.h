// fogview's command line: what to show and how, checked before any window opens.
#pragma once
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <vector>

namespace fogview {

struct Light {
    glm::vec3 position, rgb;
};

// What a frame shows; the panel and the keys change it.
struct ViewState {
    enum class Mode { Environment, Points, Scene, Engine } mode = Mode::Environment;
    // Environment mode. Models: what the spheres and the background show.
    enum Model { Clear = 0, GlFog = 1, Paper = 2, LightingOnly = 3 };
    // Lighting at Tsv from: the run-time basis (any Tsv), the paper's rank-1
    // NPSF basis (eq. 22, any Tsv, with its error), or the exact maps (only
    // at fogged.exr's Tsv). The airlight in front of objects always comes
    // from the run-time basis, where the folder has one.
    enum class Basis { Runtime, Rank1, Exact } basis = Basis::Runtime;
    // None: one model; Models: clear | OpenGL fog | this model; Depth (the
    // paper's figure 16): clear | fog lighting only | fog lighting plus the
    // airlight between the viewer and the objects.
    enum class Split { None, Models, Depth } split = Split::None;
    float tsv = 0.5f;
    int model = Paper;            // when not split
    // The environment's distance in scene units: beta = Tsv / env_distance,
    // and an object at distance D is at Tvp = beta D. inf: no airlight in
    // front of objects (the viewer next to them).
    float env_distance = 25.0f;
    float exposure = 1.0f;
    float yaw = 0, pitch = 8, distance = 15;
    glm::vec3 target{0, 0, 0};
    // Engine mode: the perceptual roughness of the specular spheres.
    float roughness = 0.5f;
    // Point-light scene.
    float beta = 0.15f, kd = 0.5f, ks = 0.5f, phong_n = 20.0f;
    // The medium's Henyey-Greenstein asymmetry (--phase): points mode's
    // glows; environment mode's convolution of an input map.
    double hg_g = 0.0;
    // Environment mode's convolution of an input map with all scattering
    // orders (--scattering all), not the paper's single scattering.
    bool all_orders = false;
    std::vector<Light> lights;
};

struct ViewerOptions {
    bool help = false, version = false;
    ViewState state;
    std::string source;               // OUTDIR or INPUT map, "" for none
    std::string brdf;                 // points mode: a fogmap brdf folder for the spheres, "" for eq. 17-18
    std::string mesh;                 // scene mode: a fogmap transfer file (the mesh and its PRT transfer)
    std::optional<double> tsv;        // --tsv, checked against the maps once loaded
    std::optional<ViewState::Basis> basis;  // --basis, checked against the maps once loaded
    bool camera_given = false;        // --camera or --target: else scene mode frames the mesh
    bool env_distance_given = false;  // else scene mode puts the environment 10 mesh extents away
    int width = 1280, height = 720;
    std::string screenshot;           // "" = interactive
    std::optional<int> time_frames;
    std::string ocio_config, display, view;
};

// Throws fogmap::Error(InvalidArgument) naming the flag.
ViewerOptions parse_viewer_options(const std::vector<std::string>& argv);
std::string viewer_help();

}  // namespace fogview
