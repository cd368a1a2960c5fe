// glTF 2.0 writer: a Scene into one tinygltf::Model, serialised as .glb or .gltf.
//
// Layout decisions (see gltf_writer.h for the contract):
// * glTF node i is Scene node i (pre-order, node 0 = the root, the one root of scene 0), so a
//   part id in `extras.part_id` is both the Scene node id and the glTF node index.
// * One glTF mesh per (Scene mesh, material override) pair actually used; the variants of one
//   Scene mesh share every accessor, only `primitive.material` differs. Sharing therefore
//   survives: 18 instances of 5 parts give 5 glTF meshes.
// * Positions stay float in the mesh's own frame (importers choose it near the mesh); the node
//   transforms go out as TRS with JSON doubles, so a part 1e6 m from the origin keeps its 1 mm
//   features: the offset lives in the double translation, never in the float vertex data.
// * `.gltf` embeds its buffer as a base64 data URI rather than a `.bin` beside it: one file is
//   one atomic rename (AtomicFile), and nothing can be left half-written next to it.
// * Indices are UNSIGNED_SHORT wherever a primitive's vertex span fits below 65535 (65535
//   itself is the primitive-restart value, which the Khronos validator rejects); bigger
//   primitives are cut into runs that fit (see plan_runs), else UNSIGNED_INT.
// * With `strips`, each run is one TRIANGLE_STRIP (mode 5) where that is shorter than its
//   list: the strips of a run are joined by degenerate triangles (glTF forbids primitive
//   restart), so a run stays one primitive and one accessor.
#include "cad2sg/converters/gltf_writer.h"

#include <spdlog/spdlog.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <span>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "cad2sg/converters/mesh_ops.h"
#include "cad2sg/graph/atomic_file.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/parallel.h"
#include "gltf_draco.h"

