// The BSR kernels against independent references: finite differences of their potentials (and, for
// the density kernel, of the total energy sum m_i e(rho_bar_i)), Newton's third law, dissipation
// only, the normalisation of W and the exact lattice sum of a uniform lattice (Euler-Maclaurin),
// the DEM pair and base forces (dem::LinearSpringDashpot), quadratures of the long-wave moments and
// the pressure of a uniform lattice (virial), and the registry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "tapdecay/bsr/collisional.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/column1d.hpp"

namespace tapdecay::bsr {
namespace {

constexpr double kD = 0.005;

Material steel(double eps = 0.9, double eps_w = 0.8, double tc = 1e-5) {
  return {sphere_mass(kD, 7850.0), kD, eps, eps_w, tc};
}

// Composite 5-point Gauss-Legendre on [a, b] with n panels.
double integrate(const std::function<double(double)>& f, double a, double b, int n = 200) {
  static const double x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                              0.9061798459386640};
  static const double w[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                              0.4786286704993665, 0.2369268850561891};
  const double h = (b - a) / n;
  double sum = 0.0;
  for (int p = 0; p < n; ++p) {
    const double c = a + (p + 0.5) * h;
    for (int k = 0; k < 5; ++k) sum += w[k] * f(c + 0.5 * h * x[k]);
  }
  return 0.5 * h * sum;
}

// Nodes of a Lagrangian discretisation.
struct Nodes {
  std::vector<double> z, u, m;
};

Nodes random_nodes(std::mt19937_64& rng, int n, double spacing, double node_mass) {
  std::uniform_real_distribution<double> jitter(-0.3, 0.3), mass(0.7, 1.3), vel(-1.0, 1.0);
  Nodes x;
  for (int i = 0; i < n; ++i) {
    x.z.push_back((i + jitter(rng)) * spacing);
    x.u.push_back(vel(rng));
    x.m.push_back(node_mass * mass(rng));
  }
  return x;
}

std::vector<double> smoothed_density(const DensityAware& k, const Nodes& x) {
  std::vector<double> rho(x.z.size(), 0.0);
  for (std::size_t i = 0; i < x.z.size(); ++i)
    for (std::size_t j = 0; j < x.z.size(); ++j) rho[i] += x.m[j] * k.weight(x.z[i] - x.z[j]);
  return rho;
}

// rho_bar for the kernels that do not need it (ignored by them).
template <class K>
std::vector<double> densities(const K& k, const Nodes& x) {
  if constexpr (K::needs_smoothed_density) {
    return smoothed_density(k, x);
  } else {
    return std::vector<double>(x.z.size(), 0.0);
  }
}

template <class K>
K make(const Material& m, const KernelOverrides& o = {}) {
  return std::get<K>(make_kernel(K::name, m, o));
}

// ---------------------------------------------------------------------------------------------
// Conservative part = -d(potential)/ds.

template <class K>
void expect_force_is_minus_potential_gradient(const K& k) {
  const double r = k.capabilities().radius;
  const double h = 1e-7 * r;
  double scale = 0.0;
  for (int i = 1; i < 200; ++i)
    scale = std::max(scale, std::abs(k.theta_conservative(i * r / 200)));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pick(-1.2 * r, 1.2 * r);
  for (int t = 0; t < 2000; ++t) {
    const double s = pick(rng);
    // Stay clear of the kinks (s = 0 and |s| = r) by more than the difference step.
    if (std::abs(s) < 1e-4 * r || std::abs(std::abs(s) - r) < 1e-4 * r) continue;
    const double fd = -(k.pair_potential(s + h) - k.pair_potential(s - h)) / (2 * h);
    EXPECT_NEAR(k.theta_conservative(s), fd, 1e-6 * scale) << K::name << " s = " << s;
    EXPECT_DOUBLE_EQ(k.theta(s, 0.0, 0.0, 0.0), k.theta_conservative(s));
    const double w = pick(rng) / r;
    EXPECT_NEAR(k.theta(s, w, 0.0, 0.0), k.theta_conservative(s) + k.theta_viscous(s, w, 0.0, 0.0),
                1e-14 * scale);
  }
}

TEST(Kernels, PureBsrForceIsMinusPotentialGradient) {
  expect_force_is_minus_potential_gradient(make<PureBsr>(steel()));
}

TEST(Kernels, SmoothForceIsMinusPotentialGradient) {
  const Smooth k = make<Smooth>(steel());
  expect_force_is_minus_potential_gradient(k);
  // Its potential and force vanish continuously at the cut-off and the potential is >= 0.
  const double c = k.capabilities().radius;
  EXPECT_NEAR(k.pair_potential(c * (1 - 1e-9)), 0.0, 1e-12 * k.pair_potential(0.0));
  EXPECT_NEAR(k.theta_conservative(c * (1 - 1e-9)), 0.0, 1e-6 * k.amplitude() / kD);
  for (int i = 0; i <= 100; ++i) EXPECT_GE(k.pair_potential(i * c / 100), 0.0);
}

TEST(Kernels, WallForceIsMinusPotentialGradient) {
  const WallKernel k = make_wall_kernel(steel());
  const double hc = k.support();
  const double scale = k.theta_conservative(-hc);
  for (int i = 0; i < 400; ++i) {
    const double h = -hc + i * 2.5 * hc / 400;  // from an overlap of d down to beyond the support
    if (std::abs(h - hc) < 1e-4 * hc) continue;
    const double dh = 1e-7 * hc;
    const double fd = -(k.potential(h + dh) - k.potential(h - dh)) / (2 * dh);
    EXPECT_NEAR(k.theta_conservative(h), fd, 1e-6 * scale) << h;
    EXPECT_NEAR(k.theta(h, 0.3), k.theta_conservative(h) + k.theta_viscous(h, 0.3), 1e-14 * scale);
  }
  EXPECT_EQ(k.theta(hc, -1.0), 0.0);
}

// The SPH energy-consistency property: m_i F_i = -dE_pot/dz_i with E_pot = sum_i m_i e(rho_bar_i).
TEST(Kernels, DensityAwareForceIsMinusEnergyGradient) {
  const Material mat = steel();
  // A softer modulus keeps the energies O(1) in the differences; the identity holds for any K.
  const DensityAware k = make<DensityAware>(mat, {{"modulus", 1.0}});
  std::mt19937_64 rng(11);
  const double rho_c = close_packing_density(mat);
  const double spacing = 0.3 * kD;
  Nodes x = random_nodes(rng, 10, spacing, 1.8 * rho_c * spacing);
  auto energy = [&](const Nodes& y) {
    const auto rho = smoothed_density(k, y);
    double e = 0.0;
    for (std::size_t i = 0; i < y.z.size(); ++i) e += y.m[i] * k.internal_energy(rho[i]);
    return e;
  };
  const auto rho = smoothed_density(k, x);
  int above = 0, below = 0;
  for (double r : rho) (r > rho_c ? above : below)++;
  EXPECT_GE(above, 4);  // the configuration exercises both branches of P
  EXPECT_GE(below, 1);
  std::vector<double> force(x.z.size(), 0.0);
  double scale = 0.0, total = 0.0;
  for (std::size_t i = 0; i < x.z.size(); ++i) {
    for (std::size_t j = 0; j < x.z.size(); ++j)
      force[i] += x.m[i] * x.m[j] * k.theta_conservative(x.z[i] - x.z[j], rho[i], rho[j]);
    scale = std::max(scale, std::abs(force[i]));
    total += force[i];
  }
  ASSERT_GT(scale, 0.0);
  EXPECT_NEAR(total, 0.0, 1e-13 * scale);  // momentum
  const double h = 1e-7 * kD;
  for (std::size_t i = 0; i < x.z.size(); ++i) {
    Nodes up = x, down = x;
    up.z[i] += h;
    down.z[i] -= h;
    const double fd = -(energy(up) - energy(down)) / (2 * h);
    EXPECT_NEAR(force[i], fd, 1e-6 * scale) << "node " << i;
  }
}

TEST(Kernels, InternalEnergyIsTheIntegralOfPOverRhoSquared) {
  const Material mat = steel();
  const DensityAware k = make<DensityAware>(mat);
  const double rc = close_packing_density(mat);
  EXPECT_EQ(k.internal_energy(0.5 * rc), 0.0);
  EXPECT_EQ(k.internal_energy(rc), 0.0);
  EXPECT_EQ(k.pressure(rc), 0.0);
  // Both branches (series below x = rho/rho_c - 1 = 1e-2, closed form above); for smaller x the
  // references themselves lose digits to the rounding of rho/rho_c - 1.
  for (double x : {1e-4, 1e-3, 9.99e-3, 1.001e-2, 0.1, 0.5, 2.0}) {
    const double rho = rc * (1 + x);
    const double quad = integrate([&](double r) { return k.pressure(r) / (r * r); }, rc, rho, 50);
    EXPECT_NEAR(k.internal_energy(rho), quad, 1e-10 * quad) << x;
    const double dr = 1e-4 * rc * x;
    const double fd = (k.internal_energy(rho + dr) - k.internal_energy(rho - dr)) / (2 * dr);
    EXPECT_NEAR(fd, k.pressure_over_rho2(rho), 1e-6 * k.pressure_over_rho2(rho)) << x;
  }
}

// ---------------------------------------------------------------------------------------------
// Newton's third law and dissipation.

template <class K>
void expect_antisymmetric(const K& k) {
  std::mt19937_64 rng(3);
  const double r = k.capabilities().radius;
  const double rc = close_packing_density(steel());
  std::uniform_real_distribution<double> s_(-r, r), w_(-2.0, 2.0), rho_(0.5 * rc, 1.5 * rc),
      m_(0.1, 2.0);
  for (int t = 0; t < 2000; ++t) {
    const double s = s_(rng), w = w_(rng), ri = rho_(rng), rj = rho_(rng);
    const double mi = m_(rng) * 1e-4, mj = m_(rng) * 1e-4;
    const double fij = mi * mj * k.theta(s, w, ri, rj), fji = mj * mi * k.theta(-s, -w, rj, ri);
    EXPECT_NEAR(fij, -fji, 1e-14 * std::abs(fij)) << K::name;
    const double vij = mi * mj * k.theta_viscous(s, w, ri, rj);
    const double vji = mj * mi * k.theta_viscous(-s, -w, rj, ri);
    EXPECT_NEAR(vij, -vji, 1e-14 * std::abs(vij)) << K::name;
  }
}

TEST(Kernels, NewtonsThirdLaw) {
  expect_antisymmetric(make<PureBsr>(steel()));
  expect_antisymmetric(make<DensityAware>(steel()));
  expect_antisymmetric(make<DensityAware>(steel(), {{"viscosity_exponent", 0.0}}));
  expect_antisymmetric(make<DensityAware>(steel(), {{"compression_only", 1.0}}));
  expect_antisymmetric(make<Smooth>(steel()));
}

// sum_ij m_i m_j w_ij Theta_visc_ij <= 0 (each pair's term too), and it is twice the power
// sum_i m_i u_i F_visc_i of the viscous forces.
template <class K>
void expect_only_dissipates(const K& k, double spacing, double rho_factor) {
  std::mt19937_64 rng(5);
  const double rc = close_packing_density(steel());
  for (int trial = 0; trial < 20; ++trial) {
    Nodes x = random_nodes(rng, 12, spacing, rho_factor * rc * spacing);
    const auto rho = densities(k, x);
    double pairwise = 0.0, power = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < x.z.size(); ++i) {
      double f = 0.0;
      for (std::size_t j = 0; j < x.z.size(); ++j) {
        const double w = x.u[i] - x.u[j];
        const double t = x.m[i] * x.m[j] * w * k.theta_viscous(x.z[i] - x.z[j], w, rho[i], rho[j]);
        EXPECT_LE(t, 0.0);
        pairwise += t;
        scale += std::abs(t);
        f += x.m[j] * k.theta_viscous(x.z[i] - x.z[j], w, rho[i], rho[j]);
      }
      power += x.m[i] * x.u[i] * f;
    }
    EXPECT_LT(pairwise, 0.0) << K::name;  // strictly: the nodes are within reach of each other
    EXPECT_NEAR(power, 0.5 * pairwise, 1e-12 * scale) << K::name;
  }
}

