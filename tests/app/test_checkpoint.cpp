// Checkpoint and resume (app/checkpoint.hpp, docs/output.md "Checkpoint file"): a run stopped right
// after a checkpoint (the test hook RunOptions::stop_after_checkpoints, as if killed there) and
// resumed from it writes the same run file as an uninterrupted run, bit for bit (every dataset and
// attribute but wall_time_s and created_utc), for every DEM scene; the continuum within the
// tolerance docs/output.md states (CVODE restarts).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/app/checkpoint.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/app/sweep.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/io/files.hpp"
#include "tapdecay/io/hdf5.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::app {
namespace {

namespace fs = std::filesystem;
using Dump = std::map<std::string, std::string>;  // object path (/attribute) -> raw bytes

std::string read_raw(hid_t obj, hid_t type, hid_t space, bool attribute) {
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) > 0) {
    std::vector<char*> p(n, nullptr);
    if (n > 0)
      attribute ? H5Aread(obj, type, p.data())
                : H5Dread(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
    std::string out;
    for (char* s : p) out += std::string(s ? s : "") + '\0';
    if (n > 0) H5Dvlen_reclaim(type, space, H5P_DEFAULT, p.data());
    return out;
  }
  std::string out(n * H5Tget_size(type), '\0');
  if (n > 0)
    attribute ? H5Aread(obj, type, out.data())
              : H5Dread(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  return out;
}

struct Walk {
  Dump* dump;
  std::string prefix;
};

herr_t on_attribute(hid_t obj, const char* name, const H5A_info_t*, void* data) {
  auto* w = static_cast<Walk*>(data);
  if (std::strcmp(name, "wall_time_s") == 0 || std::strcmp(name, "created_utc") == 0) return 0;
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a), space = H5Aget_space(a);
  (*w->dump)[w->prefix + "@" + name] = read_raw(a, type, space, true);
  H5Sclose(space), H5Tclose(type), H5Aclose(a);
  return 0;
}

void attributes(hid_t obj, const std::string& path, Dump& d) {
  Walk w{&d, path};
  H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, nullptr, &on_attribute, &w);
}

herr_t on_link(hid_t group, const char* name, const H5L_info_t*, void* data) {
  auto* d = static_cast<Dump*>(data);
  const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
  const std::string path = std::string("/") + name;
  if (H5Iget_type(obj) == H5I_DATASET) {
    const hid_t type = H5Dget_type(obj), space = H5Dget_space(obj);
    (*d)[path] = read_raw(obj, type, space, false);
    H5Sclose(space), H5Tclose(type);
  }
  attributes(obj, path, *d);
  H5Oclose(obj);
  return 0;
}

// Every dataset and attribute of an HDF5 file, as raw bytes.
Dump dump(const fs::path& file) {
  std::lock_guard<std::recursive_mutex> lock(io::hdf5_mutex());
  Dump d;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  if (f < 0) return d;
  attributes(f, "", d);
  H5Lvisit(f, H5_INDEX_NAME, H5_ITER_INC, &on_link, &d);
  H5Fclose(f);
  return d;
}

void expect_identical(const fs::path& a, const fs::path& b) {
  const Dump da = dump(a), db = dump(b);
  ASSERT_FALSE(da.empty());
  ASSERT_EQ(da.size(), db.size());
  for (const auto& [k, v] : da) {
    const auto it = db.find(k);
    ASSERT_NE(it, db.end()) << k;
    EXPECT_TRUE(it->second == v) << k << " differs after the resume";
  }
}

class Checkpoints : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("tapdecay_ckpt_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The case uninterrupted into a.h5; then into b.h5 stopped after `stops` checkpoints every
  // `every` protocol steps, resumed and stopped once more after one checkpoint, resumed to the
  // end (each time from the case text the checkpoint holds).
  void run_interrupted(const std::vector<std::string>& sets, std::int64_t every, int stops) {
    const core::Case c = core::Case::from_string("", "t", sets);
    a_ = dir_ / "a.h5", b_ = dir_ / "b.h5";
    (void)run_case(c, RunOptions{a_, nullptr});
    RunOptions o{b_, nullptr};
    o.checkpoint_every_steps = every;
    o.stop_after_checkpoints = stops;
    EXPECT_THROW((void)run_case(c, o), CheckpointStop);
    const fs::path ck = checkpoint_path(b_);
    ASSERT_FALSE(fs::exists(b_));
    ASSERT_TRUE(fs::exists(ck));
    for (int again : {1, 0}) {
      const Checkpoint from = read_checkpoint(ck);
      EXPECT_GT(from.time, 0.0);
      stopped_at_.push_back(from.time);
      EXPECT_EQ(from.case_hash, io::fnv1a64_hex(c.to_toml()));
      RunOptions r{b_, nullptr};
      r.resume = &from;
      r.checkpoint_every_steps = every;
      r.stop_after_checkpoints = again;
      const core::Case back = core::Case::from_string(from.case_text, "resumed");
      if (again) {
        EXPECT_THROW((void)run_case(back, r), CheckpointStop);
      } else {
        (void)run_case(back, r);
      }
    }
    EXPECT_FALSE(fs::exists(ck));  // removed once the run is complete
    EXPECT_GT(stopped_at_[1], stopped_at_[0]);
  }

  fs::path dir_, a_, b_;
  std::vector<double> stopped_at_;
};

