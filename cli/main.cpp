// cad2sg: main() builds the CLI from the registered commands and maps typed exceptions to
// exit codes with one clear line on stderr.
//   0 ok, 1 internal error, 2 bad input file, 3 cannot write output, 4 no display or GL
//   context (render::RenderError), 64 usage error. The one place errors become exit codes:
//   commands throw, they do not map.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>

#include "cad2sg/graph/errors.h"
#include "command.h"
#if CAD2SG_HAVE_RENDER
#include "cad2sg/render/errors.h"
#endif

namespace cad2sg::cli {
// The main job (`cad2sg FILE ...`), defined in cmd_export.cpp.
std::function<int()> setup_main_job(CLI::App& app);
}  // namespace cad2sg::cli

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
    app.set_version_flag("--version", std::string("cad2sg 0.1.0"));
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
