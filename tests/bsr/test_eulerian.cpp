// The Eulerian finite-volume BSR discretisation integrated by CVODE, against independent
// references: mass conservation of the flux form, exact free fall of a dilute blob, positivity in a
// landing, exact translation of a dilute blob (Galilean invariance on a fixed grid) with measured
// convergence orders, and the Lagrangian discretisation of the same relaxed column.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/eulerian.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/lagrangian.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr {
namespace {

Material steel(double eps) {
  return {sphere_mass(0.005, 7850.0), 0.005, eps, eps, 1e-5};
}

// Cell averages of f by 5-point Gauss-Legendre quadrature (interleaved rho slots; q = rho u).
template <class K>
std::vector<double> cell_averages(const EulerianColumn<K>& col,
                                  const std::function<double(double)>& rho,
                                  const std::function<double(double)>& u) {
  static constexpr double x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                  0.9061798459386640};
  static constexpr double w[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                  0.4786286704993665, 0.2369268850561891};
  std::vector<double> y(col.size(), 0.0);
  const double h = col.cell_width();
  for (std::size_t k = 0; k < col.cells(); ++k) {
    double r = 0.0, q = 0.0;
    for (int i = 0; i < 5; ++i) {
      const double z = col.center(k) + 0.5 * h * x[i];
      r += 0.5 * w[i] * rho(z);
      q += 0.5 * w[i] * rho(z) * u(z);
    }
    y[2 * k] = r;
    y[2 * k + 1] = q;
  }
  return y;
}

struct Tolerances {
  double rtol = 1e-8, atol_rho = 1e-14, atol_q = 1e-14;
};

// Integrates to each of the output times, calling at(t, y) after each; constraints rho >= 0 and
// stop_at_output, so that every output is an accepted step. extra_damping: -c q added (relaxation).
template <class K>
CvodeStats integrate(const EulerianColumn<K>& col, BaseMotion base, std::vector<double>& y,
                     const std::vector<double>& outputs, Tolerances tol,
                     const std::function<void(double, const std::vector<double>&)>& at,
                     double extra_damping = 0.0) {
  CvodeOptions opt;
  opt.rtol = tol.rtol;
  opt.atol_vector = col.absolute_tolerances(tol.atol_rho, tol.atol_q);
  opt.constraints = col.constraints();
  opt.stop_at_output = true;
  opt.upper_band = opt.lower_band = col.band();
  opt.max_steps = 1000000;
  Cvode* self = nullptr;
  Cvode cv(
      col.size(),
      [&](double, std::span<const double> yy, std::span<double> yd) {
        const int rc = col.rhs(base, yy, yd);
        if (rc != 0) {
          if (self) self->set_rhs_failure_reason(col.last_failure());
          return rc;
        }
        if (extra_damping > 0.0)
          for (std::size_t i = 1; i < yy.size(); i += 2) yd[i] -= extra_damping * yy[i];
        return 0;
      },
      opt);
  self = &cv;
  cv.initialize(0.0, y);
  for (double t : outputs) {
    cv.advance(t, y);
    // CVODE can report success at t_out when its step size has underflowed (see eulerian.hpp).
    EXPECT_GE(cv.stats().current_time, t * (1.0 - 1e-12)) << "CVODE stopped early";
    if (at) at(t, y);
  }
  return cv.stats();
}

