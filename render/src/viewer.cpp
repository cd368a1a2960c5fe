#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
// (epoxy before GLFW, GLFW without its own GL header: DEPENDENCIES.md trap 6)
#ifdef CAD2SG_HAVE_IMGUI
// Debian's libimgui-dev: the core and the GLFW and OpenGL 3 backends in one static library
// (the OpenGL 3 backend loads its own GL entry points; it saves and restores the GL state).
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#endif
#include "cad2sg/render/viewer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>

#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/scene_update.h"
#include "cad2sg/render/camera.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/errors.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/renderer.h"
#include "cad2sg/render/viewer_controls.h"

namespace cad2sg::render {
namespace {

std::string g_glfw_error;

void on_glfw_error(int code, const char* what) { g_glfw_error = fmt::format("{} (GLFW error 0x{:x})", what, code); }

struct Orbit {
    glm::dvec3 target{0.0};
    double distance = 1.0, yaw = 0.6, pitch = 0.4;
    glm::dvec3 up{0.0, 1.0, 0.0};
    double fov = 45.0;

    Camera camera() const {
        const glm::dvec3 u = glm::normalize(up);
        const glm::dvec3 ref = std::abs(u.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
        const glm::dvec3 side = glm::normalize(glm::cross(u, ref)), fwd = glm::cross(side, u);
        const glm::dvec3 dir = std::cos(pitch) * (std::cos(yaw) * fwd + std::sin(yaw) * side) + std::sin(pitch) * u;
        Camera c;
        c.eye = target + dir * distance;
        c.target = target;
        c.up = u;
        c.fov_y_deg = fov;
        return c;
    }
};

struct ViewerState {
    Orbit orbit, home;
    std::string spec;       ///< the running `--cull` configuration
    std::string requested;  ///< what a key or the panel asked for (checked before use)
    std::string refused;    ///< why the last request was refused (an invalid combination)
    int contribution_pixels = 4;
    bool face_culling = true;
    bool dirty_pipeline = true;
    PlaybackClock clock;
    bool dragging = false, panning = false;
    double last_x = 0, last_y = 0;
};

#ifdef CAD2SG_HAVE_IMGUI
bool panel_wants_mouse() { return ImGui::GetCurrentContext() && ImGui::GetIO().WantCaptureMouse; }
bool panel_wants_keyboard() { return ImGui::GetCurrentContext() && ImGui::GetIO().WantCaptureKeyboard; }

/// The Dear ImGui panel: the counters (panel_lines) and a checkbox per immediate and
/// query-avoidance stage, a choice of occlusion test / traversal, face culling and playback.
void draw_panel(ViewerState& st, const std::vector<std::string>& lines, bool animated) {
    ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowBgAlpha(0.8f);
    ImGui::Begin("cad2sg view", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
    for (const auto& l : lines) ImGui::TextUnformatted(l.c_str());
    ImGui::Separator();
    for (const Technique& t : techniques()) {
        if (t.kind != Technique::Kind::Stage && t.kind != Technique::Kind::Avoidance) continue;
        bool on = spec_has(st.spec, t.name);
        if (ImGui::Checkbox(t.name.c_str(), &on))
            st.requested = toggle_technique(
                st.spec, t.name, t.name == "contribution" ? fmt::format("contribution:{}", st.contribution_pixels) : "");
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", t.help.c_str());
    }
    const auto choices = occlusion_choices();
    const std::string current = occlusion_choice(st.spec);
    if (ImGui::BeginCombo("occlusion", current.empty() ? "none" : current.c_str())) {
        for (const auto& c : choices)
            if (ImGui::Selectable(c.empty() ? "none" : c.c_str(), c == current)) st.requested = with_occlusion(st.spec, c);
        ImGui::EndCombo();
    }
    if (ImGui::Checkbox("GL face culling", &st.face_culling)) st.dirty_pipeline = true;
    if (animated) ImGui::Checkbox("play (space)", &st.clock.playing);
    if (!st.refused.empty()) ImGui::TextColored(ImVec4(1.f, 0.4f, 0.3f, 1.f), "%s", st.refused.c_str());
    ImGui::End();
}
#else
bool panel_wants_mouse() { return false; }
bool panel_wants_keyboard() { return false; }
#endif

struct GlfwSession {
    GlfwSession() {
        glfwSetErrorCallback(on_glfw_error);
        if (!glfwInit())
            throw RenderError(fmt::format("cad2sg view: cannot open a window: {}; it needs an X display "
                                          "(run under xvfb-run -a, or use cad2sg bench for headless rendering)",
                                          g_glfw_error.empty() ? "glfwInit failed" : g_glfw_error));
    }
    ~GlfwSession() { glfwTerminate(); }
};

}  // namespace

FrameStats run_viewer(Scene& s, const ViewerOptions& opt) {
    // A moving scene: checked before a window opens; only what moved is updated per frame.
    const Animation* anim = opt.animation && !opt.animation->empty() ? opt.animation : nullptr;
    if (anim)
        if (const auto problems = anim->validate(s); !problems.empty()) throw UsageError(problems.front());
    std::unique_ptr<DirtyPathUpdater> updater;
    if (anim) updater = std::make_unique<DirtyPathUpdater>(s);
    const double anim_fps = anim && anim->fps > 0.0 ? anim->fps : 30.0;
    GlfwSession session;
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_DEPTH_BITS, 24);
    glfwWindowHint(GLFW_STENCIL_BITS, 8);  // the stencil occlusion test
    GLFWwindow* win = glfwCreateWindow(opt.width, opt.height, "cad2sg view", nullptr, nullptr);
    if (!win)
        throw RenderError(fmt::format("cad2sg view: cannot create an OpenGL 4.5 core window: {}",
                                      g_glfw_error.empty() ? "unknown GLFW error" : g_glfw_error));
    struct WinGuard {
        GLFWwindow* w;
        ~WinGuard() { glfwDestroyWindow(w); }
    } guard{win};
    glfwMakeContextCurrent(win);
    glfwSwapInterval(0);
    if (epoxy_gl_version() < 45) throw RenderError("cad2sg view: the window's context is not OpenGL 4.5");

