#include "tapdecay/bsr/cvode.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_bandpre.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_iterative.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace tapdecay::bsr {

Method parse_method(std::string_view name) {
  if (name == "bdf_band") return Method::bdf_band;
  if (name == "bdf_gmres") return Method::bdf_gmres;
  if (name == "adams") return Method::adams;
  if (name == "verlet") return Method::verlet;
  throw std::invalid_argument("unknown CVODE method '" + std::string(name) +
                              "' (expected bdf_band, bdf_gmres, adams or verlet)");
}

std::vector<std::string> method_names() {
  return {"bdf_band", "bdf_gmres", "adams", "verlet"};
}

std::string to_string(Method method) {
  switch (method) {
    case Method::bdf_band:
      return "bdf_band";
    case Method::bdf_gmres:
      return "bdf_gmres";
    case Method::adams:
      return "adams";
    case Method::verlet:
      return "verlet";
  }
  return "unknown";
}

namespace {

// Owning handles, one deleter per SUNDIALS object kind.
struct ContextFree {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorFree {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixFree {
  void operator()(SUNMatrix a) const { SUNMatDestroy(a); }
};
struct LinSolFree {
  void operator()(SUNLinearSolver ls) const { SUNLinSolFree(ls); }
};
struct NonlinSolFree {
  void operator()(SUNNonlinearSolver nls) const { SUNNonlinSolFree(nls); }
};
struct CvodeFree {
  void operator()(void* mem) const { CVodeFree(&mem); }
};

using ContextHandle = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextFree>;
using VectorHandle = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorFree>;
using MatrixHandle = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixFree>;
using LinSolHandle = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinSolFree>;
using NonlinSolHandle = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinSolFree>;
using CvodeHandle = std::unique_ptr<void, CvodeFree>;

// Which family of return codes a function uses, for the flag name.
enum class FlagKind { cvode, cvls, other };

std::string flag_name(int flag, FlagKind kind) {
  // CVodeGet*ReturnFlagName return a malloc'ed string that the caller frees.
  char* name = nullptr;
  if (kind == FlagKind::cvode) name = CVodeGetReturnFlagName(flag);
  if (kind == FlagKind::cvls) name = CVodeGetLinReturnFlagName(flag);
  if (name == nullptr) return "flag " + std::to_string(flag);
  std::string result(name);
  std::free(name);
  return result;
}

double* vec_data(N_Vector v) {
  return N_VGetArrayPointer(v);
}

}  // namespace

struct Cvode::Impl {
  std::size_t n;
  Rhs rhs;
  CvodeOptions opt;

  // Declaration order is construction order; destruction runs in reverse, so the CVODE memory
  // goes first and the context last.
  ContextHandle ctx;
  VectorHandle y;  // initial state, then CVODE's output vector
  VectorHandle abstol;
  VectorHandle constraints;
  VectorHandle scratch;  // interpolate()'s output
  VectorHandle weights;  // the user preconditioner's error weights
  MatrixHandle matrix;
  LinSolHandle linsol;
  NonlinSolHandle nonlinsol;
  CvodeHandle mem;

  bool initialized = false;  // CVodeInit has run
  bool configured = false;   // options, tolerances and solvers attached (retried if they failed)
  bool rhs_fatal = false;    // the rhs returned < 0 (or threw) during the current call
  bool stop_time_pending = false;  // a stop time was set that CVODE has not reached (and cleared)
  bool at_root = false;            // the last call returned CV_ROOT_RETURN
  double t_current = 0.0;
  long rhs_recoverable = 0;
  long worst_component = -1;  // find_worst_component()

  // Diagnostics of the current call.
  std::string rhs_reason;
  std::string cvode_message;
  std::exception_ptr rhs_exception;

  Impl(std::size_t size, Rhs f, CvodeOptions options)
      : n(size), rhs(std::move(f)), opt(std::move(options)) {}

  sunindextype length() const { return static_cast<sunindextype>(n); }

  void begin_call() {
    worst_component = -1;
    at_root = false;
    rhs_fatal = false;
    rhs_reason.clear();
    cvode_message.clear();
    rhs_exception = nullptr;
  }

