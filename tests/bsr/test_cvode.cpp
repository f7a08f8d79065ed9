// The CVODE adaptor against independent references: exact exponentials (all three methods), the
// harmonic oscillator over 100 periods (Adams), the method-of-lines heat equation against the exact
// solution of its own semi-discrete system and of the PDE (banded BDF and GMRES), a sharp sink
// whose exact solution is known implicitly (recoverable rhs errors, constraints), fatal rhs errors,
// reinitialisation, stop times, moves and threads.
#include <gtest/gtest.h>

#include <cvode/cvode.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"

namespace tapdecay::bsr {
namespace {

constexpr double kPi = std::numbers::pi;
const Method kAllMethods[] = {Method::bdf_band, Method::bdf_gmres, Method::adams};

// y_i' = -lambda_i y_i.
Rhs decay_rhs(std::vector<double> lambda) {
  return [lambda = std::move(lambda)](double, std::span<const double> y, std::span<double> ydot) {
    for (std::size_t i = 0; i < y.size(); ++i) ydot[i] = -lambda[i] * y[i];
    return 0;
  };
}

// u_t = u_xx on [0, 1], u(0) = u(1) = 0, n interior nodes x_i = (i + 1) h, h = 1 / (n + 1).
Rhs heat_rhs(std::size_t n) {
  const double h = 1.0 / static_cast<double>(n + 1);
  const double c = 1.0 / (h * h);
  return [n, c](double, std::span<const double> u, std::span<double> du) {
    for (std::size_t i = 0; i < n; ++i) {
      const double left = i > 0 ? u[i - 1] : 0.0;
      const double right = i + 1 < n ? u[i + 1] : 0.0;
      du[i] = c * (left - 2.0 * u[i] + right);
    }
    return 0;
  };
}

std::vector<double> heat_initial(std::size_t n) {
  const double h = 1.0 / static_cast<double>(n + 1);
  std::vector<double> u(n);
  for (std::size_t i = 0; i < n; ++i) u[i] = std::sin(kPi * h * static_cast<double>(i + 1));
  return u;
}

// The sharp sink y' = -y / (y + K), y(0) = 1: linear decline until y ~ K, then exponential decay at
// rate 1/K. Exact solution implicitly: y + K ln y = 1 - t, i.e. g(s) = e^s + K s - (1 - t) = 0 for
// s = ln y; g is increasing, so bisection on a wide bracket converges to the last bit.
double sink_exact(double t, double k) {
  double lo = -1e6, hi = 1.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (std::exp(mid) + k * mid - (1.0 - t) > 0 ? hi : lo) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

TEST(CvodeMethod, ParseAndPrint) {
  for (Method m : kAllMethods) EXPECT_EQ(parse_method(to_string(m)), m);
  EXPECT_EQ(parse_method("bdf_gmres"), Method::bdf_gmres);
  EXPECT_THROW(parse_method("rk4"), std::invalid_argument);
  // verlet is the engine's own fixed-step method (bsr/engine.hpp): a name of the same choice,
  // never a CVODE object.
  EXPECT_EQ(parse_method(to_string(Method::verlet)), Method::verlet);
  CvodeOptions o;
  o.method = Method::verlet;
  EXPECT_THROW(Cvode(1, decay_rhs({1}), o), std::invalid_argument);
}

TEST(Cvode, RejectsInconsistentOptions) {
  CvodeOptions o;
  o.atol_vector = {1e-8, 1e-8};
  EXPECT_THROW(Cvode(3, decay_rhs({1, 1, 1}), o), std::invalid_argument);
  o = {};
  o.constraints = {1.0};
  EXPECT_THROW(Cvode(3, decay_rhs({1, 1, 1}), o), std::invalid_argument);
  o = {};
  o.constraints = {1.0, 3.0, 0.0};  // 3 is not one of CVODE's codes
  EXPECT_THROW(Cvode(3, decay_rhs({1, 1, 1}), o), std::invalid_argument);
  o = {};
  o.upper_band = 3;
  EXPECT_THROW(Cvode(3, decay_rhs({1, 1, 1}), o), std::invalid_argument);
  EXPECT_THROW(Cvode(0, decay_rhs({}), {}), std::invalid_argument);
  Cvode cv(3, decay_rhs({1, 1, 1}), {});
  std::vector<double> y(3);
  EXPECT_THROW(cv.advance(1.0, y), std::logic_error);  // before initialize
  EXPECT_THROW(cv.initialize(0.0, std::vector<double>(2)), std::invalid_argument);
}

TEST(Cvode, ExponentialDecayAllMethods) {
  const std::vector<double> lambda = {0.5, 1.0, 2.0};
  for (Method m : kAllMethods) {
    SCOPED_TRACE(to_string(m));
    CvodeOptions o;
    o.method = m;
    o.rtol = 1e-8;
    o.atol = 1e-14;
    Cvode cv(3, decay_rhs(lambda), o);
    const std::vector<double> y0 = {1.0, 1.0, 1.0};
    cv.initialize(0.0, y0);
    std::vector<double> y(3);
    double worst = 0.0;
    for (int k = 1; k <= 10; ++k) {
      const double t = 0.5 * k;
      EXPECT_EQ(cv.advance(t, y), t);
      for (std::size_t i = 0; i < 3; ++i) {
        const double exact = std::exp(-lambda[i] * t);
        worst = std::max(worst, std::abs(y[i] - exact) / exact);
      }
    }
    EXPECT_LT(worst, 1e-6);
    const CvodeStats st = cv.stats();
    EXPECT_GT(st.steps, 0);
    EXPECT_GT(st.rhs_evals, 0);
    EXPECT_GT(st.nonlinear_iters, 0);
    EXPECT_DOUBLE_EQ(st.current_time, cv.stats().current_time);
    EXPECT_GE(st.current_time, 5.0);
    EXPECT_GT(st.last_order, 0);
    if (m == Method::adams) {
      EXPECT_EQ(st.jac_evals, 0);
      EXPECT_EQ(st.linear_iters, 0);
    }
  }
}

TEST(Cvode, OptionalSettingsAreApplied) {
  CvodeOptions o;
  o.method = Method::bdf_band;
  o.rtol = 1e-8;
  o.atol_vector = {1e-14, 1e-14};
  o.max_order = 2;
  o.max_step = 0.01;
  o.initial_step = 1e-4;
  Cvode cv(2, decay_rhs({1.0, 3.0}), o);
  cv.initialize(0.0, std::vector<double>{1.0, 1.0});
  std::vector<double> y(2);
  cv.advance(2.0, y);
  EXPECT_NEAR(y[0] / std::exp(-2.0), 1.0, 1e-4);  // order 2: global error well above rtol
  EXPECT_NEAR(y[1] / std::exp(-6.0), 1.0, 1e-4);
  const CvodeStats st = cv.stats();
  EXPECT_GE(st.steps, 200);  // max_step = 0.01 over [0, 2]
  EXPECT_LE(st.last_order, 2);
  EXPECT_LE(st.last_step, 0.01 * (1 + 1e-12));

  // max_steps is per advance() call: 10 steps cannot reach t = 10 at max_step 0.01.
  o.max_steps = 10;
  Cvode limited(2, decay_rhs({1.0, 3.0}), o);
  limited.initialize(0.0, std::vector<double>{1.0, 1.0});
  testing::internal::CaptureStderr();
  try {
    limited.advance(10.0, y);
    ADD_FAILURE() << "expected CV_TOO_MUCH_WORK";
  } catch (const SolverError& e) {
    EXPECT_EQ(e.flag(), CV_TOO_MUCH_WORK);
    EXPECT_NE(std::string(e.what()).find("CV_TOO_MUCH_WORK"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mxstep"), std::string::npos) << e.what();
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");  // CVODE's handler is redirected
}

// x'' = -omega^2 x with period 1, Adams at tight tolerance over 100 periods.
TEST(Cvode, HarmonicOscillatorAdams) {
  const double omega = 2.0 * kPi;
  CvodeOptions o;
  o.method = Method::adams;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  Cvode cv(
      2,
      [omega](double, std::span<const double> y, std::span<double> ydot) {
        ydot[0] = y[1];
        ydot[1] = -omega * omega * y[0];
        return 0;
      },
      o);
  cv.initialize(0.0, std::vector<double>{1.0, 0.0});
  std::vector<double> y(2);
  const auto energy = [omega](const std::vector<double>& s) {
    return 0.5 * s[1] * s[1] + 0.5 * omega * omega * s[0] * s[0];
  };
  const double e0 = energy({1.0, 0.0});
  double max_drift = 0.0, max_phase = 0.0, max_err = 0.0;
  for (int k = 1; k <= 400; ++k) {
    const double t = 0.25 * k;
    cv.advance(t, y);
    max_drift = std::max(max_drift, std::abs(energy(y) / e0 - 1.0));
    // Phase of (x, -v/omega) against omega t, wrapped into (-pi, pi].
    const double phase = std::atan2(-y[1] / omega, y[0]);
    max_phase = std::max(max_phase, std::abs(std::remainder(phase - omega * t, 2.0 * kPi)));
    max_err = std::max({max_err, std::abs(y[0] - std::cos(omega * t)),
                        std::abs(y[1] / omega + std::sin(omega * t))});
  }
  const CvodeStats st = cv.stats();
  RecordProperty("energy_drift", std::to_string(max_drift));
  RecordProperty("phase_error", std::to_string(max_phase));
  std::printf("oscillator: drift %.3e phase %.3e max err %.3e steps %ld rhs %ld order %d\n",
              max_drift, max_phase, max_err, st.steps, st.rhs_evals, st.last_order);
  EXPECT_LT(max_drift, 1e-7);
  EXPECT_LT(max_phase, 1e-6);
  EXPECT_LT(max_err, 1e-6);
  EXPECT_GT(st.last_order, 4);  // Adams climbs to high order on a smooth problem
}

// Method of lines for the heat equation: n = 100 interior nodes, tridiagonal (band 1). The semi-
// discrete system's exact solution is sin(pi x_i) exp(-lambda_1 t), lambda_1 = 4 sin^2(pi h/2)/h^2;
// the PDE's is sin(pi x) exp(-pi^2 t). The solver must match the former to its tolerance and differ
// from the latter by exactly the spatial discretisation error.
TEST(Cvode, HeatEquationBandAndGmres) {
  const std::size_t n = 100;
  const double h = 1.0 / static_cast<double>(n + 1);
  const double lambda1 = 4.0 * std::pow(std::sin(kPi * h / 2.0), 2) / (h * h);
  for (Method m : {Method::bdf_band, Method::bdf_gmres}) {
    SCOPED_TRACE(to_string(m));
    CvodeOptions o;
    o.method = m;
    o.rtol = 1e-9;
    o.atol = 1e-13;
    o.upper_band = o.lower_band = 1;
    Cvode cv(n, heat_rhs(n), o);
    const std::vector<double> u0 = heat_initial(n);
    cv.initialize(0.0, u0);
    std::vector<double> u(n);
    double err_semi = 0.0, excess_pde = 0.0;
    for (int k = 1; k <= 10; ++k) {
      const double t = 0.02 * k;
      cv.advance(t, u);
      const double a_semi = std::exp(-lambda1 * t), a_pde = std::exp(-kPi * kPi * t);
      for (std::size_t i = 0; i < n; ++i) {
        err_semi = std::max(err_semi, std::abs(u[i] - u0[i] * a_semi) / a_semi);
        // |u - pde| may not exceed the discretisation error |a_semi - a_pde| sin(pi x_i) by more
        // than the solver's error.
        const double d = std::abs(u[i] - u0[i] * a_pde) - std::abs(a_semi - a_pde) * u0[i];
        excess_pde = std::max(excess_pde, d / a_pde);
      }
    }
    // The discretisation error (relative 2e-4 at t = 0.2) is far above the solver's.
    ASSERT_GT(std::abs(std::exp(-lambda1 * 0.2) / std::exp(-kPi * kPi * 0.2) - 1.0), 1e-4);
    const CvodeStats st = cv.stats();
    std::printf(
        "heat %s: err vs semi-discrete %.3e, excess vs PDE %.3e, steps %ld rhs %ld jac %ld "
        "lin %ld prec %ld psolve %ld rhs_jac %ld\n",
        to_string(m).c_str(), err_semi, excess_pde, st.steps, st.rhs_evals, st.jac_evals,
        st.linear_iters, st.prec_evals, st.prec_solves, st.rhs_evals_for_jacobian);
    EXPECT_LT(err_semi, 1e-6);
    EXPECT_LT(excess_pde, 1e-6);
    EXPECT_GT(st.rhs_evals_for_jacobian, 0);
    EXPECT_LT(st.steps, 2000);  // stiff (|lambda_max| ~ 4e4): an explicit method needs ~1e4 steps
    if (m == Method::bdf_band) {
      EXPECT_GT(st.jac_evals, 0);
      EXPECT_EQ(st.linear_iters, 0);
    } else {
      EXPECT_GT(st.linear_iters, 0);
      EXPECT_GT(st.prec_evals, 0);
      EXPECT_GT(st.prec_solves, 0);
    }
  }
}

// Positivity by recoverable errors: the rhs refuses (returns 1) any state with a negative
// component, CVODE retries with a smaller step. Paired with constraints (>= 0), because accepted
// steps without them may be negative at the atol level, where a strict refusal stalls CVODE; and
// with stop_at_output, so that outputs are steps rather than interpolants.
TEST(Cvode, RecoverableRhsErrorsKeepTheSolutionNonNegative) {
  const double k = 1e-3;
  CvodeOptions o;
  o.rtol = 1e-6;
  o.atol = 1e-12;
  o.constraints = {1.0};
  o.stop_at_output = true;
  Cvode* self = nullptr;
  long refusals = 0;
  Cvode cv(
      1,
      [&](double t, std::span<const double> y, std::span<double> ydot) {
        if (y[0] < 0) {
          ++refusals;
          self->set_rhs_failure_reason("y < 0 at t = " + std::to_string(t));
          return 1;
        }
        ydot[0] = -y[0] / (y[0] + k);
        return 0;
      },
      o);
  self = &cv;
  cv.initialize(0.0, std::vector<double>{1.0});
  std::vector<double> y(1);
  double worst = 0.0;
  for (int i = 1; i <= 300; ++i) {
    const double t = 0.005 * i;
    EXPECT_EQ(cv.advance(t, y), t);
    EXPECT_GE(y[0], 0.0) << "t = " << t;
    worst = std::max(worst, std::abs(y[0] - sink_exact(t, k)));
  }
  const CvodeStats st = cv.stats();
  std::printf(
      "sink, refusals: %ld refusals, %ld step solve fails, %ld nls fails, %ld error test "
      "fails, %ld steps, max abs err %.3e\n",
      st.rhs_recoverable_fails, st.step_solve_fails, st.nonlinear_conv_fails, st.error_test_fails,
      st.steps, worst);
  EXPECT_GT(st.rhs_recoverable_fails, 0);
  EXPECT_EQ(st.rhs_recoverable_fails, refusals);
  EXPECT_GT(st.step_solve_fails, 0);  // the refused steps were redone with smaller steps
  EXPECT_LT(worst, 2e-5);
}

// Refusing only clearly negative states (below -atol), without constraints, also works, for Adams
// as well; outputs stay above -atol.
TEST(Cvode, RecoverableRhsErrorsBelowTolerance) {
  const double k = 1e-3, atol = 1e-12;
  for (Method m : {Method::bdf_band, Method::adams}) {
    SCOPED_TRACE(to_string(m));
    CvodeOptions o;
    o.method = m;
    o.rtol = 1e-6;
    o.atol = atol;
    Cvode cv(
        1,
        [&](double, std::span<const double> y, std::span<double> ydot) {
          if (y[0] < -atol) return 1;
          ydot[0] = -y[0] / (std::abs(y[0]) + k);
          return 0;
        },
        o);
    cv.initialize(0.0, std::vector<double>{1.0});
    std::vector<double> y(1);
    double worst = 0.0;
    for (int i = 1; i <= 300; ++i) {
      const double t = 0.005 * i;
      cv.advance(t, y);
      EXPECT_GE(y[0], -atol) << "t = " << t;
      worst = std::max(worst, std::abs(y[0] - sink_exact(t, k)));
    }
    const CvodeStats st = cv.stats();
    std::printf(
        "sink %s, refusals below -atol: %ld refusals, %ld step solve fails, %ld steps, max "
        "abs err %.3e\n",
        to_string(m).c_str(), st.rhs_recoverable_fails, st.step_solve_fails, st.steps, worst);
    EXPECT_LT(worst, 2e-5);
  }
}

// Positivity by CVODE's constraints alone: the same sink with an unguarded rhs and constraint 1
// (>= 0). Every accepted BDF step is non-negative; CV_NORMAL outputs (interpolants) stay above
// -atol, stop_at_output outputs are non-negative.
TEST(Cvode, ConstraintsAreHonoured) {
  const double k = 1e-3;
  CvodeOptions o;
  o.rtol = 1e-6;
  o.atol = 1e-12;
  o.constraints = {1.0};
  const Rhs sink = [k](double, std::span<const double> y, std::span<double> ydot) {
    ydot[0] = -y[0] / (std::abs(y[0]) + k);
    return 0;
  };
  Cvode cv(1, sink, o);
  cv.initialize(0.0, std::vector<double>{1.0});
  std::vector<double> y(1);
  double t = 0.0, worst = 0.0, lowest = 1.0;
  long steps = 0;
  while (t < 1.5) {
    t = cv.step(1.5, y);
    ++steps;
    ASSERT_GE(y[0], 0.0) << "step at t = " << t;
    worst = std::max(worst, std::abs(y[0] - sink_exact(t, k)));
  }
  EXPECT_EQ(t, 1.5);  // landed on the stop time
  EXPECT_EQ(cv.stats().steps, steps);
  cv.initialize(0.0, std::vector<double>{1.0});
  for (int i = 1; i <= 300; ++i) {
    cv.advance(0.005 * i, y);
    EXPECT_GE(y[0], -o.atol) << "output at t = " << 0.005 * i;
    lowest = std::min(lowest, y[0]);
    worst = std::max(worst, std::abs(y[0] - sink_exact(0.005 * i, k)));
  }
  o.stop_at_output = true;
  Cvode stopping(1, sink, o);
  stopping.initialize(0.0, std::vector<double>{1.0});
  for (int i = 1; i <= 300; ++i) {
    EXPECT_EQ(stopping.advance(0.005 * i, y), 0.005 * i);
    EXPECT_GE(y[0], 0.0) << "output at t = " << 0.005 * i;
    worst = std::max(worst, std::abs(y[0] - sink_exact(0.005 * i, k)));
  }
  std::printf("sink, constraints: lowest interpolated output %.3e, max abs err %.3e\n", lowest,
              worst);
  EXPECT_LT(worst, 2e-5);
}

TEST(Cvode, FatalRhsErrorNamesTheReason) {
  for (Method m : kAllMethods) {
    SCOPED_TRACE(to_string(m));
    CvodeOptions o;
    o.method = m;
    Cvode* self = nullptr;
    Cvode cv(
        2,
        [&self](double t, std::span<const double> y, std::span<double> ydot) {
          if (t > 0.5) {
            self->set_rhs_failure_reason("density went to NaN in cell 7");
            return -1;
          }
          ydot[0] = -y[0];
          ydot[1] = -y[1];
          return 0;
        },
        o);
    self = &cv;
    cv.initialize(0.0, std::vector<double>{1.0, 2.0});
    std::vector<double> y(2);
    EXPECT_EQ(cv.advance(0.25, y), 0.25);
    testing::internal::CaptureStderr();
    try {
      cv.advance(1.0, y);
      ADD_FAILURE() << "expected a SolverError";
    } catch (const SolverError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.flag(), CV_RHSFUNC_FAIL);
      EXPECT_NE(what.find("CV_RHSFUNC_FAIL"), std::string::npos) << what;
      EXPECT_NE(what.find("density went to NaN in cell 7"), std::string::npos) << what;
      EXPECT_NE(what.find("at t = 0.4"), std::string::npos) << what;  // last successful time
    }
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
    // The object stays usable: a reinitialised run before the failure time succeeds.
    cv.initialize(0.0, std::vector<double>{1.0, 2.0});
    cv.advance(0.4, y);
    EXPECT_NEAR(y[0], std::exp(-0.4), 1e-4);
  }
}

TEST(Cvode, RhsExceptionPropagatesUnchanged) {
  Cvode cv(1,
           [](double t, std::span<const double> y, std::span<double> ydot) {
             if (t > 0.1) throw std::domain_error("kernel table exhausted");
             ydot[0] = -y[0];
             return 0;
           },
           {});
  cv.initialize(0.0, std::vector<double>{1.0});
  std::vector<double> y(1);
  EXPECT_THROW(cv.advance(1.0, y), std::domain_error);
}

TEST(Cvode, ReinitialisationReproducesAFreshObject) {
  const std::size_t n = 20;
  for (Method m : kAllMethods) {
    SCOPED_TRACE(to_string(m));
    CvodeOptions o;
    o.method = m;
    o.upper_band = o.lower_band = 1;
    o.rtol = 1e-7;
    const std::vector<double> u0 = heat_initial(n);
    const std::vector<double> other(n, 0.3);
    const auto run = [&](Cvode& cv) {
      std::vector<double> u(n), trace;
      for (int k = 1; k <= 5; ++k) {
        cv.advance(0.01 * k, u);
        trace.insert(trace.end(), u.begin(), u.end());
      }
      return trace;
    };
    Cvode reused(n, heat_rhs(n), o);
    reused.initialize(0.5, other);  // a different first run, with step() and a stop time
    std::vector<double> u(n);
    reused.step(0.6, u);
    reused.advance(0.55, u);
    reused.initialize(0.0, u0);
    const std::vector<double> second = run(reused);
    Cvode fresh(n, heat_rhs(n), o);
    fresh.initialize(0.0, u0);
    const std::vector<double> first = run(fresh);
    EXPECT_EQ(first, second);  // bit for bit
    const CvodeStats a = fresh.stats(), b = reused.stats();
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.rhs_evals, b.rhs_evals);
    EXPECT_EQ(a.jac_evals, b.jac_evals);
    EXPECT_EQ(a.linear_iters, b.linear_iters);
  }
}

TEST(Cvode, StepStopsAtTheLimitAndAdvanceContinuesPastIt) {
  for (Method m : kAllMethods) {
    SCOPED_TRACE(to_string(m));
    CvodeOptions o;
    o.method = m;
    o.rtol = 1e-9;
    o.atol = 1e-14;
    Cvode cv(1, decay_rhs({1.0}), o);
    cv.initialize(0.0, std::vector<double>{1.0});
    std::vector<double> y(1);
    // A step that stops short of its limit leaves a pending stop time behind...
    const double t1 = cv.step(10.0, y);
    ASSERT_LT(t1, 10.0);
    EXPECT_NEAR(y[0], std::exp(-t1), 1e-8);
    // ...which must not stop a later advance() past it.
    EXPECT_EQ(cv.advance(12.0, y), 12.0);
    EXPECT_NEAR(y[0] / std::exp(-12.0), 1.0, 1e-5);
    double t = cv.time();
    while (t < 13.0) {
      t = cv.step(13.0, y);
      ASSERT_LE(t, 13.0);
    }
    EXPECT_EQ(t, 13.0);
    EXPECT_EQ(cv.step(13.0, y), 13.0);  // already there: no step
    EXPECT_EQ(cv.advance(14.0, y), 14.0);
    EXPECT_NEAR(y[0] / std::exp(-14.0), 1.0, 1e-5);
  }
}

TEST(Cvode, MovedFromObjectsAreSafe) {
  CvodeOptions o;
  o.method = Method::bdf_gmres;
  o.upper_band = o.lower_band = 1;
  Cvode a(10, heat_rhs(10), o);
  a.initialize(0.0, heat_initial(10));
  std::vector<double> u(10);
  a.advance(0.01, u);
  Cvode b(std::move(a));
  EXPECT_THROW(a.advance(0.02, u), std::logic_error);  // NOLINT(bugprone-use-after-move)
  EXPECT_EQ(b.advance(0.02, u), 0.02);
  Cvode c(3, decay_rhs({1, 2, 3}), {});
  c.initialize(0.0, std::vector<double>{1, 1, 1});
  c = std::move(b);  // frees c's own resources
  EXPECT_EQ(c.size(), 10u);
  EXPECT_EQ(c.advance(0.03, u), 0.03);
  b = std::move(c);  // assignment to a moved-from object
  EXPECT_EQ(b.advance(0.04, u), 0.04);
  std::vector<Cvode> many;
  for (int i = 0; i < 8; ++i) {  // reallocation moves the objects
    many.emplace_back(4, decay_rhs({1, 1, 1, 1}), CvodeOptions{});
    many.back().initialize(0.0, std::vector<double>{1, 1, 1, 1});
  }
  std::vector<double> y(4);
  for (Cvode& cv : many) {
    EXPECT_EQ(cv.advance(1.0, y), 1.0);
    EXPECT_NEAR(y[0], std::exp(-1.0), 1e-4);
  }
}

TEST(Cvode, IndependentObjectsInThreads) {
  const auto solve = [] {
    CvodeOptions o;
    o.upper_band = o.lower_band = 1;
    o.rtol = 1e-8;
    Cvode cv(50, heat_rhs(50), o);
    cv.initialize(0.0, heat_initial(50));
    std::vector<double> u(50);
    cv.advance(0.1, u);
    return u;
  };
  const std::vector<double> serial = solve();
  std::vector<std::vector<double>> results(4);
  std::vector<std::thread> threads;
  for (auto& r : results) threads.emplace_back([&r, &solve] { r = solve(); });
  for (auto& th : threads) th.join();
  for (const auto& r : results) EXPECT_EQ(r, serial);
}

}  // namespace
}  // namespace tapdecay::bsr