namespace cad2sg {
namespace {

constexpr int kArrayBuffer = TINYGLTF_TARGET_ARRAY_BUFFER;                  // 34962
constexpr int kElementArrayBuffer = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;   // 34963
constexpr const char* kDracoExt = "KHR_draco_mesh_compression";
constexpr const char* kLodExt = "MSFT_lod";
/// glb chunk lengths are uint32; keep a margin for the JSON chunk and headers.
constexpr size_t kMaxBufferBytes = 0xFFFFFFFFull - (64u << 20);

/// Appends byte ranges to buffer 0 as buffer views, each starting 4-byte aligned.
class BufferWriter {
public:
    explicit BufferWriter(tinygltf::Model& m) : model_(m) {
        if (model_.buffers.empty()) model_.buffers.emplace_back();
    }
    /// Returns the new buffer view's index. `target` 0 = none (Draco payloads). `stride`
    /// must be given for vertex data that several accessors share.
    int add_view(const void* data, size_t bytes, int target, int stride = 0) {
        auto& buf = model_.buffers[0].data;
        const size_t offset = buf.size();
        if (offset + bytes + 4 > kMaxBufferBytes)
            throw OutputError("glTF buffer would exceed 4 GiB (glb limit)");
        buf.resize(offset + bytes);
        if (bytes) std::memcpy(buf.data() + offset, data, bytes);
        buf.resize((buf.size() + 3) & ~size_t(3), 0);
        tinygltf::BufferView v;
        v.buffer = 0;
        v.byteOffset = offset;
        v.byteLength = bytes;
        v.target = target;
        v.byteStride = stride;  // 0 = not written (tightly packed)
        model_.bufferViews.push_back(std::move(v));
        return static_cast<int>(model_.bufferViews.size() - 1);
    }

private:
    tinygltf::Model& model_;
};

int add_accessor(tinygltf::Model& m, int view, size_t byte_offset, int component, int type,
                 size_t count, std::vector<double> mn = {}, std::vector<double> mx = {}) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.byteOffset = byte_offset;
    a.componentType = component;
    a.type = type;
    a.count = count;
    a.minValues = std::move(mn);
    a.maxValues = std::move(mx);
    m.accessors.push_back(std::move(a));
    return static_cast<int>(m.accessors.size() - 1);
}

/// Float min/max of positions, as the validator compares them with the float data exactly.
std::pair<std::vector<double>, std::vector<double>> position_min_max(
    std::span<const glm::vec3> p) {
    glm::vec3 mn(std::numeric_limits<float>::max()), mx(-std::numeric_limits<float>::max());
    for (const glm::vec3& v : p) {
        mn = glm::min(mn, v);
        mx = glm::max(mx, v);
    }
    return {{mn.x, mn.y, mn.z}, {mx.x, mx.y, mx.z}};
}

/// Unit normals (the validator checks unit length); degenerate ones become +Z.
std::vector<glm::vec3> unit_normals(std::span<const glm::vec3> n, size_t& repaired) {
    std::vector<glm::vec3> out(n.begin(), n.end());
    for (glm::vec3& v : out) {
        const float len = glm::length(v);
        if (!(len > 1e-20f) || !std::isfinite(len)) {
            v = glm::vec3(0, 0, 1);
            ++repaired;
        } else {
            v /= len;
        }
    }
    return out;
}

std::vector<glm::vec4> clamped_colors(std::span<const glm::vec4> c) {
    std::vector<glm::vec4> out(c.begin(), c.end());
    for (glm::vec4& v : out) v = glm::clamp(v, glm::vec4(0.0f), glm::vec4(1.0f));
    return out;
}

tinygltf::Material to_gltf(const Material& m) {
    auto c01 = [](double v) { return std::clamp(std::isfinite(v) ? v : 0.0, 0.0, 1.0); };
    tinygltf::Material g;
    g.name = m.name;
    g.pbrMetallicRoughness.baseColorFactor = {c01(m.base_color.r), c01(m.base_color.g),
                                              c01(m.base_color.b), c01(m.opacity)};
    g.pbrMetallicRoughness.metallicFactor = c01(m.metallic);
    g.pbrMetallicRoughness.roughnessFactor = c01(m.roughness);
    if (m.opacity < 1.0f) g.alphaMode = "BLEND";
    g.doubleSided = m.double_sided;
    return g;
}

/// Writes a node's local transform as TRS when it decomposes exactly (rotation, scale with a
/// possibly negative determinant, translation) and as a matrix otherwise. Identity writes
/// nothing. All values are JSON doubles. Returns false if only a matrix would do (shear).
bool set_transform(tinygltf::Node& n, const glm::dmat4& m) {
    if (m == glm::dmat4(1.0)) return true;
    const bool affine = m[0][3] == 0.0 && m[1][3] == 0.0 && m[2][3] == 0.0 && m[3][3] == 1.0;
    glm::dvec3 c[3] = {glm::dvec3(m[0]), glm::dvec3(m[1]), glm::dvec3(m[2])};
    glm::dvec3 s(glm::length(c[0]), glm::length(c[1]), glm::length(c[2]));
    bool trs = affine && s.x > 1e-300 && s.y > 1e-300 && s.z > 1e-300;
    if (trs) {
        // A mirror (negative determinant) is a negative scale; glTF flips the winding for it.
        if (glm::dot(c[0], glm::cross(c[1], c[2])) < 0.0) s.x = -s.x;
        const glm::dmat3 r(c[0] / s.x, c[1] / s.y, c[2] / s.z);
        const glm::dmat3 rtr = glm::transpose(r) * r;
        for (int i = 0; i < 3 && trs; ++i)
            for (int j = 0; j < 3 && trs; ++j)
                trs = std::abs(rtr[i][j] - (i == j ? 1.0 : 0.0)) < 1e-9;
        if (trs) {
            const glm::dquat q = glm::normalize(glm::quat_cast(r));
            const glm::dvec3 t(m[3]);
            if (t != glm::dvec3(0.0)) n.translation = {t.x, t.y, t.z};
            if (std::abs(q.w) < 1.0) n.rotation = {q.x, q.y, q.z, q.w};
            if (s != glm::dvec3(1.0)) n.scale = {s.x, s.y, s.z};
            return true;
        }
    }
    n.matrix.assign(glm::value_ptr(m), glm::value_ptr(m) + 16);
    return false;
}

/// glTF is Y-up: a Z-up scene (STEP, IGES) gets a -90 degree rotation about X on its root,
/// mapping (x, y, z) to (x, z, -y), so CAD models stand upright in every viewer.
glm::dmat4 to_gltf_up(const Scene& s) {
    glm::dmat4 r(1.0);
    if (s.up_axis == UpAxis::Z) {
        r[1] = glm::dvec4(0, 0, -1, 0);
        r[2] = glm::dvec4(0, 1, 0, 0);
    }
    return r;
}

/// Builds the model: owns the per-mesh accessor cache and the variant map.
class ModelBuilder {
public:
    ModelBuilder(const Scene& s, const GltfWriteOptions& opt, tinygltf::Model& m)
        : scene_(s), opt_(opt), model_(m), buffer_(m), cache_(s.meshes.size()) {}