  [[noreturn]] void fail(const char* function, int flag, FlagKind kind, bool with_time, double t) {
    if (rhs_exception) {
      std::exception_ptr e = std::exchange(rhs_exception, nullptr);
      std::rethrow_exception(e);
    }
    std::ostringstream msg;
    msg.precision(17);
    msg << "CVODE (" << to_string(opt.method) << ", n = " << n << "): " << function
        << " failed with " << flag_name(flag, kind);
    if (with_time) msg << " at t = " << t;
    if (!cvode_message.empty()) msg << ": " << cvode_message;
    if (rhs_fatal && flag != CV_RHSFUNC_FAIL) {
      msg << " (after a fatal right-hand side error, reported as CV_RHSFUNC_FAIL)";
    }
    if (!rhs_reason.empty()) msg << "; right-hand side: " << rhs_reason;
    if (worst_component >= 0) msg << "; largest local error in component " << worst_component;
    throw SolverError(msg.str(), rhs_fatal ? CV_RHSFUNC_FAIL : flag);
  }

  void check(int flag, const char* function, FlagKind kind = FlagKind::cvode) {
    if (flag < 0) fail(function, flag, kind, false, 0.0);
  }

  template <class T>
  T* check_ptr(T* p, const char* function) {
    if (p == nullptr) {
      std::ostringstream msg;
      msg << "CVODE (" << to_string(opt.method) << ", n = " << n << "): " << function
          << " returned NULL";
      if (!cvode_message.empty()) msg << ": " << cvode_message;
      throw SolverError(msg.str(), -1);
    }
    return p;
  }

  VectorHandle new_vector(std::span<const double> values) {
    VectorHandle v(check_ptr(N_VNew_Serial(length(), ctx.get()), "N_VNew_Serial"));
    std::copy(values.begin(), values.end(), vec_data(v.get()));
    return v;
  }

  static int rhs_trampoline(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    // Once fatal, fatal for the rest of the call: SUNNonlinSol_FixedPoint (adams) turns a negative
    // return into a recoverable convergence failure, after which CVODE would retry with smaller
    // steps; refusing every retry ends the call after CVODE's 10 convergence failures.
    if (self->rhs_fatal) return -1;
    try {
      const int r = self->rhs(t, std::span<const double>(vec_data(y), self->n),
                              std::span<double>(vec_data(ydot), self->n));
      if (r > 0) ++self->rhs_recoverable;
      if (r < 0) self->rhs_fatal = true;
      return r;
    } catch (...) {
      self->rhs_exception = std::current_exception();
      self->rhs_fatal = true;
      return -1;
    }
  }

  static int root_trampoline(sunrealtype t, N_Vector y, sunrealtype* g, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    try {
      self->opt.roots(t, std::span<const double>(vec_data(y), self->n),
                      std::span<double>(g, static_cast<std::size_t>(self->opt.root_count)));
      return 0;
    } catch (...) {
      self->rhs_exception = std::current_exception();
      return -1;
    }
  }

  // The user preconditioner (CvodeOptions::preconditioner); exceptions as in rhs_trampoline.
  static int psetup_trampoline(sunrealtype t, N_Vector yv, N_Vector fy, sunbooleantype jok,
                               sunbooleantype* jcur, sunrealtype gamma, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    try {
      if (!self->weights) self->weights.reset(N_VClone(self->y.get()));
      if (!self->weights || CVodeGetErrWeights(self->mem.get(), self->weights.get()) != CV_SUCCESS)
        return -1;
      sunrealtype h = 0.0;
      CVodeGetCurrentStep(self->mem.get(), &h);
      PreconditionerSetup call;
      call.t = t, call.gamma = gamma, call.h = h, call.jok = jok != 0;
      call.y = std::span<const double>(vec_data(yv), self->n);
      call.fy = std::span<const double>(vec_data(fy), self->n);
      call.ewt = std::span<const double>(vec_data(self->weights.get()), self->n);
      bool recomputed = false;
      const int r = self->opt.preconditioner->setup(call, recomputed);
      *jcur = recomputed ? SUNTRUE : SUNFALSE;
      return r;
    } catch (...) {
      self->rhs_exception = std::current_exception();
      self->rhs_fatal = true;
      return -1;
    }
  }
  static int psolve_trampoline(sunrealtype, N_Vector, N_Vector, N_Vector r, N_Vector z, sunrealtype,
                               sunrealtype, int, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    try {
      return self->opt.preconditioner->solve(std::span<const double>(vec_data(r), self->n),
                                             std::span<double>(vec_data(z), self->n));
    } catch (...) {
      self->rhs_exception = std::current_exception();
      self->rhs_fatal = true;
      return -1;
    }
  }

