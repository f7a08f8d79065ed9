// The continuum engine through the case file and run_case: scene.engine = "bsr" writes a complete
// run file whose summary matches the returned record, and pure_bsr with one node per particle gives
// the DEM's rest time (the same equations of motion, integrated by CVODE instead of
// velocity-Verlet).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::app {
namespace {

TEST(BsrEngine, RunsThroughTheCaseAndWritesARunFile) {
  std::random_device rd;
  const auto dir =
      std::filesystem::temp_directory_path() / ("tapdecay_bsr_" + std::to_string(rd()));
  const std::vector<std::string> base = {"scene.n_particles=1", "contact.restitution=0.9",
                                         "tap.amplitude_over_d=0.5", "output.sample_interval=1e-2"};
  auto sets = base;
  sets.push_back("scene.engine=bsr");
  const core::Case c = core::Case::from_string("", "bsr", sets);
  const auto file = dir / "bsr.h5";
  const RunRecord r = run_case(c, {file, nullptr});
  ASSERT_EQ(r.status, "at_rest");
  EXPECT_EQ(r.engine, "bsr");
  EXPECT_GT(r.cvode_steps, 0);
  EXPECT_NEAR(r.relaxed_height, 0.005, 1e-6);
  const RunRecord back = read_run_record(file);
  EXPECT_EQ(back.engine, "bsr");
  EXPECT_DOUBLE_EQ(back.tau_r, r.tau_r);
  EXPECT_EQ(back.cvode_steps, r.cvode_steps);
  EXPECT_FALSE(std::filesystem::exists(file.string() + ".part"));

  // One ball: the DEM's tau_r within its discretisation error (N > 2 is chaotic, docs/cases.md
  // "Sweeps").
  const RunRecord d = run_case(core::Case::from_string("", "dem", base), {});
  EXPECT_NEAR(r.tau_r / d.tau_r, 1.0, 2e-3);
  std::filesystem::remove_all(dir);
}

// Regression: the summary of a continuum run that is not at rest printed "t = nan s" (the DEM's
// steps times dt, which the continuum does not have).
TEST(BsrEngine, NotAtRestSummaryNamesTheEndTime) {
  const core::Case c = core::Case::from_string(
      "", "bsr", {"scene.engine=bsr", "scene.n_particles=1", "protocol.max_time=0.05"});
  const RunRecord r = run_case(c, {});
  ASSERT_EQ(r.status, "not_at_rest");
  EXPECT_NEAR(r.end_time, 0.05, 1e-9);
  EXPECT_NE(format_summary(r).find("not at rest by t = 0.05 s"), std::string::npos)
      << format_summary(r);
}

TEST(BsrEngine, InvalidKernelIsRefusedByTheCaseLoader) {
  EXPECT_THROW(core::Case::from_string("", "x", {"scene.engine=bsr", "bsr.kernel=lj"}), InputError);
}

// Regression: a box with engine = bsr ran a 1D column of all the box's particles.
TEST(BsrEngine, OnlyTheColumnIsAContinuumScene) {
  const core::Case c = core::Case::from_string(
      "", "x", {"scene.engine=bsr", "scene.type=box3d", "scene.n_particles=50"});
  try {
    validate_case(c);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.type"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_case(c, {}), InputError);
}

}  // namespace
}  // namespace tapdecay::app
