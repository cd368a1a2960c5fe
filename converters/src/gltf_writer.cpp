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
//   primitives are cut into runs that fit (see plan_index_runs), else UNSIGNED_INT.
// * With `strips`, each run is one TRIANGLE_STRIP (mode 5) where that is shorter than its
//   list: the strips of a run are joined by degenerate triangles (glTF forbids primitive
//   restart), so a run stays one primitive and one accessor.
//
// The parts, one file each: this file builds the model (nodes, meshes and their variants,
// materials, MSFT_lod) and serialises it; gltf_animation.h writes GltfWriteOptions::animation;
// gltf_index_runs.h cuts the index runs and strips, gltf_quantize.h quantizes vertices
// (KHR_mesh_quantization), gltf_draco.h encodes with Draco (KHR_draco_mesh_compression);
// gltf_buffers.h holds the buffer views and accessors.
#include "cad2sg/converters/gltf_writer.h"

#include <spdlog/spdlog.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <fstream>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <map>
#include <span>
#include <utility>

#include "cad2sg/graph/atomic_file.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/parallel.h"
#include "gltf_animation.h"
#include "gltf_buffers.h"
#include "gltf_draco.h"
#include "gltf_index_runs.h"
#include "gltf_quantize.h"

namespace cad2sg {
namespace {

using namespace detail;

constexpr const char* kDracoExt = "KHR_draco_mesh_compression";
constexpr const char* kLodExt = "MSFT_lod";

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
            prepared_ = prepare_strip_runs(scene_.meshes);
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
        if (opt_.animation) add_node_animation(*opt_.animation);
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
        return draco_samples_ ? std::sqrt(draco_sum_sq_ / static_cast<double>(draco_samples_))
                              : 0.0;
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
                lod_copies_.resize(n);
                lod_copies_[i].push_back(static_cast<int>(model_.nodes.size() - 1));
            }
            if (ids.empty()) continue;
            tinygltf::Value::Object ext;
            ext["ids"] = tinygltf::Value(std::move(ids));
            model_.nodes[i].extensions[kLodExt] = tinygltf::Value(std::move(ext));
            any = true;
        }
        if (any) model_.extensionsUsed.push_back(kLodExt);
    }

    /// GltfWriteOptions::animation as glTF animation 0 (gltf_animation.h). Node ids need no
    /// mapping: glTF node i is Scene node i; the MSFT_lod copies of a node follow it.
    void add_node_animation(const Animation& anim) {
        if (const auto problems = anim.validate(scene_); !problems.empty())
            throw OutputError("animation: " + problems.front());
        AnimationTargets t;
        t.root_pre = to_gltf_up(scene_);
        t.copies = lod_copies_;
        if (quantized())
            t.rewritten = [this](uint32_t i) {
                const int32_t p = scene_.parent[i];
                return dequant_of_node(i) != glm::dmat4(1.0) ||
                       (p >= 0 && dequant_of_node(size_t(p)) != glm::dmat4(1.0));
            };
        add_animation(model_, buffer_, scene_, anim, t);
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

    void build_primitives(size_t mesh_id, MeshEntry& e) {
        const Mesh& mesh = scene_.meshes[mesh_id];
        const size_t nv = mesh.positions.size();
        if (nv == 0 || mesh.indices.empty()) return;
        check_mesh_indices(mesh);
        const bool has_n = mesh.normals.size() == nv;
        const bool has_t = mesh.texcoords.size() == nv;
        const bool has_c = mesh.colors.size() == nv;
        if (opt_.draco) {
            build_draco_primitives(mesh_id, e);
            return;
        }

        IndexRuns prepared = prepared_.empty() ? assemble_index_runs(mesh, plan_index_runs(mesh))
                                               : std::move(prepared_[mesh_id]);
        triangles_written_ += prepared.triangles;
        indices_written_ += prepared.i16.size() + prepared.i32.size();
        const std::vector<IndexRun>& runs = prepared.runs;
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
        QuantizedVertices qv;
        if (quant) {
            qv = quantize_vertices(mesh, normals);
            dequant_[mesh_id] = qv.dequant;
            quant_max_ = std::max(quant_max_, qv.max_error);
            quant_max_normal_deg_ = std::max(quant_max_normal_deg_, qv.max_normal_deg);
        }
        const std::vector<int16_t>& qpos = qv.positions;
        const std::vector<int8_t>& qnrm = qv.normals;
        const size_t pos_elem = quant ? 4 * sizeof(int16_t) : sizeof(glm::vec3);
        const size_t nrm_elem = quant ? 4 * sizeof(int8_t) : sizeof(glm::vec3);
        const int pos_view = quant ? vertex_view(qpos.data(), pos_elem)
                                   : vertex_view(mesh.positions.data(), pos_elem);
        const int nrm_view = !has_n  ? -1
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
                attrs["POSITION"] =
                    add_accessor(model_, pos_view, lo * pos_elem, TINYGLTF_COMPONENT_TYPE_SHORT,
                                 TINYGLTF_TYPE_VEC3, n, std::move(mn), std::move(mx));
                model_.accessors[size_t(attrs["POSITION"])].normalized = true;
                if (has_n) {
                    attrs["NORMAL"] =
                        add_accessor(model_, nrm_view, lo * nrm_elem, TINYGLTF_COMPONENT_TYPE_BYTE,
                                     TINYGLTF_TYPE_VEC3, n);
                    model_.accessors[size_t(attrs["NORMAL"])].normalized = true;
                }
            } else {
                auto [mn, mx] = position_min_max(std::span(mesh.positions).subspan(lo, n));
                attrs["POSITION"] =
                    add_accessor(model_, pos_view, lo * pos_elem, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                 TINYGLTF_TYPE_VEC3, n, std::move(mn), std::move(mx));
                if (has_n)
                    attrs["NORMAL"] =
                        add_accessor(model_, nrm_view, lo * nrm_elem, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                     TINYGLTF_TYPE_VEC3, n);
            }
            if (has_t)
                attrs["TEXCOORD_0"] =
                    add_accessor(model_, tex_view, lo * sizeof(glm::vec2),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
            if (has_c)
                attrs["COLOR_0"] =
                    add_accessor(model_, col_view, lo * sizeof(glm::vec4),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, n);
            return attrs;
        };
        for (const IndexRun& r : runs) {
            tinygltf::Primitive gp;
            gp.mode = r.mode;
            gp.attributes = attributes(r.u16 ? r.lo : 0, r.u16 ? r.hi : uint32_t(nv - 1));
            gp.indices =
                add_accessor(model_, r.u16 ? i16_view : i32_view, r.offset * (r.u16 ? 2 : 4),
                             r.u16 ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT
                                   : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                             TINYGLTF_TYPE_SCALAR, r.count);
            e.prims.push_back(std::move(gp));
            e.material.push_back(r.material);
        }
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
            DracoPrimitiveOutput& enc = de.enc;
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
            gp.attributes["POSITION"] =
                add_accessor(model_, -1, 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n,
                             std::move(mn), std::move(mx));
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
                gp.attributes["COLOR_0"] = add_accessor(
                    model_, -1, 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, n);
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
        const glm::dmat4 parent_undo = scene_.parent[i] >= 0
                                           ? glm::inverse(dequant_of_node(size_t(scene_.parent[i])))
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
    [[nodiscard]] glm::dmat4 dequant_of_node(size_t i) const {
        return dequant_of_mesh(scene_.mesh[i]);
    }
    [[nodiscard]] glm::dmat4 dequant_of_mesh(int32_t m) const {
        if (m < 0 || static_cast<size_t>(m) >= dequant_.size()) return glm::dmat4(1.0);
        return dequant_[static_cast<size_t>(m)];
    }

    const Scene& scene_;
    const GltfWriteOptions& opt_;
    tinygltf::Model& model_;
    BufferWriter buffer_;
    std::vector<MeshEntry> cache_;
    std::vector<DracoMesh> draco_;     ///< per Scene mesh, filled by encode_all_draco
    std::vector<IndexRuns> prepared_;  ///< per Scene mesh with `strips`; else built on use
    std::vector<glm::dmat4> dequant_;  ///< per Scene mesh with `quantize`; identity if none
    double quant_max_ = 0.0, quant_max_normal_deg_ = 0.0;
    size_t triangles_written_ = 0, indices_written_ = 0;  ///< without Draco
    std::map<std::pair<size_t, int32_t>, int> variants_;
    std::vector<std::vector<int>> lod_copies_;  ///< per Scene node: its MSFT_lod glTF nodes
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
