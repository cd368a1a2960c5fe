#pragma once
/// Writing outputs without ever leaving a half-written file behind.
#include <filesystem>

namespace cad2sg {

/// A temporary path beside `target` (same directory, so the final rename is atomic).
/// Write to `temp_path()`, then call `commit()` to rename it onto the target. If the object
/// is destroyed without `commit()` (an exception, an early return), the temporary is removed
/// and the target is untouched.
class AtomicFile {
public:
    explicit AtomicFile(std::filesystem::path target);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    [[nodiscard]] const std::filesystem::path& temp_path() const { return temp_; }
    [[nodiscard]] const std::filesystem::path& target() const { return target_; }
    /// Renames the temporary onto the target. Throws OutputError if the temporary is missing
    /// or the rename fails.
    void commit();

private:
    std::filesystem::path target_;
    std::filesystem::path temp_;
    bool committed_ = false;
};

}  // namespace cad2sg
