// AP242 tessellated geometry (ISO 10303-42 tessellated items in an ISO 10303-21 file), read
// without OpenCASCADE, whose 7.6 reader transfers no shape from them.
//
// Reading:
// * The whole file is read into memory; one pass indexes the DATA section: entity id ->
//   (type, parameter text). Strings ('' escapes), comments and complex instances
//   `#1=(A(...)B(...))` are understood; line breaks may fall between any two tokens. An entity
//   whose list is not closed before the next ';' (truncation, unbalanced parentheses) is an
//   InputError naming it.
// * Parameters are parsed lazily, only for the entities used, by a bounds-checked cursor;
//   nested lists are walked by loops of fixed depth and skipped with a depth counter (no
//   recursion on nesting depth).
// Semantics (ISO 10303-42):
// * tessellated face / surface set: (name, coordinates, pnmax, normals, [geometric_link],
//   pnindex, triangles | triangle_strips + triangle_fans). With a pnindex, the triangle
//   indices (1-based) address pnindex, whose values address the coordinates list; without,
//   they address the coordinates list directly. Normals: none (computed, area-weighted), one
//   for the whole face, or one per pnmax point. Strips alternate winding: triangle k is
//   (k, k+1, k+2) for even k and (k+1, k, k+2) for odd k; fans are (1, k, k+1). Triangles
//   with a repeated index are dropped (notes["degenerate_triangles"]).
// * Writers that give a pnindex yet index the coordinates directly (an index beyond the
//   pnindex length somewhere in the file) are read that way for the whole file, with a
//   warning.
// * Colours: STYLED_ITEM (or OVER_RIDING_STYLED_ITEM) on a face, else on its solid/shell ->
//   PRESENTATION_STYLE_ASSIGNMENT -> SURFACE_STYLE_USAGE -> SURFACE_SIDE_STYLE ->
//   SURFACE_STYLE_FILL_AREA -> FILL_AREA_STYLE -> FILL_AREA_STYLE_COLOUR -> COLOUR_RGB or
//   DRAUGHTING_PRE_DEFINED_COLOUR; transparency from SURFACE_STYLE_RENDERING_WITH_PROPERTIES
//   -> SURFACE_STYLE_TRANSPARENT. The file's RGB is sRGB; materials hold linear RGB (as
//   OpenCASCADE's reader gives the B-rep path).
#include "ap242_tessellated.h"

#include <fast_float/fast_float.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "cad2sg/graph/errors.h"

namespace cad2sg::detail {
namespace {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------
// Text

std::string read_whole_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string(), "cannot open the file");
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::streamoff>(in.tellg());
    if (size < 0) throw InputError(path.string(), "cannot read the file");
    std::string text(static_cast<size_t>(size), '\0');
    in.seekg(0);
    in.read(text.data(), size);
    text.resize(static_cast<size_t>(in.gcount()));
    return text;
}

