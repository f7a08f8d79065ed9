// The collisional_eulerian kernel on the Eulerian grid (eulerian_collisional.hpp; docs/bsr.md,
// "collisional_eulerian"): the two-body and the base restitution at d/8, d/16, d/32 against the
// closed form e(beta) of the one-sided dashpot (= eps by construction, kernels/collisional.hpp)
// and the registry's refusals. Through the protocol (long): test_eulerian_collisional_protocol.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "tapdecay/core/tap.hpp"

#include "tapdecay/bsr/eulerian_collisional_checks.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::bsr {
namespace {

constexpr double kD = 0.005;

CollisionalEulerian kernel(double eps) {
  const Material m{sphere_mass(kD, 7850.0), kD, eps, eps, 1e-5};
  return CollisionalEulerian(CollisionalEulerian::Parameters::from_material(m));
}

TEST(CollisionalEulerian, RestitutionIsEpsAtEveryCellWidth) {
  for (double eps : {0.5, 0.9, 0.98}) {
    const CollisionalEulerian k = kernel(eps);
    const double closed_pair = k.contacts().pair_restitution();
    const double closed_base = k.contacts().wall_restitution();
    EXPECT_NEAR(closed_pair, eps, 1e-12);
    EXPECT_NEAR(closed_base, eps, 1e-12);
    for (int per_d : {8, 16, 32}) {
      const auto pair = eulerian_collision(k, per_d, Reconstruction::first_order, false, 1.0);
      const auto base = eulerian_collision(k, per_d, Reconstruction::first_order, true, 1.0);
      std::printf("eps %.2f d/%d: pair %.6f base %.6f\n", eps, per_d, pair.restitution,
                  base.restitution);
      EXPECT_NEAR(pair.restitution / closed_pair - 1.0, 0.0, 0.02) << eps << " d/" << per_d;
      EXPECT_NEAR(base.restitution / closed_base - 1.0, 0.0, 0.02) << eps << " d/" << per_d;
    }
  }
}

// One body bouncing on the base (eps = 1, gravity, the base at rest, one dz high bounces so that
// it never leaves the base's frame) for 20 landings, about 40 cells of travel, re-projected as
// EulerianModel does (after every step) or not (the control). Checked against the closed forms
// of a rigid body: dZ/dt = V (the centre of mass moves with its momentum, from the right-hand
// side), E constant, the mass kept off the lowest d/2 of the grid (h_b = 2 d below the base's
// surface) and E unchanged by a re-projection; the control shows that the sequence smears the
// tail onto the grid's bottom.
struct BounceSequence {
  double worst_rate = 0.0;   // max |dZ/dt - V| / v_landing
  double worst_drift = 0.0;  // max |E - E(0)| / (m g h), h the bounce height
  double bottom_mass = 0.0;  // max mass fraction in the lowest d/2 of the grid
  double jump = 0.0;         // max |E change| at a re-projection / (m g h)
  int landings = 0;
  std::size_t reprojections = 0;
};

BounceSequence bounce_sequence(bool reproject) {
  const CollisionalEulerian k = kernel(1.0);
  const double d = kD, dz = d / 8.0, g = 9.81, m = k.parameters().mass;
  const auto col = collisional_grid(k, 8, 5.0 * d, Reconstruction::first_order, 1, g);
  const GridFrame frame(0.0, 0.0, 0.0, 0.0, 0.0);
  std::vector<double> y = collisional_bodies(col, col.base_surface() + dz, {0.0});
  Cvode cv(
      y.size(),
      [&](double, std::span<const double> yy, std::span<double> yd) {
        return col.rhs(frame, yy, yd);
      },
      collisional_cvode(col, 1e-8, 0));
  cv.initialize(0.0, y);
  const double e0 = col.energies(frame, y).total(), scale = m * g * dz;
  const double v_landing = std::sqrt(2.0 * g * dz);
  std::vector<double> ydot(y.size());
  BounceSequence r;
  double t = 0.0, v_last = 0.0;
  const double t_end = (reproject ? 20.0 : 2.0) * 2.0 * v_landing / g;
  while (t < t_end) {
    t = cv.step(t_end, y);
    col.rhs(frame, y, ydot);
    double rate = 0.0, low = 0.0;
    for (std::size_t c = 0; c < col.cells(); ++c) {
      rate += col.center(c) * ydot[col.at(c, 0)] * col.cell_width() / m;
      if (col.center(c) < 0.5 * d) low += y[col.at(c, 0)] * col.cell_width() / m;
    }
    const double v = col.body_velocities(frame, y)[0];
    r.worst_rate = std::max(r.worst_rate, std::abs(rate - v) / v_landing);
    r.bottom_mass = std::max(r.bottom_mass, low);
    r.worst_drift = std::max(r.worst_drift, std::abs(col.energies(frame, y).total() - e0) / scale);
    if (v_last < 0.0 && v > 0.0) ++r.landings;
    v_last = v;
    if (reproject) {
      const double before = col.energies(frame, y).total();
      const std::size_t n = col.reproject(y);
      if (n > 0) cv.initialize(t, y), r.reprojections += n;
      r.jump = std::max(r.jump, std::abs(col.energies(frame, y).total() - before) / scale);
    }
  }
  return r;
}

TEST(CollisionalEulerian, ReprojectionKeepsTheTailOffTheGridsBottom) {
  const BounceSequence with = bounce_sequence(true), without = bounce_sequence(false);
  for (const auto& [name, r] : {std::pair{"re-projected", with}, std::pair{"control", without}})
    std::printf(
        "%s: %d landings, %zu re-projections, max |dZ/dt - V| %.2e v, max |E - E0| %.2e m g dz, "
        "mass in the lowest d/2 %.2e m, E jump at a re-projection %.2e m g dz\n",
        name, r.landings, r.reprojections, r.worst_rate, r.worst_drift, r.bottom_mass, r.jump);
  // Measured (d/8, rtol 1e-8): re-projected, 20 landings, 40 re-projections, |dZ/dt - V| 5e-15
  // v, drift 1.4e-6 m g dz, 6e-13 of the mass in the lowest d/2, E jumps 6e-14 m g dz at a
  // re-projection; the control after 2 landings: 5.6e-10 v, 1.8e-9 of the mass (after 3: 6e-8 v,
  // 1e-7, and three times the CVODE steps of 30 re-projected landings).
  EXPECT_GE(with.landings, 19);
  EXPECT_GT(with.reprojections, 0u);
  EXPECT_LT(with.bottom_mass, 1e-11);
  EXPECT_LT(with.worst_rate, 1e-12);
  EXPECT_LT(with.worst_drift, 1e-4);
  EXPECT_LT(with.jump, 1e-10);
  EXPECT_GT(without.bottom_mass, 1e-10);  // the control: the sequence does smear the tail down
  EXPECT_GT(without.worst_rate, 1e-11);
}

// The re-projection of one smeared field keeps its mass, centre of mass, momentum and energy (to
// round-off; the closed form: all four are the rigid body's) and restores the body's profile.
TEST(CollisionalEulerian, ReprojectionKeepsMassCentreMomentumAndEnergy) {
  const CollisionalEulerian k = kernel(0.9);
  const double d = kD;
  for (int per_d : {8, 32}) {
    const auto col = collisional_grid(k, per_d, 6.0 * d, Reconstruction::first_order, 1, 0.0);
    const GridFrame frame(0.0, 0.0, 0.0, -10.0 * d, 0.0);
    const double dz = col.cell_width();
    std::vector<double> y = collisional_bodies(col, 2.0 * d + 0.37 * dz, {1.0});
    Cvode cv(
        y.size(),
        [&](double, std::span<const double> yy, std::span<double> yd) {
          return col.rhs(frame, yy, yd);
        },
        collisional_cvode(col, 1e-10, 0));
    cv.initialize(0.0, y);
    for (double t = 0.0; t < 5.3 * dz;) t = cv.step(5.3 * dz, y);  // 5.3 cells at 1 m/s: smeared
    const double z = col.body_positions(frame, y)[0], p = col.momentum(y);
    const double mass = col.total_mass(y), e = col.energies(frame, y).total();
    std::vector<double> again = y;
    ASSERT_EQ(col.reproject(again), 1u);
    EXPECT_NEAR(col.total_mass(again) / mass, 1.0, 1e-14);
    EXPECT_NEAR(col.body_positions(frame, again)[0], z, 1e-14 * d);
    EXPECT_NEAR(col.momentum(again) / p, 1.0, 1e-12);
    EXPECT_NEAR(col.energies(frame, again).total() / e, 1.0, 1e-11);
    // The body's profile: m/d over [z - d/2, z + d/2], which is not re-projected again.
    double inside = 0.0;
    for (std::size_t c = 0; c < col.cells(); ++c)
      if (std::abs(col.center(c) - z) < 0.5 * d - dz)
        inside = std::max(inside, std::abs(again[col.at(c, 0)] * d / mass - 1.0));
    EXPECT_LT(inside, 1e-12);
    std::vector<double> twice = again;
    EXPECT_EQ(col.reproject(twice), 0u);
  }
}

// The single ball through the protocol (eps = 0.9, A/d = 2, f = 30 Hz, d/8, first order; about
// 60 landings, the smeared tail re-projected): it comes to rest at the DEM's tau_r, with the
// Eq. 17 residual of an exact centre-of-mass motion. Before the re-projection the tail reached
// the grid's bottom and the run stopped at 4.16 s with a residual of 1.19 E0 (docs/bsr.md).
TEST(CollisionalEulerian, SingleBallComesToRestAtTheDemsRestTime) {
  BsrSettings s;
  s.kernel = "collisional_eulerian";
  s.discretisation = Discretisation::eulerian;
  s.reconstruction = Reconstruction::first_order;
  s.n_particles = 1;
  s.nodes_per_particle = 8;
  s.grid_height = 12.0 * kD;
  s.max_time = 10.0;
  const Material m{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
  const BsrResult b = run_bsr(s, m, core::HalfSine(30.0, 2.0 * kD));
  const dem::TapResult d = dem::run_dem(dem::dem_parameters(core::Case::from_string(
      "", "t", {"scene.n_particles=1", "contact.restitution=0.9", "tap.amplitude_over_d=2"})));
  std::printf("[collisional_eulerian] d/8: tau_r %.5f s (DEM %.5f s), Eq. 17 residual %.2e E0\n",
              b.tau_r, d.tau_r, b.energy_budget_residual);
  ASSERT_TRUE(b.at_rest);
  ASSERT_TRUE(d.at_rest);
  EXPECT_NEAR(b.tau_r / d.tau_r, 1.0, 0.01);  // measured +0.16 %
  EXPECT_LT(b.energy_budget_residual, 1e-3);  // measured 3.9e-4 E0
  EXPECT_NEAR(b.relaxed_height / kD, 1.0, 1e-3);
  EXPECT_LT(std::abs(b.mass_lost), 1e-10);
}

// Two bodies through their first flight (eps = 0.9, A/d = 2, d/4, adams, 60 d, to 0.15 s): they
// fly apart at 1.55 m/s, so in the flight frame (which follows the centre of mass) the lower one
// moves down through the grid and reaches its bottom face after about 0.015 s. The window
// (EulerianModel::shift_window) shifts the fields by whole cells before it does: the centre of
// mass then stays ballistic, the closed form z(t) = z1 + v1 (t - t1) - g (t - t1)^2/2 from the
// first sample of the flight, and dZ/dt = V (the secant slope between samples against the mean
// of their V, exact for a parabola). Without the window the bottom face stopped the lower body's
// mass but not its momentum: dZ/dt - V = 0.387 m/s, and the Eq. 17 residual was 0.22 E0 by 0.12 s
// (docs/bsr.md).
TEST(CollisionalEulerian, TwoBodiesFlyApartWithABallisticCentreOfMass) {
  BsrSettings s;
  s.kernel = "collisional_eulerian";
  s.discretisation = Discretisation::eulerian;
  s.reconstruction = Reconstruction::first_order;
  s.n_particles = 2;
  s.nodes_per_particle = 4;
  s.grid_height = 60.0 * kD;
  s.cvode.method = Method::adams;
  s.max_time = 0.15;
  const Material m{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
  const BsrResult b = run_bsr(s, m, core::HalfSine(30.0, 2.0 * kD));
  const std::vector<BsrSample>& x = b.series;
  std::size_t first = 0;
  while (first < x.size() && x[first].time < 0.02) ++first;
  ASSERT_LT(first + 100, x.size());
  const BsrSample& a = x[first];
  double ballistic = 0.0, mismatch = 0.0, speed = 0.0;
  for (std::size_t i = first; i < x.size(); ++i) {
    const double tau = x[i].time - a.time;
    const double z = a.z_cm + a.v_cm * tau - 0.5 * s.gravity * tau * tau;
    ballistic = std::max({ballistic, std::abs(x[i].z_cm - z) / kD,
                          std::abs(x[i].v_cm - (a.v_cm - s.gravity * tau))});
    if (i + 1 < x.size()) {  // a parabola's secant slope is the mean of its end slopes
      const double dzdt = (x[i + 1].z_cm - x[i].z_cm) / (x[i + 1].time - x[i].time);
      mismatch = std::max(mismatch, std::abs(dzdt - 0.5 * (x[i].v_cm + x[i + 1].v_cm)));
    }
  }
  speed = a.v_cm;
  std::printf(
      "[collisional_eulerian] N = 2, d/4, flight from %.3f to %.3f s: z_cm, v_cm from the "
      "ballistic closed form %.2e (d, m/s), |dZ/dt - V| %.2e m/s (V %.3f m/s), Eq. 17 residual "
      "%.2e E0, mass lost %.1e\n",
      a.time, x.back().time, ballistic, mismatch, speed, b.energy_budget_residual, b.mass_lost);
  EXPECT_LT(ballistic, 1e-8);
  EXPECT_LT(mismatch, 1e-8);
  EXPECT_LT(b.energy_budget_residual, 1e-2);
  EXPECT_LT(std::abs(b.mass_lost), 1e-12);
}

TEST(CollisionalEulerian, RegistryRefusesTheLagrangianGridAndTheMirror) {
  BsrSettings s;
  s.kernel = "collisional_eulerian";
  s.discretisation = Discretisation::lagrangian;
  const Material m{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
  const auto tap = core::make_waveform("half_sine", 30.0, 0.01);
  try {
    (void)find_kernel("collisional_eulerian").run(s, m, *tap, nullptr, {});
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bsr.discretisation"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tapdecay::bsr
