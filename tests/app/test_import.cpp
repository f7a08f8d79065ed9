// `tapdecay import mercury` (src/app/import.cpp, src/app/import_mercury.cpp) against
// MercuryDPM-format files written here (no MercuryDPM on this machine): a ballistic ball whose
// energies are known in closed form, a frictional box whose every field must come back bit for bit,
// one of this engine's own runs written out and read back (tau_r by the rest rule on the same
// samples, `tapdecay cg` and postprocess/tdio.py on the imported file), and malformed files,
// refused with exit 2 naming the file and line.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "support/cli.hpp"
#include "tapdecay/app/keys.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/run.hpp"
#include "tapdecay/io/hdf5.hpp"

#ifndef TAPDECAY_POSTPROCESS
#error "TAPDECAY_POSTPROCESS must give the path of postprocess/"
#endif

namespace tapdecay {
namespace {

namespace fs = std::filesystem;

// One MercuryDPM time step in its own axes (3D).
struct Step {
  double time = 0.0;
  std::vector<double> x, y, z, vx, vy, vz, radius, wx, wy, wz;
};
struct EneRow {
  double time, gravit, tra, rot, elastic;
};

std::string g17(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

// MercuryDPM's 3D .data layout (DPMBase::outputXBallsData, format 14): a header
// "N time xmin ymin zmin xmax ymax zmax", then per particle
// "x y z vx vy vz radius alpha beta gamma omex omey omez info"; every number with %.17g.
void write_data(const fs::path& file, const std::vector<Step>& steps, const double lo[3],
                const double hi[3]) {
  std::ofstream f(file);
  for (const Step& s : steps) {
    f << s.x.size() << ' ' << g17(s.time);
    for (int a = 0; a < 3; ++a) f << ' ' << g17(lo[a]);
    for (int a = 0; a < 3; ++a) f << ' ' << g17(hi[a]);
    f << " \n";
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      auto w = [&](const std::vector<double>& a) { return a.empty() ? 0.0 : a[i]; };
      f << g17(s.x[i]) << ' ' << g17(s.y[i]) << ' ' << g17(s.z[i]) << ' ' << g17(s.vx[i]) << ' '
        << g17(s.vy[i]) << ' ' << g17(s.vz[i]) << ' ' << g17(s.radius[i]) << " 0 0 0 "
        << g17(w(s.wx)) << ' ' << g17(w(s.wy)) << ' ' << g17(w(s.wz)) << " 0\n";
    }
  }
}

// MercuryDPM's .ene (DPMBase::writeEneHeader, writeEneTimeStep).
void write_ene(const fs::path& file, const std::vector<EneRow>& rows) {
  std::ofstream f(file);
  f << "time gravitEnergy traKineticEnergy rotKineticEnergy elasticEnergy centerOfMassX "
       "centerOfMassY centerOfMassZ\n";
  for (const EneRow& r : rows)
    f << g17(r.time) << ' ' << g17(r.gravit) << ' ' << g17(r.tra) << ' ' << g17(r.rot) << ' '
      << g17(r.elastic) << " 0 0 0\n";
}

using Result = test::CliResult;
using test::slurp;

class ImportMercury : public test::CliTest {
 protected:
  ImportMercury() : CliTest("tapdecay_import_test_") {}
  static void SetUpTestSuite() { app::register_case_keys(); }
  fs::path write_case(const std::string& name, const std::string& text) const {
    const fs::path file = dir_ / name;
    std::ofstream(file) << text << "[output]\ndirectory = \"" << (dir_ / "out").string() << "\"\n";
    return file;
  }
  std::string import(const fs::path& c, const std::string& prefix, const fs::path& out,
                     const std::string& extra = "") const {
    return "import mercury '" + c.string() + "' '" + (dir_ / prefix).string() + "' -o '" +
           out.string() + "' " + extra;
  }
};

constexpr double kG = 9.81;

// A ball of the case at rest on the base (the equilibrium overlap m g / k_w), launched, flying
// ballistically, and at rest again: E(t) in closed form against the imported /series, and tau_r at
// the frame where it rests again.
TEST_F(ImportMercury, BallisticBallEnergiesAgreeWithTheClosedForm) {
  const fs::path c = write_case("ball.toml",
                                "[scene]\nn_particles = 1\n[contact]\nrestitution = 0.8\n"
                                "[tap]\namplitude_over_d = 0.5\n[protocol]\nmax_time = 5.0\n");
  const core::Case cs = core::Case::from_file(c);
  const dem::DemParameters p = dem::dem_parameters(cs);
  const double d = p.diameter, r = 0.5 * d, m = p.mass, k = p.law.wall.stiffness;
  const double delta0 = m * kG / k, z0 = r - delta0;
  const double zmin = -0.25;  // MercuryDPM's base height: the import shifts it to z = 0
  const double v0 = 0.3, z1 = r + 0.2 * d, t1 = 0.001, span = 0.05;
  std::vector<Step> steps;
  std::vector<EneRow> ene;
  std::vector<double> expected;
  auto add = [&](double t, double z, double v, double delta) {
    Step s;
    s.time = t;
    s.x = {0.0}, s.y = {0.0}, s.z = {z + zmin}, s.vx = {0.0}, s.vy = {0.0}, s.vz = {v};
    s.radius = {r};
    steps.push_back(s);
    ene.push_back({t, m * kG * (z + zmin), 0.5 * m * v * v, 0.0, 0.5 * k * delta * delta});
    expected.push_back(0.5 * m * v * v + m * kG * (z - z0) +
                       0.5 * k * (delta * delta - delta0 * delta0));
  };
  add(0.0, z0, 0.0, delta0);
  for (int j = 0; j <= 20; ++j) {
    const double tau = span * j / 20.0;
    add(t1 + tau, z1 + v0 * tau - 0.5 * kG * tau * tau, v0 - kG * tau, 0.0);
  }
  const double t_rest = t1 + 2.0 * span;
  add(t_rest, z0, 0.0, delta0);
  const double lo[3] = {-0.01, -0.01, zmin}, hi[3] = {0.01, 0.01, 1.0};
  write_data(dir_ / "ball.data", steps, lo, hi);
  write_ene(dir_ / "ball.ene", ene);
  const fs::path out = dir_ / "ball.h5";
  const Result res = run(import(c, "ball", out));
  ASSERT_EQ(res.code, 0) << res.err << res.out;

  io::File f(out, io::File::Mode::read);
  EXPECT_EQ(f.attr_string("imported_from"), "mercury");
  const std::vector<double> e = f.open_group("series").read_reals("energy");
  io::Group s = f.open_group("summary");
  const double e0 = s.attr_real("e0");
  ASSERT_EQ(e.size(), expected.size());
  for (std::size_t j = 0; j < e.size(); ++j)
    EXPECT_NEAR(e[j], expected[j], 1e-9 * e0) << "frame " << j;
  EXPECT_EQ(e[0], 0.0);  // the rest state is E's zero
  EXPECT_EQ(f.attr_integer("energy_check_frames"), static_cast<std::int64_t>(steps.size()));
  EXPECT_LE(f.attr_real("energy_check_max_difference"), 1e-9 * e0);
  EXPECT_EQ(f.attr_string("status"), "at_rest");
  EXPECT_EQ(s.attr_real("tau_r"), t_rest);
  EXPECT_EQ(s.attr_real("launch_time"), t1);  // the first frame off the base
  EXPECT_EQ(s.attr_real("launch_velocity"), v0);
  EXPECT_NEAR(s.attr_real("e_max"), expected[1], 1e-12 * e0);

  // A case whose density is not the run's: its masses, and so E(t), disagree with the .ene.
  const fs::path other = dir_ / "other.h5";
  const Result refused = run(import(c, "ball", other, "--set particles.density=9000"));
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.err.find("differs from the source's energies"), std::string::npos)
      << refused.err;
  EXPECT_FALSE(fs::exists(other));
}

// A frictional box: every position, velocity, angular velocity, radius and time written with %.17g
// comes back bit for bit; E(t) includes the rotation, against the closed form.
TEST_F(ImportMercury, EveryFieldRoundTripsExactly) {
  const fs::path c = write_case(
      "box.toml",
      "[scene]\ntype = \"box3d\"\nn_particles = 8\nwidth_x_over_d = 6\nwidth_y_over_d = 6\n"
      "[contact]\nrestitution = 0.8\nfriction = 0.3\n[tap]\namplitude_over_d = 0.5\n");
  const core::Case cs = core::Case::from_file(c);
  const dem::DemParameters p = dem::dem_parameters(cs);
  const double d = p.diameter, r = 0.5 * d, m = p.mass, inertia = 0.4 * m * r * r;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Step> steps;
  std::vector<EneRow> ene;
  std::vector<double> expected;
  double e_rest = 0.0;
  for (int k = 0; k < 5; ++k) {
    Step s;
    s.time = k == 0 ? 0.0 : k * 0.0123456789 / 3.0;
    double total = 0.0, grav = 0.0, tra = 0.0, rot = 0.0;
    for (int i = 0; i < 8; ++i) {
      // A 2 x 2 x 2 lattice 2d apart, jittered: no contacts.
      s.x.push_back((1.5 + 2.0 * (i % 2)) * d + 0.1 * d * u(rng));
      s.y.push_back((1.5 + 2.0 * ((i / 2) % 2)) * d + 0.1 * d * u(rng));
      s.z.push_back((1.5 + 2.0 * (i / 4)) * d + 0.1 * d * u(rng));
      for (auto* a : {&s.vx, &s.vy, &s.vz}) a->push_back(k == 0 ? 0.0 : 0.2 * u(rng));
      for (auto* a : {&s.wx, &s.wy, &s.wz}) a->push_back(k == 0 ? 0.0 : 300.0 * u(rng));
      s.radius.push_back(r);
      tra += 0.5 * m * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]);
      rot += 0.5 * inertia * (s.wx[i] * s.wx[i] + s.wy[i] * s.wy[i] + s.wz[i] * s.wz[i]);
      grav += m * kG * s.z[i];
    }
    total = tra + rot + grav;
    if (k == 0) e_rest = total;
    expected.push_back(total - e_rest);
    ene.push_back({s.time, grav, tra, rot, 0.0});
    steps.push_back(s);
  }
  const double lo[3] = {0, 0, 0}, hi[3] = {6 * d, 6 * d, 1.0};
  write_data(dir_ / "box.data", steps, lo, hi);
  write_ene(dir_ / "box.ene", ene);
  const fs::path out = dir_ / "box.h5";
  const Result res = run(import(c, "box", out));
  ASSERT_TRUE(res.code == 0 || res.code == 3) << res.err << res.out;

  io::File f(out, io::File::Mode::read);
  const std::vector<double> time = f.open_group("series").read_reals("time");
  const std::vector<double> e = f.open_group("series").read_reals("energy");
  io::Group traj = f.open_group("trajectories");
  io::Group imp = f.open_group("imported");
  const std::vector<double> x = traj.read_reals("x"), y = traj.read_reals("y"),
                            z = traj.read_reals("z"), vx = traj.read_reals("vx"),
                            vy = traj.read_reals("vy"), vz = traj.read_reals("v"),
                            wx = imp.read_reals("wx"), wy = imp.read_reals("wy"),
                            wz = imp.read_reals("wz"), radius = imp.read_reals("radius");
  ASSERT_EQ(time.size(), steps.size());
  ASSERT_EQ(z.size(), 8 * steps.size());
  const double e0 = f.open_group("summary").attr_real("e0");
  for (std::size_t k = 0; k < steps.size(); ++k) {
    EXPECT_EQ(time[k], steps[k].time);
    EXPECT_NEAR(e[k], expected[k], 1e-9 * e0) << "frame " << k;
    for (std::size_t i = 0; i < 8; ++i) {
      const std::size_t at = k * 8 + i;
      EXPECT_EQ(x[at], steps[k].x[i]);
      EXPECT_EQ(y[at], steps[k].y[i]);
      EXPECT_EQ(z[at], steps[k].z[i]);
      EXPECT_EQ(vx[at], steps[k].vx[i]);
      EXPECT_EQ(vy[at], steps[k].vy[i]);
      EXPECT_EQ(vz[at], steps[k].vz[i]);
      EXPECT_EQ(wx[at], steps[k].wx[i]);
      EXPECT_EQ(wy[at], steps[k].wy[i]);
      EXPECT_EQ(wz[at], steps[k].wz[i]);
    }
  }
  for (double ri : radius) EXPECT_EQ(ri, r);
}

