// Tangential contact (Eq. 2) and rotation against closed forms: a sphere sliding on the base
// decelerates at mu g until it rolls at 5/7 of its initial speed; a rolling sphere keeps rolling;
// an oblique frictional impact on a wall never gains energy at any angle; the tangential history is
// dropped when a contact opens; mu = 0 selects the engine without history and rotation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

constexpr double kD = 0.005, kM = 0.0005, kTc = 1e-4, kDt = kTc / 50;

BoxSpec spec(int n, double gravity, double eps, double mu) {
  BoxSpec s;
  s.n_particles = n;
  s.diameter = kD;
  s.mass = kM;
  s.gravity = gravity;
  s.law.pair = NormalContact::from_restitution(0.5 * kM, eps, kTc);
  s.law.wall = NormalContact::from_restitution(kM, eps, kTc);
  s.side = NormalContact::from_restitution(kM, eps, kTc);
  s.width_x = s.width_y = 20 * kD;
  s.skin = 0.1 * kD;
  s.friction = s.base_friction = s.side_friction = mu;
  return s;
}

using Box = Box3D<true>;

// Kinetic energy, translation and rotation (I = 2/5 m r^2).
double kinetic(const Box::State& s, std::size_t i = 0) {
  const double r = 0.5 * kD, io = 0.4 * r * r;
  return 0.5 * kM *
         (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i] +
          io * (s.wx[i] * s.wx[i] + s.wy[i] * s.wy[i] + s.wz[i] * s.wz[i]));
}

Box::State one(double x, double y, double z, double vx, double vy, double vz, double wx = 0,
               double wy = 0, double wz = 0) {
  return {{x}, {y}, {z}, {vx}, {vy}, {vz}, {wx}, {wy}, {wz}};
}

TEST(Friction, SlidingSphereDeceleratesAtMuGThenRollsAtFiveSeventhsOfItsSpeed) {
  // Closed form: the Coulomb force mu m g decelerates the centre (mu g) and spins the sphere up
  // (torque mu m g r, I = 2/5 m r^2) until v = r omega, at t* = 2 v0/(7 mu g), v = 5/7 v0.
  const double mu = 0.3, g = 9.81, v0 = 0.1, r = 0.5 * kD;
  Box box(spec(1, g, 0.9, mu));
  const double z_eq = r - kM * g / box.spec().law.wall.stiffness;
  box.set_state_by_id(one(10 * kD, 10 * kD, z_eq, v0, 0, 0));
  const double t_star = 2 * v0 / (7 * mu * g);
  double s2, sz, sv;
  const int steps = static_cast<int>(2 * t_star / kDt);
  for (int k = 1; k <= steps; ++k) {
    verlet_step(box, {}, kDt, s2, sz, sv);
    if (k == static_cast<int>(0.5 * t_star / kDt)) {
      const auto st = box.state_by_id();
      const double t = k * kDt;
      EXPECT_NEAR(st.vx[0], v0 - mu * g * t, 1e-3 * v0) << "sliding at t = " << t;
      EXPECT_NEAR(r * st.wy[0], 2.5 * mu * g * t, 1e-3 * v0);
    }
  }
  const auto st = box.state_by_id();
  EXPECT_NEAR(st.vx[0] / v0, 5.0 / 7.0, 1e-3);
  EXPECT_NEAR(r * st.wy[0] / st.vx[0], 1.0, 1e-3);  // rolls without slipping
  EXPECT_NEAR(st.vy[0], 0.0, 1e-12);
}

TEST(Friction, RollingSphereKeepsRolling) {
  const double g = 9.81, v0 = 0.1, r = 0.5 * kD;
  Box box(spec(1, g, 0.9, 0.5));
  const double z_eq = r - kM * g / box.spec().law.wall.stiffness;
  box.set_state_by_id(one(5 * kD, 10 * kD, z_eq, v0, 0, 0, 0, v0 / r, 0));
  const double e0 = kinetic(box.state_by_id());
  double s2, sz, sv;
  for (int k = 0; k < 25000; ++k) verlet_step(box, {}, kDt, s2, sz, sv);  // 0.05 s, 5 d
  const auto st = box.state_by_id();
  EXPECT_NEAR(st.vx[0] / v0, 1.0, 1e-6);
  EXPECT_NEAR(st.wy[0] * r / v0, 1.0, 1e-6);
  EXPECT_NEAR(kinetic(st) / e0, 1.0, 1e-6);
  EXPECT_NEAR(st.x[0], 5 * kD + v0 * 0.05, 1e-6 * kD);
}

// One impact on the base without gravity; returns E_after / E_before and whether the history was
// set during the contact and dropped after it.
struct Impact {
  double energy_ratio, tangential_ratio;
  double spring_max;  // largest tangential spring energy during the contact / E_before
  bool spring_during, spring_after;
};
Impact impact(double angle, double eps, double mu, double spin) {
  const double r = 0.5 * kD, v = 0.5;
  Box box(spec(1, 0.0, eps, mu));
  box.set_state_by_id(one(10 * kD, 10 * kD, r + 0.01 * kD, v * std::sin(angle), 0,
                          -v * std::cos(angle), 0, spin * v / r, 0));
  const double e0 = kinetic(box.state_by_id());
  double s2, sz, sv;
  Impact out{0, 0, 0, false, false};
  const double kt = 2.0 / 7.0 * box.spec().law.wall.stiffness;
  bool touched = false;
  for (int k = 0; k < 200000; ++k) {
    const ContactSweep c = verlet_step(box, {}, kDt, s2, sz, sv);
    if (c.active) {
      touched = true;
      const auto xi = box.wall_spring(0, 0);
      out.spring_during = out.spring_during || (xi[0] != 0 || xi[1] != 0 || xi[2] != 0);
      out.spring_max =
          std::max(out.spring_max, 0.5 * kt * (xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]) / e0);
    } else if (touched) {
      break;
    }
  }
  const auto st = box.state_by_id();
  const auto xi = box.wall_spring(0, 0);
  out.spring_after = xi[0] != 0 || xi[1] != 0 || xi[2] != 0;
  out.energy_ratio = kinetic(st) / e0;
  out.tangential_ratio = (st.vx[0] - r * st.wy[0]) / (v * std::sin(angle) - spin * v);
  return out;
}