TEST(Kernels, ViscousPartsOnlyDissipate) {
  expect_only_dissipates(make<PureBsr>(steel()), 0.3 * kD, 1.0);
  expect_only_dissipates(make<Smooth>(steel()), 0.3 * kD, 1.0);
  expect_only_dissipates(make<DensityAware>(steel()), 0.3 * kD, 1.3);
  expect_only_dissipates(make<DensityAware>(steel(), {{"viscosity_exponent", 0.0}}), 0.3 * kD, 0.5);
  expect_only_dissipates(make<DensityAware>(steel(), {{"compression_only", 1.0}}), 0.3 * kD, 0.5);
  const WallKernel wall = make_wall_kernel(steel());
  for (double w : {-3.0, -0.1, 0.0, 0.2, 5.0}) EXPECT_LE(w * wall.theta_viscous(0.1 * kD, w), 0.0);
}

TEST(Kernels, EnergyConservingWhenEpsIsOne) {
  const Material elastic = steel(1.0, 1.0);
  EXPECT_EQ(make<PureBsr>(elastic).theta_viscous(0.5 * kD, 1.0), 0.0);
  EXPECT_EQ(make<Smooth>(elastic).theta_viscous(0.1 * kD, 1.0), 0.0);
  const double rc = close_packing_density(elastic);
  EXPECT_EQ(make<DensityAware>(elastic).theta_viscous(0.1 * kD, 1.0, 2 * rc, 2 * rc), 0.0);
  EXPECT_EQ(make_wall_kernel(elastic).theta_viscous(0.1 * kD, 1.0), 0.0);
}

