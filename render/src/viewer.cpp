#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
// (epoxy before GLFW, GLFW without its own GL header: DEPENDENCIES.md trap 6)
#include "cad2sg/render/viewer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "cad2sg/render/camera.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/errors.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/renderer.h"

namespace cad2sg::render {
namespace {

std::string g_glfw_error;

/// The occlusion techniques key O cycles through (first: none).
constexpr const char* kOcclusionModes[] = {"", "oq", "oqany", "stencil", "odt", "oracle"};
constexpr int kOcclusionModeCount = int(sizeof kOcclusionModes / sizeof kOcclusionModes[0]);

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
    bool vfc = true, backface = false, contribution = false, face_culling = true;
    int occlusion = 0;  ///< index into kOcclusionModes
    bool dirty_pipeline = true;
    bool dragging = false, panning = false;
    double last_x = 0, last_y = 0;
};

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

FrameStats run_viewer(const Scene& s, const ViewerOptions& opt) {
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
    const Aabb bounds = s.empty() ? Aabb{} : s.world_bounds[0];
    st.orbit.up = opt.up;
    st.orbit.target = bounds.empty() ? glm::dvec3(0.0) : bounds.center();
    st.orbit.distance = std::max(1e-3, 1.5 * 0.5 * bounds.diagonal() / std::sin(glm::radians(22.5)));
    st.home = st.orbit;
    st.vfc = opt.cull.find("vfc") != std::string::npos;
    st.backface = opt.cull.find("backface") != std::string::npos;
    st.contribution = opt.cull.find("contribution") != std::string::npos;
    for (int k = 1; k < kOcclusionModeCount; ++k)
        for (size_t pos = 0; pos < opt.cull.size();) {
            size_t e = opt.cull.find(',', pos);
            if (e == std::string::npos) e = opt.cull.size();
            const std::string item = opt.cull.substr(pos, e - pos);
            if (item.substr(0, item.find(':')) == kOcclusionModes[k]) st.occlusion = k;
            pos = e + 1;
        }
    glfwSetWindowUserPointer(win, &st);

    glfwSetKeyCallback(win, [](GLFWwindow* w, int key, int, int action, int) {
        if (action != GLFW_PRESS) return;
        auto* v = static_cast<ViewerState*>(glfwGetWindowUserPointer(w));
        switch (key) {
            case GLFW_KEY_V: v->vfc = !v->vfc; v->dirty_pipeline = true; break;
            case GLFW_KEY_B: v->backface = !v->backface; v->dirty_pipeline = true; break;
            case GLFW_KEY_C: v->contribution = !v->contribution; v->dirty_pipeline = true; break;
            case GLFW_KEY_F: v->face_culling = !v->face_culling; v->dirty_pipeline = true; break;
            case GLFW_KEY_O: v->occlusion = (v->occlusion + 1) % kOcclusionModeCount; v->dirty_pipeline = true; break;
            case GLFW_KEY_R: v->orbit = v->home; break;
            case GLFW_KEY_ESCAPE:
            case GLFW_KEY_Q: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
            default: break;
        }
    });
    glfwSetMouseButtonCallback(win, [](GLFWwindow* w, int button, int action, int mods) {
        auto* v = static_cast<ViewerState*>(glfwGetWindowUserPointer(w));
        glfwGetCursorPos(w, &v->last_x, &v->last_y);
        const bool down = action == GLFW_PRESS;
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
        auto* v = static_cast<ViewerState*>(glfwGetWindowUserPointer(w));
        v->orbit.distance *= std::pow(0.9, dy);
    });

    RenderSettings rs;
    SceneRenderer renderer(s, rs);
    std::unique_ptr<FrameRunner> runner;
    FrameStats last;
    using Clock = std::chrono::steady_clock;
    int frame = 0;
    double smoothed_ms = 0.0;
    while (!glfwWindowShouldClose(win)) {
        if (st.dirty_pipeline) {
            std::string spec;
            auto add = [&](const std::string& x) {
                if (!spec.empty()) spec += ',';
                spec += x;
            };
            if (st.vfc) add("vfc");
            if (st.backface) add("backface");
            if (st.contribution) add(fmt::format("contribution:{}", opt.contribution_pixels));
            if (st.occlusion > 0) add(kOcclusionModes[st.occlusion]);
            renderer.set_gl_face_culling(st.face_culling);
            runner = std::make_unique<FrameRunner>(s, &renderer, spec.empty() ? "none" : spec, st.face_culling);
            st.dirty_pipeline = false;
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
        smoothed_ms = frame == 0 ? last.wall_ms : 0.9 * smoothed_ms + 0.1 * last.wall_ms;
        const std::string title = fmt::format(
            "cad2sg view | {:.1f} ms | {} parts | {} triangles | {} queries ({} occluded) | {} | [V]fc [B]ackface "
            "[C]ontribution [O]cclusion [F]ace culling {}",
            smoothed_ms, last.parts_drawn, last.triangles, last.queries, last.queries_occluded, runner->name(),
            st.face_culling ? "on" : "off");
        glfwSetWindowTitle(win, title.c_str());
        glfwSwapBuffers(win);
        glfwPollEvents();
        ++frame;
        if (opt.frames > 0 && frame >= opt.frames) break;
    }
    return last;
}

}  // namespace cad2sg::render
