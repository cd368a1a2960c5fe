// obj_import_bench: cad2sg's OBJ import against Assimp and tinyobjloader, side by side.
//
//   obj_import_bench [--repeat N] [--threads T] [--out docs/benchmarks-obj.md] FILE.obj...
//
// Each (loader, file) run is a child process (this executable re-run with `--child`), so
// that peak memory is the child's own (wait4's ru_maxrss) and no loader warms another's
// caches beyond the page cache. The time is import-only, measured inside the child from
// the call to the loader until its result is complete. The best of N runs is reported
// (runs are noisy on a shared machine); the page cache is warm for every loader alike.
//
// Comparable work: cad2sg triangulates, welds vertices per part and generates missing
// normals; Assimp runs aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
// aiProcess_GenSmoothNormals (a no-op where the file has normals); tinyobjloader
// triangulates (its output is OBJ-style per-attribute indices, not welded vertices).
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tiny_obj_loader.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cad2sg/importers/importer.h"

namespace {

struct ChildResult {
    double seconds = 0.0;
    uint64_t triangles = 0, vertices = 0, mesh_bytes = 0, parts = 0;
    long max_rss_kb = 0;
    double cpu_seconds = 0.0;  ///< user + system time of the whole child
    bool ok = false;
};

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int run_child(const std::string& loader, const std::string& file, unsigned threads) {
    ChildResult r;
    const double t0 = now();
    if (loader == "cad2sg") {
        cad2sg::ImportOptions opt;
        opt.threads = threads;
        cad2sg::ImportReport rep;
        const cad2sg::Scene s = cad2sg::import_file(file, opt, rep);
        r.seconds = now() - t0;
        for (const auto& m : s.meshes) {
            r.triangles += m.triangle_count();
            r.vertices += m.vertex_count();
            r.mesh_bytes += m.positions.size() * 12 + m.normals.size() * 12 + m.texcoords.size() * 8 +
                            m.colors.size() * 16 + m.indices.size() * 4;
        }
        for (auto k : s.kind) r.parts += k == cad2sg::NodeKind::Geometry;
    } else if (loader == "assimp") {
        const aiScene* s = aiImportFile(file.c_str(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                          aiProcess_GenSmoothNormals);
        r.seconds = now() - t0;
        if (!s) {
            std::fprintf(stderr, "assimp: %s\n", aiGetErrorString());
            return 1;
        }
        for (unsigned i = 0; i < s->mNumMeshes; ++i) {
            r.triangles += s->mMeshes[i]->mNumFaces;
            r.vertices += s->mMeshes[i]->mNumVertices;
        }
        r.parts = s->mRootNode ? s->mRootNode->mNumChildren : 0;
        aiReleaseImport(s);
    } else if (loader == "tinyobjloader") {
        tinyobj::attrib_t attrib;
        std::vector<tinyobj::shape_t> shapes;
        std::vector<tinyobj::material_t> materials;
        std::string warn, err;
        const std::string dir = std::filesystem::path(file).parent_path().string() + "/";
        const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, file.c_str(),
                                         dir.c_str(), true, false);
        r.seconds = now() - t0;
        if (!ok) {
            std::fprintf(stderr, "tinyobjloader: %s\n", err.c_str());
            return 1;
        }
        for (const auto& sh : shapes) r.triangles += sh.mesh.num_face_vertices.size();
        r.vertices = attrib.vertices.size() / 3;
        r.parts = shapes.size();
    } else if (loader != "none") {  // "none": the idle process, for the RSS baseline
        return 64;
    }
    std::printf("%.6f %llu %llu %llu %llu\n", r.seconds, static_cast<unsigned long long>(r.triangles),
                static_cast<unsigned long long>(r.vertices), static_cast<unsigned long long>(r.mesh_bytes),
                static_cast<unsigned long long>(r.parts));
    return 0;
}

ChildResult spawn(const char* self, const std::string& loader, const std::string& file, unsigned threads) {
    ChildResult r;
    int fds[2];
    if (::pipe(fds) != 0) return r;
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::dup2(fds[1], STDOUT_FILENO);
        ::close(fds[0]);
        ::close(fds[1]);
        const std::string t = std::to_string(threads);
        ::execl(self, self, "--child", loader.c_str(), file.c_str(), t.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    ::close(fds[1]);
    std::string out;
    char buf[256];
    ssize_t n;
    while ((n = ::read(fds[0], buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(n));
    ::close(fds[0]);
    int status = 0;
    struct rusage ru {};
    ::wait4(pid, &status, 0, &ru);
    r.max_rss_kb = ru.ru_maxrss;
    r.cpu_seconds = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                    1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    unsigned long long tri = 0, vert = 0, bytes = 0, parts = 0;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 &&
        std::sscanf(out.c_str(), "%lf %llu %llu %llu %llu", &r.seconds, &tri, &vert, &bytes, &parts) == 5) {
        r.ok = true;
        r.triangles = tri;
        r.vertices = vert;
        r.mesh_bytes = bytes;
        r.parts = parts;
    }
    return r;
}

std::string mb(double bytes) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", bytes / 1048576.0);
    return b;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc >= 5 && std::strcmp(argv[1], "--child") == 0)
        return run_child(argv[2], argv[3], static_cast<unsigned>(std::atoi(argv[4])));
    int repeat = 3;
    unsigned threads = 0;
    std::string out_md;
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
        else if (a == "--threads" && i + 1 < argc) threads = static_cast<unsigned>(std::atoi(argv[++i]));
        else if (a == "--out" && i + 1 < argc) out_md = argv[++i];
        else files.push_back(a);
    }
    if (files.empty()) {
        std::fprintf(stderr, "usage: obj_import_bench [--repeat N] [--threads T] [--out FILE.md] FILE.obj...\n");
        return 64;
    }
    const std::string self = std::filesystem::canonical("/proc/self/exe").string();
    const char* loaders[] = {"cad2sg", "assimp", "tinyobjloader"};

