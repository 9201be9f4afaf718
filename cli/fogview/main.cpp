// fogview: an OpenGL viewer for fogmap's maps and the paper's point-light model.
#include <epoxy/gl.h>
// epoxy first: it must define the GL API before GLFW looks for it.
#include <GLFW/glfw3.h>
#include <OpenImageIO/imageio.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <iostream>
#include <memory>
#include <sstream>

#include "../args.h"
#include "../exit_codes.h"
#include "core/airlight.h"
#include "core/error.h"
#include "core/surface.h"
#include "display_transform.h"
#include "environment.h"
#include "fogmap_version.h"
#include "shaders.h"

namespace fs = std::filesystem;
using fogmap::Error;
using namespace fogmap::cli;

namespace fogview {
namespace {

constexpr int kExitNoOpenGL = 6;

struct Light {
    glm::vec3 position, rgb;
};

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

const std::vector<OptionSpec>& options() {
    static const std::vector<OptionSpec> spec = {
        {"mode", "env|points", "environment maps (default) or the point-light model"},
        {"tsv", "T", "environment mode: optical thickness (default: fogged.exr's; 0.5 for an input map)"},
        {"model", "NAME", "environment mode: clear, glfog or paper (default)"},
        {"split", "", "environment mode: clear day | OpenGL fog | this model side by side"},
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
        {"screenshot", "FILE", "render one frame offscreen to FILE (.png display-referred, .exr scene-linear) and exit"},
        {"size", "WxH", "window or screenshot size (default 1280x720)"},
        {"time-frames", "N", "with --screenshot: render N frames first and print the median frame time"},
        {"help", "", "show this help", "h"},
        {"version", "", "print the version"},
    };
    return spec;
}

std::string help() {
    return "usage: fogview [OUTDIR | INPUT.exr] [--mode env|points] [--tsv T] [--screenshot FILE --size WxH] ...\n\n"
           "Shows fogmap's maps on a row of spheres (white diffuse, Phong, near-mirror) in front of the\n"
           "fogged environment, or renders the paper's point-light model (glows and surface radiance).\n"
           "Given an input map instead of a fogmap output folder, it runs the convolve pipeline first.\n\n"
           "options:\n" + format_options(options()) +
           "\nkeys: 1 environment, 2 points, S split view, +/- exposure, [ ] Tsv, R reset camera, Esc quit;\n"
           "mouse: drag to orbit, wheel to zoom.\n";
}

std::vector<float> parse_floats(const std::string& flag, const std::string& text, char sep = ',') {
    std::vector<float> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, sep)) v.push_back(static_cast<float>(parse_number(flag, item)));
    return v;
}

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
    const fs::path target(path), temp = target.parent_path() / ("." + target.filename().string() + ".tmp" + target.extension().string());
    if (linear) {
        // fogmap's write_exr sets envmap=latlong, which a screenshot is not; use OIIO.
        auto out = OIIO::ImageOutput::create(temp.string());
        OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::FLOAT);
        spec.attribute("compression", "zip");
        if (!out || !out->open(temp.string(), spec) || !out->write_image(OIIO::TypeDesc::FLOAT, image.rgb.data()) || !out->close())
            throw Error(Error::Kind::OutputFailure, path + ": cannot write the screenshot");
    } else {
        std::vector<unsigned char> bytes(image.rgb.size());
        for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<unsigned char>(std::lround(255 * std::clamp(image.rgb[i], 0.0f, 1.0f)));
        auto out = OIIO::ImageOutput::create(temp.string());
        OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
        if (!out || !out->open(temp.string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, bytes.data()) || !out->close())
            throw Error(Error::Kind::OutputFailure, path + ": cannot write the screenshot");
    }
    std::error_code ec;
    fs::rename(temp, target, ec);
    if (ec) throw Error(Error::Kind::OutputFailure, path + ": " + ec.message());
}

std::vector<Light> default_lights() {
    return {{{-4.0f, 2.5f, 2.5f}, {30, 24, 16}}, {{3.5f, 3.0f, -2.0f}, {16, 22, 30}}, {{0.0f, 4.0f, -5.0f}, {25, 25, 25}}, {{1.5f, 1.2f, 3.0f}, {30, 18, 10}}};
}

