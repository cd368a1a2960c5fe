// IGES (fixed 80-column format) through OpenCASCADE's XDE reader.
//
// Structural checks on the text come first (Start/Global sections in column 73, a Terminate
// line at the end): a file cut short otherwise reads as a partial model without complaint.
#include <fmt/format.h>

#include <IFSelect_ReturnStatus.hxx>
#include <IGESCAFControl_Reader.hxx>
#include <IGESControl_Controller.hxx>
#include <IGESData_GlobalSection.hxx>
#include <IGESData_IGESModel.hxx>
#include <Interface_Static.hxx>
#include <Standard_Failure.hxx>
#include <TCollection_HAsciiString.hxx>
#include <TDF_LabelSequence.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XSControl_WorkSession.hxx>
#include <chrono>
#include <fstream>
#include <memory>
#include <optional>

#include "cad2sg/graph/errors.h"
#include "occt_transfer.h"
#include "registry.h"
#include "xde_scene.h"

namespace cad2sg::detail {
namespace {

using Clock = std::chrono::steady_clock;

/// The section letter (column 73) of a line of the fixed format, or 0.
char section_of(std::string_view line) {
    while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.remove_suffix(1);
    if (line.size() < 73) return 0;
    return line[72];
}

bool looks_like_iges(std::string_view head) {
    const size_t eol = head.find('\n');
    const std::string_view first =
        head.substr(0, eol == std::string_view::npos ? head.size() : eol);
    const char s = section_of(first);
    // The first line belongs to the Start section ('S'); files without one start with 'G'.
    if (s != 'S' && s != 'G') return false;
    // Columns 74..80 hold the sequence number.
    std::string_view seq = first.substr(73);
    while (!seq.empty() && (seq.back() == '\r' || seq.back() == ' ')) seq.remove_suffix(1);
    while (!seq.empty() && seq.front() == ' ') seq.remove_prefix(1);
    if (seq.empty()) return false;
    for (char c : seq)
        if (c < '0' || c > '9') return false;
    return true;
}

class IgesImporter final : public Importer {
  public:
    [[nodiscard]] std::string_view format() const override { return "IGES"; }
    [[nodiscard]] std::vector<std::string> extensions() const override { return {".igs", ".iges"}; }
    [[nodiscard]] bool sniff(std::string_view head) const override { return looks_like_iges(head); }

    [[nodiscard]] Scene read(const std::filesystem::path& path, const ImportOptions& opt,
                             ImportReport& report) const override {
        try {
            return read_checked(path, opt, report);
        } catch (const Standard_Failure& e) {
            throw_reader_failure(path.string(), "IGES", e);
        }
    }