TEST_F(Checkpoints, Column1DWithFreeFlightsResumesBitForBit) {
  run_interrupted({"scene.n_particles=10", "contact.restitution=0.9", "output.sample_interval=1e-3",
                   "output.trajectories=true"},
                  20000, 3);
  expect_identical(a_, b_);
  EXPECT_GT(read_run_record(b_).steps_plain, 5 * read_run_record(b_).steps_taken);  // it jumped
}

TEST_F(Checkpoints, Slot2DResumesBitForBit) {
  run_interrupted(
      {"scene.type=\"slot2d\"", "scene.n_particles=40", "scene.width_x_over_d=8",
       "contact.contact_time=1e-4", "protocol.relax_max_time=0.05", "protocol.max_time=0.1",
       "output.sample_interval=0.005", "output.trajectories=true"},
      200, 2);
  expect_identical(a_, b_);
}

TEST_F(Checkpoints, Box3DFrictionalPeriodicResumesBitForBit) {
  run_interrupted(
      {"scene.type=\"box3d\"", "scene.n_particles=60", "scene.width_x_over_d=5",
       "scene.width_y_over_d=5", "scene.lateral_boundary=\"periodic\"", "contact.friction=0.5",
       "contact.contact_time=1e-4", "protocol.relax_max_time=0.02", "protocol.max_time=0.04",
       "output.sample_interval=0.005", "parallel.threads=1"},
      100, 2);
  expect_identical(a_, b_);
}

TEST_F(Checkpoints, Box3DFrictionlessWallsResumesBitForBit) {
  run_interrupted(
      {"scene.type=\"box3d\"", "scene.n_particles=150", "scene.width_x_over_d=5",
       "scene.width_y_over_d=4", "contact.contact_time=1e-4", "protocol.relax_max_time=0.05",
       "protocol.max_time=0.1", "output.sample_interval=0.005", "output.trajectories=true"},
      150, 2);
  expect_identical(a_, b_);
}

TEST_F(Checkpoints, CoarseGrainedRunResumesBitForBit) {
  run_interrupted(
      {"scene.n_particles=4", "contact.restitution=0.9", "contact.contact_time=1e-4",
       "tap.amplitude_over_d=1.0", "output.sample_interval=0.002", "coarse_grain.enabled=true"},
      2000, 2);
  expect_identical(a_, b_);
  io::File f(b_, io::File::Mode::read);
  EXPECT_TRUE(f.has("coarse_grain"));
}

}  // namespace
}  // namespace tapdecay::app