// Runs `tapdecay run` on a 1D column with trajectories, writes its samples as MercuryDPM files and
// imports them: E(t) and the trajectories as the engine's, `tapdecay cg` gives the same fields and
// postprocess/tdio.py reads the file; with the engine's final state (at its tau_r) as the last
// frame, tau_r is the rest rule's on those frames, the engine's own.
TEST_F(ImportMercury, AnEngineRunComesBackWithItsSeriesRestTimeAndFields) {
  const fs::path c = write_case(
      "col.toml",
      "[scene]\nn_particles = 3\n[contact]\nrestitution = 0.5\n[tap]\namplitude_over_d = 0.3\n"
      "[protocol]\nmax_time = 2.0\n");
  // The run's own samples, every 10 us (its file as the engine writes it).
  const Result ran = run("run -q '" + c.string() +
                         "' --set output.trajectories=true --set output.sample_interval=1e-5");
  ASSERT_EQ(ran.code, 0) << ran.err;
  const fs::path engine_file = dir_ / "out" / "col.h5";
  std::vector<double> time, energy, kin, grav, el, z, v, final_z, final_v;
  double tau_r = 0, end_time = 0, threshold = 0, e0 = 0;
  {
    io::File f(engine_file, io::File::Mode::read);
    io::Group s = f.open_group("series");
    time = s.read_reals("time"), energy = s.read_reals("energy"), kin = s.read_reals("kinetic");
    grav = s.read_reals("gravitational"), el = s.read_reals("elastic");
    z = f.open_group("trajectories").read_reals("z");
    v = f.open_group("trajectories").read_reals("v");
    final_z = f.open_group("final_state").read_reals("z");
    final_v = f.open_group("final_state").read_reals("v");
    io::Group sum = f.open_group("summary");
    tau_r = sum.attr_real("tau_r"), e0 = sum.attr_real("e0"), end_time = sum.attr_real("end_time");
    threshold = sum.attr_real("threshold") * e0;
  }
  ASSERT_GT(time.size(), 100u);
  ASSERT_EQ(end_time, tau_r);
  std::vector<Step> steps;
  std::vector<EneRow> ene;
  auto add = [&](double t, const double* zs, const double* vs) {
    Step st;
    st.time = t;
    for (std::size_t i = 0; i < 3; ++i) {
      st.x.push_back(0.0), st.y.push_back(0.0), st.z.push_back(zs[i]);
      st.vx.push_back(0.0), st.vy.push_back(0.0), st.vz.push_back(vs[i]);
      st.radius.push_back(0.0025);
    }
    steps.push_back(st);
  };
  for (std::size_t k = 0; k < time.size(); ++k) {
    add(time[k], &z[k * 3], &v[k * 3]);
    // The engine's own components (relative to its rest state: differences are what count).
    ene.push_back({time[k], grav[k], kin[k], 0.0, el[k]});
  }
  const double lo[3] = {-0.01, -0.01, 0.0}, hi[3] = {0.01, 0.01, 1.0};
  write_data(dir_ / "col.data", steps, lo, hi);
  write_ene(dir_ / "col.ene", ene);
  const fs::path out = dir_ / "col.mercury.h5";
  // The engine stops at tau_r, between two samples: its samples alone do not reach rest.
  const Result res = run(import(c, "col", out));
  ASSERT_TRUE(res.code == 0 || res.code == 3) << res.err << res.out;
  {
    io::File f(out, io::File::Mode::read);
    io::Group sum = f.open_group("summary");
    EXPECT_EQ(sum.attr_string("engine"), "dem");
    const std::vector<double> e = f.open_group("series").read_reals("energy");
    ASSERT_EQ(e.size(), energy.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < e.size(); ++k) worst = std::max(worst, std::abs(e[k] - energy[k]));
    EXPECT_LE(worst, 1e-9 * e0);
    EXPECT_EQ(f.open_group("trajectories").read_reals("z"), z);
    EXPECT_EQ(f.open_group("trajectories").read_reals("v"), v);
    EXPECT_EQ(f.open_group("series").read_reals("time"), time);
  }
  // The sweep tables' reader takes it as a run.
  const app::RunRecord rec = app::read_run_record(out);
  EXPECT_EQ(rec.n_particles, 3);
  EXPECT_EQ(rec.engine, "dem");

  // With the final state: the rest rule (docs/model.md) on the frames, the first within the
  // threshold after E(t) exceeded it; the last frame is the engine's state at its tau_r.
  add(end_time, final_z.data(), final_v.data());
  write_data(dir_ / "rest.data", steps, lo, hi);
  write_ene(dir_ / "rest.ene", ene);
  double expected = end_time;
  bool armed = false;
  for (std::size_t k = 0; k < time.size(); ++k) {
    if (energy[k] > threshold) armed = true;
    if (armed && energy[k] <= threshold) {
      expected = time[k];
      break;
    }
  }
  const Result at_rest = run(import(c, "rest", dir_ / "rest.h5"));
  ASSERT_EQ(at_rest.code, 0) << at_rest.err << at_rest.out;
  EXPECT_EQ(app::read_run_record(dir_ / "rest.h5").tau_r, expected);
  EXPECT_EQ(expected, tau_r);

  // `tapdecay cg` on both files: the same fields, from the same trajectories.
  ASSERT_EQ(run("cg '" + engine_file.string() + "' -o '" + (dir_ / "a.cg.h5").string() + "'").code,
            0);
  const Result cg = run("cg '" + out.string() + "' -o '" + (dir_ / "b.cg.h5").string() + "'");
  ASSERT_EQ(cg.code, 0) << cg.err;
  // postprocess/ needs Debian's /usr/bin/python3 with h5py and numpy (scripts/install-deps.sh
  // installs them): their absence is a broken set-up, not a reason to skip the tdio check.
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import h5py, numpy' 2>/dev/null"), 0)
      << "/usr/bin/python3 with h5py and numpy is needed (scripts/install-deps.sh)";
  const std::string py =
      "import sys, h5py, numpy as np; sys.path.insert(0, '" + std::string(TAPDECAY_POSTPROCESS) +
      "'); import tdio\n"
      "r = tdio.read_run('" +
      (dir_ / "rest.h5").string() +
      "', states=True)\n"
      "assert r['summary']['tau_r'] == " +
      g17(tau_r) +
      ", r['summary']['tau_r']\n"
      "assert r['attrs']['imported_from'] == 'mercury'\n"
      "a, b = h5py.File('" +
      (dir_ / "a.cg.h5").string() + "', 'r'), h5py.File('" + (dir_ / "b.cg.h5").string() +
      "', 'r')\n"
      "names = []\n"
      "a['coarse_grain'].visit(lambda n: names.append(n) if isinstance(a['coarse_grain'][n], "
      "h5py.Dataset) else None)\n"
      "assert names\n"
      "for n in names: assert np.array_equal(a['coarse_grain'][n][()], b['coarse_grain'][n][()], "
      "equal_nan=True), n\n" +
      // postprocess/compare.py: the engine's run against its import, the same tau_r.
      "import subprocess, os, csv\n"
      "env = dict(os.environ, TAPDECAY='" +
      std::string(TAPDECAY_CLI) +
      "', MPLBACKEND='Agg')\n"
      "subprocess.run(['/usr/bin/python3', '" +
      std::string(TAPDECAY_POSTPROCESS) + "/compare.py', 'runs', '" + engine_file.string() +
      "', '" + (dir_ / "rest.h5").string() + "', '-o', '" + (dir_ / "cmp").string() +
      "'], env=env, check=True, capture_output=True)\n"
      "rows = list(csv.DictReader(open('" +
      (dir_ / "cmp" / "compare_table.csv").string() +
      "')))\n"
      "assert rows[0]['quantity'] == 'tau_r (s)' and float(rows[0]['b_minus_a']) == 0.0, rows\n";
  std::ofstream(dir_ / "check.py") << py;
  const std::string cmd = "/usr/bin/python3 '" + (dir_ / "check.py").string() + "' 2>'" +
                          (dir_ / "py.txt").string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(dir_ / "py.txt");
}

