#pragma once
/// Errors of the render module.
#include "cad2sg/graph/errors.h"

namespace cad2sg::render {

/// An OpenGL context, window or GL resource could not be created, or a GL call failed.
/// `what()` is one line naming what failed and the likely cause.
class RenderError : public Error {
public:
    using Error::Error;
};

}  // namespace cad2sg::render
