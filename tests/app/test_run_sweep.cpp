// Runs and sweeps (include/tapdecay/app/{run,sweep}.hpp): the run file is written atomically and
// holds the record and the resolved case; a run that cannot proceed leaves nothing behind; sweeps
// run every point and member, reuse what is done, report failing points without stopping, and fit
// Eq. 5. Small cases only (N <= 6, eps = 0.5, A/d = 0.3): each run takes milliseconds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "tapdecay/app/run.hpp"
#include "tapdecay/app/sweep.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::app {
namespace {

namespace fs = std::filesystem;
using Sets = std::vector<std::string>;

class App : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("tapdecay_app_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // A tiny case: 3 spheres at eps = 0.5, A/d = 0.3 come to rest at t ~ 0.13 s in ~10 ms of CPU.
  std::string base_toml() const {
    return "[scene]\nn_particles = 3\n[contact]\nrestitution = 0.5\n[tap]\namplitude_over_d = 0.3\n"
           "[protocol]\nmax_time = 2.0\n[output]\ndirectory = \"" +
           dir_.string() + "\"\nname = \"tiny\"\nsample_interval = 1e-2\n";
  }
  core::Case tiny(const Sets& sets = {}, const std::string& extra = "") const {
    return core::Case::from_string(base_toml() + extra, "tiny.toml", sets);
  }

  fs::path dir_;
};

bool same(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || a == b;
}

void expect_same_record(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.n_particles, b.n_particles);
#define TD_SAME(x) EXPECT_TRUE(same(a.x, b.x)) << #x << ": " << a.x << " vs " << b.x
  TD_SAME(restitution);
  TD_SAME(wall_restitution);
  TD_SAME(amplitude_over_d);
  TD_SAME(amplitude);
  TD_SAME(frequency);
  TD_SAME(diameter);
  TD_SAME(mass);
  TD_SAME(gravity);
  TD_SAME(contact_time);
  TD_SAME(dt);
  TD_SAME(threshold);
  TD_SAME(v_peak);
  TD_SAME(tau_r);
  TD_SAME(e0);
  TD_SAME(e_max);
  TD_SAME(t_e_max);
  TD_SAME(launch_velocity);
  TD_SAME(launch_time);
  TD_SAME(theory_tau_r);
  TD_SAME(theory_tau_r_printed);
  TD_SAME(theory_tau_r_launch);
#undef TD_SAME
  EXPECT_EQ(a.collisions_pp, b.collisions_pp);
  EXPECT_EQ(a.collisions_pw, b.collisions_pw);
  EXPECT_EQ(a.steps_taken, b.steps_taken);
  EXPECT_EQ(a.steps_plain, b.steps_plain);
  EXPECT_EQ(a.contact_steps, b.contact_steps);
  EXPECT_EQ(a.relax_steps, b.relax_steps);
}

void expect_same_values(const core::Case& a, const core::Case& b) {
  for (const auto& spec : core::schema())
    EXPECT_EQ(a.value(spec.path), b.value(spec.path)) << spec.path;
}

// Files below `dir` whose name ends in `suffix`.
std::vector<fs::path> files_ending(const fs::path& dir, const std::string& suffix) {
  std::vector<fs::path> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() >= suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(e.path());
  }
  return out;
}

