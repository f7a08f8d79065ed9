// Checkpoints of a run (docs/output.md, "Checkpoint file"): the whole state of the tap at a step
// boundary (the protocol's, the engine's and its scene's, core/snapshot.hpp), every sample emitted
// so far, and the resolved case it belongs to, in one HDF5 file written atomically next to the run
// file. A resumed run rebuilds the case from the stored text, replays the samples through its own
// sinks (so that the run file's writer and the coarse-graining recorder end in the state they had)
// and continues the engine from the stored state.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tapdecay/core/protocol.hpp"
#include "tapdecay/core/snapshot.hpp"

namespace tapdecay::app {

// Every sample a run emitted, its arrays copied (core::Sample only points to them).
class SampleLog {
 public:
  void add(const core::Sample& s);
  std::size_t size() const { return time_.size(); }
  // Sends every sample to `sink` again, in order, with the arrays they had.
  void replay(core::SampleSink& sink) const;
  // As named datasets (the checkpoint's /samples).
  void save(core::Snapshot& s) const;
  void restore(const core::Snapshot& s);

 private:
  // Per sample, the array's length, or -1 where the sample had none.
  struct Array {
    std::vector<double> data;
    std::vector<std::int64_t> length;
  };
  static constexpr int kReals = 13, kIntegers = 3, kArrays = 8;
  std::vector<double> time_;
  std::vector<double> reals_[kReals];
  std::vector<std::int64_t> integers_[kIntegers];
  Array arrays_[kArrays];
};

// In front of a run's sinks while it checkpoints: keeps every sample (the log a checkpoint
// stores) and forwards samples and progress reports.
class RecordingSink final : public core::SampleSink {
 public:
  explicit RecordingSink(core::SampleSink* next) : next_(next) {}
  void sample(const core::Sample& s) override {
    log_.add(s);
    if (next_) next_->sample(s);
  }
  void progress(double t, double e, double thr) override {
    if (next_) next_->progress(t, e, thr);
  }
  SampleLog& log() { return log_; }

 private:
  core::SampleSink* next_;
  SampleLog log_;
};

struct Checkpoint {
  std::string version;            // tapdecay's, of the process that wrote it
  std::string case_text;          // the resolved case (core::Case::to_toml of the run's case)
  std::string case_hash;          // of case_text (io::fnv1a64_hex)
  std::string run_file;           // the run file's name, in the checkpoint's folder
  double checkpoint_every = 0.0;  // s of wall time between checkpoints
  double time = 0.0;              // s, the tap's time at the checkpoint
  core::Snapshot state;           // protocol, engine, scene
  SampleLog samples;
};

// Test hook (RunOptions::stop_after_checkpoints): thrown after the last checkpoint the test asked
// for, as if the process had been killed there.
class CheckpointStop : public std::runtime_error {
 public:
  CheckpointStop() : std::runtime_error("stopped after a checkpoint (test hook)") {}
};

// NAME.h5 -> NAME.checkpoint.h5, in the run file's folder.
std::filesystem::path checkpoint_path(const std::filesystem::path& run_file);

// Writes atomically (FILE.part, renamed), with `samples` instead of c.samples when given. Throws
// std::runtime_error if it cannot.
void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c,
                      const SampleLog* samples = nullptr);
// Throws InputError for a file that is not a checkpoint, one of another tapdecay version, or one
// whose case text does not match its hash.
Checkpoint read_checkpoint(const std::filesystem::path& file);
// The checkpoint at `file` if there is one of this version for exactly `case_text`; nullopt
// otherwise (a sweep point then runs from the start).
std::optional<Checkpoint> matching_checkpoint(const std::filesystem::path& file,
                                              const std::string& case_text);

// The protocol's hook (core::CheckpointHook) of a run: a checkpoint every `every_s` seconds of
// wall time, with the samples of `log` and the case of `base`.
class Checkpointer final : public core::CheckpointHook {
 public:
  // steps: protocol steps between two clock checks. every_steps > 0 (test hook): a checkpoint
  // every that many steps, whatever the clock; stop_after > 0 (test hook): CheckpointStop after
  // that many.
  Checkpointer(std::filesystem::path file, Checkpoint base, const SampleLog& log, double every_s,
               std::int64_t steps, std::int64_t every_steps = 0, int stop_after = 0);
  std::int64_t interval() const override { return every_steps_ > 0 ? every_steps_ : steps_; }
  bool due() override;
  void write(const core::Snapshot& state) override;
  int written() const { return written_; }

 private:
  std::filesystem::path file_;
  Checkpoint base_;
  const SampleLog& log_;
  double every_s_;
  std::int64_t steps_, every_steps_;
  int stop_after_, written_ = 0;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace tapdecay::app
