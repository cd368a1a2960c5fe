// Wavefront OBJ: parallel parse of an in-memory buffer, then one part builder per part.
//
// Size: about 920 lines, over the ~600 of STYLE.md, kept in one file for now: its stages
// share the chunk and corner layouts declared here, and the hostile-input work (issue 17:
// mtllib confinement, Latin-1 names, malformed exponents) is editing its statement parser;
// after that lands, the statement parser and the count/fill passes go to files of their own.
//
//   1. Chunks: the buffer is cut at logical line starts (a line ending in `\` continues on
//      the next one) into several chunks per thread.
//   2. Count pass (parallel): each chunk counts its newlines and its v / vt / vn statements,
//      so every chunk knows its first line number and where its vertices go in the global
//      arrays, and every index can be range-checked while parsing.
//   3. Parse pass (parallel): each chunk parses straight into the global attribute arrays
//      and its own face list (indices resolved to global zero-based ones, relative indices
//      included). The first failure in file order is reported.
//   4. Merge (sequential, cheap): o / g / usemtl events of all chunks in file order become
//      parts made of face segments; MTL files are read.
//   5. Build (parallel over parts, obj_mesh.cpp); a chunk's faces are freed as soon as the
//      last part using them is built, which bounds peak memory.
#include <fast_float/fast_float.h>

#include <glm/gtc/matrix_transform.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/parallel.h"
#include "obj_internal.h"
#include "obj_parser.h"

namespace cad2sg::obj {
using namespace detail;

namespace {

/// Bytes a chunk parses between two calls of ReadOptions::release (and abort checks).
constexpr uint64_t kReleaseBytes = 8u << 20;

/// Asks for transparent huge pages on a large buffer: first-touch page faults are a large
/// part of parsing time (4 KiB each otherwise, and expensive in virtual machines).
void advise_huge(const void* data, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes < (size_t(4) << 20)) return;
    const uintptr_t huge = uintptr_t(2) << 20;
    const uintptr_t lo = (reinterpret_cast<uintptr_t>(data) + huge - 1) & ~(huge - 1);
    const uintptr_t hi = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(huge - 1);
    if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
    (void)data;
    (void)bytes;
#endif
}

/// Reserves room for `n` elements. No huge pages here: the partly used last huge page of
/// every chunk's arrays would add up to megabytes of resident memory per chunk.
template <class T>
void reserve_room(std::vector<T>& v, size_t n) {
    v.reserve(n);
}

struct ParseFailure {
    uint64_t line;
    std::string message;
};

inline bool is_blank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}
inline bool ends_keyword(char c) { return is_blank(c) || c == '\n' || c == '\\'; }

/// True if the physical line ending at the newline `nl` continues on the next one, i.e.
/// ends with `\` (before an optional CR). `tb` is the start of the whole text.
inline bool continued_at(const char* tb, const char* nl) {
    const char* q = nl;
    if (q > tb && q[-1] == '\r') --q;
    return q > tb && q[-1] == '\\';
}

enum class Kw : uint8_t { Other, V, Vt, Vn };

/// The class of the statement at logical line start `p` (line end `le`); both passes use
/// this so that their vertex counts agree.
inline Kw classify(const char* p, const char* le) {
    while (p < le && is_blank(*p)) ++p;
    if (p == le || *p != 'v') return Kw::Other;
    const char* k = p;
    while (p < le && !ends_keyword(*p)) ++p;
    const size_t n = static_cast<size_t>(p - k);
    if (n == 1) return Kw::V;
    if (n == 2 && k[1] == 't') return Kw::Vt;
    if (n == 2 && k[1] == 'n') return Kw::Vn;
    return Kw::Other;
}

struct ChunkCounts {
    uint64_t lines = 0, v = 0, vt = 0, vn = 0;
};

/// The start of the first logical line at or after `pos` (or `size`).
uint64_t next_logical_start(std::string_view text, uint64_t pos) {
    if (pos == 0) return 0;
    const char* tb = text.data();
    const char* e = tb + text.size();
    const char* p = tb + pos - 1;
    for (;;) {
        const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(e - p)));
        if (!nl) return text.size();
        if (!continued_at(tb, nl)) return static_cast<uint64_t>(nl + 1 - tb);
        p = nl + 1;
    }
}

