// `tapdecay import lammps` (src/app/import_lammps.cpp, docs/lammps.md) without LAMMPS: an export
// folder whose tap.dump, tap.info and tap.thermo this test writes in LAMMPS' formats, of a ball in
// exact free flight; E(t) against its closed form, and the refusals of malformed files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tapdecay/app/export_lammps.hpp"
#include "tapdecay/app/import_lammps.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi, kG = 9.81;

// One ball launched at v_peak = 2 pi f A (launch_velocity): d = 5 mm, steel, eps_w = 0.8.
constexpr double kD = 0.005, kRho = 7850.0, kTc = 1e-4, kEps = 0.8, kF = 30.0, kA = 0.5 * kD;
constexpr double kDt = 0.02 * kTc;
constexpr std::int64_t kEvery = 500;  // steps between frames: sample_interval 1e-3 s

class ImportLammps : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("tapdecay_import_lammps_" + std::to_string(rd()));
    const core::Case c = core::Case::from_string(
        "[scene]\nn_particles = 1\n[contact]\nrestitution = 0.8\ncontact_time = 1e-4\n"
        "[tap]\nwaveform = \"launch_velocity\"\nfrequency = 30.0\namplitude_over_d = 0.5\n"
        "[output]\nsample_interval = 1e-3\n",
        "ball.toml");
    app::write_lammps_export(app::export_lammps(c), dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  double mass() const { return kRho * kPi * kD * kD * kD / 6.0; }
  // The ball's static overlap on the base (Eq. 3 with m_ij = m): m g / k_w.
  double k_wall() const {
    return mass() * (kPi * kPi + std::log(kEps) * std::log(kEps)) / (kTc * kTc);
  }
  double z_rest() const { return 0.5 * kD - mass() * kG / k_wall(); }

  // A dump frame in the exported deck's format (columns in another order than the deck's, to
  // show that the reader goes by the header).
  static std::string frame(std::int64_t step, double r, double m, double z, double vz) {
    return fmt::format(
        "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff mm\n-0.005 0.005\n"
        "-0.005 0.005\n-0.005 0.995\nITEM: ATOMS id mass radius x y z vx vy vz omegax omegay "
        "omegaz\n1 {:.17g} {:.17g} 0 0 {:.17g} 0 0 {:.17g} 0 0 0\n",
        step, m, r, z, vz);
  }

  // The rest state, the tap's own t = 0 frame (the launch velocity set), then `frames` frames of
  // free flight; tap.thermo beside it.
  void write_run(int frames, double thermo_scale = 1.0) const {
    const double m = mass(), v0 = 2.0 * kPi * kF * kA;
    std::ofstream dump(dir_ / app::kLammpsDump), thermo(dir_ / app::kLammpsThermo);
    thermo << "# step time_s ke_J erot_J\n";
    dump << frame(0, 0.5 * kD, m, z_rest(), 0.0) << frame(0, 0.5 * kD, m, z_rest(), v0);
    for (int k = 1; k <= frames; ++k) {
      const std::int64_t step = k * kEvery;
      const double t = static_cast<double>(step) * kDt;
      const double v = v0 - kG * t;
      dump << frame(step, 0.5 * kD, m, z_rest() + v0 * t - 0.5 * kG * t * t, v);
      thermo << fmt::format("{} {:.17g} {:.17g} 0\n", step, t, thermo_scale * 0.5 * m * v * v);
    }
    std::ofstream(dir_ / app::kLammpsInfo) << fmt::format(
        "dt {:.17g}\ntap_step 0\nrelax_steps 1000\nrelax_kinetic 0\nsample_every {}\n", kDt,
        kEvery);
  }

  fs::path dir_;
};

TEST_F(ImportLammps, FreeFlightHasTheClosedFormEnergyAndTrajectory) {
  write_run(90);  // 0.09 s, before the ball is back on the base at 2 v0/g = 0.096 s
  const fs::path out = dir_ / "ball.h5";
  const app::RunRecord r = app::import_lammps(dir_, out);
  EXPECT_NE(r.status, "at_rest");  // the frames end in flight

  io::File f(out, io::File::Mode::read);
  EXPECT_EQ(f.attr_string("imported_from"), "lammps");
  io::Group s = f.open_group("series");
  const std::vector<double> t = s.read_reals("time"), e = s.read_reals("energy");
  const std::vector<double> z = f.open_group("trajectories").read_reals("z");
  // Frame 0 is the rest state (E = 0); the tap's own t = 0 frame is dropped (same time).
  ASSERT_EQ(t.size(), 91u);
  ASSERT_EQ(z.size(), 91u);
  EXPECT_EQ(e[0], 0.0);
  // In flight: E = 1/2 m v0^2 (kinetic + gravitational, conserved) - 1/2 k_w delta0^2 (the rest
  // state's elastic energy, now released).
  const double m = mass(), v0 = 2.0 * kPi * kF * kA, delta0 = 0.5 * kD - z_rest();
  const double e_flight = 0.5 * m * v0 * v0 - 0.5 * k_wall() * delta0 * delta0;
  const double e0 = 0.5 * m * v0 * v0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    EXPECT_NEAR(t[k], static_cast<double>(k * kEvery) * kDt, 1e-15);
    EXPECT_NEAR(e[k], e_flight, 1e-9 * e0) << "frame " << k;
    EXPECT_NEAR(z[k], z_rest() + v0 * t[k] - 0.5 * kG * t[k] * t[k], 1e-15);
  }
}

TEST_F(ImportLammps, RefusesADumpWithoutAVelocityColumnNamingFileAndLine) {
  std::ofstream(dir_ / app::kLammpsDump)
      << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff mm\n0 1\n0 1\n0 1\n"
         "ITEM: ATOMS id radius mass x y z vx vy\n1 0.0025 0.0005 0 0 0.0025 0 0\n";
  std::ofstream(dir_ / app::kLammpsInfo) << "dt 2e-6\ntap_step 0\n";
  try {
    app::read_lammps_run(dir_);
    FAIL() << "not refused";
  } catch (const InputError& err) {
    const std::string m = err.problems().at(0);
    EXPECT_NE(m.find("tap.dump line 9"), std::string::npos) << m;
    EXPECT_NE(m.find("'vz'"), std::string::npos) << m;
  }
}

TEST_F(ImportLammps, RefusesAThermoFileOfAnotherRun) {
  write_run(10, 1.01);
  try {
    app::read_lammps_run(dir_);
    FAIL() << "not refused";
  } catch (const InputError& err) {
    EXPECT_NE(err.problems().at(0).find("not of one run"), std::string::npos)
        << err.problems().at(0);
  }
}

TEST_F(ImportLammps, RefusesAFolderThatLammpsDidNotRunIn) {
  EXPECT_THROW(app::read_lammps_run(dir_), InputError);  // no tap.info, no tap.dump
  EXPECT_FALSE(fs::exists(dir_ / "ball.h5"));
}

}  // namespace
}  // namespace tapdecay