    void build() {
        model_.asset.version = "2.0";
        model_.asset.generator = opt_.generator;
        if (!scene_.source_file.empty()) {
            tinygltf::Value::Object o;
            o["source_file"] = tinygltf::Value(scene_.source_file);
            model_.asset.extras = tinygltf::Value(std::move(o));
        }
        // Reserve the plain-layout size up front: growing a buffer of hundreds of MB by
        // doubling spent most of the write time in memmove (Draco output is far smaller).
        if (!opt_.draco) {
            size_t bytes = 0;
            for (const Mesh& m : scene_.meshes)
                bytes += m.positions.size() * 12 + m.normals.size() * 12 + m.texcoords.size() * 8 +
                         m.colors.size() * 16 + m.indices.size() * 4 + 20;
            model_.buffers[0].data.reserve(std::min(bytes, kMaxBufferBytes));
        }
        for (const Material& mat : scene_.materials) model_.materials.push_back(to_gltf(mat));
        if (opt_.draco) {
            model_.extensionsUsed.push_back(kDracoExt);
            model_.extensionsRequired.push_back(kDracoExt);
            encode_all_draco();
        } else if (opt_.strips) {
            prepare_all_strips();
        }
        if (!opt_.draco && opt_.quantize) {
            model_.extensionsUsed.push_back("KHR_mesh_quantization");
            model_.extensionsRequired.push_back("KHR_mesh_quantization");
            dequant_.assign(scene_.meshes.size(), glm::dmat4(1.0));
        }

        const size_t n = scene_.node_count();
        model_.nodes.resize(n);
        size_t non_trs = 0;
        for (size_t i = 0; i < n; ++i) {
            tinygltf::Node& g = model_.nodes[i];
            g.name = scene_.name[i];
            if (!set_transform(g, i == 0 ? to_gltf_up(scene_) * scene_.local[0] : scene_.local[i]))
                ++non_trs;
            tinygltf::Value::Object extras;
            if (!scene_.source_path[i].empty())
                extras["source_path"] = tinygltf::Value(scene_.source_path[i]);
            extras["part_id"] = tinygltf::Value(static_cast<int>(i));
            extras["kind"] = tinygltf::Value(std::string(to_string(scene_.kind[i])));
            g.extras = tinygltf::Value(std::move(extras));
            if (scene_.parent[i] >= 0)
                model_.nodes[static_cast<size_t>(scene_.parent[i])].children.push_back(
                    static_cast<int>(i));
            const int32_t mesh_id = scene_.mesh[i];
            if (mesh_id >= 0 && static_cast<size_t>(mesh_id) < scene_.meshes.size())
                g.mesh = mesh_for(static_cast<size_t>(mesh_id), scene_.material_override[i]);
            if (quantized() && !set_quantized_transform(g, i, dequant_of_node(i))) ++non_trs;
        }
        add_lod_nodes();
        if (non_trs)
            spdlog::warn("glTF: {} node transform(s) with shear written as matrices", non_trs);
        if (repaired_normals_)
            spdlog::warn("glTF: {} zero-length normal(s) replaced by +Z", repaired_normals_);

        tinygltf::Scene sc;
        sc.name = n ? scene_.name[0] : std::string("scene");
        if (n) sc.nodes.push_back(0);
        model_.scenes.push_back(std::move(sc));
        model_.defaultScene = 0;
        if (model_.buffers[0].data.empty()) model_.buffers.clear();
    }

    double draco_max_error() const { return draco_max_; }
    double quantize_max_error() const { return quant_max_; }
    double quantize_max_normal_deg() const { return quant_max_normal_deg_; }
    size_t triangles_written() const { return triangles_written_; }
    size_t indices_written() const { return indices_written_; }
    double draco_rms_error() const {
        return draco_samples_ ? std::sqrt(draco_sum_sq_ / static_cast<double>(draco_samples_)) : 0.0;
    }

private:
    /// The glTF primitives of one Scene mesh with their Scene materials; built on first use.
    struct MeshEntry {
        bool built = false;
        std::vector<tinygltf::Primitive> prims;
        std::vector<int32_t> material;
    };

    int mesh_for(size_t mesh_id, int32_t override_mat) {
        if (override_mat >= 0 && static_cast<size_t>(override_mat) >= scene_.materials.size())
            override_mat = -1;
        MeshEntry& e = cache_[mesh_id];
        if (!e.built) {
            build_primitives(mesh_id, e);
            e.built = true;
        }
        if (e.prims.empty()) return -1;  // nothing drawable: the node keeps no mesh ref
        const auto key = std::make_pair(mesh_id, override_mat);
        if (auto it = variants_.find(key); it != variants_.end()) return it->second;

        tinygltf::Mesh gm;
        gm.name = scene_.meshes[mesh_id].name;
        for (size_t p = 0; p < e.prims.size(); ++p) {
            tinygltf::Primitive prim = e.prims[p];
            const int32_t mat = override_mat >= 0 ? override_mat : e.material[p];
            prim.material = mat >= 0 && static_cast<size_t>(mat) < scene_.materials.size()
                                ? mat
                                : default_material();
            gm.primitives.push_back(std::move(prim));
        }
        model_.meshes.push_back(std::move(gm));
        const int idx = static_cast<int>(model_.meshes.size() - 1);
        variants_.emplace(key, idx);
        return idx;
    }

    /// Scene::mesh_lods as MSFT_lod: each geometry node whose mesh has coarser versions gets
    /// `extensions.MSFT_lod.ids`, naming one extra node per level (finest first) that copies
    /// the node's transform and draws the coarser mesh. Per the extension, those nodes are
    /// not children of any node: a viewer without MSFT_lod draws the full-detail mesh.
    void add_lod_nodes() {
        if (scene_.mesh_lods.size() != scene_.meshes.size()) return;
        const size_t n = scene_.node_count();
        bool any = false;
        for (size_t i = 0; i < n; ++i) {
            const int32_t mesh_id = scene_.mesh[i];
            if (mesh_id < 0 || model_.nodes[i].mesh < 0) continue;
            const auto& lods = scene_.mesh_lods[static_cast<size_t>(mesh_id)];
            if (lods.empty()) continue;
            tinygltf::Value::Array ids;
            for (size_t k = 0; k < lods.size(); ++k) {
                const int32_t l = lods[k];
                if (l < 0 || static_cast<size_t>(l) >= scene_.meshes.size()) continue;
                const int gm = mesh_for(static_cast<size_t>(l), scene_.material_override[i]);
                if (gm < 0) continue;
                tinygltf::Node lod = model_.nodes[i];
                lod.children.clear();
                lod.mesh = gm;
                if (quantized()) set_quantized_transform(lod, i, dequant_of_mesh(l));
                lod.name = scene_.name[i] + "_lod" + std::to_string(k + 1);
                model_.nodes.push_back(std::move(lod));
                ids.emplace_back(static_cast<int>(model_.nodes.size() - 1));
            }
            if (ids.empty()) continue;
            tinygltf::Value::Object ext;
            ext["ids"] = tinygltf::Value(std::move(ids));
            model_.nodes[i].extensions[kLodExt] = tinygltf::Value(std::move(ext));
            any = true;
        }
        if (any) model_.extensionsUsed.push_back(kLodExt);
    }

