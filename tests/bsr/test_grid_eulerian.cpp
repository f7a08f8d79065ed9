// The 2D/3D Eulerian solver (include/tapdecay/bsr/grid/eulerian_grid.hpp) integrated by CVODE,
// against independent references: mass conservation of the flux form (2D and 3D, mirror, wall and
// periodic sides), a laterally uniform state against the 1D Eulerian grid (eulerian.hpp) run with
// the laterally summed kernel built here from the 2D/3D one (the same equations by a second
// method), the Eq. 20 energy budget under refinement, and the refusals of bad grids.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "lateral_sum.hpp"
#include "tapdecay/bsr/eulerian_impl.hpp"
#include "tapdecay/bsr/grid/eulerian_grid.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/kernels/smooth.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr::grid {
namespace {

constexpr double kD = 0.005;  // particle diameter, m
constexpr double kG = 9.81;
using L = LateralSide;

Material steel() {
  return {sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
}
Smooth smooth() {
  return Smooth(Smooth::Parameters::from_material(steel()));
}

// A fifth of m/d^D: the 1D calibration of the pair kernels, summed over the lateral neighbours,
// makes a bed at m/d^D far stiffer in 2D/3D (surface accelerations ~1e8 m/s^2); a dilute bed
// keeps the explicit steps of these tests affordable.
double fill_density(int dim) {
  return 0.2 * steel().mass / std::pow(kD, dim);
}

EulerianBoxGrid box(int dim, std::array<std::size_t, 3> cells, double h,
                    std::array<std::array<L, 2>, 2> sides) {
  EulerianBoxGrid g;
  g.dim = dim;
  g.cells = cells;
  g.spacing = {h, dim == 3 ? h : 1.0, h};
  if (dim == 2) g.spacing = {h, h, 1.0};
  g.sides = sides;
  g.vacuum_density = 1e-12 * fill_density(dim);
  return g;
}

// rho(x, z) on the cells: the column [bottom, bottom + height(x)] at rho_fill, partly filled
// cells holding the exact mass (as EulerianModel's initial state), at rest in the lab: u = -v
// relative to a grid that moves at v with the base (a half-sine tap strikes it at t = 0).
template <class Box, class Height>
std::vector<double> column(const Box& b, double bottom, const Height& height, double v) {
  const CellGrid& g = b.cell_grid();
  const int z = g.dim - 1;
  const double hz = g.spacing[z], fill = fill_density(g.dim);
  std::vector<double> y(b.size(), 0.0);
  for (std::size_t c = 0; c < g.cells[0] * g.cells[1] * g.cells[2]; ++c) {
    const auto i = g.index(c);
    const double top = bottom + height(g.center(c)[0]);
    const double lo = std::max(static_cast<double>(i[z]) * hz, bottom);
    const double hi = std::min(static_cast<double>(i[z] + 1) * hz, top);
    if (hi > lo) y[b.components() * c] = fill * (hi - lo) / hz;
    y[b.components() * c + 1 + z] = -v * y[b.components() * c];
  }
  return y;
}

// The grid moves with the base of a tap (eulerian.hpp's GridFrame from the base's state).
struct TapFrame {
  const core::Waveform* tap;
  GridFrame operator()(double t) const {
    if (tap == nullptr) return GridFrame();  // the base at rest
    return GridFrame(BaseMotion{tap->position(t), tap->velocity(t), tap->acceleration(t), t});
  }
};

std::vector<double> times(double t1, int n) {
  std::vector<double> t;
  for (int i = 1; i <= n; ++i) t.push_back(t1 * i / n);
  return t;
}

CvodeOptions options(bsr::Method m, double rtol) {
  CvodeOptions opt;
  opt.method = m;
  opt.rtol = rtol;
  opt.max_steps = 1000000;
  return opt;
}

// atol_rho at the vacuum floor (the mass then holds to ~1e-12, eulerian.hpp), atol_q at 1e-6 of
// the bed's momentum at 1 m/s: with eulerian.hpp's 1e-2 rho_vac (1 m/s) on q, the explicit steps
// resolve the vacuum front to 1e-14 of the bed and collapse (docs/bsr.md, "The 2D/3D Eulerian
// solver").
template <class Box>
void configure_tight(const Box& b, CvodeOptions& opt) {
  const double floor = b.grid().vacuum_density;
  configure(b, opt, floor, 1e6 * floor * 1.0 /* m/s */);
}

// A bed with lateral structure (a sloped, rippled top) and a smooth velocity field in every
// component, partly inside the base's support: the state of the right-hand-side tests.
template <class Box>
std::vector<double> structured_state(const Box& b, double bottom) {
  const CellGrid& g = b.cell_grid();
  const int z = g.dim - 1;
  const double w = g.extent(0);
  std::vector<double> y = column(
      b, bottom,
      [&](double x) { return 1.5 * kD + 0.3 * (x - 0.5 * w) + 0.2 * kD * std::sin(9.0 * x / w); },
      0.0);
  for (std::size_t c = 0; c < b.cells(); ++c) {
    const Vec x = g.center(c);
    const double rho = y[b.components() * c];
    for (int a = 0; a < g.dim; ++a)
      y[b.components() * c + 1 + a] =
          rho * 0.4 * std::sin(3.0 * x[0] / kD + 2.0 * x[z] / kD + a) * (a == z ? 1.0 : 0.5);
  }
  return y;
}

// The flux form conserves mass: sum_c (d rho_c/dt) V = -(outflow through the top), to round-off,
// and a cell with rho = 0 does not lose mass (positivity of the semi-discrete system): 2D with
// mirror and wall sides, 3D with periodic and wall sides.
TEST(GridEulerian, RightHandSideConservesMassAndPositivity) {
  const WallKernel wall = make_wall_kernel(steel());
  const core::HalfSine tap(30.0, 0.6 / (60.0 * std::numbers::pi));
  auto check = [&](EulerianBoxGrid g) {
    EulerianBox<Smooth> b(smooth(), wall, wall, g, kG);
    std::vector<double> y = structured_state(b, 0.4 * kD);
    std::vector<double> yd(b.size());
    ASSERT_EQ(b.rhs(TapFrame{&tap}(1e-4), y, yd), 0);
    const double v = b.cell_grid().cell_volume();
    double sum = 0.0, scale = 0.0, lowest = 0.0;
    for (std::size_t c = 0; c < b.cells(); ++c) {
      sum += yd[b.components() * c] * v;
      scale += std::abs(yd[b.components() * c]) * v;
      if (y[b.components() * c] == 0.0) lowest = std::min(lowest, yd[b.components() * c]);
    }
    const double residual = std::abs(sum + b.outflow_rate(y)) / scale;
    std::printf("  %dD: |dM/dt + outflow| / sum |d rho/dt| V = %.1e\n", g.dim, residual);
    EXPECT_GT(scale, 0.0);
    EXPECT_LE(residual, 1e-12);
    EXPECT_EQ(lowest, 0.0);
  };
  check(box(2, {16, 16, 1}, kD / 4, {{{L::mirror, L::wall}, {L::periodic, L::periodic}}}));
  check(box(3, {8, 9, 14}, kD / 3.5, {{{L::periodic, L::periodic}, {L::wall, L::wall}}}));
}

// A laterally uniform column in the base's support, struck (the grid accelerating with the base):
// the 2D/3D right-hand side (FFT kernel sum, fluxes per axis, the base per column) against the 1D
// Eulerian grid's with LateralSum (pair by pair): d rho/dt and d q_z/dt cell by cell, d q_x/dt
// (d q_y/dt) = 0, and the energies and the power per unit lateral area; then both integrated over
// the first 10 us of the strike (Adams for the box, banded BDF for the column; rtol 1e-12).
void expect_matches_1d(EulerianBoxGrid g) {
  const core::HalfSine tap(30.0, 0.6 / (60.0 * std::numbers::pi));  // v_peak = 0.6 m/s
  const WallKernel wall = make_wall_kernel(steel());
  EulerianBox<Smooth> b(smooth(), wall, std::nullopt, g, kG);
  const int z = g.dim - 1;
  const std::size_t nz = g.cells[z], nv = b.components();
  const double hz = g.spacing[z];
  std::vector<double> y = column(
      b, 0.4 * kD, [](double) { return 2.2 * kD; }, tap.velocity(0));
  for (std::size_t c = 0; c < b.cells(); ++c)  // a velocity profile: the tanh blend of the base
    y[nv * c + 1 + z] *= std::cos(3.0 * static_cast<double>(c % nz) / static_cast<double>(nz));
  EulerianGrid g1{
      nz,    static_cast<double>(nz) * hz, Reconstruction::first_order, g.vacuum_density,
      false, BaseTreatment::wall_kernel};
  const EulerianColumn<LateralSum<Smooth>> col(LateralSum<Smooth>(smooth(), b.cell_grid()), wall,
                                               g1, kG);
  std::vector<double> y1(col.size(), 0.0);
  for (std::size_t k = 0; k < nz; ++k) {
    y1[2 * k] = y[nv * k];
    y1[2 * k + 1] = y[nv * k + 1 + z];
  }
  const TapFrame frame{&tap};
  const double area = b.cell_grid().cell_volume() / hz * static_cast<double>(b.cells() / nz);
  auto compare = [&](const std::vector<double>& a, const std::vector<double>& a1, double& d_rho,
                     double& d_q, double& lateral) {
    double peak_rho = 0.0, peak_q = 0.0;
    for (std::size_t k = 0; k < nz; ++k) {
      peak_rho = std::max(peak_rho, std::abs(a1[2 * k]));
      peak_q = std::max(peak_q, std::abs(a1[2 * k + 1]));
    }
    d_rho = d_q = lateral = 0.0;
    for (std::size_t c = 0; c < b.cells(); ++c) {
      const std::size_t k = c % nz;
      d_rho = std::max(d_rho, std::abs(a[nv * c] - a1[2 * k]) / peak_rho);
      d_q = std::max(d_q, std::abs(a[nv * c + 1 + z] - a1[2 * k + 1]) / peak_q);
      for (int l = 0; l < z; ++l) lateral = std::max(lateral, std::abs(a[nv * c + 1 + l]) / peak_q);
    }
  };
  std::vector<double> yd(b.size()), yd1(col.size());
  const double t = 2e-5;
  ASSERT_EQ(b.rhs(frame(t), y, yd), 0);
  ASSERT_EQ(col.rhs(frame(t), y1, yd1), 0);
  double d_rho, d_q, lateral;
  compare(yd, yd1, d_rho, d_q, lateral);
  const double e2 = b.energies(frame(t), y).total(), e1 = col.energies(frame(t), y1).total();
  const double p2 = b.power(frame(t), y), p1 = col.power(frame(t), y1);
  std::printf(
      "  %dD (%s sides) rhs: d rho/dt %.1e, d q_z/dt %.1e, d q_lat/dt %.1e; E %.1e, W %.1e\n",
      g.dim, std::string(to_string(g.sides[0][0])).c_str(), d_rho, d_q, lateral,
      std::abs(e2 - area * e1) / std::abs(area * e1),
      std::abs(p2 - area * p1) / std::abs(area * p1));
  EXPECT_LE(std::max({d_rho, d_q, lateral}), 1e-10);
  EXPECT_LE(std::abs(e2 - area * e1), 1e-10 * std::abs(area * e1));
  EXPECT_LE(std::abs(p2 - area * p1), 1e-10 * std::abs(area * p1));
  if (g.dim == 3) return;  // the integrated comparison in 2D (seconds)

  const std::vector<double> out = times(1e-5, 5);
  std::vector<std::vector<double>> states;
  CvodeOptions opt = options(bsr::Method::adams, 1e-12);
  configure_tight(b, opt);
  integrate(b, frame, opt, 0.0, y, out,
            [&](double, const std::vector<double>& s) { states.push_back(s); });
  CvodeOptions o1 = options(bsr::Method::bdf_band, 1e-12);
  o1.atol_vector = col.absolute_tolerances(g.vacuum_density, 1e6 * g.vacuum_density);
  o1.constraints = col.constraints();
  o1.stop_at_output = true;
  o1.upper_band = o1.lower_band = col.band();
  Cvode cv(
      col.size(),
      [&](double tt, std::span<const double> yy, std::span<double> ydd) {
        return col.rhs(frame(tt), yy, ydd);
      },
      o1);
  cv.initialize(0.0, y1);
  double worst = 0.0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    cv.advance(out[i], y1);
    compare(states[i], y1, d_rho, d_q, lateral);
    worst = std::max({worst, d_rho, d_q});
  }
  std::printf("  %dD integrated over 10 us: fields within %.1e of the 1D run\n", g.dim, worst);
  EXPECT_LE(worst, 1e-8);
}

TEST(GridEulerian, LaterallyUniformStateReproducesTheOneDimensionalSolver) {
  const double h = kD / 4;
  expect_matches_1d(
      box(2, {8, 24, 1}, h, {{{L::periodic, L::periodic}, {L::periodic, L::periodic}}}));
  expect_matches_1d(box(2, {5, 24, 1}, h, {{{L::mirror, L::mirror}, {L::periodic, L::periodic}}}));
  expect_matches_1d(
      box(3, {8, 8, 24}, h, {{{L::periodic, L::periodic}, {L::periodic, L::periodic}}}));
}

// Eq. 20 on the semi-discrete system, base at rest: dE/dt along the right-hand side (central
// differences of energies() along ydot) against the power of the non-conservative forces
// (power()); the residual is what the discretisation does beyond Eq. 20 (the upwind fluxes, the
// base's packed-material means, the side walls' cell means) and must shrink under refinement.
double budget_residual(double h, double& scale) {
  const double width = 2.0 * kD;
  const std::size_t nx = static_cast<std::size_t>(std::lround(width / h));
  const std::size_t nz = static_cast<std::size_t>(std::lround(4.0 * kD / h));
  EulerianBox<Smooth> b(
      smooth(), make_wall_kernel(steel()), std::nullopt,
      box(2, {nx, nz, 1}, h, {{{L::periodic, L::periodic}, {L::periodic, L::periodic}}}), kG);
  std::vector<double> y = structured_state(b, 0.45 * kD);
  const GridFrame rest;
  std::vector<double> yd(b.size()), yp = y, ym = y;
  EXPECT_EQ(b.rhs(rest, y, yd), 0);
  double ymax = 0.0, ydmax = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i)
    ymax = std::max(ymax, std::abs(y[i])), ydmax = std::max(ydmax, std::abs(yd[i]));
  const double dt = 1e-7 * ymax / ydmax;
  for (std::size_t i = 0; i < y.size(); ++i) yp[i] += dt * yd[i], ym[i] -= dt * yd[i];
  const NodeEnergies ep = b.energies(rest, yp), em = b.energies(rest, ym);
  const double dedt = (ep.total() - em.total()) / (2.0 * dt);
  const double p = b.power(rest, y);
  // The scale: the energy exchanged, the rates of each part.
  scale = (std::abs(ep.kinetic - em.kinetic) + std::abs(ep.gravitational - em.gravitational) +
           std::abs(ep.interaction - em.interaction) + std::abs(ep.wall - em.wall)) /
              (2.0 * dt) +
          std::abs(p);
  return std::abs(dedt - p);
}