ChunkCounts count_chunk(const char* tb, const char* b, const char* e) {
    ChunkCounts c;
    // One statement per newline: classify the line after it (unless the newline is escaped).
    // `classify` stops at the next newline by itself, so the chunk end bounds it.
    auto line_start = [&](const char* p) {
        switch (classify(p, e)) {
            case Kw::V:
                ++c.v;
                break;
            case Kw::Vt:
                ++c.vt;
                break;
            case Kw::Vn:
                ++c.vn;
                break;
            case Kw::Other:
                break;
        }
    };
    auto newline = [&](const char* nl) {
        ++c.lines;
        if (!continued_at(tb, nl) && nl + 1 < e) line_start(nl + 1);
    };
    if (b < e) line_start(b);
    const char* p = b;
#if defined(__SSE2__)
    // 16 bytes at a time: a bit mask of the newlines, then one step per newline.
    const __m128i lf = _mm_set1_epi8('\n');
    for (; p + 16 <= e; p += 16) {
        unsigned mask = static_cast<unsigned>(_mm_movemask_epi8(
            _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)), lf)));
        while (mask) {
            newline(p + __builtin_ctz(mask));
            mask &= mask - 1;
        }
    }
#endif
    for (; p < e; ++p)
        if (*p == '\n') newline(p);
    return c;
}

enum class EventKind : uint8_t { Object, Group, Material };

struct Event {
    uint32_t face = 0;  ///< faces of the chunk read before this statement
    EventKind kind = EventKind::Object;
    std::string name;
    uint64_t line = 0;
};

struct ColorEntry {
    uint32_t v;
    float rgb[3];
};

/// Skipped statements of one kind: how many, the first one's line and keyword.
struct Skipped {
    int64_t count = 0;
    uint64_t first_line = 0;
    std::string example;
};

struct ChunkResult {
    ChunkFaces faces;
    std::vector<Event> events;
    std::vector<std::pair<std::string, uint64_t>> mtllibs;
    std::vector<ColorEntry> colors;
    std::map<std::string, Skipped> skipped;  ///< by kind: "l", "p", "unsupported", "unknown"
    std::optional<ParseFailure> failure;
};

/// Totals and global write positions of one chunk.
struct ChunkPlan {
    const char* begin;
    const char* end;
    uint64_t first_line;
    uint64_t v0, vt0, vn0;  ///< global index of the chunk's first v / vt / vn
    ChunkCounts counts;
};

/// Whether `s` is valid UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
bool valid_utf8(std::string_view s) {
    size_t i = 0;
    while (i < s.size()) {
        const auto c = static_cast<unsigned char>(s[i]);
        if (c < 0x80) {
            ++i;
            continue;
        }
        size_t n = 0;
        uint32_t cp = 0;
        if ((c & 0xE0) == 0xC0)
            n = 1, cp = c & 0x1Fu;
        else if ((c & 0xF0) == 0xE0)
            n = 2, cp = c & 0x0Fu;
        else if ((c & 0xF8) == 0xF0)
            n = 3, cp = c & 0x07u;
        else
            return false;
        if (s.size() - i <= n) return false;
        for (size_t k = 1; k <= n; ++k) {
            const auto d = static_cast<unsigned char>(s[i + k]);
            if ((d & 0xC0) != 0x80) return false;
            cp = (cp << 6) | (d & 0x3Fu);
        }
        static constexpr uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
        if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
        i += n + 1;
    }
    return true;
}

/// `s` read as ISO 8859-1 (Latin-1, what older exporters write), in UTF-8.
std::string latin1_to_utf8(std::string_view s) {
    std::string out;
    out.reserve(s.size() + s.size() / 4);
    for (const char ch : s) {
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x80) {
            out += ch;
        } else {
            out += static_cast<char>(0xC0 | (c >> 6));
            out += static_cast<char>(0x80 | (c & 0x3F));
        }
    }
    return out;
}

bool is_free_form(std::string_view k) {
    static const std::set<std::string_view> kw = {
        "cstype",    "deg",    "bmat",  "step",  "curv",  "curv2",    "surf",     "parm",
        "trim",      "hole",   "scrv",  "sp",    "end",   "con",      "mg",       "lod",
        "usemap",    "maplib", "ctech", "stech", "bevel", "c_interp", "d_interp", "shadow_obj",
        "trace_obj", "vp",     "call",  "csh",   "res"};
    return kw.count(k) > 0;
}

class ChunkParser {
  public:
    ChunkParser(const char* tb, const ChunkPlan& plan, uint64_t total_v, uint64_t total_vt,
                uint64_t total_vn, Attributes& attr, ChunkResult& out, const ReadOptions& opt,
                const std::atomic<size_t>& first_failed, size_t chunk_index)
        : tb_(tb),
          p_(plan.begin),
          e_(plan.end),
          line_(plan.first_line),
          plan_(plan),
          v_(plan.v0),
          vt_(plan.vt0),
          vn_(plan.vn0),
          total_v_(total_v),
          total_vt_(total_vt),
          total_vn_(total_vn),
          attr_(attr),
          out_(out),
          opt_(opt),
          first_failed_(first_failed),
          chunk_index_(chunk_index) {
        // Room for the densest usual face text ("f 1//1 2//2 3//3": 6 bytes a corner), so
        // the arrays rarely move; untouched reserved pages cost no memory.
        const size_t bytes = static_cast<size_t>(plan.end - plan.begin);
        reserve_room(out.faces.corner_v, bytes / 6);
        reserve_room(out.faces.face_start, bytes / 18);
    }

