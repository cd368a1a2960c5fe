#pragma once
/// `cad2sg view`: an interactive GLFW window (X11) over a Scene.
/// Mouse: left drag orbits, right (or shift+left) drag pans, wheel zooms.
/// Keys: V view-frustum culling, B backface culling, C contribution culling, O cycles the
/// occlusion test / traversal (none, then every test and traversal of the registry), T
/// temporal coherence, F GL face culling, space pause / play the animation, R reset the
/// camera, Esc / Q quit (viewer_controls.h). A Dear ImGui panel (when built with
/// libimgui-dev) and the title bar show frame time, fps and the FrameStats counters; the
/// panel toggles every stage too. An invalid combination is refused and named in the panel.
/// Frames run on the FrameRunner (frame_runner.h).
#include <glm/glm.hpp>

#include <string>

#include "cad2sg/graph/animation.h"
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
    /// Played when set (not owned): wall-clock time while playing; with `frames`, frame i
    /// shows time i / fps (the animation's rate, 30 without one), as bench does.
    const Animation* animation = nullptr;
};

/// Runs until the window closes (or `frames` are drawn); returns the last frame's statistics.
/// Throws RenderError when no window or GL 4.5 context can be created (e.g. no DISPLAY).
/// `s` moves when an animation plays (its world data follow it; DirtyPathUpdater).
FrameStats run_viewer(Scene& s, const ViewerOptions& opt);

}  // namespace cad2sg::render
