// `tapdecay export lammps` (src/app/export_lammps.cpp, docs/lammps.md) without LAMMPS: the deck's
// contact constants against Eq. 3, 4 computed here, the data file's bed against the column's
// static equilibrium computed here, the walls and boundaries of each scene, and the refusals
// (exit 2, nothing written).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli.hpp"
#include "tapdecay/app/export_lammps.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

// Eq. 3, 4 for reduced mass m_ij, restitution eps and contact time t_c, written out here.
double spring(double m_ij, double eps, double tc) {
  return m_ij * (kPi * kPi + std::log(eps) * std::log(eps)) / (tc * tc);
}
double dashpot(double m_ij, double eps, double tc) {
  return -2.0 * m_ij * std::log(eps) / tc;
}

// The numbers after `prefix` on the deck's line that starts with it.
std::vector<double> numbers_after(const std::string& deck, const std::string& prefix) {
  std::istringstream in(deck);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(prefix, 0) == 0) {
      std::istringstream s(line.substr(prefix.size()));
      std::vector<double> v;
      double x;
      while (s >> x) v.push_back(x);
      return v;
    }
  ADD_FAILURE() << "no line '" << prefix << "' in the deck:\n" << deck;
  return {};
}

bool has_line(const std::string& text, const std::string& line) {
  return ("\n" + text).find("\n" + line) != std::string::npos;
}

// The Atoms section of a data file: rows of id type diameter density x y z.
std::vector<std::vector<double>> atoms(const std::string& data) {
  std::istringstream in(data.substr(data.find("Atoms # sphere")));
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<double> r;
    double x;
    while (s >> x) r.push_back(x);
    if (!r.empty()) rows.push_back(r);
  }
  return rows;
}

core::Case column_case() {
  return core::Case::from_string(
      "[scene]\nn_particles = 5\n[particles]\ndiameter = 0.004\ndensity = 2500.0\n"
      "[contact]\nrestitution = 0.8\nwall_restitution = 0.7\ncontact_time = 2e-5\n"
      "[tap]\nwaveform = \"half_sine\"\nfrequency = 40.0\namplitude_over_d = 1.5\n"
      "[output]\nsample_interval = 1e-3\n",
      "column.toml");
}

TEST(ExportLammps, ColumnConstantsFollowEq3And4WithEachContactsReducedMass) {
  const app::LammpsExport e = app::export_lammps(column_case());
  const double m = 2500.0 * kPi * 0.004 * 0.004 * 0.004 / 6.0, tc = 2e-5;
  // Pair: m_ij = m/2; the wall: m_ij = m (infinite mass), with eps_w.
  const auto pair = numbers_after(e.deck, "pair_coeff 1 1 hooke ");
  ASSERT_GE(pair.size(), 2u);
  EXPECT_NEAR(pair[0], spring(m / 2, 0.8, tc), 1e-12 * pair[0]);
  EXPECT_NEAR(pair[1], dashpot(m / 2, 0.8, tc), 1e-12 * pair[1]);
  const auto base = numbers_after(e.deck, "fix base all wall/gran/region granular hooke ");
  ASSERT_GE(base.size(), 2u);
  EXPECT_NEAR(base[0], spring(m, 0.7, tc), 1e-12 * base[0]);
  EXPECT_NEAR(base[1], dashpot(m, 0.7, tc), 1e-12 * base[1]);
  // A linear dashpot, no friction in the column, the time step and gravity of the case.
  EXPECT_NE(e.deck.find("tangential linear_nohistory 0.0 0.0 damping velocity rolling none"),
            std::string::npos);
  EXPECT_NEAR(numbers_after(e.deck, "timestep ")[0], 0.02 * tc, 1e-18);
  EXPECT_EQ(numbers_after(e.deck, "fix gravity all gravity ")[0], 9.81);
  // The half-sine's z_b(t) = A sin(2 pi f t) while t <= 1/(2f), on a moving plane region.
  const std::regex zb(
      R"(variable z_b equal v_tap_on\*\(v_t<=([0-9.e+-]+)\)\*([0-9.e+-]+)\*sin\(([0-9.e+-]+)\*v_t\))");
  std::smatch mz;
  ASSERT_TRUE(std::regex_search(e.deck, mz, zb)) << e.deck;
  EXPECT_NEAR(std::stod(mz[1]), 1.0 / 80.0, 1e-15);
  EXPECT_NEAR(std::stod(mz[2]), 1.5 * 0.004, 1e-15);
  EXPECT_NEAR(std::stod(mz[3]), 2.0 * kPi * 40.0, 1e-12);
  EXPECT_TRUE(has_line(e.deck, "region base plane 0 0 0 0 0 1 side in move NULL NULL v_z_b"));
  EXPECT_EQ(e.deck.find("side_x"), std::string::npos);
  // A frame every sample_interval / dt = 1e-3 / 4e-7 steps.
  EXPECT_EQ(e.sample_every, 2500);
  EXPECT_TRUE(has_line(e.deck,
                       "dump frames all custom 2500 tap.dump id radius mass x y z vx vy "
                       "vz omegax omegay omegaz"));
}

