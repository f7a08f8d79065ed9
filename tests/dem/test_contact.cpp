// Single contacts against independent references: the restitution and duration implied by Eq. 3, 4
// (and the value LAMMPS gives for velocity-Verlet at dt = t_c/50), the per-pair reduced mass at the
// base, Newton's third law.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/column1d.hpp"
#include "tapdecay/dem/engine.hpp"

namespace tapdecay::dem {
namespace {

constexpr double kD = 0.005, kRho = 7850.0, kTc = 1e-5;

LinearSpringDashpot law(double m, double eps, double eps_w, double tc = kTc) {
  return {NormalContact::from_restitution(reduced_mass(m, m), eps, tc),
          NormalContact::from_restitution(wall_reduced_mass(m), eps_w, tc), false};
}

struct Collision {
  double restitution;  // -(outgoing normal relative velocity)/(incoming)
  double duration;     // s, steps with the contact active times dt
};

// One particle, no gravity, falls onto the base at 1 m/s; `phase` in [0,1) places the first overlap
// within a step.
Collision base_collision(double eps, double eps_w, double dt, double phase) {
  const double m = sphere_mass(kD, kRho);
  Column1D c(1, kD, m, 0.0, law(m, eps, eps_w));
  const double v_in = -1.0;
  c.z()[0] = 0.5 * kD + (1.0 + phase) * dt * std::abs(v_in);
  c.v()[0] = v_in;
  c.compute_forces({});
  double s2, sz, sv;
  int contact_steps = 0;
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    const ContactSweep s = verlet_step(c, {}, dt, s2, sz, sv);
    if (s.active) {
      touched = true;
      ++contact_steps;
    } else if (touched) {
      break;
    }
  }
  return {c.v()[0] / -v_in, contact_steps * dt};
}

// Two particles, no gravity, far above the base, approaching at 1 m/s relative speed.
Collision pair_collision(double eps, double dt, double phase) {
  const double m = sphere_mass(kD, kRho);
  Column1D c(2, kD, m, 0.0, law(m, eps, eps));
  c.z()[0] = 1.0;
  c.z()[1] = 1.0 + kD + (1.0 + phase) * dt;
  c.v()[0] = 0.5;
  c.v()[1] = -0.5;
  const BaseState base{-10.0, 0.0};
  c.compute_forces(base);
  double s2, sz, sv;
  int contact_steps = 0;
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    const ContactSweep s = verlet_step(c, base, dt, s2, sz, sv);
    if (s.active) {
      touched = true;
      ++contact_steps;
    } else if (touched) {
      break;
    }
  }
  return {(c.v()[1] - c.v()[0]) / 1.0, contact_steps * dt};
}

// The restitution depends on where within a step the contact begins: for most entry phases the
// contact lasts t_c/dt steps; in a narrow band it ends one step early and skips the last
// (attractive) dashpot pull, giving a larger e. The median is the typical collision, which is what
// a single collision in a peer code shows.
double median_restitution(bool base, double eps, double dt) {
  std::vector<double> e;
  const int n = 64;
  for (int i = 0; i < n; ++i) {
    const double phase = (i + 0.5) / n;
    e.push_back(base ? base_collision(eps, eps, dt, phase).restitution
                     : pair_collision(eps, dt, phase).restitution);
  }
  std::sort(e.begin(), e.end());
  return 0.5 * (e[n / 2 - 1] + e[n / 2]);
}

TEST(Contact, StiffnessAndDampingGiveTcAndEpsForTheExactOscillator) {
  // Closed form of the damped oscillator m x'' = -k x - zeta x': half-period pi/omega_d and
  // restitution exp(-zeta/(2m) t_c).
  const double m = 0.37, eps = 0.83;
  const NormalContact c = NormalContact::from_restitution(m, eps, kTc);
  const double beta = c.damping / (2 * m);
  const double omega_d = std::sqrt(c.stiffness / m - beta * beta);
  EXPECT_NEAR(std::numbers::pi / omega_d, kTc, 1e-12 * kTc);
  EXPECT_NEAR(std::exp(-beta * kTc), eps, 1e-12);
}

TEST(Contact, PairRestitutionAtTcOver50MatchesLammps) {
  // The reference: velocity-Verlet at dt = t_c/50 gives e_eff = 0.8997 for eps = 0.9, the
  // same in LAMMPS. Averaged over the phase of the first overlapping step.
  EXPECT_NEAR(median_restitution(false, 0.9, kTc / 50), 0.8997, 5e-5);
}

TEST(Contact, BaseRestitutionAtTcOver50MatchesLammps) {
  EXPECT_NEAR(median_restitution(true, 0.9, kTc / 50), 0.8997, 5e-5);
}

TEST(Contact, RestitutionConvergesToEpsAsDtShrinks) {
  const double e50 = median_restitution(false, 0.9, kTc / 50);
  const double e400 = median_restitution(false, 0.9, kTc / 400);
  // The error falls about linearly with dt (the dashpot sees the half-step velocity, and contact
  // ends are detected on the step grid): 8 times smaller steps, at least 4 times smaller error.
  EXPECT_LT(4.0 * std::abs(e400 - 0.9), std::abs(e50 - 0.9));
  EXPECT_NEAR(e400, 0.9, 5e-5);
}

