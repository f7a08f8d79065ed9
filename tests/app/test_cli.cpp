// The command-line interface (src/cli/main.cpp), run as a subprocess: exit codes (0 ok, 1 a run
// failed, 2 invalid input, 3 not at rest by protocol.max_time), messages and the files it writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"

namespace tapdecay {
namespace {

namespace fs = std::filesystem;

using Result = test::CliResult;
using test::contains;
using test::slurp;

class Cli : public test::CliTest {};

TEST_F(Cli, BadKeyExitsTwoNamesKeyAndSuggestionAndWritesNothing) {
  const fs::path file = dir_ / "bad.toml";
  {
    std::ofstream f(file);
    f << "[contact]\nrestitutin = 0.5\n[output]\ndirectory = \"" << out_dir().string() << "\"\n";
  }
  for (const char* cmd : {"run", "check", "sweep"}) {
    const Result r = run(std::string(cmd) + " '" + file.string() + "'");
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, "contact.restitutin")) << cmd;
    EXPECT_TRUE(contains(r.err, "did you mean 'contact.restitution'")) << cmd;
  }
  EXPECT_FALSE(fs::exists(out_dir()));
  // A bad --set on a good file, too.
  const Result s =
      run("run '" + write_case("good.toml").string() + "' --set particles.diametr=0.004");
  EXPECT_EQ(s.code, 2);
  EXPECT_TRUE(contains(s.err, "particles.diameter"));
  EXPECT_FALSE(fs::exists(out_dir()));
}

TEST_F(Cli, CommandLineErrorsExitTwo) {
  EXPECT_EQ(run("").code, 2);  // a subcommand is required
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("run '" + (dir_ / "missing.toml").string() + "'").code, 2);
  EXPECT_EQ(run("theory --n 1:x").code, 2);
  EXPECT_EQ(run("theory --n 0").code, 2);
  EXPECT_EQ(run("--version").code, 0);
}

TEST_F(Cli, CheckPrintsTheResolvedToml) {
  const fs::path file = write_case("c.toml");
  const Result r = run("check '" + file.string() + "' --set scene.n_particles=2");
  ASSERT_EQ(r.code, 0) << r.err;
  const core::Case printed = core::Case::from_string(r.out, "stdout");
  const core::Case direct = core::Case::from_file(file, {"scene.n_particles=2"});
  for (const auto& spec : core::schema())
    EXPECT_EQ(printed.value(spec.path), direct.value(spec.path)) << spec.path;
  EXPECT_EQ(printed.integer("scene.n_particles"), 2);
  EXPECT_TRUE(contains(r.out, "wall_restitution = 0.5"));  // the derived default, resolved
  EXPECT_FALSE(fs::exists(out_dir()));                     // check runs nothing

  // check also cross-checks the stability limit.
  const Result u = run("check '" + file.string() + "' --set integrator.dt_over_tc=0.9");
  EXPECT_EQ(u.code, 2);
  EXPECT_TRUE(contains(u.err, "stability limit"));
}

TEST_F(Cli, SchemaMarkdownListsEveryKey) {
  const Result r = run("schema --markdown");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "| key |"));
  for (const auto& spec : core::schema()) {
    EXPECT_TRUE(contains(r.out, "| `" + std::string(spec.path) + "` |"));
    EXPECT_TRUE(contains(r.out, spec.allowed())) << spec.path;
  }
  const Result plain = run("schema");
  ASSERT_EQ(plain.code, 0);
  for (const auto& spec : core::schema()) EXPECT_TRUE(contains(plain.out, std::string(spec.path)));
}

TEST_F(Cli, RunWritesTheFileAndTheSummary) {
  const fs::path file = write_case("tiny.toml");
  const Result r = run("run -q '" + file.string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "rest time"));
  EXPECT_TRUE(fs::exists(out_dir() / "tiny.h5"));
  EXPECT_TRUE(fs::exists(out_dir() / "tiny.summary.json"));
  EXPECT_FALSE(fs::exists(out_dir() / "tiny.h5.part"));
  const std::string json = slurp(out_dir() / "tiny.summary.json");
  EXPECT_TRUE(contains(json, "\"status\": \"at_rest\""));
  EXPECT_TRUE(contains(json, "\"n_particles\": 3"));
  EXPECT_TRUE(contains(r.out, (out_dir() / "tiny.h5").string()));

  // output.name names the file; output.write_file = false writes none.
  EXPECT_EQ(run("run -q '" + file.string() + "' --set output.name=other").code, 0);
  EXPECT_TRUE(fs::exists(out_dir() / "other.h5"));
  const Result none =
      run("run -q '" + file.string() + "' --set output.name=none --set output.write_file=false");
  EXPECT_EQ(none.code, 0);
  EXPECT_FALSE(fs::exists(out_dir() / "none.h5"));
  EXPECT_FALSE(fs::exists(out_dir() / "none.summary.json"));
}

TEST_F(Cli, RunNotAtRestExitsThree) {
  const fs::path file = write_case("short.toml", "");
  const Result r = run("run -q '" + file.string() + "' --set protocol.max_time=0.01");
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_TRUE(contains(r.out, "not at rest"));
  EXPECT_TRUE(fs::exists(out_dir() / "short.h5"));  // the run is still recorded
}

TEST_F(Cli, RunThatBlowsUpExitsOne) {
  const fs::path file = write_case("blow.toml");
  const Result r = run("run -q '" + file.string() +
                       "' --set integrator.allow_unstable=true --set integrator.dt_over_tc=0.9");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "particle"));
  EXPECT_FALSE(fs::exists(out_dir() / "blow.h5"));
  EXPECT_FALSE(fs::exists(out_dir() / "blow.h5.part"));
}

