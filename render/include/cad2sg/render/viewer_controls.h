#pragma once
/// What `cad2sg view`'s keys and panel do, as pure functions (testable without a window):
/// editing the `--cull` spec stage by stage, the occlusion choice the O key cycles through,
/// the panel's counter lines, and the animation clock (space = pause / play).
#include <string>
#include <vector>

#include "cad2sg/render/frame_stats.h"

namespace cad2sg::render {

/// The items of a `--cull` spec in order ("vfc,oq:0" -> {"vfc", "oq:0"}; "none" -> {}).
[[nodiscard]] std::vector<std::string> spec_items(const std::string& spec);
/// The items joined by commas; "none" for no items.
[[nodiscard]] std::string join_spec(const std::vector<std::string>& items);
/// True when the technique `name` (the part before ':') is in `spec`.
[[nodiscard]] bool spec_has(const std::string& spec, const std::string& name);

/// `spec` with the technique `name` switched: its item (argument included) removed when
/// present, else `item` (default: `name`) added. Added immediate stages go after the other
/// immediate stages (the pipeline runs them in the order given), everything else at the
/// end; an added test or traversal replaces the spec's test or traversal. The result may be
/// invalid (an avoidance stage without a test): see accept_spec.
[[nodiscard]] std::string toggle_technique(const std::string& spec, const std::string& name,
                                           const std::string& item = {});

/// The occlusion choices in the order the O key visits them: "" (none), then every test,
/// then every traversal of the registry (techniques()).
[[nodiscard]] std::vector<std::string> occlusion_choices();
/// The spec's occlusion choice: its test, else its traversal, else "".
[[nodiscard]] std::string occlusion_choice(const std::string& spec);
/// `spec` with its test and traversal replaced by `choice` ("" = neither). Avoidance stages
/// stay while the choice issues tests (a test, or a traversal that needs one), else they go.
[[nodiscard]] std::string with_occlusion(const std::string& spec, const std::string& choice);
/// The O key: the choice after the current one (wrapping to none).
[[nodiscard]] std::string cycle_occlusion(const std::string& spec);

/// `next` if validate_cull_spec takes it (rendering on), else `current`, with the reason
/// in `why` (cleared when accepted).
[[nodiscard]] std::string accept_spec(const std::string& current, const std::string& next, std::string& why);

/// What a key does to the spec: V vfc, B backface, C contribution:`contribution_pixels`,
/// O the next occlusion choice, T temporal coherence (tc). `key` is an upper-case letter;
/// returns `spec` unchanged for other keys.
[[nodiscard]] std::string spec_after_key(const std::string& spec, char key, int contribution_pixels);

/// The panel's lines (and the title bar's summary): frame time and fps (`frame_ms` smoothed),
/// the configuration, parts drawn and triangles, queries with their occluded and saved
/// counts, nodes updated by the animation, and the playback state when `animated`.
[[nodiscard]] std::vector<std::string> panel_lines(const FrameStats& st, double frame_ms, const std::string& spec,
                                                   bool animated, bool playing, double anim_time_s);

/// The animation clock: seconds of animation time shown; advances only while playing.
struct PlaybackClock {
    bool playing = true;
    double time_s = 0.0;
    /// Adds `dt_s` (wall seconds since the last frame) while playing; negative or
    /// non-finite steps are ignored.
    void advance(double dt_s);
    void toggle() { playing = !playing; }
};

}  // namespace cad2sg::render
