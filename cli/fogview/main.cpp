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
#include <atomic>
#include <future>

#include "../exit_codes.h"
#include "core/error.h"
#include "display_transform.h"
#include "engine_maps.h"
#include "environment.h"
#include "fogmap_version.h"
#include "io/output_safety.h"
#include "options.h"
#include "renderer.h"
#include "scene.h"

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
// When the process started (static initialisation, after dynamic loading):
// --time-frames measures the first frame from it.
const auto kProcessStart = std::chrono::steady_clock::now();

// The run-time basis of an input map, made after the first frame on a
// thread of its own; cancelled (and waited for) when the viewer closes.
struct PendingRuntime {
    std::atomic<bool> cancelled{false};
    std::future<RuntimeMaps> maps;
    bool user_chose_basis = false;  // --basis given: keep it when the basis arrives
    ~PendingRuntime() {
        cancelled = true;
        if (maps.valid()) maps.wait();
    }
};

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

// An input map's medium as shown (fogview convolves it again when the
// environment panel's g or all-orders control changes).
struct MediumControl {
    double g = 0.0;
    bool all = false;
    bool busy = false;
};

// Environment mode's controls: the basis, Tsv, the environment's distance
// (the objects' depth in fog), the model or split view.
void environment_panel(ViewState& s, const EnvironmentMaps& maps, bool runtime_pending, const MediumControl* medium) {
    if (medium) {
        // An input map: the medium it is convolved with, convolved again on release.
        float g = static_cast<float>(s.hg_g);
        ImGui::SliderFloat("phase g (HG)", &g, -0.9f, 0.95f, "%.2f");
        if (ImGui::IsItemDeactivatedAfterEdit()) s.hg_g = std::abs(g) < 1e-3f ? 0.0 : static_cast<double>(g);
        ImGui::Checkbox("all scattering orders", &s.all_orders);
        if (medium->busy) ImGui::TextColored(ImVec4(0.6f, 0.8f, 1, 1), "convolving with g %.2f, %s ...", s.hg_g, s.all_orders ? "all orders" : "single scattering");
        else ImGui::TextDisabled("shown: g %.2f, %s", medium->g, medium->all ? "all orders (single + higher, fog out to the environment)" : "single scattering");
    }
    if (runtime_pending && !maps.has_runtime())
        ImGui::TextColored(ImVec4(0.6f, 0.8f, 1, 1), "making the run-time basis: any Tsv and the airlight in front when it is ready");
    using Basis = ViewState::Basis;
    int basis = static_cast<int>(s.basis);
    if (maps.has_runtime()) {
        const fogmap::RuntimeBasis& rb = maps.runtime_table->basis;
        ImGui::RadioButton("run-time basis (B)", &basis, 0);
        ImGui::SameLine();
        ImGui::TextDisabled("rank %d, max error %.1e of the bound", rb.rank, rb.max_error);
        // The medium its maps hold (runtime.json's hg_g; fogview --phase for an input map).
        if (rb.options.hg_g == 0.0) ImGui::TextDisabled("phase: isotropic (the paper's)");
        else ImGui::TextDisabled("phase: Henyey-Greenstein, g = %.3g", rb.options.hg_g);
    }
    if (maps.has_rank1()) {
        ImGui::RadioButton("rank-1 NPSF basis", &basis, 1);
        if (maps.has_runtime()) {
            ImGui::SameLine();
            ImGui::TextDisabled("the paper's eq. 22: max error %.2f of the bound", maps.runtime_table->basis.rank1_npsf_error);
        }
    }
    ImGui::RadioButton("exact maps", &basis, 2);
    ImGui::SameLine();
    ImGui::TextDisabled("fogged.exr: Tsv %.3f only (%s PSF)", maps.exact_tsv, maps.psf.c_str());
    if (static_cast<Basis>(basis) != s.basis) {
        s.basis = static_cast<Basis>(basis);
        if (s.basis == Basis::Exact) s.tsv = static_cast<float>(maps.exact_tsv);
    }
    if (s.basis == Basis::Exact) {
        ImGui::Text("Tsv %.3f", maps.exact_tsv);
    } else {
        ImGui::SliderFloat("Tsv ([ ])", &s.tsv, 0.0f, 20.0f, "%.3f", ImGuiSliderFlags_Logarithmic);
        if (maps.has_runtime()) {
            const fogmap::RuntimeBasisOptions& r = maps.runtime_table->basis.options;
            if (s.tsv < r.tsv_min || s.tsv > r.tsv_max)
                ImGui::TextColored(ImVec4(1, 0.6f, 0.2f, 1), "outside the basis's Tsv range %.3g-%.3g: not within the tolerance", r.tsv_min, r.tsv_max);
        }
    }
    if (maps.has_runtime()) {
        bool at_viewer = std::isinf(s.env_distance);
        if (ImGui::Checkbox("objects at the viewer (Tvp = 0)", &at_viewer)) s.env_distance = at_viewer ? INFINITY : 25.0f;
        if (!at_viewer) {
            ImGui::SliderFloat("environment distance (, .)", &s.env_distance, 1.0f, 1000.0f, "%.1f", ImGuiSliderFlags_Logarithmic);
            ImGui::Text("beta %.4f per unit; Tvp at the camera's target %.3f", s.tsv / s.env_distance, s.tsv * s.distance / s.env_distance);
        }
    } else {
        ImGui::TextDisabled("airlight in front of objects: run fogmap convolve --outputs ...,runtime");
    }
    if (maps.has_clear_day()) {
        int split = static_cast<int>(s.split);
        ImGui::RadioButton("one model", &split, 0);
        ImGui::SameLine();
        ImGui::RadioButton("clear | OpenGL fog | this (S)", &split, 1);
        if (maps.has_runtime()) {
            ImGui::SameLine();
            ImGui::RadioButton("figure 16 (D)", &split, 2);
        }
        s.split = static_cast<ViewState::Split>(split);
        if (s.split == ViewState::Split::None)
            ImGui::Combo("model", &s.model, "clear day\0OpenGL exponential fog\0this model: fog lighting and airlight in front\0fog lighting only\0");
        else if (s.split == ViewState::Split::Depth)
            ImGui::TextDisabled("clear | fog lighting only | fog lighting and airlight in front");
    } else {
        ImGui::TextDisabled("for a live Tsv and the clear-day view: fogmap convolve --outputs ...,runtime");
    }
}