    ViewerState st;
    Aabb bounds = s.empty() ? Aabb{} : s.world_bounds[0];
    st.orbit.up = opt.up;
    st.orbit.target = bounds.empty() ? glm::dvec3(0.0) : bounds.center();
    st.orbit.distance = std::max(1e-3, 1.5 * 0.5 * bounds.diagonal() / std::sin(glm::radians(22.5)));
    st.home = st.orbit;
    st.spec = join_spec(spec_items(opt.cull));
    st.contribution_pixels = opt.contribution_pixels;
    glfwSetWindowUserPointer(win, &st);

    glfwSetKeyCallback(win, [](GLFWwindow* w, int key, int, int action, int) {
        if (action != GLFW_PRESS || panel_wants_keyboard()) return;
        auto* v = static_cast<ViewerState*>(glfwGetWindowUserPointer(w));
        switch (key) {
            case GLFW_KEY_V:
            case GLFW_KEY_B:
            case GLFW_KEY_C:
            case GLFW_KEY_O:
            case GLFW_KEY_T: v->requested = spec_after_key(v->spec, char('A' + (key - GLFW_KEY_A)), v->contribution_pixels); break;
            case GLFW_KEY_F: v->face_culling = !v->face_culling; v->dirty_pipeline = true; break;
            case GLFW_KEY_SPACE: v->clock.toggle(); break;
            case GLFW_KEY_R: v->orbit = v->home; break;
            case GLFW_KEY_ESCAPE:
            case GLFW_KEY_Q: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
            default: break;
        }
    });
    glfwSetMouseButtonCallback(win, [](GLFWwindow* w, int button, int action, int mods) {
        auto* v = static_cast<ViewerState*>(glfwGetWindowUserPointer(w));
        glfwGetCursorPos(w, &v->last_x, &v->last_y);
        const bool down = action == GLFW_PRESS && !panel_wants_mouse();
        if (button == GLFW_MOUSE_BUTTON_LEFT && !(mods & GLFW_MOD_SHIFT)) v->dragging = down;
        if (button == GLFW_MOUSE_BUTTON_RIGHT || button == GLFW_MOUSE_BUTTON_MIDDLE ||
            (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_SHIFT)))
            v->panning = down;
        if (!down) v->dragging = v->panning = false;
    });
    glfwSetCursorPosCallback(win, [](GLFWwindow* w, double x, double y) {
        auto* v = static_cast<ViewerState*>(glfwGetWindowUserPointer(w));
        const double dx = x - v->last_x, dy = y - v->last_y;
        v->last_x = x;
        v->last_y = y;
        if (v->dragging) {
            v->orbit.yaw -= dx * 0.005;
            v->orbit.pitch = std::clamp(v->orbit.pitch + dy * 0.005, -1.55, 1.55);
        } else if (v->panning) {
            const Camera c = v->orbit.camera();
            const glm::dmat4 r = view_rotation(c);
            const glm::dvec3 right{r[0][0], r[1][0], r[2][0]}, up{r[0][1], r[1][1], r[2][1]};
            const double k = v->orbit.distance * 0.0015;
            v->orbit.target += (-dx * right + dy * up) * k;
        }
    });
    glfwSetScrollCallback(win, [](GLFWwindow* w, double, double dy) {
        if (panel_wants_mouse()) return;
        auto* v = static_cast<ViewerState*>(glfwGetWindowUserPointer(w));
        v->orbit.distance *= std::pow(0.9, dy);
    });

#ifdef CAD2SG_HAVE_IMGUI
    // Installed after our callbacks: the GLFW backend chains to them.
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini in the user's folder
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(win, true);
    ImGui_ImplOpenGL3_Init("#version 450");
    struct ImGuiGuard {
        ~ImGuiGuard() {
            ImGui_ImplOpenGL3_Shutdown();
            ImGui_ImplGlfw_Shutdown();
            ImGui::DestroyContext();
        }
    } imgui_guard;
#endif