  static void error_handler(int error_code, const char* module, const char* function, char* msg,
                            void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    try {
      std::string text = std::string("[") + (module ? module : "?") + " " +
                         (function ? function : "?") + "] " + (msg ? msg : "");
      if (error_code == CV_WARNING) text = "warning " + text;
      self->cvode_message = std::move(text);
    } catch (...) {
      // Out of memory while formatting: keep whatever was there.
    }
  }

  // Everything that needs CVodeInit to have run.
  void configure() {
    void* m = mem.get();
    if (opt.atol_vector.empty()) {
      check(CVodeSStolerances(m, opt.rtol, opt.atol), "CVodeSStolerances");
    } else {
      check(CVodeSVtolerances(m, opt.rtol, abstol.get()), "CVodeSVtolerances");
    }
    check(CVodeSetMaxNumSteps(m, opt.max_steps), "CVodeSetMaxNumSteps");
    if (opt.max_order > 0) check(CVodeSetMaxOrd(m, opt.max_order), "CVodeSetMaxOrd");
    if (opt.max_step > 0) check(CVodeSetMaxStep(m, opt.max_step), "CVodeSetMaxStep");
    if (opt.initial_step != 0) check(CVodeSetInitStep(m, opt.initial_step), "CVodeSetInitStep");
    if (constraints) check(CVodeSetConstraints(m, constraints.get()), "CVodeSetConstraints");
    if (opt.root_count > 0) {
      check(CVodeRootInit(m, opt.root_count, &Impl::root_trampoline), "CVodeRootInit");
      check(CVodeSetNoInactiveRootWarn(m), "CVodeSetNoInactiveRootWarn");
    }
    switch (opt.method) {
      case Method::bdf_band:
        check(CVodeSetLinearSolver(m, linsol.get(), matrix.get()), "CVodeSetLinearSolver",
              FlagKind::cvls);
        break;
      case Method::bdf_gmres:
        check(CVodeSetLinearSolver(m, linsol.get(), nullptr), "CVodeSetLinearSolver",
              FlagKind::cvls);
        if (opt.preconditioner)
          check(CVodeSetPreconditioner(m, &Impl::psetup_trampoline, &Impl::psolve_trampoline),
                "CVodeSetPreconditioner", FlagKind::cvls);
        else
          check(CVBandPrecInit(m, length(), opt.upper_band, opt.lower_band), "CVBandPrecInit",
                FlagKind::cvls);
        break;
      case Method::adams:
        check(CVodeSetNonlinearSolver(m, nonlinsol.get()), "CVodeSetNonlinearSolver");
        break;
      case Method::verlet:
        break;  // refused by the constructor
    }
  }

  // After a failed CVode call: the component with the largest weighted local error estimate of
  // the last attempted step (CVodeGetEstLocalErrors x CVodeGetErrWeights), -1 if CVODE has none.
  void find_worst_component() {
    worst_component = -1;
    N_Vector ele = N_VClone(y.get()), w = N_VClone(y.get());
    if (ele && w && CVodeGetEstLocalErrors(mem.get(), ele) == CV_SUCCESS &&
        CVodeGetErrWeights(mem.get(), w) == CV_SUCCESS) {
      double largest = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double e = std::abs(vec_data(ele)[i] * vec_data(w)[i]);
        if (e > largest) largest = e, worst_component = static_cast<long>(i);
      }
    }
    if (ele) N_VDestroy(ele);
    if (w) N_VDestroy(w);
  }

