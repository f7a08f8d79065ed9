// The DEM's guards (include/tapdecay/dem/engine.hpp, core/guard.hpp): protocol.max_time ends a run
// in every phase and every scene, and the energy guard stops a run whose E(t) rises after the tap
// (or runs away during it) with a diagnostic and the last good state.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

DemParameters params(const std::vector<std::string>& sets) {
  return dem_parameters(core::Case::from_string("", "guards", sets));
}

// max_time inside the tap (a half sine of 1/(2f) = 16.7 ms), in the free flight after it, and
// long after it: the run ends there, not at rest, in each scene.
TEST(DemGuards, MaxTimeEndsTheRunInEveryPhaseAndScene) {
  const std::vector<std::vector<std::string>> scenes = {
      {"scene.type=column1d", "scene.n_particles=10"},
      {"scene.type=slot2d", "scene.n_particles=12", "scene.width_x_over_d=4",
       "protocol.relax_max_time=0.05", "contact.contact_time=1e-4"},
      {"scene.type=box3d", "scene.n_particles=16", "scene.width_x_over_d=3",
       "scene.width_y_over_d=3", "protocol.relax_max_time=0.05", "contact.contact_time=1e-4"}};
  for (const auto& scene : scenes)
    for (double max_time : {0.004, 0.03, 0.2}) {
      auto sets = scene;
      sets.push_back("protocol.max_time=" + std::to_string(max_time));
      const DemParameters p = params(sets);
      const TapResult r = run_dem(p);
      const std::string what = scene[0] + " max_time " + std::to_string(max_time);
      EXPECT_FALSE(r.at_rest) << what;
      EXPECT_FALSE(r.guard.stopped()) << what << ": " << r.guard.message;
      EXPECT_NEAR(r.final_time, max_time, p.dt) << what;
      EXPECT_LE(r.steps_plain, static_cast<std::int64_t>(std::ceil(max_time / p.dt))) << what;
    }
}

// A time step past velocity-Verlet's limit with allow_unstable: collisions gain energy and E(t)
// grew to 1153 E0 after the tap while the overlap guard saw nothing (exit 3, a normal-looking
// file).
TEST(DemGuards, EnergyRiseAfterTheTapStopsTheRunWithADiagnostic) {
  const DemParameters p = params({"integrator.dt_over_tc=0.5", "integrator.allow_unstable=true"});
  const TapResult r = run_dem(p);
  ASSERT_TRUE(r.guard.stopped());
  EXPECT_EQ(r.guard.status, "unstable");
  EXPECT_FALSE(r.at_rest);
  const std::string& m = r.guard.message;
  EXPECT_NE(m.find("t = "), std::string::npos) << m;
  EXPECT_NE(m.find(" E0"), std::string::npos) << m;
  EXPECT_NE(m.find("particle "), std::string::npos) << m;
  EXPECT_NE(m.find("largest kinetic energy"), std::string::npos) << m;
  EXPECT_NE(m.find("after the tap"), std::string::npos) << m;
  EXPECT_NE(m.find("integrator.max_energy_rise"), std::string::npos) << m;
  // Stopped long before it could run away (it reached 1153 E0 at z = 571 m), the saved state is
  // the last good one.
  EXPECT_LT(r.final_time, 1.0);
  EXPECT_LT(r.e_max, 4.0 * r.e0);
  EXPECT_NE(m.find("/final_state holds the last state that passed the guard, at t = "),
            std::string::npos)
      << m;
  ASSERT_EQ(r.final_z.size(), 10u);
  for (std::size_t i = 0; i < r.final_z.size(); ++i) {
    EXPECT_TRUE(std::isfinite(r.final_z[i]) && std::isfinite(r.final_v[i]));
    EXPECT_LT(std::abs(r.final_z[i]), 10.0);  // m
  }
}

TEST(DemGuards, EnergyRiseToleranceIsAKey) {
  // The same run with the guard opened wide runs on until the overlap guard stops it.
  const DemParameters p = params({"integrator.dt_over_tc=0.5", "integrator.allow_unstable=true",
                                  "integrator.max_energy_rise=1e6", "protocol.max_time=2"});
  TapResult r;
  try {
    r = run_dem(p);
  } catch (const SimulationError&) {
    return;  // the overlap guard
  }
  EXPECT_FALSE(r.guard.stopped()) << r.guard.message;
}

// Resolved contacts (the paper's t_c/50 and t_c/10) on the column and in a box: the guard stays
// silent, and the results do not depend on it.
TEST(DemGuards, StableRunsPassTheEnergyGuard) {
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {"scene.n_particles=10"},
           {"scene.n_particles=10", "integrator.dt_over_tc=0.1", "contact.restitution=0.5"},
           {"scene.n_particles=20", "contact.restitution=0.9", "tap.waveform=raised_cosine"},
           {"scene.type=box3d", "scene.n_particles=30", "scene.width_x_over_d=3",
            "scene.width_y_over_d=3", "protocol.relax_max_time=0.1", "protocol.max_time=0.3",
            "contact.friction=0.5", "contact.contact_time=1e-4", "tap.amplitude_over_d=0.5"}}) {
    const TapResult r = run_dem(params(sets));
    EXPECT_FALSE(r.guard.stopped()) << sets[0] << ": " << r.guard.message;
    auto loose = sets;
    loose.push_back("integrator.max_energy_rise=1e6");
    const TapResult l = run_dem(params(loose));
    EXPECT_TRUE(l.tau_r == r.tau_r || (std::isnan(l.tau_r) && std::isnan(r.tau_r)));
    EXPECT_EQ(l.final_z, r.final_z);
  }
}

}  // namespace
}  // namespace tapdecay::dem
