// Canonical entity order for a STEP Part 21 file.
//
// Why: OpenCASCADE's STEP writer emits some entities (the presentation styles of
// STEPCAFControl_Writer::WriteColors) in an order that follows hash maps keyed by shape
// pointers, so two runs over the same document give different entity numbers. The samples must
// be byte-identical for a seed, so the DATA section is renumbered here by content alone:
//  1. every entity gets a structural hash (its text with each reference replaced by the
//     referenced entity's hash), computed iteratively in post-order;
//  2. lists known to be unordered sets (the items of a shape or presentation representation:
//     placements and styled items, whose order carries no meaning) are sorted by those hashes;
//  3. entities are renumbered in pre-order from the roots (entities nobody references),
//     roots sorted by hash, children in the order they appear in the text.
// Equal hashes mean equal subtrees. Known gap: two distinct but equal subtrees (two products
// with identical geometry) referenced from elsewhere can still swap numbers between runs.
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
    uint64_t hash = 0;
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
        bool in_str = false;
        const size_t start = i;
        while (i < n) {
            const char c = src[i];
            if (in_str) {
                if (c == '\'') {
                    if (i + 1 < n && src[i + 1] == '\'') ++i;
                    else in_str = false;
                }
            } else if (c == '\'') {
                in_str = true;
            } else if (c == ';') {
                break;
            } else if (c == '#') {
                size_t j = i + 1;
                while (j < n && std::isdigit(static_cast<unsigned char>(src[j]))) ++j;
                e.ref_spans.emplace_back(i - start, j - start);
                i = j;
                continue;
            }
            ++i;
        }
        e.text = src.substr(start, i - start);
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
            stack.pop_back();
        }
    }

    // 3. Pre-order numbering from the roots sorted by hash.
    std::vector<uint32_t> roots;
    for (uint32_t k = 0; k < ents.size(); ++k)
        if (!referenced[k]) roots.push_back(k);
    std::stable_sort(roots.begin(), roots.end(),
                     [&](uint32_t a, uint32_t b) { return ents[a].hash < ents[b].hash; });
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
    for (uint32_t k : order) {
        const Entity& e = ents[k];
        const size_t entity_start = out.size();
        out += '#';
        out += std::to_string(new_id[k]);
        out += " =";
        size_t pos = 0;
        for (size_t r = 0; r < e.ref_spans.size(); ++r) {
            out.append(e.text, pos, e.ref_spans[r].first - pos);
            out += '#';
            out += std::to_string(new_id[e.refs[r]]);
            pos = e.ref_spans[r].second;
        }
        out.append(e.text, pos, std::string::npos);
        out += ";\n";
        if (const size_t m = out.find(kNauoMarker, entity_start); m != std::string::npos)
            out.replace(m, kNauoMarker.size(), std::to_string(++nauo));
    }
    out += tail;
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << out;
    f.close();
    if (!f) throw OutputError(path.string() + ": cannot write STEP file");
}

}  // namespace cad2sg::samples::detail
