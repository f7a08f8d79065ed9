#include "tapdecay/app/record.hpp"

#include <array>

#include "tapdecay/app/sweep.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::app {
namespace {

using io::attrs, io::json, io::column, io::csv;
using R = RunRecord;
using F = io::Field<RunRecord>;
constexpr unsigned all = attrs | json | column | csv;

// Order: the JSON summary's, then the rest.
const std::array kFields{
    F{"status", &R::status, all, "",
      "at_rest, not_at_rest, failed, or a guard's: unstable (DEM energy), budget_exceeded (Eq. "
      "17)"},
    F{"n_particles", &R::n_particles, all, "", "N"},
    F{"restitution", &R::restitution, all, "", "eps, particle-particle"},
    F{"amplitude_over_d", &R::amplitude_over_d, all, "", "A/d as in the case (before the shift)"},
    F{"tau_r", &R::tau_r, all, "s",
      "rest time: the first time E(t) <= threshold E0 after E exceeded it (docs/model.md); NaN if "
      "not at rest"},
    F{"theory_tau_r", &R::theory_tau_r, attrs | json, "s",
      "Eq. 5 with beta = 1, self-consistent alpha and gamma, launch at the waveform's v_peak (what "
      "the paper's theory intends)"},
    F{"theory_tau_r_printed", &R::theory_tau_r_printed, attrs | json, "s",
      "the same with the formulas as printed (Eq. 12 without the factor 2, gamma of Eq. 21; "
      "docs/model.md)"},
    F{"theory_tau_r_launch", &R::theory_tau_r_launch, attrs | json, "s",
      "the self-consistent theory with the measured launch speed in place of v_peak"},
    F{"v_peak", &R::v_peak, all, "m/s", "peak base speed of the waveform"},
    F{"launch_velocity", &R::launch_velocity, all, "m/s",
      "centre-of-mass velocity when the bed last leaves the base during the tap (after the tap: "
      "the first separation)"},
    F{"e0", &R::e0, attrs | json | column, "J", "E0 = 1/2 N m v_peak^2"},
    F{"e_max", &R::e_max, attrs | json | column, "J", "largest E(t)"},
    F{"collisions_pp", &R::collisions_pp, all, "", "particle-particle contacts that opened"},
    F{"collisions_pw", &R::collisions_pw, all, "", "particle-wall contacts that opened"},
    F{"steps_taken", &R::steps_taken, all, "",
      "DEM: velocity-Verlet steps after the tap (jumped-over free flights are not steps); "
      "continuum: CVODE steps"},
    F{"steps_plain", &R::steps_plain, all, "",
      "DEM: steps a plain stepper takes to the same time; continuum: 0"},
    F{"wall_time_s", &R::wall_time_s, all, "s", "wall-clock time of the run"},
    F{"engine", &R::engine, attrs, "", "dem or bsr"},
    F{"message", &R::message, column | csv, "", "the diagnostic of a failed run"},
    F{"wall_restitution", &R::wall_restitution, attrs, "", "eps_w, particle-base"},
    F{"amplitude", &R::amplitude, attrs, "m", "A with the ensemble shift applied"},
    F{"frequency", &R::frequency, attrs | column, "Hz", "f"},
    F{"diameter", &R::diameter, attrs | column, "m", "d"},
    F{"mass", &R::mass, attrs, "kg", "m, one particle"},
    F{"gravity", &R::gravity, attrs | column, "m/s^2", "g"},
    F{"contact_time", &R::contact_time, attrs, "s", "t_c"},
    F{"dt", &R::dt, attrs, "s", "DEM time step; NaN for the continuum"},
    F{"threshold", &R::threshold, attrs | column, "", "E_r/E0"},
    F{"t_e_max", &R::t_e_max, attrs, "s", "time of E_max"},
    F{"launch_time", &R::launch_time, attrs, "s", "time of the launch"},
    F{"e_max_over_e0", &R::e_max_over_e0, csv, "", "E_max/E0"},
    F{"end_time", &R::end_time, attrs, "s",
      "simulated time where the run stopped: at rest or at protocol.max_time"},
    F{"contact_steps", &R::contact_steps, attrs | column, "",
      "DEM: steps with at least one active contact"},
    F{"relax_steps", &R::relax_steps, attrs, "", "relaxation steps (DEM) or CVODE steps"},
    F{"relaxed_height", &R::relaxed_height, attrs, "m",
      "the relaxed column: top node - bottom node + one close-packed spacing, or the extent of the "
      "Eulerian material",
      "bsr"},
    F{"energy_budget_residual", &R::energy_budget_residual, attrs, "",
      "max over the tap of |E(t) - E(0) - W(t)|/E0, W the work of the non-conservative forces (Eq. "
      "17, docs/bsr.md); NaN on the Eulerian grid with the mirror base",
      "bsr"},
    F{"mass_lost", &R::mass_lost, attrs, "",
      "the largest fraction of the mass that left the Eulerian grid through its top", "bsr"},
    F{"cvode_steps", &R::cvode_steps, attrs, "", "CVODE steps of the tap", "bsr"},
    F{"cvode_rhs_evals", &R::cvode_rhs_evals, attrs, "", "right-hand side evaluations", "bsr"},
    F{"cvode_jac_evals", &R::cvode_jac_evals, attrs, "", "Jacobian evaluations", "bsr"},
    F{"cvode_nonlinear_iters", &R::cvode_nonlinear_iters, attrs, "", "nonlinear iterations", "bsr"},
    F{"cvode_linear_iters", &R::cvode_linear_iters, attrs, "", "linear iterations", "bsr"},
    F{"cvode_error_test_fails", &R::cvode_error_test_fails, attrs, "", "error test failures",
      "bsr"},
};

}  // namespace

std::span<const io::Field<RunRecord>> run_record_fields() {
  return kFields;
}

std::vector<std::string_view> output_table_names() {
  return {"run", "points", "fits"};
}

std::string output_schema_markdown(std::string_view table) {
  if (table == "run") return io::markdown_table(run_record_fields());
  if (table == "points") return io::markdown_table(sweep_point_fields());
  if (table == "fits") return io::markdown_table(sweep_fit_fields());
  throw InputError(
      {"schema --output: unknown table '" + std::string(table) + "'; allowed: run, points, fits"});
}

std::string output_schema_python() {
  return "\"\"\"The fields of tapdecay's output records (generated by `tapdecay schema --python`: "
         "do not\n"
         "edit; docs/output.md describes them). Each entry: (name, type, unit, outputs, "
         "engine).\"\"\"\n\n" +
         io::python_fields("RUN_RECORD", run_record_fields()) + "\n" +
         io::python_fields("SWEEP_POINTS", sweep_point_fields()) + "\n" +
         io::python_fields("SWEEP_FITS", sweep_fit_fields());
}

}  // namespace tapdecay::app
