// glTF 2.0 importer (.glb / .gltf, KHR_draco_mesh_compression included).
//
// Why our own reader on nlohmann::json rather than Debian's tinygltf: Debian's tinygltf 2.7 is
// built without Draco and rejects every Draco file at load ("accessor invalid bufferView",
// DEPENDENCIES.md trap 3), so Draco needs its own path through the JSON anyway; and a reader
// for untrusted files must bounds-check every accessor against its buffer view and buffer,
// which we would have to redo on top of tinygltf's output. One small reader does both for
// plain and Draco files, with one set of checks and one set of error messages; Draco payloads
// go through draco::Decoder (never draco's GltfDecoder, trap 2).
//
// Size: about 1000 lines, over the ~600 of STYLE.md, kept in one file for now: the hostile-
// input work (issue 17: uri confinement, count checks) is rewriting its checks, and a split
// under it would only make that merge harder. Once it lands: the JSON and accessor checks,
// the Draco path and the mapping to the Scene go to a file each.
//
// Mapping to the Scene:
// * every scene's root nodes go under the Scene root; a file with one scene and one root node
//   without a mesh and without a transform (what our writer emits) maps that node onto the
//   Scene root, so a round trip keeps the node count;
// * a glTF mesh is one Scene Mesh (its primitives merged, one Primitive each), shared by every
//   node that references it; glTF meshes whose primitives use exactly the same accessors and
//   differ only in one material (our writer's material-override variants) become the same
//   Scene mesh plus a node material_override;
// * TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN (as triangles; a strip's degenerate joins
//   dropped); points and lines are skipped and counted in notes; missing normals are generated
//   (area-weighted, counted in notes); `extras.source_path` goes back to Scene::source_path;
// * the node TRS channels of the first animation become ImportReport::animation, node ids
//   mapped to the Scene's (read_animation).
#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/vertex_normals.h"
#include "referenced_file.h"
#include "registry.h"

namespace cad2sg::detail {
namespace {

using nlohmann::json;
constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;
constexpr const char* kDracoExt = "KHR_draco_mesh_compression";

/// TRIANGLES (4), TRIANGLE_STRIP (5), TRIANGLE_FAN (6): what becomes triangles.
bool triangle_mode(int64_t mode) { return mode >= 4 && mode <= 6; }

/// Appends the triangles `list` draws in `mode` (strips and fans skip their degenerate
/// joins; a list keeps every triangle, as written).
void append_triangles(const std::vector<uint32_t>& list, int64_t mode, std::vector<uint32_t>& out) {
    if (mode == 4) {
        out.insert(out.end(), list.begin(), list.end() - std::ptrdiff_t(list.size() % 3));
        return;
    }
    append_strip_triangles(list, mode == 6, out);
}

uint32_t read_u32(const std::string& s, size_t at) {
    uint32_t v = 0;
    std::memcpy(&v, s.data() + at, 4);
    return v;
}

std::optional<std::vector<unsigned char>> base64_decode(std::string_view in) {
    static const auto table = [] {
        std::array<int8_t, 256> t{};
        t.fill(-1);
        const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(a[i])] = static_cast<int8_t>(i);
        return t;
    }();
    std::vector<unsigned char> out;
    out.reserve(in.size() / 4 * 3);
    uint32_t acc = 0;
    int bits = 0;
    for (char c : in) {
        if (c == '=') break;
        if (c == '\n' || c == '\r' || c == ' ') continue;
        const int v = table[static_cast<unsigned char>(c)];
        if (v < 0) return std::nullopt;
        acc = (acc << 6) | uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<unsigned char>((acc >> bits) & 0xFF));
        }
    }
    return out;
}

std::string percent_decode(std::string_view s) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() &&
            std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out.push_back(
                static_cast<char>(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16)));
            i += 2;
        } else {
            out.push_back(s[i]);
        }
    }
    return out;
}

/// One parse of one file: owns the JSON, the buffers and the caches; every lookup throws
/// InputError naming the file and the JSON path of the problem.
class GltfReader {
  public:
    GltfReader(const std::filesystem::path& path, bool allow_external_files)
        : path_(path), file_(path.string()), allow_external_(allow_external_files) {}

    Scene read() {
        load_container();
        check_asset_and_extensions();
        load_buffers();
        load_materials();
        build_nodes();
        Scene s = builder_.build(file_);
        if (root_name_) s.name[0] = *root_name_;
        if (root_source_path_) s.source_path[0] = *root_source_path_;
        if (root_local_ != glm::dmat4(1.0)) {
            s.local[0] = root_local_;
            s.update_world();
        }
        read_animation(s);
        return s;
    }

    /// The node animation read by read() (empty if the file has none).
    [[nodiscard]] Animation& animation() { return animation_; }
    [[nodiscard]] std::vector<std::string>& animation_warnings() { return animation_warnings_; }

  private:
    [[noreturn]] void fail(const std::string& what) const { throw InputError(file_, what); }

    // ---- JSON access with checks ---------------------------------------------------------
    const json& array_at(const char* key, int64_t index, const std::string& who) const {
        if (!doc_.contains(key) || !doc_[key].is_array() || index < 0 ||
            static_cast<size_t>(index) >= doc_[key].size())
            fail(who + " refers to " + key + "[" + std::to_string(index) +
                 "], which does not exist");
        const json& v = doc_[key][static_cast<size_t>(index)];
        if (!v.is_object())
            fail(std::string(key) + "[" + std::to_string(index) + "] is not an object");
        return v;
    }
    int64_t get_int(const json& o, const char* key, int64_t def, const std::string& who) const {
        if (!o.contains(key)) return def;
        const json& v = o[key];
        if (!v.is_number_integer() && !v.is_number_unsigned())
            fail(who + "." + key + " is not an integer");
        return v.get<int64_t>();
    }
    int64_t require_int(const json& o, const char* key, const std::string& who) const {
        if (!o.contains(key)) fail(who + " has no " + key);
        return get_int(o, key, 0, who);
    }
    std::vector<double> get_numbers(const json& o, const char* key, size_t n,
                                    const std::string& who) const {
        if (!o.contains(key)) return {};
        const json& v = o[key];
        if (!v.is_array() || v.size() != n)
            fail(who + "." + key + " must be " + std::to_string(n) + " numbers");
        std::vector<double> out;
        for (const json& x : v) {
            if (!x.is_number()) fail(who + "." + key + " must be numbers");
            out.push_back(x.get<double>());
        }
        return out;
    }
    std::string get_string(const json& o, const char* key) const {
        return o.contains(key) && o[key].is_string() ? o[key].get<std::string>() : std::string();
    }

