#include "cad2sg/render/screen_box.h"

#include <algorithm>
#include <cmath>

namespace cad2sg::render {

ScreenBox project_box(const Aabb& box, const glm::dmat4& clip_from_world, int width, int height) {
    ScreenBox r;
    if (box.empty() || width <= 0 || height <= 0) return r;
    glm::dvec4 c[8];
    double dn[8];  // signed distance to the near plane in clip space: z + w >= 0 is in front
    bool any_front = false, any_behind = false;
    for (int k = 0; k < 8; ++k) {
        const glm::dvec4 p{(k & 1) ? box.max.x : box.min.x, (k & 2) ? box.max.y : box.min.y,
                           (k & 4) ? box.max.z : box.min.z, 1.0};
        c[k] = clip_from_world * p;
        dn[k] = c[k].z + c[k].w;
        (dn[k] >= 0.0 ? any_front : any_behind) = true;
    }
    if (!any_front) return r;  // wholly behind the near plane
    r.crosses_near = any_behind;

    glm::dvec2 lo{INFINITY}, hi{-INFINITY};
    double zmin = INFINITY;
    bool unbounded = false;
    auto add = [&](const glm::dvec4& p) {
        if (!(p.w > 0.0)) {  // only an orthographic-degenerate matrix gets here: be conservative
            unbounded = true;
            return;
        }
        const glm::dvec3 ndc = glm::dvec3(p) / p.w;
        lo = glm::min(lo, glm::dvec2(ndc));
        hi = glm::max(hi, glm::dvec2(ndc));
        zmin = std::min(zmin, ndc.z);
    };
    for (int k = 0; k < 8; ++k)
        if (dn[k] >= 0.0) add(c[k]);
    if (any_behind) {
        // The 12 edges join corners differing in one coordinate bit.
        for (int a = 0; a < 8; ++a) {
            for (int bit = 1; bit < 8; bit <<= 1) {
                const int b = a | bit;
                if (b == a) continue;
                if ((dn[a] >= 0.0) == (dn[b] >= 0.0)) continue;
                const double t = dn[a] / (dn[a] - dn[b]);
                glm::dvec4 p = c[a] + t * (c[b] - c[a]);
                p.z = -p.w;  // exactly on the near plane
                add(p);
            }
        }
    }
    if (unbounded) {
        lo = glm::dvec2(-1.0);
        hi = glm::dvec2(1.0);
        zmin = -1.0;
    }
    const double W = width, H = height;
    r.min = glm::clamp(glm::dvec2((lo.x * 0.5 + 0.5) * W, (lo.y * 0.5 + 0.5) * H), glm::dvec2(0.0),
                       glm::dvec2(W, H));
    r.max = glm::clamp(glm::dvec2((hi.x * 0.5 + 0.5) * W, (hi.y * 0.5 + 0.5) * H), glm::dvec2(0.0),
                       glm::dvec2(W, H));
    r.min_depth = std::clamp(zmin * 0.5 + 0.5, 0.0, 1.0);
    // Outside the viewport on some side: nothing visible.
    if (hi.x < -1.0 || lo.x > 1.0 || hi.y < -1.0 || lo.y > 1.0) {
        r.min = r.max = glm::dvec2(0.0);
        return r;
    }
    r.x0 = static_cast<int>(std::floor(r.min.x));
    r.y0 = static_cast<int>(std::floor(r.min.y));
    r.x1 = std::min(width, static_cast<int>(std::ceil(r.max.x)));
    r.y1 = std::min(height, static_cast<int>(std::ceil(r.max.y)));
    // A rectangle of zero width on a pixel boundary still touches the pixel it lies on.
    if (r.x1 == r.x0) r.x1 = std::min(width, r.x0 + 1), r.x0 = r.x1 - 1;
    if (r.y1 == r.y0) r.y1 = std::min(height, r.y0 + 1), r.y0 = r.y1 - 1;
    r.visible = true;
    return r;
}

}  // namespace cad2sg::render