    /// glTF's own default material is metallic 1 (renders CAD dark): use a CAD grey instead.
    int default_material() {
        if (default_material_ < 0) {
            Material m;
            m.name = "cad2sg_default";
            model_.materials.push_back(to_gltf(m));
            default_material_ = static_cast<int>(model_.materials.size() - 1);
        }
        return default_material_;
    }

    /// Quantizes mesh `mesh_id`'s positions over its box (uniform scale, so normals stay
    /// normals under the node transform) and its unit `normals`; records the dequantization
    /// and the largest errors.
    void quantize_vertices(size_t mesh_id, const std::vector<glm::vec3>& normals,
                           std::vector<int16_t>& qpos, std::vector<int8_t>& qnrm) {
        const Mesh& mesh = scene_.meshes[mesh_id];
        const auto [lo, hi] = position_min_max(mesh.positions);
        const glm::dvec3 mn(lo[0], lo[1], lo[2]), mx(hi[0], hi[1], hi[2]);
        const glm::dvec3 centre = 0.5 * (mn + mx);
        double half = 0.5 * std::max({mx.x - mn.x, mx.y - mn.y, mx.z - mn.z});
        if (!(half > 0.0) || !std::isfinite(half)) half = 1.0;
        dequant_[mesh_id] =
            glm::scale(glm::translate(glm::dmat4(1.0), centre), glm::dvec3(half));
        qpos.assign(mesh.positions.size() * 4, 0);
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
            const glm::dvec3 u = (glm::dvec3(mesh.positions[v]) - centre) / half;
            for (int c = 0; c < 3; ++c) {
                const auto q = static_cast<int16_t>(std::clamp(std::lround(u[c] * 32767.0), -32767L, 32767L));
                qpos[4 * v + size_t(c)] = q;
                const double back = centre[c] + half * (q / 32767.0);
                quant_max_ = std::max(quant_max_, std::abs(back - double(mesh.positions[v][c])));
            }
        }
        qnrm.assign(normals.size() * 4, 0);
        for (size_t v = 0; v < normals.size(); ++v) {
            glm::dvec3 back(0.0);
            for (int c = 0; c < 3; ++c) {
                const auto q = static_cast<int8_t>(std::clamp(std::lround(normals[v][c] * 127.0), -127L, 127L));
                qnrm[4 * v + size_t(c)] = q;
                back[c] = q / 127.0;
            }
            const double len = glm::length(back);
            if (len > 0.0) {
                const double cosang = std::clamp(glm::dot(back / len, glm::dvec3(normals[v])), -1.0, 1.0);
                quant_max_normal_deg_ = std::max(quant_max_normal_deg_, std::acos(cosang) * 180.0 / M_PI);
            }
        }
    }

    /// A run of one primitive's indices with one index type (see plan_runs).
    struct Run {
        uint32_t lo = 0, hi = 0;  ///< vertex span
        size_t offset = 0;        ///< into mesh.indices while planned; then into i16 or i32
        uint32_t count = 0;       ///< indices
        bool u16 = true;
        int32_t material = 0;
        int mode = TINYGLTF_MODE_TRIANGLES;
    };
    /// A run's indices after strip_run (absolute vertex ids) and how they draw.
    struct RunIndices {
        std::vector<uint32_t> idx;
        size_t triangles = 0;
        int mode = TINYGLTF_MODE_TRIANGLES;
    };
    struct IndexRuns {
        std::vector<Run> runs;
        std::vector<uint16_t> i16;
        std::vector<uint32_t> i32;
        size_t triangles = 0;  ///< drawn by the runs
    };

    /// Index ranges: a primitive whose vertices all fit below 65535 (the restart value) gets
    /// 16-bit indices. A bigger one is cut, in triangle order, into runs whose vertex span
    /// stays below that, each with 16-bit indices relative to the run's lowest vertex and
    /// vertex accessors that start there (same buffer views, an accessor byteOffset):
    /// tessellated faces keep their vertices together, so a 1.2 M-index part becomes a few
    /// runs and half its index bytes. Where the spans are scattered (runs would be short),
    /// the primitive keeps 32-bit indices.
    static std::vector<Run> plan_runs(const Mesh& mesh) {
        std::vector<Run> runs;
        const size_t nv = mesh.positions.size();
        if (nv == 0 || mesh.indices.empty()) return runs;
        constexpr uint32_t kSpan = 65535;  // lo..hi must satisfy hi - lo < kSpan
        constexpr uint32_t kMinRunTriangles = 2048;
        for (const Primitive& p : mesh.primitives) {
            if (p.index_count < 3 ||
                static_cast<size_t>(p.first_index) + p.index_count > mesh.indices.size())
                continue;
            const uint32_t count = p.index_count - p.index_count % 3;
            const uint32_t* idx = mesh.indices.data() + p.first_index;
            std::vector<Run> mine;
            if (nv <= kSpan) {
                mine.push_back({0, static_cast<uint32_t>(nv - 1), 0, count, true, p.material});
            } else {
                Run r{UINT32_MAX, 0, 0, 0, true, p.material};
                for (uint32_t t = 0; t < count; t += 3) {
                    const uint32_t lo = std::min({r.lo, idx[t], idx[t + 1], idx[t + 2]});
                    const uint32_t hi = std::max({r.hi, idx[t], idx[t + 1], idx[t + 2]});
                    if (r.count > 0 && hi - lo >= kSpan) {
                        mine.push_back(r);
                        r = Run{UINT32_MAX, 0, t, 0, true, p.material};
                        r.lo = std::min({idx[t], idx[t + 1], idx[t + 2]});
                        r.hi = std::max({idx[t], idx[t + 1], idx[t + 2]});
                    } else {
                        r.lo = lo;
                        r.hi = hi;
                    }
                    r.count += 3;
                }
                if (r.count > 0) mine.push_back(r);
                // One triangle alone may span more than 65535 vertices, and many short runs
                // cost more accessors than they save: keep 32 bits then.
                const bool scattered = std::any_of(mine.begin(), mine.end(), [](const Run& x) {
                    return x.hi - x.lo >= kSpan;
                }) || mine.size() > 1 + count / (3 * kMinRunTriangles);
                if (scattered)
                    mine.assign(1, Run{0, static_cast<uint32_t>(nv - 1), 0, count, false,
                                       p.material});
            }
            for (Run& r : mine) {
                r.offset += p.first_index;
                runs.push_back(r);
            }
        }
        return runs;
    }