  // Makes sure a stop time set by an earlier step() cannot stop this advance() (SUNDIALS 6.4 has
  // no CVodeClearStopTime): moves it beyond any reachable time in the direction of t_out.
  void clear_stop_time(double t_out) {
    if (!stop_time_pending) return;
    const double far = t_out >= t_current ? std::numeric_limits<double>::max()
                                          : -std::numeric_limits<double>::max();
    check(CVodeSetStopTime(mem.get(), far), "CVodeSetStopTime");
    stop_time_pending = false;
  }

  double run(double t_target, std::span<double> y_out, int task) {
    sunrealtype t_reached = t_current;
    const int flag = CVode(mem.get(), t_target, y.get(), &t_reached, task);
    if (flag == CV_TSTOP_RETURN) stop_time_pending = false;  // CVODE clears it when reached
    at_root = flag == CV_ROOT_RETURN;
    if (flag < 0) {
      t_current = t_reached;
      find_worst_component();
      fail("CVode", flag, FlagKind::cvode, true, t_reached);
    }
    t_current = t_reached;
    if (rhs_exception) std::rethrow_exception(std::exchange(rhs_exception, nullptr));
    if (task == CV_NORMAL && !at_root) {
      // CV_NORMAL interpolates back from CVODE's internal time, which is at or past t_target. If it
      // is not (the step size underflowed: t + h == t, which CVODE only warns about), the returned
      // state belongs to an earlier time: refuse it instead of passing it on.
      sunrealtype t_internal = t_reached;
      CVodeGetCurrentTime(mem.get(), &t_internal);
      const double span = std::abs(t_target) + std::abs(t_internal) + 1e-300;
      if ((t_target - t_internal) > 1e-12 * span) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "CVode stalled: its internal time %.17g is behind the output time %.17g "
                      "(the step size underflowed)",
                      static_cast<double>(t_internal), t_target);
        throw SolverError(buf, CV_TOO_CLOSE);
      }
    }
    std::copy_n(vec_data(y.get()), n, y_out.begin());
    return t_reached;
  }
};

Cvode::Cvode(std::size_t n, Rhs rhs, CvodeOptions options) {
  if (n == 0) throw std::invalid_argument("Cvode: the system must have at least one component");
  if (!rhs) throw std::invalid_argument("Cvode: empty right-hand side");
  const auto check_size = [n](const std::vector<double>& v, const char* what) {
    if (!v.empty() && v.size() != n) {
      throw std::invalid_argument(std::string("Cvode: ") + what + " has " +
                                  std::to_string(v.size()) + " components, expected " +
                                  std::to_string(n));
    }
  };
  check_size(options.atol_vector, "atol_vector");
  check_size(options.constraints, "constraints");
  for (double c : options.constraints) {
    if (c != 0 && c != 1 && c != 2 && c != -1 && c != -2) {
      throw std::invalid_argument("Cvode: constraints must be 0, 1, 2, -1 or -2, not " +
                                  std::to_string(c));
    }
  }
  if (!(options.rtol >= 0) || !(options.atol >= 0)) {
    throw std::invalid_argument("Cvode: tolerances must be >= 0");
  }
  if (options.method != Method::adams) {
    const long max_band = static_cast<long>(n) - 1;
    if (options.upper_band < 0 || options.lower_band < 0 || options.upper_band > max_band ||
        options.lower_band > max_band) {
      throw std::invalid_argument("Cvode: band widths must lie in [0, n - 1] = [0, " +
                                  std::to_string(max_band) + "]");
    }
  }
  if (options.max_steps <= 0) throw std::invalid_argument("Cvode: max_steps must be > 0");
  if (options.root_count < 0 || (options.root_count > 0 && !options.roots))
    throw std::invalid_argument("Cvode: root_count > 0 needs a switching function");
  if (options.method == Method::verlet)
    throw std::invalid_argument("Cvode: verlet is the engine's fixed-step method, not CVODE's");

  impl_ = std::make_unique<Impl>(n, std::move(rhs), std::move(options));
  Impl& s = *impl_;
  SUNContext ctx = nullptr;
  s.check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create", FlagKind::other);
  s.ctx.reset(ctx);

  s.y = s.new_vector({});
  N_VConst(0.0, s.y.get());
  if (!s.opt.atol_vector.empty()) s.abstol = s.new_vector(s.opt.atol_vector);
  if (!s.opt.constraints.empty()) s.constraints = s.new_vector(s.opt.constraints);

  switch (s.opt.method) {
    case Method::bdf_band:
      s.matrix.reset(
          s.check_ptr(SUNBandMatrix(s.length(), s.opt.upper_band, s.opt.lower_band, s.ctx.get()),
                      "SUNBandMatrix"));
      s.linsol.reset(
          s.check_ptr(SUNLinSol_Band(s.y.get(), s.matrix.get(), s.ctx.get()), "SUNLinSol_Band"));
      break;
    case Method::bdf_gmres:
      s.linsol.reset(s.check_ptr(SUNLinSol_SPGMR(s.y.get(), SUN_PREC_LEFT, 0, s.ctx.get()),
                                 "SUNLinSol_SPGMR"));
      break;
    case Method::adams:
      s.nonlinsol.reset(s.check_ptr(SUNNonlinSol_FixedPoint(s.y.get(), 0, s.ctx.get()),
                                    "SUNNonlinSol_FixedPoint"));
      break;
    case Method::verlet:
      break;  // refused above
  }

  const int lmm = s.opt.method == Method::adams ? CV_ADAMS : CV_BDF;
  s.mem.reset(s.check_ptr(CVodeCreate(lmm, s.ctx.get()), "CVodeCreate"));
  s.check(CVodeSetErrHandlerFn(s.mem.get(), &Impl::error_handler, impl_.get()),
          "CVodeSetErrHandlerFn");
  s.check(CVodeSetUserData(s.mem.get(), impl_.get()), "CVodeSetUserData");
}

