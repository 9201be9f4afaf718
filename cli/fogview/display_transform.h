// The display transform of fogview: OpenColorIO's GPU shader for a
// display and view of a config, with its LUT textures and uniforms.
#pragma once
#include <epoxy/gl.h>

#include <functional>
#include <string>
#include <vector>

namespace fogview {

class DisplayTransform {
public:
    // config: a file, or "" for $OCIO, else fogmap's bundled config. display
    // and view: "" for the config's defaults. Throws fogmap::Error naming an
    // unknown display or view. Needs a current GL context (uploads LUTs).
    DisplayTransform(const std::string& config, const std::string& display, const std::string& view);
    // GLSL (4.0) defining vec4 OCIODisplay(vec4 scene_linear).
    const std::string& glsl() const { return glsl_; }
    // Binds the LUT textures from texture unit `first_unit` on and sets the uniforms.
    void bind(GLuint program, int first_unit) const;
    const std::string& description() const { return description_; }

private:
    struct Texture {
        std::string sampler;
        GLenum target;
        GLuint id;
    };
    std::string glsl_, description_;
    std::vector<Texture> textures_;
    std::vector<std::function<void(GLuint program)>> uniforms_;
};

}  // namespace fogview
