// Sweeps in shards (app/shard.hpp, docs/output.md "A sweep in shards"), through the CLI: a sweep
// run as --shard 1/3, 2/3, 3/3 into three folders and merged writes the one-machine sweep's
// results.csv, /points and /fits bit for bit, and its runs.csv but for the wall times (the second
// method is the one-machine `tapdecay sweep` itself); a missing shard, a conflicting copy and bad
// --shard values are refused; a shard killed (SIGKILL) and rerun resumes from its checkpoints.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/app/shard.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::app {
namespace {

namespace fs = std::filesystem;
using Dump = std::map<std::string, std::string>;  // dataset or attribute path -> raw bytes

using test::slurp;

std::string raw(hid_t obj, bool attribute) {
  const hid_t type = attribute ? H5Aget_type(obj) : H5Dget_type(obj);
  const hid_t space = attribute ? H5Aget_space(obj) : H5Dget_space(obj);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  std::string out;
  if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) > 0) {
    std::vector<char*> p(n, nullptr);
    if (n > 0)
      attribute ? H5Aread(obj, type, p.data())
                : H5Dread(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
    for (char* s : p) out += std::string(s ? s : "") + '\0';
    if (n > 0) H5Dvlen_reclaim(type, space, H5P_DEFAULT, p.data());
  } else {
    out.assign(n * H5Tget_size(type), '\0');
    if (n > 0)
      attribute ? H5Aread(obj, type, out.data())
                : H5Dread(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  }
  H5Sclose(space), H5Tclose(type);
  return out;
}

herr_t on_attr(hid_t obj, const char* name, const H5A_info_t*, void* data) {
  auto* d = static_cast<std::pair<Dump*, std::string>*>(data);
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  (*d->first)[d->second + "@" + name] = raw(a, true);
  H5Aclose(a);
  return 0;
}

// Every dataset and attribute of one group of an HDF5 file, as raw bytes.
Dump dump_group(const fs::path& file, const std::string& group) {
  std::lock_guard<std::recursive_mutex> lock(io::hdf5_mutex());
  Dump d;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return d;
  const hid_t g = H5Gopen2(f, group.c_str(), H5P_DEFAULT);
  if (g >= 0) {
    std::pair<Dump*, std::string> here{&d, group};
    H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, &on_attr, &here);
    H5G_info_t info;
    H5Gget_info(g, &info);
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      char name[256] = {};
      H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
      const hid_t ds = H5Dopen2(g, name, H5P_DEFAULT);
      d[group + "/" + name] = raw(ds, false);
      H5Dclose(ds);
    }
    H5Gclose(g);
  }
  H5Fclose(f);
  return d;
}

// runs.csv without its wall_time_s column (the one field that differs between two runs of a
// case), and without `also`.
std::string without_wall_time(const std::string& csv, const std::string& also = "") {
  std::istringstream in(csv);
  std::string line, out;
  long column = -1, other = -1;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (char ch : line) {
      if (ch == '"') quoted = !quoted;
      if (ch == ',' && !quoted) {
        cells.push_back(cell), cell.clear();
      } else {
        cell += ch;
      }
    }
    cells.push_back(cell);
    if (column < 0)
      for (std::size_t k = 0; k < cells.size(); ++k) {
        if (cells[k] == "wall_time_s") column = static_cast<long>(k);
        if (cells[k] == also) other = static_cast<long>(k);
      }
    for (std::size_t k = 0; k < cells.size(); ++k)
      if (static_cast<long>(k) != column && static_cast<long>(k) != other) out += cells[k] + ",";
    out += "\n";
  }
  EXPECT_GE(column, 0) << "runs.csv has no wall_time_s column";
  return out;
}

// The words quoted for the shell and joined by spaces (built by appending: GCC 12's -Wrestrict
// misfires on "literal" + std::string&&).
std::string words(std::initializer_list<fs::path> list) {
  std::string s;
  for (const auto& w : list) {
    if (!s.empty()) s += ' ';
    s += '\'';
    s += w.string();
    s += '\'';
  }
  return s;
}

using Result = test::CliResult;

class Shards : public test::CliTest {
 protected:
  Shards() : CliTest("tapdecay_shard_") {}

