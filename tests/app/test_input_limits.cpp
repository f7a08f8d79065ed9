// Hostile input through the command line (src/cli/main.cpp) and prepare() (src/app/run.cpp,
// src/app/limits.cpp): every refusal exits 2 with a message naming the key or value and the bound,
// and writes nothing. One test per finding; each failed before the fix.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "support/cli.hpp"
#include "tapdecay/app/limits.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay {
namespace {

namespace fs = std::filesystem;

using Result = test::CliResult;
using test::contains;

class HostileInput : public test::CliTest {
 protected:
  HostileInput() : CliTest("tapdecay_hostile_") {}
  // `tapdecay ARGS`, killed after 60 s: a refusal must come at once.
  Result run(const std::string& args) const {
    test::CliOptions o;
    o.timeout_s = 60;
    return CliTest::run(args, o);
  }
};

// Finding 1: a case file that is a device, unreadable, deeply nested or too big.
TEST_F(HostileInput, CaseFilesThatAreNoCaseFilesExitTwo) {
  Result r = run("run /dev/zero" + out_set());
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "case file '/dev/zero' is not a regular file"));
  EXPECT_LT(r.seconds, 10.0);
  r = run("run -q /proc/self/mem" + out_set());  // read error: was a run of the defaults, exit 0
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "cannot read case file '/proc/self/mem': "));
  const fs::path deep = dir_ / "deep.toml";
  std::ofstream(deep) << "x = " << std::string(100000, '[') << std::string(100000, ']') << "\n";
  r = run("check " + q(deep));  // was a stack overflow (signal 11)
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "nested deeper than 64 levels at line 1"));
  EXPECT_LT(r.seconds, 10.0);
  EXPECT_FALSE(fs::exists(out_dir()));
}

// Finding 2: --set values that are not one TOML value.
TEST_F(HostileInput, SetValueThatIsNotOneValueExitsTwo) {
  const fs::path file = write_case("c.toml");
  Result r = run("run -q " + q(file) + " --set 'output.name=\"a'");  // was a file named "a.h5
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "--set \"output.name=\\\"a\": not a TOML value"));
  r = run("run -q " + q(file) + " --set 'scene.n_particles=2 5'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "--set"));
  EXPECT_FALSE(contains(r.err, file.string()));
  r = run("check " + q(file) + " --set 'scene=5'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "'scene' is a table of keys (scene.type, "));
  EXPECT_FALSE(fs::exists(out_dir()));
}

// Finding 3: every real key at either end of its range gives a case whose derived quantities are
// finite, or is refused as bad input; nothing ends in a NaN.
TEST_F(HostileInput, EveryRealKeyAtItsBoundsPreparesOrIsRefused) {
  const core::Case base = core::Case::from_string("[output]\nwrite_file = false\n", "t");
  int prepared = 0;
  for (const auto& spec : core::schema()) {
    if (spec.type != core::Type::real || spec.path.starts_with("sweep.")) continue;
    for (double x : {spec.min_exclusive ? std::nextafter(spec.min, spec.max) : spec.min,
                     spec.max_exclusive ? std::nextafter(spec.max, spec.min) : spec.max}) {
      for (const char* engine : {"dem", "bsr"}) {
        try {
          const core::Case c =
              base.with("scene.engine", core::Value{std::string(engine)}).with(spec.path, x);
          const app::PreparedRun p = app::prepare(c);
          if (!p.continuum) {
            EXPECT_TRUE(std::isfinite(p.dem.dt) && p.dem.dt > 0.0) << spec.path << " = " << x;
            EXPECT_TRUE(std::isfinite(p.dem.law.pair.stiffness)) << spec.path << " = " << x;
          }
          EXPECT_TRUE(std::isfinite(p.tap->peak_velocity()) && p.tap->peak_velocity() > 0.0)
              << spec.path << " = " << x;
          ++prepared;
        } catch (const InputError&) {
          // refused with a message: fine
        }
      }
    }
  }
  EXPECT_GT(prepared, 50);
  const Result r = run("run -q " + q(write_case("c.toml")) + " --set contact.contact_time=5e-324");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "contact.contact_time = 5e-324 is out of range: allowed [1e-09, 1]"));
}

// Finding 4: run names that would leave output.directory, and a case file's unsafe stem.
TEST_F(HostileInput, RunNamesStayInsideTheOutputFolder) {
  const fs::path file = write_case("c.toml");
  for (const char* name : {"../../x", "s/../../y", "/tmp/tapdecay_abs_name"}) {
    const Result r = run("run -q " + q(file) + " --set 'output.name=\"" + name + "\"'");
    EXPECT_EQ(r.code, 2) << name;
    EXPECT_TRUE(contains(r.err, "output.name = ")) << name;
  }
  const Result nul = run("run -q " + q(write_case("n.toml", "name = \"a\\u0000b\"\n")));
  EXPECT_EQ(nul.code, 2);
  EXPECT_TRUE(contains(nul.err, "holds the byte 0"));
  const Result stem = run("run -q " + q(write_case("bad name.toml")));
  EXPECT_EQ(stem.code, 2);
  EXPECT_TRUE(contains(stem.err, "named after the case file"));
  EXPECT_TRUE(contains(stem.err, "set output.name"));
  EXPECT_FALSE(fs::exists(out_dir()));
  EXPECT_FALSE(fs::exists(dir_ / "x.h5"));
  EXPECT_FALSE(fs::exists("/tmp/tapdecay_abs_name.h5"));
}

