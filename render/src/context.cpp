// Headless OpenGL 4.5 core through EGL (DEPENDENCIES.md trap 6): eglGetPlatformDisplayEXT
// with EGL_PLATFORM_SURFACELESS_MESA (the EGL 1.5 eglGetPlatformDisplay aborts under
// libepoxy), or EGL_PLATFORM_DEVICE_EXT for a vendor GPU; eglBindAPI(EGL_OPENGL_API) before
// eglCreateContext; no surface (EGL_KHR_surfaceless_context), the caller renders into an FBO.
#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstring>
#include <string_view>

#include "cad2sg/render/context.h"
#include "cad2sg/render/errors.h"

namespace cad2sg::render {
namespace {

std::string egl_error_name(EGLint e) {
    switch (e) {
        case EGL_SUCCESS: return "EGL_SUCCESS";
        case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
        case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
        case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
        case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
        case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
        case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
        case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
        case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
        case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
        default: return fmt::format("EGL error 0x{:04x}", e);
    }
}

bool has_extension(const char* list, std::string_view ext) {
    if (!list) return false;
    std::string_view s(list);
    size_t pos = 0;
    while ((pos = s.find(ext, pos)) != std::string_view::npos) {
        const bool start = pos == 0 || s[pos - 1] == ' ';
        const bool end = pos + ext.size() == s.size() || s[pos + ext.size()] == ' ';
        if (start && end) return true;
        pos += ext.size();
    }
    return false;
}

[[noreturn]] void fail(const std::string& what) {
    throw RenderError(fmt::format("headless OpenGL: {} ({})", what, egl_error_name(eglGetError())));
}

class EglContext final : public GlContext {
public:
    explicit EglContext(const HeadlessOptions& opt) {
        const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!has_extension(client, "EGL_EXT_platform_base"))
            throw RenderError("headless OpenGL: EGL_EXT_platform_base is missing (is libegl1 from glvnd installed?)");
        if (opt.egl_device >= 0) {
            if (!has_extension(client, "EGL_EXT_device_enumeration") || !has_extension(client, "EGL_EXT_platform_device"))
                throw RenderError("headless OpenGL: --egl-device needs EGL_EXT_device_enumeration and EGL_EXT_platform_device");
            EGLDeviceEXT devices[32];
            EGLint count = 0;
            if (!eglQueryDevicesEXT(32, devices, &count)) fail("eglQueryDevicesEXT failed");
            if (opt.egl_device >= count)
                throw RenderError(fmt::format("headless OpenGL: --egl-device {}: only {} EGL device(s) found",
                                              opt.egl_device, count));
            display_ = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[opt.egl_device], nullptr);
        } else {
            if (!has_extension(client, "EGL_MESA_platform_surfaceless"))
                throw RenderError("headless OpenGL: EGL_MESA_platform_surfaceless is missing (Mesa's EGL; "
                                  "install libegl-mesa0 and libgl1-mesa-dri, or pick a GPU with --egl-device N)");
            display_ = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        }
        if (display_ == EGL_NO_DISPLAY) fail("no EGL display");
        EGLint major = 0, minor = 0;
        if (!eglInitialize(display_, &major, &minor))
            fail("eglInitialize failed (is libgl1-mesa-dri installed?)");
        initialized_ = true;
        if (!eglBindAPI(EGL_OPENGL_API)) fail("eglBindAPI(EGL_OPENGL_API) failed");
        const char* dext = eglQueryString(display_, EGL_EXTENSIONS);
        if (!has_extension(dext, "EGL_KHR_surfaceless_context"))
            throw RenderError("headless OpenGL: the EGL display lacks EGL_KHR_surfaceless_context");
        EGLConfig config = EGL_NO_CONFIG_KHR;
        if (!has_extension(dext, "EGL_KHR_no_config_context")) {
            const EGLint attrs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                    EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
            EGLint n = 0;
            if (!eglChooseConfig(display_, attrs, &config, 1, &n) || n < 1) fail("no EGL config for desktop OpenGL");
        }
        const EGLint ctx_attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
        context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, ctx_attrs);
        if (context_ == EGL_NO_CONTEXT) fail("cannot create an OpenGL 4.5 core context");
        prev_display_ = eglGetCurrentDisplay();
        prev_context_ = eglGetCurrentContext();
        prev_draw_ = eglGetCurrentSurface(EGL_DRAW);
        prev_read_ = eglGetCurrentSurface(EGL_READ);
        if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) fail("eglMakeCurrent failed");
        if (epoxy_gl_version() < 45)
            throw RenderError(fmt::format("headless OpenGL: got OpenGL {}.{}, need 4.5",
                                          epoxy_gl_version() / 10, epoxy_gl_version() % 10));
        spdlog::debug("headless OpenGL: EGL {}.{}, {}", major, minor, description());
    }
    ~EglContext() override {
        if (display_ != EGL_NO_DISPLAY) {
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
            // Restore a context that was current before this one (nested use in tests).
            // eglTerminate is skipped: the display is shared per platform, and terminating
            // it would destroy that outer context too.
            if (prev_context_ != EGL_NO_CONTEXT && prev_display_ != EGL_NO_DISPLAY)
                eglMakeCurrent(prev_display_, prev_draw_, prev_read_, prev_context_);
            else if (initialized_)
                eglTerminate(display_);
        }
    }
    std::string description() const override {
        const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        const auto* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
        return fmt::format("{}; {}", r ? r : "?", v ? v : "?");
    }

private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
    bool initialized_ = false;
    EGLDisplay prev_display_ = EGL_NO_DISPLAY;
    EGLContext prev_context_ = EGL_NO_CONTEXT;
    EGLSurface prev_draw_ = EGL_NO_SURFACE, prev_read_ = EGL_NO_SURFACE;
};

}  // namespace

std::unique_ptr<GlContext> create_headless_context(const HeadlessOptions& opt) {
    return std::make_unique<EglContext>(opt);
}

std::vector<std::string> list_egl_devices() {
    std::vector<std::string> out;
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_extension(client, "EGL_EXT_device_enumeration")) return out;
    EGLDeviceEXT devices[32];
    EGLint count = 0;
    if (!eglQueryDevicesEXT(32, devices, &count)) return out;
    for (EGLint i = 0; i < count; ++i) {
        const char* ext = eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS);
        std::string name = fmt::format("{}", i);
        if (has_extension(ext, "EGL_EXT_device_drm")) {
            const char* f = eglQueryDeviceStringEXT(devices[i], EGL_DRM_DEVICE_FILE_EXT);
            if (f) name += fmt::format(" {}", f);
        }
        if (has_extension(ext, "EGL_MESA_device_software")) name += " (software)";
        out.push_back(name);
    }
    return out;
}

}  // namespace cad2sg::render
