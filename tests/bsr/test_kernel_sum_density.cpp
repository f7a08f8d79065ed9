// density_aware on 2D/3D grids by convolutions (include/tapdecay/bsr/grid/density_sum.hpp)
// against independent references: the FFT path against the direct stencil and the pair-by-pair
// sum (rho_bar and F both pair by pair), momentum conservation, the conservative force as the
// finite-difference gradient of E = sum_i m_i e(rho_bar_i) with rho_bar summed pair by pair at
// parcel positions, the normalisation of the Wendland weight, and the non-separable
// compression_only variant (refused by the FFT path, computed pair by pair).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "tapdecay/bsr/grid/density_sum.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::bsr::grid {
namespace {

constexpr double kD = 0.005;

// density_aware with parameters in the units of dimension D: rho_c = 0.8 m/d^D (so that part
// of a field around 0.85 m/d^D is compressed), K = k_n d^(2-D), mu = zeta_n d^(2-D).
DensityAware kernel(int dim, bool compression_only = false) {
  const Material mat{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
  const NormalContact c = pair_contact(mat);
  DensityAware::Parameters p = DensityAware::Parameters::from_material(mat);
  p.close_packing_density = 0.8 * mat.mass / std::pow(kD, dim);
  p.modulus = c.stiffness * std::pow(kD, 2 - dim);
  p.viscosity = c.damping * std::pow(kD, 2 - dim);
  p.compression_only = compression_only ? 1.0 : 0.0;
  return DensityAware(p);
}

struct RandomState {
  std::vector<double> rho;
  std::array<std::vector<double>, 3> u;
  RandomState(const CellGrid& g, unsigned seed, bool moving = true) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double rho_n = sphere_mass(kD, 7850.0) / std::pow(kD, g.dim);
    rho.resize(g.size());
    for (double& r : rho) r = uni(rng) < 0.15 ? 0.0 : rho_n * (0.6 + 0.8 * uni(rng));
    for (int a = 0; a < g.dim; ++a) {
      u[a].resize(g.size());
      for (double& v : u[a]) v = moving ? normal(rng) : 0.0;
    }
  }
  CellState state() const { return {rho, {u[0], u[1], u[2]}}; }
};

double relative_difference(const CellGrid& g, const VectorField& a, const VectorField& b) {
  double diff = 0.0, peak = 0.0;
  for (int c = 0; c < g.dim; ++c)
    for (std::size_t i = 0; i < g.size(); ++i) {
      diff = std::max(diff, std::abs(a[c][i] - b[c][i]));
      peak = std::max(peak, std::abs(b[c][i]));
    }
  return diff / peak;
}

constexpr Side P = Side::periodic, V = Side::vacuum, M = Side::mirror;
using Sides = std::array<std::array<Side, 2>, 3>;

TEST(KernelSumDensity, WendlandWeightIsNormalised) {
  // The midpoint sum of W over a fine lattice (error O(h^4), W being C2 with zero derivative at 0).
  for (int dim : {2, 3}) {
    const double r = kD, h = r / (dim == 2 ? 200.0 : 60.0);
    const WendlandC2 w(dim, r);
    const long n = static_cast<long>(r / h) + 1;
    double sum = 0.0;
    for (long i = -n; i <= n; ++i)
      for (long j = -n; j <= n; ++j)
        for (long k = (dim == 3 ? -n : 0); k <= (dim == 3 ? n : 0); ++k)
          sum += w.weight(
              {static_cast<double>(i) * h, static_cast<double>(j) * h, static_cast<double>(k) * h});
    EXPECT_NEAR(sum * std::pow(h, dim), 1.0, 1e-6) << dim << "D";
  }
}

void expect_fft_matches_direct(const CellGrid& g, unsigned seed) {
  DensityAwareSum sum(kernel(g.dim), g);
  const RandomState st(g, seed);
  VectorField fft, direct, pointwise;
  sum.forces(Method::fft, st.state(), fft);
  sum.forces(Method::direct, st.state(), direct);
  sum.forces_pointwise(st.state(), pointwise);
  EXPECT_LE(relative_difference(g, fft, direct), 1e-10) << g.dim << "D, seed " << seed;
  EXPECT_LE(relative_difference(g, fft, pointwise), 1e-10) << g.dim << "D, seed " << seed;
  // Some cells are compressed, some not: both branches of P are exercised.
  std::vector<double> rb;
  sum.smoothed_density(Method::fft, st.rho, rb);
  const double rho_c = sum.kernel().parameters().close_packing_density;
  const auto above = std::count_if(rb.begin(), rb.end(), [&](double v) { return v > rho_c; });
  const auto filled = std::count_if(st.rho.begin(), st.rho.end(), [](double v) { return v > 0; });
  EXPECT_GT(above, filled / 5);
  EXPECT_LT(above, filled);
}

TEST(KernelSumDensity, FftMatchesTheDirectSums) {
  expect_fft_matches_direct(slot_grid(20, 17, kD / 4, kD / 4.5, {P, P}, {M, V}), 1);
  expect_fft_matches_direct(slot_grid(20, 17, kD / 4, kD / 4.5, {M, M}, {V, V}), 2);
  expect_fft_matches_direct(
      box_grid({11, 12, 13}, {kD / 4, kD / 4, kD / 4.5}, {{{P, P}, {P, P}, {M, V}}}), 3);
  expect_fft_matches_direct(
      box_grid({11, 12, 13}, {kD / 4, kD / 4, kD / 4.5}, {{{M, M}, {V, V}, {M, M}}}), 4);
}

TEST(KernelSumDensity, ForcesConserveMomentum) {
  for (const CellGrid& g :
       {slot_grid(20, 17, kD / 4, kD / 4, {P, P}, {V, V}),
        box_grid({10, 10, 12}, {kD / 4, kD / 4, kD / 4}, {{{P, P}, {V, V}, {V, V}}})}) {
    DensityAwareSum sum(kernel(g.dim), g);
    const RandomState st(g, 5);
    VectorField f;
    sum.forces(Method::fft, st.state(), f);
    for (int a = 0; a < g.dim; ++a) {
      double total = 0.0, scale = 0.0;
      for (std::size_t i = 0; i < g.size(); ++i)
        total += st.rho[i] * f[a][i], scale += std::abs(st.rho[i] * f[a][i]);
      EXPECT_LE(std::abs(total), 1e-12 * scale) << g.dim << "D, component " << a;
    }
  }
}

// Copies and images of x (as in test_kernel_sum.cpp).
std::vector<Vec> copies(const CellGrid& g, const Vec& x) {
  std::vector<Vec> out{x};
  for (int a = 0; a < g.dim; ++a) {
    const std::size_t n = out.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (g.periodic(a)) {
        Vec p = out[i], q = out[i];
        p[a] += g.extent(a), q[a] -= g.extent(a);
        out.push_back(p), out.push_back(q);
        continue;
      }
      for (int side : {0, 1})
        if (g.sides[a][side] == Side::mirror) {
          Vec p = out[i];
          p[a] = 2.0 * (g.origin[a] + side * g.extent(a)) - p[a];
          out.push_back(p);
        }
    }
  }
  return out;
}

