// Canonical entity order for a STEP Part 21 file.
//
// Why: OpenCASCADE's STEP writer emits some entities (the presentation styles of
// STEPCAFControl_Writer::WriteColors) in an order that follows hash maps keyed by shape
// pointers, so two runs over the same document give different entity numbers. The samples must
// be byte-identical for a seed, so the DATA section is renumbered here by content alone:
//  1. every entity gets a structural ("down") hash: its text with each reference replaced by
//     the referenced entity's down hash, computed iteratively in post-order. Equal down hashes
//     mean equal subtrees;
//  2. the down hashes are refined by colour refinement (1-dimensional Weisfeiler-Leman):
//     each round, an entity's colour absorbs its children's and its referrers' colours (with
//     the position of each reference), until a round splits no class. Two products with
//     identical geometry have equal down hashes, but their entities get different colours as
//     soon as anything connected to them differs (a name, a color, a placement), however
//     indirectly (a SHAPE_REPRESENTATION_RELATIONSHIP tells two equal shapes apart only
//     through the named product on its other side). So which of two equal solids a
//     STYLED_ITEM points at no longer follows OCCT's internal order;
//  3. lists known to be unordered sets (the items of a shape or presentation representation:
//     placements and styled items, whose order carries no meaning) are sorted by colour;
//  4. entities are renumbered in pre-order from the roots (entities nobody references),
//     roots sorted by colour, children in the order they appear in the text.
// Remaining ties are entities that no hash can tell apart (equal subtrees in equal contexts):
// swapping them gives the same text.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "cad2sg/graph/errors.h"
#include "design.h"

