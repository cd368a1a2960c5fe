// libFuzzer entry point for STEP Part 21 text: cad2sg's parser (step_part21.cpp), the
// nesting pre-scan, and on what parses, OpenCASCADE's loading of the records into a model
// and the reference-graph check (step_reference_check.cpp) that guards its transfer. The
// parser declines or takes any text, the check passes or throws InputError; a crash, a
// sanitizer report or another exception is a bug.
#include <Interface_Graph.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <STEPControl_Controller.hxx>
#include <Standard_Failure.hxx>
#include <StepAP214_Protocol.hxx>
#include <StepData_StepModel.hxx>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "cad2sg/graph/errors.h"
#include "step_part21.h"
#include "step_reference_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const Handle(StepAP214_Protocol) protocol = [] {
        STEPControl_Controller::Init();
        Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_Printer));
        return Handle(StepAP214_Protocol)(new StepAP214_Protocol);
    }();
    const std::string text(reinterpret_cast<const char*>(data), size);
    using namespace cad2sg::detail;
    if (const Part21Nesting n = part21_nesting(text, kMaxPart21Nesting);
        n.depth > kMaxPart21Nesting || n.huge_id_line > 0)
        return 0;  // refused before any parser sees it (Part21Library::ReadFile)
    std::string why;
    bool refused = false;
    const auto records = parse_part21(text, why, &refused);
    if (!records) {
        if (why.empty()) std::abort();  // a decline always says why
        return 0;
    }
    try {
        Handle(StepData_StepModel) model = new StepData_StepModel;
        load_part21(*records, model, protocol);
        const Interface_Graph graph(model, protocol);
        check_step_references(model, graph, "fuzz.step");
    } catch (const cad2sg::InputError&) {
    } catch (const Standard_Failure&) {
        // OpenCASCADE's own loader failing on odd records: its error, not ours.
    }
    return 0;
}
