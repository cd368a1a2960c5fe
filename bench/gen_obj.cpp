// gen_obj: writes a deterministic CAD-like Wavefront OBJ of about a given size, for the OBJ
// import benchmark (bench/obj_import_bench.cpp). Never commit its output.
//
//   gen_obj OUT.obj SIZE_MB [SEED]
//
// Content, like a CAD system's tessellated export: many `o` objects laid out on a grid in
// millimetre-sized coordinates, each one of
//   * a box: 6 flat quads, one `vn` per face (v//vn),
//   * a cylinder: smooth side quads (one `vn` per vertex) and two n-gon caps,
//   * a sphere: a latitude-longitude triangle grid with smooth normals,
//   * an extruded L profile: two concave 6-gon caps and flat side quads,
// each object with `usemtl` (and a second material on some caps) from gen's MTL file written
// beside the OBJ. Indices are absolute, as CAD exporters write them.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace {

class Writer {
public:
    explicit Writer(std::FILE* f) : f_(f) { buf_.reserve(kFlush + 4096); }
    ~Writer() { flush(); }
    void put(const char* s) { buf_ += s; maybe_flush(); }
    void num(double v) {
        char tmp[64];
        auto r = std::to_chars(tmp, tmp + sizeof tmp, v, std::chars_format::fixed, 6);
        buf_.append(tmp, r.ptr);
    }
    void idx(uint64_t v) {
        char tmp[24];
        auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
        buf_.append(tmp, r.ptr);
    }
    void vec(const char* kw, double x, double y, double z) {
        buf_ += kw;
        buf_ += ' ';
        num(x);
        buf_ += ' ';
        num(y);
        buf_ += ' ';
        num(z);
        buf_ += '\n';
        maybe_flush();
    }
    /// "f a//na b//nb ..." with absolute 1-based indices.
    void face(const std::vector<uint64_t>& v, const std::vector<uint64_t>& n) {
        buf_ += 'f';
        for (size_t i = 0; i < v.size(); ++i) {
            buf_ += ' ';
            idx(v[i]);
            buf_ += "//";
            idx(n[i]);
        }
        buf_ += '\n';
        maybe_flush();
    }
    [[nodiscard]] uint64_t bytes() const { return written_ + buf_.size(); }
    void flush() {
        if (!buf_.empty()) std::fwrite(buf_.data(), 1, buf_.size(), f_);
        written_ += buf_.size();
        buf_.clear();
    }

private:
    static constexpr size_t kFlush = 1 << 20;
    void maybe_flush() {
        if (buf_.size() >= kFlush) flush();
    }
    std::FILE* f_;
    std::string buf_;
    uint64_t written_ = 0;
};

struct Gen {
    Writer& w;
    std::mt19937_64 rng;
    uint64_t nv = 0, nn = 0;  // vertices / normals written so far

    double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
    int uni_int(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }

    uint64_t v(double x, double y, double z) {
        w.vec("v", x, y, z);
        return ++nv;
    }
    uint64_t vn(double x, double y, double z) {
        const double l = std::sqrt(x * x + y * y + z * z);
        w.vec("vn", x / l, y / l, z / l);
        return ++nn;
    }