// Malformed MercuryDPM files: exit 2, the file and line named, no run file.
TEST_F(ImportMercury, MalformedFilesAreRefusedNamingTheFileAndLine) {
  const fs::path c = write_case("two.toml", "[scene]\nn_particles = 2\n");
  const std::string header = "2 0 0 0 0 1 1 1\n";
  const std::string p0 = "0 0 0.0025 0 0 0 0.0025 0 0 0 0 0 0 0\n";
  const std::string p1 = "0 0 0.0075 0 0 0 0.0025 0 0 0 0 0 0 0\n";
  const std::string step1 = "2 0.001 0 0 0 1 1 1\n" + p0 + p1;
  const std::string ene = "time gravitEnergy traKineticEnergy rotKineticEnergy elasticEnergy\n";
  struct Bad {
    const char* name;
    std::string data, ene;
    bool with_ene;
    std::string mention;
  };
  const std::vector<Bad> bad = {
      {"truncated", header + p0 + p1 + "2 0.001 0 0 0 1 1 1\n" + p0, ene, true, ".data:5:"},
      {"wrong_n", "3 0 0 0 0 1 1 1\n" + p0 + p1 + step1, ene, true, ".data:1:"},
      {"n_too_large", header + p0 + p1 + "2 0.001 0 0 0 1 1 1\n" + p0 + "2 0.002 0 0 0 1 1 1\n",
       ene, true, ".data:6:"},
      {"non_numeric", header + p0 + "0 0 abc 0 0 0 0.0025 0 0 0 0 0 0 0\n" + step1, ene, true,
       ".data:3:"},
      {"nan", header + p0 + p1 + "2 nan 0 0 0 1 1 1\n" + p0 + p1, ene, true, ".data:4:"},
      {"missing_ene", header + p0 + p1 + step1, "", false, ".ene"},
      {"bad_ene", header + p0 + p1 + step1, ene + "0 1 2 x 4 0 0 0\n", true, ".ene:2:"},
  };
  for (const Bad& b : bad) {
    std::ofstream(dir_ / (std::string(b.name) + ".data")) << b.data;
    if (b.with_ene) std::ofstream(dir_ / (std::string(b.name) + ".ene")) << b.ene;
    const fs::path out = dir_ / (std::string(b.name) + ".h5");
    const Result r = run(import(c, b.name, out));
    EXPECT_EQ(r.code, 2) << b.name << ": " << r.err;
    EXPECT_NE(r.err.find(std::string(b.name) + b.mention), std::string::npos)
        << b.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << b.name;
  }
  // No .data at all, and a particle count other than the case's.
  Result r = run(import(c, "nothing", dir_ / "nothing.h5"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nothing.data"), std::string::npos) << r.err;
  const fs::path three = write_case("three.toml", "[scene]\nn_particles = 3\n");
  std::ofstream(dir_ / "ok.data") << header + p0 + p1 + step1;
  std::ofstream(dir_ / "ok.ene") << ene;
  r = run(import(three, "ok", dir_ / "ok.h5"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("ok.data:1: N = 2 particles; the case has scene.n_particles = 3"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "ok.h5"));
  // Motion the column cannot hold: a lateral velocity, a rotation (their energy would be missing).
  const std::string sideways = "0 0 0.0075 0.1 0 0 0.0025 0 0 0 0 0 0 0\n";
  const std::string spinning = "0 0 0.0075 0 0 0 0.0025 0 0 0 0 0 40 0\n";
  for (const auto& [name, line, what] : {std::tuple{"sideways", sideways, "a lateral velocity"},
                                         std::tuple{"spinning", spinning, "a rotation"}}) {
    std::ofstream(dir_ / (std::string(name) + ".data"))
        << header + p0 + p1 + step1 + "2 0.002 0 0 0 1 1 1\n" + p0 + line;
    std::ofstream(dir_ / (std::string(name) + ".ene")) << ene;
    r = run(import(c, name, dir_ / "moving.h5"));
    EXPECT_EQ(r.code, 2) << name;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("frame 2"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "moving.h5"));
  }
  // The same files with the case they fit: imported.
  r = run(import(c, "ok", dir_ / "ok.h5"));
  EXPECT_TRUE(r.code == 0 || r.code == 3) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "ok.h5"));
}