    RenderSettings rs;
    SceneRenderer renderer(s, rs);
    std::unique_ptr<FrameRunner> runner;
    FrameStats last;
    using Clock = std::chrono::steady_clock;
    int frame = 0;
    double smoothed_ms = 0.0;
    auto previous = Clock::now();
    while (!glfwWindowShouldClose(win)) {
        if (!st.requested.empty()) {
            const std::string next = accept_spec(st.spec, st.requested, st.refused);
            if (!st.refused.empty()) spdlog::warn("view: {}", st.refused);
            if (next != st.spec) st.dirty_pipeline = true;
            st.spec = next;
            st.requested.clear();
        }
        if (st.dirty_pipeline) {
            renderer.set_gl_face_culling(st.face_culling);
            runner = std::make_unique<FrameRunner>(s, &renderer, st.spec, st.face_culling);
            st.dirty_pipeline = false;
        }
        // Animation time: wall-clock seconds while playing; with --frames, frame i shows
        // i / fps (deterministic, like bench).
        const auto now = Clock::now();
        st.clock.advance(std::chrono::duration<double>(now - previous).count());
        previous = now;
        if (opt.frames > 0 && st.clock.playing) st.clock.time_s = double(frame) / anim_fps;
        uint64_t nodes_updated = 0;
        if (updater) {
            anim->apply(st.clock.time_s, *updater);
            nodes_updated = updater->update().total();
            if (!updater->last_roots().empty()) runner->scene_moved(updater->last_roots(), updater->last_ancestors());
            bounds = s.empty() ? Aabb{} : s.world_bounds[0];  // moves with the scene
        }
        if (opt.frames > 0) st.orbit.yaw = st.home.yaw + 2.0 * std::numbers::pi * frame / opt.frames;
        int fw = 0, fh = 0;
        glfwGetFramebufferSize(win, &fw, &fh);
        fw = std::max(fw, 1);
        fh = std::max(fh, 1);
        const Camera cam = with_clip_planes(st.orbit.camera(), bounds);
        FrameContext fc = FrameContext::make(s, cam, fw, fh);
        fc.frame = frame;
        const auto t0 = Clock::now();
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        last = runner->run(fc);
        gl_finish();
        const auto t2 = Clock::now();
        last.wall_ms = std::chrono::duration<double, std::milli>(t2 - t0).count() - last.oracle_ms;
        last.nodes_updated = nodes_updated;
        smoothed_ms = frame == 0 ? last.wall_ms : 0.9 * smoothed_ms + 0.1 * last.wall_ms;
        const std::vector<std::string> lines =
            panel_lines(last, smoothed_ms, runner->name(), anim != nullptr, st.clock.playing, st.clock.time_s);
#ifdef CAD2SG_HAVE_IMGUI
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        draw_panel(st, lines, anim != nullptr);
        ImGui::Render();
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
#endif
        std::string title = "cad2sg view";
        for (const auto& l : lines) title += " | " + l;
        title += fmt::format(" | [V]fc [B]ackface [C]ontribution [O]cclusion [T]c [F]ace culling {}{}",
                             st.face_culling ? "on" : "off", anim ? " [space] play/pause" : "");
        glfwSetWindowTitle(win, title.c_str());
        glfwSwapBuffers(win);
        glfwPollEvents();
        ++frame;
        if (opt.frames > 0 && frame >= opt.frames) break;
    }
    return last;
}

}  // namespace cad2sg::render