    /// A planned run as a strip where that is shorter than its list (isolated triangles are
    /// not); otherwise its list, less the triangles that draw nothing.
    static RunIndices strip_run(const Mesh& mesh, const Run& r) {
        RunIndices out;
        const uint32_t* src = mesh.indices.data() + r.offset;
        std::vector<uint32_t> local(r.count);
        for (uint32_t k = 0; k < r.count; ++k) local[k] = src[k] - r.lo;
        StripResult st = triangle_strip(local, r.hi - r.lo + 1);
        out.triangles = st.triangles;
        if (st.indices.size() < r.count) {
            out.idx = std::move(st.indices);
            out.mode = TINYGLTF_MODE_TRIANGLE_STRIP;
        } else if (st.dropped_degenerate) {
            append_strip_triangles(st.indices, false, out.idx);
        } else {
            out.idx = std::move(local);
        }
        for (uint32_t& v : out.idx) v += r.lo;
        return out;
    }

    /// The runs with their indices packed into the 16- and 32-bit arrays: `stripped[k]` for
    /// run k, or with `stripped` empty the mesh's own lists (runs without triangles go).
    static IndexRuns assemble(const Mesh& mesh, std::vector<Run> runs,
                              const std::vector<RunIndices>& stripped = {}) {
        IndexRuns out;
        for (size_t k = 0; k < runs.size(); ++k) {
            Run r = runs[k];
            std::span<const uint32_t> idx(mesh.indices.data() + r.offset, r.count);
            size_t triangles = r.count / 3;
            if (!stripped.empty()) {
                idx = stripped[k].idx;
                triangles = stripped[k].triangles;
                r.mode = stripped[k].mode;
            }
            if (triangles == 0) continue;
            r.count = static_cast<uint32_t>(idx.size());
            if (r.u16) {
                r.offset = out.i16.size();
                for (uint32_t v : idx) out.i16.push_back(static_cast<uint16_t>(v - r.lo));
            } else {
                r.offset = out.i32.size();
                out.i32.insert(out.i32.end(), idx.begin(), idx.end());
            }
            out.triangles += triangles;
            out.runs.push_back(r);
        }
        return out;
    }

    /// Throws OutputError naming the mesh if an index is not below its vertex count.
    static void check_indices(const Mesh& mesh) {
        const size_t nv = mesh.positions.size();
        for (uint32_t idx : mesh.indices)
            if (idx >= nv)
                throw OutputError("mesh '" + mesh.name + "': index " + std::to_string(idx) +
                                  " out of range (" + std::to_string(nv) + " vertices)");
    }

    /// With `strips` (0.1-0.2 s per million triangles): every run of every mesh at once, on
    /// all cores (one big part is several runs), before the model is built.
    void prepare_all_strips() {
        const size_t nm = scene_.meshes.size();
        std::vector<std::vector<Run>> plans(nm);
        std::vector<std::pair<size_t, size_t>> jobs;  // (mesh, run)
        for (size_t m = 0; m < nm; ++m) {
            check_indices(scene_.meshes[m]);
            plans[m] = plan_runs(scene_.meshes[m]);
            for (size_t k = 0; k < plans[m].size(); ++k) jobs.emplace_back(m, k);
        }
        // Largest first, so that one big run does not finish last alone.
        std::sort(jobs.begin(), jobs.end(), [&](const auto& a, const auto& b) {
            return plans[a.first][a.second].count > plans[b.first][b.second].count;
        });
        std::vector<std::vector<RunIndices>> done(nm);
        for (size_t m = 0; m < nm; ++m) done[m].resize(plans[m].size());
        parallel_for(jobs.size(), 0, [&](size_t j) {
            const auto [m, k] = jobs[j];
            done[m][k] = strip_run(scene_.meshes[m], plans[m][k]);
        });
        prepared_.resize(nm);
        for (size_t m = 0; m < nm; ++m)
            prepared_[m] = assemble(scene_.meshes[m], std::move(plans[m]), done[m]);
    }