Cvode::~Cvode() = default;
Cvode::Cvode(Cvode&&) noexcept = default;
Cvode& Cvode::operator=(Cvode&&) noexcept = default;

Cvode::Impl& Cvode::impl() const {
  if (!impl_) throw std::logic_error("Cvode: use of a moved-from object");
  return *impl_;
}

std::size_t Cvode::size() const {
  return impl().n;
}
const CvodeOptions& Cvode::options() const {
  return impl().opt;
}
double Cvode::time() const {
  return impl().t_current;
}

double Cvode::last_step() const {
  Impl& s = impl();
  sunrealtype h = 0.0;
  s.check(CVodeGetLastStep(s.mem.get(), &h), "CVodeGetLastStep");
  return h;
}

void Cvode::interpolate(double t, std::span<double> y) const {
  Impl& s = impl();
  if (!s.initialized) throw std::logic_error("Cvode::interpolate before initialize");
  if (y.size() != s.n) throw std::invalid_argument("Cvode::interpolate: y has the wrong size");
  if (!s.scratch) s.scratch = s.new_vector(std::span<const double>(y.data(), y.size()));
  s.check(CVodeGetDky(s.mem.get(), t, 0, s.scratch.get()), "CVodeGetDky");
  std::copy_n(vec_data(s.scratch.get()), s.n, y.begin());
}

void Cvode::set_rhs_failure_reason(std::string why) {
  impl().rhs_reason = std::move(why);
}

void Cvode::initialize(double t0, std::span<const double> y0) {
  Impl& s = impl();
  if (y0.size() != s.n) {
    throw std::invalid_argument("Cvode::initialize: y0 has " + std::to_string(y0.size()) +
                                " components, expected " + std::to_string(s.n));
  }
  s.begin_call();
  std::copy(y0.begin(), y0.end(), vec_data(s.y.get()));
  if (!s.initialized) {
    s.check(CVodeInit(s.mem.get(), &Impl::rhs_trampoline, t0, s.y.get()), "CVodeInit");
    s.initialized = true;
  } else {
    s.check(CVodeReInit(s.mem.get(), t0, s.y.get()), "CVodeReInit");
  }
  if (!s.configured) {
    s.configure();
    s.configured = true;
  }
  s.t_current = t0;
  s.rhs_recoverable = 0;
}

