#pragma once
// Private: the list of built-in importers. Each importer's .cpp defines its factory; add a
// line to make_importers() in registry.cpp for a new one.
#include <memory>
#include <vector>

#include "cad2sg/importers/importer.h"

namespace cad2sg::detail {
std::vector<std::unique_ptr<Importer>> make_importers();
}  // namespace cad2sg::detail
