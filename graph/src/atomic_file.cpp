#include "cad2sg/graph/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <string>
#include <system_error>

#include "cad2sg/graph/errors.h"

namespace cad2sg {

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
    static std::atomic<unsigned> counter{0};
    temp_ = target_;
    temp_ += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
    const auto dir = target_.parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
        throw OutputError(target_.string() + ": output directory does not exist");
    if (std::filesystem::is_directory(target_, ec))
        throw OutputError(target_.string() + ": cannot write output: it is a directory (name a file)");
}

AtomicFile::~AtomicFile() {
    if (!committed_) {
        std::error_code ec;
        std::filesystem::remove(temp_, ec);
    }
}

void AtomicFile::commit() {
    std::error_code ec;
    std::filesystem::rename(temp_, target_, ec);
    if (ec) {
        const std::string why = ec.message();  // before remove() overwrites ec
        std::filesystem::remove(temp_, ec);
        throw OutputError(target_.string() + ": cannot write output (" + why + ")");
    }
    committed_ = true;
}

}  // namespace cad2sg