    // ---- container -------------------------------------------------------------------------
    void load_container() {
        std::ifstream in(path_, std::ios::binary);
        if (!in) fail("cannot open file for reading");
        data_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        data_bytes_ = data_.size();
        std::string json_text;
        if (data_.size() >= 4 && read_u32(data_, 0) == kGlbMagic) {
            if (data_.size() < 20)
                fail("truncated glb: " + std::to_string(data_.size()) + " bytes, no JSON chunk");
            const uint32_t version = read_u32(data_, 4), length = read_u32(data_, 8);
            if (version != 2)
                fail("glb container version " + std::to_string(version) + " (only 2 is supported)");
            if (length > data_.size())
                fail("truncated glb: header says " + std::to_string(length) + " bytes, file has " +
                     std::to_string(data_.size()));
            const uint32_t json_len = read_u32(data_, 12);
            if (read_u32(data_, 16) != kChunkJson) fail("glb: first chunk is not JSON");
            if (uint64_t(20) + json_len > length)
                fail("truncated glb: JSON chunk runs past the end of the file");
            json_text = data_.substr(20, json_len);
            const size_t bin_at = 20 + size_t(json_len);
            if (bin_at + 8 <= length) {
                const uint32_t bin_len = read_u32(data_, bin_at);
                if (read_u32(data_, bin_at + 4) == kChunkBin) {
                    if (uint64_t(bin_at) + 8 + bin_len > length)
                        fail("truncated glb: BIN chunk runs past the end of the file");
                    bin_offset_ = bin_at + 8;
                    bin_size_ = bin_len;
                }
            }
        } else {
            json_text = std::move(data_);
            data_.clear();
        }
        try {
            doc_ = json::parse(json_text);
        } catch (const json::exception& e) {
            // parse_error, and out_of_range for a number that overflows ("1e99999"; found by
            // gltf_fuzz): json::exception is the base of both.
            fail(std::string("invalid glTF JSON: ") + e.what());
        }
        if (!doc_.is_object()) fail("invalid glTF: the JSON is not an object");
    }

    void check_asset_and_extensions() {
        if (!doc_.contains("asset") || !doc_["asset"].is_object())
            fail("not glTF: no \"asset\" object");
        const std::string version = get_string(doc_["asset"], "version");
        if (version.rfind("2.", 0) != 0)
            fail("glTF version '" + version + "' (only 2.x is supported)");
        if (doc_.contains("extensionsRequired") && doc_["extensionsRequired"].is_array()) {
            for (const json& e : doc_["extensionsRequired"]) {
                const std::string name = e.is_string() ? e.get<std::string>() : std::string("?");
                // Geometry decoders we implement, and extensions that only change shading.
                const bool ok = name == kDracoExt || name == "KHR_mesh_quantization" ||
                                name.rfind("KHR_materials_", 0) == 0 ||
                                name == "KHR_texture_transform";
                if (!ok) fail("requires glTF extension " + name + ", which is not supported");
            }
        }
    }

    void load_buffers() {
        if (!doc_.contains("buffers")) return;
        if (!doc_["buffers"].is_array()) fail("buffers is not an array");
        const json& bufs = doc_["buffers"];
        buffers_.resize(bufs.size());
        for (size_t i = 0; i < bufs.size(); ++i) {
            const std::string who = "buffers[" + std::to_string(i) + "]";
            const json& b = array_at("buffers", int64_t(i), who);
            const int64_t len = require_int(b, "byteLength", who);
            if (len < 0) fail(who + ".byteLength is negative");
            const std::string uri = get_string(b, "uri");
            Buffer& out = buffers_[i];
            if (uri.empty()) {
                if (i != 0 || (bin_size_ == 0 && len > 0))
                    fail(who + " has no uri and there is no glb BIN chunk for it");
                out.data = reinterpret_cast<const unsigned char*>(data_.data()) + bin_offset_;
                out.size = bin_size_;
            } else if (uri.rfind("data:", 0) == 0) {
                const size_t comma = uri.find(',');
                if (comma == std::string::npos ||
                    uri.substr(0, comma).find(";base64") == std::string::npos)
                    fail(who + ": data URI is not base64");
                auto bytes = base64_decode(std::string_view(uri).substr(comma + 1));
                if (!bytes) fail(who + ": data URI holds invalid base64");
                owned_.emplace_back(bytes->begin(), bytes->end());
                out.data = reinterpret_cast<const unsigned char*>(owned_.back().data());
                out.size = owned_.back().size();
            } else {
                // A local file, confined to this file's folder (referenced_file.h).
                const std::string rel = percent_decode(uri);
                if (rel.find("://") != std::string::npos)
                    fail(who + ": external URI " + uri + " is not a local file");
                std::string why;
                const auto ref = resolve_referenced_file(path_, rel, allow_external_, why);
                if (!ref) fail(who + ": buffer file '" + uri + "' " + why);
                if (ref->size < static_cast<uint64_t>(len))
                    fail(who + ": byteLength " + std::to_string(len) + " but buffer file '" + uri +
                         "' holds only " + std::to_string(ref->size) + " bytes (truncated?)");
                auto bytes = read_referenced_file(*ref, static_cast<uint64_t>(len), why);
                if (!bytes) fail(who + ": buffer file '" + uri + "' " + why);
                owned_.push_back(std::move(*bytes));
                out.data = reinterpret_cast<const unsigned char*>(owned_.back().data());
                out.size = owned_.back().size();
            }
            if (static_cast<uint64_t>(len) > out.size)
                fail(who + ": byteLength " + std::to_string(len) + " but only " +
                     std::to_string(out.size) + " bytes of data (truncated?)");
            out.size = static_cast<size_t>(len);
            data_bytes_ += out.size;
        }
    }

    /// The bytes of a buffer view, checked against its buffer.
    struct View {
        const unsigned char* data;
        size_t size;
        size_t stride;
    };
    View view(int64_t index, const std::string& who) const {
        const std::string vw = "bufferViews[" + std::to_string(index) + "]";
        const json& v = array_at("bufferViews", index, who);
        const int64_t b = require_int(v, "buffer", vw);
        if (b < 0 || static_cast<size_t>(b) >= buffers_.size())
            fail(vw + " refers to missing buffer " + std::to_string(b));
        const int64_t off = get_int(v, "byteOffset", 0, vw), len = require_int(v, "byteLength", vw);
        const int64_t stride = get_int(v, "byteStride", 0, vw);
        const Buffer& buf = buffers_[static_cast<size_t>(b)];
        if (off < 0 || len < 0 || stride < 0 ||
            static_cast<uint64_t>(off) + static_cast<uint64_t>(len) > buf.size)
            fail(vw + " (offset " + std::to_string(off) + ", length " + std::to_string(len) +
                 ") lies outside buffer " + std::to_string(b) + " (" + std::to_string(buf.size) +
                 " bytes)");
        return {buf.data + off, static_cast<size_t>(len), static_cast<size_t>(stride)};
    }