std::vector<double> linspace_outputs(double t_end, int count) {
  std::vector<double> t;
  for (int i = 1; i <= count; ++i) t.push_back(t_end * i / count);
  return t;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(BsrEulerian, GridValidationAndBand) {
  const Material m = steel(0.9);
  const DensityAware da(DensityAware::Parameters::from_material(m));
  const PureBsr pb(PureBsr::Parameters::from_material(m));
  const WallKernel wall = make_wall_kernel(m);
  EXPECT_THROW(EulerianColumn(da, wall, {2, 1.0, Reconstruction::first_order, 1e-12}, 9.81),
               InputError);
  EXPECT_THROW(EulerianColumn(da, wall, {10, 0.0, Reconstruction::first_order, 1e-12}, 9.81),
               InputError);
  EXPECT_THROW(EulerianColumn(da, wall, {10, 1.0, Reconstruction::first_order, 0.0}, 9.81),
               InputError);
  EXPECT_EQ(parse_reconstruction("muscl"), Reconstruction::muscl);
  EXPECT_EQ(to_string(parse_reconstruction("first_order")), "first_order");
  EXPECT_THROW(parse_reconstruction("weno"), std::invalid_argument);
  // dz = d/4.4: the support |s| < d spans 4 cells on each side (8 for rho_bar's neighbours).
  const EulerianColumn e1(pb, wall, {44, 10 * m.diameter, Reconstruction::first_order, 1e-12},
                          9.81);
  EXPECT_EQ(e1.kernel_reach(), 4u);
  EXPECT_EQ(e1.band(), 2 * 4 + 1);
  const EulerianColumn e2(da, wall, {44, 10 * m.diameter, Reconstruction::muscl, 1e-12}, 9.81);
  EXPECT_EQ(e2.band(), 2 * 8 + 1);
  // dz = 1.125 d: no kernel neighbours, the MUSCL stencil sets the band.
  const EulerianColumn e3(pb, wall, {40, 45 * m.diameter, Reconstruction::muscl, 1e-12}, 9.81);
  EXPECT_EQ(e3.kernel_reach(), 0u);
  EXPECT_EQ(e3.band(), 2 * 2 + 1);
}

double gaussian(double z, double z0, double sigma, double peak) {
  const double x = (z - z0) / sigma;
  return peak * std::exp(-0.5 * x * x);
}

TEST(BsrEulerian, RhsRefusesNonFiniteAndNegativeStatesAndLeavesVacuumAlone) {
  const Material m = steel(0.9);
  const DensityAware da(DensityAware::Parameters::from_material(m));
  const double vac = default_vacuum_density(m);
  const EulerianColumn col(da, make_wall_kernel(m),
                           {20, 10 * m.diameter, Reconstruction::muscl, vac, true}, 9.81);
  const EulerianColumn tolerant(da, make_wall_kernel(m),
                                {20, 10 * m.diameter, Reconstruction::muscl, vac}, 9.81);
  std::vector<double> y(col.size(), 0.0), ydot(col.size(), 1.0);
  EXPECT_EQ(col.rhs({}, y, ydot), 0);
  for (double v : ydot) EXPECT_EQ(v, 0.0);  // vacuum stays vacuum, no division by zero
  y[10] = -0.5 * vac;                       // within the floor: accepted, inert
  EXPECT_EQ(col.rhs({}, y, ydot), 0);
  for (double v : ydot) EXPECT_EQ(v, 0.0);
  y[10] = -2.0 * vac;
  EXPECT_EQ(tolerant.rhs({}, y, ydot), 0);  // the default (with CVODE constraints): inert
  for (double v : ydot) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(col.rhs({}, y, ydot), 1);
  EXPECT_NE(col.last_failure().find("cell 5"), std::string::npos) << col.last_failure();
  y[10] = 0.0;
  y[13] = std::nan("");
  EXPECT_EQ(col.rhs({}, y, ydot), 1);
  EXPECT_NE(col.last_failure().find("not finite"), std::string::npos) << col.last_failure();
  // Vacuum velocity: q/rho above the floor, continuous at it, 0 at rho <= 0.
  std::vector<double> c = {2.0 * vac, 3.0 * vac, vac, 4.0 * vac, 0.5 * vac, 4.0 * vac, 0.0, 1.0};
  c.resize(col.size(), 0.0);
  EXPECT_DOUBLE_EQ(col.velocity(c, 0), 1.5);
  EXPECT_DOUBLE_EQ(col.velocity(c, 1), 4.0);
  EXPECT_DOUBLE_EQ(col.velocity(c, 2), 2.0);  // 4 * (1/2)^2... = q rho/rho_vac^2
  EXPECT_EQ(col.velocity(c, 3), 0.0);
}

TEST(BsrEulerian, DiluteBlobFallsBallistically) {
  // A Gaussian blob 1e-12 of close packing (pure_bsr's gas sound speed there is 6e-4 m/s: the
  // kernels are negligible) far above the base, thrown up at u0 under g. The centre of mass and
  // the mean velocity must follow z0 + u0 t - g t^2/2 and u0 - g t. With the first-order flux this
  // is exact on any grid (sum_faces M = sum_k q_k; the interaction conserves momentum); MUSCL's
  // face reconstruction makes it hold to the discretisation error, which shrinks as dz^2.
  const Material m = steel(0.9);
  const double g = 9.81, z0 = 0.15, u0 = 0.5, sigma = 0.01, t_end = 0.15, height = 0.3;
  const double peak = 1e-12 * close_packing_density(m);
  const Tolerances tol{1e-9, 1e-14 * peak, 1e-14 * peak};
  auto fall = [&](const auto& kernel, const char* name, Reconstruction rec, std::size_t n) {
    const auto t0 = std::chrono::steady_clock::now();
    const EulerianColumn col(kernel, make_wall_kernel(m), {n, height, rec, 1e-12 * peak}, g);
    std::vector<double> y = cell_averages(
        col, [&](double z) { return gaussian(z, z0, sigma, peak); }, [&](double) { return u0; });
    const double mass = col.total_mass(y), zc0 = col.center_of_mass(y);
    const double uc0 = col.momentum(y) / mass;
    EXPECT_NEAR(zc0, z0, 1e-6 * sigma);
    EXPECT_NEAR(uc0, u0, 1e-12);
    double err_z = 0.0, err_u = 0.0, err_m = 0.0;
    const CvodeStats st = integrate(
        col, {}, y, linspace_outputs(t_end, 10), tol, [&](double t, const std::vector<double>& yy) {
          const double mt = col.total_mass(yy);
          err_z =
              std::max(err_z, std::abs(col.center_of_mass(yy) - (zc0 + uc0 * t - 0.5 * g * t * t)));
          err_u = std::max(err_u, std::abs(col.momentum(yy) / mt - (uc0 - g * t)));
          err_m = std::max(err_m, std::abs(mt / mass - 1.0));
        });
    std::printf(
        "[ measured ] free fall %s %s n = %zu (sigma/dz = %.1f): max |z_cm - ballistic| = %.3e m, "
        "|u_cm - ballistic| = %.3e m/s, |dM/M| = %.1e; %ld steps, %.3f s\n",
        name, to_string(rec).c_str(), n, sigma * static_cast<double>(n) / height, err_z, err_u,
        err_m, st.steps, seconds_since(t0));
    // Momentum: exact but for the mass below the vacuum floor, which gravity does not move.
    EXPECT_LT(err_u, 1e-9) << name;
    EXPECT_LT(err_m, 1e-12) << name;
    return err_z;
  };
  for (const char* name : {"pure_bsr", "density_aware", "smooth"}) {
    const AnyKernel k = make_kernel(name, m);
    std::visit(
        [&](const auto& kernel) {
          EXPECT_LT(fall(kernel, name, Reconstruction::first_order, 150), 1e-10) << name;
        },
        k);
  }
  // MUSCL: the centre of mass to O(dz^2), on three grids.
  const DensityAware da(DensityAware::Parameters::from_material(m));
  std::vector<double> errors;
  for (std::size_t n : {75u, 150u, 300u})
    errors.push_back(fall(da, "density_aware", Reconstruction::muscl, n));
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double order = std::log2(errors[i - 1] / errors[i]);
    std::printf("[ measured ] free fall muscl: centre-of-mass error order %.2f\n", order);
    EXPECT_GT(order, 1.5);
  }
  EXPECT_LT(errors.back(), 1e-4 * sigma);
}