    void build_primitives(size_t mesh_id, MeshEntry& e) {
        const Mesh& mesh = scene_.meshes[mesh_id];
        const size_t nv = mesh.positions.size();
        if (nv == 0 || mesh.indices.empty()) return;
        check_indices(mesh);
        const bool has_n = mesh.normals.size() == nv;
        const bool has_t = mesh.texcoords.size() == nv;
        const bool has_c = mesh.colors.size() == nv;
        if (opt_.draco) {
            build_draco_primitives(mesh_id, e);
            return;
        }

        IndexRuns prepared = prepared_.empty() ? assemble(mesh, plan_runs(mesh))
                                               : std::move(prepared_[mesh_id]);
        triangles_written_ += prepared.triangles;
        indices_written_ += prepared.i16.size() + prepared.i32.size();
        const std::vector<Run>& runs = prepared.runs;
        const std::vector<uint16_t>& i16 = prepared.i16;
        const std::vector<uint32_t>& i32 = prepared.i32;
        if (runs.empty()) return;

        // One buffer view per vertex attribute of the mesh; accessors per vertex span.
        std::vector<glm::vec3> normals;
        std::vector<glm::vec4> colors;
        if (has_n) normals = unit_normals(mesh.normals, repaired_normals_);
        if (has_c) colors = clamped_colors(mesh.colors);
        auto vertex_view = [&](const void* data, size_t elem) {
            return buffer_.add_view(data, nv * elem, kArrayBuffer, static_cast<int>(elem));
        };
        // KHR_mesh_quantization: SHORT positions over the box (4 per vertex: 8-byte stride)
        // and BYTE normals (4 per vertex), both normalized.
        const bool quant = quantized();
        std::vector<int16_t> qpos;
        std::vector<int8_t> qnrm;
        if (quant) quantize_vertices(mesh_id, normals, qpos, qnrm);
        const size_t pos_elem = quant ? 4 * sizeof(int16_t) : sizeof(glm::vec3);
        const size_t nrm_elem = quant ? 4 * sizeof(int8_t) : sizeof(glm::vec3);
        const int pos_view = quant ? vertex_view(qpos.data(), pos_elem)
                                   : vertex_view(mesh.positions.data(), pos_elem);
        const int nrm_view = !has_n ? -1
                             : quant ? vertex_view(qnrm.data(), nrm_elem)
                                     : vertex_view(normals.data(), nrm_elem);
        const int tex_view = has_t ? vertex_view(mesh.texcoords.data(), sizeof(glm::vec2)) : -1;
        const int col_view = has_c ? vertex_view(colors.data(), sizeof(glm::vec4)) : -1;
        const int i16_view =
            i16.empty() ? -1 : buffer_.add_view(i16.data(), i16.size() * 2, kElementArrayBuffer);
        const int i32_view =
            i32.empty() ? -1 : buffer_.add_view(i32.data(), i32.size() * 4, kElementArrayBuffer);
        std::map<std::pair<uint32_t, uint32_t>, std::map<std::string, int>> spans;
        auto attributes = [&](uint32_t lo, uint32_t hi) -> const std::map<std::string, int>& {
            auto [it, fresh] = spans.try_emplace({lo, hi});
            if (!fresh) return it->second;
            auto& attrs = it->second;
            const size_t n = size_t(hi) - lo + 1;
            if (quant) {
                // min/max of a normalized accessor are its integer values.
                std::vector<double> mn(3, 32767.0), mx(3, -32767.0);
                for (size_t v = lo; v < lo + n; ++v)
                    for (int c = 0; c < 3; ++c) {
                        mn[size_t(c)] = std::min(mn[size_t(c)], double(qpos[4 * v + size_t(c)]));
                        mx[size_t(c)] = std::max(mx[size_t(c)], double(qpos[4 * v + size_t(c)]));
                    }
                attrs["POSITION"] = add_accessor(model_, pos_view, lo * pos_elem,
                                                 TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_TYPE_VEC3,
                                                 n, std::move(mn), std::move(mx));
                model_.accessors[size_t(attrs["POSITION"])].normalized = true;
                if (has_n) {
                    attrs["NORMAL"] = add_accessor(model_, nrm_view, lo * nrm_elem,
                                                   TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_TYPE_VEC3, n);
                    model_.accessors[size_t(attrs["NORMAL"])].normalized = true;
                }
            } else {
                auto [mn, mx] = position_min_max(std::span(mesh.positions).subspan(lo, n));
                attrs["POSITION"] = add_accessor(model_, pos_view, lo * pos_elem,
                                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                                 n, std::move(mn), std::move(mx));
                if (has_n)
                    attrs["NORMAL"] = add_accessor(model_, nrm_view, lo * nrm_elem,
                                                   TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                   TINYGLTF_TYPE_VEC3, n);
            }
            if (has_t)
                attrs["TEXCOORD_0"] = add_accessor(model_, tex_view, lo * sizeof(glm::vec2),
                                                   TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                   TINYGLTF_TYPE_VEC2, n);
            if (has_c)
                attrs["COLOR_0"] = add_accessor(model_, col_view, lo * sizeof(glm::vec4),
                                                TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, n);
            return attrs;
        };
        for (const Run& r : runs) {
            tinygltf::Primitive gp;
            gp.mode = r.mode;
            gp.attributes = attributes(r.u16 ? r.lo : 0, r.u16 ? r.hi : uint32_t(nv - 1));
            gp.indices = add_accessor(
                model_, r.u16 ? i16_view : i32_view, r.offset * (r.u16 ? 2 : 4),
                r.u16 ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                TINYGLTF_TYPE_SCALAR, r.count);
            e.prims.push_back(std::move(gp));
            e.material.push_back(r.material);
        }
    }