    void run() {
        const char* released = p_;
        while (p_ < e_) {
            if (static_cast<uint64_t>(p_ - released) >= kReleaseBytes) {
                if (opt_.release) opt_.release(released, p_);
                released = p_;
                if (first_failed_.load(std::memory_order_relaxed) < chunk_index_) return;
            }
            statement();
        }
        if (opt_.release) opt_.release(released, e_);
        if (v_ - plan_.v0 != plan_.counts.v || vt_ - plan_.vt0 != plan_.counts.vt ||
            vn_ - plan_.vn0 != plan_.counts.vn)
            throw std::logic_error("OBJ reader: count and parse passes disagree");
    }

  private:
    [[noreturn]] void fail(const std::string& msg) const { throw ParseFailure{stmt_line_, msg}; }

    /// The token at `p` for messages (at most 32 bytes, control bytes escaped).
    std::string token_at(const char* p) const {
        std::string s;
        while (p < e_ && !is_blank(*p) && *p != '\n' && s.size() < 32) {
            const unsigned char c = static_cast<unsigned char>(*p++);
            if (c < 0x20 || c == 0x7f) {
                static const char* hex = "0123456789abcdef";
                s += "\\x";
                s += hex[c >> 4];
                s += hex[c & 15];
            } else {
                s += static_cast<char>(c);
            }
        }
        return s.empty() ? std::string("end of line") : "'" + s + "'";
    }

    void skip_ws() {
        for (;;) {
            while (p_ < e_ && is_blank(*p_)) ++p_;
            if (p_ < e_ && *p_ == '\\') {
                const char* q = p_ + 1;
                if (q < e_ && *q == '\r') ++q;
                if (q < e_ && *q == '\n') {
                    p_ = q + 1;
                    ++line_;
                    continue;
                }
                if (q == e_) p_ = e_;  // a continuation at the very end: nothing follows
            }
            return;
        }
    }
    [[nodiscard]] bool at_eol() const { return p_ == e_ || *p_ == '\n' || *p_ == '#'; }
    [[nodiscard]] bool delim(const char* p) const {
        return p == e_ || is_blank(*p) || *p == '\n' || *p == '#' || *p == '\\';
    }

    /// Moves to the newline ending the logical line (continuations followed).
    void skip_to_eol(bool check_binary = false) {
        for (;;) {
            const char* nl =
                static_cast<const char*>(std::memchr(p_, '\n', static_cast<size_t>(e_ - p_)));
            const char* le = nl ? nl : e_;
            if (check_binary) check_text(p_, le);
            if (nl && continued_at(tb_, nl)) {
                p_ = nl + 1;
                ++line_;
                continue;
            }
            p_ = le;
            return;
        }
    }
    void check_text(const char* b, const char* e) const {
        for (const char* q = b; q < e; ++q) {
            const unsigned char c = static_cast<unsigned char>(*q);
            if ((c < 0x20 && !is_blank(*q)) || c == 0x7f)
                fail("binary data (byte " + token_at(q) + "): not a text OBJ file");
        }
    }
    void newline() {
        if (p_ < e_) {
            ++p_;  // at '\n'
            ++line_;
        }
    }
    void end_statement(const char* what) {
        skip_ws();
        if (p_ < e_ && *p_ == '#') skip_to_eol();
        if (p_ < e_ && *p_ != '\n')
            fail(std::string("unexpected ") + token_at(p_) + " in '" + what + "' statement");
        newline();
    }
    /// The rest of the logical line, continuations joined, blanks trimmed.
    std::string rest_of_line() {
        skip_ws();
        std::string s;
        for (;;) {
            const char* nl =
                static_cast<const char*>(std::memchr(p_, '\n', static_cast<size_t>(e_ - p_)));
            const char* le = nl ? nl : e_;
            const bool cont = nl && continued_at(tb_, nl);
            const char* q = le;
            if (q > p_ && q[-1] == '\r') --q;
            if (cont && q > p_ && q[-1] == '\\') --q;
            check_text(p_, q);
            s.append(p_, q);
            if (!cont) {
                p_ = le;
                break;
            }
            s += ' ';
            p_ = nl + 1;
            ++line_;
        }
        const auto b = s.find_first_not_of(" \t\r\f\v");
        if (b == std::string::npos) return {};
        const auto e = s.find_last_not_of(" \t\r\f\v");
        return s.substr(b, e - b + 1);
    }