  private:
    [[nodiscard]] Scene read_checked(const std::filesystem::path& path, const ImportOptions& opt,
                                     ImportReport& report) const {
        const std::string file = path.string();
        report.format = "IGES";
        check_text(path, file);

        const auto t0 = Clock::now();
        const XcafDocument xcaf;
        const Handle(TDocStd_Document)& doc = xcaf.handle();
        bool transferred = false;
        int roots = 0;
        std::string unit_name;
        int unit_flag = 0;
        HealedShapes healed;
        std::optional<ReaderFinisher> finisher;  // checks and frees the reader while meshing
        {
            OcctMessageCapture capture;
            IGESControl_Controller::Init();
            Interface_Static::SetCVal("xstep.cascade.unit", "MM");
            // IGES keeps the full shape healing unless asked otherwise: its surfaces and trims
            // are often loose, and faces that fail to mesh cannot be told from hopeless ones.
            ShapeHealingGuard healing(opt.shape_healing != ShapeHealing::Off,
                                      opt.shape_healing == ShapeHealing::Light);
            auto owned_reader = std::make_unique<IGESCAFControl_Reader>();
            IGESCAFControl_Reader& reader = *owned_reader;
            reader.SetColorMode(true);
            reader.SetNameMode(true);
            reader.SetLayerMode(true);
            IFSelect_ReturnStatus st = IFSelect_RetFail;
            const auto tp = Clock::now();
            try {
                st = reader.ReadFile(file.c_str());
                report.stage_seconds["parse"] =
                    std::chrono::duration<double>(Clock::now() - tp).count();
            } catch (const Standard_Failure& e) {
                throw InputError(file, fmt::format("IGES reader failed: {}", e.GetMessageString()));
            }
            if (st != IFSelect_RetDone)
                throw InputError(file, fmt::format("IGES reader failed (status {})", int(st)));
            Handle(IGESData_IGESModel) model = reader.IGESModel();
            if (!model.IsNull()) {
                const IGESData_GlobalSection& gs = model->GlobalSection();
                unit_flag = gs.UnitFlag();
                if (!gs.UnitName().IsNull()) unit_name = gs.UnitName()->ToCString();
            }
            roots = reader.NbRootsForTransfer();
            transferred = transfer_roots(reader, doc, report);
            healed = heal_transferred(healing, opt, report);
            finisher.emplace(std::move(owned_reader), reader.WS(), capture.lines());
        }
        report.read_seconds = std::chrono::duration<double>(Clock::now() - t0).count();

        // Global section: unit flag (param 14) and name (param 15).
        static const std::pair<int, const char*> flags[] = {
            {1, "INCH"}, {2, "MM"},  {4, "FT"}, {5, "MI"},  {6, "M"},
            {7, "KM"},   {8, "MIL"}, {9, "UM"}, {10, "CM"}, {11, "UIN"}};
        std::string unit = unit_name;
        for (const auto& [f, n] : flags)
            if (f == unit_flag && unit_name_to_metre(unit) <= 0.0) unit = n;
        report.unit = unit;
        report.unit_to_metre = unit_name_to_metre(unit);
        if (report.unit_to_metre <= 0.0) {
            report.warn(fmt::format("unknown length unit '{}' (flag {}), read as millimetres", unit,
                                    unit_flag));
            report.unit_to_metre = 0.001;
        }
        XdeUnits units;
        Standard_Real doc_unit = 0.0;
        if (XCAFDoc_DocumentTool::GetLengthUnit(doc, doc_unit, UnitsMethods_LengthUnit_Meter) &&
            doc_unit > 0.0)
            units.doc_unit_to_metre = doc_unit;
        units.model_unit_in_doc_units = report.unit_to_metre / units.doc_unit_to_metre;

        TDF_LabelSequence free_shapes;
        XCAFDoc_DocumentTool::ShapeTool(doc->Main())->GetFreeShapes(free_shapes);
        if (!transferred || free_shapes.IsEmpty())
            throw InputError(file, roots == 0 ? "no geometry: no transferable IGES entity"
                                              : fmt::format("no geometry: none of its {} root "
                                                            "entities gave a shape",
                                                            roots));
        Scene s = build_scene_from_xde(doc, units, file, opt, report, &healed);
        finisher->add_checks(report);
        return s;
    }

    static void check_text(const std::filesystem::path& path, const std::string& file) {
        std::ifstream in(path, std::ios::binary);
        std::string head(4096, '\0');
        in.read(head.data(), static_cast<std::streamsize>(head.size()));
        head.resize(static_cast<size_t>(in.gcount()));
        if (head.find('\0') != std::string::npos || !looks_like_iges(head))
            throw InputError(file,
                             "not an IGES file (no 80-column Start/Global section with "
                             "a section letter in column 73)");
        in.clear();
        in.seekg(0, std::ios::end);
        const auto size = static_cast<std::streamoff>(in.tellg());
        const std::streamoff tail_len = std::min<std::streamoff>(size, 400);
        std::string tail(static_cast<size_t>(tail_len), '\0');
        in.seekg(size - tail_len);
        in.read(tail.data(), tail_len);
        while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r' || tail.back() == ' ' ||
                                 tail.back() == '\x1a'))
            tail.pop_back();
        const size_t bol = tail.rfind('\n');
        const std::string last = tail.substr(bol == std::string::npos ? 0 : bol + 1);
        if (section_of(last) != 'T')
            throw InputError(file,
                             "truncated: no Terminate section (last line's column 73 is "
                             "not 'T')");
    }
};

}  // namespace

std::unique_ptr<Importer> make_iges_importer() { return std::make_unique<IgesImporter>(); }

}  // namespace cad2sg::detail
