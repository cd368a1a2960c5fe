// Files that an input file names (a glTF buffer uri, an OBJ mtllib): where they may lie and
// how they are read. An input from a supplier or the internet must not make cad2sg read
// /etc/passwd into a glb, or /dev/zero until memory runs out (issue 17).
//
// Contract: by default a referenced name must resolve, symlinks included, to a regular file
// inside the folder of the file that names it (subfolders allowed); absolute names, "..",
// symlinks leading out and special files are refused. ImportOptions::allow_external_files lifts
// the folder rule (a regular file anywhere), never the regular-file rule. The size is checked
// before any byte is read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace cad2sg::detail {

/// A referenced file that may be read: its resolved path and size in bytes.
struct ReferencedFile {
    std::filesystem::path path;
    uint64_t size = 0;
};

/// Resolves `name` (already percent-decoded, '/' separated) as named by `referencing` (the
/// input file's path). nullopt with `why` set ("lies outside the folder of ...", "is not a
/// regular file", "does not exist") when it may not be read.
[[nodiscard]] std::optional<ReferencedFile> resolve_referenced_file(
    const std::filesystem::path& referencing, const std::string& name, bool allow_external,
    std::string& why);

/// Reads the first `bytes` bytes of `file` (bytes <= file.size), re-checking on the opened
/// descriptor that it is still a regular file of at least that size; nullopt with `why` set
/// otherwise.
[[nodiscard]] std::optional<std::string> read_referenced_file(const ReferencedFile& file,
                                                              uint64_t bytes, std::string& why);

}  // namespace cad2sg::detail