    // ---- animation ---------------------------------------------------------------------------
    /// The node TRS channels of animations[0] into animation_ (glTF 2.0 section 3.11).
    /// Every accessor is read through read_accessor (counts checked against the bytes);
    /// input and output counts must agree, times be finite, >= 0 and increasing, values
    /// finite: otherwise InputError naming the file and the channel. What the Animation model
    /// cannot hold is skipped with a warning: CUBICSPLINE samplers, morph target weights,
    /// channels on nodes outside the scene, further animations. cad2sg's writer stores the
    /// sampling rate and loop period in `extras` (fps, loop_period); with them, times that
    /// are k / fps rounded to float are restored exactly.
    void read_animation(Scene& s) {
        if (!doc_.contains("animations")) return;
        if (!doc_["animations"].is_array()) fail("animations is not an array");
        const json& all = doc_["animations"];
        if (all.empty()) return;
        if (all.size() > 1)
            animation_warnings_.push_back(
                std::to_string(all.size() - 1) +
                " animation(s) after the first ignored (cad2sg plays one)");
        const std::string aw = "animations[0]";
        const json& a = array_at("animations", 0, "the file");
        if (!a.contains("channels") || !a["channels"].is_array())
            fail(aw + " has no channels array");
        if (!a.contains("samplers") || !a["samplers"].is_array())
            fail(aw + " has no samplers array");
        const json& samplers = a["samplers"];
        animation_.name = get_string(a, "name");
        if (animation_.name.empty()) animation_.name = "animation";
        double fps = 0.0, loop = 0.0;
        if (a.contains("extras") && a["extras"].is_object()) {
            const json& ex = a["extras"];
            if (ex.contains("fps") && ex["fps"].is_number()) fps = ex["fps"].get<double>();
            if (ex.contains("loop_period") && ex["loop_period"].is_number())
                loop = ex["loop_period"].get<double>();
            if (!(std::isfinite(fps) && fps > 0.0 && fps <= 1000.0)) fps = 0.0;
            if (!(std::isfinite(loop) && loop > 0.0)) loop = 0.0;
        }
        animation_.fps = fps;
        animation_.loop_period = loop;
        std::map<uint32_t, size_t> track_of;  // Scene node -> index in animation_.tracks
        size_t cubic = 0, weights = 0, off_scene = 0;
        uint64_t total_keys = 0;
        for (size_t ci = 0; ci < a["channels"].size(); ++ci) {
            const std::string cw = aw + ".channels[" + std::to_string(ci) + "]";
            const json& c = a["channels"][ci];
            if (!c.is_object() || !c.contains("target") || !c["target"].is_object())
                fail(cw + " has no target object");
            const json& t = c["target"];
            const std::string path = get_string(t, "path");
            if (path == "weights") {
                ++weights;
                continue;
            }
            if (path != "translation" && path != "rotation" && path != "scale")
                fail(cw + ".target.path '" + path +
                     "' is not translation, rotation, scale or weights");
            if (!t.contains("node")) continue;  // targets an extension's object: not ours
            const int64_t gnode = require_int(t, "node", cw + ".target");
            array_at("nodes", gnode, cw + ".target");
            const int64_t si = require_int(c, "sampler", cw);
            if (si < 0 || size_t(si) >= samplers.size() || !samplers[size_t(si)].is_object())
                fail(cw + " refers to sampler " + std::to_string(si) + ", which does not exist");
            const std::string sw = aw + ".samplers[" + std::to_string(si) + "]";
            const json& smp = samplers[size_t(si)];
            std::string interp = get_string(smp, "interpolation");
            if (interp.empty()) interp = "LINEAR";
            if (interp == "CUBICSPLINE") {
                ++cubic;
                continue;
            }
            if (interp != "LINEAR" && interp != "STEP")
                fail(sw + ".interpolation '" + interp + "' is not LINEAR, STEP or CUBICSPLINE");
            const auto it = scene_node_.find(gnode);
            if (it == scene_node_.end()) {  // e.g. an MSFT_lod alternate, which is in no scene
                ++off_scene;
                continue;
            }
            const uint32_t node = it->second;
            if (const auto tr = track_of.find(node); tr != track_of.end()) {
                const NodeTrack& t0 = animation_.tracks[tr->second];
                const AnimationKeys& k0 = path == "translation" ? t0.translation_keys
                                          : path == "rotation"  ? t0.rotation_keys
                                                                : t0.scale_keys;
                if (!k0.empty()) {  // before reading: repeats cost nothing
                    animation_warnings_.push_back(cw + ": a second " + path +
                                                  " channel for nodes[" + std::to_string(gnode) +
                                                  "] ignored");
                    continue;
                }
            }
            size_t n_in = 0, n_out = 0;
            const int comps = path == "rotation" ? 4 : 3;
            const int64_t in_acc = require_int(smp, "input", sw),
                          out_acc = require_int(smp, "output", sw);
            if (get_int(array_at("accessors", in_acc, sw), "componentType", 0, sw) != 5126)
                fail(sw + ": input accessor " + std::to_string(in_acc) + " is not FLOAT times");
            if (comps == 4 && get_string(array_at("accessors", out_acc, sw), "type") != "VEC4")
                fail(sw + ": rotation output accessor " + std::to_string(out_acc) + " is not VEC4");
            std::vector<double> times = read_accessor(in_acc, 1, false, n_in, sw + ".input");
            const std::vector<double> vals =
                read_accessor(out_acc, comps, false, n_out, sw + ".output");
            if (n_in == 0) fail(sw + ": no keys");
            // Channels may share one sampler: bound the keys copied out by the file's bytes, so
            // that many small channels over one big accessor cannot multiply the memory.
            total_keys += n_in;
            if (total_keys > std::max<uint64_t>(data_bytes_ / 4, uint64_t(1) << 20))
                fail(sw + ": the animation's channels hold " + std::to_string(total_keys) +
                     " keys, more than the file's " + std::to_string(data_bytes_) +
                     " bytes describe");
            if (n_out != n_in)
                fail(sw + ": " + std::to_string(n_in) + " key times but " + std::to_string(n_out) +
                     " values");
            for (size_t k = 0; k < n_in; ++k) {
                if (!std::isfinite(times[k]) || times[k] < 0.0)
                    fail(sw + ": key time " + std::to_string(k) + " is not finite or negative");
                if (k > 0 && !(times[k] > times[k - 1]))
                    fail(sw + ": key times are not increasing at key " + std::to_string(k));
            }
            for (double v : vals)
                if (!std::isfinite(v)) fail(sw + ": a " + path + " value is not finite");
            // cad2sg's sampled animations: key k at k / fps, exactly.
            if (fps > 0.0) {
                bool sampled = true;
                for (size_t k = 0; k < n_in && sampled; ++k)
                    sampled = std::abs(times[k] - double(k) / fps) <=
                              1e-6 * std::max(1.0, double(k) / fps);
                if (sampled)
                    for (size_t k = 0; k < n_in; ++k) times[k] = double(k) / fps;
            }
            auto [ti, fresh] = track_of.try_emplace(node, animation_.tracks.size());
            if (fresh) {
                NodeTrack tr;
                tr.node = node;
                // The rest pose for paths without a channel: the node's own TRS.
                if (!decompose_trs(s.local[node], tr.translation, tr.rotation, tr.scale, 1e-6))
                    fail(cw + ": animated " + "nodes[" + std::to_string(gnode) +
                         "] has a matrix that is not TRS");
                animation_.tracks.push_back(std::move(tr));
            }
            NodeTrack& tr = animation_.tracks[ti->second];
            AnimationKeys& keys = path == "translation" ? tr.translation_keys
                                  : path == "rotation"  ? tr.rotation_keys
                                                        : tr.scale_keys;
            keys.interpolation = interp == "STEP" ? Interpolation::Step : Interpolation::Linear;
            keys.times = std::move(times);
            keys.values.resize(n_in);
            for (size_t k = 0; k < n_in; ++k)
                keys.values[k] =
                    comps == 4
                        ? glm::dvec4(vals[4 * k], vals[4 * k + 1], vals[4 * k + 2], vals[4 * k + 3])
                        : glm::dvec4(vals[3 * k], vals[3 * k + 1], vals[3 * k + 2], 0.0);
        }
        if (cubic)
            animation_warnings_.push_back(std::to_string(cubic) +
                                          " CUBICSPLINE animation channel(s) ignored");
        if (weights)
            animation_warnings_.push_back(std::to_string(weights) +
                                          " morph target weight channel(s) ignored");
        if (off_scene) s.notes["gltf_animation_channels_off_scene"] = int64_t(off_scene);
        if (const auto problems = animation_.validate(s); !problems.empty()) fail(problems.front());
    }

