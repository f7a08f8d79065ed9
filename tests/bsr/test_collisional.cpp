// The collisional kernel (kernels/collisional.hpp, collisional.hpp; docs/bsr.md "collisional"):
// its closed-form restitution against a direct integration of the contact, the restitution of the
// Lagrangian bodies at several resolutions against eps, no dissipation at rest or in tension (a
// check that density_aware's viscosity fails), nodes that never cross at 16 per d, the Eq. 17
// budget and energy conservation at eps = 1 through the full protocol.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "energy_drift.hpp"
#include "tapdecay/bsr/collisional.hpp"
#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/bsr/restitution.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr {
namespace {

constexpr double kD = 0.005;

Material steel(double eps, double tc = 1e-5) {
  return {sphere_mass(kD, 7850.0), kD, eps, eps, tc};
}

Collisional kernel(double eps, double tc = 1e-5) {
  return Collisional(Collisional::Parameters::from_material(steel(eps, tc)));
}

// The one-sided dashpot's restitution by a direct RK4 integration of the 1-DOF contact
// x'' = -w0^2 x - 2 beta w0 max(x', 0) (x the overlap, w0 = 1), from x = 0, x' = 1 until x < 0.
double integrated_restitution(double beta) {
  double x = 0.0, v = 1.0;
  const double dt = 1e-5;
  auto acc = [&](double xx, double vv) { return -xx - 2.0 * beta * std::max(vv, 0.0); };
  for (int i = 0; i < 100'000'000; ++i) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * dt * k1v, k2v = acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v);
    const double k3x = v + 0.5 * dt * k2v, k3v = acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v);
    const double k4x = v + dt * k3v, k4v = acc(x + dt * k3x, v + dt * k3v);
    const double xn = x + dt / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn < 0.0) return -(v + (vn - v) * x / (x - xn));  // velocity where x crosses 0
    x = xn, v = vn;
  }
  return NAN;
}

TEST(Collisional, ClosedFormRestitutionMatchesTheIntegratedContact) {
  for (double beta : {0.0, 0.05, 0.3, 0.9, 1.0, 1.5, 4.0}) {
    const double closed = one_sided_dashpot_restitution(beta);
    EXPECT_NEAR(closed, integrated_restitution(beta), 1e-7) << "beta = " << beta;
  }
  for (double eps : {1e-3, 0.05, 0.3, 0.5, 0.9, 0.98, 0.999, 1.0})
    EXPECT_NEAR(one_sided_dashpot_restitution(one_sided_damping_ratio(eps)), eps, 1e-13)
        << "eps = " << eps;
  EXPECT_NEAR(kernel(0.9).pair_restitution(), 0.9, 1e-13);
  EXPECT_NEAR(kernel(0.9).wall_restitution(), 0.9, 1e-13);
}

// Two bodies of `per` nodes meeting at 1 m/s (pair) or one body on the fixed base (wall), no
// gravity, until the contact opened again (bsr/restitution.hpp, the bench's loop).
MeasuredCollision collide(const Collisional& k, std::size_t per, bool pair) {
  CollisionSetup c;
  c.t_end = 1e-3;
  c.max_steps = 1'000'000;
  const MeasuredCollision m = measure_collision(k, per, pair, c);
  EXPECT_TRUE(m.touched);
  return m;
}

// The criterion of docs/bsr.md: within 2 % of eps at 1, 2, 4, 8 nodes per particle (measured
// within 0.4 %, bench/results/bsr_restitution.txt); the rigid limit (1 node) to 1e-6.
TEST(Collisional, RestitutionIsEpsAtEveryResolution) {
  for (double eps : {0.5, 0.9, 0.98})
    for (std::size_t per : {1, 2, 4, 8})
      for (bool pair : {true, false}) {
        const MeasuredCollision c = collide(kernel(eps), per, pair);
        SCOPED_TRACE(std::string(pair ? "pair" : "base") + " eps = " + std::to_string(eps) +
                     " nodes = " + std::to_string(per));
        EXPECT_TRUE(c.ordered);
        EXPECT_NEAR(c.restitution / eps, 1.0, per == 1 ? 1e-6 : 1e-2);
      }
}

