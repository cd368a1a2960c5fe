#pragma once
/// The isolated batch: many inputs converted by a pool of worker processes, each file costing
/// only itself when it crashes, hangs or runs out of memory; resumable from an append-only
/// journal; shardable for Slurm job arrays (`--shard K/N`), whose summaries `cad2sg
/// batch-merge` joins into the report one machine would have written.
///
/// Exit codes of a batch: 0 every file converted (warnings included), 6 (kBatchSomeFailed)
/// the batch finished but some files failed, crashed, timed out or ran out of memory,
/// 130 / 143 interrupted by SIGINT / SIGTERM (the summary then lists the files not started),
/// 64 usage error, 3 the summary or journal cannot be written.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

namespace cad2sg::cli {

/// "Some files of the batch failed": distinct from the single-file codes 1-5 and 64 (5 is
/// a single file's geometry left untessellated, main.cpp).
inline constexpr int kBatchSomeFailed = 6;

/// Batch-only options of the main job (registered by add_batch_options).
struct BatchOptions {
    std::vector<std::string> manifests;  ///< --manifest: plain lines, .csv or .jsonl
    std::vector<std::string> include;    ///< --include: globs on directory entries' names
    double timeout_s = 600.0;            ///< per file; 0 = none
    double max_memory_mb = 0.0;          ///< per worker (RLIMIT_AS); 0 = automatic
    bool retry_failed = false;
    std::string shard;                   ///< "K/N", 1-based
    std::string csv;                     ///< per-file CSV summary
    std::string journal;                 ///< default: OUT/.cad2sg-batch/journal[-K-of-N].jsonl
    unsigned worker_files = 0;           ///< files per worker before it is replaced; 0 = auto
    bool in_process = false;             ///< today's threaded batch, without isolation
    bool worker_exec = false;            ///< start workers by exec, never by a bare fork
    /// Options of the main job that a batch must not forward to its workers (its own, -o,
    /// --json, --jobs): filled by add_batch_options and setup_main_job's caller.
    std::vector<const CLI::Option*> not_forwarded;
};

/// Registers the batch options on the main job's app. The returned object is filled at parse.
std::shared_ptr<BatchOptions> add_batch_options(CLI::App& app);

/// True when the main job's inputs make a batch: several inputs, a directory, a manifest or a
/// shard (and not --in-process). A single file alone stays in-process.
bool batch_requested(const std::vector<std::string>& inputs, const BatchOptions& b);

/// Runs the isolated batch over `inputs` (files and directories) and b.manifests, writing
/// under `out_dir` (or beside each input when empty). Conversion options given to `app`
/// are forwarded to every worker. Returns the batch exit code above. Throws UsageError.
int run_batch(const CLI::App& app, const std::vector<std::string>& inputs,
              const std::string& out_dir, const std::string& json, unsigned jobs,
              const BatchOptions& b);

/// The worker's loop (`cad2sg __batch-worker`, batch_worker.cpp): jobs on stdin, events on
/// fd 3. Called after exec, or in a child forked from a single-threaded batch (batch.cpp).
int run_batch_worker();

/// Per-file record keys whose values vary from run to run (timings, memory, resume flags):
/// left out when summaries are compared.
const std::vector<std::string>& volatile_record_keys();

/// Builds the summary document from per-file records (in input order) and writes it to
/// `json` ("-" = stdout) and/or `csv` when non-empty. `complete`: every input is accounted for.
nlohmann::json batch_summary(const std::vector<nlohmann::json>& records, size_t inputs_total,
                             const std::string& options_hash, const std::string& shard,
                             double seconds, bool complete);
void write_batch_csv(const std::string& path, const std::vector<nlohmann::json>& records);
/// The batch exit code for a summary's counts (0 or kBatchSomeFailed).
int batch_exit_code(const nlohmann::json& summary);

}  // namespace cad2sg::cli