template <class K>
void expect_positive_conservative_landing(const K& kernel, const Material& m, double density,
                                          Reconstruction rec, const char* label) {
  // A slab of `density` on [2 d, 5 d] falls at 0.5 m/s onto the base (z_b = 0), lands and spreads.
  // At every output (an accepted step, constraints rho >= 0): rho >= 0 and finite everywhere, the
  // mass conserved to 1e-12, nothing through the top.
  const double d = m.diameter, g = 9.81;
  const auto t0 = std::chrono::steady_clock::now();
  const EulerianColumn col(kernel, make_wall_kernel(m),
                           {48, 12 * d, rec, default_vacuum_density(m)}, g);
  std::vector<double> y = cell_averages(
      col, [&](double z) { return z > 2 * d && z < 5 * d ? density : 0.0; },
      [&](double) { return -0.5; });
  const double mass = col.total_mass(y);
  double worst_mass = 0.0, lowest = 0.0, z_min = 1e300, outflow = 0.0, spread = 0.0;
  double landed = 0.0;
  bool finite = true;
  // atol_rho 1e-13 rho: CVODE's projections onto rho >= 0 change the mass by ~atol_rho dz each (at
  // 1e-12 rho the default density_aware landing drifted by 1.07e-12).
  const Tolerances tol{1e-6, 1e-13 * density, 1e-12 * density};
  const CvodeStats st = integrate(
      col, {}, y, linspace_outputs(0.05, 50), tol, [&](double, const std::vector<double>& yy) {
        worst_mass = std::max(worst_mass, std::abs(col.total_mass(yy) / mass - 1.0));
        outflow = std::max(outflow, col.outflow_rate(yy));
        double top = 0.0;
        for (std::size_t k = 0; k < col.cells(); ++k) {
          lowest = std::min(lowest, yy[2 * k]);
          finite = finite && std::isfinite(yy[2 * k]) && std::isfinite(yy[2 * k + 1]);
          if (yy[2 * k] > 1e-6 * density) top = col.center(k);
        }
        z_min = std::min(z_min, col.center_of_mass(yy));
        spread = top;
        landed = col.momentum(yy) / mass;  // the mean velocity at the end
      });
  std::printf(
      "[ measured ] landing %s %s: max |dM/M| = %.2e, min rho = %.2e, lowest z_cm = %.2f d, "
      "at the end mean velocity %.3f m/s and rho > 1e-6 rho_0 up to %.2f d; %ld steps, %ld rhs, "
      "%ld "
      "refused, %.3f s\n",
      label, to_string(rec).c_str(), worst_mass, lowest, z_min / d, landed, spread / d, st.steps,
      st.rhs_evals, st.rhs_recoverable_fails, seconds_since(t0));
  EXPECT_TRUE(finite) << label;
  EXPECT_GE(lowest, 0.0) << label;
  EXPECT_LT(worst_mass, 1e-12) << label;
  EXPECT_EQ(outflow, 0.0) << label;
  // Only the base can slow it: in free fall the mean velocity would reach -0.99 m/s.
  EXPECT_GT(landed, -0.5) << label << ": the slab should have landed";
}

TEST(BsrEulerian, LandingSlabStaysPositiveAndConservesMass) {
  const Material m = steel(0.9);
  const double rho_c = close_packing_density(m);
  // density_aware (defaults): dust below close packing piles up on the base into a compressed
  // column. First order only for the default kernel (with the former viscosity gate at rho_c, a
  // jump in the right-hand side, MUSCL's step count varied erratically with the tolerances:
  // 3.3e4 steps, 1.6 s, at atol = 1e-12 rho (1 + 1e-7), 8.1e5 steps, 99 s, at atol = 1e-12 rho).
  const DensityAware da(DensityAware::Parameters::from_material(m));
  expect_positive_conservative_landing(da, m, 0.8 * rho_c, Reconstruction::first_order,
                                       "density_aware");
  // The same with the viscosity everywhere (viscosity_exponent = 0: a continuous right-hand side).
  DensityAware::Parameters everywhere = DensityAware::Parameters::from_material(m);
  everywhere.viscosity_exponent = 0.0;
  for (Reconstruction rec : {Reconstruction::first_order, Reconstruction::muscl}) {
    expect_positive_conservative_landing(DensityAware(everywhere), m, 0.8 * rho_c, rec,
                                         "density_aware(mu everywhere)");
    // pure_bsr: a dilute gas (sound speed 0.2 m/s) that lands and spreads up.
    expect_positive_conservative_landing(PureBsr(PureBsr::Parameters::from_material(m)), m,
                                         1e-7 * rho_c, rec, "pure_bsr");
  }
}

