// KHR_draco_mesh_compression encoding with Draco's core draco::Encoder / draco::Decoder
// (never draco's GltfDecoder/GltfEncoder: they crash next to Debian's tinygltf, see
// DEPENDENCIES.md traps 2 and 3).
#include "gltf_draco.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "cad2sg/graph/errors.h"
#include "gltf_buffers.h"

namespace cad2sg::detail {
namespace {

int add_float_attribute(draco::Mesh& dm, draco::GeometryAttribute::Type type, int comps,
                        const float* data, uint32_t n) {
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, static_cast<uint8_t>(comps), draco::DT_FLOAT32, false,
            static_cast<int64_t>(sizeof(float)) * comps, 0);
    const int id = dm.AddAttribute(ga, /*identity_mapping=*/true, n);
    draco::PointAttribute* pa = dm.attribute(id);
    for (uint32_t i = 0; i < n; ++i)
        pa->SetAttributeValue(draco::AttributeValueIndex(i), data + size_t(i) * comps);
    return static_cast<int>(pa->unique_id());
}

/// Nearest-point queries on a uniform grid of cell size `h` over the box `box`: points sorted
/// by an exact packed cell key (21 bits per axis), looked up in the 2x2x2 cells nearest the
/// query's corner, which is exact for distances up to `h`/2; beyond it the query scans every point.
class PointGrid {
  public:
    PointGrid(std::span<const glm::vec3> pts, const Aabb& box, double h)
        : pts_(pts), origin_(box.min), h_(std::max(h, box.diagonal() / double(1 << 20))) {
        cells_.reserve(pts.size());
        for (uint32_t i = 0; i < pts.size(); ++i) cells_.emplace_back(key(cell(pts[i])), i);
        std::sort(cells_.begin(), cells_.end());
    }
    double nearest(const glm::vec3& q) const {
        // The 2x2x2 cells a sphere of radius h/2 around q can touch: exact up to h/2.
        const glm::dvec3 f = (glm::dvec3(q) - origin_) / h_ + 1.0;
        const glm::ivec3 c = cell(q);
        const glm::ivec3 side(f.x - std::floor(f.x) < 0.5 ? -1 : 1,
                              f.y - std::floor(f.y) < 0.5 ? -1 : 1,
                              f.z - std::floor(f.z) < 0.5 ? -1 : 1);
        double best = std::numeric_limits<double>::infinity();
        for (int k = 0; k < 8; ++k) {
            const glm::ivec3 n =
                c + glm::ivec3(k & 1 ? side.x : 0, k & 2 ? side.y : 0, k & 4 ? side.z : 0);
            if (glm::any(glm::lessThan(n, glm::ivec3(0))) ||
                glm::any(glm::greaterThan(n, glm::ivec3(kMaxCell))))
                continue;
            const uint64_t key_n = key(n);
            auto it = std::lower_bound(cells_.begin(), cells_.end(), std::make_pair(key_n, 0u));
            for (; it != cells_.end() && it->first == key_n; ++it)
                best = std::min(best, glm::distance(glm::dvec3(q), glm::dvec3(pts_[it->second])));
        }
        if (best > 0.5 * h_) {  // not provably nearest within the neighbourhood: scan everything
            ++scans;
            for (const glm::vec3& p : pts_)
                best = std::min(best, glm::distance(glm::dvec3(q), glm::dvec3(p)));
        }
        return best;
    }
    mutable size_t scans = 0;

  private:
    static constexpr int kMaxCell = (1 << 21) - 1;
    glm::ivec3 cell(const glm::vec3& p) const {
        const glm::dvec3 c = glm::floor((glm::dvec3(p) - origin_) / h_) + 1.0;  // one cell margin
        return glm::ivec3(glm::clamp(c, glm::dvec3(0.0), glm::dvec3(kMaxCell)));
    }
    static uint64_t key(const glm::ivec3& c) {
        return (uint64_t(c.x) << 42) | (uint64_t(c.y) << 21) | uint64_t(c.z);
    }
    std::span<const glm::vec3> pts_;
    glm::dvec3 origin_;
    double h_;
    std::vector<std::pair<uint64_t, uint32_t>> cells_;
};

}  // namespace