    // ---- accessors ---------------------------------------------------------------------------
    static int component_size(int64_t ct) {
        switch (ct) {
            case 5120:
            case 5121:
                return 1;
            case 5122:
            case 5123:
                return 2;
            case 5125:
            case 5126:
                return 4;
            default:
                return 0;
        }
    }
    static int type_components(const std::string& t) {
        if (t == "SCALAR") return 1;
        if (t == "VEC2") return 2;
        if (t == "VEC3") return 3;
        if (t == "VEC4") return 4;
        if (t == "MAT4") return 16;
        return 0;
    }

    /// Reads accessor `index` as `comps`-component floats (normalized integers are scaled,
    /// KHR_mesh_quantization style), or as integers when `as_index`. Every byte is
    /// bounds-checked against the buffer view.
    /// `first`/`take` read elements [first, first + take) counted from the accessor's first
    /// element (take < 0: to its end); a window may start before it, in the same view.
    std::vector<double> read_accessor(int64_t index, int comps_wanted, bool as_index,
                                      size_t& count_out, const std::string& who, int64_t first = 0,
                                      int64_t take = -1) const {
        const std::string aw = "accessors[" + std::to_string(index) + "]";
        const json& a = array_at("accessors", index, who);
        const int64_t ct = require_int(a, "componentType", aw);
        const int64_t full_count = require_int(a, "count", aw);
        // A window may reach outside the accessor's own elements, within its buffer view
        // (the view bounds are checked below).
        const int64_t count = take >= 0 ? take : full_count - first;
        if (count < 0) fail(aw + ": element window out of range");
        const int csize = component_size(ct);
        const int comps = type_components(get_string(a, "type"));
        if (!csize) fail(aw + ": unknown componentType " + std::to_string(ct));
        if (comps == 0) fail(aw + ": unknown type '" + get_string(a, "type") + "'");
        if (comps != comps_wanted && !(comps_wanted == 4 && comps == 3))
            fail(aw + ": type " + get_string(a, "type") + " where " + std::to_string(comps_wanted) +
                 " components are expected");
        if (full_count < 0) fail(aw + ": negative count");
        if (a.contains("sparse")) fail(aw + ": sparse accessors are not supported");
        const bool normalized =
            a.contains("normalized") && a["normalized"].is_boolean() && a["normalized"].get<bool>();
        // Every count is checked against the bytes behind it before anything is allocated: a
        // 2 KB file may declare 2^62 elements.
        const size_t elem = size_t(csize) * size_t(comps);
        if (!a.contains("bufferView")) {
            // All zeros, as the spec says; more of them than the file has bytes is no model.
            if (uint64_t(count) > data_bytes_ / elem + 1)
                fail(aw + ": " + std::to_string(count) +
                     " elements without a bufferView, more than "
                     "the file's " +
                     std::to_string(data_bytes_) + " bytes can describe");
            count_out = static_cast<size_t>(count);
            return std::vector<double>(count_out * size_t(comps), 0.0);
        }
        const View v = view(require_int(a, "bufferView", aw), aw);
        const size_t stride = v.stride ? v.stride : elem;
        if (get_int(a, "byteOffset", 0, aw) < 0) fail(aw + ": negative byteOffset");
        if (first > 0 && uint64_t(first) > v.size / stride)
            fail(aw + ": element window out of range");
        const int64_t off = get_int(a, "byteOffset", 0, aw) + first * int64_t(stride);
        if (off < 0) fail(aw + ": element window out of range");
        if (count > 0) {
            // off + stride * (count - 1) + elem <= v.size, without overflow
            const bool fits = stride >= elem && uint64_t(off) <= v.size &&
                              elem <= v.size - uint64_t(off) &&
                              uint64_t(count - 1) <= (v.size - uint64_t(off) - elem) / stride;
            if (!fits)
                fail(aw + ": " + std::to_string(count) + " elements from offset " +
                     std::to_string(off) + " run past the end of its buffer view (" +
                     std::to_string(v.size) + " bytes)");
        }
        count_out = static_cast<size_t>(count);
        std::vector<double> out(count_out * size_t(comps), 0.0);
        for (size_t i = 0; i < count_out; ++i) {
            const unsigned char* p = v.data + off + i * stride;
            for (int c = 0; c < comps; ++c) {
                const unsigned char* q = p + c * csize;
                double x = 0;
                switch (ct) {
                    case 5120: {
                        int8_t t;
                        std::memcpy(&t, q, 1);
                        x = normalized ? std::max(t / 127.0, -1.0) : t;
                        break;
                    }
                    case 5121: {
                        uint8_t t;
                        std::memcpy(&t, q, 1);
                        x = normalized ? t / 255.0 : t;
                        break;
                    }
                    case 5122: {
                        int16_t t;
                        std::memcpy(&t, q, 2);
                        x = normalized ? std::max(t / 32767.0, -1.0) : t;
                        break;
                    }
                    case 5123: {
                        uint16_t t;
                        std::memcpy(&t, q, 2);
                        x = normalized ? t / 65535.0 : t;
                        break;
                    }
                    case 5125: {
                        uint32_t t;
                        std::memcpy(&t, q, 4);
                        x = t;
                        break;
                    }
                    case 5126: {
                        float t;
                        std::memcpy(&t, q, 4);
                        x = t;
                        break;
                    }
                }
                if (as_index && ct == 5126) fail(aw + ": indices must be unsigned integers");
                out[i * size_t(comps) + size_t(c)] = x;
            }
        }
        if (comps == 3 && comps_wanted == 4) {  // COLOR_0 as VEC3: add alpha 1
            std::vector<double> rgba(count_out * 4, 1.0);
            for (size_t i = 0; i < count_out; ++i)
                for (int c = 0; c < 3; ++c) rgba[i * 4 + size_t(c)] = out[i * 3 + size_t(c)];
            return rgba;
        }
        return out;
    }

