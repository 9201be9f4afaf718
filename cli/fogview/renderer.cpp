#include "renderer.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <stdexcept>

#include "core/airlight.h"
#include "core/error.h"
#include "core/surface.h"
#include "io/image_io.h"
#include "shaders.h"

namespace fs = std::filesystem;
using fogmap::Error;

namespace fogview {
namespace {

GLuint compile(const std::string& display_glsl, const char* fragment_body) {
    auto stage = [](GLenum type, const std::string& source) {
        GLuint s = glCreateShader(type);
        const char* text = source.c_str();
        glShaderSource(s, 1, &text, nullptr);
        glCompileShader(s);
        GLint ok = 0;
        glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
        if (!ok) {
            char log[4096];
            glGetShaderInfoLog(s, sizeof log, nullptr, log);
            throw std::runtime_error(std::string("shader compile failed: ") + log);
        }
        return s;
    };
    GLuint program = glCreateProgram();
    glAttachShader(program, stage(GL_VERTEX_SHADER, kFullscreenVertex));
    glAttachShader(program, stage(GL_FRAGMENT_SHADER, std::string("#version 410 core\n") + display_glsl + kCommon + fragment_body));
    glLinkProgram(program);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) throw std::runtime_error("shader link failed");
    return program;
}

GLuint upload_rgb(const fogmap::Image& image) {
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, image.width, image.height, 0, GL_RGB, GL_FLOAT, image.rgb.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return tex;
}

GLuint upload_table(const std::vector<float>& values, int width, int height) {
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R32F, width, height, 0, GL_RED, GL_FLOAT, values.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return tex;
}

// GPU side of the environment mode.
struct EnvironmentGpu {
    GLuint fogged, irradiance, specular[4];
    GLuint L = 0, npsf = 0, irradiance_L = 0, irradiance_npsf = 0, specular_L[4] = {}, specular_npsf[4] = {};
    float mean_L[3] = {}, mean_npsf[3] = {}, mean_fogged[3] = {};
};

// GPU side of the point-light mode: fogmap's tables as textures.
struct PointGpu {
    std::unique_ptr<fogmap::AirlightTable> airlight;
    std::unique_ptr<fogmap::SurfaceTables> surface;
    GLuint air = 0, g0 = 0, gn = 0;
    float tables_n = -1;
    void ensure(float n) {
        if (!airlight) {
            airlight = std::make_unique<fogmap::AirlightTable>();
            air = upload_table(airlight->samples(), airlight->ny(), airlight->nx());
        }
        if (n != tables_n) {
            surface = std::make_unique<fogmap::SurfaceTables>(n);
            if (g0) glDeleteTextures(1, &g0), glDeleteTextures(1, &gn);
            g0 = upload_table(surface->g0_samples(), surface->ntheta(), surface->nt());
            gn = upload_table(surface->gn_samples(), surface->ntheta(), surface->nt());
            tables_n = n;
        }
    }
};

void bind(GLuint program, const char* name, int unit, GLuint tex) {
    glActiveTexture(GL_TEXTURE0 + unit);
    glBindTexture(GL_TEXTURE_2D, tex);
    glUniform1i(glGetUniformLocation(program, name), unit);
}

glm::vec3 eye_of(const ViewState& s) {
    const float y = glm::radians(s.yaw), p = glm::radians(s.pitch);
    return s.target + s.distance * glm::vec3(std::cos(p) * std::sin(y), std::sin(p), std::cos(p) * std::cos(y));
}

void set_camera(GLuint program, const ViewState& s, float aspect, bool linear) {
    const glm::vec3 eye = eye_of(s);
    const glm::mat4 view = glm::lookAt(eye, s.target, glm::vec3(0, 1, 0));
    const glm::mat4 proj = glm::perspective(glm::radians(45.0f), aspect, 0.05f, 1000.0f);
    const glm::mat4 inv = glm::inverse(proj * view);
    glUniformMatrix4fv(glGetUniformLocation(program, "inv_view_proj"), 1, GL_FALSE, glm::value_ptr(inv));
    glUniform3fv(glGetUniformLocation(program, "eye"), 1, glm::value_ptr(eye));
    glUniform1f(glGetUniformLocation(program, "exposure"), s.exposure);
    glUniform1i(glGetUniformLocation(program, "linear_output"), linear ? 1 : 0);
}

void draw_environment(GLuint program, const DisplayTransform& display, const EnvironmentMaps& maps, const EnvironmentGpu& gpu, const ViewState& s,
                      int x0, int y0, int w, int h, int model, bool linear) {
    glViewport(x0, y0, w, h);
    glUseProgram(program);
    set_camera(program, s, static_cast<float>(w) / h, linear);
    // Live Tsv from the basis unless the exact maps were asked for at their own Tsv.
    const bool exact_here = std::abs(s.tsv - maps.exact_tsv) < 1e-4 && s.show_exact;
    const bool basis = maps.has_basis && !(exact_here && model == 2);
    glUniform1i(glGetUniformLocation(program, "use_basis"), basis ? 1 : 0);
    glUniform1f(glGetUniformLocation(program, "T"), s.tsv);
    glUniform1i(glGetUniformLocation(program, "model"), model);
    bind(program, "bg_a", 0, basis ? gpu.L : gpu.fogged);
    bind(program, "bg_b", 1, basis ? gpu.npsf : gpu.fogged);
    bind(program, "irr_a", 2, basis ? gpu.irradiance_L : gpu.irradiance);
    bind(program, "irr_b", 3, basis ? gpu.irradiance_npsf : gpu.irradiance);
    const int count = static_cast<int>(maps.exponents.size());
    for (int i = 0; i < 4; ++i) {
        const int k = std::min(i, std::max(count - 1, 0));
        const std::string a = "spec_a[" + std::to_string(i) + "]", b = "spec_b[" + std::to_string(i) + "]";
        bind(program, a.c_str(), 4 + i, count == 0 ? gpu.irradiance : basis ? gpu.specular_L[k] : gpu.specular[k]);
        bind(program, b.c_str(), 8 + i, count == 0 ? gpu.irradiance : basis ? gpu.specular_npsf[k] : gpu.specular[k]);
    }
    float fog[3];
    const float T = s.tsv;
    for (int c = 0; c < 3; ++c)
        fog[c] = maps.has_basis ? std::exp(-T) * gpu.mean_L[c] + T * std::exp(-T) * gpu.mean_npsf[c] : gpu.mean_fogged[c];
    glUniform3fv(glGetUniformLocation(program, "fog_color"), 1, fog);
    glUniform1f(glGetUniformLocation(program, "fog_scene_scale"), T / 100.0f);  // environment 100 units away
    const float spheres[5][4] = {{-4.4f, 0, 0, 1}, {-2.2f, 0, 0, 1}, {0, 0, 0, 1}, {2.2f, 0, 0, 1}, {4.4f, 0, 0, 1}};
    glUniform4fv(glGetUniformLocation(program, "spheres"), 5, &spheres[0][0]);
    glUniform1i(glGetUniformLocation(program, "sphere_count"), 1 + count);
    display.bind(program, 16);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

void draw_points(GLuint program, const DisplayTransform& display, PointGpu& gpu, const ViewState& s, int w, int h, bool linear) {
    gpu.ensure(s.phong_n);
    glViewport(0, 0, w, h);
    glUseProgram(program);
    set_camera(program, s, static_cast<float>(w) / h, linear);
    bind(program, "air_table", 0, gpu.air);
    bind(program, "g0_table", 1, gpu.g0);
    bind(program, "gn_table", 2, gpu.gn);
    glUniform2f(glGetUniformLocation(program, "air_size"), gpu.airlight->ny(), gpu.airlight->nx());
    glUniform2f(glGetUniformLocation(program, "g_size"), gpu.surface->ntheta(), gpu.surface->nt());
    glUniform1f(glGetUniformLocation(program, "g_tmax"), gpu.surface->tmax());
    const int n = std::min<int>(8, s.lights.size());
    glUniform1i(glGetUniformLocation(program, "light_count"), n);
    for (int i = 0; i < n; ++i) {
        glUniform3fv(glGetUniformLocation(program, ("light_pos[" + std::to_string(i) + "]").c_str()), 1, glm::value_ptr(s.lights[i].position));
        glUniform3fv(glGetUniformLocation(program, ("light_rgb[" + std::to_string(i) + "]").c_str()), 1, glm::value_ptr(s.lights[i].rgb));
    }
    glUniform1f(glGetUniformLocation(program, "beta"), s.beta);
    glUniform1f(glGetUniformLocation(program, "kd"), s.kd);
    glUniform1f(glGetUniformLocation(program, "ks"), s.ks);
    glUniform1f(glGetUniformLocation(program, "phong_n"), s.phong_n);
    const float spheres[3][4] = {{-2.5f, 1, 0, 1}, {0, 1, 0, 1}, {2.5f, 1, 0, 1}};
    glUniform4fv(glGetUniformLocation(program, "spheres"), 3, &spheres[0][0]);
    display.bind(program, 16);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

void delete_texture(GLuint& tex) {
    if (tex) glDeleteTextures(1, &tex);
    tex = 0;
}

}  // namespace

struct Renderer::Gpu {
    GLuint vao = 0, env_program = 0, point_program = 0;
    EnvironmentGpu env{};
    PointGpu points;
};

Renderer::Renderer(const DisplayTransform& display, const EnvironmentMaps* maps) : display_(display), maps_(maps), gpu_(std::make_unique<Gpu>()) {
    glGenVertexArrays(1, &gpu_->vao);
    glBindVertexArray(gpu_->vao);
    gpu_->env_program = compile(display.glsl(), kEnvironmentFragment);
    gpu_->point_program = compile(display.glsl(), kPointFragment);
    EnvironmentGpu& env = gpu_->env;
    if (maps) {
        env.fogged = upload_rgb(maps->fogged);
        env.irradiance = upload_rgb(maps->irradiance);
        for (size_t i = 0; i < maps->specular.size(); ++i) env.specular[i] = upload_rgb(maps->specular[i]);
        mean_radiance(maps->fogged, env.mean_fogged);
        if (maps->has_basis) {
            env.L = upload_rgb(maps->L);
            env.npsf = upload_rgb(maps->npsf);
            env.irradiance_L = upload_rgb(maps->irradiance_L);
            env.irradiance_npsf = upload_rgb(maps->irradiance_npsf);
            for (size_t i = 0; i < maps->specular_L.size(); ++i) {
                env.specular_L[i] = upload_rgb(maps->specular_L[i]);
                env.specular_npsf[i] = upload_rgb(maps->specular_npsf[i]);
            }
            mean_radiance(maps->L, env.mean_L);
            mean_radiance(maps->npsf, env.mean_npsf);
        }
    }
}

Renderer::~Renderer() {
    EnvironmentGpu& e = gpu_->env;
    for (GLuint* t : {&e.fogged, &e.irradiance, &e.L, &e.npsf, &e.irradiance_L, &e.irradiance_npsf}) delete_texture(*t);
    for (int i = 0; i < 4; ++i) delete_texture(e.specular[i]), delete_texture(e.specular_L[i]), delete_texture(e.specular_npsf[i]);
    for (GLuint* t : {&gpu_->points.air, &gpu_->points.g0, &gpu_->points.gn}) delete_texture(*t);
    glDeleteProgram(gpu_->env_program);
    glDeleteProgram(gpu_->point_program);
    glDeleteVertexArrays(1, &gpu_->vao);
}

void Renderer::render(const ViewState& s, int w, int h, bool linear) {
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    if (s.mode == ViewState::Mode::Points || !maps_) {
        draw_points(gpu_->point_program, display_, gpu_->points, s, w, h, linear);
    } else if (s.split) {
        for (int m = 0; m < 3; ++m)
            draw_environment(gpu_->env_program, display_, *maps_, gpu_->env, s, m * w / 3, 0, (m + 1) * w / 3 - m * w / 3, h, m, linear);
    } else {
        draw_environment(gpu_->env_program, display_, *maps_, gpu_->env, s, 0, 0, w, h, s.model, linear);
    }
}

OffscreenTarget::OffscreenTarget(int w, int h) {
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glGenTextures(1, &color_);
    glBindTexture(GL_TEXTURE_2D, color_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        glDeleteTextures(1, &color_);
        glDeleteFramebuffers(1, &fbo_);
        throw std::runtime_error("float framebuffer incomplete");
    }
}

OffscreenTarget::~OffscreenTarget() {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteTextures(1, &color_);
    glDeleteFramebuffers(1, &fbo_);
}

void write_screenshot(const std::string& path, int w, int h, bool linear) {
    std::vector<float> rgba(static_cast<size_t>(w) * h * 4);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, rgba.data());
    fogmap::Image image;
    image.width = w;
    image.height = h;
    image.rgb.resize(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y)  // GL rows start at the bottom
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) image.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = rgba[4 * (static_cast<size_t>(h - 1 - y) * w + x) + c];
    // Encoded in memory, then written by fogmap::write_file, which checks every
    // write (an image writer may not report a full disk) and leaves no partial file.
    OIIO::Filesystem::IOVecOutput encoded;
    auto fail = [&](OIIO::ImageOutput* out) {
        const std::string reason = out ? out->geterror() : OIIO::geterror();
        throw Error(Error::Kind::OutputFailure, path + ": cannot encode the screenshot" + (reason.empty() ? std::string() : ": " + reason));
    };
    auto out = OIIO::ImageOutput::create(path);
    if (!out || !out->set_ioproxy(&encoded)) fail(out.get());
    if (linear) {
        OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::FLOAT);
        spec.attribute("compression", "zip");
        if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, image.rgb.data()) || !out->close()) fail(out.get());
    } else {
        std::vector<unsigned char> bytes(image.rgb.size());
        for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<unsigned char>(std::lround(255 * std::clamp(image.rgb[i], 0.0f, 1.0f)));
        OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
        if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, bytes.data()) || !out->close()) fail(out.get());
    }
    fogmap::write_file(path, encoded.buffer().data(), encoded.buffer().size());
}

}  // namespace fogview