TEST(ExportLammps, ColumnDataFileIsTheStaticEquilibriumOfTheLinearLaw) {
  const app::LammpsExport e = app::export_lammps(column_case());
  const auto rows = atoms(e.data);
  ASSERT_EQ(rows.size(), 5u);
  const double d = 0.004, m = 2500.0 * kPi * d * d * d / 6.0, tc = 2e-5, g = 9.81;
  // The contact below particle i carries the weight of the particles from i up.
  double z = 0.5 * d - 5.0 * m * g / spring(m, 0.7, tc);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 7u);
    EXPECT_EQ(rows[i][0], static_cast<double>(i + 1));
    EXPECT_EQ(rows[i][1], 1.0);
    EXPECT_EQ(rows[i][2], d);
    EXPECT_EQ(rows[i][3], 2500.0);
    EXPECT_EQ(rows[i][4], 0.0);
    EXPECT_EQ(rows[i][5], 0.0);
    EXPECT_NEAR(rows[i][6], z, 1e-15);
    z += d - static_cast<double>(4 - i) * m * g / spring(m / 2, 0.8, tc);
  }
  EXPECT_NE(e.data.find("5 atoms"), std::string::npos);
  EXPECT_EQ(e.case_text, column_case().to_toml());
}

TEST(ExportLammps, FrictionalBoxHasHistorySideWallsAndItsOwnConstants) {
  const core::Case c = core::Case::from_string(
      "[scene]\ntype = \"box3d\"\nn_particles = 40\nwidth_x_over_d = 4.0\nwidth_y_over_d = 3.0\n"
      "[contact]\nrestitution = 0.9\ncontact_time = 1e-4\nfriction = 0.5\nbase_friction = 0.3\n"
      "[walls]\nrestitution = 0.6\nfriction = 0.2\n[tap]\nwaveform = \"raised_cosine\"\n"
      "[output]\nsample_interval = 2e-3\n",
      "box.toml");
  const app::LammpsExport e = app::export_lammps(c);
  const double d = 0.005, m = 7850.0 * kPi * d * d * d / 6.0, tc = 1e-4;
  const auto pair = numbers_after(e.deck, "pair_coeff 1 1 hooke ");
  ASSERT_GE(pair.size(), 2u);
  EXPECT_NEAR(pair[0], spring(m / 2, 0.9, tc), 1e-12 * pair[0]);
  // k_t = 2/7 k_n, zeta_t = zeta_n (x_gamma_t = 1), mu per contact type.
  const std::regex tangential(
      R"(tangential linear_history ([0-9.e+-]+) ([0-9.e+-]+) ([0-9.e+-]+))");
  std::vector<std::vector<double>> t;
  for (auto it = std::sregex_iterator(e.deck.begin(), e.deck.end(), tangential);
       it != std::sregex_iterator(); ++it)
    t.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3])});
  ASSERT_EQ(t.size(), 5u);  // pair, base, side x, side y, the base at rest after the tap
  EXPECT_NEAR(t[0][0], 2.0 / 7.0 * spring(m / 2, 0.9, tc), 1e-12 * t[0][0]);
  EXPECT_EQ(t[0][1], 1.0);
  EXPECT_EQ(t[0][2], 0.5);
  EXPECT_NEAR(t[1][0], 2.0 / 7.0 * spring(m, 0.9, tc), 1e-12 * t[1][0]);
  EXPECT_EQ(t[1][2], 0.3);
  EXPECT_NEAR(t[2][0], 2.0 / 7.0 * spring(m, 0.6, tc), 1e-12 * t[2][0]);
  EXPECT_EQ(t[2][2], 0.2);
  const auto side = numbers_after(e.deck, "fix side_x all wall/gran granular hooke ");
  EXPECT_NEAR(side[1], dashpot(m, 0.6, tc), 1e-12 * side[1]);
  EXPECT_TRUE(has_line(e.deck, "boundary f f m"));
  for (auto [axis, width] : {std::pair{"xplane", 4.0 * d}, {"yplane", 3.0 * d}}) {
    std::smatch mw;
    ASSERT_TRUE(std::regex_search(e.deck, mw, std::regex(std::string(axis) + " 0.0 ([0-9.e+-]+)")));
    EXPECT_NEAR(std::stod(mw[1]), width, 1e-15) << axis;
  }
  // Every sphere inside the box, none overlapping a wall.
  const auto rows = atoms(e.data);
  ASSERT_EQ(rows.size(), 40u);
  for (const auto& r : rows) {
    EXPECT_GE(r[4], 0.5 * d);
    EXPECT_LE(r[4], 4.0 * d - 0.5 * d);
    EXPECT_GE(r[5], 0.5 * d);
    EXPECT_LE(r[5], 3.0 * d - 0.5 * d);
    EXPECT_GE(r[6], 0.5 * d);
  }
  // The relaxation's drag: gamma = m packing.relax_damping (20/s by default).
  EXPECT_NEAR(numbers_after(e.deck, "fix drag all viscous ")[0], 20.0 * m, 1e-15);
}

