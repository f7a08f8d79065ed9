// The CLI's files under hostile conditions (docs/output.md, "Files are complete or absent"): a
// full disk (a file-size limit, `ulimit -f`), two processes at once, a sweep folder in use, a
// sweep folder moved. Run as subprocesses, like tests/app/test_cli.cpp.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/cli.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/io/files.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay {
namespace {

namespace fs = std::filesystem;

using Result = test::CliResult;
using test::contains;
using test::slurp;

class CliFiles : public test::CliTest {
 protected:
  CliFiles() : CliTest("tapdecay_cli_files_") {}
  // `tapdecay ARGS` after the shell command `setup` (e.g. "ulimit -f 60"); `tag` keeps the
  // capture files of runs at once apart.
  Result run(const std::string& args, const std::string& setup = "",
             const std::string& tag = "") const {
    test::CliOptions o;
    o.setup = setup;
    o.tag = tag;
    return CliTest::run(args, o);
  }
  // A small case whose run file holds ~150 kB (trajectories every 1e-4 s).
  fs::path write_case(const std::string& name, const std::string& extra = "") const {
    return CliTest::write_case(name, extra, 1e-4, "trajectories = true\n");
  }

  // The files under a folder (relative names, sorted), the lock file aside.
  static std::vector<std::string> files_in(const fs::path& folder) {
    std::vector<std::string> out;
    if (!fs::exists(folder)) return out;
    for (const auto& e : fs::recursive_directory_iterator(folder))
      if (e.is_regular_file() && e.path().filename() != io::FolderLock::kFileName)
        out.push_back(fs::relative(e.path(), folder).string());
    std::sort(out.begin(), out.end());
    return out;
  }
  static std::size_t count_containing(const std::vector<std::string>& names,
                                      const std::string& part) {
    return static_cast<std::size_t>(std::count_if(names.begin(), names.end(), [&](const auto& n) {
      return n.find(part) != std::string::npos;
    }));
  }
};

const std::string kTwoPoints = "[sweep.vary]\n\"scene.n_particles\" = [2, 3]\n";

TEST_F(CliFiles, RunOntoAFullDiskExitsOneNamingTheFileAndLeavesNothing) {
  const fs::path file = write_case("full.toml");
  // 60 kB: the run file (~150 kB) cannot be written; 20 kB: not even its first flush.
  for (const char* limit : {"20", "60"}) {
    const Result r = run("run -q '" + file.string() + "'", std::string("ulimit -f ") + limit);
    EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << "\n" << r.err;
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_TRUE(contains(r.err, "cannot write '" + (out_dir() / "full.h5").string() + "'"));
    EXPECT_TRUE(contains(r.err, "File too large"));
    EXPECT_FALSE(contains(r.out, "wrote"));
    EXPECT_EQ(files_in(out_dir()), std::vector<std::string>{}) << "limit " << limit;
  }
  // With room, the same case writes a file that opens.
  const Result ok = run("run -q '" + file.string() + "'", "ulimit -f 400");
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(files_in(out_dir()), (std::vector<std::string>{"full.h5", "full.summary.json"}));
  io::File f(out_dir() / "full.h5", io::File::Mode::read);
  EXPECT_EQ(f.attr_string("status"), "at_rest");
}

TEST_F(CliFiles, SweepOntoAFullDiskMarksThePointsFailedAndLeavesNoRunFile) {
  const fs::path file = write_case("swfull.toml", kTwoPoints);
  // 80 kB: too little for a run file (130-150 kB), room for the tables (35 kB).
  const Result r = run("sweep -j 2 '" + file.string() + "'", "ulimit -f 80");
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << "\n" << r.err;
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_FALSE(contains(r.err, "tau_r ="));  // no rest time for a point without its file
  EXPECT_TRUE(contains(r.err, "FAILED: cannot write '"));
  EXPECT_TRUE(contains(r.err, "File too large"));
  const auto files = files_in(out_dir() / "swfull");
  EXPECT_EQ(count_containing(files, "runs/"), 0u) << ::testing::PrintToString(files);
  EXPECT_EQ(count_containing(files, ".part"), 0u) << ::testing::PrintToString(files);
  // The tables are small enough to be written: every run failed.
  EXPECT_TRUE(contains(r.out, "2 runs: 0 ran, 0 done before, 2 failed")) << r.err;
  EXPECT_TRUE(fs::exists(out_dir() / "swfull" / "results.h5"));
  EXPECT_EQ(io::File(out_dir() / "swfull" / "results.h5", io::File::Mode::read)
                .read_strings("runs/status"),
            (std::vector<std::string>{"failed", "failed"}));
}

TEST_F(CliFiles, TwoIdenticalRunsAtOnceBothSucceed) {
  // 40 particles: long enough (~0.3 s) for the two to overlap.
  const fs::path file = write_case("twice.toml", "");
  const std::string args =
      "run -q '" + file.string() + "' --set scene.n_particles=40 --set output.trajectories=false";
  Result a, b;
  std::thread other([&] { b = run(args, "", "b"); });
  a = run(args, "", "a");
  other.join();
  EXPECT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(files_in(out_dir()), (std::vector<std::string>{"twice.h5", "twice.summary.json"}));
  io::File f(out_dir() / "twice.h5", io::File::Mode::read);
  EXPECT_EQ(f.attr_string("status"), "at_rest");
  EXPECT_EQ(f.open_group("summary").attr_integer("n_particles"), 40);
}

TEST_F(CliFiles, ASweepIntoAFolderInUseRefusesAndTouchesNothing) {
  const fs::path file = write_case("busy.toml", kTwoPoints);
  const fs::path folder = out_dir() / "busy";
  ASSERT_EQ(run("sweep -q '" + file.string() + "'").code, 0);
  const auto before = files_in(folder);
  std::vector<fs::file_time_type> times;
  for (const auto& f : before) times.push_back(fs::last_write_time(folder / f));
  {
    // This test process is the other sweep.
    auto held = std::make_unique<io::FolderLock>(folder, false);
    const Result r = run("sweep -q --force '" + file.string() + "'");
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_TRUE(contains(
        r.err, "'" + folder.string() + "' is in use by process " + std::to_string(::getpid())));
    EXPECT_EQ(files_in(folder), before);
    for (std::size_t i = 0; i < before.size(); ++i)
      EXPECT_EQ(fs::last_write_time(folder / before[i]), times[i]) << before[i];

    // --wait: waits until the holder lets go.
    Result waited;
    std::thread waiter([&] { waited = run("sweep -q --wait '" + file.string() + "'", "", "w"); });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    EXPECT_EQ(files_in(folder), before);
    held.reset();
    waiter.join();
    EXPECT_EQ(waited.code, 0) << waited.err;
    EXPECT_TRUE(contains(waited.err, "waiting for process " + std::to_string(::getpid())));
    EXPECT_TRUE(contains(waited.out, "2 runs: 0 ran, 2 done before"));
  }
}

TEST_F(CliFiles, AMovedSweepFolderIsReusedAChangedCaseRerun) {
  const fs::path file = write_case("moved.toml", kTwoPoints);
  const Result first = run("sweep -q '" + file.string() + "'");
  ASSERT_EQ(first.code, 0) << first.err;
  const fs::path old_folder = out_dir() / "moved", elsewhere = dir_ / "elsewhere";
  const std::string csv = slurp(old_folder / "results.csv"), runs = slurp(old_folder / "runs.csv");
  fs::create_directories(elsewhere);
  fs::rename(old_folder, elsewhere / "moved");
  const fs::path folder = elsewhere / "moved";
  // Part files left by writers that died: removed; one of a live writer (this process): kept.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  const std::string dead = "runs/p0000_m00.h5." + std::to_string(child) + "-0.part",
                    live = "runs/p0001_m00.h5." + std::to_string(::getpid()) + "-0.part";
  for (const std::string& name : {dead, live, std::string("results.h5.part")})
    std::ofstream(folder / name) << "partial";

  const std::string at = " --set 'output.directory=" + elsewhere.string() + "'";
  const Result again = run("sweep -q '" + file.string() + "'" + at);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_TRUE(contains(again.out, "2 runs: 0 ran, 2 done before, 0 failed"));
  EXPECT_EQ(slurp(folder / "results.csv"), csv);  // bit for bit
  EXPECT_EQ(slurp(folder / "runs.csv"), runs);
  EXPECT_FALSE(fs::exists(folder / dead));
  EXPECT_FALSE(fs::exists(folder / "results.h5.part"));
  EXPECT_TRUE(fs::exists(folder / live));
  fs::remove(folder / live);

  // output.write_file does not decide the content either; a physics key does.
  const Result renamed =
      run("sweep -q '" + file.string() + "'" + at + " --set output.write_file=false");
  EXPECT_TRUE(contains(renamed.out, "0 ran, 2 done before"));
  const Result changed =
      run("sweep -q '" + file.string() + "'" + at + " --set contact.restitution=0.6");
  ASSERT_EQ(changed.code, 0) << changed.err;
  EXPECT_TRUE(contains(changed.out, "2 runs: 2 ran, 0 done before"));
}

TEST_F(CliFiles, TheCaseHashLeavesOutWhereTheFileIsAndReadsOldFiles) {
  const core::Case c = core::Case::from_file(write_case("hash.toml"), {});
  const std::string h = app::case_hash(c);
  EXPECT_EQ(h.size(), 16u);
  EXPECT_EQ(app::case_hash(c.with("output.directory", std::string("elsewhere"))), h);
  EXPECT_EQ(app::case_hash(c.with("output.name", std::string("other"))), h);
  EXPECT_EQ(app::case_hash(c.with("output.write_file", false)), h);
  EXPECT_EQ(app::case_hash(c.with("sweep.jobs", std::int64_t{3})), h);
  EXPECT_NE(app::case_hash(c.with("contact.restitution", 0.6)), h);
  EXPECT_NE(app::case_hash(c.with("output.sample_interval", 1e-3)), h);  // the series change
  // A derived default set explicitly to its value is the same case.
  EXPECT_EQ(app::case_hash(c.with("contact.wall_restitution", 0.5)), h);

  const fs::path file = out_dir() / "hash.h5";
  (void)app::run_case(c, {file, nullptr});
  EXPECT_EQ(io::File(file, io::File::Mode::read).attr_string("case_hash"), h);
  EXPECT_EQ(app::read_case_hash(file), h);
  // A file of an older version, without case_hash: its stored case, hashed.
  {
    io::File f(file, io::File::Mode::read_write);
    ASSERT_GE(H5Adelete(f.id(), "case_hash"), 0);
  }
  ASSERT_FALSE(io::File(file, io::File::Mode::read).has_attr("case_hash"));
  EXPECT_EQ(app::read_case_hash(file), h);
  // ... whose case this version cannot load: no hash, so no reuse.
  {
    io::File f(file, io::File::Mode::read_write);
    f.attr("case", std::string("[scene]\nno_such_key = 1\n"));
  }
  EXPECT_EQ(app::read_case_hash(file), "");
}

}  // namespace
}  // namespace tapdecay
