// One run of a case: the engine, the theory beside it, the HDF5 run file and the summary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <memory>

#include "tapdecay/app/record.hpp"
#include "tapdecay/bridge/record.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/protocol.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::io {
class File;
}

namespace tapdecay::app {

// A case parsed, cross-checked and ready to run: each engine's settings and the waveform, built
// once.
struct PreparedRun {
  core::Case c;
  bool continuum = false;  // scene.engine = "bsr"
  dem::DemParameters dem{};
  // The DEM scene, built once by prepare(); each run starts from a copy.
  std::shared_ptr<const dem::AnyScene> scene;
  bsr::BsrSettings bsr;
  bsr::Material material;
  bridge::CgSettings cg;
  std::shared_ptr<const core::Waveform> tap;
  std::vector<std::string> warnings;  // accepted but questionable settings
};

// Throws InputError listing what is wrong with the case.
PreparedRun prepare(const core::Case& c);

// Checks a case before it runs (the engine's own cross-checks) and returns its warnings.
std::vector<std::string> validate_case(const core::Case& c);

struct Checkpoint;  // app/checkpoint.hpp

struct RunOptions {
  std::filesystem::path file;            // run file to write; empty: no file
  core::SampleSink* progress = nullptr;  // forwarded samples and progress reports
  // Checkpoints of the tap (app/checkpoint.hpp, docs/output.md; need `file`): every
  // checkpoint_every seconds of wall time to `checkpoint` (empty: checkpoint_path(file)), which is
  // removed when the run completes.
  double checkpoint_every = 0.0;
  std::filesystem::path checkpoint{};
  // Continue the tap from this checkpoint instead of starting it; it must be of the run's case.
  const Checkpoint* resume = nullptr;
  // Test hooks: a checkpoint every this many protocol steps instead of by the clock, and the run
  // ended by CheckpointStop after this many checkpoints (as if killed).
  std::int64_t checkpoint_every_steps = 0;
  int stop_after_checkpoints = 0;
};

// A guard stopped the run (core/guard.hpp: status unstable or budget_exceeded): the run file is
// written all the same, with that status; `record` is what it holds.
class RunStopped : public SimulationError {
 public:
  explicit RunStopped(RunRecord r) : SimulationError(r.message), record(std::move(r)) {}
  RunRecord record;
};

// Runs the case (without its sweep section). Writes the run file atomically: to FILE.part, renamed
// when complete. Throws InputError for a bad case, RunStopped after writing the file when a guard
// stopped the run, and SimulationError for a run that cannot proceed (no file is left behind then).
RunRecord run_case(const core::Case& c, const RunOptions& options);
RunRecord run_case(const PreparedRun& run, const RunOptions& options);

// A DEM run file whose samples come from elsewhere (an imported run, app/import.hpp): `drive` runs
// the tap protocol on the run's engine with its samples to the given sink and returns the result;
// the file is written as run_case() writes it (the case's /series layout with /trajectories,
// /coarse_grain when the case asks, /summary, /rest_state, /final_state), atomically, and
// `annotate` (if set) adds the caller's attributes and groups once the record is known. Throws
// what `drive` throws (nothing is written then).
using ExternalDrive = std::function<core::TapResult(core::SampleSink&)>;
using ExternalAnnotate = std::function<void(io::File&, const RunRecord&)>;
RunRecord write_external_run(const PreparedRun& run, const std::filesystem::path& file,
                             const ExternalDrive& drive, const ExternalAnnotate& annotate = {});

// The run file's path for a case: output.directory/output.name.h5 (name from the case file if
// empty).
std::filesystem::path run_file_path(const core::Case& c);
std::string run_name(const core::Case& c);

// Reads /summary of an existing run file; throws if the file is not a complete run file.
RunRecord read_run_record(const std::filesystem::path& file);
std::string read_case_text(const std::filesystem::path& file);
// What decides a run's content, as a hash (16 hex digits): every key of the case but the sweep's
// (sweep.*) and those that only place or name the file: output.directory, output.name and
// output.write_file. A run file stores it as its root attribute case_hash (docs/output.md).
std::string case_hash(const core::Case& c);
// A run file's case_hash; for a file written before it was stored, the hash of its stored case read
// with today's keys (empty if that case no longer loads). Throws if the file cannot be read.
std::string read_case_hash(const std::filesystem::path& file);
// Writes the JSON summary atomically; throws io::WriteError naming the file and the reason.

void write_summary_json(const std::filesystem::path& file, const RunRecord& r);
std::string format_summary(const RunRecord& r);  // a few lines for the terminal

}  // namespace tapdecay::app
