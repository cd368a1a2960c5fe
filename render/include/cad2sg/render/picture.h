#pragma once
/// One good picture of a whole scene (`cad2sg render`): the F3D / CAD-viewer thumbnail use.
///
/// Independent of the culling renderer (renderer.h), whose frame loop is tuned for measuring:
/// a picture wants multisampled anti-aliasing, a shading that shows shape (a key light plus a
/// hemisphere ambient, Blinn-Phong highlight), optional feature edges and silhouettes, a
/// background, and a camera that frames the whole model so that it fills the image.
/// Everything here needs a current GL 4.5 context (context.h).
#include <glm/glm.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/camera.h"
#include "cad2sg/render/image.h"

namespace cad2sg::render {

/// Standard CAD view directions, named after the side of the model the eye looks at.
/// In the scene's up convention: for Z-up (STEP/IGES) the front is the -Y side, the right the
/// +X side, the top +Z; for Y-up (glTF/OBJ) front is +Z, right +X, top +Y. `Iso` looks from
/// front-right-top.
enum class ViewPreset { Iso, Front, Back, Left, Right, Top, Bottom };

[[nodiscard]] const char* to_string(ViewPreset v);
/// "iso", "front", ... (lower case); nullopt for anything else.
[[nodiscard]] std::optional<ViewPreset> parse_view_preset(std::string_view s);
/// A comma list ("iso,front,top"). Throws UsageError naming a bad entry.
[[nodiscard]] std::vector<ViewPreset> parse_view_list(std::string_view s);

struct PictureOptions {
    int width = 1024;
    int height = 768;
    /// Multisample anti-aliasing samples per pixel (clamped to GL_MAX_SAMPLES; 1 = off).
    /// Where the GL reports a multisampled framebuffer with GL_SAMPLES <= 1, 2x2
    /// supersampling is used instead.
    int samples = 8;
    /// Draw feature edges (boundary edges, and edges whose two faces meet at more than
    /// `crease_angle_deg`) and silhouettes (edges between a front- and a back-facing face).
    bool edges = false;
    double crease_angle_deg = 30.0;
    glm::vec3 edge_color{0.05f, 0.05f, 0.06f};
    /// Background: a vertical gradient from `background_top` to `background_bottom`
    /// (equal colours for a flat background). sRGB, 0..1.
    glm::vec3 background_top{0.93f, 0.94f, 0.96f};
    glm::vec3 background_bottom{0.70f, 0.73f, 0.78f};
    /// Vertical field of view of the perspective camera, degrees.
    double fov_y_deg = 30.0;
    /// Empty space left around the model, as a fraction of the image's half extent on the
    /// axis where the model is tightest.
    double margin = 0.04;
};

/// The world up direction of `scene` (+Z for Z-up sources, +Y otherwise).
[[nodiscard]] glm::dvec3 scene_up(const Scene& scene);
/// Unit vector from the model towards the eye for view `v`, and the camera's up vector.
void view_direction(ViewPreset v, const Scene& scene, glm::dvec3& to_eye, glm::dvec3& up);

/// The perspective camera looking along `view` that frames every vertex of every part
/// instance: the eye is placed as close as possible with all vertices inside the frustum
/// shrunk by `margin`, so the model touches the image border (less the margin) on its tighter
/// axis and is centred on the other. Exact for the vertices (not their boxes): a long
/// diagonal part fills the image as it appears. Clip planes are set from the framed points.
/// A scene without geometry gives a camera at the unit box.
[[nodiscard]] Camera fit_to_view(const Scene& scene, ViewPreset view, double fov_y_deg,
                                 double aspect, double margin);

/// Renders pictures of one scene; meshes (and edge lists, with `edges`) are uploaded once and
/// each `render()` is one frame. `scene` must outlive the renderer.
/// Throws RenderError if a GL resource cannot be created.
class PictureRenderer {
public:
    PictureRenderer(const Scene& scene, PictureOptions opt);
    ~PictureRenderer();
    PictureRenderer(const PictureRenderer&) = delete;
    PictureRenderer& operator=(const PictureRenderer&) = delete;

    /// Draws the scene from `camera` into a multisampled framebuffer, resolves and reads it.
    [[nodiscard]] Image render(const Camera& camera);
    /// fit_to_view with this renderer's options, then render().
    [[nodiscard]] Image render(ViewPreset view);
    /// Feature edges uploaded (0 without `edges`).
    [[nodiscard]] size_t edge_count() const;
    /// Samples per pixel actually used: the MSAA samples after clamping to what the GL
    /// offers, or 4 when the GL's multisampled framebuffer does not multisample and the
    /// picture is drawn 2x2 larger and box-filtered instead (supersampled()).
    [[nodiscard]] int samples() const;
    [[nodiscard]] bool supersampled() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// Writes `img` as PNG (.png) or JPEG (.jpg/.jpeg, quality 92) by the extension of `file`,
/// atomically. Throws UsageError for another extension, OutputError if writing fails.
void write_picture(const Image& img, const std::filesystem::path& file);
/// True for the extensions write_picture accepts (case-insensitive).
[[nodiscard]] bool is_picture_extension(const std::filesystem::path& file);

/// "#rrggbb", "rrggbb", a name (white, black, grey, ...), or "r,g,b" with 0..1 or 0..255
/// components -> sRGB 0..1. Throws UsageError.
[[nodiscard]] glm::vec3 parse_color(std::string_view s);

}  // namespace cad2sg::render