TEST(BsrEulerian, UniformTranslationConvergesAtTheSchemesOrder) {
  // Galilean invariance on a fixed grid: with g = 0 and the base out of reach, a dilute Gaussian
  // blob (density_aware below close packing: no force at all) moving at U is the initial profile
  // translated by U t. Its L1 error (relative to the mass) measures the numerical diffusion; the
  // measured orders on three grids must approach 1 (first order) and 2 (MUSCL).
  const Material m = steel(0.9);
  const double peak = 1e-12 * close_packing_density(m);
  const double height = 0.8, z0 = 0.24, sigma = 0.04, u = 1.0, t_end = 0.1;
  const DensityAware da(DensityAware::Parameters::from_material(m));
  auto profile = [&](double shift) {
    return [=](double z) { return gaussian(z - shift, z0, sigma, peak); };
  };
  const Tolerances tol{1e-8, 1e-14 * peak, 1e-14 * peak};
  double finest[2] = {0.0, 0.0};
  for (Reconstruction rec : {Reconstruction::first_order, Reconstruction::muscl}) {
    std::vector<double> l1;
    for (std::size_t n : {200u, 400u, 800u}) {
      const auto t0 = std::chrono::steady_clock::now();
      const EulerianColumn col(da, make_wall_kernel(m), {n, height, rec, 1e-12 * peak}, 0.0);
      std::vector<double> y = cell_averages(col, profile(0.0), [&](double) { return u; });
      const double mass = col.total_mass(y), zc0 = col.center_of_mass(y);
      const CvodeStats st = integrate(col, {-1.0, 0.0}, y, {t_end}, tol, nullptr);
      const std::vector<double> exact =
          cell_averages(col, profile(u * t_end), [&](double) { return u; });
      double err = 0.0;
      for (std::size_t k = 0; k < col.cells(); ++k)
        err += std::abs(y[2 * k] - exact[2 * k]) * col.cell_width();
      err /= mass;
      const double com = std::abs(col.center_of_mass(y) - zc0 - u * t_end);
      std::printf(
          "[ measured ] translation %s n = %zu (sigma/dz = %.0f): L1 error %.4e%s, |z_cm - "
          "exact| = %.2e m, |dM/M| = %.1e; %ld steps, %.3f s\n",
          to_string(rec).c_str(), n, sigma * static_cast<double>(n) / height, err,
          l1.empty()
              ? ""
              : (std::string(", order ") + std::to_string(std::log2(l1.back() / err))).c_str(),
          com, std::abs(col.total_mass(y) / mass - 1.0), st.steps, seconds_since(t0));
      EXPECT_LT(std::abs(col.total_mass(y) / mass - 1.0), 1e-12);
      l1.push_back(err);
    }
    for (std::size_t i = 1; i < l1.size(); ++i) {
      const double order = std::log2(l1[i - 1] / l1[i]);
      if (rec == Reconstruction::first_order) {
        EXPECT_GT(order, 0.8);
        EXPECT_LT(order, 1.1);
      } else {
        EXPECT_GT(order, 1.6);
      }
    }
    finest[rec == Reconstruction::muscl] = l1.back();
  }
  EXPECT_LT(finest[0], 0.06);  // first order: 3 % of the mass misplaced at sigma/dz = 40
  EXPECT_LT(finest[1], 0.1 * finest[0]);
}