TEST(Contact, DurationIsTcForPairsAndForTheBase) {
  const double dt = kTc / 50;
  for (double phase : {0.1, 0.5, 0.9}) {
    EXPECT_NEAR(pair_collision(0.9, dt, phase).duration, kTc, 1.01 * dt);
    EXPECT_NEAR(base_collision(0.9, 0.9, dt, phase).duration, kTc, 1.01 * dt);
  }
}

TEST(Contact, BaseUsesItsOwnReducedMassAndRestitution) {
  // With m_ij = m at the wall the base contact has t_c and eps_w. Reusing the pair constants
  // (m_ij = m/2) would give sqrt(2) t_c and a restitution of eps_w^(1/sqrt 2)-like size instead.
  const double dt = kTc / 200;
  const Collision c = base_collision(0.95, 0.6, dt, 0.5);
  EXPECT_NEAR(c.restitution, 0.6, 2e-3);
  EXPECT_NEAR(c.duration, kTc, 1.01 * dt);
  const double m = sphere_mass(kD, kRho);
  const auto l = law(m, 0.95, 0.6);
  EXPECT_NEAR(l.wall.stiffness / NormalContact::from_restitution(m / 2, 0.6, kTc).stiffness, 2.0,
              1e-12);
}

TEST(Contact, NewtonsThirdLawHoldsForAnyOverlapsAndVelocities) {
  const double m = sphere_mass(kD, kRho), g = 9.81;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> overlap(-1e-5, 2e-5), vel(-2.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    Column1D c(8, kD, m, g, law(m, 0.9, 0.8));
    double z = 1.0;
    for (std::size_t i = 0; i < 8; ++i) {
      c.z()[i] = z;
      c.v()[i] = vel(rng);
      z += kD - overlap(rng);
    }
    c.compute_forces({-10.0, 0.0});  // base out of reach: only internal forces
    double net = 0.0, scale = 0.0;
    for (double a : c.a()) {
      net += m * (a + g);
      scale = std::max(scale, std::abs(m * (a + g)));
    }
    EXPECT_LE(std::abs(net), 1e-13 * scale) << "trial " << trial;
  }
}

TEST(Contact, StabilityLimitIsTheGershgorinBoundOfTheChain) {
  // Interior row: omega^2 = 4 k_pp/m = 2 (pi^2 + ln^2 eps)/t_c^2, gamma = 4 zeta_pp/m = -4 ln
  // eps/t_c; h_max = (sqrt(gamma^2 + 4 omega^2) - gamma)/omega^2, and 2/omega for eps = 1.
  const double m = sphere_mass(kD, kRho);
  for (double eps : {1.0, 0.9, 0.1}) {
    Column1D c(5, kD, m, 9.81, law(m, eps, eps));
    const double l = std::log(eps);
    const double w2 = 2.0 * (std::pow(std::numbers::pi, 2) + l * l) / (kTc * kTc);
    const double gamma = -4.0 * l / kTc;
    EXPECT_NEAR(c.stability_limit(), (std::sqrt(gamma * gamma + 4 * w2) - gamma) / w2, 1e-12 * kTc);
  }
  Column1D elastic(5, kD, m, 9.81, law(m, 1.0, 1.0));
  EXPECT_NEAR(elastic.stability_limit(), std::sqrt(2.0) / std::numbers::pi * kTc, 1e-12 * kTc);
}

TEST(Contact, TheLimitIsSharpForAPersistentContact) {
  // A ball pressed into the base by a strong gravity (equilibrium overlap 1e-6 m) and displaced by
  // 1e-9 m stays in contact: a linear damped oscillator. Just below the limit the displacement
  // stays bounded, just above it grows without bound.
  const double m = sphere_mass(kD, kRho);
  for (double eps : {1.0, 0.3}) {
    const auto l = law(m, eps, eps);
    const double g = l.wall.stiffness * 1e-6 / m;
    const double h_max = Column1D(1, kD, m, g, l).stability_limit();
    for (double f : {0.99, 1.01}) {
      Column1D c(1, kD, m, g, l);
      const double z_eq = 0.5 * kD - 1e-6;
      c.z()[0] = z_eq + 1e-9;
      c.compute_forces({});
      double s2, sz, sv, amp = 0;
      for (int k = 0; k < 20000 && amp < 1e-7; ++k) {
        verlet_step(c, {}, f * h_max, s2, sz, sv);
        amp = std::max(amp, std::abs(c.z()[0] - z_eq));
      }
      if (f < 1) {
        EXPECT_LT(amp, 1e-8) << "eps " << eps;
      } else {
        EXPECT_GE(amp, 1e-7) << "eps " << eps;
      }
    }
  }
}

}  // namespace
}  // namespace tapdecay::dem