bool is_space(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v'; }
bool is_ident(char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
}

/// Appends code point `cp` as UTF-8.
void append_utf8(std::string& out, uint32_t cp) {
    if (cp < 0x80) {
        out += static_cast<char>(cp);
    } else if (cp < 0x800) {
        out += static_cast<char>(0xC0 | (cp >> 6));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        out += static_cast<char>(0xE0 | (cp >> 12));
        out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
        out += static_cast<char>(0xF0 | (cp >> 18));
        out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
        out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    }
}

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

/// Decodes the Part 21 string escapes \X\hh (ISO 8859-1), \X2\hhhh...\X0\ and
/// \X4\hhhhhhhh...\X0\ into UTF-8; other text is kept. Line breaks become spaces, runs of
/// spaces collapse, the result is trimmed.
std::string decode_p21_string(std::string_view raw) {
    std::string out;
    out.reserve(raw.size());
    size_t i = 0;
    while (i < raw.size()) {
        if (raw[i] == '\\' && i + 3 < raw.size() && raw[i + 1] == 'X') {
            if (raw[i + 2] == '\\' && i + 4 < raw.size() + 1 && i + 4 < raw.size() &&
                hex_value(raw[i + 3]) >= 0 && hex_value(raw[i + 4]) >= 0) {
                append_utf8(out, static_cast<uint32_t>(hex_value(raw[i + 3]) * 16 + hex_value(raw[i + 4])));
                i += 5;
                continue;
            }
            if ((raw[i + 2] == '2' || raw[i + 2] == '4') && raw[i + 3] == '\\') {
                const size_t width = raw[i + 2] == '2' ? 4 : 8;
                size_t j = i + 4;
                std::u32string cps;
                bool ok = true;
                while (j + 3 < raw.size() + 0 && !(raw[j] == '\\' && raw[j + 1] == 'X' && raw[j + 2] == '0' && raw[j + 3] == '\\')) {
                    if (j + width > raw.size()) {
                        ok = false;
                        break;
                    }
                    uint32_t cp = 0;
                    for (size_t k = 0; k < width; ++k) {
                        const int h = hex_value(raw[j + k]);
                        if (h < 0) {
                            ok = false;
                            break;
                        }
                        cp = cp * 16 + static_cast<uint32_t>(h);
                    }
                    if (!ok) break;
                    cps.push_back(cp);
                    j += width;
                }
                if (ok && j + 3 < raw.size()) {
                    for (size_t k = 0; k < cps.size(); ++k) {
                        uint32_t cp = cps[k];
                        // UTF-16 surrogate pairs in \X2\.
                        if (cp >= 0xD800 && cp < 0xDC00 && k + 1 < cps.size() && cps[k + 1] >= 0xDC00 &&
                            cps[k + 1] < 0xE000) {
                            cp = 0x10000 + ((cp - 0xD800) << 10) + (cps[k + 1] - 0xDC00);
                            ++k;
                        }
                        append_utf8(out, cp);
                    }
                    i = j + 4;
                    continue;
                }
            }
        }
        out += raw[i];
        ++i;
    }
    // Clean: control characters to spaces, collapse runs, trim.
    std::string clean;
    clean.reserve(out.size());
    bool space = false;
    for (char c : out) {
        const bool ws = static_cast<unsigned char>(c) < 32 || c == ' ';
        if (ws) {
            space = !clean.empty();
            continue;
        }
        if (space) clean += ' ';
        space = false;
        clean += c;
    }
    return clean;
}

// ---------------------------------------------------------------------------------------
// Cursor over one entity's parameter text

class Cursor {
public:
    Cursor(std::string_view text, uint32_t id, const std::string& file)
        : p_(text.data()), e_(text.data() + text.size()), id_(id), file_(file) {}

    [[noreturn]] void fail(const std::string& what) const {
        throw InputError(file_, fmt::format("entity #{}: {}", id_, what));
    }

    void ws() {
        while (p_ < e_) {
            if (is_space(*p_)) {
                ++p_;
            } else if (*p_ == '/' && p_ + 1 < e_ && p_[1] == '*') {
                const char* c = p_ + 2;
                while (c + 1 < e_ && !(c[0] == '*' && c[1] == '/')) ++c;
                if (c + 1 >= e_) fail("unterminated comment");
                p_ = c + 2;
            } else {
                break;
            }
        }
    }
    char peek() {
        ws();
        return p_ < e_ ? *p_ : '\0';
    }
    bool at_end() {
        ws();
        return p_ >= e_;
    }
    bool accept(char c) {
        if (peek() != c) return false;
        ++p_;
        return true;
    }
    void expect(char c, const char* what) {
        if (!accept(c)) fail(fmt::format("expected {} ('{}'), found {}", what, c, found()));
    }
    /// Opens a list: true if it has elements, false if it was "()" (consumed).
    bool open_list(const char* what) {
        expect('(', what);
        return !accept(')');
    }
    /// After a list element: true if another follows, false at the list's end.
    bool next(const char* what) {
        const char c = peek();
        if (c == ',') {
            ++p_;
            return true;
        }
        if (c == ')') {
            ++p_;
            return false;
        }
        fail(fmt::format("expected ',' or ')' in {}, found {}", what, found()));
    }
    /// Consumes the separator before the next attribute.
    void comma(const char* what) { expect(',', what); }
    /// True (consumed) for the unset values '$' and '*'.
    bool null() {
        const char c = peek();
        if (c == '$' || c == '*') {
            ++p_;
            return true;
        }
        return false;
    }

    std::string_view keyword() {
        ws();
        const char* s = p_;
        while (p_ < e_ && is_ident(*p_)) ++p_;
        if (s == p_) fail(fmt::format("expected a keyword, found {}", found()));
        return {s, static_cast<size_t>(p_ - s)};
    }

    double real(const char* what) {
        ws();
        // A typed parameter: LENGTH_MEASURE(1.) etc.
        if (p_ < e_ && ((*p_ >= 'A' && *p_ <= 'Z') || *p_ == '_')) {
            keyword();
            expect('(', what);
            const double v = real(what);
            expect(')', what);
            return v;
        }
        double v = 0.0;
        const char* s = p_;
        if (s < e_ && *s == '+') ++s;
        const auto r = fast_float::from_chars(s, e_, v, fast_float::chars_format::general);
        if (r.ec != std::errc() || r.ptr == s) {
            // "1." is valid Part 21; fast_float reads it. "." or garbage is not.
            fail(fmt::format("expected a number for {}, found {}", what, found()));
        }
        p_ = r.ptr;
        return v;
    }
    int64_t integer(const char* what) {
        const double v = real(what);
        if (!std::isfinite(v) || v != std::floor(v) || std::fabs(v) > 9.0e15)
            fail(fmt::format("expected an integer for {}, found {}", what, v));
        return static_cast<int64_t>(v);
    }
    uint32_t ref(const char* what) {
        if (peek() != '#') fail(fmt::format("expected a reference (#id) for {}, found {}", what, found()));
        ++p_;
        uint64_t v = 0;
        const char* s = p_;
        while (p_ < e_ && *p_ >= '0' && *p_ <= '9' && v < 0xFFFFFFFFull) v = v * 10 + static_cast<uint64_t>(*p_++ - '0');
        if (s == p_ || v == 0 || v > 0xFFFFFFFFull) fail(fmt::format("bad reference for {}", what));
        return static_cast<uint32_t>(v);
    }
    std::optional<uint32_t> opt_ref(const char* what) {
        if (null()) return std::nullopt;
        if (peek() != '#') {
            skip();
            return std::nullopt;
        }
        return ref(what);
    }
    std::string str(const char* what) {
        if (null()) return {};
        if (peek() != '\'') fail(fmt::format("expected a string for {}, found {}", what, found()));
        ++p_;
        std::string raw;
        while (true) {
            if (p_ >= e_) fail("unterminated string");
            if (*p_ == '\'') {
                if (p_ + 1 < e_ && p_[1] == '\'') {
                    raw += '\'';
                    p_ += 2;
                    continue;
                }
                ++p_;
                break;
            }
            raw += *p_++;
        }
        return decode_p21_string(raw);
    }
    std::string_view enumeration(const char* what) {
        if (null()) return {};
        expect('.', what);
        const char* s = p_;
        while (p_ < e_ && *p_ != '.') ++p_;
        if (p_ >= e_) fail("unterminated enumeration");
        std::string_view v(s, static_cast<size_t>(p_ - s));
        ++p_;
        return v;
    }
    /// Skips one parameter of any kind (nested lists included), iteratively.
    void skip() {
        int depth = 0;
        do {
            const char c = peek();
            if (c == '\0') fail("truncated parameter list");
            if (c == '(') {
                ++p_;
                ++depth;
                continue;
            }
            if (c == ')') {
                if (depth == 0) fail("unexpected ')'");
                ++p_;
                --depth;
            } else if (c == ',') {
                if (depth == 0) fail("unexpected ','");
                ++p_;
                continue;
            } else if (c == '\'') {
                str("a string");
            } else if (c == '.') {
                enumeration("an enumeration");
            } else if (c == '#') {
                ref("a reference");
            } else if (c == '$' || c == '*') {
                ++p_;
            } else if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_') {
                keyword();  // a typed parameter; its '(' follows
                if (peek() == '(') continue;
            } else if (c == '"') {
                ++p_;
                while (p_ < e_ && *p_ != '"') ++p_;
                if (p_ >= e_) fail("unterminated binary");
                ++p_;
            } else {
                real("a number");
            }
            // After an element inside a list, a ',' or ')' follows (handled above).
        } while (depth > 0);
    }
    [[nodiscard]] const char* pos() const { return p_; }

    /// Skips `n` attributes each followed by a ','.
    void skip_attrs(int n) {
        for (int i = 0; i < n; ++i) {
            skip();
            comma("the attribute list");
        }
    }

private:
    std::string found() {
        if (p_ >= e_) return "the end of the entity";
        std::string s(p_, std::min<size_t>(12, static_cast<size_t>(e_ - p_)));
        for (char& c : s)
            if (static_cast<unsigned char>(c) < 32) c = ' ';
        return "'" + s + "'";
    }

    const char* p_;
    const char* e_;
    uint32_t id_;
    const std::string& file_;
};

