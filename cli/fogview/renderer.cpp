#include "renderer.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <stdexcept>

#include "core/airlight.h"
#include "core/hg_glow.h"
#include "core/error.h"
#include "core/surface.h"
#include "io/image_io.h"
#include "scene.h"
#include "shaders.h"

namespace fs = std::filesystem;
using fogmap::Error;

namespace fogview {
namespace {

GLuint compile(const std::string& display_glsl, const std::string& fragment_body, const char* vertex = kFullscreenVertex) {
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
    glAttachShader(program, stage(GL_VERTEX_SHADER, vertex));
    glAttachShader(program, stage(GL_FRAGMENT_SHADER, std::string("#version 410 core\n") + display_glsl + kCommon + fragment_body));
    glLinkProgram(program);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) throw std::runtime_error("shader link failed");
    return program;
}

// A new texture bound to `target`, rows unpadded.
GLuint new_texture(GLenum target) {
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(target, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    return tex;
}

// A float table (one channel, or two for the DFG table), bilinear, clamped.
GLuint upload_table(const std::vector<float>& values, int width, int height, GLint internal = GL_R32F, GLenum format = GL_RED) {
    const GLuint tex = new_texture(GL_TEXTURE_2D);
    glTexImage2D(GL_TEXTURE_2D, 0, internal, width, height, 0, format, GL_FLOAT, values.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return tex;
}

// One filter's maps as a texture array: layer i is stack[i].
GLuint upload_stack(const std::vector<fogmap::Image>& stack) {
    const GLuint tex = new_texture(GL_TEXTURE_2D_ARRAY);
    const int w = stack.front().width, h = stack.front().height, layers = static_cast<int>(stack.size());
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB32F, w, h, layers, 0, GL_RGB, GL_FLOAT, nullptr);
    for (int i = 0; i < layers; ++i) glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, i, w, h, 1, GL_RGB, GL_FLOAT, stack[i].rgb.data());
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return tex;
}

// The maps of one basis (exact, rank 1, run time) on the GPU: a texture array
// per filter, and the mean radiance of each background layer (OpenGL fog's colour).
struct StackGpu {
    std::vector<GLuint> filters;
    std::vector<std::array<float, 3>> background_means;
    void upload(const std::vector<std::vector<fogmap::Image>>& stacks) {
        for (const auto& stack : stacks) filters.push_back(upload_stack(stack));
        for (const fogmap::Image& layer : stacks.front()) {
            std::array<float, 3> mean;
            mean_radiance(layer, mean.data());
            background_means.push_back(mean);
        }
    }
    bool empty() const { return filters.empty(); }
};

// GPU side of the environment mode. The run-time basis's coefficients for
// the current Tsv (RuntimeBasis::row_at) are a rank x (depth_columns + 1)
// texture, rewritten when Tsv changes.
struct EnvironmentGpu {
    StackGpu exact, rank1, runtime;
    GLuint coefficients = 0;
    float coefficients_tsv = -1;
};

// GPU side of the point-light mode: fogmap's tables as textures.
struct PointGpu {
    std::unique_ptr<fogmap::AirlightTable> airlight;
    std::unique_ptr<fogmap::SurfaceTables> surface;
    std::unique_ptr<fogmap::HgGlowTable> hg;
    GLuint air = 0, g0 = 0, gn = 0, hg_tex = 0;
    GLuint brdf = 0;  // the tabulated material's layers, if any
    float tables_n = -1;
    void ensure(float n, double hg_g) {
        if (hg_g != 0.0 && (!hg || hg->g() != hg_g)) {
            hg = std::make_unique<fogmap::HgGlowTable>(hg_g);
            if (hg_tex) glDeleteTextures(1, &hg_tex);
            hg_tex = upload_table(hg->samples(), hg->ny(), hg->nx());
        }
        if (!airlight) {
            airlight = std::make_unique<fogmap::AirlightTable>();
            air = upload_table(airlight->samples(), airlight->ny(), airlight->nx());
        }
        if (n != tables_n || !surface || surface->hg_g() != hg_g) {
            surface = std::make_unique<fogmap::SurfaceTables>(n, 64, 128, 20.0, hg_g);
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

void bind_array(GLuint program, const char* name, int unit, GLuint tex) {
    glActiveTexture(GL_TEXTURE0 + unit);
    glBindTexture(GL_TEXTURE_2D_ARRAY, tex);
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

// The run-time coefficients of this Tsv (RuntimeBasis::row_at), uploaded
// once per change; null without a run-time basis.
const fogmap::RuntimeBasis* update_coefficients(const EnvironmentMaps& maps, EnvironmentGpu& gpu, float T) {
    const fogmap::RuntimeBasis* rb = maps.runtime_table ? &maps.runtime_table->basis : nullptr;
    if (rb && gpu.coefficients_tsv != T) {
        const std::vector<double> row = rb->row_at(T);
        std::vector<float> texels(row.size());
        const int cols = rb->depth_columns + 1;
        for (int j = 0; j < cols; ++j)
            for (int k = 0; k < rb->rank; ++k) texels[static_cast<size_t>(k) * cols + j] = static_cast<float>(row[static_cast<size_t>(j) * rb->rank + k]);
        glBindTexture(GL_TEXTURE_2D, gpu.coefficients);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, cols, rb->rank, GL_RED, GL_FLOAT, texels.data());
        gpu.coefficients_tsv = T;
    }
    return rb;
}

// The airlight in front of objects (this model only): Tvp = beta t with
// beta = T / env_distance, from the run-time background maps (kAirlightInFront).
void set_airlight_uniforms(GLuint program, const EnvironmentMaps& maps, const EnvironmentGpu& gpu, const ViewState& s, float T, int model, GLuint spare_array) {
    const fogmap::RuntimeBasis* rb = maps.runtime_table ? &maps.runtime_table->basis : nullptr;
    const float beta = std::isinf(s.env_distance) ? 0.0f : T / s.env_distance;
    const bool depth = rb && model == ViewState::Paper && beta > 0.0f;
    glUniform1i(glGetUniformLocation(program, "air_rank"), depth ? rb->rank : 0);
    glUniform1f(glGetUniformLocation(program, "beta"), depth ? beta : 0.0f);
    glUniform1f(glGetUniformLocation(program, "T"), T);
    if (rb) {
        bind_array(program, "air_maps", 6, gpu.runtime.filters[0]);
        bind(program, "air_coefficients", 7, gpu.coefficients);
        glUniform1i(glGetUniformLocation(program, "depth_columns"), rb->depth_columns);
        glUniform1f(glGetUniformLocation(program, "depth_eps"), static_cast<float>(rb->eps));
        glUniform1f(glGetUniformLocation(program, "depth_scale"), static_cast<float>(rb->depth_scale));
        glUniform1f(glGetUniformLocation(program, "depth_max"), static_cast<float>(rb->depth_max));
    } else {  // never sampled (air_rank 0), but each sampler type on its own unit
        bind_array(program, "air_maps", 6, spare_array);
        bind(program, "air_coefficients", 7, 0);
    }
}

// The layer weights of a draw's lighting, X = sum_i w_i X[layer i]: the exact
// map; the rank-1 basis e^-T X[L] + T e^-T X[L conv NPSF] (eq. 22); the
// run-time basis e^-T X[L] + T e^-T sum_k c_k(T, inf) X[B_k]; clear day X[L].
std::vector<float> lighting_weights(ViewState::Basis basis, bool clear, double T, const fogmap::RuntimeBasis* rb) {
    if (basis == ViewState::Basis::Exact) return {1.0f};
    if (basis == ViewState::Basis::Rank1) return {clear ? 1.0f : static_cast<float>(std::exp(-T)), clear ? 0.0f : static_cast<float>(T * std::exp(-T))};
    // Tvp = inf takes the background column's members alone (c_k = 0 beyond):
    // the layers every filter holds.
    std::vector<float> w(1 + rb->column_rank, 0.0f);
    if (clear) w[0] = 1.0f;
    else {
        const std::vector<double> fogged = rb->background_weights(T);
        std::copy(fogged.begin(), fogged.begin() + static_cast<long>(w.size()), w.begin());
    }
    return w;
}

void draw_environment(GLuint program, const DisplayTransform& display, const EnvironmentMaps& maps, EnvironmentGpu& gpu, const ViewState& s, int x0,
                      int y0, int w, int h, int model, bool linear, bool with_spheres = true) {
    glViewport(x0, y0, w, h);
    glUseProgram(program);
    set_camera(program, s, static_cast<float>(w) / h, linear);
    const float T = s.basis == ViewState::Basis::Exact ? static_cast<float>(maps.exact_tsv) : s.tsv;  // the exact maps have one Tsv
    const fogmap::RuntimeBasis* rb = update_coefficients(maps, gpu, T);
    // Clear day and OpenGL fog light with X[L]; the exact maps have none, so
    // those models use another basis's layer 0.
    const bool clear = model == ViewState::Clear || model == ViewState::GlFog;
    ViewState::Basis basis = s.basis;
    if (clear && basis == ViewState::Basis::Exact) basis = maps.has_runtime() ? ViewState::Basis::Runtime : ViewState::Basis::Rank1;
    const StackGpu& stack = basis == ViewState::Basis::Exact ? gpu.exact : basis == ViewState::Basis::Rank1 ? gpu.rank1 : gpu.runtime;
    const std::vector<float> weights = lighting_weights(basis, clear, T, rb);
    glUniform1i(glGetUniformLocation(program, "layers"), static_cast<int>(weights.size()));
    glUniform1fv(glGetUniformLocation(program, "weights"), static_cast<GLsizei>(weights.size()), weights.data());
    glUniform1i(glGetUniformLocation(program, "model"), model);
    const int count = static_cast<int>(maps.lobes.size());
    bind_array(program, "bg_maps", 0, stack.filters[0]);
    bind_array(program, "irr_maps", 1, stack.filters[1]);
    for (int i = 0; i < 4; ++i)  // absent lobes: any texture (never sampled; sphere_count excludes them)
        bind_array(program, ("spec_maps" + std::to_string(i)).c_str(), 2 + i, stack.filters[count == 0 ? 1 : 2 + std::min(i, count - 1)]);

    set_airlight_uniforms(program, maps, gpu, s, T, model, stack.filters[0]);

    // OpenGL fog: the fogged environment's mean radiance, attenuation by beta.
    float fog[3] = {0, 0, 0};
    const std::vector<float> fogged = clear ? lighting_weights(basis, false, T, rb) : weights;
    for (size_t i = 0; i < fogged.size(); ++i)
        for (int c = 0; c < 3; ++c) fog[c] += fogged[i] * stack.background_means[i][c];
    glUniform3fv(glGetUniformLocation(program, "fog_color"), 1, fog);
    glUniform1f(glGetUniformLocation(program, "glfog_beta"), std::isinf(s.env_distance) ? 0.0f : T / s.env_distance);
    const float spheres[5][4] = {{-4.4f, 0, 0, 1}, {-2.2f, 0, 0, 1}, {0, 0, 0, 1}, {2.2f, 0, 0, 1}, {4.4f, 0, 0, 1}};
    glUniform4fv(glGetUniformLocation(program, "spheres"), 5, &spheres[0][0]);
    glUniform1i(glGetUniformLocation(program, "sphere_count"), with_spheres ? 1 + count : 0);
    display.bind(program, 16);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

void draw_points(GLuint program, const DisplayTransform& display, PointGpu& gpu, const BrdfMaterial* brdf, const ViewState& s, float beta, int x0, int w,
                 int h, bool linear) {
    gpu.ensure(s.phong_n, s.hg_g);
    glViewport(x0, 0, w, h);
    glUseProgram(program);
    set_camera(program, s, static_cast<float>(w) / h, linear);
    bind(program, "air_table", 0, gpu.air);
    bind(program, "g0_table", 1, gpu.g0);
    bind(program, "gn_table", 2, gpu.gn);
    glUniform1f(glGetUniformLocation(program, "hg_g"), static_cast<float>(s.hg_g));
    // Its own unit, bound even when unused (g = 0 reads nothing).
    bind(program, "hg_table", 4, s.hg_g != 0.0 ? gpu.hg_tex : gpu.air);
    if (gpu.hg) glUniform2f(glGetUniformLocation(program, "hg_size"), gpu.hg->ny(), gpu.hg->nx());
    glUniform2f(glGetUniformLocation(program, "hg_tsv"), fogmap::HgGlowTable::kTsvScale, fogmap::HgGlowTable::kMaxTsv);
    glUniform2f(glGetUniformLocation(program, "air_size"), gpu.airlight->ny(), gpu.airlight->nx());
    glUniform2f(glGetUniformLocation(program, "g_size"), gpu.surface->ntheta(), gpu.surface->nt());
    glUniform1f(glGetUniformLocation(program, "g_tmax"), gpu.surface->tmax());
    const int n = std::min<int>(8, s.lights.size());
    glUniform1i(glGetUniformLocation(program, "light_count"), n);
    for (int i = 0; i < n; ++i) {
        glUniform3fv(glGetUniformLocation(program, ("light_pos[" + std::to_string(i) + "]").c_str()), 1, glm::value_ptr(s.lights[i].position));
        glUniform3fv(glGetUniformLocation(program, ("light_rgb[" + std::to_string(i) + "]").c_str()), 1, glm::value_ptr(s.lights[i].rgb));
    }
    glUniform1f(glGetUniformLocation(program, "beta"), beta);
    glUniform1i(glGetUniformLocation(program, "tabulated"), brdf ? 1 : 0);
    // Its own unit even when unused: two sampler types on one unit fail the draw.
    glUniform1i(glGetUniformLocation(program, "brdf_layers"), 3);
    if (brdf) {
        glActiveTexture(GL_TEXTURE3);
        glBindTexture(GL_TEXTURE_2D_ARRAY, gpu.brdf);
        glUniform1i(glGetUniformLocation(program, "brdf_theta_o_count"), brdf->theta_o_count);
        glUniform1i(glGetUniformLocation(program, "brdf_tsp_count"), static_cast<int>(brdf->tsp.size()));
        const std::vector<float> tsp(brdf->tsp.begin(), brdf->tsp.end());
        glUniform1fv(glGetUniformLocation(program, "brdf_tsp"), static_cast<GLsizei>(tsp.size()), tsp.data());
    }
    glUniform1f(glGetUniformLocation(program, "kd"), s.kd);
    glUniform1f(glGetUniformLocation(program, "ks"), s.ks);
    glUniform1f(glGetUniformLocation(program, "phong_n"), s.phong_n);
    const float spheres[3][4] = {{-2.5f, 1, 0, 1}, {0, 1, 0, 1}, {2.5f, 1, 0, 1}};
    glUniform4fv(glGetUniformLocation(program, "spheres"), 3, &spheres[0][0]);
    display.bind(program, 16);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

// GPU side of the scene mode: the mesh, with a clear-day and a fog radiance
// buffer (the latter rewritten when Tsv changes), one VAO for each.
struct SceneGpu {
    GLuint positions = 0, indices = 0, radiance[2] = {0, 0}, vao[2] = {0, 0};
    float fog_tsv = -1;
    GLsizei count = 0;
};

glm::mat4 view_projection(const ViewState& s, float aspect) {
    const glm::mat4 view = glm::lookAt(eye_of(s), s.target, glm::vec3(0, 1, 0));
    return glm::perspective(glm::radians(45.0f), aspect, 0.05f, 1000.0f) * view;
}

// Scene mode: the background (the environment program without spheres),
// then the mesh with its exit radiance, and for this model the airlight in
// front of it.
void draw_scene(GLuint env_program, GLuint mesh_program, const DisplayTransform& display, const EnvironmentMaps& maps, EnvironmentGpu& env, const Scene& scene,
                SceneGpu& gpu, const ViewState& s, int x0, int w, int h, int model, bool linear) {
    draw_environment(env_program, display, maps, env, s, x0, 0, w, h, model, linear, false);
    const float T = s.basis == ViewState::Basis::Exact ? static_cast<float>(maps.exact_tsv) : s.tsv;
    if (gpu.fog_tsv != T) {  // the fog lighting's exit radiance at this Tsv
        const std::vector<float> fog = vertex_radiance(scene, scene_lighting(scene, maps, T, false));
        glBindBuffer(GL_ARRAY_BUFFER, gpu.radiance[1]);
        glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(fog.size() * sizeof(float)), fog.data());
        gpu.fog_tsv = T;
    }
    glUseProgram(mesh_program);
    set_camera(mesh_program, s, static_cast<float>(w) / h, linear);
    const glm::mat4 vp = view_projection(s, static_cast<float>(w) / h);
    glUniformMatrix4fv(glGetUniformLocation(mesh_program, "view_proj"), 1, GL_FALSE, glm::value_ptr(vp));
    update_coefficients(maps, env, T);
    set_airlight_uniforms(mesh_program, maps, env, s, T, model, env.exact.filters[0] /* any array */);
    if (!maps.has_runtime()) bind_array(mesh_program, "air_maps", 6, 0);
    display.bind(mesh_program, 16);
    glEnable(GL_DEPTH_TEST);
    glBindVertexArray(gpu.vao[model == ViewState::Clear ? 0 : 1]);
    glDrawElements(GL_TRIANGLES, gpu.count, GL_UNSIGNED_INT, nullptr);
    glDisable(GL_DEPTH_TEST);
}

// GPU side of the engine mode: the chain and the irradiance as cube maps
// (every level; fogmap's faces are GL's, uploaded as they are), the DFG
// table as an RG texture.
struct EngineGpu {
    GLuint chain = 0, irradiance = 0, dfg = 0, runtime = 0;
};

// A bound cube texture's filtering as engines sample a chain: trilinear
// across its `levels`, clamped at face edges (seamless filtering is on).
void set_mip_chain_filtering(GLenum target, int levels) {
    glTexParameteri(target, GL_TEXTURE_BASE_LEVEL, 0);
    glTexParameteri(target, GL_TEXTURE_MAX_LEVEL, levels - 1);
    glTexParameteri(target, GL_TEXTURE_MIN_FILTER, levels > 1 ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
    glTexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) glTexParameteri(target, wrap, GL_CLAMP_TO_EDGE);
}

// The runtime chains as one cube map array: layer i, faces in GL's order, every level.
GLuint upload_cube_array(const std::vector<fogmap::Ktx2Texture>& chains) {
    const GLuint tex = new_texture(GL_TEXTURE_CUBE_MAP_ARRAY);
    const int levels = static_cast<int>(chains.front().levels.size()), layers = static_cast<int>(chains.size());
    for (int level = 0; level < levels; ++level) {
        const int size = std::max(1, chains.front().size >> level);
        std::vector<float> texels;
        for (const fogmap::Ktx2Texture& c : chains) texels.insert(texels.end(), c.levels[level].begin(), c.levels[level].end());
        glTexImage3D(GL_TEXTURE_CUBE_MAP_ARRAY, level, GL_RGBA32F, size, size, 6 * layers, 0, GL_RGBA, GL_FLOAT, texels.data());
    }
    set_mip_chain_filtering(GL_TEXTURE_CUBE_MAP_ARRAY, levels);
    return tex;
}

GLuint upload_cube(const fogmap::Ktx2Texture& cube) {
    const GLuint tex = new_texture(GL_TEXTURE_CUBE_MAP);
    const int levels = static_cast<int>(cube.levels.size());
    for (int level = 0; level < levels; ++level) {
        const int size = std::max(1, cube.size >> level);
        for (int f = 0; f < 6; ++f)
            glTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f, level, GL_RGBA32F, size, size, 0, GL_RGBA, GL_FLOAT,
                         cube.levels[level].data() + static_cast<size_t>(4) * f * size * size);
    }
    set_mip_chain_filtering(GL_TEXTURE_CUBE_MAP, levels);
    return tex;
}


void draw_engine(GLuint program, const DisplayTransform& display, const EngineMaps& maps, const EngineGpu& gpu, const ViewState& s, int w, int h, bool linear) {
    glViewport(0, 0, w, h);
    glUseProgram(program);
    set_camera(program, s, static_cast<float>(w) / h, linear);
    auto bind_cube = [&](const char* name, int unit, GLuint tex) {
        glActiveTexture(GL_TEXTURE0 + unit);
        glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
        glUniform1i(glGetUniformLocation(program, name), unit);
    };
    bind_cube("chain", 0, gpu.chain);
    bind_cube("irradiance_cube", 1, gpu.irradiance ? gpu.irradiance : gpu.chain);
    bind(program, "dfg", 2, gpu.dfg);
    // At another Tsv than ibl.ktx2's, through the runtime chains when the
    // folder has them: the weights once a frame, the SH9 combined likewise.
    const bool runtime = maps.runtime && gpu.runtime && std::abs(s.tsv - maps.tsv) > 1e-6;
    const std::vector<std::array<double, 3>> sh9 = sh9_at(maps, runtime ? s.tsv : -1.0);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_CUBE_MAP_ARRAY, gpu.runtime);
    glUniform1i(glGetUniformLocation(program, "runtime_chains"), 3);
    if (runtime) {
        const std::vector<double> w = maps.runtime->basis.background_weights(s.tsv);
        const std::vector<float> wf(w.begin(), w.end());
        glUniform1fv(glGetUniformLocation(program, "runtime_weights"), static_cast<GLsizei>(wf.size()), wf.data());
    }
    glUniform1i(glGetUniformLocation(program, "runtime_layers"), runtime ? static_cast<int>(maps.runtime->chains.size()) : 0);
    glUniform1f(glGetUniformLocation(program, "lod_scale"), static_cast<float>(maps.chain.levels.size() - 1));
    glUniform1i(glGetUniformLocation(program, "linear_mapping"), maps.mapping == fogmap::RoughnessMapping::Linear ? 1 : 0);
    glUniform1f(glGetUniformLocation(program, "roughness"), s.roughness);
    glUniform1i(glGetUniformLocation(program, "has_irradiance_cube"), maps.irradiance && !runtime ? 1 : 0);
    glUniform1i(glGetUniformLocation(program, "has_sh"), sh9.size() == 9 ? 1 : 0);
    if (sh9.size() == 9) {
        float sh[27];
        for (int i = 0; i < 9; ++i)
            for (int c = 0; c < 3; ++c) sh[3 * i + c] = static_cast<float>(sh9[i][c]);
        glUniform3fv(glGetUniformLocation(program, "sh"), 9, sh);
    }
    const float spheres[5][4] = {{-4.4f, 0, 0, 1}, {-2.2f, 0, 0, 1}, {0, 0, 0, 1}, {2.2f, 0, 0, 1}, {4.4f, 0, 0, 1}};
    glUniform4fv(glGetUniformLocation(program, "spheres"), 5, &spheres[0][0]);
    display.bind(program, 16);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

void delete_texture(GLuint& tex) {
    if (tex) glDeleteTextures(1, &tex);
    tex = 0;
}

}  // namespace

struct Renderer::Gpu {
    GLuint vao = 0, env_program = 0, point_program = 0, mesh_program = 0, engine_program = 0;
    SceneGpu scene;
    EngineGpu engine;
    EnvironmentGpu env{};
    PointGpu points;
};

Renderer::Renderer(const DisplayTransform& display, const EnvironmentMaps* maps, const BrdfMaterial* brdf, const Scene* scene, const EngineMaps* engine)
    : display_(display), maps_(maps), brdf_(brdf), scene_(scene), engine_(engine), gpu_(std::make_unique<Gpu>()) {
    if (brdf) {
        gpu_->points.brdf = upload_stack(brdf->layers);
    }
    glGenVertexArrays(1, &gpu_->vao);
    glBindVertexArray(gpu_->vao);
    gpu_->env_program = compile(display.glsl(), std::string(kAirlightInFront) + kEnvironmentFragment);
    gpu_->mesh_program = compile(display.glsl(), std::string(kAirlightInFront) + kMeshFragment, kMeshVertex);
    gpu_->point_program = compile(display.glsl(), kPointFragment);
    if (engine) {
        gpu_->engine_program = compile(display.glsl(), kEngineFragment);
        glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);  // as engines sample cube maps: filtered across face edges
        gpu_->engine.chain = upload_cube(engine->chain);
        if (engine->irradiance) gpu_->engine.irradiance = upload_cube(*engine->irradiance);
        gpu_->engine.dfg = upload_table(engine->dfg.levels.front(), engine->dfg.size, engine->dfg.size, GL_RG32F, GL_RG);
        if (engine->runtime && engine->runtime->chains.size() <= 16) gpu_->engine.runtime = upload_cube_array(engine->runtime->chains);
    }
    EnvironmentGpu& env = gpu_->env;
    if (maps) {
        std::vector<std::vector<fogmap::Image>> exact;  // one layer per filter
        for (const fogmap::Image& map : maps->exact) exact.push_back({map});
        env.exact.upload(exact);
        if (maps->has_rank1()) env.rank1.upload(maps->rank1);
    }
    maps_changed();
    if (scene && maps) {
        SceneGpu& g = gpu_->scene;
        std::vector<float> positions;
        for (const fogmap::Vec3& p : scene->mesh.positions) positions.insert(positions.end(), {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)});
        const std::vector<float> clear = vertex_radiance(*scene, scene_lighting(*scene, *maps, 0.0, true));
        glGenBuffers(1, &g.positions);
        glBindBuffer(GL_ARRAY_BUFFER, g.positions);
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(positions.size() * sizeof(float)), positions.data(), GL_STATIC_DRAW);
        glGenBuffers(2, g.radiance);
        for (int i = 0; i < 2; ++i) {
            glBindBuffer(GL_ARRAY_BUFFER, g.radiance[i]);
            glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(clear.size() * sizeof(float)), clear.data(), i == 0 ? GL_STATIC_DRAW : GL_DYNAMIC_DRAW);
        }
        glGenBuffers(1, &g.indices);
        glGenVertexArrays(2, g.vao);
        for (int i = 0; i < 2; ++i) {
            glBindVertexArray(g.vao[i]);
            glBindBuffer(GL_ARRAY_BUFFER, g.positions);
            glEnableVertexAttribArray(0);
            glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
            glBindBuffer(GL_ARRAY_BUFFER, g.radiance[i]);
            glEnableVertexAttribArray(1);
            glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
            glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices);
            if (i == 0)
                glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(scene->mesh.indices.size() * sizeof(uint32_t)), scene->mesh.indices.data(), GL_STATIC_DRAW);
        }
        g.count = static_cast<GLsizei>(scene->mesh.indices.size());
        glBindVertexArray(gpu_->vao);
    }
}