TEST(BsrEulerian, InteractingBlobIsGalileanInvariantToTheNumericalDiffusion) {
  // With interactions: a pure_bsr gas blob (peak sound speed 0.5 m/s, so that it spreads by about
  // its own width) at rest and the same blob moving at U = 1 m/s, g = 0, base out of reach. After t
  // the moving one must be the resting one shifted by U t (an integer number of cells): exactly
  // for the centre of mass (first order), and to the difference of the two runs' numerical
  // diffusion for the profile, which shrinks as the grid is refined.
  const Material m = steel(0.9);
  const PureBsr pb(PureBsr::Parameters::from_material(m));
  const double peak = 0.25 / pb.conservative_moment();  // c_s^2 = M1 rho
  const double height = 0.4, z0 = 0.15, sigma = 0.01, u = 1.0, t_end = 0.05;
  const Tolerances tol{1e-8, 1e-14 * peak, 1e-14 * peak};
  std::vector<double> diffs;
  for (std::size_t n : {200u, 400u, 800u}) {
    const auto t0 = std::chrono::steady_clock::now();
    const EulerianColumn col(pb, make_wall_kernel(m),
                             {n, height, Reconstruction::first_order, 1e-12 * peak}, 0.0);
    const auto shift = static_cast<std::size_t>(std::lround(u * t_end / col.cell_width()));
    ASSERT_NEAR(static_cast<double>(shift) * col.cell_width(), u * t_end, 1e-12);
    auto blob = [&](double z) { return gaussian(z, z0, sigma, peak); };
    std::vector<double> rest = cell_averages(col, blob, [](double) { return 0.0; });
    std::vector<double> moving = cell_averages(col, blob, [&](double) { return u; });
    const double mass = col.total_mass(rest);
    const long steps = integrate(col, {-1.0, 0.0}, rest, {t_end}, tol, nullptr).steps +
                       integrate(col, {-1.0, 0.0}, moving, {t_end}, tol, nullptr).steps;
    double diff = 0.0, width = 0.0;
    const double zc = col.center_of_mass(rest);
    for (std::size_t k = 0; k < col.cells(); ++k) {
      const double r_rest = rest[2 * k];
      const double r_moving = k + shift < col.cells() ? moving[2 * (k + shift)] : 0.0;
      diff += std::abs(r_moving - r_rest) * col.cell_width();
      width += r_rest * col.cell_width() * (col.center(k) - zc) * (col.center(k) - zc);
    }
    diff /= mass;
    width = std::sqrt(width / mass);
    const double com = col.center_of_mass(moving) - col.center_of_mass(rest) - u * t_end;
    std::printf(
        "[ measured ] galilean pure_bsr gas blob n = %zu: rms width %.2f sigma (from 1), L1 "
        "|moving - shifted resting| = %.3e, z_cm difference - U t = %.1e m; %ld steps, %.3f s\n",
        n, width / sigma, diff, com, steps, seconds_since(t0));
    EXPECT_GT(width, 1.5 * sigma);  // the interactions matter
    EXPECT_LT(std::abs(com), 1e-9);
    if (!diffs.empty()) {
      EXPECT_LT(diff, 0.7 * diffs.back());
    }
    diffs.push_back(diff);
  }
}

struct ColumnState {
  double z_cm = 0.0, potential = 0.0, kinetic = 0.0, wall = 0.0;  // m, J
};