  // Cheap 1D columns: 4 N x 2 eps points (two data sets of 4, so the Eq. 5 fits run), 2 members.
  fs::path write_case(const std::string& extra = "") const {
    const fs::path file = dir_ / "sw.toml";
    std::ofstream(file) << "[scene]\nn_particles = 3\n[contact]\nrestitution = 0.6\n"
                           "[tap]\namplitude_over_d = 0.5\n[protocol]\nmax_time = 5.0\n"
                           "[output]\ndirectory = \""
                        << (dir_ / "one").string()
                        << "\"\nsample_interval = 1e-2\n[sweep]\nensemble = 2\n"
                           "perturbation = 1e-6\n[sweep.vary]\n\"contact.restitution\" = [0.6, "
                           "0.7]\n\"scene.n_particles\" = [1, 2, 3, 4]\n"
                        << extra;
    return file;
  }
  // `tapdecay sweep` of the case into dir/WHERE/sw (a shard's, or the whole sweep's).
  Result sweep(const fs::path& c, const std::string& where, const std::string& more = "") const {
    std::string args = "sweep -q -j 2 ";
    args += words({c});
    args += " --set 'output.directory=\"";
    args += (dir_ / where).string();
    args += "\"' ";
    return run(args + more);
  }
  fs::path folder(const std::string& where) const { return dir_ / where / "sw"; }

  // The whole sweep in dir/one, then shards 1..3 of 3 in dir/s1..s3.
  void one_and_three_shards(const fs::path& c) {
    ASSERT_EQ(sweep(c, "one").code, 0);
    std::set<std::string> seen;
    for (const std::string i : {"1", "2", "3"}) {
      const Result r = sweep(c, "s" + i, "--shard " + i + "/3");
      ASSERT_EQ(r.code, 0) << r.err;
      const fs::path f = folder("s" + i);
      EXPECT_FALSE(fs::exists(f / "results.csv")) << "a shard writes no tables";
      EXPECT_TRUE(fs::exists(f / ("shard-" + i + "-of-3.h5")));
      std::size_t mine = 0;
      for (const auto& e : fs::directory_iterator(f / "runs")) {
        EXPECT_TRUE(seen.insert(e.path().filename().string()).second)
            << e.path() << " was run by two shards";
        ++mine;
      }
      EXPECT_GE(mine, 4u) << "shard " << i << " of 16 runs is unbalanced";
    }
    EXPECT_EQ(seen.size(), 16u);
  }

  void expect_merged_equals_one(const fs::path& merged) const {
    const fs::path one = folder("one");
    EXPECT_EQ(slurp(merged / "results.csv"), slurp(one / "results.csv"));
    EXPECT_EQ(without_wall_time(slurp(merged / "runs.csv")),
              without_wall_time(slurp(one / "runs.csv")));
    for (const std::string g : {"/points", "/fits"}) {
      const Dump a = dump_group(one / "results.h5", g), b = dump_group(merged / "results.h5", g);
      EXPECT_GT(a.size(), 10u) << g;
      EXPECT_TRUE(a == b) << g << " differs from the one-machine sweep's";
    }
  }
};

TEST_F(Shards, ThreeShardsMergedEqualTheOneMachineSweepBitForBit) {
  const fs::path c = write_case();
  one_and_three_shards(c);
  const std::string shards =
      words({folder("s1").string(), folder("s2").string(), folder("s3").string()});
  const Result m = run(std::string("merge -q ") + shards + " -o " + words({dir_ / "merged"}));
  ASSERT_EQ(m.code, 0) << m.err;
  expect_merged_equals_one(dir_ / "merged");
  // Every run file is in the merged folder: a sweep rerun there reuses all 16.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "merged" / "runs"))
    files += e.is_regular_file();
  EXPECT_EQ(files, 16u);

  // The one-machine folder (every run, no manifest) beside the shards: identical copies, accepted;
  // the default output is the first folder.
  const Result dup = run(std::string("merge -q ") + shards + " " + words({folder("one")}));
  ASSERT_EQ(dup.code, 0) << dup.err;
  expect_merged_equals_one(folder("s1"));

  // A copy of one run with another tau_r: refused, naming it; nothing is written.
  const fs::path odd = dir_ / "odd";
  fs::create_directories(odd / "runs");
  const fs::path victim = *fs::directory_iterator(folder("s2") / "runs");
  fs::copy_file(victim, odd / "runs" / victim.filename());
  {
    io::File f(odd / "runs" / victim.filename(), io::File::Mode::read_write);
    {
      io::Group s = f.open_group("summary");
      s.attr("tau_r", s.attr_real("tau_r") * (1 + 1e-12));
    }
    f.close();
  }
  const Result bad =
      run(std::string("merge ") + shards + " " + words({odd}) + " -o " + words({dir_ / "merged2"}));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find(victim.filename().string()), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "merged2" / "results.csv"));
}

