// The coarse-grained time series of DEM run files (/coarse_grain, src/bridge/record.cpp) and
// `tapdecay cg`: conservation against the run's own independent records (N m, the centre-of-mass
// velocity of /series, the particles' kinetic energy from /trajectories), consistency of the two
// routes, and the failure modes (exit code 2, nothing half-written).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "run_folder.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay {
namespace {

namespace fs = std::filesystem;

class CgRun : public bridge_test::RunFolder {
 protected:
  core::Case make_case(const std::vector<std::string>& extra) const {
    std::vector<std::string> sets{
        "scene.n_particles=4",          "contact.restitution=0.9",
        "contact.contact_time=1e-4",    "tap.amplitude_over_d=1.0",
        "output.sample_interval=0.002", "output.directory=\"" + dir_.string() + "\""};
    sets.insert(sets.end(), extra.begin(), extra.end());
    return core::Case::from_string("", "cg", sets);
  }
};

TEST_F(CgRun, RunFileHoldsConservingProfilesOnlyWhenAsked) {
  const fs::path plain = run(make_case({}), "plain");
  {
    io::File f(plain, io::File::Mode::read);
    EXPECT_FALSE(f.has("coarse_grain"));
  }
  const fs::path file = run(make_case({"coarse_grain.enabled=true"}), "cg");
  io::File f(file, io::File::Mode::read);
  ASSERT_TRUE(f.has("coarse_grain"));
  EXPECT_FALSE(f.has("trajectories"));  // the recorder does not switch them on in the file
  io::Group s = f.open_group("summary");
  const double mass = s.attr_real("mass") * static_cast<double>(s.attr_integer("n_particles"));
  io::Group g = f.open_group("coarse_grain");
  io::Group series = f.open_group("series");
  const auto t = g.read_reals("time"), ts = series.read_reals("time");
  ASSERT_EQ(t, ts);  // interval 0: every sample
  const auto m = g.read_reals("total_mass"), p = g.read_reals("total_momentum");
  const auto vcm = series.read_reals("v_cm");
  const auto ef = g.read_reals("kinetic_energy_flow"), et = g.read_reals("kinetic_energy_thermal");
  const auto ke = series.read_reals("kinetic");
  double pmax = 0, kmax = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    pmax = std::max(pmax, std::abs(mass * vcm[i])), kmax = std::max(kmax, ke[i]);
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(m[i], mass, 1e-13 * mass) << i;
    EXPECT_NEAR(p[i], mass * vcm[i], 1e-12 * pmax) << i;
    // /series/kinetic is relative to the rest state, whose kinetic energy is <= 1e-16 N m g d.
    EXPECT_NEAR(ef[i] + et[i], ke[i], 1e-12 * kmax + 1e-15) << i;
  }
  const auto rho = g.read_reals("density"), edges = g.read_reals("z_edges");
  EXPECT_EQ(rho.size(), t.size() * (edges.size() - 1));
  for (double x : rho) ASSERT_TRUE(std::isfinite(x) && x >= -1e-12);
}

TEST_F(CgRun, CommandCoarseGrainsStoredTrajectoriesLikeTheRun) {
  const fs::path file =
      run(make_case({"coarse_grain.enabled=true", "output.trajectories=true",
                     "coarse_grain.interval=0.01", "coarse_grain.kernel=\"lucy\""}),
          "both");
  const fs::path out = dir_ / "both.cg.h5";
  ASSERT_EQ(cli("cg '" + file.string() + "'"), kExitOk);
  ASSERT_TRUE(fs::exists(out));
  io::File a(file, io::File::Mode::read), b(out, io::File::Mode::read);
  io::Group ga = a.open_group("coarse_grain"), gb = b.open_group("coarse_grain");
  EXPECT_EQ(ga.read_reals("time"), gb.read_reals("time"));
  EXPECT_EQ(ga.read_reals("density"), gb.read_reals("density"));
  EXPECT_EQ(ga.read_reals("kinetic_stress"), gb.read_reals("kinetic_stress"));
  EXPECT_EQ(gb.attr_string("kernel"), "lucy");
  const auto t = ga.read_reals("time");
  // Snapshot i is the first sample at or after i x interval (samples come every 0.002 s).
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_GE(t[i], 0.01 * static_cast<double>(i) - 1e-9);
    EXPECT_LT(t[i], 0.01 * static_cast<double>(i) + 0.002 + 1e-9);
  }
  // The particles' kinetic energy from /trajectories against the fields' energy split.
  io::Group traj = a.open_group("trajectories");
  const auto v = traj.read_reals("v"), ts = a.open_group("series").read_reals("time");
  const double m1 = a.open_group("summary").attr_real("mass");
  const auto ef = gb.read_reals("kinetic_energy_flow"),
             et = gb.read_reals("kinetic_energy_thermal");
  const std::size_t n = v.size() / ts.size();
  for (std::size_t i = 0, row = 0; i < t.size(); ++i) {
    while (ts[row] != t[i]) ++row;
    double ke = 0;
    for (std::size_t k = 0; k < n; ++k) ke += 0.5 * m1 * v[row * n + k] * v[row * n + k];
    EXPECT_NEAR(ef[i] + et[i], ke, 1e-12 * ke + 1e-18);
  }
  // Overrides: a different width through --set, time smoothing keeps the mass.
  const fs::path out2 = dir_ / "w.h5";
  ASSERT_EQ(cli("cg '" + file.string() + "' -o '" + out2.string() +
                "' --set coarse_grain.width_over_d=1.5 --set coarse_grain.time_width=0.02"),
            kExitOk);
  io::File c(out2, io::File::Mode::read);
  io::Group gc = c.open_group("coarse_grain");
  EXPECT_DOUBLE_EQ(gc.attr_real("width"), 1.5 * 0.005);
  const double mass = m1 * static_cast<double>(n);
  for (double x : gc.read_reals("total_mass")) EXPECT_NEAR(x, mass, 1e-13 * mass);
}

