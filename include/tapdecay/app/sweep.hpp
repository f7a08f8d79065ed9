// Sweeps: every point of the case's [sweep.vary] product, each run sweep.ensemble times, in
// parallel; one results table (HDF5 and CSV); points already done are read back, not rerun; a
// failing point is reported and does not stop the others. When scene.n_particles is swept, Eq. 5 is
// fitted per data set. A sweep can also run as shards on several machines (--shard I/N) and be
// merged (app/shard.hpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/io/table.hpp"

namespace tapdecay::io {
class FolderLock;
}

namespace tapdecay::app {

struct ShardAssignment;  // app/shard.hpp

// One of `count` shards of a sweep (`--shard index/count`, index 1..count); count 0: the whole
// sweep (app/shard.hpp).
struct Shard {
  std::size_t index = 0, count = 0;
};

struct SweepOptions {
  int jobs = 0;        // 0: the case's sweep.jobs, then all cores
  bool quiet = false;  // no line per run
  bool force = false;  // rerun points already done
  bool wait = false;   // the folder is locked by another sweep: wait for it (else refuse)
  // Each running point checkpoints every this many seconds of wall time (0: never); a point with
  // a checkpoint of its case resumes from it (app/checkpoint.hpp).
  double checkpoint_every = 0.0;
  // Run only this shard's runs and write its manifest, not the tables (app/shard.hpp).
  Shard shard{};
};

struct SweepRunRow {
  std::size_t point = 0, member = 0;
  std::vector<core::Value> swept;  // the point's value of each axis
  std::filesystem::path file;      // relative to the sweep folder
  RunRecord record;
  bool reused = false;
};

struct SweepPointRow {
  std::int64_t point = 0, set = 0;
  std::vector<core::Value> swept;
  std::int64_t n_members = 0, n_at_rest = 0;
  double n_particles = 0, restitution = 0, amplitude_over_d = 0, frequency = 0, diameter = 0,
         gravity = 0, threshold = 0, v_peak = 0;
  double tau_r_mean = 0, tau_r_std = 0, tau_r_sem = 0;
  double launch_velocity_mean = 0, launch_velocity_std = 0, e_max_over_e0_mean = 0;
  double theory_alpha = 0, theory_gamma = 0, theory_tau_r = 0, theory_tau_r_printed = 0;
  double theory_alpha_launch = 0, theory_gamma_launch = 0, theory_tau_r_launch = 0;
};

struct SweepFitRow {
  std::int64_t set = 0;
  std::string label;
  double restitution = 0, amplitude_over_d = 0;
  double alpha = 0, alpha_err = 0, beta = 0, beta_err = 0, gamma = 0, gamma_err = 0;
  double reduced_chi2 = 0;
  std::int64_t n_points = 0;
  std::int64_t converged = 0;  // 1: the Eq. 5 fit converged
  // Eq. 5 with gamma held at the theory's value (Eq. 7: launch at v_peak) and at the
  // launch-corrected 2 v_launch/g, alpha and beta free: how the paper's model fixes gamma.
  double gamma_theory = 0, beta_gamma_theory = 0, beta_gamma_theory_err = 0;
  double gamma_launch = 0, beta_gamma_launch = 0, beta_gamma_launch_err = 0;
};

struct SweepFits {
  std::vector<SweepFitRow> sets;
  double beta_mean = 0, beta_sem = 0, beta_joint = 0, beta_joint_err = 0;
  double beta_gamma_theory_mean = 0, beta_gamma_theory_sem = 0;
  double beta_gamma_launch_mean = 0, beta_gamma_launch_sem = 0;
  bool valid = false;
};

struct SweepResult {
  std::filesystem::path folder;
  std::vector<std::string> keys;
  std::vector<SweepRunRow> runs;
  std::vector<SweepPointRow> points;
  SweepFits fits;
  std::size_t ran = 0, reused = 0, failed = 0;
  double wall_time_s = 0;
};

// The folder of a sweep: output.directory/output.name.
std::filesystem::path sweep_folder(const core::Case& c);

// A shard's result: `runs` holds its runs only, and no points or fits.
SweepResult run_sweep(const core::Case& c, const SweepOptions& options);

// Every run of the sweep, point-major (first axis slowest, then the members): its row (point,
// member, swept values, file; no record yet) and its case, not yet prepared.
struct SweepPlan {
  std::vector<std::string> keys;
  std::vector<SweepRunRow> rows;
  std::vector<core::Case> cases;
};
SweepPlan plan_sweep(const core::Case& c);

// The record of a complete run file of this case (its case_hash), as a sweep reuses it (a run a
// guard stopped reads as failed); empty for a missing, unreadable or foreign file.
std::optional<RunRecord> reusable_record(const std::filesystem::path& file,
                                         const std::string& hash);

// From res.runs (every run of the sweep, in plan order, each with its record): the points, the fits
// and the tables in res.folder (results.h5, results.csv, runs.csv). What `tapdecay sweep` ends with
// and `tapdecay merge` writes from the shards' run files.
void finish_sweep(const core::Case& c, SweepResult& res);

// The sweep's folder, created and locked for this process (a second sweep or a merge into it
// refuses, or waits with `wait`); the part files of writers that died in it are removed. The shards
// of a sweep share the lock (each runs other runs) and each removes only its own stale parts.
std::unique_ptr<io::FolderLock> lock_sweep_folder(const std::filesystem::path& folder, bool wait,
                                                  const ShardAssignment* shard = nullptr);

// A hash (16 hex digits) of what decides a sweep's runs: the case_hash of its base case and the
// sweep's axes, ensemble and perturbation (not sweep.jobs, not where the folder lies).
std::string sweep_hash(const core::Case& c);

// Aggregation and fits from run rows (also used on tables read back).
std::vector<SweepPointRow> aggregate_points(const std::vector<std::string>& keys,
                                            const std::vector<SweepRunRow>& runs);
SweepFits fit_points(const std::vector<std::string>& keys,
                     const std::vector<SweepPointRow>& points);
std::string format_fits(const SweepFits& fits);

// The columns of the /points and /fits tables (and results.csv), described as data like the run
// record (record.hpp); the swept keys' columns come first.
std::span<const io::Field<SweepPointRow>> sweep_point_fields();
std::span<const io::Field<SweepFitRow>> sweep_fit_fields();

}  // namespace tapdecay::app