// The body's elasticity costs O(1/R^2): a soft body (R = 3) misses the 2 % criterion (measured
// +4.2 %), R = 30 (the default) is within 0.4 % (so the check above can fail).
TEST(Collisional, TheBodysRigidityIsWhatMakesTheRestitutionEps) {
  auto p = Collisional::Parameters::from_material(steel(0.5));
  p.rigidity = 3.0;
  const MeasuredCollision soft = collide(Collisional(p), 8, true);
  EXPECT_GT(std::abs(soft.restitution / 0.5 - 1.0), 0.02) << soft.restitution;
}

// The dissipation of a node pair at rest, in tension (separating) and approaching, inside the
// contact range: the collisional kernel dissipates only while approaching. density_aware (its
// defaults) dissipates in all three, which this check is there to catch.
template <class F>
void expect_dissipation_only_when_approaching(F&& power, bool expect_ok) {
  const double rest = power(0.0), separating = power(0.1), approaching = power(-0.1);
  EXPECT_LT(approaching, 0.0);
  if (expect_ok) {
    EXPECT_EQ(rest, 0.0);
    EXPECT_EQ(separating, 0.0);
  } else {
    EXPECT_TRUE(rest != 0.0 || separating != 0.0) << "the check would pass density_aware";
  }
}

TEST(Collisional, NoDissipationAtRestOrInTension) {
  const Material m = steel(0.9);
  // Two touching particles, 4 nodes each, compressed by 1e-7 m at the contact, the upper one
  // moving at w relative to the lower one.
  const Collisional k = kernel(0.9);
  const CollisionalColumn col(k, 2, 4, 9.81);
  expect_dissipation_only_when_approaching(
      [&](double w) {
        std::vector<double> y(col.size());
        for (std::size_t i = 0; i < 8; ++i) {
          y[2 * i] =
              (static_cast<double>(i) + 0.5) * col.spacing() + 0.1 * kD - (i >= 4 ? 1e-7 : 0.0);
          y[2 * i + 1] = i >= 4 ? w : 0.0;
        }
        return col.contact_dissipation(y);
      },
      true);
  // density_aware: two nodes at half the support, compressed (rho_bar above rho_c).
  const DensityAware da(DensityAware::Parameters::from_material(m));
  const double rho = 1.2 * close_packing_density(m), s = 0.5 * kD;
  expect_dissipation_only_when_approaching(
      [&](double w) { return w * da.theta_viscous(s, w, rho, rho); }, false);
  // The contact's own law: no viscous force separating or at rest, none out of contact.
  EXPECT_EQ(k.contact_viscous(1e-7, 0.0), 0.0);
  EXPECT_EQ(k.contact_viscous(1e-7, 0.3), 0.0);
  EXPECT_EQ(k.contact_viscous(-1e-7, -0.3), 0.0);
  EXPECT_GT(k.contact_viscous(1e-7, -0.3), 0.0);
  EXPECT_EQ(k.wall_viscous(1e-7, 0.3), 0.0);
}

// The repulsive core: the force between two nodes does not vanish as they meet (it is k h at
// zero separation for a contact, E at zero separation for a bond: E/h times h).
TEST(Collisional, TheRepulsionDoesNotVanishAtZeroSeparation) {
  const Collisional k = kernel(0.9);
  const CollisionalColumn col(k, 2, 16, 0.0);
  EXPECT_GT(k.contact_force(col.spacing(), 0.0), 0.0);
  EXPECT_DOUBLE_EQ(k.contact_force(col.spacing(), 0.0), k.parameters().stiffness * col.spacing());
  EXPECT_GT(k.body_modulus(), 100.0 * k.parameters().stiffness * kD);
}

BsrSettings settings(int n, int nodes, double max_time = 100.0) {
  BsrSettings s;
  s.kernel = "collisional";
  s.n_particles = n;
  s.nodes_per_particle = nodes;
  s.cvode.rtol = 1e-6;
  s.cvode.atol = 1e-12;
  s.cvode.max_steps = 1'000'000;
  s.max_time = max_time;
  s.sample_interval = 1e-4;
  return s;
}