TEST(ExportLammps, PeriodicBoxHasNoSideWallsAndALaunchSetsTheVelocity) {
  const core::Case c = core::Case::from_string(
      "[scene]\ntype = \"box3d\"\nn_particles = 50\nwidth_x_over_d = 5.0\nwidth_y_over_d = 5.0\n"
      "lateral_boundary = \"periodic\"\n[tap]\nwaveform = \"launch_velocity\"\nfrequency = 20.0\n"
      "amplitude_over_d = 1.0\n[output]\nsample_interval = 1e-3\n",
      "periodic.toml");
  const app::LammpsExport e = app::export_lammps(c);
  EXPECT_TRUE(has_line(e.deck, "boundary p p m"));
  EXPECT_EQ(e.deck.find("side_x"), std::string::npos);
  EXPECT_EQ(e.deck.find(" move "), std::string::npos);  // the base stays still
  const auto v = numbers_after(e.deck, "velocity all set 0.0 0.0 ");
  ASSERT_FALSE(v.empty());
  EXPECT_NEAR(v[0], 2.0 * kPi * 20.0 * 0.005, 1e-15);
  EXPECT_EQ(atoms(e.data).size(), 50u);
}

TEST(ExportLammps, RefusesWhatLammpsCannotExpressNamingTheKey) {
  auto refused = [](const std::string& text, const std::string& key) {
    try {
      app::export_lammps(core::Case::from_string(text, "refused.toml"));
      ADD_FAILURE() << "not refused: " << key;
    } catch (const InputError& err) {
      ASSERT_FALSE(err.problems().empty());
      EXPECT_NE(err.problems()[0].find(key), std::string::npos) << err.problems()[0];
    }
  };
  refused("[scene]\nengine = \"bsr\"\n[output]\nsample_interval = 1e-3\n", "scene.engine");
  refused("[output]\nsample_interval = 0.0\n", "output.sample_interval");
}

class ExportLammpsCli : public test::CliTest {
 protected:
  ExportLammpsCli() : CliTest("tapdecay_export_") {}
  test::CliResult export_lammps(const fs::path& c, const fs::path& out) const {
    std::string args = "export lammps ";
    args += q(c);
    args += ' ';
    args += q(out);
    return run(args);
  }
};

TEST_F(ExportLammpsCli, WritesTheFourFilesAndNothingOnRefusal) {
  const fs::path good = dir_ / "good.toml", bad = dir_ / "bad.toml";
  std::ofstream(good) << "[scene]\nn_particles = 2\n[output]\nsample_interval = 1e-3\n";
  std::ofstream(bad) << "[scene]\nengine = \"bsr\"\n[output]\nsample_interval = 1e-3\n";
  const auto ok = export_lammps(good, dir_ / "ok");
  EXPECT_EQ(ok.code, 0) << ok.err;
  for (const char* f : {app::kLammpsDeck, app::kLammpsData, app::kLammpsCase, app::kLammpsReadme})
    EXPECT_TRUE(fs::exists(dir_ / "ok" / f)) << f;
  const auto no = export_lammps(bad, dir_ / "no");
  EXPECT_EQ(no.code, 2);
  EXPECT_NE(no.err.find("scene.engine"), std::string::npos) << no.err;
  EXPECT_FALSE(fs::exists(dir_ / "no"));
}

}  // namespace
}  // namespace tapdecay