// ---------------------------------------------------------------------------------------------
// The smoothing weight.

TEST(Kernels, WeightIsNormalisedAndItsDerivativeIsConsistent) {
  const DensityAware k = make<DensityAware>(steel());
  const double r = k.parameters().radius;
  EXPECT_NEAR(integrate([&](double s) { return k.weight(s); }, -r, r), 1.0, 1e-10);
  EXPECT_NEAR(integrate([&](double s) { return -s * k.weight_derivative(s); }, -r, r), 1.0, 1e-10);
  EXPECT_EQ(k.weight(r), 0.0);
  EXPECT_EQ(k.weight(-1.5 * r), 0.0);
  for (int i = -99; i < 100; ++i) {
    const double s = i * r / 100;
    const double h = 1e-7 * r;
    const double fd = (k.weight(s + h) - k.weight(s - h)) / (2 * h);
    EXPECT_NEAR(k.weight_derivative(s), fd, 1e-6 * k.weight(0) / r) << s;
    EXPECT_LE(k.weight_derivative_over_s(s), 0.0);  // W decreases with |s|: needed for dissipation
  }
}

// For a uniform lattice of spacing h with r/h an integer, h sum_j W(j h) is the trapezoidal rule
// of integral W = 1; W is a quartic in |s| with W' = 0 at 0 and r, so Euler-Maclaurin terminates:
// h sum_j W(j h) = 1 + (h/r)^4/4 exactly. rho_bar = (m/h)(1 + (h/r)^4/4) -> m/h.
TEST(Kernels, SmoothedDensityOfAUniformLattice) {
  const DensityAware k = make<DensityAware>(steel());
  const double r = k.parameters().radius;
  const double m = 1e-4;
  for (int n : {2, 4, 10, 40, 200}) {
    const double h = r / n;
    double rho = 0.0;
    for (int j = -n; j <= n; ++j) rho += m * k.weight(j * h);
    EXPECT_NEAR(rho * h / m, 1.0 + 0.25 * std::pow(h / r, 4), 1e-13) << n;
  }
  // Any offset of the lattice: within the same (h/r)^4 accuracy.
  const double h = r / 40.3;
  for (double offset : {0.1, 0.37, 0.5}) {
    double rho = 0.0;
    for (int j = -50; j <= 50; ++j) rho += m * k.weight((j + offset) * h);
    EXPECT_NEAR(rho * h / m, 1.0, std::pow(h / r, 4)) << offset;
  }
}