// The shard 1/1 of a done sweep reuses its run files; merged, its runs.csv is the sweep's, byte
// for byte (the records read back from the run files are the ones the sweep held).
TEST_F(Shards, OneShardOfADoneSweepMergesToItsRunsCsvByteForByte) {
  const fs::path c = write_case();
  ASSERT_EQ(sweep(c, "one").code, 0);
  const Result s = sweep(c, "one", "--shard 1/1");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_NE(s.out.find("16 runs: 0 ran, 16 done before"), std::string::npos) << s.out;
  const Result m =
      run(std::string("merge -q ") + words({folder("one")}) + " -o " + words({dir_ / "merged"}));
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(slurp(dir_ / "merged" / "runs.csv"), slurp(folder("one") / "runs.csv"));
  EXPECT_EQ(slurp(dir_ / "merged" / "results.csv"), slurp(folder("one") / "results.csv"));
}

TEST_F(Shards, AMissingShardIsNamedRunByRunAndNothingIsWritten) {
  const fs::path c = write_case();
  for (const std::string i : {"1", "3"})
    ASSERT_EQ(sweep(c, "s" + i, "--shard " + i + "/3").code, 0);
  // Shard 2's runs, from its manifest, which another machine would have written.
  ASSERT_EQ(sweep(c, "s2", "--shard 2/3").code, 0);
  const ShardManifest two = read_shard_manifest(folder("s2") / "shard-2-of-3.h5");
  ASSERT_FALSE(two.runs.empty());
  const Result m = run(std::string("merge ") + words({folder("s1"), folder("s3")}) + " -o " +
                       words({dir_ / "merged"}));
  EXPECT_EQ(m.code, 1);
  EXPECT_NE(m.err.find(std::to_string(two.runs.size()) + " of 16 runs"), std::string::npos)
      << m.err;
  const SweepPlan plan = plan_sweep(core::Case::from_file(c));
  for (auto i : two.runs)
    EXPECT_NE(m.err.find(plan.rows[static_cast<std::size_t>(i)].file.string()), std::string::npos)
        << m.err;
  EXPECT_FALSE(fs::exists(dir_ / "merged" / "results.csv"));
}

// A run that fails without leaving a file (its path is taken by a folder) is failed in the merge
// too, from its shard's manifest; the merge then exits 1, as the sweep does. The message names
// the folder it failed in, so runs.csv is compared without it.
TEST_F(Shards, ARunThatFailedWithoutAFileMergesFromItsShardsManifest) {
  const fs::path c = write_case();
  for (const std::string w : {"one", "s1", "s2", "s3"})
    fs::create_directories(folder(w) / "runs" / "p0003_m01.h5");
  EXPECT_EQ(sweep(c, "one").code, 1);
  for (const std::string i : {"1", "2", "3"}) sweep(c, "s" + i, "--shard " + i + "/3");
  // Folders given with a trailing slash, as a shell's completion writes them.
  const Result m = run(std::string("merge -q ") +
                       words({folder("s1") / "", folder("s2") / "", folder("s3") / ""}) + " -o " +
                       words({dir_ / "merged"}));
  EXPECT_EQ(m.code, 1) << m.err;
  EXPECT_NE(m.out.find("1 failed"), std::string::npos) << m.out;
  const fs::path merged = dir_ / "merged";
  EXPECT_EQ(slurp(merged / "results.csv"), slurp(folder("one") / "results.csv"));
  EXPECT_EQ(without_wall_time(slurp(merged / "runs.csv"), "message"),
            without_wall_time(slurp(folder("one") / "runs.csv"), "message"));
  EXPECT_NE(slurp(merged / "runs.csv").find("Is a directory"), std::string::npos);
}

