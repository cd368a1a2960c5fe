#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>

#include "cad2sg/graph/atomic_file.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/info.h"
#include "command.h"

namespace cad2sg::cli {

std::vector<CommandInfo>& commands() {
    static std::vector<CommandInfo> all;
    return all;
}

bool register_command(std::string name, std::string description, CommandSetup setup) {
    commands().push_back({std::move(name), std::move(description), std::move(setup)});
    return true;
}

nlohmann::json stats_json(const SceneStats& st) { return nlohmann::json::parse(stats_json_text(st)); }

namespace {
ProgressFn& progress_sink() {
    static ProgressFn sink;
    return sink;
}
}  // namespace

void set_progress_sink(ProgressFn sink) { progress_sink() = std::move(sink); }

ProgressFn make_progress(bool enabled) {
    if (progress_sink()) return progress_sink();
    if (!enabled || !::isatty(STDERR_FILENO)) return {};
    struct State {
        std::mutex mu;
        std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
        std::chrono::steady_clock::time_point last{};
        bool shown = false;
    };
    auto st = std::make_shared<State>();
    return [st](std::string_view stage, double f) {
        std::lock_guard lock(st->mu);
        const auto now = std::chrono::steady_clock::now();
        if (now - st->start < std::chrono::milliseconds(800)) return;  // only long work
        if (f < 1.0 && now - st->last < std::chrono::milliseconds(100)) return;
        st->last = now;
        st->shown = true;
        std::fprintf(stderr, "\r%-14.*s %5.1f%%", static_cast<int>(stage.size()), stage.data(),
                     100.0 * std::clamp(f, 0.0, 1.0));
        if (f >= 1.0) std::fprintf(stderr, "\n");
        std::fflush(stderr);
    };
}

void write_json(const std::string& path, const nlohmann::json& j) {
    if (path == "-") {
        std::cout << j.dump(2) << "\n";
        return;
    }
    AtomicFile f(path);
    {
        std::ofstream out(f.temp_path());
        out << j.dump(2) << "\n";
        if (!out) throw OutputError(path + ": cannot write JSON report");
    }
    f.commit();
}

}  // namespace cad2sg::cli
