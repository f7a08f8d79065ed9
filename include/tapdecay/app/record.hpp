// The record of one run, described as data: every field once, with its type, unit, meaning and
// the outputs it appears in (a run file's /summary, the JSON summary, a sweep's /runs table and
// runs.csv). docs/output.md's field table and postprocess/tdschema.py are generated from it
// (`tapdecay schema --output`), and a test fails when either is stale.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/io/table.hpp"

namespace tapdecay::app {

// The scalar outcome of one run.
struct RunRecord {
  std::string engine = "dem";  // scene.engine
  std::string status;  // "at_rest", "not_at_rest", "failed", "unstable" or "budget_exceeded"
  std::string message;  // the diagnostic of a failed run or of a guard that stopped it
  std::int64_t n_particles = 0;
  double restitution = 0, wall_restitution = 0, amplitude_over_d = 0, amplitude = 0, frequency = 0,
         diameter = 0, mass = 0, gravity = 0, contact_time = 0, dt = 0, threshold = 0, v_peak = 0;
  double tau_r = 0, e0 = 0, e_max = 0, t_e_max = 0, launch_velocity = 0, launch_time = 0;
  double e_max_over_e0 = std::numeric_limits<double>::quiet_NaN();
  std::int64_t collisions_pp = 0, collisions_pw = 0, steps_taken = 0, steps_plain = 0,
               contact_steps = 0, relax_steps = 0;
  double wall_time_s = 0;
  double end_time = 0;  // s: where the run stopped (tau_r's search ended)
  double theory_tau_r = 0, theory_tau_r_printed = 0, theory_tau_r_launch = 0;
  // The continuum engine only.
  double relaxed_height = 0;
  double energy_budget_residual = std::numeric_limits<double>::quiet_NaN();
  double mass_lost = 0;
  std::int64_t cvode_steps = 0, cvode_rhs_evals = 0, cvode_jac_evals = 0, cvode_nonlinear_iters = 0,
               cvode_linear_iters = 0, cvode_error_test_fails = 0;
};

// The fields in the order they are written.
std::span<const io::Field<RunRecord>> run_record_fields();

// The generated descriptions: a Markdown table of "run", "points" or "fits" (docs/output.md), and
// the Python module postprocess/tdschema.py (`tapdecay schema --output NAME`, `--python`).
std::vector<std::string_view> output_table_names();
std::string output_schema_markdown(std::string_view table);
std::string output_schema_python();

}  // namespace tapdecay::app