void panel(ViewState& s, const EnvironmentMaps* maps, const std::string& display_name, double frame_ms) {
    ImGui::Begin("fogview");
    ImGui::Text("frame %.2f ms (%.0f fps)", frame_ms, 1000.0 / std::max(frame_ms, 1e-3));
    int mode = s.mode == ViewState::Mode::Environment ? 0 : 1;
    if (maps) {
        ImGui::RadioButton("environment (1)", &mode, 0);
        ImGui::SameLine();
    }
    ImGui::RadioButton("point lights (2)", &mode, 1);
    s.mode = mode == 0 && maps ? ViewState::Mode::Environment : ViewState::Mode::Points;
    ImGui::SliderFloat("exposure (+/-)", &s.exposure, 0.01f, 16.0f, "%.3f", ImGuiSliderFlags_Logarithmic);
    ImGui::TextUnformatted(display_name.c_str());
    if (s.mode == ViewState::Mode::Environment && maps) {
        if (maps->has_basis) {
            ImGui::SliderFloat("Tsv ([ ])", &s.tsv, 0.0f, 10.0f, "%.3f", ImGuiSliderFlags_Logarithmic);
            if (std::abs(s.tsv - maps->exact_tsv) < 1e-4)
                ImGui::Checkbox("exact PSF (fogged.exr); off: factored basis", &s.show_exact);
            else if (ImGui::Button("snap to the exact PSF's Tsv")) s.tsv = static_cast<float>(maps->exact_tsv);
            ImGui::Checkbox("split: clear | OpenGL fog | this model (S)", &s.split);
            if (!s.split) ImGui::Combo("model", &s.model, "clear day\0OpenGL exponential fog\0this model (Sun et al.)\0");
        } else {
            ImGui::Text("Tsv %.3f (%s PSF). For a live Tsv slider and the", maps->exact_tsv, maps->psf.c_str());
            ImGui::Text("clear-day comparison run fogmap convolve --outputs ...,basis");
        }
    } else {
        ImGui::SliderFloat("beta", &s.beta, 0.0f, 1.0f, "%.3f", ImGuiSliderFlags_Logarithmic);
        ImGui::SliderFloat("kd", &s.kd, 0.0f, 1.0f);
        ImGui::SliderFloat("ks", &s.ks, 0.0f, 1.0f);
        ImGui::SliderFloat("Phong n (rebuilds Gn)", &s.phong_n, 1.0f, 200.0f, "%.0f", ImGuiSliderFlags_Logarithmic);
        for (size_t i = 0; i < s.lights.size(); ++i) {
            ImGui::PushID(static_cast<int>(i));
            ImGui::DragFloat3("position", glm::value_ptr(s.lights[i].position), 0.05f);
            ImGui::ColorEdit3("intensity", glm::value_ptr(s.lights[i].rgb), ImGuiColorEditFlags_HDR | ImGuiColorEditFlags_Float);
            ImGui::PopID();
        }
        if (s.lights.size() < 8 && ImGui::Button("add light")) s.lights.push_back({{0, 2, 2}, {20, 20, 20}});
    }
    ImGui::Separator();
    ImGui::TextUnformatted("drag: orbit, wheel: zoom, R: reset camera, Esc: quit");
    ImGui::End();
}