// One file per time step (PREFIX.data.N, numbered or zero-padded) reads as one file, in the order
// of N; 2D time steps (x, y up) become the slot's (x, z).
TEST_F(ImportMercury, OneFilePerStepAnd2D) {
  const fs::path c = write_case("slot.toml",
                                "[scene]\ntype = \"slot2d\"\nn_particles = 1\nwidth_x_over_d = 4\n"
                                "[contact]\nfriction = 0.3\n[tap]\namplitude_over_d = 0.5\n");
  const double r = 0.0025;
  // 2D: N time xmin ymin xmax ymax; x y vx vy radius alpha omega info.
  for (int k = 0; k < 12; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "slot.data.%04d", k);
    std::ofstream f(dir_ / name);
    const double t = k * 1e-3, y = 0.01 - 0.5 * kG * t * t;
    f << "1 " << g17(t) << " 0 0 0.02 1\n"
      << "0.01 " << g17(y) << " 0.1 " << g17(-kG * t) << ' ' << g17(r) << " 0 " << (k ? 5.0 : 0.0)
      << " 0\n";
  }
  std::ofstream(dir_ / "slot.ene") << "time gravitEnergy traKineticEnergy\n";
  const Result res = run(import(c, "slot", dir_ / "slot.h5"));
  ASSERT_TRUE(res.code == 0 || res.code == 3) << res.err;
  io::File f(dir_ / "slot.h5", io::File::Mode::read);
  const std::vector<double> time = f.open_group("series").read_reals("time");
  ASSERT_EQ(time.size(), 12u);
  for (int k = 0; k < 12; ++k) EXPECT_EQ(time[k], k * 1e-3);
  io::Group traj = f.open_group("trajectories");
  const std::vector<double> z = traj.read_reals("z"), y = traj.read_reals("y");
  EXPECT_EQ(z[3], 0.01 - 0.5 * kG * 3e-3 * 3e-3);
  EXPECT_EQ(y[3], r);  // the slot's middle, d/2
  EXPECT_EQ(f.open_group("imported").read_reals("wy")[3], 5.0);
  EXPECT_EQ(f.attr_integer("energy_check_frames"), 0);  // .ene without rows at these times
}

}  // namespace
}  // namespace tapdecay
