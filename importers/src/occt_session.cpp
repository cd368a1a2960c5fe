// The shared OpenCASCADE session pieces (see occt_session.h).
#include "occt_session.h"

#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <TCollection_AsciiString.hxx>
#include <XCAFApp_Application.hxx>
#include <algorithm>
#include <cctype>
#include <thread>

namespace cad2sg::detail {
namespace {

// ---------------------------------------------------------------------------------------
// Messages

std::mutex& reader_mutex() {
    static std::mutex m;
    return m;
}

class CapturingPrinter : public Message_Printer {
  public:
    mutable std::mutex mutex;
    mutable std::vector<OcctMessageCapture::Line> lines;

  protected:
    void send(const TCollection_AsciiString& text, const Message_Gravity gravity) const override {
        if (gravity < Message_Warning) return;
        std::lock_guard<std::mutex> g(mutex);
        if (lines.size() < 100000) lines.push_back({gravity, clean_name(text.ToCString())});
    }
};

std::mutex& xcaf_application_mutex() {
    static std::mutex m;
    return m;
}

}  // namespace

XcafDocument::XcafDocument() {
    std::lock_guard<std::mutex> g(xcaf_application_mutex());
    XCAFApp_Application::GetApplication()->NewDocument("MDTV-XCAF", doc_);
}

XcafDocument::~XcafDocument() {
    if (doc_.IsNull()) return;
    std::lock_guard<std::mutex> g(xcaf_application_mutex());
    try {
        XCAFApp_Application::GetApplication()->Close(doc_);
    } catch (const Standard_Failure&) {
        // Closing an unsaved document does not fail; nothing to do if it does.
    }
}

OcctMessageCapture::OcctMessageCapture() : lock_(reader_mutex()) {
    const Handle(Message_Messenger)& msgr = Message::DefaultMessenger();
    for (Message_SequenceOfPrinters::Iterator it(msgr->Printers()); it.More(); it.Next())
        saved_.push_back(it.Value());
    msgr->ChangePrinters().Clear();
    printer_ = new CapturingPrinter();
    msgr->AddPrinter(printer_);
}

OcctMessageCapture::~OcctMessageCapture() {
    const Handle(Message_Messenger)& msgr = Message::DefaultMessenger();
    msgr->RemovePrinter(printer_);
    for (const auto& p : saved_) msgr->AddPrinter(p);
}

std::vector<OcctMessageCapture::Line> OcctMessageCapture::lines() const {
    const auto* p = static_cast<const CapturingPrinter*>(printer_.get());
    std::lock_guard<std::mutex> g(p->mutex);
    return p->lines;
}

std::string clean_name(std::string s) {
    std::string out;
    out.reserve(s.size());
    bool space = false;
    for (char c : s) {
        if (c == '\r' || c == '\n' || c == '\t' || c == ' ') {
            space = true;
            continue;
        }
        if (space && !out.empty()) out.push_back(' ');
        space = false;
        out.push_back(c);
    }
    return out;
}

unsigned import_threads(const ImportOptions& opt) {
    if (!opt.parallel) return 1;
    return opt.threads ? opt.threads : std::max(1u, std::thread::hardware_concurrency());
}

double unit_name_to_metre(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    static const std::pair<const char*, double> table[] = {
        {"MILLIMETRE", 1e-3}, {"MILLIMETER", 1e-3}, {"MM", 1e-3},       {"CENTIMETRE", 1e-2},
        {"CENTIMETER", 1e-2}, {"CM", 1e-2},         {"METRE", 1.0},     {"METER", 1.0},
        {"M", 1.0},           {"KILOMETRE", 1e3},   {"KM", 1e3},        {"MICROMETRE", 1e-6},
        {"MICRON", 1e-6},     {"UM", 1e-6},         {"INCH", 0.0254},   {"IN", 0.0254},
        {"FOOT", 0.3048},     {"FT", 0.3048},       {"MILE", 1609.344}, {"MI", 1609.344},
        {"MIL", 2.54e-5},     {"UIN", 2.54e-8},     {"DECIMETRE", 0.1}, {"NANOMETRE", 1e-9}};
    for (const auto& [n, v] : table)
        if (name == n) return v;
    return 0.0;
}

}  // namespace cad2sg::detail