    double number() {
        const char* s = p_;
        if (s < e_ && *s == '+') ++s;
        double d = 0.0;
        const auto r = fast_float::from_chars(s, e_, d);
        if (r.ptr == s) fail("expected a number, found " + token_at(p_));
        const char* end = r.ptr;
        if (!delim(end)) {
            // A malformed exponent ("3.1+e2", "1.5e+", "2.0E-1-"), written by some real
            // exporters: read, as strtod-based readers do, up to the bad character, and warn.
            // Anything else after the digits ("0x", "1a") stays an error.
            bool exponent = false;
            while (!delim(end)) {
                const char c = *end;
                if (c == 'e' || c == 'E' || c == '+' || c == '-')
                    exponent = true;
                else if (static_cast<unsigned>(c - '0') >= 10u && c != '.')
                    break;
                ++end;
            }
            if (!exponent || !delim(end)) fail("expected a number, found " + token_at(p_));
            auto& m = out_.skipped["malformed_number"];
            if (m.count++ == 0) {
                m.first_line = stmt_line_;
                m.example = token_at(p_);
            }
        }
        if (!std::isfinite(d)) fail(token_at(p_) + " is not a finite number");
        p_ = end;
        return d;
    }
    /// Up to `max` numbers to the end of the statement; returns how many.
    int numbers(double* out, int max, const char* what) {
        int n = 0;
        for (;;) {
            skip_ws();
            if (at_eol()) break;
            if (n == max)
                fail(std::string("too many numbers in '") + what + "' (at most " +
                     std::to_string(max) + ")");
            out[n++] = number();
        }
        if (p_ < e_ && *p_ == '#') skip_to_eol();
        newline();
        return n;
    }

    int64_t index() {
        const char* s = p_;
        bool neg = false;
        if (s < e_ && (*s == '-' || *s == '+')) neg = *s++ == '-';
        const char* d0 = s;
        uint64_t v = 0;
        while (s < e_ && static_cast<unsigned>(*s - '0') < 10u) {
            if (v > (uint64_t(1) << 58)) fail("index " + token_at(p_) + " is too large");
            v = v * 10 + static_cast<unsigned>(*s - '0');
            ++s;
        }
        if (s == d0) fail("expected an index, found " + token_at(p_));
        p_ = s;
        return neg ? -static_cast<int64_t>(v) : static_cast<int64_t>(v);
    }
    uint32_t resolve(int64_t raw, uint64_t so_far, uint64_t total, const char* what) const {
        if (raw == 0) fail(std::string(what) + " index 0 is invalid (OBJ indices start at 1)");
        if (raw > 0) {
            if (static_cast<uint64_t>(raw) > total)
                fail(std::string(what) + " index " + std::to_string(raw) +
                     " is out of range (the file has " + std::to_string(total) + ")");
            return static_cast<uint32_t>(raw - 1);
        }
        const uint64_t k = static_cast<uint64_t>(-raw);
        if (k > so_far)
            fail(std::string("relative ") + what + " index " + std::to_string(raw) +
                 " points before the first one (" + std::to_string(so_far) + " defined so far)");
        return static_cast<uint32_t>(so_far - k);
    }