// ---------------------------------------------------------------------------------------------
// The DEM.

TEST(Kernels, PureBsrReproducesTheDemPairForce) {
  const Material mat = steel();
  const double m = mat.mass;
  dem::LinearSpringDashpot law;
  law.pair = NormalContact::from_restitution(reduced_mass(m, m), mat.restitution, mat.contact_time);
  law.wall =
      NormalContact::from_restitution(wall_reduced_mass(m), mat.wall_restitution, mat.contact_time);
  const PureBsr k = make<PureBsr>(mat);
  const WallKernel wall = make_wall_kernel(mat);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> gap(0.55 * kD, 0.999 * kD), vel(-1.0, 1.0);
  const int n = 12;
  std::vector<double> z(n), v(n);
  z[0] = 0.5 * kD - 1e-4 * kD;
  for (int i = 0; i < n; ++i) {
    if (i > 0) z[i] = z[i - 1] + gap(rng);
    v[i] = vel(rng);
  }
  const double vb = 0.3;
  // DEM forces (column1d.cpp's sweep, with the header-only law).
  std::vector<double> dem(n, 0.0);
  dem[0] += dem::LinearSpringDashpot::force(law.wall, 0.5 * kD - z[0], v[0] - vb, false);
  double dem_elastic = 0.5 * law.wall.stiffness * std::pow(0.5 * kD - z[0], 2);
  for (int i = 0; i + 1 < n; ++i) {
    const double delta = kD - (z[i + 1] - z[i]);
    const double f = dem::LinearSpringDashpot::force(law.pair, delta, v[i + 1] - v[i], false);
    // Each pair force, exactly (to rounding of the division and product by m^2).
    EXPECT_DOUBLE_EQ(m * m * k.theta(z[i + 1] - z[i], v[i + 1] - v[i]), f);
    EXPECT_EQ(k.theta(z[i] - z[i + 1], v[i] - v[i + 1]),
              -k.theta(z[i + 1] - z[i], v[i + 1] - v[i]));
    dem[i + 1] += f;
    dem[i] -= f;
    dem_elastic += 0.5 * law.pair.stiffness * delta * delta;
  }
  // BSR: m_i (F_i + Theta_wall) with F_i = sum_j m_j Theta_ij over all nodes; the potential
  // 1/2 sum_{i != j} m_i m_j phi_ij (phi(0) = k d^2/(2 m^2) is a self-energy, not a contact).
  double bsr_elastic = m * wall.potential(z[0]);
  for (int i = 0; i < n; ++i) {
    double f = m * wall.theta(z[i], v[i] - vb);
    for (int j = 0; j < n; ++j) {
      f += m * m * k.theta(z[i] - z[j], v[i] - v[j]);
      if (j != i) bsr_elastic += 0.5 * m * m * k.pair_potential(z[i] - z[j]);
    }
    EXPECT_NEAR(f, dem[i], 1e-14 * (std::abs(dem[i]) + law.pair.stiffness * kD)) << i;
  }
  EXPECT_NEAR(bsr_elastic, dem_elastic, 1e-13 * dem_elastic);
  // The base: the DEM wall law, per unit mass.
  for (double h : {-0.2 * kD, 0.1 * kD, 0.4999 * kD}) {
    EXPECT_DOUBLE_EQ(m * wall.theta(h, -0.7),
                     dem::LinearSpringDashpot::force(law.wall, 0.5 * kD - h, -0.7, false));
  }
  // With eps_w = eps the base has twice the pair k and zeta (m_ij = m against m/2).
  EXPECT_DOUBLE_EQ(make_wall_kernel(steel(0.9, 0.9)).parameters().stiffness,
                   2.0 * k.parameters().stiffness);
  EXPECT_DOUBLE_EQ(make_wall_kernel(steel(0.9, 0.9)).parameters().damping,
                   2.0 * k.parameters().damping);
}