namespace cad2sg::samples::detail {
namespace {

struct Entity {
    uint64_t id = 0;
    std::string text;                                 // between '=' and ';'
    std::vector<std::pair<size_t, size_t>> ref_spans;  // [begin, end) of "#123" in text
    std::vector<uint32_t> refs;                        // entity indices, same order
    uint64_t hash = 0;  // down: the subtree
    bool unordered_items = false;  // refs except the last form an unordered set
};

uint64_t fnv(uint64_t h, const char* p, size_t n) {
    for (size_t i = 0; i < n; ++i) {
        h ^= static_cast<unsigned char>(p[i]);
        h *= 1099511628211ull;
    }
    return h;
}
uint64_t mix(uint64_t h, uint64_t v) {
    for (int i = 0; i < 8; ++i) {
        h ^= (v >> (8 * i)) & 0xff;
        h *= 1099511628211ull;
    }
    return h;
}

const std::string kNauoMarker = "\x01nauo\x01";

bool is_unordered_set_type(const std::string& text) {
    // The leading keyword of the entity.
    size_t b = text.find_first_not_of(" \n\r\t");
    if (b == std::string::npos) return false;
    size_t e = text.find('(', b);
    const std::string kw = text.substr(b, e == std::string::npos ? std::string::npos : e - b);
    return kw == "MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION" ||
           kw == "DRAUGHTING_MODEL" || kw == "SHAPE_REPRESENTATION";
}

}  // namespace

void canonicalize_step_file(const std::filesystem::path& path) {
    std::string src;
    {
        std::ifstream in(path, std::ios::binary);
        if (!in) throw OutputError(path.string() + ": cannot read back the written STEP file");
        std::ostringstream ss;
        ss << in.rdbuf();
        src = ss.str();
    }
    const size_t data = src.find("\nDATA;");
    if (data == std::string::npos) throw Error(path.string() + ": written STEP file has no DATA section");
    const std::string head = src.substr(0, data + 6);

    // Parse "#N = TEXT;" up to ENDSEC; strings are '...' with '' as an escaped quote.
    std::vector<Entity> ents;
    std::unordered_map<uint64_t, uint32_t> index;
    size_t i = data + 6;
    const size_t n = src.size();
    while (true) {
        while (i < n && std::isspace(static_cast<unsigned char>(src[i]))) ++i;
        if (i >= n) throw Error(path.string() + ": written STEP file ends inside DATA");
        if (src.compare(i, 7, "ENDSEC;") == 0) break;
        if (src[i] != '#') throw Error(path.string() + ": unexpected text in DATA section");
        ++i;
        uint64_t id = 0;
        while (i < n && std::isdigit(static_cast<unsigned char>(src[i]))) id = id * 10 + (src[i++] - '0');
        while (i < n && src[i] != '=') ++i;
        ++i;
        Entity e;
        e.id = id;
        // The text is kept without OCCT's line breaks and indentation (they fall where the
        // original entity numbers' digits put them, so they would leak the original order into
        // the hashes); one space is kept only where it separates two word characters.
        auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.'; };
        bool in_str = false, gap = false;
        while (i < n) {
            const char c = src[i];
            if (in_str) {
                e.text += c;
                if (c == '\'') {
                    if (i + 1 < n && src[i + 1] == '\'') e.text += src[++i];
                    else in_str = false;
                }
                ++i;
                continue;
            }
            if (std::isspace(static_cast<unsigned char>(c))) {
                gap = true;
                ++i;
                continue;
            }
            if (c == ';') break;
            if (gap && !e.text.empty() && word(e.text.back()) && word(c)) e.text += ' ';
            gap = false;
            if (c == '\'') {
                in_str = true;
            } else if (c == '#') {
                size_t j = i + 1;
                while (j < n && std::isdigit(static_cast<unsigned char>(src[j]))) ++j;
                e.ref_spans.emplace_back(e.text.size(), e.text.size() + (j - i));
                e.text.append(src, i, j - i);
                i = j;
                continue;
            }
            e.text += c;
            ++i;
        }
        ++i;  // ';'
        // NEXT_ASSEMBLY_USAGE_OCCURRENCE's id is a process-wide counter in OCCT (it keeps
        // counting across writes): replaced by a marker here, renumbered in output order.
        if (const size_t kw = e.text.find("NEXT_ASSEMBLY_USAGE_OCCURRENCE('"); kw != std::string::npos) {
            const size_t b = kw + 32, q = e.text.find('\'', b);
            if (q != std::string::npos) {
                e.text.replace(b, q - b, kNauoMarker);
                for (auto& sp : e.ref_spans)
                    if (sp.first > b) {
                        sp.first = sp.first - (q - b) + kNauoMarker.size();
                        sp.second = sp.second - (q - b) + kNauoMarker.size();
                    }
            }
        }
        e.unordered_items = is_unordered_set_type(e.text);
        index.emplace(id, static_cast<uint32_t>(ents.size()));
        ents.push_back(std::move(e));
    }
    const std::string tail = src.substr(i);

    std::vector<char> referenced(ents.size(), 0);
    for (auto& e : ents) {
        for (auto [b, en] : e.ref_spans) {
            const uint64_t rid = std::stoull(e.text.substr(b + 1, en - b - 1));
            auto it = index.find(rid);
            if (it == index.end()) throw Error(path.string() + ": dangling reference #" + std::to_string(rid));
            e.refs.push_back(it->second);
            referenced[it->second] = 1;
        }
    }

    // 1. Structural hashes, post-order with an explicit stack (0 new, 1 open, 2 done).
    std::vector<uint8_t> state(ents.size(), 0);
    std::vector<uint32_t> post;  // children before parents
    post.reserve(ents.size());
    for (uint32_t r = 0; r < ents.size(); ++r) {
        if (state[r]) continue;
        std::vector<std::pair<uint32_t, size_t>> stack{{r, 0}};
        state[r] = 1;
        while (!stack.empty()) {
            auto& [cur, next] = stack.back();
            Entity& e = ents[cur];
            if (next < e.refs.size()) {
                const uint32_t c = e.refs[next++];
                if (state[c] == 1) {
                    spdlog::warn("samples: {}: reference cycle; entity order left as written", path.string());
                    return;
                }
                if (state[c] == 0) {
                    state[c] = 1;
                    stack.emplace_back(c, 0);
                }
                continue;
            }
            std::vector<uint64_t> child(e.refs.size());
            for (size_t k = 0; k < e.refs.size(); ++k) child[k] = ents[e.refs[k]].hash;
            if (e.unordered_items && child.size() > 2) {
                // Sort the item references (all but the trailing context) by hash, in place.
                std::vector<size_t> order(child.size() - 1);
                for (size_t k = 0; k < order.size(); ++k) order[k] = k;
                std::stable_sort(order.begin(), order.end(),
                                 [&](size_t a, size_t b) { return child[a] < child[b]; });
                std::vector<uint32_t> refs2(e.refs.size());
                std::vector<uint64_t> child2(child.size());
                for (size_t k = 0; k < order.size(); ++k) {
                    refs2[k] = e.refs[order[k]];
                    child2[k] = child[order[k]];
                }
                refs2.back() = e.refs.back();
                child2.back() = child.back();
                e.refs = std::move(refs2);
                child = std::move(child2);
            }
            uint64_t h = 1469598103934665603ull;
            size_t pos = 0;
            for (size_t k = 0; k < e.ref_spans.size(); ++k) {
                h = fnv(h, e.text.data() + pos, e.ref_spans[k].first - pos);
                h = mix(h, child[k]);
                pos = e.ref_spans[k].second;
            }
            h = fnv(h, e.text.data() + pos, e.text.size() - pos);
            e.hash = h;
            state[cur] = 2;
            post.push_back(cur);
            stack.pop_back();
        }
    }

    // 2. Context colors: colour refinement (1-dimensional Weisfeiler-Leman) over references in
    // both directions, starting from the down hashes. Each round, an entity's colour becomes a
    // hash of its colour, its children's colours (in order; the items of an unordered list as
    // a sorted multiset) and the sorted multiset of (referrer's colour, position). Classes
    // only split; the first round that splits none is the fixpoint. Entities alone in their
    // class keep their colour (it is unique already), so late rounds touch only the ties.
    const size_t ne = ents.size();
    auto in_set = [](const Entity& e, size_t r) {
        return e.unordered_items && e.refs.size() > 2 && r + 1 < e.refs.size();
    };
    std::vector<uint32_t> in_begin(ne + 1, 0);
    for (const auto& e : ents)
        for (uint32_t c : e.refs) ++in_begin[c + 1];
    for (size_t k = 0; k < ne; ++k) in_begin[k + 1] += in_begin[k];
    std::vector<std::pair<uint32_t, uint32_t>> in_edges(in_begin[ne]);  // (referrer, position code)
    {
        std::vector<uint32_t> fill(in_begin.begin(), in_begin.end() - 1);
        for (uint32_t k = 0; k < ne; ++k)
            for (size_t r = 0; r < ents[k].refs.size(); ++r)
                in_edges[fill[ents[k].refs[r]]++] = {k, in_set(ents[k], r) ? UINT32_MAX : static_cast<uint32_t>(r)};
    }
    std::vector<uint64_t> color(ne), next(ne);
    for (size_t k = 0; k < ne; ++k) color[k] = ents[k].hash;
    auto count_classes = [](std::vector<uint64_t> v) {
        std::sort(v.begin(), v.end());
        return static_cast<size_t>(std::unique(v.begin(), v.end()) - v.begin());
    };
    size_t classes = count_classes(color);
    std::vector<char> tied(ne, 0);
    int rounds = 0;
    std::vector<uint64_t> buf;
    while (classes < ne) {
        {  // which entities share their colour
            std::unordered_map<uint64_t, uint32_t> n;
            n.reserve(ne);
            for (uint64_t c : color) ++n[c];
            for (size_t k = 0; k < ne; ++k) tied[k] = n[color[k]] > 1;
        }
        for (size_t k = 0; k < ne; ++k) {
            if (!tied[k]) {
                next[k] = color[k];
                continue;
            }
            const Entity& e = ents[k];
            uint64_t h = mix(1469598103934665603ull, color[k]);
            buf.clear();
            for (size_t r = 0; r < e.refs.size(); ++r) {
                if (in_set(e, r)) buf.push_back(color[e.refs[r]]);
                else h = mix(mix(h, r), color[e.refs[r]]);
            }
            std::sort(buf.begin(), buf.end());
            for (uint64_t v : buf) h = mix(h, v);
            h = mix(h, UINT64_MAX);
            buf.clear();
            for (uint32_t q = in_begin[k]; q < in_begin[k + 1]; ++q)
                buf.push_back(mix(color[in_edges[q].first], in_edges[q].second));
            std::sort(buf.begin(), buf.end());
            for (uint64_t v : buf) h = mix(h, v);
            next[k] = h;
        }
        color.swap(next);
        ++rounds;
        const size_t now = count_classes(color);
        if (now == classes) break;
        classes = now;
    }
    spdlog::debug("samples: canonical order: {} entities, {} classes after {} refinement rounds", ne,
                  classes, rounds);
    auto less = [&](uint32_t a, uint32_t b) { return color[a] < color[b]; };
    // 3. Unordered item lists in colour order; the trailing context stays last; ref_spans keep
    // their text positions.
    for (auto& e : ents) {
        if (!e.unordered_items || e.refs.size() <= 2) continue;
        std::stable_sort(e.refs.begin(), e.refs.end() - 1, less);
    }

    // 4. Pre-order numbering from the roots sorted by colour.
    std::vector<uint32_t> roots;
    for (uint32_t k = 0; k < ents.size(); ++k)
        if (!referenced[k]) roots.push_back(k);
    std::stable_sort(roots.begin(), roots.end(), less);
    std::vector<uint64_t> new_id(ents.size(), 0);
    std::vector<uint32_t> order;
    order.reserve(ents.size());
    for (uint32_t r : roots) {
        std::vector<uint32_t> stack{r};
        while (!stack.empty()) {
            const uint32_t cur = stack.back();
            stack.pop_back();
            if (new_id[cur]) continue;
            new_id[cur] = order.size() + 1;
            order.push_back(cur);
            const auto& refs = ents[cur].refs;
            for (size_t k = refs.size(); k-- > 0;)
                if (!new_id[refs[k]]) stack.push_back(refs[k]);
        }
    }
    if (order.size() != ents.size()) {
        spdlog::warn("samples: {}: unreachable entities; entity order left as written", path.string());
        return;
    }

    std::string out;
    out.reserve(src.size() + src.size() / 16);
    out += head;
    out += '\n';
    uint64_t nauo = 0;
    std::string line;
    for (uint32_t k : order) {
        const Entity& e = ents[k];
        line.clear();
        line += '#';
        line += std::to_string(new_id[k]);
        line += " = ";
        size_t pos = 0;
        for (size_t r = 0; r < e.ref_spans.size(); ++r) {
            line.append(e.text, pos, e.ref_spans[r].first - pos);
            line += '#';
            line += std::to_string(new_id[e.refs[r]]);
            pos = e.ref_spans[r].second;
        }
        line.append(e.text, pos, std::string::npos);
        if (const size_t m = line.find(kNauoMarker); m != std::string::npos)
            line.replace(m, kNauoMarker.size(), std::to_string(++nauo));
        // Wrapped after a comma outside strings once a line passes 72 columns, as a function of
        // the canonical text alone.
        bool in_str = false;
        size_t col = 0;
        for (size_t c = 0; c < line.size(); ++c) {
            const char ch = line[c];
            out += ch;
            ++col;
            if (ch == '\'') in_str = !in_str;  // '' toggles twice: still right
            else if (ch == ',' && !in_str && col >= 72 && c + 1 < line.size()) {
                out += "\n  ";
                col = 2;
            }
        }
        out += ";\n";
    }
    out += tail;
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << out;
    f.close();
    if (!f) throw OutputError(path.string() + ": cannot write STEP file");
}

}  // namespace cad2sg::samples::detail