TEST(GridEulerian, EnergyBudgetResidualShrinksWithRefinement) {
  double p3 = 0.0, p6 = 0.0, p12 = 0.0;
  const double coarse = budget_residual(kD / 3, p3);
  const double mid = budget_residual(kD / 6, p6);
  const double fine = budget_residual(kD / 12, p12);
  std::printf(
      "  Eq. 20 residual |dE/dt - W| / (sum of |dE_part/dt| + |W|): %.3e (d/3), %.3e (d/6), "
      "%.3e (d/12)\n",
      coarse / p3, mid / p6, fine / p12);
  EXPECT_LT(fine / p12, mid / p6);
  EXPECT_LT(mid / p6, coarse / p3);
}

std::string refusal(const EulerianBoxGrid& g) {
  try {
    EulerianBox<Smooth> b(smooth(), make_wall_kernel(steel()), make_wall_kernel(steel()), g, kG);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(GridEulerian, BadGridsAreRefusedNamingTheKeyAndTheBound) {
  using S = std::array<std::array<L, 2>, 2>;
  const S periodic{{{L::periodic, L::periodic}, {L::periodic, L::periodic}}};
  // Too coarse for the kernel radius r = d (smooth): h = 0.6 d > r/2.
  std::string m = refusal(box(2, {8, 12, 1}, 0.6 * kD, periodic));
  EXPECT_NE(m.find("spacing[x]"), std::string::npos) << m;
  EXPECT_NE(m.find("r/2"), std::string::npos) << m;
  // A periodic box narrower than 2 r.
  m = refusal(box(3, {6, 8, 20}, kD / 4, periodic));
  EXPECT_NE(m.find("extent[x]"), std::string::npos) << m;
  EXPECT_NE(m.find("below 2 r"), std::string::npos) << m;
  EXPECT_EQ(m.find("extent[y]"), std::string::npos) << m;
  // Walls closer than r.
  m = refusal(box(2, {3, 20, 1}, kD / 4, {{{L::wall, L::wall}, {L::periodic, L::periodic}}}));
  EXPECT_NE(m.find("extent[x]"), std::string::npos) << m;
  EXPECT_NE(m.find("between walls is below r"), std::string::npos) << m;
  // A box lower than the kernel radius plus the base's support.
  m = refusal(box(2, {8, 5, 1}, kD / 4, periodic));
  EXPECT_NE(m.find("height"), std::string::npos) << m;
  EXPECT_NE(m.find("kernel radius r + the base's support"), std::string::npos) << m;
  // Periodic on one side only; a wall without a wall kernel.
  m = refusal(box(2, {8, 20, 1}, kD / 4, {{{L::periodic, L::wall}, {L::periodic, L::periodic}}}));
  EXPECT_NE(m.find("sides[x]: periodic on one side only"), std::string::npos) << m;
  EXPECT_THROW(
      EulerianBox<Smooth>(
          smooth(), make_wall_kernel(steel()), std::nullopt,
          box(2, {8, 20, 1}, kD / 4, {{{L::wall, L::wall}, {L::periodic, L::periodic}}}), kG),
      InputError);
  EXPECT_EQ(refusal(box(2, {8, 20, 1}, kD / 4, periodic)), "accepted");
}

}  // namespace
}  // namespace tapdecay::bsr::grid
