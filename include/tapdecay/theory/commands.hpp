// The theory's faces for the command line and for postprocess/: the predictions of a case as JSON
// (`tapdecay theory --json`), the one Eq. 5 fitter on a CSV table (`tapdecay fit`) and a
// line-by-line evaluator of the formulas (`tapdecay theory --eval`), so that no equation is
// written again in Python.
#pragma once

#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "tapdecay/theory/theory.hpp"

namespace tapdecay::theory {

// What `tapdecay theory` predicts for: a case's tap, material and N list.
struct TheoryQuery {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string waveform;                       // tap.waveform
  double frequency = kNaN, amplitude = kNaN;  // f [Hz], A [m]
  Tap tap{kNaN};                              // v_peak from the waveform (tap_of)
  double diameter = kNaN;                     // d [m]
  double restitution = kNaN, threshold = kNaN;
  double launch_velocity = kNaN;   // v0 of the launch-corrected column [m/s]
  double friction = kNaN;          // mu of Sec. IV C 1
  double wall_restitution = kNaN;  // eps_pw of Eq. 22
  double width = kNaN;             // lateral size L of Eq. 26 [m]
  double packing_fraction = kNaN;  // <eta> of Eq. 26; NaN: Eq. 22 and 26 left out (null)
  std::vector<int> n;              // particle numbers
};

// The predictions as one JSON object (keys documented in docs/model.md): v_peak; gamma, n_r and
// alpha self-consistent, printed and launch-corrected (Eq. 7, 11/12, 15); tau_r for every N (Eq.
// 5); f(mu) and eps f(mu) (Sec. IV C 1); Z_pw/Z_pp and eps~ (Eq. 26, 22). Non-finite numbers are
// null. eps = 1 gives infinite rest times (null).
std::string predictions_json(const TheoryQuery& q);

// Reads requests "NAME ARG ..." one a line from in and writes one number a line to out ("nan"
// where an argument is out of range, "error: ..." for an unknown name or a wrong argument count),
// flushing after each line. Names and arguments (SI units):
//   alpha EPS V0 G N_R                       Eq. 15
//   rest_collisions EPS THRESHOLD RATIO      Eq. 11 (self-consistent, RATIO = E_launch/E0)
//   rest_collisions_printed EPS THRESHOLD    Eq. 12
//   gamma_launch V0 G                        Eq. 7 / 9: 2 v0 / g
//   rest_time_model N ALPHA BETA GAMMA       Eq. 5
//   column_height N L1 L2 D                  Eq. 18
//   friction_factor MU K1 K2                 Sec. IV C 1
//   wall_collision_ratio D L ETA             Eq. 26
//   restitution_with_walls EPS_PP EPS_PW R   Eq. 22
// Returns the number of lines answered.
long evaluate_lines(std::istream& in, std::ostream& out);

// Eq. 5 fitted (fit_rest_time) to each set of a CSV table with a header naming the columns n, tau
// and optionally sigma (absolute errors or relative weights) and set (an integer label; one set
// when absent). Returns a JSON list, one object per set in order of first appearance: set, points,
// alpha, beta, gamma, alpha_err, beta_err, gamma_err, chi2, dof, reduced_chi2, converged, message
// (null numbers where the fit failed). absolute_sigma: errors from (J^T W J)^-1 unscaled; else
// scaled by chi2/dof as scipy's curve_fit does by default. Throws std::invalid_argument for a
// malformed table.
std::string fit_rest_time_table(std::istream& csv, bool absolute_sigma);

}  // namespace tapdecay::theory