// ---------------------------------------------------------------------------------------------
// Long-wave limits (docs/bsr.md): p = (rho^2/2) integral s f(s) ds, mu = (rho^2/2) integral s^2
// c(s) ds, Theta_v = -c(s) w.

template <class K>
void expect_moments(const K& k) {
  const double r = k.capabilities().radius;
  auto f = [&](double s) { return s * k.theta_conservative(s); };
  auto c = [&](double s) { return -s * s * k.theta_viscous(s, 1.0); };
  const double m1 = integrate(f, -r, 0.0) + integrate(f, 0.0, r);
  const double m2 = integrate(c, -r, 0.0) + integrate(c, 0.0, r);
  EXPECT_NEAR(m1, k.conservative_moment(), 1e-12 * m1) << K::name;
  EXPECT_NEAR(m2, k.viscous_moment(), 1e-12 * m2) << K::name;
}

TEST(Kernels, LongWaveMomentsMatchTheClosedForms) {
  const Material mat = steel();
  const PureBsr a = make<PureBsr>(mat);
  const Smooth c = make<Smooth>(mat);
  expect_moments(a);
  expect_moments(c);
  // The closed forms themselves: k d^3/(3 m^2) and 2 zeta d^3/(3 m^2) with the pair k and zeta.
  const NormalContact pc = NormalContact::from_restitution(0.5 * mat.mass, 0.9, 1e-5);
  const double m2 = mat.mass * mat.mass, d3 = kD * kD * kD;
  EXPECT_NEAR(a.conservative_moment(), pc.stiffness * d3 / (3 * m2),
              1e-14 * a.conservative_moment());
  EXPECT_NEAR(a.viscous_moment(), 2 * pc.damping * d3 / (3 * m2), 1e-14 * a.viscous_moment());
  // smooth matches pure_bsr, also for another width and cut-off.
  expect_moments(make<Smooth>(mat, {{"width", 0.2 * kD}, {"cutoff", 4.0}}));
  EXPECT_NEAR(
      Smooth::moment_integral(3.0),
      integrate([](double t) { return t * t * (std::exp(-t * t / 2) - std::exp(-4.5)); }, 0.0, 3.0),
      1e-14);
  const double rho = 0.7 * close_packing_density(mat);
  EXPECT_DOUBLE_EQ(a.long_wave_pressure(rho), pc.stiffness * d3 * rho * rho / (6 * m2));
  EXPECT_DOUBLE_EQ(c.long_wave_pressure(rho), a.long_wave_pressure(rho));
  EXPECT_DOUBLE_EQ(c.long_wave_viscosity(rho), a.long_wave_viscosity(rho));
}

