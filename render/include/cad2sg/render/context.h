#pragma once
/// OpenGL 4.5 core contexts: headless through EGL (Mesa's surfaceless platform by default, or
/// an EGL device for a vendor GPU). No GL or EGL type appears here.
#include <memory>
#include <string>
#include <vector>

namespace cad2sg::render {

struct HeadlessOptions {
    /// -1: EGL_MESA_platform_surfaceless (llvmpipe on a CPU-only machine). N >= 0: the N-th
    /// device of eglQueryDevicesEXT through EGL_EXT_platform_device (a vendor GPU).
    int egl_device = -1;
};

/// A context current on the creating thread for its lifetime.
class GlContext {
public:
    virtual ~GlContext() = default;
    /// GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits); 4.5 (Core Profile) Mesa 22.3.6".
    [[nodiscard]] virtual std::string description() const = 0;
};

/// Creates and makes current a headless OpenGL 4.5 core context (no default framebuffer:
/// render into a Framebuffer). Throws RenderError with one line saying what failed.
[[nodiscard]] std::unique_ptr<GlContext> create_headless_context(const HeadlessOptions& opt = {});

/// Names of the EGL devices that `--egl-device N` can pick (empty without EGL_EXT_device_enumeration).
[[nodiscard]] std::vector<std::string> list_egl_devices();

}  // namespace cad2sg::render
