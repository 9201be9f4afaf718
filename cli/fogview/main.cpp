// fogview: an OpenGL viewer for fogmap's maps and the paper's point-light
// model. This file is the application: options (options.h) in, a window and
// its event loop, the panel; the drawing is renderer.h's.
#include <epoxy/gl.h>
// epoxy first: it must define the GL API before GLFW looks for it.
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <glm/gtc/type_ptr.hpp>
#include <iostream>
#include <memory>
#include <optional>

#include "../exit_codes.h"
#include "core/error.h"
#include "display_transform.h"
#include "environment.h"
#include "fogmap_version.h"
#include "io/output_safety.h"
#include "options.h"
#include "renderer.h"

namespace fs = std::filesystem;
using fogmap::Error;
using namespace fogmap::cli;

namespace fogview {
namespace {

constexpr int kExitNoOpenGL = 6;

// GLFW and its window, released on every path out (an exception included).
class GlfwWindow {
public:
    GlfwWindow(int width, int height, bool visible) {
        if (!glfwInit()) throw NoOpenGL("cannot initialise GLFW (no display? run under xvfb-run for headless use)");
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 1);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
        window_ = glfwCreateWindow(width, height, "fogview", nullptr, nullptr);
        if (!window_) {
            glfwTerminate();
            throw NoOpenGL("cannot create an OpenGL 4.1 core context");
        }
        glfwMakeContextCurrent(window_);
    }
    ~GlfwWindow() {
        glfwDestroyWindow(window_);
        glfwTerminate();
    }
    GlfwWindow(const GlfwWindow&) = delete;
    GlfwWindow& operator=(const GlfwWindow&) = delete;
    GLFWwindow* get() const { return window_; }

    struct NoOpenGL : std::runtime_error {
        using std::runtime_error::runtime_error;
    };

private:
    GLFWwindow* window_ = nullptr;
};

// fogview's work folder for an input map it convolves itself: removed when
// fogview ends, whatever the path out, an interrupt included.
struct WorkFolder {
    fs::path path;
    fogmap::RemoveOnInterrupt on_interrupt;
    explicit WorkFolder(fs::path p) : path(std::move(p)), on_interrupt(path) {}
    ~WorkFolder() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    WorkFolder(const WorkFolder&) = delete;
    WorkFolder& operator=(const WorkFolder&) = delete;
};

// Dear ImGui on a GLFW window, shut down on every path out.
class ImGuiSession {
public:
    explicit ImGuiSession(GLFWwindow* window) {
        IMGUI_CHECKVERSION();
        ImGui::CreateContext();
        ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini left in the working folder
        ImGui_ImplGlfw_InitForOpenGL(window, true);
        ImGui_ImplOpenGL3_Init("#version 410 core");
    }
    ~ImGuiSession() {
        ImGui_ImplOpenGL3_Shutdown();
        ImGui_ImplGlfw_Shutdown();
        ImGui::DestroyContext();
    }
    ImGuiSession(const ImGuiSession&) = delete;
    ImGuiSession& operator=(const ImGuiSession&) = delete;
};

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

// One frame offscreen (after --time-frames timed ones) into --screenshot.
void take_screenshot(Renderer& renderer, const ViewerOptions& o, const ViewState& s) {
    const OffscreenTarget target(o.width, o.height);
    const bool linear = fs::path(o.screenshot).extension() == ".exr";
    if (o.time_frames) {
        std::vector<double> ms;
        for (int i = 0; i < *o.time_frames; ++i) {
            const auto t0 = std::chrono::steady_clock::now();
            renderer.render(s, o.width, o.height, linear);
            glFinish();
            ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        }
        std::sort(ms.begin(), ms.end());
        std::printf("fogview: %d frames at %dx%d: median %.2f ms (%.1f fps), min %.2f ms, max %.2f ms; renderer %s\n", *o.time_frames, o.width, o.height,
                    ms[ms.size() / 2], 1000.0 / ms[ms.size() / 2], ms.front(), ms.back(), reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
    }
    renderer.render(s, o.width, o.height, linear);
    glFinish();
    write_screenshot(o.screenshot, o.width, o.height, linear);
}

// The window's event loop: keys, mouse, the panel, a frame per refresh.
void interact(GLFWwindow* window, Renderer& renderer, const EnvironmentMaps* maps, const DisplayTransform& display, ViewState& s) {
    // What the callbacks saw since the last frame, reached through the
    // window's user pointer. Our callbacks go in before ImGui's, which chain to them.
    struct Input {
        std::vector<int> pressed_keys;
        float scroll = 0;
    } input;
    glfwSetWindowUserPointer(window, &input);
    glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
        if (action == GLFW_PRESS) static_cast<Input*>(glfwGetWindowUserPointer(w))->pressed_keys.push_back(key);
    });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) { static_cast<Input*>(glfwGetWindowUserPointer(w))->scroll += static_cast<float>(dy); });
    std::vector<int>& pressed_keys = input.pressed_keys;
    float& scroll = input.scroll;
    const ImGuiSession imgui(window);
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
        panel(s, maps, display.description(), frame_ms);
        int fw, fh;
        glfwGetFramebufferSize(window, &fw, &fh);
        if (fw > 0 && fh > 0) renderer.render(s, fw, fh, false);
        ImGui::Render();
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        glfwSwapBuffers(window);
        const double now = glfwGetTime();
        frame_ms = 0.9 * frame_ms + 0.1 * 1000.0 * (now - last);
        last = now;
    }
}