DracoPrimitiveOutput draco_encode_primitive(const DracoPrimitiveInput& in,
                                            const GltfWriteOptions& opt) {
    const auto n = static_cast<uint32_t>(in.positions.size());
    draco::Mesh dm;
    dm.set_num_points(n);
    DracoPrimitiveOutput out;
    out.position_id =
        add_float_attribute(dm, draco::GeometryAttribute::POSITION, 3, &in.positions[0].x, n);
    if (in.normals.size() == n)
        out.normal_id =
            add_float_attribute(dm, draco::GeometryAttribute::NORMAL, 3, &in.normals[0].x, n);
    if (in.texcoords.size() == n)
        out.texcoord_id =
            add_float_attribute(dm, draco::GeometryAttribute::TEX_COORD, 2, &in.texcoords[0].x, n);
    if (in.colors.size() == n)
        out.color_id =
            add_float_attribute(dm, draco::GeometryAttribute::COLOR, 4, &in.colors[0].x, n);
    const size_t nf = in.indices.size() / 3;
    dm.SetNumFaces(nf);
    for (size_t f = 0; f < nf; ++f)
        dm.SetFace(draco::FaceIndex(static_cast<uint32_t>(f)),
                   {draco::PointIndex(in.indices[3 * f]), draco::PointIndex(in.indices[3 * f + 1]),
                    draco::PointIndex(in.indices[3 * f + 2])});

    draco::Encoder enc;
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, opt.quant_position);
    enc.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, opt.quant_normal);
    enc.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, opt.quant_texcoord);
    enc.SetAttributeQuantization(draco::GeometryAttribute::COLOR, opt.quant_color);
    enc.SetSpeedOptions(opt.draco_speed, opt.draco_speed);
    draco::EncoderBuffer buf;
    if (const draco::Status st = enc.EncodeMeshToBuffer(dm, &buf); !st.ok())
        throw OutputError("Draco encoding failed: " + st.error_msg_string());
    out.bytes.assign(buf.data(), buf.data() + buf.size());

    // Decode again: the glTF accessors must describe what a decoder gets (Draco may drop
    // degenerate faces), and the position error is measured on the real decoded data.
    draco::DecoderBuffer db;
    db.Init(buf.data(), buf.size());
    draco::Decoder dec;
    auto decoded = dec.DecodeMeshFromBuffer(&db);
    if (!decoded.ok())
        throw OutputError("Draco round trip failed: " + decoded.status().error_msg_string());
    const std::unique_ptr<draco::Mesh> back = std::move(decoded).value();
    const draco::PointAttribute* pa =
        back->GetAttributeByUniqueId(static_cast<uint32_t>(out.position_id));
    if (!pa) throw OutputError("Draco round trip lost the POSITION attribute");
    out.decoded_points = back->num_points();
    out.decoded_faces = back->num_faces();
    out.decoded_positions.resize(out.decoded_points);
    for (uint32_t i = 0; i < out.decoded_points; ++i)
        pa->ConvertValue<float, 3>(pa->mapped_index(draco::PointIndex(i)),
                                   &out.decoded_positions[i].x);

    // Draco quantizes on a cube of the largest extent: a vertex moves at most 0.87 steps, so
    // cells of two steps find every true partner without a scan.
    Aabb box;
    for (const glm::vec3& p : in.positions) box.extend(glm::dvec3(p));
    const glm::dvec3 ext = box.size();
    const double range = std::max({ext.x, ext.y, ext.z});
    const double step = range / double((1u << std::clamp(opt.quant_position, 1, 30)) - 1u);
    const double h = std::max(2.0 * step, 1e-9);
    const PointGrid originals(in.positions, box, h), decoded_grid(out.decoded_positions, box, h);
    auto account = [&](double d) {
        out.max_error = std::max(out.max_error, d);
        out.sum_squared_error += d * d;
        ++out.error_samples;
    };
    if (!out.decoded_positions.empty()) {
        for (const glm::vec3& p : in.positions) account(decoded_grid.nearest(p));
        for (const glm::vec3& p : out.decoded_positions) account(originals.nearest(p));
        if (originals.scans + decoded_grid.scans)
            spdlog::debug("Draco error: {} linear scans", originals.scans + decoded_grid.scans);
    }
    return out;
}

DracoMesh encode_draco_mesh(const Mesh& mesh, const GltfWriteOptions& opt) {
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
        DracoPrimitiveInput in{pos, nrm, tex, col, idx};
        out.prims.push_back({draco_encode_primitive(in, opt), p.material});
    }
    return out;
}

}  // namespace cad2sg::detail
