// The Part 21 DATA-section index (see p21_index.h).
#include "p21_index.h"

namespace cad2sg::detail::p21 {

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

// Decodes the Part 21 string escapes \X\hh (ISO 8859-1), \X2\hhhh...\X0\ and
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
                append_utf8(
                    out, static_cast<uint32_t>(hex_value(raw[i + 3]) * 16 + hex_value(raw[i + 4])));
                i += 5;
                continue;
            }
            if ((raw[i + 2] == '2' || raw[i + 2] == '4') && raw[i + 3] == '\\') {
                const size_t width = raw[i + 2] == '2' ? 4 : 8;
                size_t j = i + 4;
                std::u32string cps;
                bool ok = true;
                while (j + 3 < raw.size() + 0 && !(raw[j] == '\\' && raw[j + 1] == 'X' &&
                                                   raw[j + 2] == '0' && raw[j + 3] == '\\')) {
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
                        if (cp >= 0xD800 && cp < 0xDC00 && k + 1 < cps.size() &&
                            cps[k + 1] >= 0xDC00 && cps[k + 1] < 0xE000) {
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
            throw InputError(
                file_,
                fmt::format(
                    "unexpected text in the DATA section {}: '{}'",
                    last ? fmt::format("after entity #{}", last) : std::string("at its start"),
                    std::string(p, std::min<size_t>(16, static_cast<size_t>(e - p)))));
        ++p;
        uint64_t id = 0;
        const char* digits = p;
        while (p < e && *p >= '0' && *p <= '9' && id <= 0xFFFFFFFFull)
            id = id * 10 + static_cast<uint64_t>(*p++ - '0');
        if (p == digits || id == 0 || id > 0xFFFFFFFFull)
            throw InputError(file_, fmt::format("bad entity id after entity #{}", last));
        const auto id32 = static_cast<uint32_t>(id);
        skip_ws(id32);
        if (p >= e || *p != '=')
            throw InputError(file_, fmt::format("entity #{}: expected '='", id32));
        ++p;
        skip_ws(id32);
        Rec r;
        if (p < e && *p != '(') {
            const char* s = p;
            while (p < e && is_ident(*p)) ++p;
            if (s == p)
                throw InputError(file_, fmt::format("entity #{}: expected an entity type", id32));
            r.type = std::string_view(s, static_cast<size_t>(p - s));
            skip_ws(id32);
            if (p >= e || *p != '(')
                throw InputError(file_,
                                 fmt::format("entity #{}: expected '(' after {}", id32, r.type));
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
                throw InputError(file_,
                                 fmt::format("entity #{}: a parameter list is not closed before "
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
            throw InputError(file_,
                             fmt::format("entity #{}: expected ';' after its parameters", id32));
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

}  // namespace cad2sg::detail::p21