void Renderer::maps_changed() {
    EnvironmentGpu& env = gpu_->env;
    if (maps_ && maps_->has_runtime() && env.runtime.empty()) {
        env.runtime.upload(maps_->runtime);
        const fogmap::RuntimeBasis& rb = maps_->runtime_table->basis;
        env.coefficients = upload_table(std::vector<float>(static_cast<size_t>(rb.depth_columns + 1) * rb.rank, 0.0f), rb.depth_columns + 1, rb.rank);
        env.coefficients_tsv = -1;
    }
}

Renderer::~Renderer() {
    EnvironmentGpu& e = gpu_->env;
    for (StackGpu* stack : {&e.exact, &e.rank1, &e.runtime})
        for (GLuint& t : stack->filters) delete_texture(t);
    delete_texture(e.coefficients);
    for (GLuint* t : {&gpu_->points.air, &gpu_->points.g0, &gpu_->points.gn, &gpu_->points.brdf}) delete_texture(*t);
    for (GLuint* t : {&gpu_->engine.chain, &gpu_->engine.irradiance, &gpu_->engine.dfg, &gpu_->engine.runtime}) delete_texture(*t);
    if (gpu_->engine_program) glDeleteProgram(gpu_->engine_program);
    SceneGpu& g = gpu_->scene;
    if (g.positions) {
        glDeleteBuffers(1, &g.positions), glDeleteBuffers(2, g.radiance), glDeleteBuffers(1, &g.indices);
        glDeleteVertexArrays(2, g.vao);
    }
    glDeleteProgram(gpu_->mesh_program);
    glDeleteProgram(gpu_->env_program);
    glDeleteProgram(gpu_->point_program);
    glDeleteVertexArrays(1, &gpu_->vao);
}

