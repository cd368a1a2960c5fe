#pragma once
/// Progress reporting from long work (tessellation, writing) back to the CLI.
#include <functional>
#include <string_view>

namespace cad2sg {

/// Called with a stage name and the fraction done in [0,1]; may be empty. Implementations
/// must be cheap and thread-safe (importers call it from worker threads).
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

}  // namespace cad2sg