// Engine mode's controls: the roughness of the specular spheres, and what the files hold.
void engine_panel(ViewState& s, const EngineMaps& engine) {
    ImGui::SliderFloat("roughness", &s.roughness, 0.0f, 1.0f, "%.3f");
    if (engine.runtime) {
        ImGui::SliderFloat("Tsv ([ ])", &s.tsv, 0.0f, static_cast<float>(engine.runtime->basis.options.tsv_max), "%.3f", ImGuiSliderFlags_Logarithmic);
        ImGui::TextDisabled("the chain at Tsv from ibl_runtime/: %d chains", static_cast<int>(engine.runtime->chains.size()));
    } else {
        ImGui::TextDisabled("Tsv %.3g only (for any Tsv: fogmap convolve --outputs ...,ibl-runtime)", engine.tsv);
    }
    ImGui::Text("mip level %.2f of %d (%s mapping), Tsv %.3g", roughness_lod(engine, s.roughness), static_cast<int>(engine.chain.levels.size()) - 1,
                fogmap::to_string(engine.mapping), engine.tsv);
    ImGui::TextDisabled("spheres: E/pi (irradiance cube) | E/pi (SH9) | metal F0 = 1 | the chain alone | dielectric F0 = 0.04");
    ImGui::TextDisabled("specular = chain(reflect, lod(r)) (F0 A + B), (A, B) = dfg.ktx2(n.v, r)");
}

