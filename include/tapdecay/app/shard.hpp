// Sweeps on many machines (docs/output.md, "A sweep in shards"): `tapdecay sweep CASE --shard I/N`
// runs a deterministic share of the sweep's runs, balanced by an estimate of each run's cost, into
// the sweep folder and writes the shard's manifest (not the tables); `tapdecay merge DIR...`
// gathers the run files of every shard and writes the tables and fits that one `tapdecay sweep`
// writes, through the same functions (app/sweep.hpp: finish_sweep).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/app/run.hpp"
#include "tapdecay/app/sweep.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::app {

// "I/N" with 1 <= I <= N (integers); throws InputError naming --shard, the value and the form.
Shard parse_shard(std::string_view text);

// The estimated cost of a run, for balancing only: DEM particle-steps, N (t_tap + t_run) / dt,
// with t_run the theory's tau_r (Eq. 5, self-consistent) capped at protocol.max_time (max_time for
// eps = 1); the continuum's node-steps, nodes (t_tap + t_run) / t_c. Rounded to 3 significant
// digits, so that machines whose libm differs in the last bit still agree.
double run_cost(const PreparedRun& run);

// Each run's shard (1..count): longest run first, each to the shard with the least cost so far
// (lowest index on a tie; ties between runs by their place in the sweep). Depends only on the
// costs, so every machine assigns the same runs to the same shard.
std::vector<std::size_t> assign_runs(const std::vector<double>& costs, std::size_t count);

// One shard of a sweep: what it runs, and what its manifest records.
struct ShardAssignment {
  Shard shard;
  std::filesystem::path manifest;            // FOLDER/shard-I-of-N.h5
  std::vector<std::size_t> runs;             // the shard's runs, indices into the sweep's plan
  std::vector<double> cost;                  // every run's estimate (the whole sweep's)
  std::vector<std::filesystem::path> files;  // the shard's run files, in the folder
  std::string case_text, case_name, sweep_hash;
  bool complete = false;  // false while it runs (a killed shard's manifest says "planned")
};
ShardAssignment assign_shard(const core::Case& c, const std::vector<PreparedRun>& prepared,
                             const SweepResult& res, Shard shard);
std::filesystem::path shard_manifest_path(const std::filesystem::path& folder, Shard shard);
// Writes the manifest atomically: the shard, the case, the sweep's hash and, for each of its runs,
// its index, file, cost and status (planned until it is complete) with a failed run's message.
void write_shard_manifest(const ShardAssignment& a, const SweepResult& res);

struct ShardManifest {
  std::filesystem::path file;
  Shard shard;
  std::string case_text, case_name, sweep_hash, version;
  std::int64_t n_runs = 0;  // runs of the whole sweep
  bool complete = false;
  std::vector<std::int64_t> runs;
  std::vector<std::string> status, message;
};
ShardManifest read_shard_manifest(const std::filesystem::path& file);
// The manifests in a folder (shard-I-of-N.h5), ordered by N, then I.
std::vector<std::filesystem::path> shard_manifests(const std::filesystem::path& folder);

struct MergeOptions {
  std::filesystem::path output;  // empty: the first folder
  bool quiet = false;
};

// Runs of the sweep that no folder holds: the merge writes nothing (exit code 1).
class MergeIncomplete : public SimulationError {
 public:
  MergeIncomplete(const std::string& what, std::vector<std::string> runs)
      : SimulationError(what), missing(std::move(runs)) {}
  std::vector<std::string> missing;  // the missing runs' files, e.g. runs/p0003_m01.h5
};

// Every run of the sweep from the folders (run files of the sweep's case; a run that failed
// without a file from its shard's manifest), each run's file brought into the output folder
// (hard link, else copy), then finish_sweep there. Throws InputError for folders of different
// sweeps or a run held twice with different content, MergeIncomplete for missing runs.
SweepResult merge_sweep(const std::vector<std::filesystem::path>& folders,
                        const MergeOptions& options);

}  // namespace tapdecay::app
