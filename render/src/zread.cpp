// `zread`: the depth-buffer read-back test of thesis 4.2 on the frame runner. The CPU side
// (tiles with unused / invalid flags, conservative box rasterization) is DepthReadback
// (depth_readback.h); this file gives it the GL depth of the runner's framebuffer and the
// after-draw hook.
#include <memory>
#include <vector>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/depth_readback.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/renderer.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {
namespace {

class ZReadTest final : public OcclusionTest {
public:
    explicit ZReadTest(SceneRenderer* r) : renderer_(r) {}
    std::string name() const override { return "zread"; }
    bool conservative() const override { return true; }
    void begin_frame(Frame& fr) override {
        const FrameContext& f = fr.context();
        if (!rb_) {
            // DepthReadback works in the CPU convention (0 = near, camera.h); a reverse-Z depth
            // buffer holds 1 - d. The float subtraction errs by at most 2^-25, far inside
            // DepthReadback::kDepthMargin (2^-20).
            rb_ = std::make_unique<DepthReadback>(f.width, f.height, [this](int x, int y, int w, int h, float* dst) {
                renderer_->read_depth(x, y, w, h, dst);
                if (renderer_->depth_reversed())
                    for (size_t i = 0, n = size_t(w) * size_t(h); i < n; ++i) dst[i] = 1.0f - dst[i];
            });
        } else if (w_ != f.width || h_ != f.height) {
            rb_->resize(f.width, f.height);
        }
        w_ = f.width;
        h_ = f.height;
        rb_->begin_frame();
        results_.clear();
    }
    void on_drawn(Frame& fr, uint32_t part) override {
        if (!fr.is_transparent(part)) rb_->on_drawn(fr.screen_box(part));
    }
    TestTicket issue(Frame& fr, const Aabb& box) override {
        results_.push_back(rb_->test(box, fr.context().clip_from_world).visible ? 1 : 0);
        return TestTicket(results_.size() - 1);
    }
    bool visible(Frame&, TestTicket t) override { return results_.at(t) != 0; }

private:
    SceneRenderer* renderer_;
    std::unique_ptr<DepthReadback> rb_;
    int w_ = 0, h_ = 0;
    std::vector<uint8_t> results_;
};

}  // namespace

void add_zread_technique(std::vector<Technique>& t) {
    Technique z;
    z.name = "zread";
    z.kind = Technique::Kind::Test;
    z.needs_gl = true;
    z.help = "software rasterization of the box against the GL depth read back lazily in 32x32 tiles "
             "(thesis 4.2, conservative)";
    z.make_test = [](const std::string& arg, const TechniqueEnv& env) -> std::unique_ptr<OcclusionTest> {
        if (!arg.empty()) throw UsageError("--cull: 'zread' takes no ':' argument");
        return std::make_unique<ZReadTest>(env.renderer);
    };
    // Insert among the tests (before the traversals) so --help lists it there.
    t.push_back(std::move(z));
}

}  // namespace cad2sg::render