TEST_F(CgRun, CommandStartsTheContinuumFromASnapshot) {
  const fs::path file = run(make_case({"output.trajectories=true"}), "cont");
  const fs::path out = dir_ / "cont.cg.h5";
  ASSERT_EQ(cli("cg '" + file.string() + "' --continuum density_aware --from 0.05 --until 0.08"),
            kExitOk);
  io::File f(out, io::File::Mode::read);
  ASSERT_TRUE(f.has("continuum"));
  io::Group g = f.open_group("continuum");
  EXPECT_EQ(g.attr_string("kernel"), "density_aware");
  const auto t = g.read_reals("time"), m = g.read_reals("bsr_mass");
  const auto zd = g.read_reals("dem_z_cm"), zb = g.read_reals("bsr_z_cm");
  ASSERT_GE(t.size(), 10u);
  EXPECT_GE(t.front(), 0.05);
  EXPECT_LE(t.back(), 0.08 + 1e-9);
  const double mass = 4 * f.open_group("coarse_grain").attr_real("particle_mass");
  for (double x : m) EXPECT_NEAR(x, mass, 1e-9 * mass);
  // The start is the CG state: the centre of mass agrees up to the midpoint rule's O(h^2).
  EXPECT_NEAR(zb.front(), zd.front(), 1e-5 * 0.005);
  const auto rho = g.read_reals("bsr_density"), edges = g.read_reals("z_edges");
  EXPECT_EQ(rho.size(), t.size() * (edges.size() - 1));
  // A kernel the registry does not know: exit code 2, nothing written.
  const fs::path bad = dir_ / "bad.h5";
  EXPECT_EQ(cli("cg '" + file.string() + "' -o '" + bad.string() + "' --continuum nope"),
            kExitBadInput);
  EXPECT_FALSE(fs::exists(bad));
  EXPECT_FALSE(fs::exists(bad.string() + ".part"));
}

TEST_F(CgRun, CommandRefusesARunWithoutTrajectories) {
  const fs::path file = run(make_case({}), "bare");
  const fs::path out = dir_ / "bare.cg.h5";
  std::string err;
  EXPECT_EQ(cli("cg '" + file.string() + "'", &err), kExitBadInput);
  EXPECT_NE(err.find("output.trajectories = true"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".part"));
  EXPECT_EQ(cli("cg '" + (dir_ / "missing.h5").string() + "'", &err), kExitBadInput);
  EXPECT_EQ(cli("cg '" + file.string() + "' --set coarse_grain.kernel=box", &err), kExitBadInput);
  const fs::path bsr = run(make_case({"scene.engine=\"bsr\"", "scene.n_particles=2"}), "bsr");
  EXPECT_EQ(cli("cg '" + bsr.string() + "'", &err), kExitBadInput);
  EXPECT_NE(err.find("continuum"), std::string::npos) << err;
}

TEST_F(CgRun, InconsistentCasesAreInputErrors) {
  EXPECT_THROW(
      app::validate_case(make_case({"coarse_grain.enabled=true", "output.sample_interval=0"})),
      InputError);
  EXPECT_THROW(app::validate_case(make_case({"coarse_grain.enabled=true", "scene.engine=\"bsr\""})),
               InputError);
  EXPECT_THROW(
      app::validate_case(make_case({"coarse_grain.enabled=true", "coarse_grain.interval=0.001"})),
      InputError);
  EXPECT_TRUE(app::validate_case(make_case({"coarse_grain.enabled=true"})).empty());
  const auto w =
      app::validate_case(make_case({"coarse_grain.enabled=true", "output.write_file=false"}));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("output.write_file"), std::string::npos);
}

}  // namespace
}  // namespace tapdecay