double Cvode::advance(double t_out, std::span<double> y_out) {
  Impl& s = impl();
  if (!s.configured) throw std::logic_error("Cvode::advance before initialize");
  if (y_out.size() != s.n) throw std::invalid_argument("Cvode::advance: y_out has the wrong size");
  s.begin_call();
  if (t_out == s.t_current) {
    std::copy_n(vec_data(s.y.get()), s.n, y_out.begin());
    return s.t_current;
  }
  if (s.opt.stop_at_output) {
    s.check(CVodeSetStopTime(s.mem.get(), t_out), "CVodeSetStopTime");
    s.stop_time_pending = true;
  } else {
    s.clear_stop_time(t_out);
  }
  return s.run(t_out, y_out, CV_NORMAL);
}

double Cvode::step(double t_limit, std::span<double> y_out) {
  Impl& s = impl();
  if (!s.configured) throw std::logic_error("Cvode::step before initialize");
  if (y_out.size() != s.n) throw std::invalid_argument("Cvode::step: y_out has the wrong size");
  s.begin_call();
  if (t_limit == s.t_current) {
    std::copy_n(vec_data(s.y.get()), s.n, y_out.begin());
    return s.t_current;
  }
  s.check(CVodeSetStopTime(s.mem.get(), t_limit), "CVodeSetStopTime");
  s.stop_time_pending = true;
  return s.run(t_limit, y_out, CV_ONE_STEP);
}

bool Cvode::at_root() const {
  return impl().at_root;
}

long Cvode::worst_component() const {
  return impl().worst_component;
}

CvodeStats Cvode::stats() const {
  Impl& s = impl();
  CvodeStats st;
  st.rhs_recoverable_fails = s.rhs_recoverable;
  if (!s.configured) return st;
  void* m = s.mem.get();
  s.check(CVodeGetNumSteps(m, &st.steps), "CVodeGetNumSteps");
  s.check(CVodeGetNumRhsEvals(m, &st.rhs_evals), "CVodeGetNumRhsEvals");
  s.check(CVodeGetNumNonlinSolvIters(m, &st.nonlinear_iters), "CVodeGetNumNonlinSolvIters");
  s.check(CVodeGetNumNonlinSolvConvFails(m, &st.nonlinear_conv_fails),
          "CVodeGetNumNonlinSolvConvFails");
  s.check(CVodeGetNumStepSolveFails(m, &st.step_solve_fails), "CVodeGetNumStepSolveFails");
  s.check(CVodeGetNumErrTestFails(m, &st.error_test_fails), "CVodeGetNumErrTestFails");
  s.check(CVodeGetLastStep(m, &st.last_step), "CVodeGetLastStep");
  s.check(CVodeGetCurrentStep(m, &st.current_step), "CVodeGetCurrentStep");
  s.check(CVodeGetCurrentTime(m, &st.current_time), "CVodeGetCurrentTime");
  s.check(CVodeGetLastOrder(m, &st.last_order), "CVodeGetLastOrder");
  if (s.opt.method != Method::adams) {
    s.check(CVodeGetNumJacEvals(m, &st.jac_evals), "CVodeGetNumJacEvals", FlagKind::cvls);
    s.check(CVodeGetNumLinIters(m, &st.linear_iters), "CVodeGetNumLinIters", FlagKind::cvls);
    s.check(CVodeGetNumLinConvFails(m, &st.linear_conv_fails), "CVodeGetNumLinConvFails",
            FlagKind::cvls);
    s.check(CVodeGetNumPrecEvals(m, &st.prec_evals), "CVodeGetNumPrecEvals", FlagKind::cvls);
    s.check(CVodeGetNumPrecSolves(m, &st.prec_solves), "CVodeGetNumPrecSolves", FlagKind::cvls);
    s.check(CVodeGetNumLinRhsEvals(m, &st.rhs_evals_for_jacobian), "CVodeGetNumLinRhsEvals",
            FlagKind::cvls);
  }
  if (s.opt.method == Method::bdf_gmres && !s.opt.preconditioner) {
    long nfe_bp = 0;
    s.check(CVBandPrecGetNumRhsEvals(m, &nfe_bp), "CVBandPrecGetNumRhsEvals", FlagKind::cvls);
    st.rhs_evals_for_jacobian += nfe_bp;
  }
  return st;
}

}  // namespace tapdecay::bsr
