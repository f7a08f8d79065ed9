// The Lagrangian BSR discretisation integrated by CVODE, against independent references: exact free
// fall of a dilute slab, Galilean invariance, and the DEM (pure_bsr with one node per particle is
// the DEM's equation of motion, integrated here by BDF instead of velocity-Verlet).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/lagrangian.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::bsr {
namespace {

Material steel(double eps) {
  return {sphere_mass(0.005, 7850.0), 0.005, eps, eps, 1e-5};
}

template <class K>
std::vector<double> integrate(const LagrangianColumn<K>& col, BaseMotion base,
                              std::vector<double> y, double t_end, double rtol) {
  CvodeOptions opt;
  opt.rtol = rtol;
  opt.atol = 1e-14;
  opt.upper_band = opt.lower_band = col.band(y);
  Cvode cv(
      col.size(),
      [&](double, std::span<const double> yy, std::span<double> yd) {
        return col.rhs(base, yy, yd);
      },
      opt);
  cv.initialize(0.0, y);
  cv.advance(t_end, y);
  return y;
}

TEST(BsrLagrangian, DiluteSlabFallsBallistically) {
  // Nodes farther apart than the kernel's support and far above the base: no force but gravity.
  const Material m = steel(0.9);
  for (const char* name : {"pure_bsr", "density_aware", "smooth"}) {
    const AnyKernel k = make_kernel(name, m);
    std::visit(
        [&](const auto& kernel) {
          const double r = kernel.capabilities().radius;
          LagrangianColumn col(kernel, make_wall_kernel(m), 4, 4 * m.mass, 9.81);
          std::vector<double> y(8);
          for (int i = 0; i < 4; ++i) {
            y[2 * i] = 1.0 + 2.0 * r * i;
            y[2 * i + 1] = 0.3 * i - 0.2;
          }
          const double t = 0.05;
          const auto out = integrate(col, {}, y, t, 1e-10);
          for (int i = 0; i < 4; ++i) {
            EXPECT_NEAR(out[2 * i], y[2 * i] + y[2 * i + 1] * t - 0.5 * 9.81 * t * t, 1e-9) << name;
            EXPECT_NEAR(out[2 * i + 1], y[2 * i + 1] - 9.81 * t, 1e-9) << name;
          }
        },
        k);
  }
}

TEST(BsrLagrangian, UniformTranslationIsGalileanInvariant) {
  // g = 0, base out of reach: a compressed column moving at U evolves like the one at rest, shifted
  // by U t (the kernels depend on relative positions and velocities only).
  const Material m = steel(0.9);
  for (const char* name : {"pure_bsr", "density_aware", "smooth"}) {
    const AnyKernel k = make_kernel(name, m);
    std::visit(
        [&](const auto& kernel) {
          LagrangianColumn col(kernel, make_wall_kernel(m), 6, 3 * m.mass, 0.0);
          std::vector<double> rest(12), moving(12);
          for (int i = 0; i < 6; ++i) {
            rest[2 * i] = moving[2 * i] = 1.0 + 0.9 * m.diameter * i;
            rest[2 * i + 1] = 0.01 * std::sin(i);
            moving[2 * i + 1] = rest[2 * i + 1] + 2.5;
          }
          const double t = 2e-4;
          const BaseMotion far{-1e3, 0.0};
          const auto a = integrate(col, far, rest, t, 1e-10);
          const auto b = integrate(col, far, moving, t, 1e-10);
          // Both runs carry CVODE's error (rtol 1e-10 of different magnitudes): agreement to that.
          for (int i = 0; i < 6; ++i) {
            EXPECT_NEAR(b[2 * i] - 2.5 * t, a[2 * i], 1e-9) << name << " node " << i;
            EXPECT_NEAR(b[2 * i + 1] - 2.5, a[2 * i + 1], 1e-7 * (std::abs(a[2 * i + 1]) + 1.0))
                << name << " node " << i;
          }
          EXPECT_GT(std::abs(a[11] - a[1]), 1e-3)
              << name << ": the column should have sprung apart";
        },
        k);
  }
}

TEST(BsrLagrangian, PureBsrWithOneNodePerParticleIsTheDem) {
  // The same equations as the DEM column, integrated by CVODE (BDF, banded Jacobian) instead of
  // velocity-Verlet: tau_r of one ball agrees within the DEM's own discretisation error (~3e-4).
  const Material m = steel(0.9);
  BsrSettings s;
  s.kernel = "pure_bsr";
  s.n_particles = 1;
  s.cvode.rtol = 1e-8;
  s.cvode.atol = 1e-14;
  s.max_time = 10.0;
  const core::HalfSine tap(30.0, 0.5 * m.diameter);
  const BsrResult b = run_bsr(s, m, tap);
  const dem::TapResult d = dem::run_dem(dem::dem_parameters(core::Case::from_string(
      "", "t", {"scene.n_particles=1", "contact.restitution=0.9", "tap.amplitude_over_d=0.5"})));
  ASSERT_TRUE(b.at_rest);
  ASSERT_TRUE(d.at_rest);
  EXPECT_NEAR(b.tau_r / d.tau_r, 1.0, 2e-3);
  EXPECT_NEAR(b.launch_velocity / d.launch_velocity, 1.0, 2e-3);
  EXPECT_NEAR(b.relaxed_height, m.diameter, 1e-6 * m.diameter);
}

// Eq. 17 along a tap: E(t) - E(0) must equal the integrated power of the non-conservative forces
// (kernel and base dashpots, the moving base's spring) W(t), a conservation law the run monitors
// with its own quadrature; the residual must shrink with the integrator's tolerance.
TEST(BsrLagrangian, EnergyBudgetOfEq17ClosesToTheIntegratorTolerance) {
  const Material m = steel(0.9);
  for (const char* kernel : {"pure_bsr", "density_aware"}) {
    double previous = 1e300;
    for (double rtol : {1e-6, 1e-8}) {
      BsrSettings s;
      s.kernel = kernel;
      s.n_particles = 3;
      s.nodes_per_particle = std::string(kernel) == "pure_bsr" ? 1 : 4;
      s.cvode.rtol = rtol;
      s.cvode.atol = 1e-14;
      s.max_time = 0.2;
      const BsrResult r = run_bsr(s, m, core::HalfSine(30.0, m.diameter));
      // W = the base's work minus the dissipation: ~0 once the column is at rest again.
      std::printf("[ measured ] %s rtol %g: max |E - E(0) - W| = %.3g E0, W(end) = %.4g E0\n",
                  kernel, rtol, r.energy_budget_residual, r.dissipated_work / r.e0);
      ASSERT_TRUE(std::isfinite(r.energy_budget_residual));
      EXPECT_LT(r.energy_budget_residual, 1e-3) << kernel << " rtol " << rtol;
      EXPECT_LT(r.energy_budget_residual, previous) << kernel << " rtol " << rtol;
      previous = r.energy_budget_residual;
    }
  }
}

// Launch bound: in the base's frame the base is a wall moving at v_b(t) <= v_peak and the column's
// energy cannot grow there, so the centre of mass leaves at most at 2 v_peak (the elastic limit).
TEST(BsrLagrangian, LaunchNeverExceedsTwiceThePeakBaseSpeed) {
  // (density_aware at eps = 1 has no viscosity: its pressureless bottom nodes meet at the base,
  // docs/bsr.md.)
  for (double eps : {0.5, 0.9, 1.0}) {
    for (const char* kernel : {"pure_bsr", "density_aware"}) {
      if (eps == 1.0 && std::string(kernel) == "density_aware") continue;
      const Material m = steel(eps);
      BsrSettings s;
      s.kernel = kernel;
      s.n_particles = 3;
      s.nodes_per_particle = std::string(kernel) == "pure_bsr" ? 1 : 4;
      s.max_time = 0.05;
      const BsrResult r = run_bsr(s, m, core::HalfSine(30.0, m.diameter));
      std::printf("[ measured ] %s eps %g: launch %.4f v_peak\n", kernel, eps,
                  r.launch_velocity / r.v_peak);
      EXPECT_LE(r.launch_velocity, 2.0 * r.v_peak * (1.0 + 1e-6)) << kernel << " eps " << eps;
      EXPECT_GT(r.launch_velocity, 0.0);
    }
  }
}

// Linear waves in a compressed column against the linearised dispersion relation of the lattice
// (docs/bsr.md, "Long-wave limit of a pair kernel"): for nodes of mass m_h at spacing h,
//   omega^2 = -2 m_h sum_{j >= 1} f'(j h) (1 - cos(q j h)),
// f the kernel's conservative force per unit mass^2 (pure_bsr: f' = -k_n/m^2 on 0 < s < d). A
// standing wave xi_i = a cos(q (z_i - z_mid)) released from rest is xi = a cos(q .) cos(omega t)
// in the bulk until the release waves from the free ends arrive; at t = pi/(2 omega) the middle
// node passes through zero, |xi_mid| / a = (pi/2) |omega_true/omega - 1| to first order. The long-
// wave speed (omega = c q) misses it at q h ~ 1, which shows that the check discriminates.
TEST(BsrLagrangian, LinearWavesFollowTheLatticeDispersionRelation) {
  const Material m = steel(1.0);  // no dashpot
  for (const char* name : {"pure_bsr", "smooth"}) {
    const AnyKernel any = make_kernel(name, m);
    std::visit(
        [&](const auto& kernel) {
          using K = std::decay_t<decltype(kernel)>;
          const std::size_t n = 400;
          const double h = m.diameter / 4.3;  // compressed: every node within d of ~4 neighbours
          const double node_mass = 0.5 * m.mass;
          WallKernel::Parameters wp = WallKernel::Parameters::from_material(m);
          wp.contact_distance = 0.0;  // no base
          const LagrangianColumn<K> col(kernel, WallKernel(wp), n, node_mass * n, 0.0);
          auto fprime = [&](double x) {  // central difference of the force kernel
            const double e = 1e-7 * m.diameter;
            return (kernel.theta_conservative(x + e, 0.0, 0.0) -
                    kernel.theta_conservative(x - e, 0.0, 0.0)) /
                   (2 * e);
          };
          for (double qh : {0.2, 0.6, 1.2}) {
            const double q = qh / h;
            double w2 = 0.0, long_wave = 0.0;
            for (int j = 1; j * h < m.diameter; ++j) {
              w2 += -2.0 * node_mass * fprime(j * h) * (1.0 - std::cos(q * j * h));
              long_wave += -node_mass * fprime(j * h) * (j * h) * (j * h) * q * q;
            }
            const double omega = std::sqrt(w2), omega_lw = std::sqrt(long_wave);
            const double a = 1e-7 * h, mid = 0.5 * (n - 1) * h;
            std::vector<double> y(2 * n, 0.0);
            for (std::size_t i = 0; i < n; ++i) {
              const double z = static_cast<double>(i) * h;
              y[2 * i] = z + a * std::cos(q * (z - mid));
            }
            auto xi_mid_at = [&](double t) {
              const std::vector<double> out = integrate(col, {}, y, t, 1e-10);
              // Nodes 199 and 200 straddle mid symmetrically: the mean displacement there.
              const double z0 = 199 * h, z1 = 200 * h;
              return 0.5 * ((out[2 * 199] - z0) + (out[2 * 200] - z1)) / std::cos(0.5 * q * h);
            };
            const double lattice = std::abs(xi_mid_at(0.5 * std::numbers::pi / omega)) / a;
            // The wave is there: at T/8 the middle is at cos(pi/4) of its amplitude.
            EXPECT_NEAR(xi_mid_at(0.25 * std::numbers::pi / omega) / a, std::sqrt(0.5), 3e-3);
            const double lw = std::abs(xi_mid_at(0.5 * std::numbers::pi / omega_lw)) / a;
            std::printf(
                "[ measured ] %s q h = %.1f: omega = %.5g rad/s (long-wave %.5g), "
                "|xi_mid|/a at T/4: %.2e (lattice), %.2e (long-wave)\n",
                name, qh, omega, omega_lw, lattice, lw);
            EXPECT_LT(lattice, 3e-3) << name << " q h " << qh;  // omega within ~2e-3
            if (qh > 1.0) {
              EXPECT_GT(lw, 10 * lattice) << name;
            }
          }
        },
        any);
  }
}

}  // namespace
}  // namespace tapdecay::bsr

namespace tapdecay::core {
namespace {

// The base's acceleration (the Eulerian mirror frame's pseudo-force) is the derivative of its
// velocity: central differences inside the tap, for every waveform.
TEST(TapWaveform, AccelerationIsTheDerivativeOfTheVelocity) {
  for (const char* name : {"half_sine", "raised_cosine", "launch_velocity"}) {
    const auto w = make_waveform(name, 30.0, 0.005);
    const double t_end = w->end_time();
    for (int i = 1; i < 10; ++i) {
      const double t = t_end * i / 10.0, e = 1e-7 * (t_end > 0 ? t_end : 1.0);
      const double fd = (w->velocity(t + e) - w->velocity(t - e)) / (2 * e);
      EXPECT_NEAR(w->acceleration(t), fd, 1e-6 * (1.0 + std::abs(fd))) << name << " t " << t;
    }
    EXPECT_EQ(w->acceleration(t_end + 1.0), 0.0) << name;
  }
}

}  // namespace
}  // namespace tapdecay::core
