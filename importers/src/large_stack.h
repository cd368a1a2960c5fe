// Running a function on a thread with a stack of a given size, for the library code that
// recurses per level of its input (OpenCASCADE's STEP transfer: step_reference_check.h).
#pragma once

#include <cstddef>
#include <functional>

namespace cad2sg::detail {

/// Runs `work` to completion on a new thread whose stack is `stack_bytes` (reserved address
/// space; only the pages the recursion reaches become resident) and returns when it has
/// finished; an exception `work` throws is rethrown in the caller. std::runtime_error if no
/// such thread can be made (address space exhausted).
void run_with_stack(size_t stack_bytes, const std::function<void()>& work);

}  // namespace cad2sg::detail