// E = sum_i m_i e(rho_bar_i), rho_bar_i = sum_j m_j W(x_i - x_j') summed at parcel positions.
double energy(const DensityAwareSum& sum, const CellGrid& g, const std::vector<Vec>& x,
              const std::vector<double>& m) {
  std::vector<std::vector<Vec>> images(x.size());
  for (std::size_t j = 0; j < x.size(); ++j)
    if (m[j] != 0.0) images[j] = copies(g, x[j]);
  double e = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (m[i] == 0.0) continue;
    double rb = 0.0;
    for (std::size_t j = 0; j < x.size(); ++j)
      for (const Vec& y : images[j])
        rb += m[j] * sum.weight().weight({x[i][0] - y[0], x[i][1] - y[1], x[i][2] - y[2]});
    e += m[i] * sum.kernel().internal_energy(rb);
  }
  return e;
}

void expect_force_is_energy_gradient(const CellGrid& g) {
  DensityAwareSum sum(kernel(g.dim), g);
  const RandomState st(g, 8, false);  // u = 0: F = F_c
  VectorField f;
  sum.forces(Method::fft, st.state(), f);
  std::vector<Vec> x(g.size());
  std::vector<double> m(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) x[i] = g.center(i), m[i] = st.rho[i] * g.cell_volume();
  const double e = energy(sum, g, x, m);
  EXPECT_GT(e, 0.0);  // some material is compressed
  EXPECT_NEAR(sum.energy(Method::fft, st.rho), e, 1e-11 * e);
  double worst = 0.0, peak = 0.0;
  for (int a = 0; a < g.dim; ++a)
    for (std::size_t i = 0; i < g.size(); ++i) peak = std::max(peak, std::abs(m[i] * f[a][i]));
  for (std::size_t k : {std::size_t{1}, g.size() / 3, g.size() / 2 + 1, g.size() - 2}) {
    if (m[k] == 0.0) continue;
    for (int a = 0; a < g.dim; ++a) {
      const double h = 1e-6 * g.spacing[a];
      std::vector<Vec> xp = x, xm = x;
      xp[k][a] += h, xm[k][a] -= h;
      const double grad = (energy(sum, g, xp, m) - energy(sum, g, xm, m)) / (2.0 * h);
      worst = std::max(worst, std::abs(m[k] * f[a][k] + grad));
    }
  }
  EXPECT_LE(worst, 1e-6 * peak) << g.dim << "D";
}

TEST(KernelSumDensity, ConservativeForceIsTheGradientOfTheDiscreteEnergy) {
  expect_force_is_energy_gradient(slot_grid(10, 12, kD / 3, kD / 3, {M, M}, {M, V}));
  expect_force_is_energy_gradient(slot_grid(10, 12, kD / 3, kD / 3.5, {P, P}, {V, V}));
  expect_force_is_energy_gradient(
      box_grid({6, 7, 8}, {kD / 3, kD / 3, kD / 3}, {{{P, P}, {M, V}, {M, V}}}));
}

TEST(KernelSumDensity, CompressionOnlyViscosityIsComputedPairByPair) {
  const CellGrid g = slot_grid(16, 16, kD / 4, kD / 4, {P, P}, {V, V});
  DensityAwareSum sum(kernel(2, true), g);
  DensityAwareSum full(kernel(2, false), g);
  const RandomState st(g, 6);
  VectorField f, ff;
  EXPECT_THROW(sum.forces(Method::fft, st.state(), f), std::invalid_argument);
  sum.forces_pointwise(st.state(), f);
  full.forces_pointwise(st.state(), ff);
  // Momentum is still conserved, and the dashpot is switched off for some pairs.
  for (int a = 0; a < 2; ++a) {
    double total = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i)
      total += st.rho[i] * f[a][i], scale += std::abs(st.rho[i] * f[a][i]);
    EXPECT_LE(std::abs(total), 1e-12 * scale);
  }
  EXPECT_GT(relative_difference(g, f, ff), 1e-3);
}

}  // namespace
}  // namespace tapdecay::bsr::grid