std::size_t line_count(const fs::path& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// ---------------------------------------------------------------------------------------------
// run_case

TEST_F(App, RunFileNameAndPath) {
  EXPECT_EQ(run_name(tiny()), "tiny");
  EXPECT_EQ(run_file_path(tiny()), dir_ / "tiny.h5");
  EXPECT_EQ(run_name(core::Case::from_string("", "cases/quickstart.toml")), "quickstart");
  EXPECT_EQ(run_name(core::Case::from_string("", "")), "run");
  EXPECT_EQ(sweep_folder(tiny()), dir_ / "tiny");
}

TEST_F(App, RunCaseWritesACompleteFileAtomically) {
  const core::Case c = tiny({"output.trajectories=true"});
  const fs::path file = dir_ / "sub" / "run.h5";  // the folder is created
  const RunRecord rec = run_case(c, {file, nullptr});
  ASSERT_EQ(rec.status, "at_rest");
  EXPECT_EQ(rec.n_particles, 3);
  EXPECT_TRUE(std::isfinite(rec.tau_r));
  EXPECT_GT(rec.tau_r, 0.0);
  EXPECT_LT(rec.tau_r, 2.0);
  EXPECT_EQ(rec.restitution, 0.5);
  EXPECT_EQ(rec.wall_restitution, 0.5);
  EXPECT_GT(rec.collisions_pp, 0);
  EXPECT_GT(rec.collisions_pw, 0);
  ASSERT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".part"));
  EXPECT_TRUE(files_ending(dir_, ".part").empty());

  {
    io::File f(file, io::File::Mode::read);
    EXPECT_EQ(f.attr_string("status"), "at_rest");
    EXPECT_FALSE(f.attr_string("tapdecay_version").empty());
    EXPECT_FALSE(f.attr_string("created_utc").empty());
    io::Group s = f.open_group("summary");
    for (const char* name : {"status",
                             "n_particles",
                             "restitution",
                             "wall_restitution",
                             "amplitude_over_d",
                             "amplitude",
                             "frequency",
                             "diameter",
                             "mass",
                             "gravity",
                             "contact_time",
                             "dt",
                             "threshold",
                             "v_peak",
                             "tau_r",
                             "e0",
                             "e_max",
                             "t_e_max",
                             "launch_velocity",
                             "launch_time",
                             "wall_time_s",
                             "theory_tau_r",
                             "theory_tau_r_printed",
                             "theory_tau_r_launch",
                             "collisions_pp",
                             "collisions_pw",
                             "steps_taken",
                             "steps_plain",
                             "contact_steps",
                             "relax_steps"})
      EXPECT_TRUE(s.has_attr(name)) << name;
    EXPECT_EQ(s.attr_real("tau_r"), rec.tau_r);
    // The series: equal lengths, samples every output.sample_interval from t = 0.
    const auto time = f.read_reals("series/time");
    ASSERT_GT(time.size(), 5u);
    EXPECT_EQ(time.front(), 0.0);
    for (const char* name : {"energy", "kinetic", "gravitational", "elastic", "z_cm", "v_cm"})
      EXPECT_EQ(f.read_reals(std::string("series/") + name).size(), time.size()) << name;
    EXPECT_EQ(f.read_integers("series/contacts").size(), time.size());
    EXPECT_NEAR(time[1] - time[0], 1e-2, 1e-3);
    EXPECT_LE(time.back(), rec.tau_r);
    // The states, one value per particle.
    EXPECT_EQ(f.read_reals("rest_state/z").size(), 3u);
    EXPECT_EQ(f.read_reals("final_state/z").size(), 3u);
    EXPECT_EQ(f.read_reals("final_state/v").size(), 3u);
    // Trajectories: one row per sample, one column per particle.
    std::lock_guard<std::recursive_mutex> lock(io::hdf5_mutex());
    const hid_t ds = H5Dopen2(f.id(), "trajectories/z", H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    const hid_t space = H5Dget_space(ds);
    hsize_t dims[2] = {0, 0};
    EXPECT_EQ(H5Sget_simple_extent_ndims(space), 2);
    H5Sget_simple_extent_dims(space, dims, nullptr);
    EXPECT_EQ(dims[0], time.size());
    EXPECT_EQ(dims[1], 3u);
    H5Sclose(space);
    H5Dclose(ds);
  }

  // The record reads back; the stored case is the resolved case.
  expect_same_record(read_run_record(file), rec);
  const std::string text = read_case_text(file);
  const core::Case back = core::Case::from_string(text, "stored");
  expect_same_values(back, c);
  EXPECT_TRUE(back.sweep().axes.empty());
  EXPECT_EQ(text, c.without_sweep().to_toml());
}

TEST_F(App, RunCaseStoresTheCaseWithoutItsSweep) {
  const core::Case c = tiny({}, "[sweep.vary]\n\"scene.n_particles\" = [1, 2]\n");
  const fs::path file = dir_ / "run.h5";
  (void)run_case(c.without_sweep(), {file, nullptr});
  const core::Case back = core::Case::from_string(read_case_text(file), "stored");
  EXPECT_TRUE(back.sweep().axes.empty());
  expect_same_values(back, c);
}