// ---------------------------------------------------------------------------------------
// DATA section index

struct Rec {
    std::string_view type;    ///< empty for a complex instance
    std::string_view params;  ///< inside the outer parentheses
};

class P21Index {
public:
    P21Index(const std::string& text, const std::string& file) : file_(file) { build(text); }

    [[nodiscard]] const Rec* find(uint32_t id) const {
        auto it = map_.find(id);
        return it == map_.end() ? nullptr : &recs_[it->second];
    }
    [[nodiscard]] const Rec& get(uint32_t id, uint32_t from, const char* what) const {
        const Rec* r = find(id);
        if (!r)
            throw InputError(file_, fmt::format("entity #{}: {} #{} is not defined", from, what, id));
        return *r;
    }
    [[nodiscard]] Cursor cursor(uint32_t id) const {
        const Rec* r = find(id);
        return Cursor(r ? r->params : std::string_view{}, id, file_);
    }
    /// Ids of the entities of `type`, in file order.
    [[nodiscard]] const std::vector<uint32_t>& of_type(std::string_view type) const {
        static const std::vector<uint32_t> none;
        auto it = by_type_.find(type);
        return it == by_type_.end() ? none : it->second;
    }
    /// The parameter text of the part `type` of complex instance `id` (or of the simple
    /// instance `id` when it has that type), if it has one.
    [[nodiscard]] std::optional<std::string_view> part(uint32_t id, std::string_view type) const {
        const Rec* r = find(id);
        if (!r) return std::nullopt;
        if (!r->type.empty()) {
            if (r->type == type) return r->params;
            return std::nullopt;
        }
        Cursor c(r->params, id, file_);
        while (!c.at_end()) {
            const std::string_view k = c.keyword();
            c.ws();
            const char* s = c.pos();
            if (c.peek() != '(') c.fail(fmt::format("expected '(' after {}", k));
            c.skip();
            const char* e = c.pos();
            if (k == type) return std::string_view(s + 1, static_cast<size_t>(e - s - 2));
        }
        return std::nullopt;
    }
    [[nodiscard]] size_t size() const { return recs_.size(); }
    [[nodiscard]] const std::string& file() const { return file_; }
    int64_t duplicates = 0;

private:
    void build(const std::string& text);

    const std::string& file_;
    std::vector<Rec> recs_;
    std::unordered_map<uint32_t, uint32_t> map_;
    std::unordered_map<std::string_view, std::vector<uint32_t>> by_type_;
};


