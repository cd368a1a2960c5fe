#pragma once
/// `cad2sg view`: an interactive GLFW window (X11) over a Scene.
/// Mouse: left drag orbits, right (or shift+left) drag pans, wheel zooms.
/// Keys: V view-frustum culling, B backface culling, C contribution culling, O cycles the
/// occlusion technique (none, oq, oqany, stencil, odt, oracle), F GL face culling, R reset
/// the camera, Esc / Q quit. The title bar shows frame time, parts, triangles, queries and
/// the active configuration. Frames run on the FrameRunner (frame_runner.h).
#include <glm/glm.hpp>

#include <string>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/frame_stats.h"

namespace cad2sg::render {

struct ViewerOptions {
    int width = 1024;
    int height = 768;
    int frames = 0;            ///< > 0: exit after this many frames (tests); the camera orbits; 0 = until closed
    std::string cull = "vfc";  ///< initial configuration (a `--cull` spec; keys toggle its parts)
    int contribution_pixels = 4;
    glm::dvec3 up{0.0, 1.0, 0.0};
};

/// Runs until the window closes (or `frames` are drawn); returns the last frame's statistics.
/// Throws RenderError when no window or GL 4.5 context can be created (e.g. no DISPLAY).
FrameStats run_viewer(const Scene& s, const ViewerOptions& opt);

}  // namespace cad2sg::render
