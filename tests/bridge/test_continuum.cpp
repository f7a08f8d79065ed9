// A continuum run started from a coarse-grained state (src/bridge/continuum.cpp) against exact
// references: a dilute bed in free flight, whose centre of mass follows the ballistic parabola in
// both descriptions (internal forces conserve momentum; the first-order flux moves the centre of
// mass exactly with the momentum, bsr/eulerian.hpp) and whose mass stays N m.
#include <gtest/gtest.h>

#include <cmath>

#include "tapdecay/bridge/continuum.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::bridge {
namespace {

constexpr double kD = 0.005, kG = 9.81, kV0 = 1.0;

// Three particles 3 d apart flying up at v0 from 20 d: exact ballistic snapshots every 5 ms.
CgSeries flying_bed(Boundary boundary) {
  CgSeries s;
  s.settings.enabled = true;
  s.settings.kernel = KernelShape::gaussian;
  s.settings.boundary = boundary;
  s.settings.width = 0.5 * kD;
  s.settings.spacing = 0.25 * kD;
  s.mass = sphere_mass(kD, 7850.0);
  for (int i = 0; i <= 20; ++i) {
    const double t = 0.005 * i;
    s.time.push_back(t);
    s.base.push_back(0.0);
    std::vector<double> z, v;
    for (int p = 0; p < 3; ++p) {
      z.push_back((20.0 + 3.0 * p) * kD + kV0 * t - 0.5 * kG * t * t);
      v.push_back(kV0 - kG * t);
    }
    s.z.push_back(z);
    s.v.push_back(v);
  }
  coarse_grain_series(s);
  return s;
}

TEST(ContinuumFromCg, FreeFlightFollowsTheBallisticCentreOfMass) {
  const CgSeries dem = flying_bed(Boundary::mirror_base);
  const bsr::Material mat{dem.mass, kD, 0.9, 0.9, 1e-4};
  const auto tap = core::make_waveform("launch_velocity", 30.0, kD);
  // density_aware exerts no force below close packing (the CG blobs peak at 0.8 m/d): the bed
  // flies freely. pure_bsr would blow each blob apart (its long-wave limit is a gas, docs/bsr.md)
  // and push mass out through the top: no exact reference there.
  for (const char* kernel : {"density_aware"}) {
    ContinuumStart s;
    s.kernel = kernel;
    s.start_time = 0.02;
    s.rtol = 1e-8;
    const ContinuumComparison c = continue_with_bsr(dem, mat, kG, *tap, s);
    ASSERT_EQ(c.time.size(), 17u) << kernel;
    EXPECT_DOUBLE_EQ(c.start_time, 0.02);
    const double mass = 3 * dem.mass;
    for (std::size_t i = 0; i < c.time.size(); ++i) {
      const double t = c.time[i];
      const double exact = 23.0 * kD + kV0 * t - 0.5 * kG * t * t;
      EXPECT_NEAR(c.dem_z_cm[i], exact, 1e-15) << kernel;
      // The continuum's own centre of mass, sum rho_k z_k dz over cell averages, differs from
      // the particles' by the midpoint rule's O(h^2) error (measured 2e-8 m at t0); from there
      // it follows the parabola exactly.
      const double tau = t - c.time[0];
      EXPECT_NEAR(c.bsr_z_cm[0], c.dem_z_cm[0], 1e-5 * kD);
      EXPECT_NEAR(c.bsr_z_cm[i],
                  c.bsr_z_cm[0] + (kV0 - kG * c.time[0]) * tau - 0.5 * kG * tau * tau, 1e-9 * kD)
          << kernel << " t = " << t;
      EXPECT_NEAR(c.bsr_mass[i], mass, 1e-12 * mass) << kernel;
    }
    // At the start the continuum holds the particles' kinetic energy (all move alike: no thermal
    // part) and the CG density itself.
    EXPECT_NEAR(c.bsr_kinetic[0], c.dem_kinetic[0], 1e-12 * c.dem_kinetic[0]);
    EXPECT_LT(c.density_l1[0], 1e-15);
  }
}

TEST(ContinuumFromCg, RefusesProfilesItCannotStartFrom) {
  const bsr::Material mat{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-4};
  const auto tap = core::make_waveform("launch_velocity", 30.0, kD);
  EXPECT_THROW(continue_with_bsr(flying_bed(Boundary::none), mat, kG, *tap, {}), InputError);
  ContinuumStart late;
  late.start_time = 1.0;
  EXPECT_THROW(continue_with_bsr(flying_bed(Boundary::mirror_base), mat, kG, *tap, late),
               InputError);
  ContinuumStart bad;
  bad.kernel = "no_such_kernel";
  EXPECT_THROW(continue_with_bsr(flying_bed(Boundary::mirror_base), mat, kG, *tap, bad),
               InputError);
}

}  // namespace
}  // namespace tapdecay::bridge