// The column that crossed its nodes with density_aware from 16 nodes per d: N = 3, eps = 0.9,
// A = d, through the tap, the flight and the first landings (0.6 s; to rest: 1.737 s, 26 s of
// wall time). Its nodes stay ordered, it relaxes to N d and it bounces (launch above v_peak, E(t)
// within the Eq. 17 budget).
TEST(Collisional, NoCrossingAtSixteenNodesPerParticle) {
  const BsrSettings s = settings(3, 16, 0.6);
  const BsrResult r = run_bsr(s, steel(0.9), core::HalfSine(30.0, kD));
  std::printf(
      "[collisional] N = 3, 16 nodes/d: tau_r = %.5f s, H = %.6f N d, launch %.3f v_peak, "
      "budget residual %.2e E0, %ld steps\n",
      r.tau_r, r.relaxed_height / (3 * kD), r.launch_velocity / r.v_peak, r.energy_budget_residual,
      r.tap_stats.steps);
  ASSERT_EQ(r.final_z.size(), 48u);
  for (std::size_t i = 0; i + 1 < r.final_z.size(); ++i) EXPECT_LT(r.final_z[i], r.final_z[i + 1]);
  EXPECT_DOUBLE_EQ(r.final_time, 0.6);
  EXPECT_NEAR(r.relaxed_height / (3 * kD), 1.0, 1e-3);
  EXPECT_GT(r.launch_velocity, r.v_peak);
  EXPECT_LT(r.energy_budget_residual, 1e-3);
}

// eps = 1: the contacts dissipate nothing. One node per particle (no bodies): over a run with
// several landings E(t) - E(0) is the base's work alone (the Eq. 17 residual) and after the tap E
// is constant. With bodies (2 nodes per particle) the only loss is the bodies' viscosity, which
// damps what the impacts leave in their vibration: the Eq. 17 budget, with that term, still closes.
TEST(Collisional, EnergyIsConservedAtRestitutionOne) {
  for (int nodes : {1, 2}) {
    BsrSettings s = settings(3, nodes, nodes == 1 ? 0.6 : 0.45);
    s.cvode.rtol = nodes == 1 ? 1e-12 : 1e-10;
    s.cvode.atol = 1e-14;
    const BsrResult r = run_bsr(s, steel(1.0), core::HalfSine(30.0, (nodes == 1 ? 0.2 : 1.0) * kD));
    const double t_tap = 1.0 / 60.0;
    const auto [drift, landings] = test::energy_drift_after(r, t_tap);
    std::printf(
        "[collisional] eps = 1, %d nodes: max |E - E(t_tap)| = %.3e E0 over %d landings, "
        "Eq. 17 residual %.2e E0\n",
        nodes, drift / r.e0, landings, r.energy_budget_residual);
    EXPECT_FALSE(r.at_rest);
    EXPECT_LE(r.energy_budget_residual, 1e-6);
    if (nodes == 1) {
      EXPECT_GE(landings, 5);
      EXPECT_LE(drift / r.e0, 1e-6);
    }
  }
}

// bsr.method = verlet (the fixed-step velocity-Verlet of the tap, engine.hpp) against the closed
// form: a single ball bouncing on the base at rest after the tap. In flight E(t) is constant
// (Verlet under gravity alone is exact, and the flights are jumped), so each plateau of E after
// the tap is one flight, and the ratio of two consecutive plateaus is e^2 with e the base contact's
// restitution: the closed form e(beta) (one_sided_dashpot_restitution) to the step's phase error
// (first order in dt; docs/model.md: 0.9036 for the worst phase at eps = 0.9, t_c/50); the mean
// over 8 bounces within 0.5 % (measured -0.25 % at eps = 0.5, -0.02 % at 0.9). The same ball with
// CVODE (bdf_band, rtol 1e-8) is the second reference for tau_r (a single ball is not chaotic):
// within 0.5 % (measured -0.2 %, -0.3 %; with the dashpot on the half-step velocity, as the DEM's,
// it was -1.1 % at eps = 0.9, and the Eq. 17 residual 0.055 E0 before the kicks' own work).
std::vector<double> flight_energies(const BsrResult& r, double t_tap) {
  std::vector<double> plateaus;
  double last = NAN;
  for (std::size_t i = 1; i < r.series.size(); ++i) {
    const BsrSample &a = r.series[i - 1], &b = r.series[i];
    if (a.time <= t_tap) continue;
    if (std::abs(b.energy - a.energy) > 1e-12 * r.e0) continue;  // a contact in between
    if (std::isnan(last) || std::abs(b.energy - last) > 1e-9 * r.e0) plateaus.push_back(b.energy);
    last = b.energy;
  }
  return plateaus;
}