TEST_F(Cli, RunWithACoarseButStableStepWarns) {
  // docs/cases.md: a time step above t_c/10 is accepted with a warning.
  const fs::path file = write_case("coarse.toml");
  const Result r = run("run -q '" + file.string() + "' --set integrator.dt_over_tc=0.2");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "warning"));
  EXPECT_TRUE(contains(r.err, "integrator.dt_over_tc"));
  EXPECT_TRUE(contains(r.out, "rest time"));
}

TEST_F(Cli, TheoryPrintsOneRowPerN) {
  const Result r = run("theory --n 1:3");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::regex row(R"(^\s*(\d+)\s+\S+\s+\S+\s+\S+\s*$)");
  std::vector<int> ns;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_match(line, m, row)) ns.push_back(std::stoi(m[1]));
  }
  EXPECT_EQ(ns, (std::vector<int>{1, 2, 3})) << r.out;
  const Result list = run("theory '" + write_case("t.toml").string() + "' --n 2,5");
  ASSERT_EQ(list.code, 0) << list.err;
  EXPECT_TRUE(contains(list.out, "eps = 0.5"));
}

TEST_F(Cli, SweepWithoutVaryExitsTwo) {
  const Result r = run("sweep '" + write_case("novary.toml").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "sweep.vary"));
  EXPECT_FALSE(fs::exists(out_dir()));
}

TEST_F(Cli, SweepRunsAndReportsFailures) {
  const fs::path ok = write_case("sw.toml", "[sweep.vary]\n\"scene.n_particles\" = [1, 2]\n");
  const Result r = run("sweep -q -j 2 '" + ok.string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out_dir() / "sw" / "results.h5"));
  EXPECT_TRUE(contains(r.out, "2 runs"));
  const fs::path bad = write_case("swbad.toml",
                                  "[integrator]\nallow_unstable = true\n"
                                  "[sweep.vary]\n\"integrator.dt_over_tc\" = [0.02, 0.9]\n");
  const Result f = run("sweep -q '" + bad.string() + "'");
  EXPECT_EQ(f.code, 1) << f.out << f.err;
  EXPECT_TRUE(contains(f.err, "FAILED"));
  EXPECT_TRUE(fs::exists(out_dir() / "swbad" / "results.h5"));
}

// integrator.dt_over_tc = 0.5 with allow_unstable: E(t) grew to 1153 E0 after the tap and the run
// ended with exit 3 and a normal-looking file. The energy guard stops it: exit 1, a diagnostic
// naming the time and a particle, and the run file with status unstable.
TEST_F(Cli, EnergyGuardStopsARunawayWithExitOneAndKeepsTheFile) {
  const fs::path file = write_case("runaway.toml");
  const Result r = run("run -q '" + file.string() +
                       "' --set scene.n_particles=10 --set contact.restitution=0.98 "
                       "--set tap.amplitude_over_d=2 --set integrator.allow_unstable=true "
                       "--set integrator.dt_over_tc=0.5");
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "energy guard")) << r.err;
  EXPECT_TRUE(contains(r.err, "particle ")) << r.err;
  EXPECT_TRUE(contains(r.err, "t = ")) << r.err;
  EXPECT_TRUE(contains(r.out, "status unstable")) << r.out;
  ASSERT_TRUE(fs::exists(out_dir() / "runaway.h5"));
  const app::RunRecord back = app::read_run_record(out_dir() / "runaway.h5");
  EXPECT_EQ(back.status, "unstable");
  EXPECT_TRUE(contains(back.message, "energy guard")) << back.message;
  EXPECT_TRUE(contains(slurp(out_dir() / "runaway.summary.json"), "\"unstable\""));
}

// The continuum saved runs whose Eq. 17 budget error was 135 to 1e5 E0 without a word.
TEST_F(Cli, BudgetGuardStopsTheContinuumWithExitOne) {
  const fs::path file = write_case("budget.toml");
  const std::string sets =
      " --set scene.engine=bsr --set bsr.kernel=pure_bsr --set bsr.rtol=0.9 --set bsr.atol=0.1";
  const Result r = run("run -q '" + file.string() + "'" + sets);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(contains(r.err, "bsr.max_budget_error")) << r.err;
  const app::RunRecord back = app::read_run_record(out_dir() / "budget.h5");
  EXPECT_EQ(back.status, "budget_exceeded");
  EXPECT_GT(back.energy_budget_residual, 1.0);
  // The bound is the key's (opened wide, the run ends as it did before the guard).
  const Result w = run("run -q '" + file.string() + "'" + sets +
                       " --set bsr.max_budget_error=1e12 --set protocol.max_time=0.5");
  EXPECT_TRUE(w.code == 0 || w.code == 3) << w.out << w.err;
  EXPECT_NE(app::read_run_record(out_dir() / "budget.h5").status, "budget_exceeded");
}

// The continuum ran the tap's segment to its end whatever protocol.max_time said.
TEST_F(Cli, ContinuumStopsAtMaxTimeDuringTheTap) {
  const fs::path file = write_case("slow.toml");
  // E0 is tiny next to the lift of so slow a tap: the budget guard (in E0) would stop it first.
  const Result r = run("run -q '" + file.string() +
                       "' --set scene.engine=bsr --set scene.n_particles=1 --set tap.frequency=0.1 "
                       "--set protocol.max_time=0.05 --set bsr.max_budget_error=1e6");
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_NEAR(app::read_run_record(out_dir() / "slow.h5").end_time, 0.05, 1e-12);
}

}  // namespace
}  // namespace tapdecay