    // ---- materials ---------------------------------------------------------------------------
    void load_materials() {
        if (!doc_.contains("materials") || !doc_["materials"].is_array()) return;
        for (size_t i = 0; i < doc_["materials"].size(); ++i) {
            const std::string who = "materials[" + std::to_string(i) + "]";
            const json& m = array_at("materials", int64_t(i), who);
            Material mat;
            mat.name = get_string(m, "name");
            mat.metallic = 1.0f;  // glTF defaults
            mat.roughness = 1.0f;
            float alpha = 1.0f;
            if (m.contains("pbrMetallicRoughness") && m["pbrMetallicRoughness"].is_object()) {
                const json& p = m["pbrMetallicRoughness"];
                const auto c = get_numbers(p, "baseColorFactor", 4, who + ".pbrMetallicRoughness");
                if (!c.empty()) {
                    mat.base_color = glm::vec3(float(c[0]), float(c[1]), float(c[2]));
                    alpha = float(c[3]);
                }
                if (p.contains("metallicFactor") && p["metallicFactor"].is_number())
                    mat.metallic = p["metallicFactor"].get<float>();
                if (p.contains("roughnessFactor") && p["roughnessFactor"].is_number())
                    mat.roughness = p["roughnessFactor"].get<float>();
            }
            // Only BLEND makes alpha an opacity; OPAQUE ignores it, MASK is cut-out.
            mat.opacity = get_string(m, "alphaMode") == "BLEND" ? alpha : 1.0f;
            mat.double_sided = m.contains("doubleSided") && m["doubleSided"].is_boolean() &&
                               m["doubleSided"].get<bool>();
            material_map_.push_back(static_cast<int32_t>(builder_.add_material(mat)));
        }
    }
    int32_t scene_material(const json& prim, const std::string& who) const {
        const int64_t m = get_int(prim, "material", -1, who);
        if (m < 0) return -1;
        if (static_cast<size_t>(m) >= material_map_.size())
            fail(who + " refers to materials[" + std::to_string(m) + "], which does not exist");
        return material_map_[static_cast<size_t>(m)];
    }

    // ---- meshes ------------------------------------------------------------------------------
    /// What identifies a primitive's geometry (not its material): attributes, indices, mode
    /// and the Draco payload.
    std::string geometry_key(const json& prim) const {
        json k = json::object();
        k["a"] = prim.contains("attributes") ? prim["attributes"] : json();
        k["i"] = prim.contains("indices") ? prim["indices"] : json();
        k["m"] = prim.contains("mode") ? prim["mode"] : json();
        if (prim.contains("extensions") && prim["extensions"].is_object() &&
            prim["extensions"].contains(kDracoExt))
            k["d"] = prim["extensions"][kDracoExt];
        return k.dump();
    }

    struct MeshRef {
        int32_t mesh = -1;
        int32_t override_material = -1;
    };

    /// The Scene mesh (and material override) for glTF mesh `index`, built on first use.
    MeshRef mesh_ref(int64_t index, const std::string& who) {
        if (auto it = mesh_refs_.find(index); it != mesh_refs_.end()) return it->second;
        const std::string mw = "meshes[" + std::to_string(index) + "]";
        const json& gm = array_at("meshes", index, who);
        if (!gm.contains("primitives") || !gm["primitives"].is_array())
            fail(mw + " has no primitives array");
        std::string key;
        std::vector<int32_t> mats;
        for (size_t p = 0; p < gm["primitives"].size(); ++p) {
            const json& prim = gm["primitives"][p];
            if (!prim.is_object())
                fail(mw + ".primitives[" + std::to_string(p) + "] is not an object");
            key += geometry_key(prim) + "|";
            mats.push_back(scene_material(prim, mw + ".primitives[" + std::to_string(p) + "]"));
        }
        MeshRef ref;
        if (auto it = geometry_.find(key); it != geometry_.end()) {
            // Same geometry as an earlier glTF mesh: share it; one uniform different material
            // becomes a node override (the writer's override variants), else a new mesh.
            const auto& [mesh_id, base_mats] = it->second;
            const bool uniform =
                !mats.empty() &&
                std::all_of(mats.begin(), mats.end(), [&](int32_t m) { return m == mats[0]; });
            if (mats == base_mats) {
                ref.mesh = mesh_id;
            } else if (uniform && mats[0] >= 0) {
                ref.mesh = mesh_id;
                ref.override_material = mats[0];
            }
        }
        if (ref.mesh < 0) {
            Mesh m = build_mesh(gm, mw);
            if (!m.positions.empty() && !m.indices.empty()) {
                ref.mesh = static_cast<int32_t>(builder_.add_mesh(std::move(m)));
                geometry_.try_emplace(key, ref.mesh, mats);
            }
        }
        mesh_refs_.emplace(index, ref);
        return ref;
    }

    /// A primitive's vertex attributes as one window of buffer views: every attribute a
    /// plain (not sparse) accessor with a buffer view, all the same count and the same first
    /// element in their views. `key` names the views and layouts, not the offsets.
    struct VertexWindow {
        std::string key;
        int64_t start = 0, count = 0;
    };
    std::optional<VertexWindow> vertex_window(const json& attrs) const {
        VertexWindow w;
        bool first = true;
        for (const auto& [name, value] : attrs.items()) {
            if (!value.is_number_integer()) return std::nullopt;
            const int64_t index = value.get<int64_t>();
            if (index < 0 || !doc_.contains("accessors") || !doc_["accessors"].is_array() ||
                static_cast<size_t>(index) >= doc_["accessors"].size())
                return std::nullopt;
            const json& a = doc_["accessors"][static_cast<size_t>(index)];
            if (!a.is_object() || a.contains("sparse") || !a.contains("bufferView") ||
                !a["bufferView"].is_number_integer() || !a.contains("count") ||
                !a["count"].is_number_integer() || !a.contains("componentType") ||
                !a["componentType"].is_number_integer())
                return std::nullopt;
            const int64_t bv = a["bufferView"].get<int64_t>();
            if (bv < 0 || !doc_.contains("bufferViews") || !doc_["bufferViews"].is_array() ||
                static_cast<size_t>(bv) >= doc_["bufferViews"].size())
                return std::nullopt;
            const json& v = doc_["bufferViews"][static_cast<size_t>(bv)];
            const int csize = component_size(a["componentType"].get<int64_t>());
            const int comps = type_components(get_string(a, "type"));
            const int64_t off = a.contains("byteOffset") && a["byteOffset"].is_number_integer()
                                    ? a["byteOffset"].get<int64_t>()
                                    : 0;
            int64_t stride =
                v.is_object() && v.contains("byteStride") && v["byteStride"].is_number_integer()
                    ? v["byteStride"].get<int64_t>()
                    : 0;
            if (stride == 0) stride = int64_t(csize) * comps;
            if (stride <= 0 || off < 0) return std::nullopt;
            const int64_t start = off / stride, count = a["count"].get<int64_t>();
            // Larger windows cannot be indexed (uint32); read_accessor says why.
            if (count < 0 || count > INT32_MAX || start > INT32_MAX) return std::nullopt;
            if (first) {
                w.start = start;
                w.count = count;
                first = false;
            } else if (start != w.start || count != w.count) {
                return std::nullopt;
            }
            const bool normalized = a.contains("normalized") && a["normalized"].is_boolean() &&
                                    a["normalized"].get<bool>();
            w.key += name + ':' + std::to_string(bv) + ',' + std::to_string(off % stride) + ',' +
                     std::to_string(csize) + ',' + std::to_string(comps) + ',' +
                     (normalized ? "n;" : "u;");
        }
        if (first) return std::nullopt;
        return w;
    }
    std::vector<double> read_attribute(const json& attrs, const char* name, int comps, size_t& n,
                                       const std::string& pw, int64_t first, int64_t take) const {
        return read_accessor(require_int(attrs, name, pw + ".attributes"), comps, false, n, pw,
                             first, take);
    }