namespace tapdecay::app {
namespace {

// E(t) of a run file at time t, linear between its samples.
double energy_at(const std::vector<double>& t, const std::vector<double>& e, double x) {
  const auto it = std::lower_bound(t.begin(), t.end(), x);
  if (it == t.begin()) return e.front();
  if (it == t.end()) return e.back();
  const std::size_t k = static_cast<std::size_t>(it - t.begin());
  const double w = (x - t[k - 1]) / (t[k] - t[k - 1]);
  return e[k - 1] + w * (e[k] - e[k - 1]);
}

struct ContinuumDifference {
  double tau_r = 0.0, energy = 0.0;  // |relative| of tau_r; max |E_b - E_a| / E0 on b's samples
  int flights = 0;                   // samples compared
};

ContinuumDifference compare_continuum(const fs::path& a, const fs::path& b) {
  const RunRecord ra = read_run_record(a), rb = read_run_record(b);
  io::File fa(a, io::File::Mode::read), fb(b, io::File::Mode::read);
  const auto ta = fa.open_group("series").read_reals("time");
  const auto ea = fa.open_group("series").read_reals("energy");
  const auto tb = fb.open_group("series").read_reals("time");
  const auto eb = fb.open_group("series").read_reals("energy");
  ContinuumDifference d;
  d.tau_r = std::abs(rb.tau_r / ra.tau_r - 1.0);
  // In the flights between bounces E(t) is constant, so the samples of two step sequences are
  // comparable there: where the reference's bracketing samples agree to 1e-6 E0.
  for (std::size_t k = 0; k < tb.size(); ++k) {
    const auto it = std::lower_bound(ta.begin(), ta.end(), tb[k]);
    if (it == ta.begin() || it == ta.end()) continue;
    const std::size_t j = static_cast<std::size_t>(it - ta.begin());
    if (std::abs(ea[j] - ea[j - 1]) > 1e-6 * ra.e0) continue;
    d.energy = std::max(d.energy, std::abs(eb[k] - energy_at(ta, ea, tb[k])) / ra.e0);
    ++d.flights;
  }
  return d;
}

TEST_F(Checkpoints, ContinuumResumesWithinTheStatedTolerance) {
  // CVODE restarts from the saved state (its step-size and order history is lost), so the step
  // sequence after the resume differs: docs/output.md states the measured agreement.
  struct Grid {
    const char* name;
    std::int64_t every;
    double tau_tol, energy_tol;  // NaN: the Eulerian column here has no flights to compare
  };
  for (const Grid g :
       {Grid{"lagrangian", 2000, 1e-3, 1e-3}, Grid{"eulerian", 60, 1e-2, std::nan("")}}) {
    stopped_at_.clear();
    fs::remove(a_), fs::remove(b_);
    std::vector<std::string> sets = {"scene.engine=\"bsr\"", "scene.n_particles=2",
                                     "contact.restitution=0.9", "tap.amplitude_over_d=0.5",
                                     "output.sample_interval=1e-3",
                                     std::string("bsr.discretisation=\"") + g.name + "\""};
    // The Eulerian grid at one cell per d does not hold its Eq. 17 budget (docs/bsr.md): resolved
    // (4 cells per d) with the density-aware kernel it does.
    if (std::string_view(g.name) == "eulerian")
      sets.insert(sets.end(), {"bsr.kernel=density_aware", "bsr.nodes_per_particle=4",
                               "tap.amplitude_over_d=1"});
    run_interrupted(sets, g.every, 2);
    const ContinuumDifference d = compare_continuum(a_, b_);
    std::printf("%s: tau_r %.3g relative, E(t) %.3g E0 in flights, stopped at %g and %g s\n",
                g.name, d.tau_r, d.energy, stopped_at_[0], stopped_at_[1]);
    EXPECT_LT(d.tau_r, g.tau_tol) << g.name;
    if (!std::isnan(g.energy_tol)) {
      EXPECT_GT(d.flights, 10) << g.name;
      EXPECT_LT(d.energy, g.energy_tol) << g.name;
    }
  }
}

}  // namespace
}  // namespace tapdecay::app