    /// One primitive encoded by Draco, with its Scene material.
    struct DracoEncoded {
        detail::DracoPrimitiveOutput enc;
        int32_t material = 0;
    };
    struct DracoMesh {
        std::vector<DracoEncoded> prims;
        size_t repaired_normals = 0;
        bool has_n = false, has_t = false, has_c = false;
    };

    /// Draco: every primitive gets its own compacted vertex set, encoded on its own. Pure (no
    /// model state), so the meshes are encoded in parallel before the model is built.
    static DracoMesh encode_draco_mesh(const Mesh& mesh, const GltfWriteOptions& opt) {
        DracoMesh out;
        const size_t nv = mesh.positions.size();
        if (nv == 0 || mesh.indices.empty()) return out;
        const bool has_n = out.has_n = mesh.normals.size() == nv;
        const bool has_t = out.has_t = mesh.texcoords.size() == nv;
        const bool has_c = out.has_c = mesh.colors.size() == nv;
        for (uint32_t idx : mesh.indices)
            if (idx >= nv) return out;  // build_primitives reports it
        std::vector<uint32_t> remap(nv, UINT32_MAX);
        for (const Primitive& p : mesh.primitives) {
            if (p.index_count < 3 ||
                static_cast<size_t>(p.first_index) + p.index_count > mesh.indices.size())
                continue;
            std::vector<glm::vec3> pos, nrm;
            std::vector<glm::vec2> tex;
            std::vector<glm::vec4> col;
            std::vector<uint32_t> idx;
            std::vector<uint32_t> used;
            const uint32_t count = p.index_count - p.index_count % 3;
            idx.reserve(count);
            for (uint32_t k = 0; k < count; ++k) {
                const uint32_t v = mesh.indices[p.first_index + k];
                if (remap[v] == UINT32_MAX) {
                    remap[v] = static_cast<uint32_t>(used.size());
                    used.push_back(v);
                }
                idx.push_back(remap[v]);
            }
            for (uint32_t v : used) {
                pos.push_back(mesh.positions[v]);
                if (has_n) nrm.push_back(mesh.normals[v]);
                if (has_t) tex.push_back(mesh.texcoords[v]);
                if (has_c) col.push_back(mesh.colors[v]);
                remap[v] = UINT32_MAX;  // reset for the next primitive
            }
            if (has_n) nrm = unit_normals(nrm, out.repaired_normals);
            if (has_c) col = clamped_colors(col);
            detail::DracoPrimitiveInput in{pos, nrm, tex, col, idx};
            out.prims.push_back({detail::draco_encode_primitive(in, opt), p.material});
        }
        return out;
    }

    /// Encodes every mesh with Draco, the meshes spread over the cores.
    void encode_all_draco() {
        draco_.assign(scene_.meshes.size(), {});
        parallel_for(scene_.meshes.size(), 0,
                     [&](size_t i) { draco_[i] = encode_draco_mesh(scene_.meshes[i], opt_); });
    }