    Mesh build_mesh(const json& gm, const std::string& mw) {
        Mesh mesh;
        mesh.name = get_string(gm, "name");
        // Primitives that use the same vertex accessors share one vertex range; so do
        // primitives whose accessors are windows of the same buffer views (cad2sg cuts big
        // parts into 16-bit-index runs that way): their union is read once.
        std::map<std::string, uint32_t> vertex_base;
        struct Union {
            int64_t lo = INT64_MAX, hi = 0;
            int64_t base = -1;  ///< mesh vertex of element `lo`, once read
        };
        std::map<std::string, Union> unions;
        std::vector<std::optional<VertexWindow>> windows(gm["primitives"].size());
        for (size_t p = 0; p < gm["primitives"].size(); ++p) {
            const json& prim = gm["primitives"][p];
            if (!prim.is_object() || !triangle_mode(get_int(prim, "mode", 4, mw)) ||
                !prim.contains("attributes") || !prim["attributes"].is_object() ||
                (prim.contains("extensions") && prim["extensions"].is_object() &&
                 prim["extensions"].contains(kDracoExt)))
                continue;
            windows[p] = vertex_window(prim["attributes"]);
            if (!windows[p]) continue;
            Union& u = unions[windows[p]->key];
            u.lo = std::min(u.lo, windows[p]->start);
            u.hi = std::max(u.hi, windows[p]->start + windows[p]->count);
        }
        for (size_t p = 0; p < gm["primitives"].size(); ++p) {
            const std::string pw = mw + ".primitives[" + std::to_string(p) + "]";
            const json& prim = gm["primitives"][p];
            const int64_t mode = get_int(prim, "mode", 4, pw);
            if (!triangle_mode(mode)) {
                ++builder_.notes()["gltf_non_triangle_primitives"];
                continue;
            }
            if (!prim.contains("attributes") || !prim["attributes"].is_object() ||
                !prim["attributes"].contains("POSITION"))
                fail(pw + " has no POSITION attribute");
            const bool draco = prim.contains("extensions") && prim["extensions"].is_object() &&
                               prim["extensions"].contains(kDracoExt);
            const int32_t material = scene_material(prim, pw);
            const auto first_index = static_cast<uint32_t>(mesh.indices.size());
            if (draco) {
                decode_draco_primitive(prim, pw, mesh);
            } else {
                uint32_t base, nv;
                if (const auto& w = windows[p]) {
                    Union& u = unions[w->key];
                    if (u.base < 0) {
                        u.base = static_cast<int64_t>(mesh.positions.size());
                        read_vertices(prim["attributes"], pw, mesh, u.lo - w->start, u.hi - u.lo);
                    }
                    base = static_cast<uint32_t>(u.base + (w->start - u.lo));
                    nv = static_cast<uint32_t>(w->count);
                } else {
                    const std::string akey = prim["attributes"].dump();
                    if (auto it = vertex_base.find(akey); it != vertex_base.end()) {
                        base = it->second;
                    } else {
                        base = static_cast<uint32_t>(mesh.positions.size());
                        read_vertices(prim["attributes"], pw, mesh);
                        vertex_base.emplace(akey, base);
                    }
                    nv = static_cast<uint32_t>(mesh.positions.size()) - base;
                }
                if (prim.contains("indices")) {
                    size_t n = 0;
                    const auto idx =
                        read_accessor(require_int(prim, "indices", pw), 1, true, n, pw);
                    for (double x : idx) {
                        if (x >= nv)
                            fail(pw + ": index " + std::to_string(uint64_t(x)) + " out of range (" +
                                 std::to_string(nv) + " vertices)");
                    }
                    std::vector<uint32_t> list(n);
                    for (size_t k = 0; k < n; ++k) list[k] = base + static_cast<uint32_t>(idx[k]);
                    append_triangles(list, mode, mesh.indices);
                } else {
                    std::vector<uint32_t> list(nv);
                    for (uint32_t k = 0; k < nv; ++k) list[k] = base + k;
                    append_triangles(list, mode, mesh.indices);
                }
            }
            const auto count = static_cast<uint32_t>(mesh.indices.size()) - first_index;
            if (count) mesh.primitives.push_back({first_index, count, material});
        }
        finish_attributes(mesh, mw);
        return mesh;
    }

    /// Appends one set of vertex attributes (POSITION and, if present, NORMAL, TEXCOORD_0,
    /// COLOR_0, each as long as POSITION).
    /// `first`/`take` as in read_accessor, relative to these accessors (first may be
    /// negative: elements before the accessor's own window, in the same buffer view).
    void read_vertices(const json& attrs, const std::string& pw, Mesh& mesh, int64_t first = 0,
                       int64_t take = -1) {
        size_t n = 0;
        const auto pos = read_attribute(attrs, "POSITION", 3, n, pw, first, take);
        const size_t before = mesh.positions.size();
        for (size_t i = 0; i < n; ++i) {
            const glm::vec3 p{float(pos[3 * i]), float(pos[3 * i + 1]), float(pos[3 * i + 2])};
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                fail(pw + ": POSITION holds NaN or infinite values");
            mesh.positions.push_back(p);
        }
        auto optional_attr = [&](const char* name, int comps, auto&& push) {
            if (!attrs.contains(name)) return false;
            size_t m = 0;
            const auto v = read_attribute(attrs, name, comps, m, pw, first, take);
            if (m != n)
                fail(pw + ": " + name + " has " + std::to_string(m) + " elements, POSITION " +
                     std::to_string(n));
            for (size_t i = 0; i < m; ++i) push(&v[i * size_t(comps)]);
            return true;
        };
        // Attributes missing on some primitives but present on others are padded so that
        // every array stays as long as `positions` (or empty).
        const bool has_n = optional_attr("NORMAL", 3, [&](const double* d) {
            pad(mesh.normals, before, glm::vec3(0.0f));
            mesh.normals.emplace_back(float(d[0]), float(d[1]), float(d[2]));
        });
        const bool has_t = optional_attr("TEXCOORD_0", 2, [&](const double* d) {
            pad(mesh.texcoords, before, glm::vec2(0.0f));
            mesh.texcoords.emplace_back(float(d[0]), float(d[1]));
        });
        const bool has_c = optional_attr("COLOR_0", 4, [&](const double* d) {
            pad(mesh.colors, before, glm::vec4(1.0f));
            mesh.colors.emplace_back(float(d[0]), float(d[1]), float(d[2]), float(d[3]));
        });
        if (!has_n) missing_normals_ = true;
        if (!has_t && !mesh.texcoords.empty())
            mesh.texcoords.resize(mesh.positions.size(), glm::vec2(0.0f));
        if (!has_c && !mesh.colors.empty())
            mesh.colors.resize(mesh.positions.size(), glm::vec4(1.0f));
        if (!has_n && !mesh.normals.empty())
            mesh.normals.resize(mesh.positions.size(), glm::vec3(0.0f));
    }
    template <class V>
    static void pad(std::vector<V>& v, size_t to, const V& fill) {
        if (v.size() < to) v.resize(to, fill);
    }

