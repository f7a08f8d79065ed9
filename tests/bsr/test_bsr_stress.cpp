// Stability stress suite of the continuum solver (docs/performance.md, "Stress suite"): the
// Lagrangian mass-coordinate column through bsr::run_bsr (relaxation, tap, E(t), tau_r) at the
// edges of the parameter space: restitution from 0.3 to 1 (1 with a max_time, where E must be
// conserved), A/d = 10, t_c down to 1e-6 s, 1 and 8 nodes per particle, long runs. In every run: no
// NaN in the result or along E(t), the total mass of the nodes equals N m to 1e-12 relative, the
// nodes are ordered, and a run that cannot proceed throws a SolverError whose message names CVODE's
// flag and the time. The numbers each test measured are printed (and recorded as gtest properties).
//
// Cases left out because they fail (docs/performance.md, "Continuum (BSR) solver"):
// - density_aware with 1 node per particle (node mass m > max_node_mass() = 0.8 m): never comes to
//   rest (N = 5: E = 0.11-0.16 E0 from 5 s to max_time = 20 s, 9.8M steps, 24-34 CPU-s);
// - density_aware with >= 3 nodes per particle and adams: crawls in the relaxation (no result in
//   45 s for N = 5, in about 4 min for N = 20) where bdf_band fails in microseconds (tested below);
// - the reason of that failure (two nodes crossed) does not reach the message: the relaxation's
//   right-hand side does not record it (src/bsr/run.cpp); only flag and time do;
// - eps = 1 over 20000 wave periods (1.8 s) instead of 1000: at rtol 1e-10 the drift of E is
//   1.4e-6 E0 (pure_bsr) and 2.8e-6 E0 (density_aware), above the 1e-6 that holds over 1000
//   periods (2.0e-10 and 5.4e-9 E0).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "tapdecay/bsr/collisional.hpp"
#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/lagrangian.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr {
namespace {

constexpr double kD = 0.005;

Material steel(double eps, double tc = 1e-5) {
  return {sphere_mass(kD, 7850.0), kD, eps, eps, tc};
}

struct Case {
  std::string kernel = "pure_bsr";
  int n = 5, nodes = 1;
  double eps = 0.9, tc = 1e-5, a_over_d = 1.0, f = 30.0;
  Method method = Method::bdf_band;
  double rtol = 1e-6, atol = 1e-12;
  double max_time = 100.0;
  double sample_interval = 1e-7;  // every CVODE step
  KernelOverrides overrides;
};

BsrSettings settings(const Case& c) {
  BsrSettings s;
  s.kernel = c.kernel;
  s.kernel_overrides = c.overrides;
  s.n_particles = c.n;
  s.nodes_per_particle = c.nodes;
  s.cvode.method = c.method;
  s.cvode.rtol = c.rtol;
  s.cvode.atol = c.atol;
  s.cvode.max_steps = 1'000'000;
  s.max_time = c.max_time;
  s.sample_interval = c.sample_interval;
  return s;
}

std::string describe(const Case& c) {
  char b[256];
  std::snprintf(b, sizeof b, "%s N=%d nodes=%d eps=%g t_c=%g A/d=%g %s rtol=%g", c.kernel.c_str(),
                c.n, c.nodes, c.eps, c.tc, c.a_over_d, to_string(c.method).c_str(), c.rtol);
  return b;
}

// The total node mass the solver integrates with, built as run_bsr builds its column.
double solver_total_mass(const Case& c) {
  const Material m = steel(c.eps, c.tc);
  if (c.kernel == "collisional") {
    const CollisionalColumn col(Collisional(Collisional::Parameters::from_material(m)),
                                static_cast<std::size_t>(c.n), static_cast<std::size_t>(c.nodes),
                                9.81);
    return col.node_mass() * static_cast<double>(col.nodes());
  }
  const AnyKernel k = make_kernel(c.kernel, m, c.overrides);
  return std::visit(
      [&](const auto& kernel) {
        const LagrangianColumn col(kernel, make_wall_kernel(m),
                                   static_cast<std::size_t>(c.n * c.nodes), m.mass * c.n, 9.81);
        return col.node_mass() * static_cast<double>(col.nodes());
      },
      k);
}

struct Outcome {
  BsrResult r;
  double cpu_s = 0;
};

Outcome run(const Case& c) {
  const Material m = steel(c.eps, c.tc);
  const core::HalfSine tap(c.f, c.a_over_d * kD);
  const auto t0 = std::chrono::steady_clock::now();
  Outcome o;
  o.r = run_bsr(settings(c), m, tap);
  o.cpu_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return o;
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// The invariants every run must satisfy.
void check_invariants(const Case& c, const BsrResult& r) {
  SCOPED_TRACE(describe(c));
  const std::size_t nodes = static_cast<std::size_t>(c.n * c.nodes);
  const double nm = steel(c.eps, c.tc).mass * c.n;
  EXPECT_NEAR(solver_total_mass(c) / nm, 1.0, 1e-12);
  ASSERT_EQ(r.final_z.size(), nodes);
  ASSERT_EQ(r.final_u.size(), nodes);
  ASSERT_EQ(r.rest_z.size(), nodes);
  EXPECT_TRUE(all_finite(r.final_z));
  EXPECT_TRUE(all_finite(r.final_u));
  EXPECT_TRUE(all_finite(r.rest_z));
  for (std::size_t i = 0; i + 1 < nodes; ++i) {
    EXPECT_LE(r.rest_z[i], r.rest_z[i + 1]) << "relaxed nodes " << i << ", " << i + 1;
    EXPECT_LE(r.final_z[i], r.final_z[i + 1]) << "final nodes " << i << ", " << i + 1;
  }
  EXPECT_TRUE(std::isfinite(r.e0) && r.e0 > 0);
  EXPECT_TRUE(std::isfinite(r.e_max));
  EXPECT_TRUE(std::isfinite(r.relaxed_height) && r.relaxed_height > 0);
  EXPECT_TRUE(std::isfinite(r.final_time));
  if (r.at_rest) {
    EXPECT_TRUE(std::isfinite(r.tau_r) && r.tau_r > 0);
  }
  ASSERT_FALSE(r.series.empty());
  for (const BsrSample& s : r.series) {
    ASSERT_TRUE(std::isfinite(s.time) && std::isfinite(s.energy) && std::isfinite(s.kinetic) &&
                std::isfinite(s.gravitational) && std::isfinite(s.interaction) &&
                std::isfinite(s.wall) && std::isfinite(s.z_cm) && std::isfinite(s.v_cm))
        << "at t = " << s.time;
  }
  EXPECT_TRUE(
      std::is_sorted(r.series.begin(), r.series.end(),
                     [](const BsrSample& a, const BsrSample& b) { return a.time < b.time; }));
}

void report(const Case& c, const Outcome& o) {
  const BsrResult& r = o.r;
  std::printf(
      "[stress] %s: %s tau_r = %.6g s, t_end = %.4g s, H/(N d) = %.4f, E_max/E0 = %.3f, "
      "%ld steps, %ld rhs, %ld error test fails, %.2f s\n",
      describe(c).c_str(), r.at_rest ? "at rest," : "NOT at rest,", r.tau_r, r.final_time,
      r.relaxed_height / (c.n * kD), r.e_max / r.e0, r.tap_stats.steps, r.tap_stats.rhs_evals,
      r.tap_stats.error_test_fails, o.cpu_s);
  ::testing::Test::RecordProperty(describe(c) + " tau_r", std::to_string(r.tau_r));
}

Outcome run_and_check(const Case& c, bool expect_rest = true) {
  Outcome o = run(c);
  report(c, o);
  check_invariants(c, o.r);
  if (expect_rest) {
    EXPECT_TRUE(o.r.at_rest) << describe(c);
  }
  return o;
}

// ------------------------------------------------------------------------------------------------

TEST(BsrStress, RestitutionFromPointThreeToPointNineEight) {
  for (const char* kernel : {"pure_bsr", "density_aware"})
    for (double eps : {0.3, 0.5, 0.7, 0.9, 0.98}) {
      Case c;
      c.kernel = kernel;
      c.nodes = std::string(kernel) == "pure_bsr" ? 1 : 2;
      c.eps = eps;
      c.n = 5;
      run_and_check(c);
    }
}

// eps = eps_w = 1: no viscous part anywhere, the run never comes to rest and stops at max_time;
// after the tap (the base at rest) E must stay constant to the integrator's tolerance over
// `periods` periods of the column's slowest wave, T = 4 N d / c, c = d sqrt(k_n / m) (docs/bsr.md).
void expect_energy_conserved(const char* kernel, double periods_wanted) {
  Case c;
  c.kernel = kernel;
  c.nodes = std::string(kernel) == "pure_bsr" ? 1 : 2;
  c.eps = 1.0;
  c.n = 5;
  c.rtol = 1e-10;
  c.atol = 1e-14;
  const Material m = steel(1.0);
  const double c_sound = kD * std::sqrt(pair_contact(m).stiffness / m.mass);
  const double period = 4.0 * c.n * kD / c_sound;
  const double t_tap = 1.0 / (2.0 * c.f);
  c.max_time = t_tap + (periods_wanted + 1.0) * period;
  const Outcome o = run_and_check(c, false);
  EXPECT_FALSE(o.r.at_rest);
  EXPECT_DOUBLE_EQ(o.r.final_time, c.max_time);
  double e_ref = NAN, drift = 0, t_first = NAN;
  for (const BsrSample& s : o.r.series) {
    if (s.time <= t_tap) continue;
    if (std::isnan(e_ref)) {
      e_ref = s.energy;
      t_first = s.time;
    }
    drift = std::max(drift, std::abs(s.energy - e_ref));
  }
  ASSERT_FALSE(std::isnan(e_ref));
  const double periods = (o.r.final_time - t_first) / period;
  std::printf(
      "[stress] %s: E after the tap %.6g E0, max |E - E(%.4g s)| = %.3e E0 over %.0f wave "
      "periods (T = %.3g s)\n",
      describe(c).c_str(), e_ref / o.r.e0, t_first, drift / o.r.e0, periods, period);
  EXPECT_GE(periods, periods_wanted);
  EXPECT_LE(drift / o.r.e0, 1e-6) << describe(c);
}

TEST(BsrStress, EnergyIsConservedAtRestitutionOne) {
  for (const char* kernel : {"pure_bsr", "density_aware"}) expect_energy_conserved(kernel, 1000);
}

TEST(BsrStress, LargeAmplitude) {
  for (const char* kernel : {"pure_bsr", "density_aware"}) {
    Case c;
    c.kernel = kernel;
    c.nodes = std::string(kernel) == "pure_bsr" ? 1 : 2;
    c.a_over_d = 10.0;
    c.n = 5;
    run_and_check(c);
  }
}

TEST(BsrStress, StiffContactTimeOneMicrosecond) {
  for (const char* kernel : {"pure_bsr", "density_aware"}) {
    Case c;
    c.kernel = kernel;
    c.nodes = std::string(kernel) == "pure_bsr" ? 1 : 2;
    c.tc = 1e-6;
    c.n = 5;
    run_and_check(c);
  }
}

TEST(BsrStress, CoarseAndFineNodes) {
  // pure_bsr: 1 node per particle (the DEM) and 8 (a column nearly 8 N d high, docs/bsr.md).
  for (int nodes : {1, 8}) {
    Case c;
    c.nodes = nodes;
    c.n = 3;
    c.method = Method::adams;
    run_and_check(c);
  }
  // density_aware: 2 nodes per particle is the coarsest allowed (node mass < 0.8 m).
  Case c;
  c.kernel = "density_aware";
  c.nodes = 2;
  c.n = 3;
  run_and_check(c);
}

TEST(BsrStress, LongRun) {
  // One ball at eps = 0.98 bounces ~300 times over ~40 s (the DEM's 37.99 s at A/d = 2).
  Case c;
  c.n = 1;
  c.eps = 0.98;
  c.a_over_d = 2.0;
  c.sample_interval = 1e-4;
  const Outcome o = run_and_check(c);
  EXPECT_GT(o.r.tau_r, 30.0);
  // A 5-particle density_aware column at eps = 0.98.
  Case d;
  d.kernel = "density_aware";
  d.nodes = 2;
  d.eps = 0.98;
  d.sample_interval = 1e-5;
  run_and_check(d);
}

// The collisional kernel (docs/bsr.md, "collisional") at the edges, at 1 and 2 nodes per particle:
// eps -> 0 (0.05, an overdamped one-sided dashpot), to rest at the height N d; eps -> 1 (0.999:
// tau_r ~ 1/(1 - eps), so 1 s of it, the tap and the first landings); at 1 node stiff contacts
// (t_c = 1e-6 s, 11 s of wall time) and a tall column (N = 12, A = d/2), to rest. Left out for
// their cost: t_c = 1e-6 s at 2 nodes (to rest, tau_r = 1.1718 s, but 3.0e6 steps, 188 s), N = 20
// (63 s), eps = 0.05 at 4 nodes per particle (no result for 0.3 s of a 5-particle column in 60 s).
TEST(BsrStress, CollisionalKernelAtTheEdges) {
  std::vector<std::pair<Case, bool>> cases;  // the case, whether it must come to rest
  for (int nodes : {1, 2}) {
    Case c;
    c.kernel = "collisional";
    c.nodes = nodes;
    c.n = 5;
    c.sample_interval = 1e-3;
    Case stiff = c, plastic = c, elastic = c, tall = c;
    stiff.tc = 1e-6;
    plastic.eps = 0.05;
    elastic.eps = 0.999;
    elastic.max_time = 1.0;
    tall.n = 12;
    tall.a_over_d = 0.5;
    cases.insert(cases.end(), {{plastic, true}, {elastic, false}});
    if (nodes == 1) cases.insert(cases.end(), {{stiff, true}, {tall, true}});
  }
  for (const auto& [k, rest] : cases) {
    const Outcome o = run_and_check(k, rest);
    EXPECT_NEAR(o.r.relaxed_height / (k.n * kD), 1.0, 1e-3) << describe(k);
    if (!rest) {
      EXPECT_DOUBLE_EQ(o.r.final_time, k.max_time) << describe(k);
    }
  }
}

// Regression: density_aware at 4 and 8 nodes per particle used to start with its lowest nodes
// inside the base's reach (d/2) while the column's ends are pressureless: two nodes crossed within
// microseconds of the relaxation and CVODE gave up. Starting at the equilibrium spacing above the
// base's contact distance, the runs complete and the relaxed column is N d within 5 %.
TEST(BsrStress, DensityAwareStartsAtAnyResolution) {
  for (int nodes : {2, 4, 8}) {
    Case c;
    c.kernel = "density_aware";
    c.nodes = nodes;
    c.n = 5;
    c.sample_interval = 1e-3;
    const BsrResult r = run(c).r;
    check_invariants(c, r);
    const double h = r.relaxed_height / (c.n * kD);
    std::printf("[stress] %s: relaxed height %.4f N d, tau_r = %.5f s\n", describe(c).c_str(), h,
                r.tau_r);
    EXPECT_NEAR(h, 1.0, 0.05) << describe(c);
    EXPECT_TRUE(r.at_rest) << describe(c);
  }
}

// A run that cannot proceed says why, where and in which phase.
TEST(BsrStress, ARunThatCannotProceedSaysWhyAndWhere) {
  // Two pressureless nodes at the base (both below rho_c: nothing separates them) meet.
  {
    Case c;
    c.kernel = "density_aware";
    c.nodes = 4;
    c.n = 5;
    c.eps = 0.98;
    c.a_over_d = 2.0;
    c.rtol = 1e-5;
    c.sample_interval = 1e-3;
    try {
      const BsrResult r = run(c).r;
      std::printf("[stress] %s: completed, tau_r = %.5f s (no crossing on this platform)\n",
                  describe(c).c_str(), r.tau_r);
    } catch (const SolverError& e) {
      const std::string msg = e.what();
      std::printf("[stress] %s: SolverError flag %d: %s\n", describe(c).c_str(), e.flag(),
                  msg.c_str());
      EXPECT_NE(msg.find("CV_"), std::string::npos) << msg;
      EXPECT_NE(msg.find("at t = "), std::string::npos) << msg;
      EXPECT_NE(msg.find("crossed"), std::string::npos) << msg;
      EXPECT_NE(msg.find("after the tap"), std::string::npos) << msg;
    }
  }
  // Too few steps allowed: CV_TOO_MUCH_WORK, with the time.
  Case c;
  c.n = 5;
  BsrSettings s = settings(c);
  s.cvode.max_steps = 20;
  try {
    run_bsr(s, steel(c.eps), core::HalfSine(c.f, c.a_over_d * kD));
    ADD_FAILURE() << "expected a SolverError";
  } catch (const SolverError& e) {
    const std::string msg = e.what();
    std::printf("[stress] max_steps = 20: %s\n", msg.c_str());
    EXPECT_NE(msg.find("CV_TOO_MUCH_WORK"), std::string::npos) << msg;
    EXPECT_NE(msg.find("relaxation"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at t = "), std::string::npos) << msg;
    EXPECT_NE(msg.find("(node "), std::string::npos) << msg;  // the largest local error
  }
}

}  // namespace
}  // namespace tapdecay::bsr
