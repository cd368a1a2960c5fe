// cad2sg: main() builds the CLI from the registered commands and maps typed exceptions to
// exit codes with one clear line on stderr.
//   0 ok, 1 internal error, 2 bad input file, 3 cannot write output, 4 no display or GL
//   context (render::RenderError), 5 geometry left untessellated (IncompleteGeometryError,
//   without --allow-partial), 6 a batch finished but some of its files failed (batch.h),
//   64 usage error. The one place errors become exit codes: commands throw, they do not map
//   (a batch's 0/6 is its command's return value).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string_view>

#include "cad2sg/graph/errors.h"
#include "command.h"
#if CAD2SG_HAVE_RENDER
#include "cad2sg/render/errors.h"
#endif

namespace cad2sg::cli {
// The main job (`cad2sg FILE ...`), defined in cmd_export.cpp.
std::function<int()> setup_main_job(CLI::App& app);
}  // namespace cad2sg::cli

namespace {

/// Levenshtein distance (two rows; the names are short).
size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (size_t j = 1; j <= b.size(); ++j)
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

/// The first positional word when it is not a file but looks like a mistyped command
/// ("sample" for "samples"): the command it probably meant, else "".
std::string mistyped_command(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string_view w = argv[i];
        if (w.starts_with('-')) continue;
        if (w.find_first_of("./\\") != std::string_view::npos) return {};
        std::error_code ec;
        if (std::filesystem::exists(std::filesystem::path(argv[i]), ec)) return {};
        std::string best;
        size_t best_d = 3;  // at most two edits away
        for (const auto& c : cad2sg::cli::commands()) {
            if (c.name == w) return {};
            const size_t d = edit_distance(w, c.name);
            if (d < best_d) {
                best_d = d;
                best = c.name;
            }
        }
        return best;
    }
    return {};
}

}  // namespace

int main(int argc, char** argv) {
    using namespace cad2sg;
    auto logger = spdlog::stderr_color_mt("cad2sg");
    logger->set_pattern("%^%l%$: %v");
    spdlog::set_default_logger(logger);
    spdlog::set_level(spdlog::level::info);

    CLI::App app{
        "cad2sg: CAD assemblies (STEP, IGES, OBJ, glTF) into render-ready scene graphs (glTF 2.0),\n"
        "restructuring, rendering and culling studies.\n\n"
        "Main job: cad2sg FILE [-o OUT.glb] converts FILE to glTF with one node per part instance.",
        "cad2sg"};
    app.set_version_flag("--version", std::string("cad2sg " CAD2SG_VERSION));
    bool verbose = false, quiet = false;
    app.add_flag("-v,--verbose", verbose, "More log output")->trigger_on_parse();
    app.add_flag("-q,--quiet", quiet, "Only errors on stderr");
    app.require_subcommand(0, 1);
    app.fallthrough();

    std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
    for (auto& c : cli::commands()) {
        CLI::App* sub = app.add_subcommand(c.name, c.description);
        runners.emplace_back(sub, c.setup(*sub));
    }
    std::function<int()> main_job = cli::setup_main_job(app);

    if (const std::string meant = mistyped_command(argc, argv); !meant.empty()) {
        std::string word;
        for (int i = 1; i < argc && word.empty(); ++i)
            if (argv[i][0] != '-') word = argv[i];
        spdlog::error("'{}' is neither a command nor a file; did you mean `{}`? (cad2sg --help "
                      "lists the commands)", word, meant);
        return 64;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 64;
    }
    if (verbose) spdlog::set_level(spdlog::level::debug);
    if (quiet) spdlog::set_level(spdlog::level::err);

    try {
        for (auto& [sub, run] : runners) {
            if (sub->parsed()) return run();
        }
        return main_job();
    } catch (const UsageError& e) {
        spdlog::error("{}", e.what());
        return 64;
    } catch (const IncompleteGeometryError& e) {
        spdlog::error("{}", e.what());
        return 5;
    } catch (const InputError& e) {
        spdlog::error("{}", e.what());
        return 2;
    } catch (const OutputError& e) {
        spdlog::error("{}", e.what());
        return 3;
#if CAD2SG_HAVE_RENDER
    } catch (const render::RenderError& e) {
        spdlog::error("{}", e.what());
        return 4;
#endif
    } catch (const std::bad_alloc&) {
        spdlog::error("out of memory");
        return 1;
    } catch (const std::exception& e) {
        spdlog::error("internal error: {}", e.what());
        return 1;
    }
}
