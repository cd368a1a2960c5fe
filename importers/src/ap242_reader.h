// Private to the AP242 tessellated reader (ap242_tessellated.h): its Reader class, split over
// ap242_tessellated.cpp (faces, parts, the Scene) and ap242_styles.cpp (colours, products,
// units). The reading and semantics rules are at the top of ap242_tessellated.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "cad2sg/importers/importer.h"
#include "p21_index.h"

namespace cad2sg::detail::ap242 {

using p21::Cursor;
using p21::P21Index;
using p21::Rec;

inline bool starts_with(std::string_view s, std::string_view p) {
    return s.substr(0, p.size()) == p;
}
inline bool ends_with(std::string_view s, std::string_view p) {
    return s.size() >= p.size() && s.substr(s.size() - p.size()) == p;
}

inline bool is_face_type(std::string_view t) {
    return t == "TRIANGULATED_FACE" || t == "COMPLEX_TRIANGULATED_FACE" ||
           t == "TRIANGULATED_SURFACE_SET" || t == "COMPLEX_TRIANGULATED_SURFACE_SET";
}
inline bool is_group_type(std::string_view t) {
    return t == "TESSELLATED_SOLID" || t == "TESSELLATED_SHELL";
}

struct StyleColor {
    glm::vec3 srgb{0.8f};
    float opacity = 1.0f;
    bool has_rgb = false;
};

struct FaceGeom {
    std::string name;
    uint32_t coords = 0;
    int64_t pnmax = 0;
    std::vector<glm::dvec3> normals;
    std::vector<int64_t> pnindex;
    std::vector<std::array<int64_t, 3>> tris;  ///< 1-based, as in the file, strips/fans expanded
    int64_t degenerate = 0;
};

struct Part {
    uint32_t id = 0;  ///< the solid/shell/representation; 0 for the loose faces
    std::string name;
    std::vector<uint32_t> faces;
    std::vector<uint32_t> reps;  ///< representations listing it
};

struct LengthUnit {
    double to_metre = 0.0;  ///< 0 = unknown
    std::string name;
};

inline float srgb_to_linear(float c) {
    c = std::clamp(c, 0.0f, 1.0f);
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

class Reader {
  public:
    /// `text` (the whole file) must outlive the reader: the index points into it.
    Reader(const std::string& name, const std::string& text, ImportReport& report)
        : file_(name), text_(text), idx_(text_, file_), report_(report) {}

    void collect_parts();
    [[nodiscard]] const std::vector<Part>& parts() const { return parts_; }
    Scene build(double fallback_unit_to_metre);

  private:
    std::vector<uint32_t> ref_list(Cursor& c, const char* what) {
        std::vector<uint32_t> out;
        if (c.null()) return out;
        if (c.open_list(what)) do {
                if (auto r = c.opt_ref(what)) out.push_back(*r);
            } while (c.next(what));
        return out;
    }
    static glm::dvec3 vec3(Cursor& c, const char* what) {
        glm::dvec3 v;
        c.expect('(', what);
        v.x = c.real(what);
        c.comma(what);
        v.y = c.real(what);
        c.comma(what);
        v.z = c.real(what);
        c.expect(')', what);
        return v;
    }
    std::string_view type_of(uint32_t id) const {
        const Rec* r = idx_.find(id);
        return r ? r->type : std::string_view{};
    }

    const std::vector<glm::dvec3>& coords(uint32_t id, uint32_t face);
    FaceGeom parse_face(uint32_t id);
    std::optional<StyleColor> colour_of(uint32_t colour_id);
    std::optional<StyleColor> style_of_psa(uint32_t psa);
    void read_styles();
    void link_products();
    std::optional<std::pair<uint32_t, std::string>> product_of_rep(uint32_t rep);
    std::optional<std::pair<uint32_t, std::string>> product_of_def(uint32_t def);
    LengthUnit length_unit(uint32_t unit);
    LengthUnit unit_of_context(uint32_t ctx);
    bool detect_direct_indexing();

    std::string file_;
    const std::string& text_;
    P21Index idx_;
    ImportReport& report_;
    std::vector<Part> parts_;
    std::unordered_map<uint32_t, std::vector<glm::dvec3>> coords_;
    std::unordered_map<uint32_t, StyleColor> item_colour_;
    std::unordered_map<uint32_t, uint32_t> sdr_of_rep_;  ///< representation -> its definition
    std::unordered_map<uint32_t, std::vector<uint32_t>> related_reps_;
    std::unordered_map<uint32_t, uint32_t> rep_context_;
    int64_t annotation_items_ = 0;
    int64_t non_face_items_ = 0;
};

}  // namespace cad2sg::detail::ap242