TEST_F(App, RunWithoutFileGivesTheSameRecord) {
  const core::Case c = tiny();
  const RunRecord with_file = run_case(c, {dir_ / "a.h5", nullptr});
  const RunRecord no_file = run_case(c, {});
  expect_same_record(with_file, no_file);
  EXPECT_EQ(files_ending(dir_, ".h5").size(), 1u);
}

TEST_F(App, NotAtRestByMaxTime) {
  const RunRecord r = run_case(tiny({"protocol.max_time=0.01"}), {dir_ / "short.h5", nullptr});
  EXPECT_EQ(r.status, "not_at_rest");
  EXPECT_TRUE(std::isnan(r.tau_r));
  EXPECT_EQ(read_run_record(dir_ / "short.h5").status, "not_at_rest");
  EXPECT_NE(format_summary(r).find("not at rest"), std::string::npos);
}

TEST_F(App, BlowUpThrowsSimulationErrorAndLeavesNothing) {
  const core::Case c = tiny({"integrator.allow_unstable=true", "integrator.dt_over_tc=0.9"});
  const fs::path file = dir_ / "blow" / "run.h5";
  try {
    (void)run_case(c, {file, nullptr});
    FAIL() << "the unstable run did not throw";
  } catch (const SimulationError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("particle") != std::string::npos ||
                what.find("contact") != std::string::npos)
        << what;
    EXPECT_NE(what.find("t = "), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".part"));
  EXPECT_TRUE(files_ending(dir_, ".part").empty());
  EXPECT_TRUE(files_ending(dir_, ".h5").empty());
  EXPECT_THROW((void)run_case(c, {}), SimulationError);
}

TEST_F(App, DtAboveStabilityLimitIsAnInputError) {
  const fs::path file = dir_ / "unstable" / "run.h5";
  try {
    (void)run_case(tiny({"integrator.dt_over_tc=0.9"}), {file, nullptr});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("stability limit"), std::string::npos) << what;
    EXPECT_NE(what.find("integrator.dt_over_tc"), std::string::npos) << what;
    EXPECT_NE(what.find("integrator.allow_unstable"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".part"));
}

