#include "referenced_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace cad2sg::detail {

namespace {

/// Whether `p` is `dir` or lies below it (both canonical: absolute, no "..", no symlinks).
bool inside(const std::filesystem::path& dir, const std::filesystem::path& p) {
    auto d = dir.begin(), q = p.begin();
    for (; d != dir.end(); ++d, ++q)
        if (q == p.end() || *q != *d) return false;
    return true;
}

}  // namespace

std::optional<ReferencedFile> resolve_referenced_file(const std::filesystem::path& referencing,
                                                      const std::string& name, bool allow_external,
                                                      std::string& why) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path folder = fs::canonical(fs::absolute(referencing, ec).parent_path(), ec);
    if (ec) {
        why = "its folder cannot be resolved (" + ec.message() + ")";
        return std::nullopt;
    }
    const fs::path named(name);
    if (!allow_external && named.is_absolute()) {
        why = "is an absolute path (only files in the folder of " +
              referencing.filename().string() + " are read; --allow-external-files to read it)";
        return std::nullopt;
    }
    const fs::path target = fs::canonical(folder / named, ec);
    if (ec) {
        why = ec == std::errc::no_such_file_or_directory
                  ? "does not exist"
                  : "cannot be resolved (" + ec.message() + ")";
        return std::nullopt;
    }
    if (!allow_external && !inside(folder, target)) {
        why = "lies outside the folder of " + referencing.filename().string() + " (resolves to " +
              target.string() + "; --allow-external-files to read it)";
        return std::nullopt;
    }
    const fs::file_status st = fs::status(target, ec);
    if (ec || !fs::is_regular_file(st)) {
        why = "is not a regular file";
        return std::nullopt;
    }
    const auto size = fs::file_size(target, ec);
    if (ec) {
        why = "cannot be read (" + ec.message() + ")";
        return std::nullopt;
    }
    return ReferencedFile{target, static_cast<uint64_t>(size)};
}

std::optional<std::string> read_referenced_file(const ReferencedFile& file, uint64_t bytes,
                                                std::string& why) {
    // O_NOFOLLOW and fstat: the path was resolved a moment ago; what is opened now must
    // still be that regular file, not a symlink or a device swapped in meanwhile.
    const int fd = ::open(file.path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (fd < 0) {
        why = std::string("cannot be opened (") + std::strerror(errno) + ")";
        return std::nullopt;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        why = "is not a regular file";
        return std::nullopt;
    }
    if (static_cast<uint64_t>(st.st_size) < bytes) {
        ::close(fd);
        why = "holds " + std::to_string(st.st_size) + " bytes, fewer than the " +
              std::to_string(bytes) + " declared";
        return std::nullopt;
    }
    std::string out(static_cast<size_t>(bytes), '\0');
    size_t got = 0;
    while (got < out.size()) {
        const ssize_t n = ::read(fd, out.data() + got, out.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            why = n < 0 ? std::string("cannot be read (") + std::strerror(errno) + ")"
                        : "ended early (changed while being read?)";
            ::close(fd);
            return std::nullopt;
        }
        got += static_cast<size_t>(n);
    }
    ::close(fd);
    return out;
}

}  // namespace cad2sg::detail