int run(const std::vector<std::string>& argv) {
    const ViewerOptions o = parse_viewer_options(argv);
    if (o.help) return std::cout << viewer_help(), kExitOk;
    if (o.version) return std::cout << "fogview " << FOGMAP_VERSION << "\n", kExitOk;
    ViewState s = o.state;

    // Environment maps: an output folder, or an input map convolved now.
    std::unique_ptr<EnvironmentMaps> maps;
    std::optional<WorkFolder> work;
    if (!o.source.empty()) {
        const std::string& source = o.source;
        if (fs::is_directory(source)) {
            maps = std::make_unique<EnvironmentMaps>(load_output_folder(source));
        } else {
            fogmap::remove_stale_partials(fs::temp_directory_path(), "fogview-");  // left by fogviews that were killed
            work.emplace(fs::temp_directory_path() / ("fogview-" + std::to_string(getpid())));
            maps = std::make_unique<EnvironmentMaps>(convolve_and_load(source, o.tsv.value_or(0.5), work->path.string(), isatty(STDERR_FILENO)));
        }
        s.tsv = static_cast<float>(maps->exact_tsv);
    }
    if (auto v = o.tsv) {
        if (maps && !maps->has_basis && std::abs(*v - maps->exact_tsv) > 1e-6)
            fogmap::throw_invalid("--tsv: this folder has no basis/ maps, so it shows only Tsv = " + std::to_string(maps->exact_tsv));
        s.tsv = static_cast<float>(*v);
    }
    if ((s.split || s.model != 2) && maps && !maps->has_basis) fogmap::throw_invalid("--split and --model need the basis/ maps (fogmap convolve --outputs ...,basis)");

    try {
        const GlfwWindow window(o.width, o.height, o.screenshot.empty());
        glfwSwapInterval(o.screenshot.empty() ? 1 : 0);
        const DisplayTransform display(o.ocio_config, o.display, o.view);
        Renderer renderer(display, maps.get());
        if (!o.screenshot.empty()) take_screenshot(renderer, o, s);
        else interact(window.get(), renderer, maps.get(), display, s);
    } catch (const GlfwWindow::NoOpenGL& e) {
        std::cerr << "fogview: " << e.what() << "\n";
        return kExitNoOpenGL;
    }
    return kExitOk;
}

}  // namespace
}  // namespace fogview

int main(int argc, char** argv) {
    // Before any thread: Ctrl-C and SIGTERM remove fogview's work folder, exit 130 / 143.
    fogmap::install_interrupt_cleanup("fogview");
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
