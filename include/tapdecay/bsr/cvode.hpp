// The one adaptor around SUNDIALS CVODE (Debian 12: SUNDIALS 6.4.1) used by the continuum (BSR)
// solver: it integrates y' = f(t, y), y in R^n, with the serial N_Vector and one of three methods:
//   bdf_band   CV_BDF, Newton, SUNBandMatrix(n, mu, ml) + SUNLinSol_Band, CVODE's internal banded
//              difference-quotient Jacobian (no user Jacobian);
//   bdf_gmres  CV_BDF, Newton, SUNLinSol_SPGMR with left preconditioning by CVODE's band
//              preconditioner CVBandPrecInit(mem, n, mu, ml) (difference quotients as well), or
//              by a user preconditioner (CvodeOptions::preconditioner, CVodeSetPreconditioner);
//   adams      CV_ADAMS with the fixed-point nonlinear solver (SUNNonlinSol_FixedPoint, no Anderson
//              acceleration), no linear solver: for non-stiff phases.
// A fourth value of the same choice (bsr.method), verlet, is not CVODE's: the continuum engine's
// fixed-step velocity-Verlet (bsr/verlet.hpp); a Cvode object refuses it.
//
// Ownership: a Cvode object owns everything it creates, one SUNContext per object, the serial
// vectors (state, absolute tolerances, constraints), the band matrix, the linear and nonlinear
// solvers and the CVODE memory, and frees them in reverse order in its destructor. Nothing is
// shared between objects and there is no global state, so distinct objects may be used from
// distinct threads; one object is not thread-safe. The object is movable (the CVODE memory keeps a
// pointer to a heap-allocated implementation, which does not move) and not copyable; a moved-from
// object may only be destroyed or assigned to (any other call throws std::logic_error).
//
// Errors: every SUNDIALS call is checked; a failure throws SolverError naming the function, CVODE's
// flag name, the time (CVODE's last successful t), CVODE's own message (its error handler is
// redirected into the object, so nothing is printed on stderr) and the reason the right-hand side
// recorded last, if any. A fatal rhs return (< 0) gives flag() == CV_RHSFUNC_FAIL for all methods:
// SUNDIALS 6.4's fixed-point solver (adams) reports it as a convergence failure, so after the first
// fatal return the adaptor refuses every further rhs call of that advance()/step() until CVODE
// gives up (CV_CONV_FAILURE, named in the message). An exception thrown by the rhs is caught at the
// C boundary, treated as a fatal return, and rethrown unchanged from advance()/step().
//
// Positivity (on y' = -y/(y + K), K = 1e-3, rtol 1e-6, atol 1e-12: tests/bsr/test_cvode.cpp):
// - constraints (1: >= 0) hold exactly on accepted BDF steps; Adams steps may sit at -1e-30 after
//   CVODE's projection; CV_NORMAL outputs are interpolants and undershoot by up to ~1e-13 unless
//   stop_at_output is set.
// - an rhs that returns 1 for any negative component, without constraints, stalls CVODE
//   (CV_REPTD_RHSFUNC_ERR): accepted steps may be negative at the atol level, and the predictor
//   tends to them as h -> 0. Pair the refusal with constraints, or refuse only below -atol.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr {

enum class Method { bdf_band, bdf_gmres, adams, verlet };

// What CVODE hands a user preconditioner's set-up (CVLsPrecSetupFn): P ~ I - gamma J at (t, y),
// fy = f(t, y), the current step h and CVODE's error weights (for difference-quotient increments);
// jok: the Jacobian saved at an earlier set-up may be reused.
struct PreconditionerSetup {
  double t = 0.0, gamma = 0.0, h = 0.0;
  std::span<const double> y, fy, ewt;
  bool jok = false;
};

// A user preconditioner for bdf_gmres (left preconditioning), replacing CVODE's band
// preconditioner: setup() builds P and sets jcur when it recomputed the Jacobian; solve() writes
// z = P^-1 r. Both return 0, > 0 (recoverable: CVODE retries) or < 0 (fatal).
struct UserPreconditioner {
  std::function<int(const PreconditionerSetup&, bool& jcur)> setup;
  std::function<int(std::span<const double> r, std::span<double> z)> solve;
};

// "bdf_band", "bdf_gmres", "adams", "verlet"; anything else throws std::invalid_argument.
Method parse_method(std::string_view name);
std::vector<std::string> method_names();  // the names parse_method() accepts
std::string to_string(Method method);