    void vertex() {
        double d[7];
        const int n = numbers(d, 7, "v");
        if (n < 3) fail("'v' needs 3 coordinates, found " + std::to_string(n));
        // Parts are stored as float relative to their centre: keep any difference in range.
        for (int i = 0; i < 3; ++i)
            if (std::abs(d[i]) > 1e38)
                fail("coordinate " + std::to_string(d[i]) + " is out of range (|x| > 1e38)");
        if (v_ >= plan_.v0 + plan_.counts.v) throw std::logic_error("OBJ reader: vertex overflow");
        double* dst = attr_.positions.get() + 3 * v_;
        dst[0] = d[0];
        dst[1] = d[1];
        dst[2] = d[2];
        if (n >= 6)
            out_.colors.push_back(
                {static_cast<uint32_t>(v_),
                 {static_cast<float>(d[3]), static_cast<float>(d[4]), static_cast<float>(d[5])}});
        ++v_;
    }
    void normal() {
        double d[3];
        const int n = numbers(d, 3, "vn");
        if (n != 3) fail("'vn' needs 3 numbers, found " + std::to_string(n));
        if (vn_ >= plan_.vn0 + plan_.counts.vn)
            throw std::logic_error("OBJ reader: normal overflow");
        float* dst = attr_.normals.get() + 3 * vn_;
        for (int i = 0; i < 3; ++i) {
            dst[i] = static_cast<float>(d[i]);
            if (!std::isfinite(dst[i])) fail("'vn' component out of float range");
        }
        ++vn_;
    }
    void texcoord() {
        double d[3] = {0.0, 0.0, 0.0};
        const int n = numbers(d, 3, "vt");
        if (n < 1) fail("'vt' needs at least 1 number");
        if (vt_ >= plan_.vt0 + plan_.counts.vt)
            throw std::logic_error("OBJ reader: texcoord overflow");
        float* dst = attr_.texcoords.get() + 2 * vt_;
        dst[0] = static_cast<float>(d[0]);
        dst[1] = static_cast<float>(d[1]);
        if (!std::isfinite(dst[0]) || !std::isfinite(dst[1]))
            fail("'vt' component out of float range");
        ++vt_;
    }
    void push_optional(std::vector<uint32_t>& a, size_t corner, uint32_t value) {
        if (a.empty()) {
            if (value == kNone) return;
            reserve_room(a, out_.faces.corner_v.capacity());
        }
        if (a.size() < corner) a.resize(corner, kNone);
        a.push_back(value);
    }
    void face() {
        ChunkFaces& f = out_.faces;
        const size_t start = f.corner_v.size();
        for (;;) {
            skip_ws();
            if (at_eol()) break;
            const char* tok = p_;
            const uint32_t v = resolve(index(), v_, total_v_, "vertex");
            uint32_t vt = kNone, vn = kNone;
            if (p_ < e_ && *p_ == '/') {
                ++p_;
                if (p_ < e_ && *p_ != '/' && !delim(p_))
                    vt = resolve(index(), vt_, total_vt_, "texture coordinate");
                if (p_ < e_ && *p_ == '/') {
                    ++p_;
                    if (!delim(p_)) vn = resolve(index(), vn_, total_vn_, "normal");
                }
            }
            if (!delim(p_)) fail("malformed face corner " + token_at(tok));
            const size_t c = f.corner_v.size();
            if (c >= kNone - 1) fail("too many face corners in one chunk");
            f.corner_v.push_back(v);
            push_optional(f.corner_vt, c, vt);
            push_optional(f.corner_vn, c, vn);
        }
        const size_t n = f.corner_v.size() - start;
        if (n < 3) fail("face has " + std::to_string(n) + " vertex(es); a face needs at least 3");
        f.face_start.push_back(static_cast<uint32_t>(f.corner_v.size()));
        if (p_ < e_ && *p_ == '#') skip_to_eol();
        newline();
    }
    void event(EventKind k) {
        std::string name = rest_of_line();
        out_.events.push_back({out_.faces.face_count(), k, std::move(name), stmt_line_});
        newline();
    }
    void skip(const std::string& kind, const char* k, size_t n, bool check_binary) {
        auto& s = out_.skipped[kind];
        if (s.count++ == 0) {
            s.first_line = stmt_line_;
            s.example.assign(k, std::min<size_t>(n, 32));
        }
        skip_to_eol(check_binary);
        newline();
    }

    void statement() {
        stmt_line_ = line_;
        while (p_ < e_ && is_blank(*p_)) ++p_;
        if (p_ == e_) return;
        if (*p_ == '\n') {
            newline();
            return;
        }
        const char* k = p_;
        while (p_ < e_ && !ends_keyword(*p_)) ++p_;
        const std::string_view kw(k, static_cast<size_t>(p_ - k));
        if (kw.empty()) {  // a line that starts with a continuation
            skip("unknown", k, 1, true);
            return;
        }
        switch (kw[0]) {
            case 'v':
                if (kw.size() == 1) return vertex();
                if (kw == "vn") return normal();
                if (kw == "vt") return texcoord();
                break;
            case 'f':
                if (kw.size() == 1) return face();
                break;
            case '#':
                skip_to_eol();
                newline();
                return;
            case 'o':
                if (kw.size() == 1) return event(EventKind::Object);
                break;
            case 'g':
                if (kw.size() == 1) return event(EventKind::Group);
                break;
            case 's':
                if (kw.size() == 1) {  // smoothing groups: normals come from the crease angle
                    skip_to_eol();
                    newline();
                    return;
                }
                break;
            case 'u':
                if (kw == "usemtl") return event(EventKind::Material);
                break;
            case 'm':
                if (kw == "mtllib") {
                    out_.mtllibs.emplace_back(rest_of_line(), stmt_line_);
                    newline();
                    return;
                }
                break;
            case 'l':
                if (kw.size() == 1) return skip("l", k, kw.size(), false);
                break;
            case 'p':
                if (kw.size() == 1) return skip("p", k, kw.size(), false);
                break;
            default:
                break;
        }
        if (is_free_form(kw)) return skip("unsupported", k, kw.size(), false);
        check_text(k, p_);
        skip("unknown", k, kw.size(), true);
    }

    const char* tb_;
    const char* p_;
    const char* e_;
    uint64_t line_;
    uint64_t stmt_line_ = 0;
    const ChunkPlan& plan_;
    uint64_t v_, vt_, vn_;
    uint64_t total_v_, total_vt_, total_vn_;
    Attributes& attr_;
    ChunkResult& out_;
    const ReadOptions& opt_;
    const std::atomic<size_t>& first_failed_;
    size_t chunk_index_;
};

