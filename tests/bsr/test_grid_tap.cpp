// A full tap on the 2D/3D Eulerian grid (include/tapdecay/bsr/grid/box_model.hpp: EulerianBox as
// a model of the continuum engine, the one tap protocol) against the 1D Eulerian grid: a
// laterally uniform slot of a few periodic columns obeys the 1D equations with the laterally
// summed kernel (lateral_sum.hpp, pair by pair; the box sums by FFT), so its tau_r, E(t) and
// Eq. 20 budget must be the 1D run's. Both runs use BDF + GMRES with the column preconditioner
// (column_preconditioner.hpp), which is exact on a laterally uniform state: one GMRES iteration
// per Newton iteration, the 1D run's steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "lateral_sum.hpp"
#include "tapdecay/bsr/grid/box_model.hpp"
#include "tapdecay/bsr/kernels/pure_bsr.hpp"
#include "tapdecay/bsr/kernels/smooth.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr::grid {
namespace {

constexpr double kD = 0.005;

// A soft steel (t_c = 10 ms): a pair kernel on the Eulerian grid relaxes to its gas
// (docs/bsr.md, "The relaxed column"), 916 N d tall at t_c = 10 us, which leaves any grid; at
// t_c = 10 ms the gas is 3.5 d tall and stays in the grid through the tap.
Material soft_steel() {
  return {sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-2};
}

BsrSettings settings(int layers, double max_time) {
  BsrSettings s;
  s.kernel = "smooth";
  s.discretisation = Discretisation::eulerian;
  s.reconstruction = Reconstruction::first_order;  // the box's fluxes are first order
  s.n_particles = layers;
  s.nodes_per_particle = 4;  // d/4 cells in z
  s.max_time = max_time;
  s.sample_interval = 1e-3;
  s.cvode.method = bsr::Method::bdf_gmres;
  s.relax_time = 0.2;
  // Both runs take nearly the same steps (the tolerances per 1D component, box_model.hpp), not
  // identical ones: their difference is the integrators' own error, 1.3e-7 at rtol 1e-8 and
  // 5e-9 at 1e-10 on the final density profile.
  s.cvode.rtol = 1e-10;
  s.max_budget_error = 1e9;  // report the Eq. 20 residual, do not stop on it
  return s;
}

struct Pair {
  BsrRun box, column;
  long box_rhs = 0;
};

// The slot (n_x periodic columns of width h_x) and the 1D column with its laterally summed kernel
// at the slot's fill density (the 1D material's m = rho_fill d makes rho_c = rho_fill, and the
// base's wall kernel is the slot's, its parameters given explicitly).
template <class K>
Pair run_both(const K& kernel, const BsrSettings& s, const core::Waveform& tap, std::size_t nx,
              double hx) {
  const Material mat = soft_steel();
  BoxGeometry geo;
  geo.dim = 2;
  geo.lateral_cells = {nx, 1};
  geo.lateral_spacing = {hx, 0.0};
  ColumnPreconditioned<EulerianBoxModel<K>> box(EulerianBoxModel<K>(kernel, s, mat, tap, geo));
  const Material box_mat = box.engine_material(mat);
  const CellGrid cells = box.box().cell_grid();

  Material mat1 = mat;
  mat1.mass = mat.mass / (kD * kD) * kD;  // rho_c = m/d^2 (the slot's fill), per unit width
  BsrSettings s1 = s;
  const auto wp = WallKernel::Parameters::from_material(mat);
  s1.wall_overrides = {{"stiffness", wp.stiffness}, {"damping", wp.damping}, {"mass", wp.mass}};
  ColumnPreconditioned<EulerianModel<LateralSum<K>>> column(
      EulerianModel<LateralSum<K>>(LateralSum<K>(kernel, cells), s1, mat1, tap));
  Pair p;
  p.column = run_engine(std::move(column), s1, mat1, tap, nullptr);
  p.box = run_engine(std::move(box), s, box_mat, tap, nullptr);
  return p;
}

void report(const char* what, const Pair& p) {
  const auto &b = p.box.result, &c = p.column.result;
  std::printf(
      "  %s: tau_r box %.12g s, 1D %.12g s (rel %.2e); E_max/E0 %.9g / %.9g; launch %.6g / %.6g "
      "m/s; Eq. 20 residual %.3e / %.3e E0; mass lost %.1e; steps %ld / %ld, GMRES %ld / %ld, "
      "Newton %ld / %ld\n",
      what, b.tau_r, c.tau_r, std::abs(b.tau_r / c.tau_r - 1.0), b.e_max / b.e0, c.e_max / c.e0,
      b.launch_velocity, c.launch_velocity, b.energy_budget_residual, c.energy_budget_residual,
      b.mass_lost, p.box.tap_stats.steps, p.column.tap_stats.steps, p.box.tap_stats.linear_iters,
      p.column.tap_stats.linear_iters, p.box.tap_stats.nonlinear_iters,
      p.column.tap_stats.nonlinear_iters);
}

// The tap through the protocol (relaxation, the tap, launch, the flight frame, the landing, the
// rest monitor running) on the slot and on the column: the same E_max, its time, the dissipated
// work and the final density and velocity profiles to 1e-8. Not to rest: no pair kernel rests on
// the Eulerian grid (the 1D column of this scene is not at rest after 3 s: docs/bsr.md).
TEST(GridTap, LaterallyUniformSlotFollowsTheOneDimensionalSolverThroughATap) {
  const Smooth kernel(Smooth::Parameters::from_material(soft_steel()));
  const core::HalfSine tap(30.0, 0.5 * kD);
  const Pair p = run_both(kernel, settings(1, 0.05), tap, 4, 0.5 * kD);
  report("smooth, N = 1, 4 columns d/2 x d/4, 0.05 s", p);
  const auto &b = p.box.result, &c = p.column.result;
  auto profile_error = [](const std::vector<double>& x, const std::vector<double>& x1) {
    double peak = 0.0, d = 0.0;
    for (std::size_t k = 0; k < x1.size(); ++k) peak = std::max(peak, std::abs(x1[k]));
    for (std::size_t k = 0; k < x1.size(); ++k) d = std::max(d, std::abs(x[k] - x1[k]) / peak);
    return d;
  };
  ASSERT_EQ(b.final_z.size(), c.final_z.size());
  const double dz = profile_error(b.final_z, c.final_z);
  // u_z where the material is (the vacuum cells' velocity is the vacuum floor's).
  double dv = 0.0, peak_u = 0.0;
  const double peak_rho = *std::max_element(c.final_z.begin(), c.final_z.end());
  for (std::size_t k = 0; k < c.final_v.size(); ++k)
    if (c.final_z[k] > 1e-3 * peak_rho) peak_u = std::max(peak_u, std::abs(c.final_v[k]));
  for (std::size_t k = 0; k < c.final_v.size(); ++k)
    if (c.final_z[k] > 1e-3 * peak_rho)
      dv = std::max(dv, std::abs(b.final_v[k] - c.final_v[k]) / peak_u);
  std::printf("  final rho profile within %.2e, u_z (rho > 1e-3 peak) within %.2e of the 1D run\n",
              dz, dv);
  EXPECT_LE(dz, 1e-8);
  EXPECT_LE(dv, 1e-6);
  EXPECT_NEAR(b.e_max / b.e0, c.e_max / c.e0, 1e-8);
  EXPECT_NEAR(b.t_e_max, c.t_e_max, 1e-8 * c.t_e_max);
  EXPECT_NEAR(b.dissipated_work / b.e0, c.dissipated_work / c.e0, 1e-8);
  EXPECT_LT(b.mass_lost, 1e-12);
  // The preconditioner is exact on the uniform slot: the column's steps and GMRES iterations.
  EXPECT_LE(p.box.tap_stats.linear_iters, p.column.tap_stats.linear_iters * 11 / 10 + 10);
}

}  // namespace
}  // namespace tapdecay::bsr::grid
