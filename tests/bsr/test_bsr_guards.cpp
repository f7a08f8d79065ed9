// The continuum engine's guards (include/tapdecay/bsr/engine.hpp): protocol.max_time ends a run in
// whichever phase it falls, the tap's included, on both grids; the Eq. 17 budget error past
// bsr.max_budget_error stops the run early with status budget_exceeded.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr {
namespace {

core::TapResult run(const std::vector<std::string>& sets, double frequency = 0.0) {
  auto all = sets;
  all.push_back("scene.engine=bsr");
  const core::Case c = core::Case::from_string("", "guards", all);
  const BsrSettings s = case_settings(c);
  const Material m = case_material(c);
  const double f = frequency > 0.0 ? frequency : c.real("tap.frequency");
  const auto tap =
      core::make_waveform(c.string("tap.waveform"), f, c.real("tap.amplitude_over_d") * m.diameter);
  return find_kernel(s.kernel).run(s, m, *tap, nullptr, {}).result;
}

const std::vector<std::vector<std::string>> kGrids = {
    {"scene.n_particles=3", "bsr.kernel=pure_bsr"},
    {"scene.n_particles=3", "bsr.kernel=density_aware", "bsr.discretisation=eulerian",
     "bsr.nodes_per_particle=4", "contact.restitution=0.9", "tap.amplitude_over_d=1"}};

// The engine ran the tap's segment to its end whatever protocol.max_time said (max_time 0.3 s with
// a 5 s tap stopped at 5 s; a tap of f = 1e-300 never ended).
TEST(BsrGuards, MaxTimeEndsTheRunDuringTheTapOnBothGrids) {
  for (const auto& grid : kGrids)
    for (double max_time : {0.002, 0.012}) {  // the half sine lasts 1/(2f) = 16.7 ms
      auto sets = grid;
      sets.push_back("protocol.max_time=" + std::to_string(max_time));
      const core::TapResult r = run(sets);
      const std::string what = grid.back() + " max_time " + std::to_string(max_time);
      EXPECT_FALSE(r.at_rest) << what;
      EXPECT_FALSE(r.guard.stopped()) << what << ": " << r.guard.message;
      EXPECT_DOUBLE_EQ(r.final_time, max_time) << what;
    }
}

// A tap of 500 s (f = 1e-3 Hz) that lifts the column all along, so that it cannot be at rest
// before the tap ends: it ran for 500 s of CVODE steps; the clock ends it now. At f = 1e-300 the
// tap never ended (E0 then underflows to 0, so only a bound on time can end it).
TEST(BsrGuards, MaxTimeEndsATapThatWouldNeverEnd) {
  for (const auto& grid : kGrids) {
    auto sets = grid;
    // E0 is tiny at this frequency: the budget in E0 is not what this test is about.
    sets.insert(sets.end(), {"protocol.max_time=0.003", "bsr.energy_budget=false"});
    const core::TapResult r = run(sets, 1e-3);
    // On the Eulerian grid E(t) is back within 1e-5 E0 (E0 is tiny here) after a few steps of so
    // slow a lift, which counts as rest: only the Lagrangian column must run to max_time.
    if (grid.size() == 2) {
      EXPECT_FALSE(r.at_rest) << grid.back();
      EXPECT_DOUBLE_EQ(r.final_time, 0.003) << grid.back();
    }
    EXPECT_LE(r.final_time, 0.003) << grid.back();
    EXPECT_LE(run(sets, 1e-300).final_time, 0.003) << grid.back();
  }
}

TEST(BsrGuards, MaxTimeAfterTheTapStillEndsThere) {
  for (const auto& grid : kGrids) {
    auto sets = grid;
    sets.push_back("protocol.max_time=0.03");
    const core::TapResult r = run(sets);
    EXPECT_FALSE(r.at_rest) << grid.back();
    EXPECT_DOUBLE_EQ(r.final_time, 0.03) << grid.back();
  }
}

// CVODE at rtol 0.9, atol 0.1 on the stiff pure_bsr column: the budget error reached 5.8e4 E0 and
// the run was saved without a word. Now it stops at the first step past the bound.
TEST(BsrGuards, RunawayBudgetStopsTheRunEarly) {
  const std::vector<std::string> loose = {"scene.n_particles=3", "bsr.kernel=pure_bsr",
                                          "bsr.rtol=0.9", "bsr.atol=0.1", "protocol.max_time=0.5"};
  const core::TapResult r = run(loose);
  ASSERT_TRUE(r.guard.stopped());
  EXPECT_EQ(r.guard.status, "budget_exceeded");
  EXPECT_FALSE(r.at_rest);
  EXPECT_LT(r.final_time, 0.01);
  EXPECT_GT(r.energy_budget_residual, 1.0);
  EXPECT_LT(r.energy_budget_residual, 1e3);  // stopped early, not at 5.8e4 E0
  const std::string& m = r.guard.message;
  EXPECT_NE(m.find("t = "), std::string::npos) << m;
  EXPECT_NE(m.find("bsr.max_budget_error"), std::string::npos) << m;
  EXPECT_NE(m.find("bsr.rtol"), std::string::npos) << m;

  // The bound is the key's: opened wide, the same run goes on to max_time.
  auto wide = loose;
  wide.push_back("bsr.max_budget_error=1e12");
  const core::TapResult w = run(wide);
  EXPECT_FALSE(w.guard.stopped());
  EXPECT_DOUBLE_EQ(w.final_time, 0.5);
  EXPECT_GT(w.energy_budget_residual, 135.0);
}

TEST(BsrGuards, BothGridsAtTheirDefaultsKeepTheBudget) {
  for (const auto& grid : kGrids) {
    auto sets = grid;
    sets.push_back("protocol.max_time=0.1");
    const core::TapResult r = run(sets);
    EXPECT_FALSE(r.guard.stopped()) << grid.back() << ": " << r.guard.message;
    EXPECT_LT(r.energy_budget_residual, 0.5) << grid.back();
  }
}

}  // namespace
}  // namespace tapdecay::bsr