void panel(ViewState& s, const EnvironmentMaps* maps, const EngineMaps* engine, bool has_scene, bool runtime_pending, const std::string& display_name,
           double frame_ms, const MediumControl* medium) {
    ImGui::Begin("fogview");
    ImGui::Text("frame %.2f ms (%.0f fps)", frame_ms, 1000.0 / std::max(frame_ms, 1e-3));
    int mode = static_cast<int>(s.mode);
    if (maps) {
        ImGui::RadioButton("environment (1)", &mode, 0);
        ImGui::SameLine();
    }
    ImGui::RadioButton("point lights (2)", &mode, 1);
    if (maps && has_scene) {
        ImGui::SameLine();
        ImGui::RadioButton("scene (3)", &mode, 2);
    }
    if (engine) {
        ImGui::SameLine();
        ImGui::RadioButton("engine (4)", &mode, 3);
    }
    s.mode = static_cast<ViewState::Mode>(mode);
    ImGui::SliderFloat("exposure (+/-)", &s.exposure, 0.01f, 16.0f, "%.3f", ImGuiSliderFlags_Logarithmic);
    ImGui::TextUnformatted(display_name.c_str());
    if (s.mode == ViewState::Mode::Engine && engine) engine_panel(s, *engine);
    else if (s.mode != ViewState::Mode::Points && maps) environment_panel(s, *maps, runtime_pending, medium);
    else {
        ImGui::SliderFloat("beta", &s.beta, 0.0f, 1.0f, "%.3f", ImGuiSliderFlags_Logarithmic);
        ImGui::SliderFloat("kd", &s.kd, 0.0f, 1.0f);
        ImGui::SliderFloat("ks", &s.ks, 0.0f, 1.0f);
        ImGui::SliderFloat("Phong n (rebuilds Gn)", &s.phong_n, 1.0f, 200.0f, "%.0f", ImGuiSliderFlags_Logarithmic);
        // The medium's Henyey-Greenstein g: the glows' ratio table and the G0/Gn
        // tables (0.4 s together) are rebuilt on release.
        float g = static_cast<float>(s.hg_g);
        ImGui::SliderFloat("phase g", &g, -0.9f, 0.95f, "%.2f");
        if (ImGui::IsItemDeactivatedAfterEdit()) s.hg_g = std::abs(g) < 1e-3f ? 0.0 : static_cast<double>(g);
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

// B: the next basis the folder has (run time, rank 1, exact); exact pins Tsv.
ViewState::Basis next_basis(ViewState::Basis b, const EnvironmentMaps& maps) {
    using Basis = ViewState::Basis;
    for (int step = 1; step <= 3; ++step) {
        const Basis next = static_cast<Basis>((static_cast<int>(b) + step) % 3);
        if ((next == Basis::Runtime && maps.has_runtime()) || (next == Basis::Rank1 && maps.has_rank1()) || next == Basis::Exact) return next;
    }
    return b;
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
// `pending`: the run-time basis still being made (or null); `time_frames`:
// draw that many frames, print the first's delay and the median frame, quit.
void interact(GLFWwindow* window, Renderer& renderer, EnvironmentMaps* maps, const EngineMaps* engine, bool has_scene, const DisplayTransform& display,
              ViewState& s, PendingRuntime* pending, std::optional<int> time_frames, const std::string& input_map, const fs::path& work) {
    // An input map's medium: convolved again, on a thread, when g or the orders change.
    std::optional<MediumControl> medium;
    if (!input_map.empty() && maps) medium = MediumControl{s.hg_g, s.all_orders, false};
    std::future<EnvironmentMaps> reconvolved;
    MediumControl shown = medium ? *medium : MediumControl{};  // the medium the maps on screen hold
    int runs = 0;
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
    std::vector<double> frames;  // --time-frames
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
            if (key == GLFW_KEY_3 && maps && has_scene) s.mode = ViewState::Mode::Scene;
            if (key == GLFW_KEY_4 && engine) s.mode = ViewState::Mode::Engine;
            if (key == GLFW_KEY_S && maps && maps->has_clear_day())
                s.split = s.split == ViewState::Split::Models ? ViewState::Split::None : ViewState::Split::Models;
            if (key == GLFW_KEY_D && maps && maps->has_runtime())
                s.split = s.split == ViewState::Split::Depth ? ViewState::Split::None : ViewState::Split::Depth;
            if (key == GLFW_KEY_B && maps) s.basis = next_basis(s.basis, *maps);
            if (key == GLFW_KEY_PERIOD && std::isfinite(s.env_distance)) s.env_distance = std::min(1000.0f, s.env_distance * 1.25f);
            if (key == GLFW_KEY_COMMA && std::isfinite(s.env_distance)) s.env_distance = std::max(1.0f, s.env_distance / 1.25f);
            if (key == GLFW_KEY_EQUAL || key == GLFW_KEY_KP_ADD) s.exposure *= 1.25f;
            if (key == GLFW_KEY_MINUS || key == GLFW_KEY_KP_SUBTRACT) s.exposure /= 1.25f;
            const bool tsv_free = s.mode == ViewState::Mode::Engine ? engine && engine->runtime : maps && s.basis != ViewState::Basis::Exact;
            if (key == GLFW_KEY_RIGHT_BRACKET && tsv_free) s.tsv = std::min(20.0f, s.tsv * 1.1f + 0.01f);
            if (key == GLFW_KEY_LEFT_BRACKET && tsv_free) s.tsv = std::max(0.0f, s.tsv / 1.1f - 0.01f);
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
        // The run-time basis, once made: uploaded, and shown unless --basis chose another.
        if (pending && pending->maps.valid() && pending->maps.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
            try {
                RuntimeMaps r = pending->maps.get();
                if (r.table) {
                    maps->runtime = std::move(r.runtime);
                    maps->runtime_table = std::move(r.table);
                    renderer.maps_changed();
                    if (!pending->user_chose_basis) s.basis = ViewState::Basis::Runtime;
                    std::fprintf(stderr, "fogview: the run-time basis is ready, %.1f s after start: any Tsv\n",
                                 std::chrono::duration<double>(std::chrono::steady_clock::now() - kProcessStart).count());
                }
            } catch (const std::exception& e) {
                std::fprintf(stderr, "fogview: warning: the run-time basis could not be made: %s\n", e.what());
            }
        }
        if (medium) {
            if (reconvolved.valid() && reconvolved.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
                try {
                    *maps = reconvolved.get();
                    renderer.maps_changed();
                    s.basis = maps->has_rank1() ? ViewState::Basis::Rank1 : ViewState::Basis::Exact;
                    s.tsv = static_cast<float>(maps->exact_tsv);
                } catch (const std::exception& e) {
                    // The view keeps the maps it has, and says which medium they hold.
                    std::fprintf(stderr, "fogview: warning: the map could not be convolved again: %s\n", e.what());
                    s.hg_g = medium->g = shown.g;
                    s.all_orders = medium->all = shown.all;
                }
                shown = *medium;
                medium->busy = false;
            }
            if (!medium->busy && (s.hg_g != medium->g || s.all_orders != medium->all)) {
                if (pending) pending->cancelled = true;  // its basis holds the medium before
                medium->g = s.hg_g, medium->all = s.all_orders, medium->busy = true;
                const std::string folder = (work / ("medium" + std::to_string(++runs))).string();
                const double tsv = maps->exact_tsv, g = s.hg_g;
                const bool all = s.all_orders;
                reconvolved = std::async(std::launch::async, [input_map, folder, tsv, g, all] { return convolve_and_load(input_map, tsv, folder, false, false, g, all); });
            }
        }
        const bool runtime_pending = pending && pending->maps.valid() && !pending->cancelled;
        panel(s, maps, engine, has_scene, runtime_pending, display.description(), frame_ms, medium ? &*medium : nullptr);
        int fw, fh;
        glfwGetFramebufferSize(window, &fw, &fh);
        if (fw > 0 && fh > 0) renderer.render(s, fw, fh, false);
        ImGui::Render();
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        glfwSwapBuffers(window);
        const double now = glfwGetTime();
        frame_ms = 0.9 * frame_ms + 0.1 * 1000.0 * (now - last);
        if (time_frames) {
            glFinish();
            if (frames.empty())
                std::printf("fogview: first frame %.2f s after start\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - kProcessStart).count());
            frames.push_back(1000.0 * (now - last));
            if (static_cast<int>(frames.size()) >= *time_frames) {
                std::sort(frames.begin(), frames.end());
                std::printf("fogview: %zu frames in the window: median %.2f ms; renderer %s\n", frames.size(), frames[frames.size() / 2],
                            reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
                glfwSetWindowShouldClose(window, 1);
            }
        }
        last = now;
    }
}

int run(const std::vector<std::string>& argv) {
    const ViewerOptions o = parse_viewer_options(argv);
    if (o.help) return std::cout << viewer_help(), kExitOk;
    if (o.version) return std::cout << "fogview " << FOGMAP_VERSION << "\n", kExitOk;
    if (!o.screenshot.empty()) fogmap::output_file_target(o.screenshot);  // a folder, device or FIFO is refused before any work
    ViewState s = o.state;

    // Environment maps: an output folder, or an input map convolved now.
    std::unique_ptr<EnvironmentMaps> maps;
    std::unique_ptr<EngineMaps> engine;
    std::optional<WorkFolder> work;
    bool make_runtime_later = false;
    const bool engine_mode = s.mode == ViewState::Mode::Engine;
    if (engine_mode && !fs::is_directory(o.source))
        fogmap::throw_invalid("--mode engine needs a fogmap output folder with ibl.ktx2 and dfg.ktx2 (fogmap convolve MAP -o DIR --engine), got " + o.source);
    // The engine files (small) whenever the folder has them; the lat-long
    // maps except in engine mode (a folder with both, opened in environment
    // mode, switches with 4 and 1).
    if (fs::is_directory(o.source) && (engine_mode || (fs::exists(fs::path(o.source) / "ibl.ktx2") && fs::exists(fs::path(o.source) / "dfg.ktx2"))))
        engine = std::make_unique<EngineMaps>(load_engine_maps(o.source));
    if (!o.source.empty() && !engine_mode) {
        const std::string& source = o.source;
        if (fs::is_directory(source)) {
            if (s.hg_g != 0.0 && s.mode != ViewState::Mode::Points) fogmap::throw_invalid("--phase: an output folder's maps hold their medium already (fogmap convolve --phase); --phase is for an input map");
            if (s.all_orders) fogmap::throw_invalid("--scattering: an output folder's maps hold their scattering already (fogmap convolve --scattering); --scattering is for an input map");
            maps = std::make_unique<EnvironmentMaps>(load_output_folder(source));
        } else {
            fogmap::remove_stale_partials(fs::temp_directory_path(), "fogview-");  // left by fogviews that were killed
            work.emplace(fs::temp_directory_path() / ("fogview-" + std::to_string(getpid())));
            // In a window the run-time basis (the slow part: 20 s at 1024 x 512)
            // is made after the first frame, unless the view needs it at once.
            make_runtime_later = o.screenshot.empty() && !(o.basis && *o.basis == ViewState::Basis::Runtime) && s.split != ViewState::Split::Depth &&
                                 s.mode != ViewState::Mode::Scene && !s.all_orders;
            maps = std::make_unique<EnvironmentMaps>(convolve_and_load(source, o.tsv.value_or(0.5), work->path.string(), isatty(STDERR_FILENO),
                                                                       !make_runtime_later && !s.all_orders, s.hg_g, s.all_orders));
        }
        s.tsv = static_cast<float>(maps->exact_tsv);
        // The best basis the folder has, unless --basis asks for another.
        s.basis = maps->has_runtime() ? ViewState::Basis::Runtime : maps->has_rank1() ? ViewState::Basis::Rank1 : ViewState::Basis::Exact;
    }
    if (engine_mode && engine) {
        s.tsv = static_cast<float>(engine->tsv);
        if (auto v = o.tsv) {
            if (!engine->runtime && std::abs(*v - engine->tsv) > 1e-6)
                fogmap::throw_invalid("--tsv: ibl.ktx2 holds Tsv = " + std::to_string(engine->tsv) + " only (a folder with ibl_runtime/ shows any Tsv)");
            s.tsv = static_cast<float>(*v);
        }
    }
    if (o.basis && maps) {
        if (*o.basis == ViewState::Basis::Runtime && !maps->has_runtime()) fogmap::throw_invalid("--basis runtime: this folder has no runtime/ maps (fogmap convolve --outputs ...,runtime)");
        if (*o.basis == ViewState::Basis::Rank1 && !maps->has_rank1()) fogmap::throw_invalid("--basis rank1: this folder has no basis/ maps (fogmap convolve --outputs ...,basis)");
        s.basis = *o.basis;
    }
    if (auto v = o.tsv) {
        if (maps && s.basis == ViewState::Basis::Exact && std::abs(*v - maps->exact_tsv) > 1e-6)
            fogmap::throw_invalid("--tsv: the exact maps show only fogged.exr's Tsv = " + std::to_string(maps->exact_tsv) +
                                  " (a folder with runtime/ or basis/ shows any Tsv)");
        s.tsv = static_cast<float>(*v);
    }
    std::unique_ptr<Scene> scene;
    if (!o.mesh.empty() && maps) {
        scene = std::make_unique<Scene>(load_scene(o.mesh, fs::is_directory(o.source) ? o.source : work->path.string(), *maps));
        fogmap::Vec3 lo, hi;
        fogmap::mesh_bounds(scene->mesh, lo, hi);
        // 2.5 bounding extents: 10 mesh extents when its ground plane (4x the mesh) is in the file.
        if (!o.env_distance_given) s.env_distance = static_cast<float>(2.5 * std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}));
        if (!o.camera_given) {  // frame the mesh
            s.target = {static_cast<float>(0.5 * (lo.x + hi.x)), static_cast<float>(lo.y + 0.25 * (hi.y - lo.y)), static_cast<float>(0.5 * (lo.z + hi.z))};
            s.distance = static_cast<float>(0.5 * std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}));
        }
    }
    std::unique_ptr<BrdfMaterial> brdf;
    if (!o.brdf.empty()) brdf = std::make_unique<BrdfMaterial>(load_brdf_material(o.brdf));
    if (maps) {
        if ((s.split == ViewState::Split::Models || s.model == ViewState::Clear || s.model == ViewState::GlFog) && !maps->has_clear_day())
            fogmap::throw_invalid("--split and --model clear|glfog need the runtime/ or basis/ maps (fogmap convolve --outputs ...,runtime)");
        if (s.split == ViewState::Split::Depth && !maps->has_runtime())
            fogmap::throw_invalid("--split-depth needs the runtime/ maps (fogmap convolve --outputs ...,runtime)");
    }

    try {
        const GlfwWindow window(o.width, o.height, o.screenshot.empty());
        glfwSwapInterval(o.screenshot.empty() ? 1 : 0);
        const DisplayTransform display(o.ocio_config, o.display, o.view);
        Renderer renderer(display, maps.get(), brdf.get(), scene.get(), engine.get());
        // Declared after the work folder: cancelled and waited for before it is removed.
        std::optional<PendingRuntime> pending;
        if (make_runtime_later) {
            pending.emplace();
            pending->user_chose_basis = o.basis.has_value();
            const std::string input = o.source, folder = (work->path / "runtime").string();
            const double tsv = o.tsv.value_or(0.5);
            const std::vector<std::string> stems = filter_stems(*maps);
            std::atomic<bool>& cancelled = pending->cancelled;
            const double hg_g = s.hg_g;
            pending->maps = std::async(std::launch::async, [input, folder, tsv, hg_g, stems, &cancelled] { return convolve_runtime(input, tsv, hg_g, folder, stems, cancelled); });
        }
        if (!o.screenshot.empty()) take_screenshot(renderer, o, s);
        else
            interact(window.get(), renderer, maps.get(), engine.get(), scene != nullptr, display, s, pending ? &*pending : nullptr, o.time_frames,
                     work && !engine_mode ? o.source : std::string(), work ? work->path : fs::path());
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