    void decode_draco_primitive(const json& prim, const std::string& pw, Mesh& mesh) {
        const json& ext = prim["extensions"][kDracoExt];
        const std::string ew = pw + ".extensions." + kDracoExt;
        if (!ext.is_object() || !ext.contains("attributes") || !ext["attributes"].is_object())
            fail(ew + " has no attributes object");
        const View v = view(require_int(ext, "bufferView", ew), ew);
        draco::DecoderBuffer db;
        db.Init(reinterpret_cast<const char*>(v.data), v.size);
        draco::Decoder dec;
        auto decoded = dec.DecodeMeshFromBuffer(&db);
        if (!decoded.ok())
            fail(ew + ": Draco decoding failed: " + decoded.status().error_msg_string());
        const std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
        const uint32_t np = dm->num_points();
        const auto base = static_cast<uint32_t>(mesh.positions.size());
        auto attribute = [&](const char* name) -> const draco::PointAttribute* {
            if (!ext["attributes"].contains(name)) return nullptr;
            const int64_t id = get_int(ext["attributes"], name, -1, ew + ".attributes");
            const draco::PointAttribute* a =
                id >= 0 ? dm->GetAttributeByUniqueId(uint32_t(id)) : nullptr;
            if (!a)
                fail(ew + ": Draco data has no attribute " + std::to_string(id) + " for " + name);
            return a;
        };
        const draco::PointAttribute* pos = attribute("POSITION");
        if (!pos) fail(ew + " has no POSITION");
        const draco::PointAttribute* nrm = attribute("NORMAL");
        const draco::PointAttribute* tex = attribute("TEXCOORD_0");
        const draco::PointAttribute* col = attribute("COLOR_0");
        if (nrm)
            pad(mesh.normals, base, glm::vec3(0.0f));
        else
            missing_normals_ = true;
        if (tex) pad(mesh.texcoords, base, glm::vec2(0.0f));
        if (col) pad(mesh.colors, base, glm::vec4(1.0f));
        for (uint32_t i = 0; i < np; ++i) {
            const draco::PointIndex pi(i);
            glm::vec3 p(0.0f);
            pos->ConvertValue<float>(pos->mapped_index(pi), 3, &p.x);
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                fail(ew + ": a decoded POSITION is NaN or infinite");  // found by draco_fuzz
            mesh.positions.push_back(p);
            if (nrm) {
                glm::vec3 n(0.0f);
                nrm->ConvertValue<float>(nrm->mapped_index(pi), 3, &n.x);
                mesh.normals.push_back(n);
            }
            if (tex) {
                glm::vec2 t(0.0f);
                tex->ConvertValue<float>(tex->mapped_index(pi), 2, &t.x);
                mesh.texcoords.push_back(t);
            }
            if (col) {
                glm::vec4 c(1.0f);
                col->ConvertValue<float>(col->mapped_index(pi),
                                         int8_t(std::min<int>(4, col->num_components())), &c.x);
                mesh.colors.push_back(c);
            }
        }
        if (!mesh.normals.empty()) mesh.normals.resize(mesh.positions.size(), glm::vec3(0.0f));
        if (!mesh.texcoords.empty()) mesh.texcoords.resize(mesh.positions.size(), glm::vec2(0.0f));
        if (!mesh.colors.empty()) mesh.colors.resize(mesh.positions.size(), glm::vec4(1.0f));
        for (uint32_t f = 0; f < dm->num_faces(); ++f) {
            const draco::Mesh::Face& face = dm->face(draco::FaceIndex(f));
            for (int c = 0; c < 3; ++c) {
                const uint32_t idx = face[c].value();
                if (idx >= np) fail(ew + ": Draco face index out of range");
                mesh.indices.push_back(base + idx);
            }
        }
    }

    /// Normals: kept where the file has them (renormalised), generated area-weighted from the
    /// triangles where it has none (counted in notes as generated_normals).
    void finish_attributes(Mesh& mesh, const std::string& mw) {
        (void)mw;
        const size_t nv = mesh.positions.size();
        if (nv == 0) return;
        if (missing_normals_ || mesh.normals.size() != nv) {
            std::vector<glm::vec3> acc(nv, glm::vec3(0.0f));
            add_area_weighted_normals<glm::vec3>(mesh.positions, mesh.indices, acc);
            // Only vertices the file gave no normal receive generated ones.
            const bool had_some = mesh.normals.size() == nv;
            for (size_t i = 0; i < nv; ++i)
                if (!had_some || glm::length(mesh.normals[i]) == 0.0f) {
                    if (!had_some) mesh.normals.resize(nv, glm::vec3(0.0f));
                    mesh.normals[i] = acc[i];
                }
            ++builder_.notes()["generated_normals"];
        }
        for (glm::vec3& n : mesh.normals) n = unit_normal_or_up(n);
        missing_normals_ = false;
        mesh.compute_bounds();
    }

    // ---- nodes -------------------------------------------------------------------------------
    glm::dmat4 node_matrix(const json& n, const std::string& who) const {
        const auto m = get_numbers(n, "matrix", 16, who);
        if (!m.empty()) return glm::make_mat4(m.data());
        glm::dmat4 out(1.0);
        const auto t = get_numbers(n, "translation", 3, who);
        const auto r = get_numbers(n, "rotation", 4, who);
        const auto s = get_numbers(n, "scale", 3, who);
        if (!t.empty()) out = glm::translate(out, glm::dvec3(t[0], t[1], t[2]));
        if (!r.empty()) out *= glm::mat4_cast(glm::normalize(glm::dquat(r[3], r[0], r[1], r[2])));
        if (!s.empty()) out = glm::scale(out, glm::dvec3(s[0], s[1], s[2]));
        for (int c = 0; c < 4; ++c)
            for (int k = 0; k < 4; ++k)
                if (!std::isfinite(out[c][k]))
                    fail(who + ": transform holds NaN or infinite values");
        return out;
    }

