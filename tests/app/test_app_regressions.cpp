// Regression tests for run and sweep bugs (each comment says which).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "tapdecay/app/run.hpp"
#include "tapdecay/app/sweep.hpp"
#include "tapdecay/core/case.hpp"

namespace tapdecay::app {
namespace {

namespace fs = std::filesystem;

// run.hpp: RunRecord is "what /summary of a run file holds". run_case() writes wall_time_s into
// /summary, then overwrites rec.wall_time_s after the rename, so the record it returns (and the
// CLI's FILE.summary.json, written from it) disagrees with the file it wrote.
TEST(AppKnownBugs, ReturnedRecordEqualsTheStoredSummary) {
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() /
                       ("tapdecay_app_bug_" + std::to_string(rd()) + "_" + std::to_string(rd()));
  const core::Case c = core::Case::from_string(
      "[scene]\nn_particles = 3\n[contact]\nrestitution = 0.5\n[tap]\namplitude_over_d = 0.3\n"
      "[protocol]\nmax_time = 2.0\n",
      "tiny.toml");
  const RunRecord rec = run_case(c, {dir / "run.h5", nullptr});
  const RunRecord back = read_run_record(dir / "run.h5");
  EXPECT_EQ(back.wall_time_s, rec.wall_time_s);
  fs::remove_all(dir);
}

// sweep.hpp: "points already done are read back, not rerun". Each run file stores
// without_sweep().to_toml(), which still holds sweep.ensemble, sweep.perturbation and sweep.jobs,
// and reuse needs that text to match: growing the ensemble from 2 to 3 members reruns the 4 runs
// already done (members 0 and 1 of each point have the same physics), and changing only sweep.jobs
// (how many threads) reruns everything.
TEST(AppKnownBugs, SweepReusesRunsWhenOnlyTheEnsembleOrJobsChange) {
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() /
                       ("tapdecay_app_bug_" + std::to_string(rd()) + "_" + std::to_string(rd()));
  const std::string toml =
      "[scene]\nn_particles = 2\n[contact]\nrestitution = 0.5\n[tap]\namplitude_over_d = 0.3\n"
      "[protocol]\nmax_time = 2.0\n[output]\nname = \"sw\"\nsample_interval = 0.0\ndirectory = \"" +
      dir.string() + "\"\n[sweep]\nensemble = 2\n[sweep.vary]\n\"scene.n_particles\" = [1, 2]\n";
  const SweepResult first = run_sweep(core::Case::from_string(toml, "sw.toml"), {1, true, false});
  ASSERT_EQ(first.ran, 4u);
  const SweepResult grown =
      run_sweep(core::Case::from_string(toml, "sw.toml", {"sweep.ensemble=3"}), {1, true, false});
  EXPECT_EQ(grown.reused, 4u);
  EXPECT_EQ(grown.ran, 2u);
  const SweepResult jobs =
      run_sweep(core::Case::from_string(toml, "sw.toml", {"sweep.ensemble=3", "sweep.jobs=1"}),
                {1, true, false});
  EXPECT_EQ(jobs.reused, 6u);
  EXPECT_EQ(jobs.ran, 0u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tapdecay::app