    /// The glTF primitives of a mesh encoded by encode_all_draco: each its own buffer view;
    /// its accessors keep count/type/min/max but have no bufferView (the spec's rule).
    void build_draco_primitives(size_t mesh_id, MeshEntry& e) {
        DracoMesh& dm = draco_[mesh_id];
        const bool has_n = dm.has_n, has_t = dm.has_t, has_c = dm.has_c;
        repaired_normals_ += dm.repaired_normals;
        for (DracoEncoded& de : dm.prims) {
            detail::DracoPrimitiveOutput& enc = de.enc;
            draco_max_ = std::max(draco_max_, enc.max_error);
            draco_sum_sq_ += enc.sum_squared_error;
            draco_samples_ += enc.error_samples;

            if (enc.decoded_faces == 0) continue;  // all faces degenerate: nothing to draw
            const int view = buffer_.add_view(enc.bytes.data(), enc.bytes.size(), 0);
            const size_t n = enc.decoded_points;
            tinygltf::Primitive gp;
            gp.mode = TINYGLTF_MODE_TRIANGLES;
            tinygltf::Value::Object ext_attrs;
            auto [mn, mx] = position_min_max(enc.decoded_positions);
            gp.attributes["POSITION"] = add_accessor(model_, -1, 0, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                     TINYGLTF_TYPE_VEC3, n, std::move(mn), std::move(mx));
            ext_attrs["POSITION"] = tinygltf::Value(enc.position_id);
            if (has_n) {
                gp.attributes["NORMAL"] = add_accessor(model_, -1, 0, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                       TINYGLTF_TYPE_VEC3, n);
                ext_attrs["NORMAL"] = tinygltf::Value(enc.normal_id);
            }
            if (has_t) {
                gp.attributes["TEXCOORD_0"] = add_accessor(
                    model_, -1, 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
                ext_attrs["TEXCOORD_0"] = tinygltf::Value(enc.texcoord_id);
            }
            if (has_c) {
                gp.attributes["COLOR_0"] = add_accessor(model_, -1, 0, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                        TINYGLTF_TYPE_VEC4, n);
                ext_attrs["COLOR_0"] = tinygltf::Value(enc.color_id);
            }
            gp.indices = add_accessor(model_, -1, 0,
                                      n < 65535 ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT
                                                : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                                      TINYGLTF_TYPE_SCALAR, size_t(enc.decoded_faces) * 3);
            tinygltf::Value::Object ext;
            ext["bufferView"] = tinygltf::Value(view);
            ext["attributes"] = tinygltf::Value(std::move(ext_attrs));
            gp.extensions[kDracoExt] = tinygltf::Value(std::move(ext));
            e.prims.push_back(std::move(gp));
            e.material.push_back(de.material);
        }
        dm = {};  // the encoded bytes are in the buffer now
    }

    [[nodiscard]] bool quantized() const { return opt_.quantize && !opt_.draco; }
    /// Writes node i's transform onto `g` (node i itself or an MSFT_lod alternate of it)
    /// composed with `dequant`, the dequantization of the mesh `g` draws, and undoing the
    /// dequantization that node i's parent carries. Returns false if written as a matrix.
    bool set_quantized_transform(tinygltf::Node& g, size_t i, const glm::dmat4& dequant) {
        const glm::dmat4 parent_undo =
            scene_.parent[i] >= 0 ? glm::inverse(dequant_of_node(size_t(scene_.parent[i])))
                                  : glm::dmat4(1.0);
        const glm::dmat4 m = i == 0 ? to_gltf_up(scene_) * scene_.local[0] : scene_.local[i];
        g.translation.clear();
        g.rotation.clear();
        g.scale.clear();
        g.matrix.clear();
        return set_transform(g, parent_undo * m * dequant);
    }
    /// The dequantization (translate to the box centre, uniform scale by the half extent)
    /// of node i's mesh; identity for nodes without a quantized mesh.
    [[nodiscard]] glm::dmat4 dequant_of_node(size_t i) const { return dequant_of_mesh(scene_.mesh[i]); }
    [[nodiscard]] glm::dmat4 dequant_of_mesh(int32_t m) const {
        if (m < 0 || static_cast<size_t>(m) >= dequant_.size()) return glm::dmat4(1.0);
        return dequant_[static_cast<size_t>(m)];
    }

    const Scene& scene_;
    const GltfWriteOptions& opt_;
    tinygltf::Model& model_;
    BufferWriter buffer_;
    std::vector<MeshEntry> cache_;
    std::vector<DracoMesh> draco_;  ///< per Scene mesh, filled by encode_all_draco
    std::vector<IndexRuns> prepared_;  ///< per Scene mesh with `strips`; else built on use
    std::vector<glm::dmat4> dequant_;  ///< per Scene mesh with `quantize`; identity if none
    double quant_max_ = 0.0, quant_max_normal_deg_ = 0.0;
    size_t triangles_written_ = 0, indices_written_ = 0;  ///< without Draco
    std::map<std::pair<size_t, int32_t>, int> variants_;
    int default_material_ = -1;
    size_t repaired_normals_ = 0;
    double draco_max_ = 0.0;
    double draco_sum_sq_ = 0.0;
    size_t draco_samples_ = 0;
};

}  // namespace

GltfWriteReport write_gltf(const Scene& scene, const std::filesystem::path& out,
                           const GltfWriteOptions& opt) {
    const auto t0 = std::chrono::steady_clock::now();
    std::string ext = out.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext != ".glb" && ext != ".gltf")
        throw OutputError(out.string() + ": output must end in .glb or .gltf");
    const bool binary = ext == ".glb";

    tinygltf::Model model;
    ModelBuilder builder(scene, opt, model);
    try {
        builder.build();
    } catch (const OutputError& e) {
        throw OutputError(out.string() + ": " + e.what());
    }

    AtomicFile file(out);
    {
        std::ofstream os(file.temp_path(), std::ios::binary | std::ios::trunc);
        if (!os) throw OutputError(out.string() + ": cannot create output file");
        tinygltf::TinyGLTF gltf;
        const bool ok = gltf.WriteGltfSceneToStream(&model, os, /*prettyPrint=*/!binary, binary);
        os.flush();
        if (!ok || !os) throw OutputError(out.string() + ": write failed (disk full?)");
    }
    GltfWriteReport r;
    std::error_code ec;
    r.bytes = static_cast<size_t>(std::filesystem::file_size(file.temp_path(), ec));
    file.commit();
    r.gltf_meshes = model.meshes.size();
    r.gltf_nodes = model.nodes.size();
    r.accessors = model.accessors.size();
    r.draco_max_error = builder.draco_max_error();
    r.quantize_max_error = builder.quantize_max_error();
    r.quantize_max_normal_deg = builder.quantize_max_normal_deg();
    r.triangles = builder.triangles_written();
    r.indices = builder.indices_written();
    r.draco_rms_error = builder.draco_rms_error();
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    spdlog::debug("glTF: wrote {} ({} bytes, {} meshes, {} nodes, {} accessors) in {:.3f} s",
                  out.string(), r.bytes, r.gltf_meshes, r.gltf_nodes, r.accessors, r.seconds);
    return r;
}

}  // namespace cad2sg