namespace tapdecay::app {
namespace {

// A sweep rerun resumes a point from its checkpoint: a point's checkpoint, marked (its E_max set
// to 123 J, which the run cannot reach), is taken up by the rerun, and removed when the point
// completes; a point whose checkpoint is of another case runs from the start.
TEST_F(Checkpoints, SweepResumesARunningPointFromItsCheckpoint) {
  const core::Case c = core::Case::from_string(
      "[scene]\nn_particles = 2\n[contact]\nrestitution = 0.8\n[output]\ndirectory = \"" +
          dir_.string() +
          "\"\nsample_interval = 1e-3\n[sweep.vary]\n\"tap.frequency\" = [30.0, "
          "35.0]\n",
      "sw.toml");
  const SweepResult first = run_sweep(c, {1, true, false});
  ASSERT_EQ(first.ran, 2u);
  const fs::path p0 = first.folder / first.runs[0].file, p1 = first.folder / first.runs[1].file;
  const core::Case point = core::Case::from_string(read_case_text(p0), "point");
  RunOptions o{dir_ / "scratch.h5", nullptr};
  o.checkpoint = checkpoint_path(p0);
  o.checkpoint_every_steps = 5000;
  o.stop_after_checkpoints = 1;
  EXPECT_THROW((void)run_case(point, o), CheckpointStop);
  Checkpoint ck = read_checkpoint(checkpoint_path(p0));
  ck.state.reals["result.e_max"] = {123.0};
  write_checkpoint(checkpoint_path(p0), ck);
  write_checkpoint(checkpoint_path(p1), ck);  // point 0's: of another case for point 1
  fs::remove(p0), fs::remove(p1);

  const SweepResult again = run_sweep(c, {1, true, false});
  EXPECT_EQ(again.failed, 0u);
  EXPECT_EQ(again.runs[0].record.e_max, 123.0);  // resumed from the marked state
  EXPECT_NE(again.runs[1].record.e_max, 123.0);  // ran from the start
  EXPECT_EQ(again.runs[1].record.e_max, first.runs[1].record.e_max);
  EXPECT_FALSE(fs::exists(checkpoint_path(p0)));
  EXPECT_FALSE(fs::exists(checkpoint_path(p1)));
}

TEST_F(Checkpoints, RefusesACheckpointOfAnotherVersionOrCase) {
  const core::Case c = core::Case::from_string("", "t", {"scene.n_particles=4"});
  RunOptions o{b_ = dir_ / "b.h5", nullptr};
  o.checkpoint_every_steps = 100;
  o.stop_after_checkpoints = 1;
  EXPECT_THROW((void)run_case(c, o), CheckpointStop);
  const fs::path ck = checkpoint_path(b_);
  Checkpoint from = read_checkpoint(ck);
  RunOptions r{b_, nullptr};
  r.resume = &from;
  const core::Case other = core::Case::from_string("", "t", {"scene.n_particles=5"});
  EXPECT_THROW((void)run_case(other, r), InputError);
  {
    io::File f(ck, io::File::Mode::read_write);
    f.attr("tapdecay_version", std::string("0.0.0 (elsewhere)"));
  }
  try {
    (void)read_checkpoint(ck);
    ADD_FAILURE() << "a checkpoint of another version was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("0.0.0 (elsewhere)"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(matching_checkpoint(ck, c.to_toml()).has_value());
  EXPECT_THROW((void)read_checkpoint(dir_ / "missing.h5"), InputError);
}

// The CLI: a run killed (SIGKILL) at a random moment after its first checkpoint, then
// `tapdecay run --resume`, writes the uninterrupted run's file; a checkpoint of another case or
// version is refused with exit 2.
TEST_F(Checkpoints, CliRunKilledAndResumedWritesTheSameFile) {
  const fs::path case_file = dir_ / "k.toml";
  {
    std::ofstream out(case_file);
    out << "[scene]\nn_particles = 10\n[contact]\nrestitution = 0.9\n[integrator]\n"
           "skip_free_flight = false\n[output]\ndirectory = \""
        << (dir_ / "out").string() << "\"\nsample_interval = 1e-3\ntrajectories = true\n";
  }
  const std::string td = std::string("'") + TAPDECAY_CLI + "'";
  const fs::path run_file = dir_ / "out" / "k.h5", ck = dir_ / "out" / "k.checkpoint.h5";
  ASSERT_EQ(std::system((td + " run -q '" + case_file.string() + "' >/dev/null").c_str()), 0);
  const fs::path ref = dir_ / "ref.h5";
  fs::rename(run_file, ref);
  std::random_device rd;
  const int delay_ms = static_cast<int>(rd() % 300);
  const std::string script = td + " run -q --checkpoint-every 0.05 '" + case_file.string() +
                             "' >/dev/null 2>&1 & pid=$!; while [ ! -e '" + ck.string() +
                             "' ]; do sleep 0.01; done; sleep " +
                             std::to_string(delay_ms / 1000.0) + "; kill -9 $pid; wait $pid";
  const fs::path script_file = dir_ / "kill.sh";
  std::ofstream(script_file) << script << "\n";
  (void)std::system(("bash '" + script_file.string() + "'").c_str());
  ASSERT_FALSE(fs::exists(run_file)) << "the run ended before it was killed";
  ASSERT_TRUE(fs::exists(ck));
  // Another case beside the checkpoint: refused.
  EXPECT_EQ(WEXITSTATUS(std::system((td + " run -q '" + case_file.string() +
                                     "' --set scene.n_particles=9 --resume '" + ck.string() +
                                     "' >/dev/null 2>&1")
                                        .c_str())),
            2);
  ASSERT_EQ(std::system((td + " run -q --resume '" + ck.string() + "' >/dev/null").c_str()), 0);
  EXPECT_FALSE(fs::exists(ck));
  expect_identical(ref, run_file);
}

}  // namespace
}  // namespace tapdecay::app