std::string default_part_name(const std::string& file) {
    const auto slash = file.find_last_of("/\\");
    std::string stem = slash == std::string::npos ? file : file.substr(slash + 1);
    const auto dot = stem.rfind('.');
    if (dot != std::string::npos && dot > 0) stem.resize(dot);
    return stem.empty() ? std::string("default") : stem;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Scene read_obj(std::string_view text, const std::string& file, const ReadOptions& opt,
               ImportReport& report) {
    const auto t0 = std::chrono::steady_clock::now();
    report.unit = "unspecified (metres assumed)";
    report.unit_to_metre = 1.0;
    if (text.size() >= 3 && std::memcmp(text.data(), "\xEF\xBB\xBF", 3) == 0)
        text.remove_prefix(3);  // UTF-8 byte order mark
    const unsigned threads = std::max(1u, opt.threads);
    const char* tb = text.data();

    // 1. Chunks at logical line starts.
    uint64_t chunk_bytes = opt.chunk_bytes;
    if (chunk_bytes == 0) {
        chunk_bytes = std::max<uint64_t>(1u << 20, text.size() / (uint64_t(threads) * 8) + 1);
        chunk_bytes = std::min<uint64_t>(chunk_bytes, uint64_t(256) << 20);
    }
    std::vector<uint64_t> cuts{0};
    while (cuts.back() < text.size()) {
        const uint64_t next = next_logical_start(text, cuts.back() + chunk_bytes > text.size()
                                                           ? text.size()
                                                           : cuts.back() + chunk_bytes);
        cuts.push_back(std::max(next, cuts.back() + 1));
        if (cuts.back() > text.size()) cuts.back() = text.size();
    }
    const size_t nchunks = cuts.size() - 1;

    // 2. Count pass.
    std::vector<ChunkPlan> plans(nchunks);
    parallel_for(nchunks, threads, [&](size_t i) {
        plans[i].begin = tb + cuts[i];
        plans[i].end = tb + cuts[i + 1];
        plans[i].counts = count_chunk(tb, plans[i].begin, plans[i].end);
        if (opt.release) opt.release(plans[i].begin, plans[i].end);
    });
    uint64_t line = 1, nv = 0, nvt = 0, nvn = 0;
    for (auto& p : plans) {
        p.first_line = line;
        p.v0 = nv;
        p.vt0 = nvt;
        p.vn0 = nvn;
        line += p.counts.lines;
        nv += p.counts.v;
        nvt += p.counts.vt;
        nvn += p.counts.vn;
    }
    if (std::max({nv, nvt, nvn}) >= kNone)
        throw InputError(file, "more than 4294967294 vertices, normals or texture coordinates");
    if (nvn >= 0x80000000u)  // build_part tags generated normals with bit 31
        throw InputError(file, "more than 2147483647 normals (vn)");

    Attributes attr;
    attr.vertex_count = nv;
    attr.normal_count = nvn;
    attr.texcoord_count = nvt;
    attr.positions = std::make_unique_for_overwrite<double[]>(3 * nv);
    attr.normals = std::make_unique_for_overwrite<float[]>(3 * nvn);
    attr.texcoords = std::make_unique_for_overwrite<float[]>(2 * nvt);
    advise_huge(attr.positions.get(), 3 * nv * sizeof(double));
    advise_huge(attr.normals.get(), 3 * nvn * sizeof(float));
    advise_huge(attr.texcoords.get(), 2 * nvt * sizeof(float));

    // 3. Parse pass.
    std::vector<ChunkResult> results(nchunks);
    std::atomic<size_t> first_failed{nchunks};
    std::atomic<uint64_t> bytes_done{0};
    parallel_for(nchunks, threads, [&](size_t i) {
        if (first_failed.load() < i) return;
        try {
            ChunkParser(tb, plans[i], nv, nvt, nvn, attr, results[i], opt, first_failed, i).run();
        } catch (ParseFailure& f) {
            results[i].failure = std::move(f);
            size_t cur = first_failed.load();
            while (i < cur && !first_failed.compare_exchange_weak(cur, i)) {
            }
        }
        const uint64_t done = bytes_done += static_cast<uint64_t>(plans[i].end - plans[i].begin);
        if (opt.progress) opt.progress("reading OBJ", 0.8 * double(done) / double(text.size()));
    });
    for (const auto& r : results) {
        if (r.failure)
            throw InputError(file,
                             "line " + std::to_string(r.failure->line) + ": " + r.failure->message);
    }

    // 4. Merge: colours, skipped statements, materials, parts.
    std::map<std::string, int64_t> counts;
    bool any_color = false;
    for (const auto& r : results) any_color = any_color || !r.colors.empty();
    if (any_color) {
        attr.colors = std::make_unique_for_overwrite<float[]>(3 * nv);
        std::fill(attr.colors.get(), attr.colors.get() + 3 * nv, 1.0f);
        for (auto& r : results) {
            for (const auto& c : r.colors)
                std::copy(c.rgb, c.rgb + 3, attr.colors.get() + 3 * size_t(c.v));
            r.colors = {};
        }
    }
    {
        std::map<std::string, Skipped> skipped;
        for (const auto& r : results) {
            for (const auto& [k, s] : r.skipped) {
                auto& t = skipped[k];
                if (t.count == 0) {
                    t.first_line = s.first_line;
                    t.example = s.example;
                }
                t.count += s.count;
            }
        }
        for (const auto& [k, s] : skipped) {
            std::string what;
            if (k == "l")
                what = "'l' (polyline) statement(s) skipped: lines are not imported";
            else if (k == "p")
                what = "'p' (point) statement(s) skipped: points are not imported";
            else if (k == "unsupported")
                what = "free-form statement(s) skipped (first '" + s.example + "')";
            else if (k == "malformed_number")
                what = "number(s) with a malformed exponent read up to the bad character (first '" +
                       s.example + "')";
            else
                what = "unknown statement(s) skipped (first '" + s.example + "')";
            const std::string count_name = k == "l"             ? "skipped_line_elements"
                                           : k == "p"           ? "skipped_point_elements"
                                           : k == "unsupported" ? "skipped_free_form_statements"
                                           : k == "malformed_number" ? "malformed_numbers"
                                                                     : "skipped_unknown_statements";
            counts[count_name] += s.count;
            report.warn(file + ": line " + std::to_string(s.first_line) + ": " +
                        std::to_string(s.count) + " " + what);
        }
    }

    // Materials: every MTL named by mtllib, first definition of a name wins.
    std::unordered_map<std::string, Material> library;
    {
        std::set<std::string> seen;
        std::map<std::string, std::string> refused;  // why a named library was not read
        for (const auto& r : results) {
            for (const auto& [name, ln] : r.mtllibs) {
                if (name.empty() || !seen.insert(name).second) continue;
                std::string why;  // of the last load that found nothing
                auto load = [&](const std::string& n) -> std::optional<std::string> {
                    why = "not found";
                    return opt.load_mtl ? opt.load_mtl(n, why) : std::nullopt;
                };
                // "mtllib a.mtl b.mtl" names several files, but a file name may hold blanks.
                std::vector<std::pair<std::string, std::optional<std::string>>> files;
                auto whole = load(name);
                const std::string whole_why = why;
                if (whole || name.find_first_of(" \t") == std::string::npos) {
                    if (!whole) refused.emplace(name, whole_why);
                    files.emplace_back(name, std::move(whole));
                } else {
                    size_t pos = 0;
                    while (pos < name.size()) {
                        size_t e = name.find_first_of(" \t", pos);
                        if (e == std::string::npos) e = name.size();
                        if (e > pos) {
                            std::string part = name.substr(pos, e - pos);
                            auto content = load(part);
                            if (!content) refused.emplace(part, why);
                            files.emplace_back(std::move(part), std::move(content));
                        }
                        pos = e + 1;
                    }
                }
                for (auto& [fname, content] : files) {
                    if (!content) {
                        const auto r = refused.find(fname);
                        const std::string& reason = r != refused.end() ? r->second : whole_why;
                        const bool missing = reason == "not found" || reason == "does not exist";
                        ++counts[missing ? "missing_mtl_files" : "refused_mtl_files"];
                        report.warn(file + ": line " + std::to_string(ln) + ": material library '" +
                                    fname + "' " + reason + "; its materials get default colours");
                        continue;
                    }
                    for (auto& m : parse_mtl(*content, fname, report)) {
                        std::string key = m.name;
                        library.try_emplace(std::move(key), std::move(m));
                    }
                }
            }
        }
    }
    std::vector<Material> materials;
    std::unordered_map<std::string, int32_t> material_index;
    auto material_id = [&](const std::string& name, uint64_t ln) -> int32_t {
        auto it = material_index.find(name);
        if (it != material_index.end()) return it->second;
        Material m;
        auto lib = library.find(name);
        if (lib != library.end()) {
            m = lib->second;
        } else {
            m.name = name;
            ++counts["undefined_materials"];
            report.warn(file + ": line " + std::to_string(ln) + ": usemtl '" + name +
                        "': material not defined in any MTL file (default colour used)");
        }
        const auto id = static_cast<int32_t>(materials.size());
        materials.push_back(std::move(m));
        material_index.emplace(name, id);
        return id;
    };

    std::vector<PartInput> parts;
    {
        bool want_new = true;
        std::string next_name = default_part_name(file);
        uint64_t next_line = 1;
        int32_t material = -1;
        for (uint32_t c = 0; c < nchunks; ++c) {
            const ChunkResult& r = results[c];
            auto emit = [&](uint32_t a, uint32_t b) {
                if (a >= b) return;
                if (want_new) {
                    parts.push_back({next_name, next_line, {}});
                    want_new = false;
                }
                auto& segs = parts.back().segments;
                if (!segs.empty() && segs.back().chunk == c && segs.back().face_end == a &&
                    segs.back().material == material)
                    segs.back().face_end = b;
                else
                    segs.push_back({c, a, b, material});
            };
            uint32_t f = 0;
            for (const Event& ev : r.events) {
                emit(f, ev.face);
                f = ev.face;
                if (ev.kind == EventKind::Material) {
                    material = ev.name.empty() ? -1 : material_id(ev.name, ev.line);
                } else if ((ev.kind == EventKind::Object) != opt.split_groups) {
                    want_new = true;
                    next_name = ev.name.empty() ? std::string("default") : ev.name;
                    next_line = ev.line;
                }
            }
            emit(f, r.faces.face_count());
        }
    }
    std::vector<ChunkFaces> chunk_faces(nchunks);
    for (size_t i = 0; i < nchunks; ++i) {
        chunk_faces[i] = std::move(results[i].faces);
        results[i] = {};
    }
    results.clear();
    report.read_seconds = seconds_since(t0);

    // Names that are not UTF-8 (glTF's JSON must be) are Latin-1 bytes from an older
    // exporter: transcoded after matching usemtl to newmtl, so both sides stay the same bytes.
    {
        int64_t transcoded = 0;
        std::string first;
        auto fix = [&](std::string& name) {
            if (valid_utf8(name)) return;
            name = latin1_to_utf8(name);
            if (transcoded++ == 0) first = name;
        };
        for (auto& p : parts) fix(p.name);
        for (auto& m : materials) fix(m.name);
        if (transcoded > 0) {
            counts["latin1_names"] += transcoded;
            report.warn(file + ": " + std::to_string(transcoded) +
                        " object, group or material name(s) not valid UTF-8, read as Latin-1 "
                        "(first '" +
                        first + "')");
        }
    }

    // 5. Build the parts in parallel, freeing each chunk's faces after its last user.
    const auto t1 = std::chrono::steady_clock::now();
    auto users = std::make_unique<std::atomic<uint32_t>[]>(nchunks);
    for (size_t i = 0; i < nchunks; ++i) users[i] = 0;
    for (const auto& p : parts)
        for (const auto& s : p.segments) ++users[s.chunk];
    for (size_t i = 0; i < nchunks; ++i)
        if (users[i] == 0) chunk_faces[i].release();
    std::vector<PartOutput> built(parts.size());
    std::atomic<size_t> parts_done{0};
    parallel_for(parts.size(), threads, [&](size_t i) {
        built[i] = build_part(parts[i], chunk_faces, attr, opt.crease_angle_deg, [&] {
            for (const auto& s : parts[i].segments)
                if (--users[s.chunk] == 0) chunk_faces[s.chunk].release();
        });
        if (opt.progress)
            opt.progress("building OBJ parts",
                         0.8 + 0.2 * double(++parts_done) / double(parts.size()));
    });
    attr = {};

    // 6. The scene: root, one geometry node per non-empty part.
    SceneBuilder b(default_part_name(file));
    std::vector<int32_t> scene_material(materials.size(), -1);
    for (size_t i = 0; i < parts.size(); ++i) {
        PartOutput& out = built[i];
        for (const auto& [k, v] : out.counts) counts[k] += v;
        if (out.mesh.indices.empty()) {
            ++counts["empty_parts"];
            continue;
        }
        for (auto& prim : out.mesh.primitives) {
            if (prim.material < 0) continue;
            auto& sm = scene_material[static_cast<size_t>(prim.material)];
            if (sm < 0)
                sm = static_cast<int32_t>(
                    b.add_material(materials[static_cast<size_t>(prim.material)]));
            prim.material = sm;
        }
        const glm::dmat4 local = glm::translate(glm::dmat4(1.0), out.centre);
        const auto mesh_id = static_cast<int32_t>(b.add_mesh(std::move(out.mesh)));
        b.add_node(0, NodeKind::Geometry, parts[i].name, local, mesh_id,
                   "line " + std::to_string(parts[i].line));
    }
    if (auto it = counts.find("degenerate_faces"); it != counts.end())
        report.warn(file + ": " + std::to_string(it->second) +
                    " degenerate face(s) without area dropped");
    if (auto it = counts.find("zero_normals"); it != counts.end())
        report.warn(file + ": " + std::to_string(it->second) +
                    " face corner(s) with a zero-length normal: normals generated instead");
    if (auto it = counts.find("self_intersecting_polygons"); it != counts.end())
        report.warn(file + ": " + std::to_string(it->second) +
                    " self-intersecting polygon(s) triangulated as well as possible");
    for (const auto& [k, v] : counts) {
        report.counts[k] += v;
        b.notes()[k] += v;
    }
    Scene s = b.build(file);
    report.tessellate_seconds = seconds_since(t1);
    if (opt.progress) opt.progress("building OBJ parts", 1.0);
    return s;
}

}  // namespace cad2sg::obj