TEST(BsrEulerian, AgreesWithTheLagrangianDiscretisationOnARelaxedColumn) {
  // N = 5 particle lengths of density_aware with the modulus K/100 (as for the measurements in
  // docs/bsr.md; bulk strain M g/K = 1e-4) and the viscosity everywhere (viscosity_exponent = 0: a
  // continuous right-hand side), from rest at close packing on [h_c, h_c + N d] (each grid's own
  // lattice sum: rho_bar = rho_c in the bulk), relaxed under gravity for 0.2 s with an extra
  // damping -c u, c = 20/s. Both discretisations, refined: the centre of mass and the potential
  // energy (gravitational + kernel + base) must agree within a few % at the finest grids, the
  // difference shrinking with refinement. (Neither column is fully at rest after 0.2 s: the
  // pressureless ends, rho_bar < rho_c, keep collapsing viscously at ~1e-4 d/ms in both.)
  const Material m = steel(0.9);
  const int particles = 5;
  const double d = m.diameter, g = 9.81, rho_c = close_packing_density(m), c_relax = 20.0;
  const double t_end = 0.2, mass = particles * m.mass, hc = 0.5 * d;
  DensityAware::Parameters p = DensityAware::Parameters::from_material(m);
  p.modulus *= 0.01;
  p.viscosity_exponent = 0.0;
  const DensityAware da(p);
  const double r = p.radius;
  const WallKernel wall = make_wall_kernel(m);
  const double unit = mass * g * d;

  auto lagrangian = [&](int per_particle) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t n = static_cast<std::size_t>(particles * per_particle);
    const double h0 = d / per_particle, h = h0 * (1.0 + std::pow(h0 / r, 4) / 4.0);
    const LagrangianColumn col(da, wall, n, mass, g);
    std::vector<double> y(2 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) y[2 * i] = hc + (static_cast<double>(i) + 0.5) * h;
    CvodeOptions opt;
    opt.rtol = 1e-6;
    opt.atol = 1e-12;
    opt.upper_band = opt.lower_band = col.band(y);
    opt.max_steps = 1000000;
    Cvode cv(
        2 * n,
        [&](double, std::span<const double> yy, std::span<double> yd) {
          const int rc = col.rhs({}, yy, yd);
          for (std::size_t i = 0; i < n; ++i) yd[2 * i + 1] -= c_relax * yy[2 * i + 1];
          return rc;
        },
        opt);
    cv.initialize(0.0, y);
    cv.advance(t_end, y);
    const NodeEnergies e = col.energies({}, y);
    ColumnState st;
    for (std::size_t i = 0; i < n; ++i) st.z_cm += y[2 * i] / static_cast<double>(n);
    st.potential = e.gravitational + e.interaction + e.wall;
    st.kinetic = e.kinetic;
    st.wall = e.wall;
    std::printf(
        "[ measured ] relaxed column lagrangian %d nodes/particle: z_cm = %.4f d, E_pot = %.4f M g "
        "d, E_kin = %.1e M g d, E_wall = %.1e M g d; %ld steps, %.3f s\n",
        per_particle, st.z_cm / d, st.potential / unit, st.kinetic / unit, st.wall / unit,
        cv.stats().steps, seconds_since(t0));
    return st;
  };

  auto eulerian = [&](int per_particle, Reconstruction rec) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t n = static_cast<std::size_t>(2 * particles * per_particle);
    const EulerianColumn col(da, wall, {n, 2.0 * particles * d, rec, default_vacuum_density(m)}, g);
    const double dz = col.cell_width(), lattice = 1.0 + std::pow(dz / r, 4) / 4.0;
    const double top = hc + particles * d * lattice;
    std::vector<double> y(col.size(), 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      const double a = std::max(static_cast<double>(k) * dz, hc);
      const double b = std::min(static_cast<double>(k + 1) * dz, top);
      if (b > a) y[2 * k] = rho_c / lattice * (b - a) / dz;
    }
    const double m0 = col.total_mass(y);
    EXPECT_NEAR(m0 / mass, 1.0, 1e-12);
    double lowest = 0.0, drift = 0.0;  // over the outputs
    const CvodeStats stats = integrate(
        col, {}, y, linspace_outputs(t_end, 20), Tolerances{1e-6, 1e-15, 1e-15},
        [&](double, const std::vector<double>& yy) {
          for (std::size_t k = 0; k < n; ++k) lowest = std::min(lowest, yy[2 * k]);
          drift = std::max(drift, std::abs(col.total_mass(yy) / m0 - 1.0));
        },
        c_relax);
    // rho >= 0 to round-off: where CVODE projects a step onto the constraint rho >= 0 the result
    // is zn[0] + acor, which can leave values like -5e-140 kg/m.
    EXPECT_GE(lowest, -1e-100);
    EXPECT_LT(drift, 1e-12);
    const NodeEnergies e = col.energies({}, y);
    ColumnState st;
    st.z_cm = col.center_of_mass(y);
    st.potential = e.gravitational + e.interaction + e.wall;
    st.kinetic = e.kinetic;
    st.wall = e.wall;
    std::printf(
        "[ measured ] relaxed column eulerian %s dz = d/%d: z_cm = %.4f d, E_pot = %.4f M g d, "
        "E_kin = %.1e M g d, E_wall = %.1e M g d, |dM/M| = %.1e, min rho = %.1e; %ld steps, %.3f "
        "s\n",
        to_string(rec).c_str(), per_particle, st.z_cm / d, st.potential / unit, st.kinetic / unit,
        st.wall / unit, drift, lowest, stats.steps, seconds_since(t0));
    return st;
  };

  const ColumnState l4 = lagrangian(4), l8 = lagrangian(8);
  for (Reconstruction rec : {Reconstruction::first_order, Reconstruction::muscl}) {
    const ColumnState e4 = eulerian(4, rec), e8 = eulerian(8, rec), e16 = eulerian(16, rec);
    // Pairs (Eulerian, Lagrangian) from coarse to fine.
    const std::pair<ColumnState, ColumnState> pairs[] = {{e4, l4}, {e8, l8}, {e16, l8}};
    const char* names[] = {"d/4 vs 4/particle", "d/8 vs 8/particle", "d/16 vs 8/particle"};
    double previous_z = 1e300, previous_e = 1e300;
    for (int i = 0; i < 3; ++i) {
      const auto& [e, l] = pairs[i];
      const double dz_rel = (e.z_cm - l.z_cm) / l.z_cm;
      const double de_rel = (e.potential - l.potential) / l.potential;
      std::printf("[ measured ] eulerian (%s) - lagrangian, %s: z_cm %+.2f %%, E_pot %+.2f %%\n",
                  to_string(rec).c_str(), names[i], 100.0 * dz_rel, 100.0 * de_rel);
      EXPECT_LT(std::abs(dz_rel), previous_z) << names[i];
      EXPECT_LT(std::abs(de_rel), previous_e) << names[i];
      previous_z = std::abs(dz_rel);
      previous_e = std::abs(de_rel);
    }
    EXPECT_LT(previous_z, 0.03) << to_string(rec);
    EXPECT_LT(previous_e, 0.03) << to_string(rec);
  }
}

// The tapped column of the protocol tests: density_aware, N = 3 (the tap: HalfSine(30 Hz, d)).
BsrSettings tapped_column(Discretisation d, int per_d, double max_time) {
  BsrSettings s;
  s.kernel = "density_aware";
  s.discretisation = d;
  s.n_particles = 3;
  s.nodes_per_particle = per_d;  // nodes, or cells, per particle length
  s.max_time = max_time;
  return s;
}

// The tap protocol on the Eulerian grid (bsr.discretisation = "eulerian"): a column of N d
// relaxes to N d (the equilibrium fill), mass stays N m, and E(t) is finite at every sample.
TEST(BsrEulerian, TapProtocolRelaxesAndConservesMass) {
  const Material m = steel(0.9);
  BsrSettings s = tapped_column(Discretisation::eulerian, 4, 0.02);
  s.sample_interval = 1e-4;
  const BsrResult r = run_bsr(s, m, core::HalfSine(30.0, m.diameter));
  std::printf(
      "[ measured ] eulerian tap: relaxed height %.4f N d, mass lost %.2e, E_max %.3f E0, "
      "launch %.3f v_peak, %ld steps\n",
      r.relaxed_height / (3 * m.diameter), r.mass_lost, r.e_max / r.e0,
      r.launch_velocity / r.v_peak, r.tap_stats.steps);
  EXPECT_NEAR(r.relaxed_height / (3 * m.diameter), 1.0, 0.05);
  EXPECT_LT(r.mass_lost, 1e-12);
  ASSERT_FALSE(r.series.empty());
  for (const auto& x : r.series) EXPECT_TRUE(std::isfinite(x.energy)) << x.time;
}