// Finding 5: a run's samples and a sweep's size, estimated and refused before anything runs.
TEST_F(HostileInput, OutputAndSweepSizeAreRefusedUpFront) {
  const fs::path file = write_case("c.toml");
  Result r =
      run("check " + q(file) + " --set output.sample_interval=1e-12 --set protocol.max_time=1000");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "output.sample_interval = 1e-12 s with protocol.max_time = 1000 s"));
  EXPECT_TRUE(contains(r.err, "samples of 60 bytes"));
  EXPECT_TRUE(contains(r.err, "(limit 8 GiB)"));
  EXPECT_TRUE(contains(r.err, "raise output.sample_interval or lower protocol.max_time"));
  r = run(
      "check " + q(file) +
      " --set scene.engine=bsr --set scene.n_particles=100000 --set bsr.nodes_per_particle=1000");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "1e+08 nodes, above the limit of 1e+07"));
  // 1024 x 1024 points: check accepted it, sweep died with bad_alloc after 6 GB.
  std::string shifts, eps;
  for (int k = 0; k < 1024; ++k) {
    const std::string sep = k ? ", " : "";
    shifts += sep;
    shifts += std::to_string(k * 1e-6);
    eps += sep;
    eps += std::to_string(0.1 + k * 8e-4);
  }
  const fs::path big =
      write_case("big.toml", "[sweep.vary]\n\"tap.amplitude_relative_shift\" = [" + shifts +
                                 "]\n\"contact.restitution\" = [" + eps + "]\n");
  r = run("check " + q(big));
  ASSERT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "the sweep has 1048576 points"));
  EXPECT_TRUE(contains(r.err, "above the limit of 100000 runs"));
  r = run("sweep -q " + q(big));
  EXPECT_EQ(r.code, 2);
  EXPECT_LT(r.seconds, 10.0);
  EXPECT_FALSE(fs::exists(out_dir()));
  // The estimate itself: trajectories of N particles, two doubles each in a column.
  const core::Case c = core::Case::from_string(
      "[scene]\nn_particles = 100\n[output]\ntrajectories = true\nsample_interval = 0.5\n"
      "[protocol]\nmax_time = 10\n",
      "t");
  const app::OutputEstimate e = app::estimate_output(c);
  EXPECT_EQ(e.run_time, 10.0);  // max_time: 100 tau_r of this column is longer
  EXPECT_EQ(e.samples, 21.0);
  EXPECT_EQ(e.bytes_per_sample, 8.0 * (7.5 + 200.0));
}

// Finding 6: cg --set changing the run's data, cg on a file that is no run file, keys the column
// cannot honour, and BSR parameters out of range.
TEST_F(HostileInput, CgInputAndColumnKeysAndBsrParameters) {
  const fs::path file = write_case("c.toml", "trajectories = true\n");
  ASSERT_EQ(run("run -q " + q(file)).code, 0);
  const fs::path h5 = out_dir() / "c.h5";
  ASSERT_TRUE(fs::exists(h5));
  Result r = run("cg " + q(h5) + " -o " + q(dir_ / "n5.cg.h5") + " --set scene.n_particles=5");
  EXPECT_EQ(r.code, 2);  // was accepted, recording N = 5 for data of 10
  EXPECT_TRUE(contains(r.err, "may change only coarse_grain.* keys; 'scene.n_particles'"));
  EXPECT_FALSE(fs::exists(dir_ / "n5.cg.h5"));
  EXPECT_EQ(
      run("cg " + q(h5) + " -o " + q(dir_ / "ok.cg.h5") + " --set coarse_grain.width_over_d=1")
          .code,
      0);
  const fs::path text = dir_ / "text.h5";
  std::ofstream(text) << "not hdf5\n";
  r = run("cg " + q(text) + " -o " + q(dir_ / "t.cg.h5"));
  EXPECT_EQ(r.code, 2);  // was 1
  EXPECT_TRUE(contains(r.err, text.string() + ": not a readable tapdecay run file"));
  const fs::path cut = dir_ / "cut.h5";
  fs::copy_file(h5, cut);
  fs::resize_file(cut, fs::file_size(h5) / 2);
  r = run("cg " + q(cut) + " -o " + q(dir_ / "cut.cg.h5"));
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, cut.string()));

  for (const char* set :
       {"contact.friction=0.5", "walls.friction=0.2", "scene.lateral_boundary=periodic"}) {
    r = run("check " + q(file) + " --set " + set);
    EXPECT_EQ(r.code, 2) << set;
    EXPECT_TRUE(contains(r.err, "scene.type = \"column1d\"")) << set;
    EXPECT_TRUE(contains(r.err, std::string(set).substr(0, std::string(set).find('=')))) << set;
  }
  const std::string bsr = " --set scene.engine=bsr --set 'bsr.wall_parameters=\"";
  r = run("check " + q(file) + bsr + "contact_distance = 0\"'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "bsr.wall_parameters: contact_distance = 0"));
  r = run("check " + q(file) + bsr + "stiffness = 1e-300\"'");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, "bsr.wall_parameters: stiffness = 1"));
  EXPECT_TRUE(contains(r.err, "e-300 is out of range: allowed ["));
  EXPECT_EQ(run("check " + q(file) + bsr + "damping = 0\"'").code, 0);
}

}  // namespace
}  // namespace tapdecay