TEST(Collisional, VerletBouncesWithTheClosedFormRestitution) {
  for (double eps : {0.5, 0.9}) {
    BsrSettings s = settings(1, 1);
    s.cvode.method = Method::verlet;
    const BsrResult r = run_bsr(s, steel(eps), core::HalfSine(30.0, 2.0 * kD));
    ASSERT_TRUE(r.at_rest);
    const std::vector<double> e = flight_energies(r, 1.0 / 60.0);
    ASSERT_GE(e.size(), 4u);
    const double closed = kernel(eps).wall_restitution();
    double mean = 0.0;
    const std::size_t used = std::min<std::size_t>(e.size() - 1, 8);
    for (std::size_t k = 0; k < used; ++k) {
      const double ratio = std::sqrt(e[k + 1] / e[k]);
      EXPECT_NEAR(ratio / closed, 1.0, 5e-3) << "eps = " << eps << ", bounce " << k + 1;
      mean += ratio / static_cast<double>(used);
    }
    BsrSettings sc = settings(1, 1);
    sc.cvode.rtol = 1e-8;
    const BsrResult rc = run_bsr(sc, steel(eps), core::HalfSine(30.0, 2.0 * kD));
    std::printf(
        "[collisional] verlet, eps = %g: mean e over %zu bounces %.6f (closed form %.6f); tau_r "
        "%.5f s (bdf_band rtol 1e-8: %.5f s), %ld steps against %ld; Eq. 17 residual %.2e E0\n",
        eps, used, mean, closed, r.tau_r, rc.tau_r, r.tap_stats.steps, rc.tap_stats.steps,
        r.energy_budget_residual);
    EXPECT_NEAR(mean / closed, 1.0, 5e-3);
    EXPECT_NEAR(r.tau_r / rc.tau_r, 1.0, 5e-3);
    EXPECT_LE(r.energy_budget_residual, 1e-2);
  }
}

// Root events (BsrSettings::contact_events: CVODE stopped and restarted at every closing, opening
// and dashpot switch) against the same references: the plain CVODE run's tau_r and the closed-form
// restitution of each flight-to-flight energy ratio, both to CVODE's tolerance (docs/bsr.md, "how
// fast": here they save steps, at N = 20 they cost 4 times as many).
TEST(Collisional, ContactEventsBounceWithTheClosedFormRestitution) {
  BsrSettings s = settings(1, 1);
  const BsrResult plain = run_bsr(s, steel(0.9), core::HalfSine(30.0, 2.0 * kD));
  s.contact_events = true;
  const BsrResult r = run_bsr(s, steel(0.9), core::HalfSine(30.0, 2.0 * kD));
  ASSERT_TRUE(r.at_rest);
  const std::vector<double> e = flight_energies(r, 1.0 / 60.0);
  ASSERT_GE(e.size(), 9u);
  const double closed = kernel(0.9).wall_restitution();
  for (std::size_t k = 0; k < 8; ++k)
    EXPECT_NEAR(std::sqrt(e[k + 1] / e[k]) / closed, 1.0, 1e-4) << "bounce " << k + 1;
  std::printf(
      "[collisional] contact events, eps = 0.9: tau_r %.5f s (plain %.5f s), %ld steps "
      "against %ld, Eq. 17 residual %.2e E0\n",
      r.tau_r, plain.tau_r, r.tap_stats.steps, plain.tap_stats.steps, r.energy_budget_residual);
  EXPECT_NEAR(r.tau_r / plain.tau_r, 1.0, 1e-3);
  EXPECT_LE(r.energy_budget_residual, 1e-3);
  s.cvode.method = Method::verlet;
  EXPECT_THROW(run_bsr(s, steel(0.9), core::HalfSine(30.0, 2.0 * kD)), InputError);
}