    std::ostringstream md;
    const ChildResult idle = spawn(self.c_str(), "none", files[0], threads);
    const double idle_kb = static_cast<double>(idle.max_rss_kb);
    md << "Idle process (same executable, libraries loaded, nothing read): " << mb(idle_kb * 1024.0)
       << " MB RSS; \"added RSS\" below is peak RSS minus that.\n\n";
    md << "| file | MB | loader | parts | triangles | vertices | time s | CPU s | time vs cad2sg | "
          "peak RSS MB | added RSS MB | added RSS / cad2sg mesh data |\n";
    md << "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& f : files) {
        const double size = static_cast<double>(std::filesystem::file_size(f));
        ChildResult best[3];
        for (int l = 0; l < 3; ++l) {
            for (int k = 0; k < repeat; ++k) {
                const ChildResult r = spawn(self.c_str(), loaders[l], f, threads);
                if (!r.ok) continue;
                if (!best[l].ok || r.seconds < best[l].seconds) {
                    const long rss = std::max(best[l].max_rss_kb, r.max_rss_kb);
                    best[l] = r;
                    best[l].max_rss_kb = rss;
                }
                std::fprintf(stderr, "  %s %s: %.3f s (CPU %.3f s), %ld MB\n", loaders[l], f.c_str(),
                             r.seconds, r.cpu_seconds, r.max_rss_kb / 1024);
            }
        }
        const double mesh_bytes = static_cast<double>(best[0].mesh_bytes);
        for (int l = 0; l < 3; ++l) {
            const ChildResult& r = best[l];
            md << "| " << std::filesystem::path(f).filename().string() << " | " << mb(size) << " | "
               << loaders[l] << " | ";
            if (!r.ok) {
                md << "failed | | | | | | | | |\n";
                continue;
            }
            char line[256];
            const double added_kb = std::max(0.0, double(r.max_rss_kb) - idle_kb);
            char ratio[32] = "1.00x";
            if (l != 0 && best[0].ok) std::snprintf(ratio, sizeof ratio, "%.2fx slower", r.seconds / best[0].seconds);
            std::snprintf(line, sizeof line, "%llu | %llu | %llu | %.3f | %.3f | %s | %.1f | %.1f | %.2f |\n",
                          static_cast<unsigned long long>(r.parts),
                          static_cast<unsigned long long>(r.triangles),
                          static_cast<unsigned long long>(r.vertices), r.seconds, r.cpu_seconds, ratio,
                          r.max_rss_kb / 1024.0, added_kb / 1024.0,
                          mesh_bytes > 0 ? added_kb * 1024.0 / mesh_bytes : 0.0);
            md << line;
        }
        if (best[0].ok)
            md << "| | | *cad2sg final indexed mesh data: " << mb(mesh_bytes) << " MB* | | | | | | | | | |\n";
    }
    std::fputs(md.str().c_str(), stdout);
    if (!out_md.empty()) {
        std::ofstream o(out_md, std::ios::app);
        o << md.str();
    }
    return 0;
}