struct CvodeOptions {
  Method method = Method::bdf_band;
  double rtol = 1e-6, atol = 1e-10;
  std::vector<double> atol_vector;  // optional per-component absolute tolerances (replaces atol)
  long upper_band = 0, lower_band = 0;    // band of the Jacobian (bdf_band) / band preconditioner
                                          // (bdf_gmres); ignored by adams
  int max_order = 0;                      // 0: CVODE's default (5 for BDF, 12 for Adams)
  long max_steps = 100000;                // internal steps per advance() call
  double max_step = 0, initial_step = 0;  // 0: CVODE's choice
  // Optional, CVODE's convention per component: 0 none, 1 >= 0, 2 > 0, -1 <= 0, -2 < 0. CVODE
  // enforces them on each accepted step (a violating step is redone with a smaller step or, if the
  // violation is small, projected onto the constraint); outputs interpolated between steps are
  // not constrained and may undershoot by a fraction of atol (see stop_at_output).
  std::vector<double> constraints;
  // advance() sets CVODE's stop time to t_out, so that every output is a step result rather than
  // an interpolant: outputs then satisfy the constraints as accepted steps do. Costs a shortened
  // step per output. (Not part of the original API sketch.)
  bool stop_at_output = false;
  // Root finding (CVodeRootInit): root_count switching functions g(t, y), written into g; step()
  // and advance() then stop at the first zero crossing of any of them (at_root()).
  int root_count = 0;
  std::function<void(double t, std::span<const double> y, std::span<double> g)> roots;
  // bdf_gmres only: a user preconditioner instead of CVODE's band one (the bands are then unused).
  std::optional<UserPreconditioner> preconditioner;
};

// Counters since the last initialize() (CVODE resets them on CVodeReInit). Fields that do not apply
// to the method (linear solver counters for adams, preconditioner counters for bdf_band) are 0.
struct CvodeStats {
  long steps = 0;
  long rhs_evals = 0;  // by the integrator itself, without those for the Jacobian/preconditioner
  long jac_evals = 0;  // banded DQ Jacobians (bdf_band)
  long nonlinear_iters = 0;
  long nonlinear_conv_fails = 0;  // failed nonlinear solves (CVodeGetNumNonlinSolvConvFails)
  long linear_iters = 0;          // GMRES iterations (bdf_gmres)
  long linear_conv_fails = 0;
  long error_test_fails = 0;
  long prec_evals = 0;  // band preconditioner set-ups (bdf_gmres)
  long prec_solves = 0;
  long rhs_evals_for_jacobian =
      0;                      // DQ Jacobian / Jacobian-vector and band-preconditioner rhs calls
  long step_solve_fails = 0;  // steps redone after a failed nonlinear solve, a recoverable
                              // rhs error included (CVodeGetNumStepSolveFails)
  long rhs_recoverable_fails = 0;  // times the rhs returned > 0 (counted by the adaptor)
  double last_step = 0, current_step = 0, current_time = 0;
  int last_order = 0;
};

// Right-hand side: return 0 on success, > 0 for a recoverable error (CVODE retries with a smaller
// step: how positivity violations are handled, never by clipping the state), < 0 for a fatal one.
// y and ydot have n components and view CVODE's own vectors: valid during the call only, and ydot
// must be written in full. Called from the thread that called advance()/step().
using Rhs = std::function<int(double t, std::span<const double> y, std::span<double> ydot)>;

// A SUNDIALS call failed. A SimulationError, hence a std::runtime_error.
class SolverError : public SimulationError {
 public:
  SolverError(const std::string& message, int flag) : SimulationError(message), flag_(flag) {}
  // The flag the failing SUNDIALS function returned (CV_*, CVLS_* or SUNLS_* convention; -1 for a
  // constructor that returned NULL).
  int flag() const { return flag_; }

 private:
  int flag_;
};

class Cvode {
 public:
  // Creates the context, vectors, matrix and solvers; validates the option sizes and bands
  // (std::invalid_argument). CVODE itself is initialised by initialize().
  Cvode(std::size_t n, Rhs rhs, CvodeOptions options);
  ~Cvode();
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;
  Cvode(Cvode&&) noexcept;
  Cvode& operator=(Cvode&&) noexcept;

  std::size_t size() const;

  // CVodeInit (and all options, tolerances and solvers) the first time, CVodeReInit after: the
  // second run then reproduces a fresh object's. Resets the statistics.
  void initialize(double t0, std::span<const double> y0);

  // Integrates to t_out (CV_NORMAL: CVODE may step past t_out and interpolates); returns the time
  // reached, t_out on success. t_out equal to the current time returns the current state.
  double advance(double t_out, std::span<double> y_out);

  // One internal step (CV_ONE_STEP) that does not pass t_limit (CVodeSetStopTime); returns the time
  // reached, which is t_limit when the step landed on it. t_limit equal to the current time returns
  // the current state without stepping.
  double step(double t_limit, std::span<double> y_out);

  CvodeStats stats() const;

  // The last advance()/step() stopped at a zero of a switching function (CV_ROOT_RETURN).
  bool at_root() const;

  // After advance()/step() threw: the state component with the largest weighted local error
  // estimate of CVODE's last attempted step (also named in the message), -1 if none.
  long worst_component() const;

  // For the rhs: records why it is about to fail; the reason goes into the SolverError message of
  // the current advance()/step() call. Cleared at the start of each call.
  void set_rhs_failure_reason(std::string why);

  const CvodeOptions& options() const;

  // The time CVODE last returned (t0 after initialize()).
  double time() const;

  // The size of the last internal step, and the state at t inside it, [time() - last_step(),
  // time()], from the step's own interpolating polynomial (CVodeGetDky): for quadratures along
  // the solution that do not perturb the step sequence. Throws SolverError outside the step.
  double last_step() const;
  void interpolate(double t, std::span<double> y) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Impl& impl() const;
};

}  // namespace tapdecay::bsr