void Renderer::render(const ViewState& s, int w, int h, bool linear) {
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (s.mode == ViewState::Mode::Engine && engine_) {
        draw_engine(gpu_->engine_program, display_, *engine_, gpu_->engine, s, w, h, linear);
        return;
    }
    if (s.mode == ViewState::Mode::Scene && maps_ && scene_) {
        const int models[2][3] = {{ViewState::Clear, ViewState::LightingOnly, ViewState::Paper}, {ViewState::Clear, ViewState::Clear, ViewState::Clear}};
        const int panels = s.split == ViewState::Split::None ? 1 : 3;
        for (int m = 0; m < panels; ++m) {
            const int model = panels == 1 ? s.model : models[0][m];
            draw_scene(gpu_->env_program, gpu_->mesh_program, display_, *maps_, gpu_->env, *scene_, gpu_->scene, s, m * w / panels,
                       (m + 1) * w / panels - m * w / panels, h, model, linear);
            glBindVertexArray(gpu_->vao);
        }
        return;
    }
    if (s.mode == ViewState::Mode::Points || !maps_) {
        if (s.split != ViewState::Split::None) {  // figure 14: the same scene without fog | in fog
            draw_points(gpu_->point_program, display_, gpu_->points, brdf_, s, 0.0f, 0, w / 2, h, linear);
            draw_points(gpu_->point_program, display_, gpu_->points, brdf_, s, s.beta, w / 2, w - w / 2, h, linear);
        } else {
            draw_points(gpu_->point_program, display_, gpu_->points, brdf_, s, s.beta, 0, w, h, linear);
        }
    } else if (s.split != ViewState::Split::None) {
        const int models[2][3] = {{ViewState::Clear, ViewState::GlFog, ViewState::Paper}, {ViewState::Clear, ViewState::LightingOnly, ViewState::Paper}};
        for (int m = 0; m < 3; ++m)
            draw_environment(gpu_->env_program, display_, *maps_, gpu_->env, s, m * w / 3, 0, (m + 1) * w / 3 - m * w / 3, h,
                             models[s.split == ViewState::Split::Depth][m], linear);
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
    glGenRenderbuffers(1, &depth_);  // scene mode draws a mesh
    glBindRenderbuffer(GL_RENDERBUFFER, depth_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        glDeleteTextures(1, &color_);
        glDeleteFramebuffers(1, &fbo_);
        throw std::runtime_error("float framebuffer incomplete");
    }
}

OffscreenTarget::~OffscreenTarget() {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteRenderbuffers(1, &depth_);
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
