// fogview's OpenGL side: shaders, fogmap's maps and tables as textures, and
// one frame of either mode. Needs a current OpenGL 4.1 core context for its
// whole life.
#pragma once
#include <epoxy/gl.h>

#include <memory>
#include <string>

#include "brdf_material.h"
#include "display_transform.h"
#include "engine_maps.h"
#include "environment.h"
#include "options.h"
#include "scene.h"

namespace fogview {

class Renderer {
public:
    // `maps` may be null (point-light mode only), `brdf` too (the spheres of
    // the point-light mode then use eq. 17-18); both must outlive the renderer.
    // `scene` (scene mode) needs `maps` for its background and lighting;
    // `engine` (engine mode) is the folder's engine files, or null.
    Renderer(const DisplayTransform& display, const EnvironmentMaps* maps, const BrdfMaterial* brdf = nullptr, const Scene* scene = nullptr,
             const EngineMaps* engine = nullptr);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Draws a w x h frame into the bound framebuffer; linear: scene-linear
    // output (for EXR screenshots) instead of the display transform.
    void render(const ViewState& state, int w, int h, bool linear);
    // Uploads what the environment maps gained since (the run-time basis a
    // viewer made after its first frame).
    void maps_changed();

private:
    struct Gpu;
    const DisplayTransform& display_;
    const EnvironmentMaps* maps_;
    const BrdfMaterial* brdf_;
    const Scene* scene_;
    const EngineMaps* engine_;
    std::unique_ptr<Gpu> gpu_;
};

// A float framebuffer of w x h, bound while it lives.
class OffscreenTarget {
public:
    OffscreenTarget(int w, int h);
    ~OffscreenTarget();
    OffscreenTarget(const OffscreenTarget&) = delete;
    OffscreenTarget& operator=(const OffscreenTarget&) = delete;

private:
    GLuint fbo_ = 0, color_ = 0, depth_ = 0;
};

// Reads the bound framebuffer and writes it to `path` (.png display-referred
// 8-bit, .exr scene-linear float) through a temporary file renamed into
// place. Throws fogmap::Error(OutputFailure) naming the file.
void write_screenshot(const std::string& path, int w, int h, bool linear);

}  // namespace fogview