TEST_F(App, ReadRunRecordOfAForeignFileThrows) {
  {
    io::File f(dir_ / "foreign.h5", io::File::Mode::create);
    f.attr("case", std::string("x"));
  }
  EXPECT_THROW((void)read_run_record(dir_ / "foreign.h5"), std::runtime_error);
  EXPECT_THROW((void)read_run_record(dir_ / "missing.h5"), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// run_sweep

std::string sweep_2x2() {
  return "[sweep]\nensemble = 2\nperturbation = 1e-9\n"
         "[sweep.vary]\n\"contact.restitution\" = [0.5, 0.6]\n\"scene.n_particles\" = [2, 3]\n";
}

std::vector<double> taus(const SweepResult& r) {
  std::vector<double> t;
  for (const auto& row : r.runs) t.push_back(row.record.tau_r);
  return t;
}

TEST_F(App, SweepRunsEveryPointAndMemberAndWritesTheTables) {
  const core::Case c = tiny({}, sweep_2x2());
  const SweepResult r = run_sweep(c, {2, true, false});
  EXPECT_EQ(r.folder, dir_ / "tiny");
  EXPECT_EQ(r.keys, (std::vector<std::string>{"contact.restitution", "scene.n_particles"}));
  ASSERT_EQ(r.runs.size(), 8u);
  EXPECT_EQ(r.ran, 8u);
  EXPECT_EQ(r.reused, 0u);
  EXPECT_EQ(r.failed, 0u);
  // Points in product order (first axis slowest), members within a point.
  const std::vector<std::vector<core::Value>> want_swept{{0.5, std::int64_t{2}},
                                                         {0.5, std::int64_t{3}},
                                                         {0.6, std::int64_t{2}},
                                                         {0.6, std::int64_t{3}}};
  for (std::size_t i = 0; i < 8; ++i) {
    const SweepRunRow& row = r.runs[i];
    EXPECT_EQ(row.point, i / 2);
    EXPECT_EQ(row.member, i % 2);
    EXPECT_EQ(row.swept, want_swept[i / 2]);
    EXPECT_EQ(row.record.status, "at_rest") << row.record.message;
    EXPECT_EQ(row.record.restitution, std::get<double>(row.swept[0]));
    EXPECT_EQ(row.record.wall_restitution, std::get<double>(row.swept[0]));  // follows eps
    EXPECT_EQ(row.record.n_particles, std::get<std::int64_t>(row.swept[1]));
    EXPECT_FALSE(row.reused);
    EXPECT_TRUE(fs::exists(r.folder / row.file)) << row.file;
    EXPECT_TRUE(row.file.is_relative());
  }
  // Members differ by the perturbation of A.
  EXPECT_NE(r.runs[0].record.amplitude, r.runs[1].record.amplitude);
  EXPECT_NEAR(r.runs[1].record.amplitude / r.runs[0].record.amplitude, 1.0 + 1e-9, 1e-15);

  ASSERT_EQ(r.points.size(), 4u);
  for (std::size_t p = 0; p < 4; ++p) {
    EXPECT_EQ(r.points[p].point, p);
    EXPECT_EQ(r.points[p].n_members, 2);
    EXPECT_EQ(r.points[p].n_at_rest, 2);
    const double t0 = r.runs[2 * p].record.tau_r, t1 = r.runs[2 * p + 1].record.tau_r;
    EXPECT_DOUBLE_EQ(r.points[p].tau_r_mean, 0.5 * (t0 + t1));
    EXPECT_NEAR(r.points[p].tau_r_std, std::abs(t0 - t1) / std::sqrt(2.0), 1e-12);
  }
  // A data set per value of the other axes: eps = 0.5 and eps = 0.6.
  EXPECT_EQ(r.points[0].set, r.points[1].set);
  EXPECT_EQ(r.points[2].set, r.points[3].set);
  EXPECT_NE(r.points[0].set, r.points[2].set);
  // Two points per set are too few for Eq. 5 (three parameters): no fit.
  EXPECT_FALSE(r.fits.valid);

  io::File f(r.folder / "results.h5", io::File::Mode::read);
  EXPECT_FALSE(fs::exists(r.folder / "results.h5.part"));
  EXPECT_EQ(f.attr_string("swept_keys"), "contact.restitution,scene.n_particles");
  const core::Case stored = core::Case::from_string(f.attr_string("case"), "stored");
  expect_same_values(stored, c);
  EXPECT_EQ(stored.sweep().point_count(), 4u);
  EXPECT_EQ(f.read_integers("runs/point"), (std::vector<std::int64_t>{0, 0, 1, 1, 2, 2, 3, 3}));
  EXPECT_EQ(f.read_integers("runs/member"), (std::vector<std::int64_t>{0, 1, 0, 1, 0, 1, 0, 1}));
  EXPECT_EQ(f.read_strings("runs/status"), std::vector<std::string>(8, "at_rest"));
  EXPECT_EQ(f.read_reals("runs/tau_r"), taus(r));
  EXPECT_EQ(f.read_reals("runs/contact.restitution"),
            (std::vector<double>{0.5, 0.5, 0.5, 0.5, 0.6, 0.6, 0.6, 0.6}));
  EXPECT_EQ(f.read_reals("runs/scene.n_particles"), (std::vector<double>{2, 2, 3, 3, 2, 2, 3, 3}));
  EXPECT_EQ(f.read_strings("runs/file").size(), 8u);
  EXPECT_EQ(f.read_integers("points/point"), (std::vector<std::int64_t>{0, 1, 2, 3}));
  EXPECT_EQ(f.read_integers("points/n_members"), (std::vector<std::int64_t>{2, 2, 2, 2}));
  EXPECT_EQ(f.read_integers("points/n_at_rest"), (std::vector<std::int64_t>{2, 2, 2, 2}));
  EXPECT_EQ(f.read_reals("points/n_particles"), (std::vector<double>{2, 3, 2, 3}));
  EXPECT_EQ(f.read_reals("points/restitution"), (std::vector<double>{0.5, 0.5, 0.6, 0.6}));
  const auto mean = f.read_reals("points/tau_r_mean");
  ASSERT_EQ(mean.size(), 4u);
  for (std::size_t p = 0; p < 4; ++p) EXPECT_EQ(mean[p], r.points[p].tau_r_mean);
  for (const char* col : {"tau_r_std", "tau_r_sem", "theory_tau_r", "launch_velocity_mean"})
    EXPECT_EQ(f.read_reals(std::string("points/") + col).size(), 4u) << col;

  ASSERT_TRUE(fs::exists(r.folder / "results.csv"));
  ASSERT_TRUE(fs::exists(r.folder / "runs.csv"));
  EXPECT_EQ(line_count(r.folder / "results.csv"), 1u + 4u);
  EXPECT_EQ(line_count(r.folder / "runs.csv"), 1u + 8u);
  std::ifstream csv(r.folder / "results.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find("tau_r_mean"), std::string::npos) << header;
  EXPECT_TRUE(files_ending(dir_, ".part").empty());
}

TEST_F(App, SweepRerunReusesChangedCaseRerunsForceReruns) {
  const core::Case c = tiny({}, sweep_2x2());
  const SweepResult first = run_sweep(c, {2, true, false});
  ASSERT_EQ(first.ran, 8u);

  const SweepResult again = run_sweep(c, {2, true, false});
  EXPECT_EQ(again.reused, 8u);
  EXPECT_EQ(again.ran, 0u);
  EXPECT_EQ(again.failed, 0u);
  EXPECT_EQ(taus(again), taus(first));
  for (const auto& row : again.runs) EXPECT_TRUE(row.reused);
  for (std::size_t p = 0; p < 4; ++p)
    EXPECT_EQ(again.points[p].tau_r_mean, first.points[p].tau_r_mean);

  // One key of the case changed: every run is different, so every run is run again.
  const core::Case changed = tiny({"contact.contact_time=2e-5"}, sweep_2x2());
  const SweepResult rerun = run_sweep(changed, {2, true, false});
  EXPECT_EQ(rerun.ran, 8u);
  EXPECT_EQ(rerun.reused, 0u);
  for (const auto& row : rerun.runs) EXPECT_EQ(row.record.contact_time, 2e-5);

  // force reruns although everything is done; the DEM is deterministic.
  (void)run_sweep(c, {2, true, false});  // back to the original files
  const SweepResult forced = run_sweep(c, {2, true, true});
  EXPECT_EQ(forced.ran, 8u);
  EXPECT_EQ(forced.reused, 0u);
  EXPECT_EQ(taus(forced), taus(first));
}

TEST_F(App, SweepWithAnExtraValueRunsOnlyTheNewPoint) {
  const SweepResult first =
      run_sweep(tiny({}, "[sweep.vary]\n\"scene.n_particles\" = [1, 2]\n"), {2, true, false});
  ASSERT_EQ(first.ran, 2u);
  const SweepResult more =
      run_sweep(tiny({}, "[sweep.vary]\n\"scene.n_particles\" = [1, 2, 3]\n"), {2, true, false});
  EXPECT_EQ(more.reused, 2u);
  EXPECT_EQ(more.ran, 1u);
  ASSERT_EQ(more.runs.size(), 3u);
  EXPECT_EQ(more.runs[0].record.tau_r, first.runs[0].record.tau_r);
  EXPECT_EQ(more.runs[2].record.n_particles, 3);
  io::File f(more.folder / "results.h5", io::File::Mode::read);
  EXPECT_EQ(f.read_integers("points/point").size(), 3u);  // the table holds the new sweep
}

TEST_F(App, SweepWithAFailingPointFinishesTheOthers) {
  const core::Case c = tiny({"integrator.allow_unstable=true"},
                            "[sweep.vary]\n\"integrator.dt_over_tc\" = [0.02, 0.9]\n");
  const SweepResult r = run_sweep(c, {2, true, false});
  ASSERT_EQ(r.runs.size(), 2u);
  EXPECT_EQ(r.failed, 1u);
  EXPECT_EQ(r.ran, 1u);
  EXPECT_EQ(r.reused, 0u);
  EXPECT_EQ(r.runs[0].record.status, "at_rest");
  EXPECT_EQ(r.runs[1].record.status, "failed");
  EXPECT_FALSE(r.runs[1].record.message.empty());
  EXPECT_NE(r.runs[1].record.message.find("particle"), std::string::npos)
      << r.runs[1].record.message;
  EXPECT_TRUE(fs::exists(r.folder / r.runs[0].file));
  EXPECT_FALSE(fs::exists(r.folder / r.runs[1].file));
  EXPECT_TRUE(files_ending(dir_, ".part").empty());
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.points[0].n_at_rest, 1);
  EXPECT_TRUE(std::isfinite(r.points[0].tau_r_mean));
  EXPECT_EQ(r.points[1].n_members, 1);
  EXPECT_EQ(r.points[1].n_at_rest, 0);
  EXPECT_TRUE(std::isnan(r.points[1].tau_r_mean));

  io::File f(r.folder / "results.h5", io::File::Mode::read);
  EXPECT_EQ(f.read_strings("runs/status"), (std::vector<std::string>{"at_rest", "failed"}));
  const auto messages = f.read_strings("runs/message");
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_EQ(messages[0], "");
  EXPECT_EQ(messages[1], r.runs[1].record.message);

  // A rerun reuses the good point and tries the failed one again.
  const SweepResult again = run_sweep(c, {2, true, false});
  EXPECT_EQ(again.reused, 1u);
  EXPECT_EQ(again.failed, 1u);
  EXPECT_EQ(again.ran, 0u);
}

TEST_F(App, SweepValidatesEveryRunBeforeRunning) {
  // Without allow_unstable, dt = 0.9 t_c is refused up front and nothing is written.
  const core::Case c = tiny({}, "[sweep.vary]\n\"integrator.dt_over_tc\" = [0.02, 0.9]\n");
  EXPECT_THROW((void)run_sweep(c, {2, true, false}), InputError);
  EXPECT_TRUE(files_ending(dir_, ".h5").empty());
}

TEST_F(App, SweepOverNFitsEq5) {
  const core::Case c = tiny({}, "[sweep.vary]\n\"scene.n_particles\" = [1, 2, 3, 4, 5, 6]\n");
  const SweepResult r = run_sweep(c, {2, true, false});
  ASSERT_EQ(r.failed, 0u);
  ASSERT_EQ(r.points.size(), 6u);
  ASSERT_EQ(r.fits.sets.size(), 1u);
  const SweepFitRow& f = r.fits.sets[0];
  EXPECT_EQ(f.n_points, 6);
  EXPECT_TRUE(std::isfinite(f.beta)) << f.beta;
  EXPECT_TRUE(std::isfinite(f.alpha));
  EXPECT_TRUE(std::isfinite(f.gamma));
  EXPECT_EQ(f.restitution, 0.5);
  EXPECT_EQ(f.amplitude_over_d, 0.3);
  EXPECT_FALSE(f.label.empty());
  io::File h(r.folder / "results.h5", io::File::Mode::read);
  EXPECT_EQ(h.read_integers("fits/n_points"), (std::vector<std::int64_t>{6}));
  EXPECT_EQ(h.open_group("fits").attr_integer("n_sets"), 1);
  EXPECT_FALSE(h.has("points/scene.n_particles"));  // N is the n_particles column
  EXPECT_EQ(h.read_reals("points/n_particles"), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_FALSE(format_fits(r.fits).empty());
}

// ---------------------------------------------------------------------------------------------
// Aggregation and fits on synthetic rows (independent of the DEM)

SweepPointRow synthetic_point(std::size_t index, std::size_t set, double n, double eps,
                              double tau) {
  SweepPointRow p;
  p.point = index;
  p.set = set;
  p.swept = {eps, static_cast<std::int64_t>(n)};
  p.n_members = 1;
  p.n_at_rest = 1;
  p.n_particles = n;
  p.restitution = eps;
  p.amplitude_over_d = 0.3;
  p.tau_r_mean = tau;
  p.tau_r_std = 0.0;
  p.tau_r_sem = 0.0;
  return p;
}

TEST(SweepFit, ExactEq5DataRecoversBeta) {
  const std::vector<std::string> keys{"contact.restitution", "scene.n_particles"};
  std::vector<SweepPointRow> points;
  for (int n = 1; n <= 10; ++n) {
    const double nn = n;
    points.push_back(synthetic_point(points.size(), 0, nn, 0.5, 2.0 / std::pow(nn, 0.8) + 0.3));
  }
  for (int n = 1; n <= 10; ++n) {
    const double nn = n;
    points.push_back(synthetic_point(points.size(), 1, nn, 0.7, 5.0 / std::pow(nn, 0.8) + 1.0));
  }
  const SweepFits fits = fit_points(keys, points);
  ASSERT_EQ(fits.sets.size(), 2u);
  const SweepFitRow& a = fits.sets[0];
  EXPECT_TRUE(a.converged);
  EXPECT_EQ(a.n_points, 10);
  EXPECT_NEAR(a.beta, 0.8, 1e-6);
  EXPECT_NEAR(a.alpha, 2.0, 1e-6);
  EXPECT_NEAR(a.gamma, 0.3, 1e-6);
  EXPECT_EQ(a.restitution, 0.5);
  EXPECT_NE(a.label.find("eps=0.5"), std::string::npos) << a.label;
  const SweepFitRow& b = fits.sets[1];
  EXPECT_NEAR(b.beta, 0.8, 1e-6);
  EXPECT_NEAR(b.alpha, 5.0, 1e-6);
  EXPECT_NEAR(b.gamma, 1.0, 1e-6);
  EXPECT_TRUE(fits.valid);
  EXPECT_NEAR(fits.beta_mean, 0.8, 1e-6);
  EXPECT_NEAR(fits.beta_joint, 0.8, 1e-6);
}

TEST(SweepFit, NoFitWithoutNAxisOrWithTooFewPoints) {
  std::vector<SweepPointRow> points;
  for (int n = 1; n <= 6; ++n) {
    const double nn = n;
    points.push_back(synthetic_point(points.size(), 0, nn, 0.5, 2.0 / std::pow(nn, 0.8) + 0.3));
  }
  EXPECT_TRUE(fit_points({"contact.restitution"}, points).sets.empty());
  points.resize(3);
  const SweepFits few = fit_points({"contact.restitution", "scene.n_particles"}, points);
  ASSERT_EQ(few.sets.size(), 1u);
  EXPECT_FALSE(few.sets[0].converged);
  EXPECT_TRUE(std::isnan(few.sets[0].beta));
  EXPECT_FALSE(few.valid);
}

SweepRunRow synthetic_run(std::size_t point, std::size_t member, std::int64_t n,
                          const std::string& status, double tau) {
  SweepRunRow row;
  row.point = point;
  row.member = member;
  row.swept = {0.5, n};
  RunRecord& r = row.record;
  r.status = status;
  r.n_particles = static_cast<int>(n);
  r.restitution = 0.5;
  r.wall_restitution = 0.5;
  r.amplitude_over_d = 0.3;
  r.diameter = 0.005;
  r.amplitude = 0.3 * 0.005;
  r.frequency = 30.0;
  r.gravity = 9.81;
  r.threshold = 1e-5;
  r.v_peak = 2.0 * 3.141592653589793 * 30.0 * 0.0015;
  r.e0 = 1.0;
  r.e_max = 2.0 + static_cast<double>(member);
  r.tau_r = tau;
  r.launch_velocity = 0.4 + 0.1 * static_cast<double>(member);
  if (status == "failed") {
    r = RunRecord{};
    r.status = "failed";
    r.message = "boom";
    r.tau_r = std::nan("");
  }
  return row;
}

TEST(SweepAggregate, MeanStdSemAndMemberCounts) {
  const std::vector<std::string> keys{"contact.restitution", "scene.n_particles"};
  const std::vector<SweepRunRow> runs{
      synthetic_run(0, 0, 2, "at_rest", 1.0), synthetic_run(0, 1, 2, "at_rest", 2.0),
      synthetic_run(0, 2, 2, "at_rest", 3.0), synthetic_run(0, 3, 2, "failed", 0.0),
      synthetic_run(1, 0, 3, "at_rest", 4.0), synthetic_run(1, 1, 3, "not_at_rest", std::nan("")),
  };
  const auto points = aggregate_points(keys, runs);
  ASSERT_EQ(points.size(), 2u);
  const SweepPointRow& p = points[0];
  EXPECT_EQ(p.n_members, 4);
  EXPECT_EQ(p.n_at_rest, 3);
  EXPECT_DOUBLE_EQ(p.tau_r_mean, 2.0);
  EXPECT_DOUBLE_EQ(p.tau_r_std, 1.0);  // sample standard deviation
  EXPECT_DOUBLE_EQ(p.tau_r_sem, 1.0 / std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(p.launch_velocity_mean, 0.5);  // failed members excluded
  EXPECT_DOUBLE_EQ(p.e_max_over_e0_mean, 3.0);
  EXPECT_EQ(p.n_particles, 2.0);
  EXPECT_EQ(p.restitution, 0.5);
  EXPECT_TRUE(std::isfinite(p.theory_tau_r));
  EXPECT_GT(p.theory_tau_r, 0.0);
  const SweepPointRow& q = points[1];
  EXPECT_EQ(q.n_members, 2);
  EXPECT_EQ(q.n_at_rest, 1);
  EXPECT_DOUBLE_EQ(q.tau_r_mean, 4.0);  // the not-at-rest member has no tau_r
  EXPECT_EQ(q.tau_r_std, 0.0);
  EXPECT_DOUBLE_EQ(q.launch_velocity_mean, 0.45);  // but it has a launch
  EXPECT_EQ(p.set, q.set);                         // same eps: one data set
}

// The energy guard (dt = 0.5 t_c with allow_unstable): run_case writes the run file with status
// unstable and the last good state, then throws RunStopped; a sweep counts the point failed, also
// when it reads the file back.
TEST_F(App, EnergyGuardWritesTheFileThenThrows) {
  const core::Case c =
      tiny({"integrator.allow_unstable=true", "integrator.dt_over_tc=0.5", "scene.n_particles=10",
            "contact.restitution=0.98", "tap.amplitude_over_d=2"});
  const fs::path file = dir_ / "guard" / "run.h5";
  try {
    (void)run_case(c, {file, nullptr});
    FAIL() << "the runaway run did not stop";
  } catch (const RunStopped& e) {
    EXPECT_EQ(e.record.status, "unstable");
    EXPECT_NE(std::string(e.what()).find("particle "), std::string::npos) << e.what();
  }
  ASSERT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".part"));
  const RunRecord back = read_run_record(file);
  EXPECT_EQ(back.status, "unstable");
  EXPECT_LT(back.end_time, 1.0);
  io::File f(file, io::File::Mode::read);
  const auto z = f.open_group("final_state").read_reals("z");
  ASSERT_EQ(z.size(), 10u);
  for (double x : z) EXPECT_TRUE(std::isfinite(x) && std::abs(x) < 10.0);  // it reached 571 m
  EXPECT_THROW((void)run_case(c, {}), RunStopped);

  const core::Case sweep = tiny({"integrator.allow_unstable=true", "scene.n_particles=10",
                                 "contact.restitution=0.98", "tap.amplitude_over_d=2"},
                                "[sweep.vary]\n\"integrator.dt_over_tc\" = [0.02, 0.5]\n");
  for (int pass = 0; pass < 2; ++pass) {
    const SweepResult r = run_sweep(sweep, {1, true, false});
    EXPECT_EQ(r.failed, 1u) << pass;
    EXPECT_EQ(r.runs[1].record.status, "failed") << pass;
    EXPECT_NE(r.runs[1].record.message.find("energy guard"), std::string::npos) << pass;
    EXPECT_EQ(r.points[1].n_at_rest, 0);
  }
}

}  // namespace
}  // namespace tapdecay::app
