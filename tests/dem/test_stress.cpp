// Stability stress suite (label "stress"): eps from 0.1 to 1, A/d up to 10, N up to 100, and dt
// near and past the stability limit. In every run: no NaN, the energy never exceeds what the tap
// can inject, and a run either comes to rest, reaches max_time, or stops with a diagnostic naming
// where and why.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

DemParameters params(const std::vector<std::string>& sets) {
  return dem_parameters(core::Case::from_string("", "stress", sets));
}

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

// The tap cannot give the bed more than a perfectly elastic strike by the base at v_peak:
// (1 + 1)^2 E0 per particle in the centre-of-mass frame; allow a margin for the elastic energy.
void expect_sane(const TapResult& r, const std::string& what) {
  EXPECT_TRUE(std::isfinite(r.e_max)) << what;
  EXPECT_LE(r.e_max, 4.5 * r.e0) << what;
  for (double z : r.final_z) EXPECT_TRUE(std::isfinite(z)) << what;
  for (double v : r.final_v) EXPECT_TRUE(std::isfinite(v)) << what;
}

TEST(Stress, RestitutionFrom0p1To1) {
  for (double eps : {0.1, 0.3, 0.5, 0.7, 0.9, 0.99}) {
    for (int n : {1, 5, 20}) {
      const std::string what = "eps " + num(eps) + " N " + std::to_string(n);
      const auto p = params({"contact.restitution=" + num(eps),
                             "scene.n_particles=" + std::to_string(n), "tap.amplitude_over_d=1"});
      const TapResult r = run_dem(p);
      expect_sane(r, what);
      EXPECT_TRUE(r.at_rest) << what;
      EXPECT_GT(r.tau_r, 0.0) << what;
    }
  }
}

TEST(Stress, ElasticColumnNeverComesToRestAndStaysBounded) {
  for (int n : {1, 5}) {
    const auto p = params({"contact.restitution=1", "scene.n_particles=" + std::to_string(n),
                           "tap.amplitude_over_d=1", "protocol.max_time=5"});
    const TapResult r = run_dem(p);
    expect_sane(r, "eps 1 N " + std::to_string(n));
    EXPECT_FALSE(r.at_rest);
  }
}

TEST(Stress, LargeAmplitudeAndManyParticles) {
  for (int n : {1, 20, 100}) {
    const auto p = params({"contact.restitution=0.9", "scene.n_particles=" + std::to_string(n),
                           "tap.amplitude_over_d=10"});
    const TapResult r = run_dem(p);
    expect_sane(r, "A/d 10 N " + std::to_string(n));
    EXPECT_TRUE(r.at_rest) << n;
  }
}

TEST(Stress, ManyParticlesLowAndHighRestitution) {
  for (double eps : {0.5, 0.98}) {
    const auto p = params(
        {"contact.restitution=" + num(eps), "scene.n_particles=100", "tap.amplitude_over_d=2"});
    const TapResult r = run_dem(p);
    expect_sane(r, "N 100 eps " + num(eps));
    EXPECT_TRUE(r.at_rest);
  }
}

TEST(Stress, StepNearTheStabilityLimitStaysFinite) {
  // 0.9 of the linear stability limit: a contact is 2-5 steps long, collisions can gain energy
  // (restitution above 1 for some entry phases, see docs/model.md), but the run stays finite and
  // ends at rest or at max_time. The energy bound holds only for resolved contacts (next test).
  for (double eps : {0.1, 0.5, 0.9, 1.0}) {
    for (int n : {1, 10}) {
      auto base =
          params({"contact.restitution=" + num(eps), "scene.n_particles=" + std::to_string(n)});
      const double limit =
          std::visit([](const auto& s) { return s.stability_limit(); }, make_scene(base));
      const double dt_over_tc = 0.9 * limit / base.contact_time;
      const auto p =
          params({"contact.restitution=" + num(eps), "scene.n_particles=" + std::to_string(n),
                  "integrator.dt_over_tc=" + num(dt_over_tc), "protocol.max_time=20"});
      const std::string what = "eps " + num(eps) + " N " + std::to_string(n);
      TapResult r;
      ASSERT_NO_THROW(r = run_dem(p)) << what;
      EXPECT_TRUE(std::isfinite(r.e_max)) << what;
      for (double z : r.final_z) EXPECT_TRUE(std::isfinite(z)) << what;
    }
  }
}

TEST(Stress, TenStepsPerContactKeepTheEnergyBounded) {
  for (double eps : {0.1, 0.5, 0.9, 1.0}) {
    for (int n : {1, 10}) {
      const auto p =
          params({"contact.restitution=" + num(eps), "scene.n_particles=" + std::to_string(n),
                  "integrator.dt_over_tc=0.1", "protocol.max_time=20"});
      expect_sane(run_dem(p), "dt t_c/10, eps " + num(eps) + " N " + std::to_string(n));
    }
  }
}

TEST(Stress, StepPastTheLimitIsRefusedWithTheLimit) {
  try {
    params({"scene.n_particles=5", "integrator.dt_over_tc=0.6"});
    FAIL() << "dt past the limit was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("stability limit"), std::string::npos) << msg;
    EXPECT_NE(msg.find("integrator.dt_over_tc"), std::string::npos) << msg;
    EXPECT_NE(msg.find("dt_over_tc <= 0.446"), std::string::npos) << msg;  // eps = 0.98 chain
  }
}

TEST(Stress, RunPastTheLimitStopsWithADiagnostic) {
  // Forced past the limit, the chain blows up; the run must stop with where and why, not garbage.
  const auto p = params(
      {"scene.n_particles=10", "integrator.dt_over_tc=0.9", "integrator.allow_unstable=true"});
  try {
    run_dem(p);
    FAIL() << "an unstable run completed";
  } catch (const SimulationError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("t = "), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("particle") != std::string::npos) << msg;
    EXPECT_TRUE(msg.find("overlap") != std::string::npos ||
                msg.find("non-finite") != std::string::npos)
        << msg;
  }
}

}  // namespace
}  // namespace tapdecay::dem