    void box(double cx, double cy, double cz) {
        const double sx = uni(5, 60), sy = uni(5, 60), sz = uni(2, 40);
        uint64_t c[8];
        for (int i = 0; i < 8; ++i)
            c[i] = v(cx + (i & 1 ? sx : 0), cy + (i & 2 ? sy : 0), cz + (i & 4 ? sz : 0));
        const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                 {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
        const double normals[6][3] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}};
        uint64_t n[6];
        for (int f = 0; f < 6; ++f) n[f] = vn(normals[f][0], normals[f][1], normals[f][2]);
        for (int f = 0; f < 6; ++f)
            w.face({c[faces[f][0]], c[faces[f][1]], c[faces[f][2]], c[faces[f][3]]}, {n[f], n[f], n[f], n[f]});
    }

    void cylinder(double cx, double cy, double cz, bool second_material) {
        const int seg = uni_int(16, 64), rings = uni_int(1, 6);
        const double r = uni(3, 30), h = uni(5, 80);
        const uint64_t v0 = nv + 1;
        for (int k = 0; k <= rings; ++k)
            for (int i = 0; i < seg; ++i) {
                const double a = 2 * M_PI * i / seg;
                v(cx + r * std::cos(a), cy + r * std::sin(a), cz + h * k / rings);
            }
        const uint64_t n0 = nn + 1;
        for (int i = 0; i < seg; ++i) {
            const double a = 2 * M_PI * i / seg;
            vn(std::cos(a), std::sin(a), 0);
        }
        const uint64_t top = vn(0, 0, 1), bottom = vn(0, 0, -1);
        for (int k = 0; k < rings; ++k)
            for (int i = 0; i < seg; ++i) {
                const uint64_t j = (i + 1) % seg;
                const uint64_t a = v0 + k * seg + i, b = v0 + k * seg + j;
                w.face({a, b, b + seg, a + seg}, {n0 + i, n0 + j, n0 + j, n0 + i});
            }
        if (second_material) w.put("usemtl cap\n");
        std::vector<uint64_t> cap(seg), capn(seg, top);
        for (int i = 0; i < seg; ++i) cap[i] = v0 + rings * seg + i;
        w.face(cap, capn);
        for (int i = 0; i < seg; ++i) cap[i] = v0 + (seg - 1 - i);
        std::fill(capn.begin(), capn.end(), bottom);
        w.face(cap, capn);
    }

    void sphere(double cx, double cy, double cz) {
        const int lon = uni_int(12, 64), lat = uni_int(6, 32);
        const double r = uni(3, 40);
        const uint64_t v0 = nv + 1, n0 = nn + 1;
        for (int j = 0; j <= lat; ++j) {
            const double t = M_PI * j / lat;
            for (int i = 0; i < lon; ++i) {
                const double p = 2 * M_PI * i / lon;
                const double x = std::sin(t) * std::cos(p), y = std::sin(t) * std::sin(p), z = std::cos(t);
                v(cx + r * x, cy + r * y, cz + r * z);
                vn(x, y, z);
            }
        }
        for (int j = 0; j < lat; ++j)
            for (int i = 0; i < lon; ++i) {
                const uint64_t a = j * lon + i, b = j * lon + (i + 1) % lon;
                const uint64_t c = a + lon, d = b + lon;
                if (j != 0) w.face({v0 + a, v0 + c, v0 + b}, {n0 + a, n0 + c, n0 + b});
                if (j != lat - 1) w.face({v0 + b, v0 + c, v0 + d}, {n0 + b, n0 + c, n0 + d});
            }
    }

    void extruded_l(double cx, double cy, double cz) {
        const double a = uni(10, 50), b = uni(10, 50), t = uni(2, 8), h = uni(5, 60);
        const double px[6] = {0, a, a, t, t, 0}, py[6] = {0, 0, t, t, b, b};
        uint64_t lo[6], hi[6];
        for (int i = 0; i < 6; ++i) lo[i] = v(cx + px[i], cy + py[i], cz);
        for (int i = 0; i < 6; ++i) hi[i] = v(cx + px[i], cy + py[i], cz + h);
        const uint64_t up = vn(0, 0, 1), down = vn(0, 0, -1);
        w.face({hi[0], hi[1], hi[2], hi[3], hi[4], hi[5]}, {up, up, up, up, up, up});
        w.face({lo[5], lo[4], lo[3], lo[2], lo[1], lo[0]}, {down, down, down, down, down, down});
        for (int i = 0; i < 6; ++i) {
            const int j = (i + 1) % 6;
            const uint64_t n = vn(py[j] - py[i], px[i] - px[j], 0);
            w.face({lo[i], lo[j], hi[j], hi[i]}, {n, n, n, n});
        }
    }
};

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: gen_obj OUT.obj SIZE_MB [SEED]\n");
        return 64;
    }
    const std::string out = argv[1];
    const double target = std::atof(argv[2]) * 1024.0 * 1024.0;
    const uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
    std::string mtl_path = out;
    const auto dot = mtl_path.rfind('.');
    mtl_path = (dot == std::string::npos ? mtl_path : mtl_path.substr(0, dot)) + ".mtl";
    std::string mtl_name = mtl_path.substr(mtl_path.find_last_of('/') + 1);

    if (std::FILE* m = std::fopen(mtl_path.c_str(), "wb")) {
        std::fputs("# gen_obj materials\n"
                   "newmtl steel\nKd 0.6 0.62 0.65\nKs 0.5 0.5 0.5\nNs 200\n"
                   "newmtl aluminium\nKd 0.8 0.8 0.82\nKs 0.4 0.4 0.4\nNs 80\n"
                   "newmtl plastic_red\nKd 0.7 0.1 0.1\nKs 0.1 0.1 0.1\nNs 20\n"
                   "newmtl rubber\nKd 0.05 0.05 0.05\nKs 0 0 0\n"
                   "newmtl glass\nKd 0.8 0.9 1.0\nd 0.3\nNs 500\n"
                   "newmtl cap\nKd 0.9 0.7 0.2\nNs 50\n",
                   m);
        std::fclose(m);
    }
    std::FILE* f = std::fopen(out.c_str(), "wb");
    if (!f) {
        std::perror(out.c_str());
        return 1;
    }
    static const char* mats[] = {"steel", "aluminium", "plastic_red", "rubber", "glass"};
    uint64_t objects = 0, faces_hint = 0;
    {
        Writer w(f);
        Gen g{w, std::mt19937_64(seed)};
        w.put("# gen_obj: deterministic CAD-like test model\nmtllib ");
        w.put(mtl_name.c_str());
        w.put("\n");
        while (double(w.bytes()) < target) {
            const double cx = 100.0 * double(objects % 100), cy = 100.0 * double((objects / 100) % 100),
                         cz = 100.0 * double(objects / 10000);
            w.put("o part_");
            w.idx(objects);
            w.put("\nusemtl ");
            w.put(mats[g.uni_int(0, 4)]);
            w.put("\n");
            switch (g.uni_int(0, 9)) {
                case 0: case 1: g.box(cx, cy, cz); break;
                case 2: case 3: case 4: g.cylinder(cx, cy, cz, g.uni_int(0, 2) == 0); break;
                case 5: case 6: case 7: g.sphere(cx, cy, cz); break;
                default: g.extruded_l(cx, cy, cz); break;
            }
            ++objects;
        }
        w.flush();
        faces_hint = g.nv;
        std::fprintf(stderr, "%s: %.1f MB, %llu objects, %llu vertices, %llu normals\n", out.c_str(),
                     double(w.bytes()) / 1048576.0, static_cast<unsigned long long>(objects),
                     static_cast<unsigned long long>(g.nv), static_cast<unsigned long long>(g.nn));
    }
    (void)faces_hint;
    std::fclose(f);
    return 0;
}