int run(const std::vector<std::string>& argv) {
    const ParsedArgs a = parse_args(argv, options());
    if (a.has("help")) return std::cout << help(), kExitOk;
    if (a.has("version")) return std::cout << "fogview " << FOGMAP_VERSION << "\n", kExitOk;
    if (a.positional().size() > 1) throw fogmap::Error(Error::Kind::InvalidArgument, "give one OUTDIR or INPUT map");

    ViewState s;
    s.lights = default_lights();
    const std::string mode = a.value("mode").value_or(a.positional().empty() ? "points" : "env");
    if (mode == "points") s.mode = ViewState::Mode::Points, s.yaw = 20, s.pitch = 20, s.distance = 14, s.target = {0, 1, 0};
    else if (mode != "env") fogmap::throw_invalid("--mode: expected env or points, got '" + mode + "'");
    if (s.mode == ViewState::Mode::Environment && a.positional().empty()) fogmap::throw_invalid("environment mode needs an OUTDIR or INPUT map");
    if (auto v = a.value("model")) {
        if (*v == "clear") s.model = 0;
        else if (*v == "glfog") s.model = 1;
        else if (*v == "paper") s.model = 2;
        else fogmap::throw_invalid("--model: expected clear, glfog or paper, got '" + *v + "'");
    }
    s.split = a.has("split");
    if (auto v = a.number("exposure")) {
        if (!(*v > 0) || !std::isfinite(*v)) fogmap::throw_invalid("--exposure must be > 0");
        s.exposure = static_cast<float>(*v);
    }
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
    if (auto v = a.value("lights")) {
        s.lights.clear();
        std::stringstream ss(*v);
        std::string item;
        while (std::getline(ss, item, ';')) {
            auto c = parse_floats("--lights", item);
            if (c.size() != 4 || !(c[3] >= 0)) fogmap::throw_invalid("--lights: expected X,Y,Z,I;... with I >= 0");
            s.lights.push_back({{c[0], c[1], c[2]}, {c[3], c[3], c[3]}});
        }
        if (s.lights.empty() || s.lights.size() > 8) fogmap::throw_invalid("--lights: give 1 to 8 lights");
    }
    int width = 1280, height = 720;
    if (auto v = a.value("size")) {
        if (std::sscanf(v->c_str(), "%dx%d", &width, &height) != 2 || width < 1 || height < 1 || width > 16384 || height > 16384)
            fogmap::throw_invalid("--size: expected WxH, got '" + *v + "'");
    }
    const std::string screenshot = a.value("screenshot").value_or("");
    if (!screenshot.empty()) {
        const std::string ext = fs::path(screenshot).extension().string();
        if (ext != ".png" && ext != ".exr") fogmap::throw_invalid("--screenshot: FILE must end in .png or .exr");
    }

    // Environment maps: an output folder, or an input map convolved now.
    std::unique_ptr<EnvironmentMaps> maps;
    std::string work_dir;
    if (!a.positional().empty()) {
        const std::string source = a.positional()[0];
        if (fs::is_directory(source)) {
            maps = std::make_unique<EnvironmentMaps>(load_output_folder(source));
        } else {
            work_dir = (fs::temp_directory_path() / ("fogview-" + std::to_string(getpid()))).string();
            const double tsv = a.number("tsv").value_or(0.5);
            if (!(tsv >= 0) || !std::isfinite(tsv)) fogmap::throw_invalid("--tsv must be finite and >= 0");
            try {
                maps = std::make_unique<EnvironmentMaps>(convolve_and_load(source, tsv, work_dir, isatty(STDERR_FILENO)));
            } catch (...) {
                std::error_code ec;
                fs::remove_all(work_dir, ec);
                throw;
            }
        }
        s.tsv = static_cast<float>(maps->exact_tsv);
    }
    struct Cleanup {
        std::string dir;
        ~Cleanup() {
            std::error_code ec;
            if (!dir.empty()) fs::remove_all(dir, ec);
        }
    } cleanup{work_dir};
    if (auto v = a.number("tsv")) {
        if (!(*v >= 0) || !std::isfinite(*v)) fogmap::throw_invalid("--tsv must be finite and >= 0");
        if (maps && !maps->has_basis && std::abs(*v - maps->exact_tsv) > 1e-6)
            fogmap::throw_invalid("--tsv: this folder has no basis/ maps, so it shows only Tsv = " + std::to_string(maps->exact_tsv));
        s.tsv = static_cast<float>(*v);
    }
    if ((s.split || s.model != 2) && maps && !maps->has_basis) fogmap::throw_invalid("--split and --model need the basis/ maps (fogmap convolve --outputs ...,basis)");

    // OpenGL 4.1 core; a hidden window for screenshots.
    if (!glfwInit()) {
        std::cerr << "fogview: cannot initialise GLFW (no display? run under xvfb-run for headless use)\n";
        return kExitNoOpenGL;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 1);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    if (!screenshot.empty()) glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
    GLFWwindow* window = glfwCreateWindow(width, height, "fogview", nullptr, nullptr);
    if (!window) {
        std::cerr << "fogview: cannot create an OpenGL 4.1 core context\n";
        glfwTerminate();
        return kExitNoOpenGL;
    }
    glfwMakeContextCurrent(window);
    glfwSwapInterval(screenshot.empty() ? 1 : 0);
    GLuint vao;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    const DisplayTransform display(a.value("ocio-config").value_or(""), a.value("display").value_or(""), a.value("view").value_or(""));
    const GLuint env_program = compile(display.glsl(), kEnvironmentFragment), point_program = compile(display.glsl(), kPointFragment);

    EnvironmentGpu env{};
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
    PointGpu points;

    auto render = [&](int w, int h, bool linear) {
        glClearColor(0, 0, 0, 1);
        glClear(GL_COLOR_BUFFER_BIT);
        if (s.mode == ViewState::Mode::Points || !maps) {
            draw_points(point_program, display, points, s, w, h, linear);
        } else if (s.split) {
            for (int m = 0; m < 3; ++m) draw_environment(env_program, display, *maps, env, s, m * w / 3, 0, (m + 1) * w / 3 - m * w / 3, h, m, linear);
        } else {
            draw_environment(env_program, display, *maps, env, s, 0, 0, w, h, s.model, linear);
        }
    };

    if (!screenshot.empty()) {
        // Offscreen: a float framebuffer at --size.
        GLuint fbo, color;
        glGenFramebuffers(1, &fbo);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glGenTextures(1, &color);
        glBindTexture(GL_TEXTURE_2D, color);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, width, height, 0, GL_RGBA, GL_FLOAT, nullptr);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color, 0);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw std::runtime_error("float framebuffer incomplete");
        const bool linear = fs::path(screenshot).extension() == ".exr";
        if (auto frames = a.integer("time-frames")) {
            if (*frames < 1 || *frames > 100000) fogmap::throw_invalid("--time-frames must lie in [1, 100000]");
            std::vector<double> ms;
            for (int i = 0; i < *frames; ++i) {
                const auto t0 = std::chrono::steady_clock::now();
                render(width, height, linear);
                glFinish();
                ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            }
            std::sort(ms.begin(), ms.end());
            std::printf("fogview: %d frames at %dx%d: median %.2f ms (%.1f fps), min %.2f ms, max %.2f ms; renderer %s\n", *frames, width, height,
                        ms[ms.size() / 2], 1000.0 / ms[ms.size() / 2], ms.front(), ms.back(), reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
        }
        render(width, height, linear);
        glFinish();
        write_screenshot(screenshot, width, height, linear);
        glfwDestroyWindow(window);
        glfwTerminate();
        return kExitOk;
    }

    // Our callbacks go in before ImGui's, which chain to them.
    static std::vector<int> pressed_keys;
    glfwSetKeyCallback(window, [](GLFWwindow*, int key, int, int action, int) {
        if (action == GLFW_PRESS) pressed_keys.push_back(key);
    });
    static float scroll = 0;
    glfwSetScrollCallback(window, [](GLFWwindow*, double, double dy) { scroll += static_cast<float>(dy); });
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini left in the working folder
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 410 core");
    const ViewState initial = s;
    double last = glfwGetTime(), frame_ms = 0;
    double drag_x = 0, drag_y = 0;
    bool dragging = false;
    while (!glfwWindowShouldClose(window)) {
        glfwPollEvents();
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        ImGuiIO& io = ImGui::GetIO();
        for (int key : pressed_keys) {
            if (io.WantCaptureKeyboard) break;
            if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(window, 1);
            if (key == GLFW_KEY_1 && maps) s.mode = ViewState::Mode::Environment;
            if (key == GLFW_KEY_2) s.mode = ViewState::Mode::Points;
            if (key == GLFW_KEY_S && maps && maps->has_basis) s.split = !s.split;
            if (key == GLFW_KEY_EQUAL || key == GLFW_KEY_KP_ADD) s.exposure *= 1.25f;
            if (key == GLFW_KEY_MINUS || key == GLFW_KEY_KP_SUBTRACT) s.exposure /= 1.25f;
            if (key == GLFW_KEY_RIGHT_BRACKET && maps && maps->has_basis) s.tsv = std::min(10.0f, s.tsv * 1.1f + 0.01f);
            if (key == GLFW_KEY_LEFT_BRACKET && maps && maps->has_basis) s.tsv = std::max(0.0f, s.tsv / 1.1f - 0.01f);
            if (key == GLFW_KEY_R) s.yaw = initial.yaw, s.pitch = initial.pitch, s.distance = initial.distance, s.target = initial.target;
        }
        pressed_keys.clear();
        if (!io.WantCaptureMouse) {
            double mx, my;
            glfwGetCursorPos(window, &mx, &my);
            if (glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) {
                if (dragging) s.yaw -= 0.3f * static_cast<float>(mx - drag_x), s.pitch = std::clamp(s.pitch + 0.3f * static_cast<float>(my - drag_y), -89.0f, 89.0f);
                dragging = true;
            } else {
                dragging = false;
            }
            drag_x = mx, drag_y = my;
            if (scroll != 0) s.distance = std::clamp(s.distance * std::pow(0.9f, scroll), 1.5f, 200.0f);
        }
        scroll = 0;
        panel(s, maps.get(), display.description(), frame_ms);
        int fw, fh;
        glfwGetFramebufferSize(window, &fw, &fh);
        if (fw > 0 && fh > 0) render(fw, fh, false);
        ImGui::Render();
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        glfwSwapBuffers(window);
        const double now = glfwGetTime();
        frame_ms = 0.9 * frame_ms + 0.1 * 1000.0 * (now - last);
        last = now;
    }
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window);
    glfwTerminate();
    return kExitOk;
}

}  // namespace
}  // namespace fogview

int main(int argc, char** argv) {
    try {
        return fogview::run(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const fogmap::Error& e) {
        std::cerr << "fogview: " << e.what() << "\n";
        return exit_code_for(e.kind());
    } catch (const std::exception& e) {
        std::cerr << "fogview: " << e.what() << "\n";
        return kExitInternal;
    }
}
