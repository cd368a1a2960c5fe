// `cad2sg batch-merge SUMMARY.json... --json OUT`: joins the summaries of the shards of one
// batch (`--shard K/N`, e.g. the tasks of a Slurm job array) into the summary a single
// machine would have written: every input once, in the batch's input order, counts redone.
#include <fmt/format.h>

#include <fstream>
#include <map>

#include "batch.h"
#include "cad2sg/graph/errors.h"
#include "command.h"

namespace cad2sg::cli {
namespace {

struct MergeArgs {
    std::vector<std::string> summaries;
    std::string json = "-";
    std::string csv;
};

int run_merge(const MergeArgs& a) {
    std::map<size_t, nlohmann::json> by_index;
    std::string options_hash;
    size_t total = 0;
    double seconds = 0;
    std::set<std::string> shards;
    for (const auto& path : a.summaries) {
        std::ifstream in(path);
        if (!in) throw InputError(path, "cannot read the shard summary");
        const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
        if (s.is_discarded() || !s.is_object() || !s.contains("cad2sg_batch") || !s.contains("files"))
            throw InputError(path, "not a cad2sg batch summary");
        const std::string h = s.value("options_hash", "");
        if (options_hash.empty()) {
            options_hash = h;
            total = s.value("inputs_total", size_t(0));
        } else if (h != options_hash || s.value("inputs_total", size_t(0)) != total) {
            throw InputError(path, "belongs to another batch (options or inputs differ from " +
                                       a.summaries.front() + ")");
        }
        if (const std::string sh = s.value("shard", ""); !sh.empty() && !shards.insert(sh).second)
            throw InputError(path, "shard " + sh + " is given twice");
        seconds = std::max(seconds, s.value("seconds", 0.0));  // shards run side by side
        for (const auto& r : s["files"]) {
            const size_t k = r.value("index", size_t(0));
            if (!by_index.emplace(k, r).second)
                throw InputError(path, fmt::format("input {} ({}) is in two shard summaries", k,
                                                   r.value("input", "")));
        }
    }
    if (by_index.size() != total)
        throw InputError(a.summaries.back(),
                         fmt::format("the summaries cover {} of the batch's {} inputs (a shard is "
                                     "missing)", by_index.size(), total));
    std::vector<nlohmann::json> records;
    bool complete = true;
    for (auto& [k, r] : by_index) {
        complete = complete && r.value("status", "") != "not_started";
        records.push_back(std::move(r));
    }
    const nlohmann::json merged = batch_summary(records, total, options_hash, "", seconds, complete);
    write_json(a.json, merged);
    if (!a.csv.empty()) write_batch_csv(a.csv, records);
    if (a.json != "-")
        fmt::print("merged {} summaries: {} of {} files converted, {} failed\n", a.summaries.size(),
                   merged["converted"].get<size_t>(), total, merged["failed"].get<size_t>());
    return batch_exit_code(merged);
}

const bool registered = register_command(
    "batch-merge",
    "Join the --json summaries of a sharded batch (--shard K/N) into one (exit 0 all "
    "converted, 6 some failed, 2 a shard missing)",
    [](CLI::App& cmd) {
        auto a = std::make_shared<MergeArgs>();
        cmd.add_option("SUMMARY", a->summaries, "The shards' --json summaries")->required();
        cmd.add_option("--json", a->json, "The merged summary ('-' = stdout, the default)");
        cmd.add_option("--csv", a->csv, "The merged per-file CSV");
        return [a] { return run_merge(*a); };
    });

}  // namespace
}  // namespace cad2sg::cli