TEST_F(Shards, BadShardValuesAreRefusedWithExitCode2) {
  const fs::path c = write_case();
  for (const std::string v :
       {"0/3", "4/3", "1/0", "garbage", "1/", "/3", "-1/3", "1/3/4", "1.5/3"}) {
    const Result r = sweep(c, "bad", std::string("--shard ") + words({v}));
    EXPECT_EQ(r.code, 2) << v;
    EXPECT_NE(r.err.find("--shard"), std::string::npos) << v << ": " << r.err;
    EXPECT_NE(r.err.find("I/N"), std::string::npos) << v << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
}

// Shard 2/3 killed (SIGKILL) while its runs checkpoint, then started again: it resumes and the
// merge equals the one-machine sweep.
TEST_F(Shards, AKilledShardResumesFromItsCheckpointsAndMerges) {
  // Longer runs (no free-flight jumps, 0.05 s checkpoints), one at a time.
  const fs::path c = write_case("[integrator]\nskip_free_flight = false\n");
  one_and_three_shards(c);
  fs::remove_all(dir_ / "s2");
  const fs::path runs = folder("s2") / "runs";
  const std::string cmd = std::string("'") + TAPDECAY_CLI + "' sweep -q -j 1 '" + c.string() +
                          "' --set 'output.directory=\"" + (dir_ / "s2").string() +
                          "\"' --shard 2/3 --checkpoint-every 0.05 >/dev/null 2>&1 & pid=$!; "
                          "for i in $(seq 3000); do ls '" +
                          runs.string() +
                          "' 2>/dev/null | grep -q checkpoint && break; sleep 0.01; done; "
                          "kill -9 $pid; wait $pid";
  std::ofstream(dir_ / "kill.sh") << cmd << "\n";
  (void)std::system((std::string("bash ") + words({dir_ / "kill.sh"})).c_str());
  const ShardManifest killed = read_shard_manifest(folder("s2") / "shard-2-of-3.h5");
  ASSERT_FALSE(killed.complete) << "the shard ended before it was killed";
  bool checkpoint = false;
  for (const auto& e : fs::directory_iterator(runs))
    checkpoint |= e.path().string().find(".checkpoint.h5") != std::string::npos;
  ASSERT_TRUE(checkpoint);
  // Merged now: shard 2's unfinished runs are missing.
  const std::string shards = words({folder("s1"), folder("s2"), folder("s3")});
  EXPECT_EQ(run(std::string("merge ") + shards + " -o " + words({dir_ / "early"})).code, 1);
  const Result again = sweep(c, "s2", "--shard 2/3");
  ASSERT_EQ(again.code, 0) << again.err;
  for (const auto& e : fs::directory_iterator(runs))  // each removed when its run completed
    EXPECT_EQ(e.path().string().find(".checkpoint.h5"), std::string::npos) << e.path();
  const Result m = run(std::string("merge -q ") + shards + " -o " + words({dir_ / "merged"}));
  ASSERT_EQ(m.code, 0) << m.err;
  expect_merged_equals_one(dir_ / "merged");
}

// Longest first, each to the least loaded shard, by hand: 7 -> 1; 5 -> 2; 4 -> 2 (5 < 7);
// 3 -> 1 (7 < 9); 1 -> 2 (9 < 10); equal costs keep their order, ties go to the lower shard.
TEST(ShardAssignment, LongestFirstToTheLeastLoadedShard) {
  EXPECT_EQ(assign_runs({3, 7, 1, 5, 4}, 2), (std::vector<std::size_t>{1, 1, 2, 2, 2}));
  EXPECT_EQ(assign_runs({2, 2, 2, 2}, 3), (std::vector<std::size_t>{1, 2, 3, 1}));
  EXPECT_EQ(assign_runs({1, 1}, 4), (std::vector<std::size_t>{1, 2}));  // shards 3, 4 empty
  EXPECT_EQ(parse_shard("3/8").index, 3u);
  EXPECT_EQ(parse_shard("3/8").count, 8u);
  EXPECT_THROW((void)parse_shard("9/8"), InputError);
}

}  // namespace
}  // namespace tapdecay::app