    void build_nodes() {
        const size_t node_count =
            doc_.contains("nodes") && doc_["nodes"].is_array() ? doc_["nodes"].size() : 0;
        std::vector<int64_t> roots;
        if (doc_.contains("scenes") && doc_["scenes"].is_array() && !doc_["scenes"].empty()) {
            for (size_t s = 0; s < doc_["scenes"].size(); ++s) {
                const json& sc = doc_["scenes"][s];
                if (!sc.is_object() || !sc.contains("nodes")) continue;
                if (!sc["nodes"].is_array())
                    fail("scenes[" + std::to_string(s) + "].nodes is not an array");
                for (const json& r : sc["nodes"]) {
                    if (!r.is_number_integer())
                        fail("scenes[" + std::to_string(s) + "].nodes holds a non-integer");
                    roots.push_back(r.get<int64_t>());
                }
            }
        } else {  // no scenes: every node without a parent is a root
            std::vector<bool> child(node_count, false);
            for (size_t i = 0; i < node_count; ++i)
                if (doc_["nodes"][i].is_object() && doc_["nodes"][i].contains("children") &&
                    doc_["nodes"][i]["children"].is_array())
                    for (const json& c : doc_["nodes"][i]["children"])
                        if (c.is_number_integer() && c.get<int64_t>() >= 0 &&
                            size_t(c.get<int64_t>()) < node_count)
                            child[size_t(c.get<int64_t>())] = true;
            for (size_t i = 0; i < node_count; ++i)
                if (!child[i]) roots.push_back(int64_t(i));
        }

        // One root without a mesh (our writer's layout) becomes the Scene root, keeping its
        // transform (e.g. the writer's Z-up to Y-up rotation).
        std::vector<std::pair<int64_t, uint32_t>> stack;  // (glTF node, Scene parent)
        std::vector<bool> visited(node_count, false);
        if (roots.size() == 1) {
            const std::string who = "nodes[" + std::to_string(roots[0]) + "]";
            const json& n = array_at("nodes", roots[0], "scenes");
            if (!n.contains("mesh")) {
                visited[size_t(roots[0])] = true;
                scene_node_[roots[0]] = 0;
                root_local_ = node_matrix(n, who);
                root_name_ = get_string(n, "name");
                if (n.contains("extras") && n["extras"].is_object())
                    root_source_path_ = get_string(n["extras"], "source_path");
                push_children(n, who, 0, stack);
                roots.clear();
            }
        }
        for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, 0u);

        // Iterative depth-first walk (a deep file cannot overflow the stack).
        while (!stack.empty()) {
            const auto [gi, parent] = stack.back();
            stack.pop_back();
            const std::string who = "nodes[" + std::to_string(gi) + "]";
            const json& n = array_at("nodes", gi, "a scene or node");
            if (visited[size_t(gi)]) fail(who + " has two parents or is part of a cycle");
            visited[size_t(gi)] = true;
            const glm::dmat4 m = node_matrix(n, who);
            MeshRef ref;
            if (n.contains("mesh")) ref = mesh_ref(require_int(n, "mesh", who), who);
            std::string name = get_string(n, "name");
            std::string source_path;
            std::string kind_name;
            if (n.contains("extras") && n["extras"].is_object()) {
                source_path = get_string(n["extras"], "source_path");
                kind_name = get_string(n["extras"], "kind");
            }
            NodeKind kind = NodeKind::Group;
            if (ref.mesh >= 0)
                kind = NodeKind::Geometry;
            else if (kind_name == "transform" || (kind_name.empty() && m != glm::dmat4(1.0)))
                kind = NodeKind::Transform;
            // A part whose mesh had nothing drawable stays as a node, counted, without a mesh.
            if (ref.mesh < 0 && (kind_name == "geometry" || n.contains("mesh")))
                ++builder_.notes()["gltf_parts_without_geometry"];
            if (name.empty()) name = "node" + std::to_string(gi);
            const uint32_t id = builder_.add_node(parent, kind, std::move(name), m, ref.mesh,
                                                  std::move(source_path));
            // This walk adds nodes in pre-order, children in file order, which is the order
            // SceneBuilder::build lays them out in: builder id = Scene id.
            scene_node_[gi] = id;
            if (ref.override_material >= 0)
                builder_.set_material_override(id, ref.override_material);
            push_children(n, who, id, stack);
        }
    }

    void push_children(const json& n, const std::string& who, uint32_t id,
                       std::vector<std::pair<int64_t, uint32_t>>& stack) const {
        if (!n.contains("children")) return;
        if (!n["children"].is_array()) fail(who + ".children is not an array");
        const json& ch = n["children"];
        for (size_t k = ch.size(); k-- > 0;) {  // reversed: children come out in file order
            if (!ch[k].is_number_integer()) fail(who + ".children holds a non-integer");
            const int64_t c = ch[k].get<int64_t>();
            array_at("nodes", c, who + ".children");
            stack.emplace_back(c, id);
        }
    }

    struct Buffer {
        const unsigned char* data = nullptr;
        size_t size = 0;
    };

    std::filesystem::path path_;
    std::string file_;
    std::string data_;
    size_t bin_offset_ = 0, bin_size_ = 0;
    uint64_t data_bytes_ = 0;  ///< the file's size plus every buffer's byteLength
    json doc_;
    std::vector<Buffer> buffers_;
    std::vector<std::string> owned_;  ///< buffers from data URIs and files
    bool allow_external_ = false;     ///< ImportOptions::allow_external_files
    std::vector<int32_t> material_map_;
    SceneBuilder builder_{"root"};
    std::map<int64_t, MeshRef> mesh_refs_;
    std::map<std::string, std::pair<int32_t, std::vector<int32_t>>> geometry_;
    std::optional<std::string> root_name_, root_source_path_;
    std::map<int64_t, uint32_t> scene_node_;  ///< glTF node -> Scene node (the nodes of a scene)
    Animation animation_;
    std::vector<std::string> animation_warnings_;
    glm::dmat4 root_local_{1.0};
    bool missing_normals_ = false;
};

class GltfImporter final : public Importer {
  public:
    std::string_view format() const override { return "glTF"; }
    std::vector<std::string> extensions() const override { return {".glb", ".gltf"}; }
    bool sniff(std::string_view head) const override {
        if (head.size() >= 4 && head.substr(0, 4) == "glTF") return true;
        const size_t first = head.find_first_not_of(" \t\r\n");
        if (first == std::string_view::npos || head[first] != '{') return false;
        return head.find("\"asset\"") != std::string_view::npos;
    }
    Scene read(const std::filesystem::path& path, const ImportOptions& opt,
               ImportReport& report) const override {
        const auto t0 = std::chrono::steady_clock::now();
        GltfReader reader(path, opt.allow_external_files);
        Scene s = reader.read();
        report.animation = std::move(reader.animation());
        for (auto& w : reader.animation_warnings()) report.warn(std::move(w));
        report.unit = "m";
        report.unit_to_metre = 1.0;
        report.read_seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        for (const auto& [k, v] : s.notes) report.counts[k] = v;
        if (auto it = s.notes.find("gltf_non_triangle_primitives"); it != s.notes.end())
            report.warn(std::to_string(it->second) + " non-triangle primitive(s) skipped");
        return s;
    }
};

}  // namespace

std::unique_ptr<Importer> make_gltf_importer() { return std::make_unique<GltfImporter>(); }

}  // namespace cad2sg::detail