TEST(Friction, ObliqueWallImpactNeverGainsEnergyAtAnyAngle) {
  // With dissipative contacts (eps < 1, so zeta_t > 0) no impact may gain energy: bound 1e-12 E
  // (round-off). At eps = 1 velocity-Verlet's normal restitution itself scatters around 1 with the
  // phase at which the contact starts (+-2.8e-5 E measured on the frictionless impact at dt =
  // t_c/50), and the undamped tangential spring has the same discretisation error: a harmonic
  // oscillator's energy under velocity-Verlet is off by up to (omega dt)^2/8 = (pi/50)^2/8 = 4.9e-4
  // of its energy (omega = pi/t_c for the tangential mode too, k_t/(2/7 m) = k_n/m). So at eps = 1
  // friction may add at most 4.9e-4 of the largest spring energy on top of the frictionless impact.
  int sticking = 0;
  for (double eps : {1.0, 0.9, 0.5})
    for (double mu : {0.05, 0.3, 1.0})
      for (double spin : {0.0, -1.0, 0.5})
        for (int deg = 1; deg < 90; deg += 2) {
          const double angle = deg * std::numbers::pi / 180;
          const Impact r = impact(angle, eps, mu, spin);
          const double bound = eps < 1.0
                                   ? 1.0 + 1e-12
                                   : std::max(1.0, impact(angle, eps, 0.0, spin).energy_ratio) +
                                         4.9e-4 * r.spring_max + 1e-12;
          EXPECT_LE(r.energy_ratio, bound)
              << "eps " << eps << " mu " << mu << " spin " << spin << " angle " << deg;
          EXPECT_TRUE(r.spring_during);
          EXPECT_FALSE(r.spring_after) << "history kept after the contact opened";
          sticking += r.tangential_ratio < 0.5;
        }
  EXPECT_GT(sticking, 0);  // the sticking regime (slip velocity reversed or reduced) is covered
}

TEST(Friction, ElasticFrictionlessImpactKeepsEnergyAndTangentialSpeed) {
  // mu = 0 and eps = 1: the normal speed is reversed with velocity-Verlet's restitution (>= 0.999
  // at dt = t_c/50) and the tangential speed untouched.
  const Impact r = impact(0.6, 1.0, 0.0, 0.0);
  EXPECT_NEAR(r.tangential_ratio, 1.0, 1e-12);
  EXPECT_NEAR(r.energy_ratio, 1.0, 2e-3);
}

TEST(Friction, PairHistoryIsDroppedWhenTheContactOpens) {
  // Two spheres in a glancing collision without gravity.
  Box box(spec(2, 0.0, 0.9, 0.5));
  Box::State s{{8 * kD, 10 * kD},
               {10 * kD, 10.5 * kD},
               {10 * kD, 10 * kD},
               {0.3, -0.3},
               {0, 0},
               {0, 0},
               {0, 0},
               {0, 0},
               {0, 0}};
  box.set_state_by_id(s);
  double s2, sz, sv;
  bool during = false, touched = false;
  for (int k = 0; k < 100000; ++k) {
    const ContactSweep c = verlet_step(box, {-1.0, 0.0}, kDt, s2, sz, sv);
    if (c.active) {
      touched = true;
      during = during || box.pairs_with_history() > 0;
    } else if (touched) {
      break;
    }
  }
  EXPECT_TRUE(touched);
  EXPECT_TRUE(during);
  EXPECT_EQ(box.pairs_with_history(), 0);
  // Angular momentum about the contact line is conserved: the spins are equal and their sum is
  // what the tangential impulse gave (no torque from the normal force).
  const auto st = box.state_by_id();
  EXPECT_NEAR(st.wz[0], st.wz[1], 1e-9 * std::abs(st.wz[0]));
  EXPECT_GT(std::abs(st.wz[0]), 0.0);
}

TEST(Friction, ZeroFrictionSelectsTheEngineWithoutHistory) {
  auto scene = [](std::vector<std::string> sets) {
    sets.push_back("scene.type=box3d");
    sets.push_back("scene.n_particles=20");
    return make_scene(dem_parameters(core::Case::from_string("", "t", sets)));
  };
  EXPECT_TRUE(std::holds_alternative<Box3D<false>>(scene({})));
  EXPECT_TRUE(std::holds_alternative<Box3D<true>>(scene({"contact.friction=0.1"})));
  EXPECT_TRUE(std::holds_alternative<Box3D<true>>(scene({"walls.friction=0.1"})));
  EXPECT_TRUE(std::holds_alternative<Box3D<true>>(
      scene({"contact.friction=0", "contact.base_friction=0.2"})));
}

}  // namespace
}  // namespace tapdecay::dem
