#pragma once
// Shared machinery of `cad2sg study` (cmd_study.cpp): robust statistics, the resumable cell
// store in the study directory, the machine description, and the writers of results.csv,
// results.json, report.md and the self-contained report.html (plots embedded).
//
// A study is a list of *cells* (one configuration: scene x structure x culling mode x path,
// or file x mesher x deflection), each measured `repeat` times. Repeats are interleaved (all
// cells once, then all cells again) so that slow drifts of a shared machine's load spread
// over every configuration instead of biasing the ones measured last. Each measured
// (cell, repeat) *unit* is stored as DIR/cells/<id>.json as soon as it is done; a rerun with
// the same arguments skips the stored units.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace cad2sg::cli::study {

// ---- statistics -------------------------------------------------------------------------

/// The q-quantile (0..1) of `v` with linear interpolation between order statistics
/// (Hyndman & Fan type 7, numpy's default); 0 for an empty vector.
[[nodiscard]] double quantile(std::vector<double> v, double q);
[[nodiscard]] inline double median(const std::vector<double>& v) { return quantile(v, 0.5); }
[[nodiscard]] double mean(const std::vector<double>& v);

// ---- the study directory ----------------------------------------------------------------

/// The study directory: DIR/study.json (kind + the arguments that decide the figures) and
/// DIR/cells/. Opening a DIR that holds a study with other arguments is a UsageError unless
/// `fresh` (then the old cells are removed). Throws OutputError if DIR cannot be created or
/// written.
class Store {
public:
    Store(std::filesystem::path dir, const nlohmann::json& signature, bool fresh);
    [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
    /// The stored record of unit `key`, or null.
    [[nodiscard]] nlohmann::json load(const std::string& key) const;
    [[nodiscard]] bool has(const std::string& key) const;
    /// Stores a unit's record atomically.
    void save(const std::string& key, const nlohmann::json& record) const;
    /// Units stored when the store was opened (0 for a new study).
    [[nodiscard]] size_t resumed() const { return resumed_; }

private:
    [[nodiscard]] std::filesystem::path file_of(const std::string& key) const;
    std::filesystem::path dir_;
    size_t resumed_ = 0;
};

/// Counts units and prints "study: 12/54 cells (22%), 1:05 elapsed, about 4:10 left" on
/// stderr, only when stderr is a terminal. The estimate uses the measured units' times only.
class Progress {
public:
    Progress(size_t total, size_t already_done);
    void done_one();
    void finish();

private:
    size_t total_, done_, measured_ = 0;
    double start_;
    bool tty_;
};

// ---- what the report says about the machine and the command -----------------------------

/// CPU model and cores, load average at the start, kernel; `gl` and the framebuffer size as
/// given; the date (UTC) and the exact command line (from /proc/self/cmdline).
[[nodiscard]] nlohmann::json machine_json();
[[nodiscard]] std::string command_line();

// ---- outputs ----------------------------------------------------------------------------

/// The result table: `columns` are the scalar fields of every row, in order; rows may hold
/// more (e.g. "repeats", the raw per-repeat records) which go into JSON only.
struct Table {
    std::vector<std::string> columns;
    std::vector<nlohmann::json> rows;
};

/// A report: markdown text blocks and tables, rendered both as report.md and report.html.
struct Report {
    struct Block {
        enum Kind { Heading, Paragraph, Code, TableBlock, Plots } kind;
        std::string text;                       ///< heading / paragraph / code
        std::vector<std::string> header;        ///< table
        std::vector<std::vector<std::string>> cells;
    };
    std::string title;
    std::vector<Block> blocks;
    void heading(std::string t) { blocks.push_back({Block::Heading, std::move(t), {}, {}}); }
    void para(std::string t) { blocks.push_back({Block::Paragraph, std::move(t), {}, {}}); }
    void code(std::string t) { blocks.push_back({Block::Code, std::move(t), {}, {}}); }
    void table(std::vector<std::string> h, std::vector<std::vector<std::string>> c) {
        blocks.push_back({Block::TableBlock, {}, std::move(h), std::move(c)});
    }
    /// Where the plots go (the list of DIR/plots/plots.json, made by the plot script).
    void plots() { blocks.push_back({Block::Plots, {}, {}, {}}); }
};

/// Writes DIR/results.csv and DIR/results.json ({"study", "command", "machine", "columns",
/// "rows"}) atomically; `json_out` ("" none, "-" stdout) gets the same JSON.
void write_results(const std::filesystem::path& dir, const std::string& kind, const nlohmann::json& meta,
                   const Table& t, const std::string& json_out);

/// Runs the plot script (scripts/study_plots.py, or $CAD2SG_STUDY_PLOTS) on DIR: it writes
/// DIR/plots/*.png, *.svg and plots.json. Returns false (with a warning saying how to get
/// the plots) when python3 or matplotlib is missing or the script fails; the data stay.
bool make_plots(const std::filesystem::path& dir, const std::string& script_override);

/// Writes DIR/report.md and DIR/report.html (PNG plots embedded as data: URIs, so the file
/// is self-contained) atomically.
void write_report(const std::filesystem::path& dir, const Report& r);

/// Formatting helpers for report tables.
[[nodiscard]] std::string fmt_num(double v, int significant = 3);
[[nodiscard]] std::string fmt_ratio(double v);

}  // namespace cad2sg::cli::study