void P21Index::build(const std::string& text) {
    const char* const b = text.data();
    const char* const e = b + text.size();
    const char* p = b;
    auto skip_string = [&](uint32_t id) {
        ++p;
        while (p < e) {
            if (*p == '\'') {
                if (p + 1 < e && p[1] == '\'') {
                    p += 2;
                    continue;
                }
                ++p;
                return;
            }
            ++p;
        }
        throw InputError(file_, id ? fmt::format("entity #{}: unterminated string", id)
                                   : std::string("unterminated string in the header"));
    };
    auto skip_comment = [&](uint32_t id) {
        const char* q = p + 2;
        while (q + 1 < e && !(q[0] == '*' && q[1] == '/')) ++q;
        if (q + 1 >= e)
            throw InputError(file_, id ? fmt::format("entity #{}: unterminated comment", id)
                                       : std::string("unterminated comment"));
        p = q + 2;
    };
    // The DATA section starts after "DATA;" outside strings and comments.
    const char* data = nullptr;
    while (p < e && !data) {
        const char c = *p;
        if (c == '\'') {
            skip_string(0);
        } else if (c == '/' && p + 1 < e && p[1] == '*') {
            skip_comment(0);
        } else if (c == 'D' && e - p >= 4 && std::memcmp(p, "DATA", 4) == 0 &&
                   (p == b || !is_ident(p[-1]))) {
            const char* q = p + 4;
            while (q < e && is_space(*q)) ++q;
            if (q < e && *q == ';') data = q + 1;
            p = q;
        } else {
            ++p;
        }
    }
    if (!data) throw InputError(file_, "no DATA section");
    p = data;
    auto skip_ws = [&](uint32_t id) {
        while (p < e) {
            if (is_space(*p))
                ++p;
            else if (*p == '/' && p + 1 < e && p[1] == '*')
                skip_comment(id);
            else
                break;
        }
    };
    uint32_t last = 0;
    recs_.reserve(text.size() / 64);
    map_.reserve(text.size() / 64);
    while (true) {
        skip_ws(last);
        if (p >= e) throw InputError(file_, "truncated: the DATA section has no ENDSEC");
        if (e - p >= 6 && std::memcmp(p, "ENDSEC", 6) == 0) break;
        if (*p != '#')
            throw InputError(file_, fmt::format("unexpected text in the DATA section {}: '{}'",
                                                last ? fmt::format("after entity #{}", last)
                                                     : std::string("at its start"),
                                                std::string(p, std::min<size_t>(16, static_cast<size_t>(e - p)))));
        ++p;
        uint64_t id = 0;
        const char* digits = p;
        while (p < e && *p >= '0' && *p <= '9' && id <= 0xFFFFFFFFull) id = id * 10 + static_cast<uint64_t>(*p++ - '0');
        if (p == digits || id == 0 || id > 0xFFFFFFFFull)
            throw InputError(file_, fmt::format("bad entity id after entity #{}", last));
        const auto id32 = static_cast<uint32_t>(id);
        skip_ws(id32);
        if (p >= e || *p != '=') throw InputError(file_, fmt::format("entity #{}: expected '='", id32));
        ++p;
        skip_ws(id32);
        Rec r;
        if (p < e && *p != '(') {
            const char* s = p;
            while (p < e && is_ident(*p)) ++p;
            if (s == p) throw InputError(file_, fmt::format("entity #{}: expected an entity type", id32));
            r.type = std::string_view(s, static_cast<size_t>(p - s));
            skip_ws(id32);
            if (p >= e || *p != '(')
                throw InputError(file_, fmt::format("entity #{}: expected '(' after {}", id32, r.type));
        }
        if (p >= e) throw InputError(file_, fmt::format("entity #{}: truncated", id32));
        const char* open = p;
        int64_t depth = 0;
        while (p < e) {
            const char c = *p;
            if (c == '\'') {
                skip_string(id32);
            } else if (c == '/' && p + 1 < e && p[1] == '*') {
                skip_comment(id32);
            } else if (c == '(') {
                ++depth;
                ++p;
            } else if (c == ')') {
                --depth;
                ++p;
                if (depth == 0) break;
            } else if (c == ';') {
                throw InputError(file_, fmt::format("entity #{}: a parameter list is not closed before "
                                                    "';' (truncated or unbalanced parentheses)",
                                                    id32));
            } else {
                ++p;
            }
        }
        if (depth != 0)
            throw InputError(file_, fmt::format("entity #{}: truncated: the file ends inside its "
                                                "parameter list",
                                                id32));
        r.params = std::string_view(open + 1, static_cast<size_t>(p - 1 - (open + 1)));
        skip_ws(id32);
        if (p >= e || *p != ';')
            throw InputError(file_, fmt::format("entity #{}: expected ';' after its parameters", id32));
        ++p;
        if (!map_.emplace(id32, static_cast<uint32_t>(recs_.size())).second) {
            ++duplicates;  // the first definition is kept
        } else {
            recs_.push_back(r);
            by_type_[r.type].push_back(id32);
        }
        last = id32;
    }
}

// ---------------------------------------------------------------------------------------
// The reader

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }
bool ends_with(std::string_view s, std::string_view p) {
    return s.size() >= p.size() && s.substr(s.size() - p.size()) == p;
}

bool is_face_type(std::string_view t) {
    return t == "TRIANGULATED_FACE" || t == "COMPLEX_TRIANGULATED_FACE" ||
           t == "TRIANGULATED_SURFACE_SET" || t == "COMPLEX_TRIANGULATED_SURFACE_SET";
}
bool is_group_type(std::string_view t) { return t == "TESSELLATED_SOLID" || t == "TESSELLATED_SHELL"; }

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

