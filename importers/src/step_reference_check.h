// Checks of a STEP model's reference graph before OpenCASCADE transfers it (issue 17).
//
// OpenCASCADE 7.6 walks a STEP model recursively (STEPControl_ActorRead::TransferEntity
// calls itself through NEXT_ASSEMBLY_USAGE_OCCURRENCE -> PRODUCT_DEFINITION, about 1.6 KB of
// stack per assembly level) and dereferences required references without a null test. Valid
// Part 21 syntax can therefore crash the process: an assembly cycle recurses until the stack
// ends, a 6,000-level assembly chain overflows an 8 MB stack, a placement whose location is
// itself or an entity the file does not define is a null dereference. These checks refuse
// such a model with an InputError naming the entity; the transfer then runs on a thread
// whose stack holds kMaxAssemblyDepth levels (large_stack.h).
#pragma once

#include <Interface_Graph.hxx>
#include <StepData_StepModel.hxx>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace cad2sg::detail {

/// Deepest assembly accepted: NEXT_ASSEMBLY_USAGE_OCCURRENCEs nested in one another (a part
/// in an assembly is 1 level). Real assemblies are under 30 levels deep.
constexpr size_t kMaxAssemblyDepth = 10000;
/// Longest chain of entity references accepted (entity -> entity it references -> ...).
/// Real files are under 100 deep; mapped items nested kMaxAssemblyDepth deep make 3 per level.
constexpr size_t kMaxReferenceDepth = 3 * kMaxAssemblyDepth + 1000;
/// Deepest parameter nesting accepted in a Part 21 record: lists inside its own parameter
/// list (real files: under 10). Both parsers, and OpenCASCADE's loading of sub-lists, recurse
/// per level. kMaxPart21Nesting counts the record's own list too.
constexpr size_t kMaxParameterNesting = 10000;
constexpr size_t kMaxPart21Nesting = kMaxParameterNesting + 1;
/// Stack for the STEP read and transfer: kMaxAssemblyDepth levels at about 1.6 KB each in
/// STEPControl_ActorRead, and the same again in XCAF's assembly expansion, with a margin of 8x.
constexpr size_t kStepReadStackBytes = size_t(256) << 20;

/// The deepest parenthesis nesting in Part 21 `text` (outside strings and comments) and the
/// 1-based line where it is first reached; stops counting (returns early) above `limit`.
/// Also notes the first entity instance number (`#N`, outside strings and comments) above
/// kMaxInstanceNumber: huge_id_line > 0 and huge_id its text.
struct Part21Nesting {
    size_t depth = 0;
    size_t line = 0;
    size_t huge_id_line = 0;
    std::string huge_id;
};
/// Largest entity instance number accepted: OpenCASCADE 7.6 keeps them in an int.
constexpr uint64_t kMaxInstanceNumber = 2147483647;
[[nodiscard]] Part21Nesting part21_nesting(std::string_view text, size_t limit);

/// Checks `model` (as loaded, before any transfer) with `graph` (its reference graph, as the
/// work session computed it) and throws InputError(file, ...) naming the entity when:
/// * an entity refers to itself, or entities refer to each other in a cycle;
/// * the references nest deeper than kMaxReferenceDepth;
/// * a reference the transfer needs is missing (a placement without location, a vector
///   without orientation, a line without point or direction, a vertex without point): a
///   reference to an entity the file does not define, to itself or to an entity of the wrong
///   type loads as such a null), where an entity that loaded intact uses the broken one;
/// * the assembly (NEXT_ASSEMBLY_USAGE_OCCURRENCE) has a cycle, a product inside itself, or
///   is deeper than kMaxAssemblyDepth.
/// Linear in the entities and references.
void check_step_references(const Handle(StepData_StepModel) & model, const Interface_Graph& graph,
                           const std::string& file);

}  // namespace cad2sg::detail