// The same equations on both grids: with the mirror base (bsr.base = "mirror"; the Eulerian grid
// moves with the base, lagrangian.hpp) E(t) of the tap agrees between the Lagrangian nodes and the
// Eulerian cells at 8 per particle length (N = 3, eps = 0.9, A = d, density_aware). Measured:
// 1e-4 at 2 and 5 ms, 2-4 % at 10-30 ms, where the Lagrangian grid itself moves by 2-3 % from 8
// to 16 nodes per d.
TEST(BsrEulerian, AgreesWithTheLagrangianGridOnATapWithTheMirrorBase) {
  const Material m = steel(0.9);
  auto energy = [&](Discretisation d) {
    BsrSettings s = tapped_column(d, 8, 0.021);
    s.base = BaseTreatment::mirror;
    s.sample_interval = 1e-4;
    return run_bsr(s, m, core::HalfSine(30.0, m.diameter));
  };
  const BsrResult l = energy(Discretisation::lagrangian), e = energy(Discretisation::eulerian);
  auto at = [](const BsrResult& r, double t) {
    for (std::size_t i = 1; i < r.series.size(); ++i)
      if (r.series[i].time >= t) {
        const auto &a = r.series[i - 1], &b = r.series[i];
        return (a.energy + (b.energy - a.energy) * (t - a.time) / (b.time - a.time)) / r.e0;
      }
    return std::nan("");
  };
  for (auto [t, tol] : {std::pair{0.002, 2e-3}, {0.005, 2e-3}, {0.01, 0.06}, {0.02, 0.06}}) {
    const double el = at(l, t), ee = at(e, t);
    std::printf(
        "[ measured ] mirror base, t = %.3f s: E/E0 lagrangian %.5g, eulerian %.5g (%+.2f %%)\n", t,
        el, ee, 100.0 * (ee / el - 1.0));
    EXPECT_NEAR(ee / el, 1.0, tol) << t;
  }
  EXPECT_NEAR(e.e_max / l.e_max, 1.0, 0.01);
}

// tau_r on both grids with the mirror base and the settled-state rest rule (bsr.rest_reference =
// "settled": the Eulerian grid's numerical diffusion leaves the column in another state than the
// relaxed one, ~1e-3 E0 above it). Measured (N = 3, eps = 0.9, A = d): Lagrangian 0.1914 s (4
// nodes/d), 0.1909 s (8); Eulerian 0.2308 s (d/4), 0.2057 s (d/8): the Eulerian value approaches
// the Lagrangian one at first order. Also a regression test: record lows of E(t) taken during the
// tap's first contact steps made tau_r = 3e-8 s when the settled state lies above the relaxed one.
TEST(BsrEulerian, RestTimeApproachesTheLagrangianOneWithTheMirrorBase) {
  const Material m = steel(0.9);
  auto run = [&](Discretisation d) {
    BsrSettings s = tapped_column(d, 8, 2.0);
    s.base = BaseTreatment::mirror;
    s.rest_reference = RestReference::settled;
    s.sample_interval = 0.0;
    return run_bsr(s, m, core::HalfSine(30.0, m.diameter));
  };
  const BsrResult l = run(Discretisation::lagrangian), e = run(Discretisation::eulerian);
  std::printf(
      "[ measured ] mirror base, settled rule: tau_r lagrangian %.5g s, eulerian %.5g s "
      "(%+.1f %%); settled state %.2e / %.2e E0 above the relaxed one\n",
      l.tau_r, e.tau_r, 100.0 * (e.tau_r / l.tau_r - 1.0), l.final_rest_energy / l.e0,
      e.final_rest_energy / e.e0);
  ASSERT_TRUE(l.at_rest);
  ASSERT_TRUE(e.at_rest);
  EXPECT_GT(e.tau_r, 1.0 / 60.0);  // after the tap
  EXPECT_NEAR(e.tau_r / l.tau_r, 1.0, 0.12);
}

// In the base's frame the column's energy cannot grow, so its centre of mass leaves at most at
// 2 v_peak (the Lagrangian passes the same check, test_lagrangian.cpp). Regression: with the grid
// fixed in the lab (the base sweeping through the cells) it was 2.71 v_peak and E_max = 7.8 E0 for
// N = 3, eps = 0.9, A = d, 4 cells per d; with the grid moving with the base 1.02 v_peak, 1.22 E0;
// with the base floor and the energy-consistent base force (eulerian.cpp) 0.90 v_peak, 1.13 E0.
TEST(BsrEulerian, LaunchNeverExceedsTwiceThePeakBaseSpeed) {
  const Material m = steel(0.9);
  BsrSettings s = tapped_column(Discretisation::eulerian, 4, 0.05);
  const BsrResult r = run_bsr(s, m, core::HalfSine(30.0, m.diameter));
  std::printf("[ measured ] eulerian wall-kernel base: launch %.3f v_peak, E_max %.3f E0\n",
              r.launch_velocity / r.v_peak, r.e_max / r.e0);
  EXPECT_LE(r.launch_velocity, 2.0 * r.v_peak);
  EXPECT_LT(r.e_max, 2.0 * r.e0);
}