// The pressure of a uniform lattice (spacing h, node mass rho h) is the force across a plane, the
// virial sum_{j >= 1} j (rho h)^2 f(j h). For pure_bsr with d/h = n it is exactly
// (k d^3 rho^2/(6 m^2)) (1 - 1/n^2): zero for one node per particle (the DEM at contact), the gas
// pressure of the long-wave limit as the lattice is refined.
TEST(Kernels, LatticePressureTendsToTheLongWavePressure) {
  const Material mat = steel();
  const PureBsr a = make<PureBsr>(mat);
  const Smooth c = make<Smooth>(mat);
  const double rho = close_packing_density(mat);
  auto virial = [&](const auto& k, double h) {
    double p = 0.0;
    for (int j = 1; j * h < k.capabilities().radius; ++j)
      p += j * (rho * h) * (rho * h) * k.theta_conservative(j * h);
    return p;
  };
  for (int n : {1, 2, 5, 20, 100}) {
    EXPECT_NEAR(virial(a, kD / n), a.long_wave_pressure(rho) * (1.0 - 1.0 / (n * n)),
                1e-12 * a.long_wave_pressure(rho))
        << n;
  }
  // smooth: the lattice sum is a Riemann sum of integral_0 s f ds, error O(h^2) (f' != 0 at the
  // cut-off).
  const double e100 = virial(c, kD / 100) / c.long_wave_pressure(rho) - 1.0;
  const double e200 = virial(c, kD / 200) / c.long_wave_pressure(rho) - 1.0;
  EXPECT_LT(std::abs(e200), 1e-5);
  EXPECT_NEAR(e100 / e200, 4.0, 0.05);
  // density_aware: 2 P (rho/rho_bar)^2 h^2 sum_j j (-W'(j h)) -> P(rho_bar) (integral s W' = -1).
  const DensityAware b = make<DensityAware>(mat);
  const double r = b.parameters().radius;
  const int n = 400;
  const double h = r / n, rho_lattice = 1.01 * rho;
  double rho_bar = 0.0;
  for (int j = -n; j <= n; ++j) rho_bar += rho_lattice * h * b.weight(j * h);
  double p = 0.0;
  for (int j = 1; j < n; ++j) {
    p += j * (rho_lattice * h) * (rho_lattice * h) * b.theta_conservative(j * h, rho_bar, rho_bar);
  }
  EXPECT_NEAR(p, b.pressure(rho_bar), 1e-6 * b.pressure(rho_bar));
  EXPECT_DOUBLE_EQ(b.long_wave_pressure(rho_lattice), b.pressure(rho_lattice));
}

