// One run of a case: the engine, the theory beside it, the HDF5 run file and the summary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/engine.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::app {

// The scalar outcome of one run: what /summary of a run file holds and what a sweep table row
// holds.
struct RunRecord {
  std::string engine = "dem";  // scene.engine
  std::string status;          // "at_rest", "not_at_rest" or "failed"
  std::string message;         // the diagnostic of a failed run
  int n_particles = 0;
  double restitution = 0, wall_restitution = 0, amplitude_over_d = 0, amplitude = 0, frequency = 0,
         diameter = 0, mass = 0, gravity = 0, contact_time = 0, dt = 0, threshold = 0, v_peak = 0;
  double tau_r = 0, e0 = 0, e_max = 0, t_e_max = 0, launch_velocity = 0, launch_time = 0;
  std::int64_t collisions_pp = 0, collisions_pw = 0, steps_taken = 0, steps_plain = 0,
               contact_steps = 0, relax_steps = 0;
  double wall_time_s = 0;
  double end_time =
      0;  // s: where the run stopped (tau_r's search ended), protocol.max_time or less
  double theory_tau_r = 0, theory_tau_r_printed = 0, theory_tau_r_launch = 0;
  // The continuum engine only: relaxed column height and CVODE's counters for the tap.
  double relaxed_height = 0;
  // Eq. 17: max |E(t) - E(0) - W(t)| / E0 along the tap (NaN where not computed: Eulerian grid with
  // the mirror base), and the largest fraction of the mass that left an Eulerian grid.
  double energy_budget_residual = std::numeric_limits<double>::quiet_NaN();
  double mass_lost = 0;
  std::int64_t cvode_steps = 0, cvode_rhs_evals = 0, cvode_jac_evals = 0, cvode_nonlinear_iters = 0,
               cvode_linear_iters = 0, cvode_error_test_fails = 0;
};

// Checks a case before it runs (the engine's own cross-checks) and returns its warnings.
std::vector<std::string> validate_case(const core::Case& c);

struct RunOptions {
  std::filesystem::path file;         // run file to write; empty: no file
  dem::Observer* progress = nullptr;  // forwarded progress reports
};

// Runs the case (without its sweep section). Writes the run file atomically: to FILE.part, renamed
// when complete. Throws InputError for a bad case and SimulationError for a run that cannot proceed
// (no file is left behind then).
RunRecord run_case(const core::Case& c, const RunOptions& options);

// The run file's path for a case: output.directory/output.name.h5 (name from the case file if
// empty).
std::filesystem::path run_file_path(const core::Case& c);
std::string run_name(const core::Case& c);

// Reads /summary of an existing run file; throws if the file is not a complete run file.
RunRecord read_run_record(const std::filesystem::path& file);
std::string read_case_text(const std::filesystem::path& file);

void write_summary_json(const std::filesystem::path& file, const RunRecord& r);
std::string format_summary(const RunRecord& r);  // a few lines for the terminal

}  // namespace tapdecay::app