// tau_r on both grids with the default, wall-kernel base (the DEM's base law) and the default rest
// rule (the relaxed state). Measured (N = 3, eps = 0.9, A = d, density_aware, bdf_band 1e-6):
// Lagrangian 0.1920 / 0.19066 s (4 / 8 nodes per d; 16 and 32 fail: nodes 0 and 1 cross at the
// base during the tap); Eulerian (flight frame, base floor, energy-consistent base force)
// 0.818 / 0.632 / 0.19709 / 0.18974 s (d/4, d/8, d/16, d/32; up to d/8 the smeared landing leaves
// E above the threshold for longer): +3.4 % and -0.5 % against the Lagrangian 8-node value. The
// finest, d/32, is the test (~40 s). Both columns land plastically and E(t)
// falls below the threshold at the first landing, so this compares flight and landing, not a
// sequence of bounces.
TEST(BsrEulerian, RestTimeAgreesWithTheLagrangianOneWithTheWallKernelBase) {
  const Material m = steel(0.9);
  auto run = [&](Discretisation d, int per_d) {
    BsrSettings s = tapped_column(d, per_d, 1.0);
    s.sample_interval = 0.0;
    return run_bsr(s, m, core::HalfSine(30.0, m.diameter));
  };
  const BsrResult l = run(Discretisation::lagrangian, 8), e = run(Discretisation::eulerian, 32);
  std::printf(
      "[ measured ] wall-kernel base: tau_r lagrangian (8/d) %.5g s, eulerian (d/32) %.5g s "
      "(%+.2f %%)\n",
      l.tau_r, e.tau_r, 100.0 * (e.tau_r / l.tau_r - 1.0));
  ASSERT_TRUE(l.at_rest);
  ASSERT_TRUE(e.at_rest);
  EXPECT_NEAR(e.tau_r / l.tau_r, 1.0, 0.02);
}

// Eq. 17 on the Eulerian grid with the wall-kernel base: E(t) - E(0) - W(t) is what the
// discretisation does beyond the forces' work. Regression: with the base's force taken as the mean
// of the wall kernel over a cell's packed material it was 30 E0 (d/4; the force did work that its
// energy did not pay for, docs/bsr.md); with the force from the base energy's chemical potential
// (upwind differences) 0.29 E0 (d/4), 0.10 (d/8), 0.18 (d/16), 0.21 (d/32) over 1 s: the fluxes'
// numerical dissipation. Measured here over the tap (0.1 s, d/4): 0.12 E0.
TEST(BsrEulerian, EnergyBudgetOfEq17IsClosedToTheFluxesDissipation) {
  const Material m = steel(0.9);
  const BsrResult r =
      run_bsr(tapped_column(Discretisation::eulerian, 4, 0.1), m, core::HalfSine(30.0, m.diameter));
  std::printf("[ measured ] eulerian Eq. 17 residual over 0.1 s: %.3g E0\n",
              r.energy_budget_residual);
  ASSERT_TRUE(std::isfinite(r.energy_budget_residual));
  EXPECT_LT(r.energy_budget_residual, 0.5);
}

// The flight frame (bsr.follow_flight, run.cpp): during the flight after the tap the grid follows
// the column's free fall, so the column is at rest in the grid and keeps its shape, and E(t) stays
// constant (no contact, no numerical diffusion). With the grid moving with the base the flying
// column crosses the cells at ~1 m/s and the upwind fluxes smear it. Measured (N = 3, eps = 0.9,
// A = d, d/4 cells): 22 occupied cells at 0.03 s and at 0.15 s in the flight frame,
// E(0.15 s)/E(0.03 s) - 1 = 3e-11; with the grid on the base 28 -> 35 cells and -6e-5.
TEST(BsrEulerian, TheFlightFrameKeepsTheFlyingColumnIntact) {
  const Material m = steel(0.9);
  auto run = [&](bool follow) {
    BsrSettings s = tapped_column(Discretisation::eulerian, 4, 0.16);
    s.sample_interval = 1e-3;
    s.profiles = true;
    s.follow_flight = follow;
    return run_bsr(s, m, core::HalfSine(30.0, m.diameter));
  };
  const double floor = 1e-3 * close_packing_density(m);
  auto extent = [&](const BsrResult& r, double t) {  // occupied cells at the first sample >= t
    for (std::size_t i = 0; i < r.profile_time.size(); ++i)
      if (r.profile_time[i] >= t) {
        int n = 0;
        for (double rho : r.profiles[i]) n += rho > floor;
        return n;
      }
    return -1;
  };
  auto energy = [](const BsrResult& r, double t) {
    for (const auto& x : r.series)
      if (x.time >= t) return x.energy;
    return std::nan("");
  };
  const BsrResult a = run(true), b = run(false);
  std::printf(
      "[ measured ] flight frame: occupied cells %d -> %d, E drift %.2e; grid on the base: %d -> "
      "%d, E drift %.2e\n",
      extent(a, 0.03), extent(a, 0.15), energy(a, 0.15) / energy(a, 0.03) - 1.0, extent(b, 0.03),
      extent(b, 0.15), energy(b, 0.15) / energy(b, 0.03) - 1.0);
  EXPECT_EQ(extent(a, 0.15), extent(a, 0.03));
  EXPECT_NEAR(energy(a, 0.15) / energy(a, 0.03), 1.0, 1e-9);
  EXPECT_GT(extent(b, 0.15), extent(b, 0.03) + 2);
}

}  // namespace
}  // namespace tapdecay::bsr
