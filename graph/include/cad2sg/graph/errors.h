#pragma once
/// Typed exceptions thrown at module boundaries; cli/main.cpp maps them to exit codes.
#include <stdexcept>
#include <string>

namespace cad2sg {

/// Base of every cad2sg error. `what()` is one line meant for the user.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The user's input is unusable: a missing/empty/damaged file, an unknown format, a bad option.
/// The message names the file and what is wrong with it (and where, when known).
class InputError : public Error {
public:
    InputError(const std::string& file, const std::string& what)
        : Error(file.empty() ? what : file + ": " + what), file_(file) {}
    [[nodiscard]] const std::string& file() const { return file_; }

private:
    std::string file_;
};

/// No importer claims the file (by extension or content): "not my format".
class UnsupportedFormatError : public InputError {
public:
    using InputError::InputError;
};

/// Output could not be written (disk, permissions, path).
class OutputError : public Error {
public:
    using Error::Error;
};

/// A command-line usage problem (bad option value, conflicting options).
class UsageError : public Error {
public:
    using Error::Error;
};

}  // namespace cad2sg
