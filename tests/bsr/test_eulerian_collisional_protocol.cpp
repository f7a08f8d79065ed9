// The collisional_eulerian kernel through the tap protocol (docs/bsr.md, "collisional_eulerian"):
// eps = 1 over more than five landings. Long (about a minute on the 2-core sandbox).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "energy_drift.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr {
namespace {

constexpr double kD = 0.005;

BsrSettings settings(int n, int per_d, double max_time) {
  BsrSettings s;
  s.kernel = "collisional_eulerian";
  s.discretisation = Discretisation::eulerian;
  s.reconstruction = Reconstruction::first_order;
  s.n_particles = n;
  s.nodes_per_particle = per_d;
  s.grid_height = 12.0 * kD;  // the flight frame keeps the flying column in place
  s.cvode.rtol = 1e-10;
  s.cvode.max_steps = 1'000'000;
  s.max_time = max_time;
  s.sample_interval = 1e-4;
  return s;
}

// eps = 1 through the protocol (tap, flights in the flight frame, landings in the base's frame,
// the smeared fields re-projected), first-order fluxes, d/8, d/16, d/32: after the tap E(t) is
// constant to 1e-6 E0 over at least five landings, the Eq. 17 residual too, the relaxed column is
// N d and the mass is conserved.
TEST(CollisionalEulerian, ConservesEnergyAtEpsOneOverFiveLandings) {
  for (int per_d : {8, 16, 32}) {
    const int n = 1;
    const BsrSettings s = settings(n, per_d, 1.0);
    const Material m{sphere_mass(kD, 7850.0), kD, 1.0, 1.0, 1e-5};
    const BsrResult r = run_bsr(s, m, core::HalfSine(30.0, 0.2 * kD));
    const double t_tap = 1.0 / 60.0;
    const auto [drift, landings] = test::energy_drift_after(r, t_tap);
    std::printf(
        "[collisional_eulerian] eps = 1, N = %d, d/%d: drift %.3e E0 over %d landings, Eq. 17 "
        "residual %.2e E0, H = %.6f N d, mass lost %.1e\n",
        n, per_d, drift / r.e0, landings, r.energy_budget_residual, r.relaxed_height / (n * kD),
        r.mass_lost);
    EXPECT_GE(landings, 5);
    EXPECT_LE(drift / r.e0, 1e-6);
    EXPECT_LE(r.energy_budget_residual, 1e-6);
    EXPECT_NEAR(r.relaxed_height / (n * kD), 1.0, 0.02);
    EXPECT_LT(std::abs(r.mass_lost), 1e-12);
  }
}

}  // namespace
}  // namespace tapdecay::bsr