float srgb_to_linear(float c) {
    c = std::clamp(c, 0.0f, 1.0f);
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

class Reader {
public:
    Reader(const std::filesystem::path& path, ImportReport& report)
        : file_(path.string()), text_(read_whole_file(path)), idx_(text_, file_), report_(report) {}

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
    std::string text_;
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

const std::vector<glm::dvec3>& Reader::coords(uint32_t id, uint32_t face) {
    auto it = coords_.find(id);
    if (it != coords_.end()) return it->second;
    const Rec& r = idx_.get(id, face, "coordinates list");
    if (r.type != "COORDINATES_LIST")
        throw InputError(file_, fmt::format("entity #{}: coordinates #{} is a {}, not a COORDINATES_LIST",
                                            face, id, r.type.empty() ? "complex entity" : std::string(r.type)));
    Cursor c = idx_.cursor(id);
    c.str("name");
    c.comma("COORDINATES_LIST");
    const int64_t n = c.null() ? -1 : c.integer("npoints");
    c.comma("COORDINATES_LIST");
    std::vector<glm::dvec3> pts;
    if (n > 0) pts.reserve(static_cast<size_t>(std::min<int64_t>(n, 1 << 26)));
    if (c.open_list("position_coords")) do {
            pts.push_back(vec3(c, "a point"));
        } while (c.next("position_coords"));
    if (n >= 0 && static_cast<size_t>(n) != pts.size()) {
        report_.warn(fmt::format("COORDINATES_LIST #{} declares {} points and lists {}", id, n, pts.size()));
        ++report_.counts["reader_warnings"];
    }
    return coords_.emplace(id, std::move(pts)).first->second;
}

FaceGeom Reader::parse_face(uint32_t id) {
    const Rec& r = idx_.get(id, id, "face");
    const bool complex = starts_with(r.type, "COMPLEX_");
    const bool has_link = ends_with(r.type, "_FACE");
    Cursor c = idx_.cursor(id);
    FaceGeom f;
    const char* what = "the face's attributes";
    f.name = c.str("name");
    c.comma(what);
    f.coords = c.ref("coordinates");
    c.comma(what);
    f.pnmax = c.null() ? 0 : c.integer("pnmax");
    c.comma(what);
    if (!c.null() && c.open_list("normals")) do {
            f.normals.push_back(vec3(c, "a normal"));
        } while (c.next("normals"));
    c.comma(what);
    if (has_link) {
        c.skip();
        c.comma(what);
    }
    if (!c.null() && c.open_list("pnindex")) do {
            f.pnindex.push_back(c.integer("pnindex"));
        } while (c.next("pnindex"));
    c.comma(what);
    auto add = [&](int64_t a, int64_t b, int64_t d) {
        if (a == b || b == d || a == d) {
            ++f.degenerate;
            return;
        }
        f.tris.push_back({a, b, d});
    };
    std::vector<int64_t> run;
    auto read_run = [&](const char* w) {
        run.clear();
        if (!c.null() && c.open_list(w)) do {
                run.push_back(c.integer(w));
            } while (c.next(w));
    };
    if (!complex) {
        if (!c.null() && c.open_list("triangles")) do {
                read_run("a triangle");
                if (run.size() != 3) c.fail(fmt::format("a triangle has {} indices", run.size()));
                add(run[0], run[1], run[2]);
            } while (c.next("triangles"));
    } else {
        if (!c.null() && c.open_list("triangle_strips")) do {
                read_run("a triangle strip");
                for (size_t k = 0; k + 2 < run.size(); ++k) {
                    if (k % 2 == 0)
                        add(run[k], run[k + 1], run[k + 2]);
                    else
                        add(run[k + 1], run[k], run[k + 2]);
                }
            } while (c.next("triangle_strips"));
        c.comma(what);
        if (!c.null() && c.open_list("triangle_fans")) do {
                read_run("a triangle fan");
                for (size_t k = 1; k + 1 < run.size(); ++k) add(run[0], run[k], run[k + 1]);
            } while (c.next("triangle_fans"));
    }
    if (!c.at_end()) c.fail("unexpected parameters after the triangles");
    return f;
}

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
            {"red", {1, 0, 0}},    {"green", {0, 1, 0}},   {"blue", {0, 0, 1}},  {"yellow", {1, 1, 0}},
            {"magenta", {1, 0, 1}}, {"cyan", {0, 1, 1}},   {"black", {0, 0, 0}}, {"white", {1, 1, 1}}};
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
    if (t != "PRESENTATION_STYLE_ASSIGNMENT" && t != "PRESENTATION_STYLE_BY_CONTEXT") return std::nullopt;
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
            } else if (stt == "SURFACE_STYLE_RENDERING_WITH_PROPERTIES" || stt == "SURFACE_STYLE_RENDERING") {
                cst.skip();
                cst.comma(std::string(stt).c_str());
                if (const auto col = cst.opt_ref("surface_colour"))
                    if (auto v = colour_of(*col); v && !rendering) rendering = v;
                if (stt == "SURFACE_STYLE_RENDERING_WITH_PROPERTIES") {
                    cst.comma("SURFACE_STYLE_RENDERING_WITH_PROPERTIES");
                    for (uint32_t prop : ref_list(cst, "properties")) {
                        if (type_of(prop) != "SURFACE_STYLE_TRANSPARENT") continue;
                        Cursor ct = idx_.cursor(prop);
                        opacity = 1.0f - std::clamp(static_cast<float>(ct.real("transparency")), 0.0f, 1.0f);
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
        } else if (starts_with(t, "PRODUCT_DEFINITION") && !starts_with(t, "PRODUCT_DEFINITION_FORMATION") &&
                   !starts_with(t, "PRODUCT_DEFINITION_CONTEXT")) {
            c.skip_attrs(2);
            const auto pdf = c.opt_ref("formation");
            if (!pdf || !starts_with(type_of(*pdf), "PRODUCT_DEFINITION_FORMATION")) return std::nullopt;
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
                {"EXA", 1e18},  {"PETA", 1e15},  {"TERA", 1e12}, {"GIGA", 1e9},   {"MEGA", 1e6},  {"KILO", 1e3},
                {"HECTO", 1e2}, {"DECA", 1e1},   {"DECI", 1e-1}, {"CENTI", 1e-2}, {"MILLI", 1e-3}, {"MICRO", 1e-6},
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
            std::transform(n.begin(), n.end(), n.begin(), [](unsigned char ch) { return static_cast<char>(std::toupper(ch)); });
            if (name.empty()) name = n;
            c.comma("CONVERSION_BASED_UNIT");
            const auto m = c.opt_ref("conversion_factor");
            if (!m) return {};
            auto mw = idx_.part(*m, "LENGTH_MEASURE_WITH_UNIT");
            if (!mw || mw->find(',') == std::string_view::npos) mw = idx_.part(*m, "MEASURE_WITH_UNIT");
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

void Reader::collect_parts() {
    // Faces of TESSELLATED_GEOMETRIC_SETs are PMI presentation, not the part's shape.
    std::unordered_set<uint32_t> annotation;
    for (uint32_t id : idx_.of_type("TESSELLATED_GEOMETRIC_SET")) {
        Cursor c = idx_.cursor(id);
        c.str("name");
        c.comma("TESSELLATED_GEOMETRIC_SET");
        for (uint32_t item : ref_list(c, "children"))
            if (is_face_type(type_of(item))) annotation.insert(item);
    }
    // Representations listing tessellated items.
    std::unordered_map<uint32_t, std::vector<uint32_t>> reps_of_item;
    std::vector<std::pair<uint32_t, std::vector<uint32_t>>> rep_items;
    for (const char* type : {"TESSELLATED_SHAPE_REPRESENTATION", "SHAPE_REPRESENTATION"}) {
        for (uint32_t id : idx_.of_type(type)) {
            Cursor c = idx_.cursor(id);
            c.str("name");
            c.comma(type);
            std::vector<uint32_t> items = ref_list(c, "items");
            c.comma(type);
            if (auto ctx = c.opt_ref("context_of_items")) rep_context_[id] = *ctx;
            bool any = false;
            for (uint32_t it : items) {
                const std::string_view t = type_of(it);
                if (is_face_type(t) || is_group_type(t)) {
                    reps_of_item[it].push_back(id);
                    any = true;
                }
            }
            if (any) rep_items.emplace_back(id, std::move(items));
        }
    }
    std::unordered_set<uint32_t> grouped;
    // Solids and shells, in file order.
    std::vector<uint32_t> groups = idx_.of_type("TESSELLATED_SOLID");
    const auto& shells = idx_.of_type("TESSELLATED_SHELL");
    groups.insert(groups.end(), shells.begin(), shells.end());
    std::sort(groups.begin(), groups.end(), [&](uint32_t a, uint32_t b) {
        return idx_.find(a)->params.data() < idx_.find(b)->params.data();
    });
    for (uint32_t id : groups) {
        Cursor c = idx_.cursor(id);
        Part p;
        p.id = id;
        p.name = c.str("name");
        c.comma("the items");
        for (uint32_t item : ref_list(c, "items")) {
            if (!idx_.find(item))
                throw InputError(file_, fmt::format("entity #{}: item #{} is not defined", id, item));
            if (is_face_type(type_of(item))) {
                if (annotation.count(item)) continue;
                p.faces.push_back(item);
                grouped.insert(item);
            } else {
                ++non_face_items_;
            }
        }
        if (auto it = reps_of_item.find(id); it != reps_of_item.end()) p.reps = it->second;
        parts_.push_back(std::move(p));
    }
    // Faces listed directly by a representation: one part per representation.
    for (const auto& [rep, items] : rep_items) {
        Part p;
        p.id = rep;
        for (uint32_t item : items)
            if (is_face_type(type_of(item)) && !grouped.count(item) && !annotation.count(item)) {
                p.faces.push_back(item);
                grouped.insert(item);
            }
        if (p.faces.empty()) continue;
        Cursor c = idx_.cursor(rep);
        p.name = c.str("name");
        p.reps = {rep};
        parts_.push_back(std::move(p));
    }
    // Faces no one groups.
    Part loose;
    for (std::string_view t : {"TRIANGULATED_FACE", "COMPLEX_TRIANGULATED_FACE", "TRIANGULATED_SURFACE_SET",
                               "COMPLEX_TRIANGULATED_SURFACE_SET"})
        for (uint32_t id : idx_.of_type(t)) {
            if (annotation.count(id)) {
                ++annotation_items_;
                continue;
            }
            if (!grouped.count(id)) loose.faces.push_back(id);
        }
    if (!loose.faces.empty()) {
        std::sort(loose.faces.begin(), loose.faces.end(), [&](uint32_t a, uint32_t b) {
            return idx_.find(a)->params.data() < idx_.find(b)->params.data();
        });
        loose.name = "tessellated faces";
        parts_.push_back(std::move(loose));
    }
}

bool Reader::detect_direct_indexing() {
    // A face with a pnindex whose triangles index beyond it: the writer indexed the
    // coordinates list directly. Cheap: only faces with a pnindex are looked at.
    for (const Part& p : parts_)
        for (uint32_t f : p.faces) {
            const FaceGeom g = parse_face(f);
            if (g.pnindex.empty()) continue;
            const auto n = static_cast<int64_t>(g.pnindex.size());
            for (const auto& t : g.tris)
                for (int64_t i : t)
                    if (i > n) return true;
        }
    return false;
}

Material to_material(const std::optional<StyleColor>& c) {
    Material m;
    if (!c) {
        m.name = "default";
        return m;
    }
    m.base_color = glm::vec3(srgb_to_linear(c->srgb.r), srgb_to_linear(c->srgb.g), srgb_to_linear(c->srgb.b));
    m.opacity = std::clamp(c->opacity, 0.0f, 1.0f);
    m.name = fmt::format("color_{:02x}{:02x}{:02x}", int(std::lround(m.base_color.r * 255)),
                         int(std::lround(m.base_color.g * 255)), int(std::lround(m.base_color.b * 255)));
    if (m.opacity < 1.0f) m.name += fmt::format("_a{:02x}", int(std::lround(m.opacity * 255)));
    return m;
}

Scene Reader::build(double fallback_unit_to_metre) {
    read_styles();
    link_products();
    const bool direct = detect_direct_indexing();
    if (direct) {
        report_.warn("tessellated faces index their coordinates directly although they give a pnindex "
                     "(non-conforming writer): read that way");
        ++report_.counts["reader_warnings"];
    }
    // The file-wide length unit: the first context that declares one.
    LengthUnit file_unit;
    for (uint32_t ctx : idx_.of_type(""))
        if (idx_.part(ctx, "GLOBAL_UNIT_ASSIGNED_CONTEXT")) {
            file_unit = unit_of_context(ctx);
            if (file_unit.to_metre > 0) break;
        }
    if (file_unit.to_metre <= 0) {
        file_unit.to_metre = fallback_unit_to_metre > 0 ? fallback_unit_to_metre : 0.001;
        file_unit.name = report_.unit.empty() ? "MILLIMETRE" : report_.unit;
    }
    report_.unit = file_unit.name;
    report_.unit_to_metre = file_unit.to_metre;

    SceneBuilder b("root");
    std::unordered_map<uint32_t, uint32_t> product_node;
    int64_t faces_read = 0, triangles = 0, degenerate = 0, empty_parts = 0, computed_normal_faces = 0;
    const StyleColor* none = nullptr;
    (void)none;
    for (const Part& part : parts_) {
        // Product, unit.
        std::optional<std::pair<uint32_t, std::string>> product;
        double to_m = file_unit.to_metre;
        for (uint32_t rep : part.reps) {
            if (!product) product = product_of_rep(rep);
            if (auto ctx = rep_context_.find(rep); ctx != rep_context_.end()) {
                const LengthUnit lu = unit_of_context(ctx->second);
                if (lu.to_metre > 0) to_m = lu.to_metre;
            }
        }
        std::optional<StyleColor> part_colour;
        if (auto it = item_colour_.find(part.id); it != item_colour_.end()) part_colour = it->second;
        if (!part_colour)
            for (uint32_t rep : part.reps)
                if (auto it = item_colour_.find(rep); it != item_colour_.end()) part_colour = it->second;

        std::vector<glm::dvec3> pos;
        std::vector<glm::vec3> nrm;
        struct Tri {
            uint32_t v[3];
            int32_t material;
        };
        std::vector<Tri> tris;
        std::unordered_map<int64_t, uint32_t> vmap;
        for (uint32_t fid : part.faces) {
            const FaceGeom f = parse_face(fid);
            ++faces_read;
            degenerate += f.degenerate;
            const std::vector<glm::dvec3>& pts = coords(f.coords, fid);
            const auto npts = static_cast<int64_t>(pts.size());
            const auto npn = static_cast<int64_t>(f.pnindex.size());
            std::optional<StyleColor> colour = part_colour;
            if (auto it = item_colour_.find(fid); it != item_colour_.end()) colour = it->second;
            const auto mat = static_cast<int32_t>(b.add_material(to_material(colour)));
            // Normal slot of each point: direct indexing addresses normals by pnindex position.
            std::unordered_map<int64_t, int64_t> pn_pos;
            if (direct && npn > 0)
                for (int64_t k = 0; k < npn; ++k) pn_pos.emplace(f.pnindex[static_cast<size_t>(k)], k);
            const int64_t slots = (!direct && npn > 0) ? npn : npts;
            const auto nn = static_cast<int64_t>(f.normals.size());
            bool file_normals = nn == 1 || (nn > 0 && nn >= std::min<int64_t>(slots, f.pnmax > 0 ? f.pnmax : slots));
            if (nn > 0 && !file_normals) {
                report_.warn(fmt::format("face #{}: {} normals for {} points: normals computed", fid, nn, slots));
                ++report_.counts["reader_warnings"];
            }
            vmap.clear();
            const auto v0 = static_cast<uint32_t>(pos.size());
            const size_t t0 = tris.size();
            auto vertex = [&](int64_t t) -> uint32_t {
                int64_t coord = 0, slot = 0;
                if (!direct && npn > 0) {
                    if (t < 1 || t > npn)
                        throw InputError(file_, fmt::format("entity #{}: triangle index {} outside its pnindex (1..{})",
                                                            fid, t, npn));
                    coord = f.pnindex[static_cast<size_t>(t - 1)];
                    slot = t - 1;
                } else {
                    coord = t;
                    slot = t - 1;
                    if (direct && npn > 0) {
                        auto it = pn_pos.find(t);
                        slot = it == pn_pos.end() ? -1 : it->second;
                    }
                }
                if (coord < 1 || coord > npts)
                    throw InputError(file_, fmt::format("entity #{}: point index {} outside coordinates list #{} "
                                                        "(1..{})",
                                                        fid, coord, f.coords, npts));
                auto [it, fresh] = vmap.emplace(coord * 4 + 0, static_cast<uint32_t>(pos.size()));
                if (fresh) {
                    pos.push_back(pts[static_cast<size_t>(coord - 1)] * to_m);
                    glm::dvec3 n(0.0);
                    if (file_normals) {
                        if (nn == 1)
                            n = f.normals[0];
                        else if (slot >= 0 && slot < nn)
                            n = f.normals[static_cast<size_t>(slot)];
                    }
                    const double len = glm::length(n);
                    nrm.push_back(len > 0 ? glm::vec3(n / len) : glm::vec3(0.0f));
                }
                return it->second;
            };
            for (const auto& t : f.tris) {
                Tri tri{{vertex(t[0]), vertex(t[1]), vertex(t[2])}, mat};
                if (tri.v[0] == tri.v[1] || tri.v[1] == tri.v[2] || tri.v[0] == tri.v[2]) {
                    ++degenerate;
                    continue;
                }
                tris.push_back(tri);
            }
            // Area-weighted normals where the file gives none (or unusable ones).
            bool need = !file_normals;
            for (size_t v = v0; v < pos.size() && !need; ++v)
                if (nrm[v] == glm::vec3(0.0f)) need = true;
            if (need) {
                ++computed_normal_faces;
                std::vector<glm::dvec3> acc(pos.size() - v0, glm::dvec3(0.0));
                for (size_t k = t0; k < tris.size(); ++k) {
                    const Tri& tr = tris[k];
                    const glm::dvec3 w = glm::cross(pos[tr.v[1]] - pos[tr.v[0]], pos[tr.v[2]] - pos[tr.v[0]]);
                    for (uint32_t v : tr.v) acc[v - v0] += w;
                }
                for (size_t v = v0; v < pos.size(); ++v) {
                    if (file_normals && nrm[v] != glm::vec3(0.0f)) continue;
                    const double len = glm::length(acc[v - v0]);
                    nrm[v] = len > 0 ? glm::vec3(acc[v - v0] / len) : glm::vec3(0.0f, 0.0f, 1.0f);
                }
            }
        }
        const std::string name = !part.name.empty()           ? part.name
                                 : product && part.reps.size() ? product->second
                                 : part.id                     ? fmt::format("tessellated part #{}", part.id)
                                                               : std::string("tessellated faces");
        if (tris.empty()) {
            ++empty_parts;
            continue;
        }
        triangles += static_cast<int64_t>(tris.size());
        Aabb box;
        for (const auto& p : pos) box.extend(p);
        const glm::dvec3 centre = box.center();
        Mesh m;
        m.name = name;
        m.positions.reserve(pos.size());
        for (const auto& p : pos) m.positions.emplace_back(glm::vec3(p - centre));
        m.normals = std::move(nrm);
        std::stable_sort(tris.begin(), tris.end(), [](const Tri& a, const Tri& c) { return a.material < c.material; });
        m.indices.reserve(tris.size() * 3);
        for (const Tri& t : tris) {
            if (m.primitives.empty() || m.primitives.back().material != t.material)
                m.primitives.push_back({static_cast<uint32_t>(m.indices.size()), 0, t.material});
            m.indices.insert(m.indices.end(), {t.v[0], t.v[1], t.v[2]});
            m.primitives.back().index_count += 3;
        }
        m.compute_bounds();
        const auto mesh_id = static_cast<int32_t>(b.add_mesh(std::move(m)));
        uint32_t parent = 0;
        if (product) {
            auto it = product_node.find(product->first);
            if (it == product_node.end())
                it = product_node.emplace(product->first, b.add_node(0, NodeKind::Group, product->second, glm::dmat4(1.0), -1,
                                                                     fmt::format("#{}", product->first)))
                         .first;
            parent = it->second;
        }
        b.add_node(parent, NodeKind::Geometry, name, glm::translate(glm::dmat4(1.0), centre), mesh_id,
                   part.id ? fmt::format("#{}", part.id) : std::string());
    }
    if (triangles == 0)
        throw InputError(file_, "no geometry: the tessellated items hold no triangle");
    if (degenerate) b.notes()["degenerate_triangles"] = degenerate;
    if (annotation_items_) b.notes()["tessellated_annotation_items"] = annotation_items_;
    if (non_face_items_) b.notes()["tessellated_non_face_items"] = non_face_items_;
    if (empty_parts) b.notes()["untriangulated_parts"] = empty_parts;
    if (idx_.duplicates) {
        report_.warn(fmt::format("{} entity ids defined twice (the first kept)", idx_.duplicates));
        report_.counts["syntax_errors"] += idx_.duplicates;
    }
    report_.counts["tessellated_faces"] = faces_read;
    report_.counts["tessellated_triangles"] = triangles;
    report_.counts["tessellated_parts"] = static_cast<int64_t>(parts_.size()) - empty_parts;
    report_.counts["tessellated_computed_normals_faces"] = computed_normal_faces;
    return b.build(file_);
}

}  // namespace

namespace {

/// True if any of the keywords `words` occurs whole in the file (read in chunks, matches
/// across chunk edges).
bool file_contains_any(const std::filesystem::path& path, std::initializer_list<std::string_view> words) {
    std::ifstream in(path, std::ios::binary);
    constexpr size_t kChunk = 1 << 20;
    constexpr size_t kKeep = 32;
    std::string buf(kChunk + kKeep, '\0');
    size_t carry = 0;
    while (in) {
        in.read(buf.data() + carry, static_cast<std::streamsize>(kChunk));
        const size_t n = carry + static_cast<size_t>(in.gcount());
        const std::string_view text(buf.data(), n);
        for (std::string_view w : words)
            for (size_t at = text.find(w); at != std::string_view::npos; at = text.find(w, at + 1))
                // A whole keyword: GEOMETRIC_SET, not TESSELLATED_GEOMETRIC_SET.
                if ((at == 0 || !is_ident(text[at - 1])) &&
                    (at + w.size() >= text.size() || !is_ident(text[at + w.size()])))
                    return true;
        carry = std::min(n, kKeep);
        std::memmove(buf.data(), buf.data() + n - carry, carry);
    }
    return false;
}

}  // namespace

bool Ap242Tessellated::contains_brep(const std::filesystem::path& path) {
    return file_contains_any(path, {"ADVANCED_FACE", "FACE_SURFACE", "FACE_OUTER_BOUND", "FACE_BOUND",
                                    "POLY_LOOP", "EDGE_LOOP", "VERTEX_LOOP", "GEOMETRIC_CURVE_SET",
                                    "GEOMETRIC_SET"});
}

bool Ap242Tessellated::contains_tessellation(const std::filesystem::path& path) {
    return file_contains_any(path, {"TRIANGULATED_FACE", "COMPLEX_TRIANGULATED_FACE", "TRIANGULATED_SURFACE_SET",
                                    "COMPLEX_TRIANGULATED_SURFACE_SET"});
}

Scene Ap242Tessellated::read(const std::filesystem::path& path, double fallback_unit_to_metre,
                             ImportReport& report) {
    const auto t0 = Clock::now();
    Reader reader(path, report);
    reader.collect_parts();
    const auto t1 = Clock::now();
    Scene s = reader.build(fallback_unit_to_metre);
    const auto t2 = Clock::now();
    report.format = "STEP";
    report.read_seconds += std::chrono::duration<double>(t1 - t0).count();
    report.build_seconds += std::chrono::duration<double>(t2 - t1).count();
    spdlog::debug("{}: {} tessellated triangles in {:.3f} s", path.string(),
                  report.counts["tessellated_triangles"], std::chrono::duration<double>(t2 - t0).count());
    return s;
}

int64_t Ap242Tessellated::count_items(const std::filesystem::path& path) {
    try {
        ImportReport scratch;
        Reader reader(path, scratch);
        reader.collect_parts();
        return static_cast<int64_t>(reader.parts().size());
    } catch (const InputError& e) {
        spdlog::debug("{}", e.what());
        return 0;
    }
}

}  // namespace cad2sg::detail