// ---------------------------------------------------------------------------------------------
// The registry.

TEST(Kernels, RegistryNamesAndCapabilities) {
  // collisional (Lagrangian grid only) and collisional_eulerian (Eulerian grid only) are
  // registered after the AnyKernel list, which they are not in.
  const std::vector<std::string_view> expected = {"pure_bsr", "density_aware", "smooth",
                                                  "collisional", "collisional_eulerian"};
  EXPECT_EQ(kernel_names(), expected);
  const Material mat = steel();
  EXPECT_FALSE(kernel_summary("collisional").empty());
  EXPECT_EQ(kernel_parameters("collisional", mat).size(), 8u);
  for (auto name : kernel_names()) {
    if (name == Collisional::name || name == "collisional_eulerian") continue;
    const AnyKernel k = make_kernel(name, mat);
    EXPECT_EQ(kernel_name(k), name);
    EXPECT_FALSE(kernel_summary(name).empty());
    EXPECT_FALSE(kernel_parameters(name, mat).empty());
  }
  // The flags docs/bsr.md states.
  const Capabilities a = capabilities(make_kernel("pure_bsr", mat));
  EXPECT_EQ(a.kind, KernelKind::pair);
  EXPECT_DOUBLE_EQ(a.radius, kD);
  EXPECT_FALSE(a.needs_smoothed_density);
  EXPECT_TRUE(a.translation_invariant);
  EXPECT_TRUE(a.dissipative);
  const Capabilities b = capabilities(make_kernel("density_aware", mat));
  EXPECT_EQ(b.kind, KernelKind::density);
  EXPECT_DOUBLE_EQ(b.radius, kD);
  EXPECT_TRUE(b.needs_smoothed_density);
  EXPECT_TRUE(b.translation_invariant);
  EXPECT_TRUE(b.dissipative);
  const Capabilities c = capabilities(make_kernel("smooth", mat));
  EXPECT_EQ(c.kind, KernelKind::pair);
  EXPECT_DOUBLE_EQ(c.radius, kD);  // 3 sigma = d
  EXPECT_FALSE(c.needs_smoothed_density);
  EXPECT_TRUE(c.translation_invariant);
  EXPECT_TRUE(c.dissipative);
  for (auto name : kernel_names()) {
    if (name == Collisional::name || name == "collisional_eulerian") continue;
    EXPECT_FALSE(capabilities(make_kernel(name, steel(1.0, 1.0))).dissipative) << name;
  }
  // Defaults from the material.
  const NormalContact pc = NormalContact::from_restitution(0.5 * mat.mass, 0.9, 1e-5);
  const auto pd = std::get<DensityAware>(make_kernel("density_aware", mat)).parameters();
  EXPECT_DOUBLE_EQ(pd.modulus, pc.stiffness * kD);
  EXPECT_DOUBLE_EQ(pd.viscosity, pc.damping * kD);
  EXPECT_DOUBLE_EQ(pd.close_packing_density, mat.mass / kD);
  // One node of mass m per particle is too heavy for r = d (m W(0) = 1.25 m/d > rho_c).
  EXPECT_DOUBLE_EQ(std::get<DensityAware>(make_kernel("density_aware", mat)).max_node_mass(),
                   0.8 * mat.mass);
  const auto ps = std::get<Smooth>(make_kernel("smooth", mat)).parameters();
  EXPECT_DOUBLE_EQ(ps.width, kD / 3);
  EXPECT_EQ(std::get<PureBsr>(make_kernel("pure_bsr", mat)).parameters().stiffness, pc.stiffness);
}