// eps = 1 with velocity-Verlet: the contacts dissipate nothing and the flights are exact, so E(t)
// after the tap changes only by Verlet's error in the contacts (the DEM's E(t) fluctuates by up to
// 2.2e-3 E0 at t_c/50, docs/model.md): over >= 5 landings of a 3-particle column (a small tap, E0
// 1/25 of A = d's) the drift and the Eq. 17 residual stay below 5e-3 E0 (measured 1.4e-3 and
// 2.7e-3 E0), and both fall when dt is halved (the method converges). A step past the stability
// limit (2 nodes per particle: the bodies' bonds are ~19 times stiffer than a contact) and the
// Eulerian grid are refused naming the keys.
TEST(Collisional, VerletConservesEnergyAtRestitutionOneAndRefusesWhatItCannotRun) {
  BsrSettings s = settings(3, 1, 0.6);
  s.cvode.method = Method::verlet;
  const BsrResult r = run_bsr(s, steel(1.0), core::HalfSine(30.0, 0.2 * kD));
  const auto [drift, landings] = test::energy_drift_after(r, 1.0 / 60.0);
  std::printf(
      "[collisional] verlet, eps = 1: max |E - E(t_tap)| = %.3e E0 over %d landings, "
      "Eq. 17 residual %.2e E0\n",
      drift / r.e0, landings, r.energy_budget_residual);
  EXPECT_GE(landings, 5);
  EXPECT_LE(drift / r.e0, 5e-3);
  EXPECT_LE(r.energy_budget_residual, 5e-3);
  s.verlet_step = 1e-5 / 100.0;
  const BsrResult fine = run_bsr(s, steel(1.0), core::HalfSine(30.0, 0.2 * kD));
  const double fine_drift = test::energy_drift_after(fine, 1.0 / 60.0).drift;
  std::printf("[collisional] verlet, eps = 1, dt = t_c/100: drift %.3e E0, residual %.2e E0\n",
              fine_drift / fine.e0, fine.energy_budget_residual);
  EXPECT_LT(fine_drift, 0.7 * drift);
  EXPECT_LT(fine.energy_budget_residual, 0.7 * r.energy_budget_residual);
  s = settings(3, 2, 0.02);
  s.cvode.method = Method::verlet;
  try {
    run_bsr(s, steel(0.9), core::HalfSine(30.0, kD));
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("integrator.dt_over_tc"), std::string::npos) << e.what();
  }
  s.verlet_step = 1e-5 / 200.0;  // within the bonds' limit (t_c/174 here): runs
  EXPECT_NO_THROW(run_bsr(s, steel(0.9), core::HalfSine(30.0, kD)));
  s = settings(3, 1, 0.02);
  s.cvode.method = Method::verlet;
  s.kernel = "pure_bsr";
  EXPECT_THROW(run_bsr(s, steel(0.9), core::HalfSine(30.0, kD)), InputError);
}

// The kernel runs on the Lagrangian grid only, with its own base contact: anything else is an
// input error naming the key.
TEST(Collisional, RefusesTheEulerianGridAndForeignBaseParameters) {
  BsrSettings s = settings(2, 2);
  s.discretisation = Discretisation::eulerian;
  try {
    run_bsr(s, steel(0.9), core::HalfSine(30.0, kD));
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bsr.discretisation"), std::string::npos) << e.what();
  }
  s = settings(2, 2);
  s.wall_overrides = {{"stiffness", 1e6}};
  EXPECT_THROW(run_bsr(s, steel(0.9), core::HalfSine(30.0, kD)), InputError);
  EXPECT_THROW(find_kernel("collisional").validate(steel(0.9), {{"rigidity", -1.0}}), InputError);
}

}  // namespace
}  // namespace tapdecay::bsr
