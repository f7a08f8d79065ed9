#include "tapdecay/app/record.hpp"

#include <array>

namespace tapdecay::app {
namespace {

using io::attrs, io::json, io::column, io::csv;
using R = RunRecord;
using F = io::Field<RunRecord>;
constexpr unsigned all = attrs | json | column | csv;

// Order: the JSON summary's, then the rest.
const std::array kFields{
    F{"status", &R::status, all, "", "at_rest, not_at_rest or failed"},
    F{"n_particles", &R::n_particles, all, "", "N"},
    F{"restitution", &R::restitution, all, "", "eps, particle-particle"},
    F{"amplitude_over_d", &R::amplitude_over_d, all, "", "A/d as in the case (before the shift)"},
    F{"tau_r", &R::tau_r, all, "s", "rest time from the start of the tap (docs/model.md)"},
    F{"theory_tau_r", &R::theory_tau_r, attrs | json, "s",
      "Eq. 5 with Eq. 7, 12, 15 at the waveform's v_peak, beta = 1"},
    F{"theory_tau_r_printed", &R::theory_tau_r_printed, attrs | json, "s",
      "the same with the paper's printed equations (docs/model.md)"},
    F{"theory_tau_r_launch", &R::theory_tau_r_launch, attrs | json, "s",
      "the same with the measured launch speed"},
    F{"v_peak", &R::v_peak, all, "m/s", "peak base speed of the waveform"},
    F{"launch_velocity", &R::launch_velocity, all, "m/s",
      "centre-of-mass velocity when the bed left the base"},
    F{"e0", &R::e0, attrs | json | column, "J", "E0 = 1/2 N m v_peak^2"},
    F{"e_max", &R::e_max, attrs | json | column, "J", "largest E(t)"},
    F{"collisions_pp", &R::collisions_pp, all, "", "particle-particle contacts that opened"},
    F{"collisions_pw", &R::collisions_pw, all, "", "particle-wall contacts that opened"},
    F{"steps_taken", &R::steps_taken, all, "",
      "DEM: Verlet steps after the tap; continuum: CVODE steps"},
    F{"steps_plain", &R::steps_plain, all, "", "DEM: steps a plain stepper would take"},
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
    F{"end_time", &R::end_time, attrs, "s", "where the run stopped"},
    F{"contact_steps", &R::contact_steps, attrs | column, "",
      "DEM: steps with at least one active contact"},
    F{"relax_steps", &R::relax_steps, attrs, "", "relaxation steps (DEM) or CVODE steps"},
    F{"relaxed_height", &R::relaxed_height, attrs, "m", "relaxed column height", "bsr"},
    F{"energy_budget_residual", &R::energy_budget_residual, attrs, "",
      "max |E(t) - E(0) - W(t)|/E0 of Eq. 17 (NaN where not computed)", "bsr"},
    F{"mass_lost", &R::mass_lost, attrs, "", "largest fraction of the mass that left the grid",
      "bsr"},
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

}  // namespace tapdecay::app
