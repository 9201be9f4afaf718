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
    enum class Mode { Environment, Points } mode = Mode::Environment;
    float tsv = 0.5f;
    bool split = false;           // clear day | OpenGL fog | this model
    int model = 2;                // when not split
    bool show_exact = true;       // at fogged.exr's Tsv: its exact-PSF maps
    float exposure = 1.0f;
    float yaw = 0, pitch = 8, distance = 15;
    glm::vec3 target{0, 0, 0};
    // Point-light scene.
    float beta = 0.15f, kd = 0.5f, ks = 0.5f, phong_n = 20.0f;
    std::vector<Light> lights;
};

struct ViewerOptions {
    bool help = false, version = false;
    ViewState state;
    std::string source;               // OUTDIR or INPUT map, "" for none
    std::optional<double> tsv;        // --tsv, checked against the maps once loaded
    int width = 1280, height = 720;
    std::string screenshot;           // "" = interactive
    std::optional<int> time_frames;
    std::string ocio_config, display, view;
};

// Throws fogmap::Error(InvalidArgument) naming the flag.
ViewerOptions parse_viewer_options(const std::vector<std::string>& argv);
std::string viewer_help();

}  // namespace fogview
