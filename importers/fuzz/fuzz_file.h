// For the fuzz entry points whose reader takes a path: the input written to a file of its
// own (in $TMPDIR, /dev/shm when it exists: memory, not disk), removed at exit.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace cad2sg::fuzz {

/// The path of this process's scratch file with extension `ext`, rewritten with `data`.
inline const std::filesystem::path& write_input(const uint8_t* data, size_t size, const char* ext) {
    static const std::filesystem::path path = [ext] {
        const char* dir = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
        std::filesystem::path p =
            std::filesystem::path(dir) / ("cad2sg-fuzz-" + std::to_string(::getpid()) + ext);
        static std::string keep = p.string();
        std::atexit([] { std::remove(keep.c_str()); });
        return p;
    }();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return path;
}

}  // namespace cad2sg::fuzz