TEST(Kernels, RegistryOverridesAndErrors) {
  const Material mat = steel();
  const AnyKernel k = make_kernel("pure_bsr", mat, {{"stiffness", 1e6}, {"range", 0.004}});
  EXPECT_EQ(std::get<PureBsr>(k).parameters().stiffness, 1e6);
  EXPECT_EQ(capabilities(k).radius, 0.004);
  EXPECT_EQ(capabilities(make_kernel("density_aware", mat, {{"radius", 0.0123}})).radius, 0.0123);
  try {
    make_kernel("gaussian", mat);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("gaussian"), std::string::npos) << msg;
    for (auto name : kernel_names()) EXPECT_NE(msg.find(name), std::string::npos) << msg;
  }
  try {
    make_kernel("smooth", mat, {{"sigma", 1e-3}});
    FAIL() << "no throw";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("sigma"), std::string::npos) << msg;
    EXPECT_NE(msg.find("width"), std::string::npos) << msg;
  }
  EXPECT_THROW(make_kernel("density_aware", mat, {{"radius", -1.0}}), InputError);
  EXPECT_THROW(make_kernel("pure_bsr", mat, {{"damping", std::nan("")}}), InputError);
  EXPECT_THROW(make_wall_kernel(mat, {{"stiffnes", 1.0}}), InputError);
  EXPECT_EQ(make_wall_kernel(mat, {{"contact_distance", 0.0}}).support(), 0.0);
  // Every listed parameter can be overridden by its name.
  for (auto name : kernel_names()) {
    for (const auto& p : kernel_parameters(name, mat)) {
      // >= 0: flags such as compression_only default to 0.
      EXPECT_GE(p.default_value, 0.0) << name << "." << p.name;
      EXPECT_NO_THROW(find_kernel(name).validate(mat, {{std::string(p.name), p.default_value}}));
    }
  }
  EXPECT_EQ(wall_parameters(mat).size(), 4u);
}

}  // namespace
}  // namespace tapdecay::bsr

namespace tapdecay::bsr {
namespace {

TEST(Kernels, ParseOverridesFromTheCaseText) {
  EXPECT_TRUE(parse_overrides("", "bsr.kernel_parameters").empty());
  EXPECT_TRUE(parse_overrides("  ", "bsr.kernel_parameters").empty());
  const KernelOverrides o =
      parse_overrides(" viscosity_exponent = 0, modulus=1.5e3 ,radius= 0.0075", "k");
  ASSERT_EQ(o.size(), 3u);
  EXPECT_EQ(o.at("viscosity_exponent"), 0.0);
  EXPECT_EQ(o.at("modulus"), 1.5e3);
  EXPECT_EQ(o.at("radius"), 0.0075);
  for (const char* bad : {"modulus", "modulus = ", "= 3", "modulus = 1e3x", "modulus = nan",
                          "modulus = 1, modulus = 2", "modulus = inf"}) {
    try {
      parse_overrides(bad, "bsr.kernel_parameters");
      ADD_FAILURE() << "no throw for '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bsr.kernel_parameters"), std::string::npos) << bad;
    }
  }
}

}  // namespace
}  // namespace tapdecay::bsr
