// The AP242 tessellated reader's colours (STYLED_ITEM chains), products (the names of the
// parts) and length units (representation contexts). See ap242_tessellated.cpp's opening.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ap242_reader.h"
#include "cad2sg/graph/errors.h"

namespace cad2sg::detail::ap242 {

using p21::decode_p21_string;

std::optional<StyleColor> Reader::colour_of(uint32_t id) {
    const Rec* r = idx_.find(id);
    if (!r) return std::nullopt;
    Cursor c = idx_.cursor(id);
    StyleColor s;
    if (r->type == "COLOUR_RGB") {
        c.str("name");
        c.comma("COLOUR_RGB");
        s.srgb.r = static_cast<float>(c.real("red"));
        c.comma("COLOUR_RGB");
        s.srgb.g = static_cast<float>(c.real("green"));
        c.comma("COLOUR_RGB");
        s.srgb.b = static_cast<float>(c.real("blue"));
        s.has_rgb = true;
        return s;
    }
    if (r->type == "DRAUGHTING_PRE_DEFINED_COLOUR") {
        const std::string n = c.str("name");
        static const std::pair<const char*, glm::vec3> table[] = {
            {"red", {1, 0, 0}},    {"green", {0, 1, 0}},   {"blue", {0, 0, 1}},
            {"yellow", {1, 1, 0}}, {"magenta", {1, 0, 1}}, {"cyan", {0, 1, 1}},
            {"black", {0, 0, 0}},  {"white", {1, 1, 1}}};
        for (const auto& [name, rgb] : table)
            if (n == name) {
                s.srgb = rgb;
                s.has_rgb = true;
                return s;
            }
    }
    return std::nullopt;
}

std::optional<StyleColor> Reader::style_of_psa(uint32_t psa) {
    const std::string_view t = type_of(psa);
    if (t != "PRESENTATION_STYLE_ASSIGNMENT" && t != "PRESENTATION_STYLE_BY_CONTEXT")
        return std::nullopt;
    Cursor c = idx_.cursor(psa);
    std::optional<StyleColor> fill, rendering;
    float opacity = 1.0f;
    for (uint32_t usage : ref_list(c, "styles")) {
        if (type_of(usage) != "SURFACE_STYLE_USAGE") continue;
        Cursor cu = idx_.cursor(usage);
        cu.skip();
        cu.comma("SURFACE_STYLE_USAGE");
        const auto side = cu.opt_ref("style");
        if (!side || type_of(*side) != "SURFACE_SIDE_STYLE") continue;
        Cursor cs = idx_.cursor(*side);
        cs.str("name");
        cs.comma("SURFACE_SIDE_STYLE");
        for (uint32_t st : ref_list(cs, "styles")) {
            const std::string_view stt = type_of(st);
            Cursor cst = idx_.cursor(st);
            if (stt == "SURFACE_STYLE_FILL_AREA") {
                const auto fa = cst.opt_ref("fill_area");
                if (!fa || type_of(*fa) != "FILL_AREA_STYLE") continue;
                Cursor cf = idx_.cursor(*fa);
                cf.str("name");
                cf.comma("FILL_AREA_STYLE");
                for (uint32_t fs : ref_list(cf, "fill_styles")) {
                    if (type_of(fs) != "FILL_AREA_STYLE_COLOUR") continue;
                    Cursor cc = idx_.cursor(fs);
                    cc.str("name");
                    cc.comma("FILL_AREA_STYLE_COLOUR");
                    if (const auto col = cc.opt_ref("fill_colour"))
                        if (auto v = colour_of(*col); v && !fill) fill = v;
                }
            } else if (stt == "SURFACE_STYLE_RENDERING_WITH_PROPERTIES" ||
                       stt == "SURFACE_STYLE_RENDERING") {
                cst.skip();
                cst.comma(std::string(stt).c_str());
                if (const auto col = cst.opt_ref("surface_colour"))
                    if (auto v = colour_of(*col); v && !rendering) rendering = v;
                if (stt == "SURFACE_STYLE_RENDERING_WITH_PROPERTIES") {
                    cst.comma("SURFACE_STYLE_RENDERING_WITH_PROPERTIES");
                    for (uint32_t prop : ref_list(cst, "properties")) {
                        if (type_of(prop) != "SURFACE_STYLE_TRANSPARENT") continue;
                        Cursor ct = idx_.cursor(prop);
                        opacity = 1.0f - std::clamp(static_cast<float>(ct.real("transparency")),
                                                    0.0f, 1.0f);
                    }
                }
            }
        }
    }
    std::optional<StyleColor> out = fill ? fill : rendering;
    if (out) out->opacity = opacity;
    return out;
}

void Reader::read_styles() {
    for (const char* type : {"STYLED_ITEM", "OVER_RIDING_STYLED_ITEM"}) {
        for (uint32_t id : idx_.of_type(type)) {
            Cursor c = idx_.cursor(id);
            c.str("name");
            c.comma(type);
            const std::vector<uint32_t> styles = ref_list(c, "styles");
            c.comma(type);
            const auto item = c.opt_ref("item");
            if (!item) continue;
            for (uint32_t psa : styles)
                if (auto col = style_of_psa(psa)) {
                    item_colour_[*item] = *col;
                    break;
                }
        }
    }
}

void Reader::link_products() {
    for (uint32_t id : idx_.of_type("SHAPE_DEFINITION_REPRESENTATION")) {
        Cursor c = idx_.cursor(id);
        const auto def = c.opt_ref("definition");
        c.comma("SHAPE_DEFINITION_REPRESENTATION");
        const auto rep = c.opt_ref("used_representation");
        if (def && rep) sdr_of_rep_.emplace(*rep, *def);
    }
    for (uint32_t id : idx_.of_type("SHAPE_REPRESENTATION_RELATIONSHIP")) {
        Cursor c = idx_.cursor(id);
        c.skip_attrs(2);
        const auto a = c.opt_ref("rep_1");
        c.comma("SHAPE_REPRESENTATION_RELATIONSHIP");
        const auto b = c.opt_ref("rep_2");
        if (a && b) {
            related_reps_[*a].push_back(*b);
            related_reps_[*b].push_back(*a);
        }
    }
}

std::optional<std::pair<uint32_t, std::string>> Reader::product_of_def(uint32_t def) {
    // PRODUCT_DEFINITION_SHAPE / PROPERTY_DEFINITION -> (SHAPE_ASPECT ->) PRODUCT_DEFINITION ->
    // PRODUCT_DEFINITION_FORMATION -> PRODUCT; a bounded walk.
    uint32_t cur = def;
    for (int hop = 0; hop < 8; ++hop) {
        const std::string_view t = type_of(cur);
        Cursor c = idx_.cursor(cur);
        if (t == "PRODUCT_DEFINITION_SHAPE" || t == "PROPERTY_DEFINITION" || t == "SHAPE_ASPECT") {
            c.skip_attrs(2);
            const auto next = c.opt_ref("definition");
            if (!next) return std::nullopt;
            cur = *next;
        } else if (starts_with(t, "PRODUCT_DEFINITION") &&
                   !starts_with(t, "PRODUCT_DEFINITION_FORMATION") &&
                   !starts_with(t, "PRODUCT_DEFINITION_CONTEXT")) {
            c.skip_attrs(2);
            const auto pdf = c.opt_ref("formation");
            if (!pdf || !starts_with(type_of(*pdf), "PRODUCT_DEFINITION_FORMATION"))
                return std::nullopt;
            Cursor cf = idx_.cursor(*pdf);
            cf.skip_attrs(2);
            const auto prod = cf.opt_ref("of_product");
            if (!prod || type_of(*prod) != "PRODUCT") return std::nullopt;
            Cursor cp = idx_.cursor(*prod);
            const std::string pid = cp.str("id");
            cp.comma("PRODUCT");
            std::string name = cp.str("name");
            if (name.empty()) name = pid;
            if (name.empty()) name = fmt::format("product #{}", *prod);
            return std::make_pair(*prod, name);
        } else {
            return std::nullopt;
        }
    }
    return std::nullopt;
}

std::optional<std::pair<uint32_t, std::string>> Reader::product_of_rep(uint32_t rep) {
    if (auto it = sdr_of_rep_.find(rep); it != sdr_of_rep_.end())
        if (auto p = product_of_def(it->second)) return p;
    if (auto it = related_reps_.find(rep); it != related_reps_.end())
        for (uint32_t other : it->second)
            if (auto s = sdr_of_rep_.find(other); s != sdr_of_rep_.end())
                if (auto p = product_of_def(s->second)) return p;
    return std::nullopt;
}

LengthUnit Reader::length_unit(uint32_t unit) {
    double factor = 1.0;
    std::string name;
    uint32_t cur = unit;
    for (int hop = 0; hop < 6; ++hop) {
        if (auto si = idx_.part(cur, "SI_UNIT")) {
            Cursor c(*si, cur, file_);
            const std::string_view prefix = c.enumeration("prefix");
            c.comma("SI_UNIT");
            const std::string_view base = c.enumeration("name");
            if (base != "METRE") return {};
            static const std::pair<std::string_view, double> prefixes[] = {
                {"EXA", 1e18},  {"PETA", 1e15},  {"TERA", 1e12},   {"GIGA", 1e9},
                {"MEGA", 1e6},  {"KILO", 1e3},   {"HECTO", 1e2},   {"DECA", 1e1},
                {"DECI", 1e-1}, {"CENTI", 1e-2}, {"MILLI", 1e-3},  {"MICRO", 1e-6},
                {"NANO", 1e-9}, {"PICO", 1e-12}, {"FEMTO", 1e-15}, {"ATTO", 1e-18}};
            double p = 1.0;
            for (const auto& [n, v] : prefixes)
                if (prefix == n) p = v;
            if (name.empty()) name = std::string(prefix) + "METRE";
            return {factor * p, name};
        }
        if (auto cb = idx_.part(cur, "CONVERSION_BASED_UNIT")) {
            Cursor c(*cb, cur, file_);
            std::string n = c.str("name");
            std::transform(n.begin(), n.end(), n.begin(),
                           [](unsigned char ch) { return static_cast<char>(std::toupper(ch)); });
            if (name.empty()) name = n;
            c.comma("CONVERSION_BASED_UNIT");
            const auto m = c.opt_ref("conversion_factor");
            if (!m) return {};
            auto mw = idx_.part(*m, "LENGTH_MEASURE_WITH_UNIT");
            if (!mw || mw->find(',') == std::string_view::npos)
                mw = idx_.part(*m, "MEASURE_WITH_UNIT");
            if (!mw) return {};
            Cursor cm(*mw, *m, file_);
            factor *= cm.real("value_component");
            cm.comma("MEASURE_WITH_UNIT");
            const auto u = cm.opt_ref("unit_component");
            if (!u) return {};
            cur = *u;
            continue;
        }
        return {};
    }
    return {};
}

LengthUnit Reader::unit_of_context(uint32_t ctx) {
    const auto g = idx_.part(ctx, "GLOBAL_UNIT_ASSIGNED_CONTEXT");
    if (!g) return {};
    Cursor c(*g, ctx, file_);
    for (uint32_t u : ref_list(c, "units"))
        if (idx_.part(u, "LENGTH_UNIT"))
            if (LengthUnit lu = length_unit(u); lu.to_metre > 0) return lu;
    return {};
}

}  // namespace cad2sg::detail::ap242
