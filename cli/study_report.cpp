// `cad2sg study` machinery: statistics, the resumable store, machine description, writers
// of results.csv / results.json / report.md / report.html (see study.h).
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cad2sg/graph/atomic_file.h"
#include "cad2sg/graph/data_dir.h"
#include "cad2sg/graph/errors.h"
#include "study.h"

namespace cad2sg::cli::study {
namespace fs = std::filesystem;

double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const double h = (double(v.size()) - 1.0) * std::clamp(q, 0.0, 1.0);
    const size_t lo = size_t(std::floor(h));
    const size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - double(lo)) * (v[hi] - v[lo]);
}

double mean(const std::vector<double>& v) {
    if (v.empty()) return 0.0;
    double s = 0.0;
    for (double x : v) s += x;
    return s / double(v.size());
}

namespace {

/// FNV-1a 64: a stable file name for a unit key (std::hash is not stable across builds).
uint64_t fnv1a(const std::string& s) {
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

void write_text_atomic(const fs::path& path, const std::string& text) {
    AtomicFile f(path);
    {
        std::ofstream out(f.temp_path(), std::ios::binary);
        out << text;
        out.flush();
        if (!out) throw OutputError(fmt::format("{}: cannot write", path.string()));
    }
    f.commit();
}

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string clock_str(double s) {
    const long t = long(std::lround(std::max(0.0, s)));
    return t >= 3600 ? fmt::format("{}:{:02}:{:02}", t / 3600, (t / 60) % 60, t % 60)
                     : fmt::format("{}:{:02}", t / 60, t % 60);
}

}  // namespace

// ---- Store ------------------------------------------------------------------------------

Store::Store(fs::path dir, const nlohmann::json& signature, bool fresh) : dir_(std::move(dir)) {
    std::error_code ec;
    fs::create_directories(dir_ / "cells", ec);
    if (ec || !fs::is_directory(dir_ / "cells"))
        throw OutputError(fmt::format("{}: cannot create the study directory: {}", dir_.string(),
                                      ec ? ec.message() : "not a directory"));
    const fs::path sig = dir_ / "study.json";
    if (fs::exists(sig)) {
        nlohmann::json old;
        try {
            old = nlohmann::json::parse(read_text(sig));
        } catch (const nlohmann::json::exception&) {
            old = nullptr;
        }
        if (old != signature) {
            if (!fresh) {
                std::string what;
                if (old.is_object())
                    for (auto it = signature.begin(); it != signature.end(); ++it)
                        if (!old.contains(it.key()) || old[it.key()] != it.value()) {
                            what = fmt::format(" ({}: {} there, {} now)", it.key(),
                                               old.contains(it.key()) ? old[it.key()].dump() : "absent",
                                               it.value().dump());
                            break;
                        }
                throw UsageError(fmt::format(
                    "{}: holds a study made with other arguments{}; rerun with the same arguments to "
                    "continue it, add --fresh to discard it, or choose another -o DIR",
                    dir_.string(), what));
            }
            for (const auto& e : fs::directory_iterator(dir_ / "cells", ec)) fs::remove(e.path(), ec);
        }
    }
    write_text_atomic(sig, signature.dump(2) + "\n");
    for (const auto& e : fs::directory_iterator(dir_ / "cells", ec))
        if (e.path().extension() == ".json") ++resumed_;
}

fs::path Store::file_of(const std::string& key) const {
    std::string stem;
    for (char c : key) {
        const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.';
        if (stem.size() < 60) stem += ok ? c : '_';
    }
    return dir_ / "cells" / fmt::format("{}-{:016x}.json", stem, fnv1a(key));
}

bool Store::has(const std::string& key) const { return !load(key).is_null(); }

nlohmann::json Store::load(const std::string& key) const {
    const fs::path p = file_of(key);
    if (!fs::exists(p)) return nullptr;
    try {
        nlohmann::json j = nlohmann::json::parse(read_text(p));
        if (j.value("key", "") == key) return j;
    } catch (const nlohmann::json::exception&) {
    }
    return nullptr;  // torn or foreign: measured again
}

void Store::save(const std::string& key, const nlohmann::json& record) const {
    nlohmann::json j = record;
    j["key"] = key;
    write_text_atomic(file_of(key), j.dump() + "\n");
}

// ---- Progress ---------------------------------------------------------------------------

Progress::Progress(size_t total, size_t already_done)
    : total_(total), done_(already_done), start_(now_s()), tty_(::isatty(STDERR_FILENO) != 0) {}

void Progress::done_one() {
    ++done_;
    ++measured_;
    if (!tty_) return;
    const double el = now_s() - start_;
    const double left = measured_ > 0 ? el / double(measured_) * double(total_ - std::min(done_, total_)) : 0.0;
    std::fprintf(stderr, "\rstudy: %zu/%zu cells (%.0f%%), %s elapsed, about %s left   ", done_, total_,
                 total_ ? 100.0 * double(done_) / double(total_) : 100.0, clock_str(el).c_str(),
                 clock_str(left).c_str());
    std::fflush(stderr);
}

void Progress::finish() {
    if (tty_ && measured_ > 0) std::fprintf(stderr, "\n");
}

// ---- machine ----------------------------------------------------------------------------

std::string command_line() {
    const std::string raw = read_text("/proc/self/cmdline");
    std::string out, arg;
    auto flush = [&] {
        if (!out.empty()) out += ' ';
        const bool plain = !arg.empty() && arg.find_first_of(" \t'\"\\$`*?;&|<>()") == std::string::npos;
        if (plain) {
            out += arg;
        } else {
            out += '\'';
            for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
            out += '\'';
        }
        arg.clear();
    };
    for (char c : raw) {
        if (c == '\0') flush();
        else arg += c;
    }
    if (!arg.empty()) flush();
    return out;
}

nlohmann::json machine_json() {
    nlohmann::json m;
    std::string cpu;
    {
        std::ifstream in("/proc/cpuinfo");
        for (std::string line; std::getline(in, line);)
            if (line.rfind("model name", 0) == 0) {
                cpu = line.substr(line.find(':') + 2);
                break;
            }
    }
    m["cpu"] = cpu.empty() ? "unknown" : cpu;
    m["cores"] = long(::sysconf(_SC_NPROCESSORS_ONLN));
    std::string load = read_text("/proc/loadavg");
    if (auto p = load.find(' ', load.find(' ', load.find(' ') + 1) + 1); p != std::string::npos) load.resize(p);
    m["load_average_at_start"] = load;
    utsname u{};
    if (::uname(&u) == 0) m["kernel"] = fmt::format("{} {}", u.sysname, u.release);
    const std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
    m["date"] = buf;
    return m;
}

// ---- results ----------------------------------------------------------------------------

namespace {

std::string csv_field(const nlohmann::json& v) {
    std::string s;
    if (v.is_null()) return "";
    if (v.is_string()) s = v.get<std::string>();
    else if (v.is_number_float()) return fmt::format("{:.10g}", v.get<double>());
    else if (v.is_number()) return v.dump();
    else if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
    else s = v.dump();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

}  // namespace

void write_results(const fs::path& dir, const std::string& kind, const nlohmann::json& meta, const Table& t,
                   const std::string& json_out) {
    std::string csv;
    for (size_t i = 0; i < t.columns.size(); ++i) csv += (i ? "," : "") + t.columns[i];
    csv += "\n";
    for (const auto& r : t.rows) {
        for (size_t i = 0; i < t.columns.size(); ++i)
            csv += (i ? "," : "") + csv_field(r.contains(t.columns[i]) ? r[t.columns[i]] : nlohmann::json());
        csv += "\n";
    }
    write_text_atomic(dir / "results.csv", csv);
    nlohmann::json j = meta;
    j["study"] = kind;
    j["columns"] = t.columns;
    j["rows"] = t.rows;
    const std::string text = j.dump(1) + "\n";
    write_text_atomic(dir / "results.json", text);
    if (json_out == "-") std::cout << text;
    else if (!json_out.empty()) write_text_atomic(json_out, text);
}

bool make_plots(const fs::path& dir, const std::string& script_override) {
    std::string script = script_override;
    if (script.empty())
        if (const char* e = std::getenv("CAD2SG_STUDY_PLOTS")) script = e;
    // The installed (or build-tree mirrored) copy, found relative to the binary (data_dir.h).
    if (script.empty()) script = (data_dir() / "scripts" / "study_plots.py").string();
    std::error_code ec;
    fs::remove(dir / "plots" / "plots.json", ec);
    const std::string how = fmt::format(
        "the data are in {0}/results.csv and results.json; for the plots install python3-matplotlib "
        "(scripts/setup.sh) and run: python3 {1} {0}, then rerun the study command (it reuses the "
        "measured cells) to embed them in report.html",
        dir.string(), script);
    if (!fs::exists(script)) {
        spdlog::warn("plot script {} not found; {}", script, how);
        return false;
    }
    const pid_t pid = ::fork();
    if (pid < 0) {
        spdlog::warn("cannot start python3 for the plots; {}", how);
        return false;
    }
    if (pid == 0) {
        // The child's stdout goes to stderr: stdout may carry --json - alone.
        ::dup2(STDERR_FILENO, STDOUT_FILENO);
        const std::string d = dir.string();
        // Debian's interpreter first: python3-matplotlib (scripts/setup.sh) is installed for it,
        // and a python3 earlier on PATH (a pyenv, a venv) may lack it. $CAD2SG_PYTHON overrides.
        const char* py = std::getenv("CAD2SG_PYTHON");
        if (py && *py) ::execlp(py, py, script.c_str(), d.c_str(), static_cast<char*>(nullptr));
        if (::access("/usr/bin/python3", X_OK) == 0)
            // argv[0] with its path: Python finds its prefix from argv[0], through PATH when it has no
            // slash (and a pyenv on PATH would lend it another prefix).
            ::execl("/usr/bin/python3", "/usr/bin/python3", script.c_str(), d.c_str(), static_cast<char*>(nullptr));
        ::execlp("python3", "python3", script.c_str(), d.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (rc == 0 && fs::exists(dir / "plots" / "plots.json")) return true;
    if (rc == 127) spdlog::warn("python3 not found; {}", how);
    else if (rc == 3) spdlog::warn("matplotlib is not installed; {}", how);
    else spdlog::warn("the plot script failed (exit {}); {}", rc, how);
    return false;
}

// ---- report -----------------------------------------------------------------------------

namespace {

std::string html_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        switch (c) {
            case '&': o += "&amp;"; break;
            case '<': o += "&lt;"; break;
            case '>': o += "&gt;"; break;
            case '"': o += "&quot;"; break;
            default: o += c;
        }
    }
    return o;
}

/// Inline markdown of our paragraphs: **bold** and `code` only.
std::string inline_html(const std::string& s) {
    std::string e = html_escape(s), o;
    bool bold = false, code = false;
    for (size_t i = 0; i < e.size(); ++i) {
        if (!code && e.compare(i, 2, "**") == 0) {
            o += bold ? "</b>" : "<b>";
            bold = !bold;
            ++i;
        } else if (e[i] == '`') {
            o += code ? "</code>" : "<code>";
            code = !code;
        } else {
            o += e[i];
        }
    }
    if (bold) o += "</b>";
    if (code) o += "</code>";
    return o;
}

std::string base64(const std::string& in) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((in.size() + 2) / 3 * 4);
    size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
        out += k[v >> 18];
        out += k[(v >> 12) & 63];
        out += k[(v >> 6) & 63];
        out += k[v & 63];
    }
    if (i < in.size()) {
        const uint32_t v = (uint8_t(in[i]) << 16) | (i + 1 < in.size() ? uint8_t(in[i + 1]) << 8 : 0);
        out += k[v >> 18];
        out += k[(v >> 12) & 63];
        out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

struct PlotRef {
    std::string png, svg, title;
};

std::vector<PlotRef> plot_list(const fs::path& dir) {
    std::vector<PlotRef> out;
    const fs::path p = dir / "plots" / "plots.json";
    if (!fs::exists(p)) return out;
    try {
        for (const auto& e : nlohmann::json::parse(read_text(p)))
            out.push_back({e.value("png", ""), e.value("svg", ""), e.value("title", "")});
    } catch (const nlohmann::json::exception&) {
    }
    return out;
}

}  // namespace

void write_report(const fs::path& dir, const Report& r) {
    const auto plots = plot_list(dir);
    std::string md = "# " + r.title + "\n\n";
    std::string html =
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + html_escape(r.title) +
        "</title>\n<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:1em 0;font-size:13px}td,th{border:1px solid #bbb;padding:2px 6px;"
        "text-align:right}th{background:#eee}td:first-child,th:first-child{text-align:left}"
        "pre{background:#f4f4f4;padding:.5em;overflow-x:auto}figure{margin:1em 0}"
        "img.plot{max-width:100%;border:1px solid #ddd}</style></head>\n<body>\n<h1>" +
        html_escape(r.title) + "</h1>\n";
    for (const auto& b : r.blocks) {
        switch (b.kind) {
            case Report::Block::Heading:
                md += "## " + b.text + "\n\n";
                html += "<h2>" + html_escape(b.text) + "</h2>\n";
                break;
            case Report::Block::Paragraph:
                md += b.text + "\n\n";
                html += "<p>" + inline_html(b.text) + "</p>\n";
                break;
            case Report::Block::Code:
                md += "```\n" + b.text + "\n```\n\n";
                html += "<pre>" + html_escape(b.text) + "</pre>\n";
                break;
            case Report::Block::TableBlock: {
                md += "|";
                html += "<table><tr>";
                for (const auto& h : b.header) {
                    md += " " + h + " |";
                    html += "<th>" + html_escape(h) + "</th>";
                }
                md += "\n|";
                for (size_t i = 0; i < b.header.size(); ++i) md += i == 0 ? " --- |" : " ---: |";
                md += "\n";
                html += "</tr>\n";
                for (const auto& row : b.cells) {
                    md += "|";
                    html += "<tr>";
                    for (const auto& c : row) {
                        md += " " + c + " |";
                        html += "<td>" + inline_html(c) + "</td>";
                    }
                    md += "\n";
                    html += "</tr>\n";
                }
                md += "\n";
                html += "</table>\n";
                break;
            }
            case Report::Block::Plots:
                if (plots.empty()) {
                    const std::string t =
                        "(No plots: matplotlib was not available when this report was written; the "
                        "data are in results.csv / results.json.)";
                    md += t + "\n\n";
                    html += "<p class=\"noplots\">" + html_escape(t) + "</p>\n";
                }
                for (const auto& p : plots) {
                    md += fmt::format("![{}](plots/{})\n\n", p.title, p.png);
                    const std::string data = read_text(dir / "plots" / p.png);
                    html += "<figure><img class=\"plot\" alt=\"" + html_escape(p.title) +
                            "\" src=\"data:image/png;base64," + base64(data) + "\"><figcaption>" +
                            html_escape(p.title) + " (<code>plots/" + html_escape(p.svg) +
                            "</code>)</figcaption></figure>\n";
                }
                break;
        }
    }
    html += "</body></html>\n";
    write_text_atomic(dir / "report.md", md);
    write_text_atomic(dir / "report.html", html);
}

std::string fmt_num(double v, int significant) {
    if (!std::isfinite(v)) return "-";
    const double a = std::fabs(v);
    if (a >= std::pow(10.0, significant)) return fmt::format("{:.0f}", v);
    if (a == 0.0) return "0";
    const int decimals = std::max(0, significant - 1 - int(std::floor(std::log10(a))));
    std::string s = fmt::format("{:.{}f}", v, std::min(decimals, 8));
    if (s.find('.') != std::string::npos) {  // 165.000 -> 165, 67.7500 -> 67.75
        while (s.back() == '0') s.pop_back();
        if (s.back() == '.') s.pop_back();
    }
    return s;
}

std::string fmt_ratio(double v) { return std::isfinite(v) && v > 0 ? fmt::format("{:.2f}x", v) : "-"; }

}  // namespace cad2sg::cli::study
