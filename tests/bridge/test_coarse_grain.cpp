// Coarse-graining (src/bridge/coarse_grain.cpp) against independent references: the kernels'
// formulas typed here and integrated by this file's own quadrature, the particles' totals (mass,
// momentum, kinetic energy) summed directly, exact symmetries (translation, Galilean boosts), and
// the derived bound of the FFT path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "tapdecay/bridge/coarse_grain.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bridge {
namespace {

constexpr double kPi = std::numbers::pi;

// Reference kernels, written from their definitions (Weinhart et al. 2012; Lucy 1977), with
// normalisations from the closed-form radial integrals.
double ref_gaussian(int dim, double w, double r) {
  if (r >= 3 * w) return 0.0;
  const double e = std::erf(3 / std::sqrt(2.0)), t = std::exp(-4.5);
  const double norm = dim == 1 ? std::sqrt(2 * kPi) * w * e
                      : dim == 2
                          ? 2 * kPi * w * w * (1 - t)
                          : std::pow(2 * kPi, 1.5) * w * w * w * (e - std::sqrt(2 / kPi) * 3 * t);
  return std::exp(-r * r / (2 * w * w)) / norm;
}
double ref_lucy(int dim, double c, double r) {
  if (r >= c) return 0.0;
  const double u = r / c;
  const double norm = dim == 1   ? 5 / (4 * c)
                      : dim == 2 ? 5 / (kPi * c * c)
                                 : 105 / (16 * kPi * c * c * c);
  return norm * (1 + 3 * u) * std::pow(1 - u, 3);
}

// Composite Simpson on [a, b] with n (even) intervals.
template <class F>
double simpson(F f, double a, double b, int n = 4000) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += f(a + i * h) * (i % 2 ? 4 : 2);
  return s * h / 3;
}

// Integral over R^D of a radial function: S_D r^(D-1) f(r) dr.
template <class F>
double radial_integral(int dim, F f, double rmax) {
  const double sd = dim == 1 ? 2.0 : dim == 2 ? 2 * kPi : 4 * kPi;
  // Stop just inside the support: the truncated Gaussian jumps to 0 at its cutoff.
  return simpson([&](double r) { return sd * std::pow(r, dim - 1) * f(r); }, 0.0,
                 rmax * (1 - 1e-15), 20000);
}

Particles random_particles(int dim, int n, double lo, double hi, unsigned seed,
                           double vmean = 0.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(lo, hi), um(0.5, 2.0);
  std::normal_distribution<double> nv(0.0, 1.0);
  Particles p;
  p.dim = dim;
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < dim; ++a) {
      p.x.push_back(ux(rng));
      p.v.push_back(vmean + nv(rng));
    }
    p.m.push_back(um(rng));
  }
  return p;
}

std::vector<double> uniform_edges(double lo, double h, int n) {
  std::vector<double> e;
  for (int i = 0; i <= n; ++i) e.push_back(lo + i * h);
  return e;
}

// --- Kernels ---

TEST(Kernel, MatchesTheDefinitionAndIsNormalised) {
  for (int dim = 1; dim <= 3; ++dim) {
    const double w = 0.7;
    const Kernel g(KernelShape::gaussian, dim, w), l(KernelShape::lucy, dim, w);
    EXPECT_DOUBLE_EQ(g.cutoff(), 3 * w);
    for (double r : {0.0, 0.3, 1.1, 2.09, 2.5}) {
      EXPECT_NEAR(g(r), ref_gaussian(dim, w, r), 1e-14 * ref_gaussian(dim, w, 0))
          << dim << " " << r;
      EXPECT_NEAR(l(r), ref_lucy(dim, l.cutoff(), r), 1e-14 * ref_lucy(dim, l.cutoff(), 0));
    }
    EXPECT_NEAR(radial_integral(
                    dim, [&](double r) { return g(r); }, g.cutoff()),
                1.0, 1e-8)
        << dim;
    EXPECT_NEAR(radial_integral(
                    dim, [&](double r) { return l(r); }, l.cutoff()),
                1.0, 1e-12)
        << dim;
    // The Lucy cutoff makes each coordinate's standard deviation w: <x_a^2> = <r^2>/D.
    const double var = radial_integral(
                           dim, [&](double r) { return r * r * l(r); }, l.cutoff()) /
                       dim;
    EXPECT_NEAR(var, w * w, 1e-10) << dim;
  }
}

TEST(Kernel, MarginalIsTheIntegralOverTheOtherCoordinates) {
  const double w = 0.5;
  for (KernelShape s : {KernelShape::gaussian, KernelShape::lucy}) {
    for (int dim = 2; dim <= 3; ++dim) {
      const Kernel k(s, dim, w);
      const double c = k.cutoff();
      for (double z : {0.0, 0.2, 0.77, 1.3}) {
        if (z >= c) continue;
        const double rho = std::sqrt(c * c - z * z) * (1 - 1e-15);  // inside the support
        // Lateral integral by this file's quadrature: a line (2D) or a disc (3D).
        const double ref =
            dim == 2 ? 2 * simpson([&](double x) { return k(std::sqrt(z * z + x * x)); }, 0, rho)
                     : simpson([&](double q) { return 2 * kPi * q * k(std::sqrt(z * z + q * q)); },
                               0, rho);
        EXPECT_NEAR(k.marginal(z), ref, 1e-7 * k.marginal(0)) << dim << " " << z;
      }
      // Its CDF: 0 and 1 exactly at the ends, the integral of the marginal in between.
      EXPECT_EQ(k.marginal_cdf(-c), 0.0);
      EXPECT_EQ(k.marginal_cdf(c), 1.0);
      for (double z : {-0.9, -0.1, 0.0, 0.4, 1.2}) {
        // s = -c + u^2 removes the square-root behaviour of the 2D marginal at -c.
        const double ref = simpson([&](double u) { return 2 * u * k.marginal(-c + u * u); }, 0.0,
                                   std::sqrt(z + c));
        EXPECT_NEAR(k.marginal_cdf(z), ref, 1e-8) << dim << " " << z;
      }
    }
  }
}

// --- A single particle gives back the kernel ---

TEST(SingleParticle, ProfileCellsAreCellAveragesOfTheKernel) {
  const double w = 0.4, h = 0.13, z0 = 1.2345;
  Particles p{1, {z0}, {0.7}, {2.0}};
  const auto edges = uniform_edges(-0.5, h, 40);
  for (KernelShape s : {KernelShape::gaussian, KernelShape::lucy}) {
    const Kernel k(s, 1, w);
    const Fields f = profile_cells(p, k, edges);
    for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
      auto phi = [&](double z) {
        const double r = std::abs(z - z0);
        return s == KernelShape::gaussian ? ref_gaussian(1, w, r) : ref_lucy(1, k.cutoff(), r);
      };
      // Cell average of the reference kernel; the Gaussian's jump at 3w is split off exactly.
      double a = edges[i], b = edges[i + 1], avg = 0.0;
      const double lo = std::max(a, z0 - k.cutoff()), hi = std::min(b, z0 + k.cutoff());
      // (1e-13 inside the support's ends, where the truncated Gaussian jumps)
      if (hi > lo) avg = simpson(phi, lo + 1e-13, hi - 1e-13, 2000) / h;
      EXPECT_NEAR(f.density[i], 2.0 * avg, 1e-10) << i;
      EXPECT_NEAR(f.momentum[i], 1.4 * avg, 1e-10);
      if (f.density[i] >= f.density_floor) {
        EXPECT_NEAR(f.velocity[i], 0.7, 1e-12);
        EXPECT_NEAR(f.granular_temperature[i], 0.0, 1e-12);  // one particle has no spread
      } else {
        EXPECT_EQ(f.velocity[i], 0.0);
      }
    }
  }
}

TEST(SingleParticle, GridGivesTheKernelAtEveryNode) {
  for (int dim = 1; dim <= 3; ++dim) {
    const double w = 0.3;
    const Kernel k(KernelShape::lucy, dim, w);
    Particles p;
    p.dim = dim;
    p.m = {1.5};
    for (int a = 0; a < dim; ++a) p.x.push_back(0.517 + 0.1 * a), p.v.push_back(a - 1.0);
    UniformGrid g;
    g.dim = dim;
    for (int a = 0; a < dim; ++a) g.origin[a] = -0.6, g.spacing[a] = 0.11, g.count[a] = 21;
    const Fields f = grid_fields(p, k, g);
    double max_err = 0.0;
    for (std::size_t n = 0; n < g.size(); ++n) {
      const auto x = g.node(n);
      double r2 = 0;
      for (int a = 0; a < dim; ++a) r2 += (x[a] - p.x[a]) * (x[a] - p.x[a]);
      max_err = std::max(max_err,
                         std::abs(f.density[n] - 1.5 * ref_lucy(dim, k.cutoff(), std::sqrt(r2))));
    }
    EXPECT_LT(max_err, 1e-13 * ref_lucy(dim, k.cutoff(), 0)) << dim;
  }
}

// --- Conservation ---

struct Totals {
  double mass = 0, momentum = 0, energy = 0;
};
Totals totals(const Particles& p) {
  Totals t;
  const int d = p.dim;
  for (std::size_t i = 0; i < p.size(); ++i) {
    t.mass += p.m[i];
    t.momentum += p.m[i] * p.v[i * d + d - 1];
    for (int a = 0; a < d; ++a) t.energy += 0.5 * p.m[i] * p.v[i * d + a] * p.v[i * d + a];
  }
  return t;
}

TEST(Conservation, ProfilesIntegrateToTheTotalsToRoundOff) {
  for (KernelShape s : {KernelShape::gaussian, KernelShape::lucy}) {
    for (int dim = 1; dim <= 3; ++dim) {
      const Particles p = random_particles(dim, 300, 0.0, 3.0, 7 + dim, 0.3);
      const Totals t = totals(p);
      const Kernel k(s, dim, 0.21);
      for (Boundary b : {Boundary::none, Boundary::mirror_base}) {
        CgOptions o;
        o.boundary = b;
        o.base = 0.0;  // particles reach down to it: the kernel crosses the base
        o.lateral_area = dim == 1 ? 1.0 : 2.5;
        // Non-uniform cells covering every support.
        std::vector<double> edges{-1.0};
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> dh(0.02, 0.2);
        while (edges.back() < 4.0) edges.push_back(edges.back() + dh(rng));
        const Fields f = profile_cells(p, k, edges, o);
        double m = 0, j = 0, e = 0, jmag = 0;
        for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
          const double dv = (edges[i + 1] - edges[i]) * o.lateral_area;
          m += f.density[i] * dv;
          j += f.momentum[i * dim + dim - 1] * dv;
          jmag += std::abs(f.momentum[i * dim + dim - 1]) * dv;
          for (int a = 0; a < dim; ++a)
            e += 0.5 *
                 (f.density[i] * f.velocity[i * dim + a] * f.velocity[i * dim + a] +
                  f.kinetic_stress[(i * dim + a) * dim + a]) *
                 dv;
        }
        EXPECT_NEAR(m, t.mass, 1e-13 * t.mass) << dim << " " << boundary_name(b);
        EXPECT_NEAR(j, t.momentum, 1e-13 * jmag) << dim << " " << boundary_name(b);
        // Kinetic energy = mean flow + thermal: an identity of the cell averages (V = 0 and
        // sigma = sum m v v phi in empty cells), so it holds for any width.
        EXPECT_NEAR(e, t.energy, 1e-12 * t.energy) << dim << " " << boundary_name(b);
      }
    }
  }
}

TEST(Conservation, GridPointsResolvedWidthKineticEnergy) {
  // Point values on a grid resolving the kernel (h = w/4): the quadrature of the fields then
  // returns the particle totals to the quadrature's accuracy. Lucy is C^2 with a compact
  // support; the trapezoidal rule on it is measured at < 1e-6 relative here.
  const int dim = 3;
  const double w = 0.2;
  const Kernel k(KernelShape::lucy, dim, w);
  const Particles p = random_particles(dim, 60, 1.0, 2.0, 11, 0.5);
  const Totals t = totals(p);
  UniformGrid g;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) g.origin[a] = 0.0, g.spacing[a] = w / 4, g.count[a] = 61;
  const Fields f = grid_fields(p, k, g);
  const double dv = std::pow(w / 4, 3);
  double m = 0, e = 0;
  for (std::size_t n = 0; n < g.size(); ++n) {
    m += f.density[n] * dv;
    for (int a = 0; a < dim; ++a)
      e += 0.5 *
           (f.density[n] * f.velocity[n * dim + a] * f.velocity[n * dim + a] +
            f.kinetic_stress[(n * dim + a) * dim + a]) *
           dv;
  }
  EXPECT_NEAR(m, t.mass, 1e-6 * t.mass);
  EXPECT_NEAR(e, t.energy, 1e-6 * t.energy);
}

TEST(Conservation, EmptyRegionsAreZeroNotNaN) {
  Particles p{1, {0.0}, {3.0}, {1.0}};
  const Kernel k(KernelShape::gaussian, 1, 0.1);
  const auto edges = uniform_edges(-1.0, 0.05, 40);
  const Fields f = profile_cells(p, k, edges);
  for (std::size_t i = 0; i < f.points; ++i) {
    EXPECT_TRUE(std::isfinite(f.velocity[i]) && std::isfinite(f.granular_temperature[i]));
    if (edges[i + 1] < -0.3 || edges[i] > 0.3) {
      EXPECT_EQ(f.density[i], 0.0);
      EXPECT_EQ(f.velocity[i], 0.0);
      EXPECT_EQ(f.granular_temperature[i], 0.0);
    }
  }
  const Fields none = profile_cells(Particles{1, {}, {}, {}}, k, edges);
  for (double x : none.density) EXPECT_EQ(x, 0.0);
}

// --- Temperature and the lateral average ---

TEST(Temperature, TwoCoincidentParticlesGiveTheRelativeVelocityVariance) {
  // Two particles at one place, masses m1, m2, velocities u1, u2 (per axis): V is the mass-weighted
  // mean and sigma/rho = m1 m2 (u1 - u2)^2 / (m1 + m2)^2, wherever the kernel reaches.
  for (int dim = 1; dim <= 3; ++dim) {
    const double m1 = 1.0, m2 = 3.0;
    Particles p;
    p.dim = dim;
    p.m = {m1, m2};
    std::vector<double> u1, u2;
    for (int a = 0; a < dim; ++a) u1.push_back(1.0 + a), u2.push_back(-2.0 + 0.5 * a);
    for (int a = 0; a < dim; ++a) p.x.push_back(0.5);
    for (int a = 0; a < dim; ++a) p.x.push_back(0.5);
    p.v = u1;
    p.v.insert(p.v.end(), u2.begin(), u2.end());
    const Kernel k(KernelShape::lucy, dim, 0.1);
    UniformGrid g;
    g.dim = dim;
    for (int a = 0; a < dim; ++a) g.origin[a] = 0.3, g.spacing[a] = 0.05, g.count[a] = 9;
    const Fields f = grid_fields(p, k, g);
    double t_ref = 0;
    for (int a = 0; a < dim; ++a)
      t_ref += m1 * m2 * (u1[a] - u2[a]) * (u1[a] - u2[a]) / ((m1 + m2) * (m1 + m2));
    t_ref /= dim;
    for (std::size_t n = 0; n < g.size(); ++n) {
      if (f.density[n] < f.density_floor) continue;
      EXPECT_NEAR(f.granular_temperature[n], t_ref, 1e-12 * t_ref) << dim;
      for (int a = 0; a < dim; ++a)
        EXPECT_NEAR(f.velocity[n * dim + a], (m1 * u1[a] + m2 * u2[a]) / (m1 + m2), 1e-13);
    }
  }
}

TEST(LateralAverage, ProfileIsTheLateralMeanOfTheFullField) {
  // 3D: the z-profile (marginal kernel, lateral area A) against the full grid's point values
  // averaged over a lateral box that contains every kernel, by the midpoint rule on a resolving
  // grid (h = w/5; Lucy is C^2: measured 1.2e-7 of the peak).
  const int dim = 3;
  const double w = 0.1, h = w / 5, side = 1.2;
  const Kernel k(KernelShape::lucy, dim, w);
  Particles p = random_particles(dim, 40, 0.4, 0.8, 41, 0.2);
  UniformGrid g;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) g.origin[a] = h / 2, g.spacing[a] = h;
  g.count = {static_cast<std::size_t>(side / h), static_cast<std::size_t>(side / h), 60};
  const Fields f = grid_fields(p, k, g);
  std::vector<double> z;
  for (std::size_t i = 0; i < g.count[2]; ++i)
    z.push_back(g.origin[2] + static_cast<double>(i) * h);
  CgOptions o;
  o.lateral_area = side * side;
  const Fields prof = profile_points(p, k, z, o);
  double peak = 0, err = 0;
  for (std::size_t iz = 0; iz < z.size(); ++iz) {
    double mean = 0;
    for (std::size_t ix = 0; ix < g.count[0]; ++ix)
      for (std::size_t iy = 0; iy < g.count[1]; ++iy)
        mean += f.density[(ix * g.count[1] + iy) * g.count[2] + iz] * h * h;
    mean /= o.lateral_area;
    peak = std::max(peak, prof.density[iz]);
    err = std::max(err, std::abs(mean - prof.density[iz]));
  }
  std::printf("lateral mean of the 3D field vs the marginal profile: max error %.2e of the peak\n",
              err / peak);
  EXPECT_LT(err, 1e-6 * peak);
}

// --- Symmetries ---

TEST(Symmetry, TranslationAndGalileanInvariance) {
  const int dim = 2;
  const Kernel k(KernelShape::gaussian, dim, 0.15);
  const Particles p = random_particles(dim, 200, 0.0, 1.0, 5);
  CgOptions o;
  o.boundary = Boundary::mirror_base;
  o.base = 0.0;
  UniformGrid g;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) g.origin[a] = -0.2, g.spacing[a] = 0.05, g.count[a] = 29;
  const Fields f = grid_fields(p, k, g, o);
  const std::vector<double> e = uniform_edges(-0.3, 0.07, 22);
  const Fields pc = profile_cells(p, k, e, o);

  // Shift particles, grid and base together by s (per axis).
  const double s[2] = {0.731, -2.113};
  Particles q = p;
  for (std::size_t i = 0; i < q.size(); ++i)
    for (int a = 0; a < dim; ++a) q.x[i * dim + a] += s[a];
  UniformGrid gq = g;
  for (int a = 0; a < dim; ++a) gq.origin[a] += s[a];
  CgOptions oq = o;
  oq.base += s[1];
  const Fields fq = grid_fields(q, k, gq, oq);
  std::vector<double> eq = e;
  for (double& x : eq) x += s[1];
  const Fields pq = profile_cells(q, k, eq, oq);
  auto close = [](const std::vector<double>& a, const std::vector<double>& b, double tol) {
    double scale = 0, err = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      scale = std::max(scale, std::abs(a[i])), err = std::max(err, std::abs(a[i] - b[i]));
    return err <= tol * scale;
  };
  EXPECT_TRUE(close(f.density, fq.density, 1e-10));
  EXPECT_TRUE(close(f.kinetic_stress, fq.kinetic_stress, 1e-10));
  EXPECT_TRUE(close(pc.density, pq.density, 1e-10));
  EXPECT_TRUE(close(pc.kinetic_stress, pq.kinetic_stress, 1e-10));

  // Boost every velocity by U: rho, sigma, T unchanged; j -> j + rho U; V -> V + U where filled.
  const double U[2] = {4.0, -7.5};
  Particles b = p;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (int a = 0; a < dim; ++a) b.v[i * dim + a] += U[a];
  const Fields fb = grid_fields(b, k, g, o);
  EXPECT_TRUE(close(f.density, fb.density, 0.0));
  EXPECT_TRUE(close(f.kinetic_stress, fb.kinetic_stress, 1e-12));
  EXPECT_TRUE(close(f.granular_temperature, fb.granular_temperature, 1e-12));
  std::vector<double> j_expected = f.momentum, v_expected = f.velocity;
  for (std::size_t n = 0; n < f.points; ++n)
    for (int a = 0; a < dim; ++a) {
      j_expected[n * dim + a] += f.density[n] * U[a];
      if (f.density[n] >= f.density_floor) v_expected[n * dim + a] += U[a];
    }
  EXPECT_TRUE(close(j_expected, fb.momentum, 1e-13));
  EXPECT_TRUE(close(v_expected, fb.velocity, 1e-13));
}

// --- The FFT path against the direct sum, within its derived bound ---

struct FftCase {
  int dim;
  KernelShape shape;
  double h_over_w;
};

TEST(Fft, ErrorAgainstTheDirectSumIsWithinTheBound) {
  for (FftCase fc : {FftCase{1, KernelShape::lucy, 0.25}, FftCase{1, KernelShape::gaussian, 0.1},
                     FftCase{2, KernelShape::lucy, 0.25}, FftCase{2, KernelShape::gaussian, 0.25},
                     FftCase{3, KernelShape::lucy, 0.5}, FftCase{3, KernelShape::gaussian, 0.5}}) {
    const int dim = fc.dim;
    const double w = 0.1;
    const Kernel k(fc.shape, dim, w);
    const int n_part = dim == 3 ? 3000 : 2000;
    const Particles p = random_particles(dim, n_part, 0.0, 1.0, 17 + dim, 2.0);
    UniformGrid g;
    g.dim = dim;
    const double h = fc.h_over_w * w;
    for (int a = 0; a < dim; ++a) {
      g.origin[a] = -0.1;
      g.spacing[a] = h;
      g.count[a] = static_cast<std::size_t>(1.2 / h) + 1;
    }
    CgOptions o;
    o.boundary = Boundary::mirror_base;
    o.base = 0.0;
    const Fields direct = grid_fields(p, k, g, o), fft = grid_fields_fft(p, k, g, o);
    // Bound at node k: the sources (particles and images) whose cloud-in-cell nodes can reach
    // it, i.e. within c + cell diagonal, each contributing its mass (|momentum|) times
    // fft_error_bound; plus FFT round-off, 1e-13 of the sum of absolute contributions.
    const double eps = fft_error_bound(k, g);
    const double reach = k.cutoff() + std::sqrt(dim * h * h);
    std::vector<double> src_x, src_m, src_p;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int image = 0; image < 2; ++image) {
        for (int a = 0; a < dim; ++a) {
          const double x = p.x[i * dim + a];
          src_x.push_back(image && a == dim - 1 ? -x : x);
        }
        src_m.push_back(p.m[i]);
        src_p.push_back(p.m[i] * std::abs(p.v[i * dim + dim - 1]));
      }
    double worst_rho = 0, worst_j = 0, max_rho = 0, err_rho = 0, err_j = 0;
    for (std::size_t n = 0; n < g.size(); ++n) {
      const auto xn = g.node(n);
      double local_m = 0, local_p = 0;
      for (std::size_t s = 0; s < src_m.size(); ++s) {
        double r2 = 0;
        for (int a = 0; a < dim; ++a)
          r2 += (src_x[s * dim + a] - xn[a]) * (src_x[s * dim + a] - xn[a]);
        if (r2 < reach * reach) local_m += src_m[s], local_p += src_p[s];
      }
      const double bound_rho = local_m * (eps + 1e-13 * k(0.0));
      const double bound_j = local_p * (eps + 1e-13 * k(0.0));
      const double er = std::abs(fft.density[n] - direct.density[n]);
      const double ej =
          std::abs(fft.momentum[n * dim + dim - 1] - direct.momentum[n * dim + dim - 1]);
      EXPECT_LE(er, bound_rho) << n;
      EXPECT_LE(ej, bound_j) << n;
      if (bound_rho > 0) worst_rho = std::max(worst_rho, er / bound_rho);
      if (bound_j > 0) worst_j = std::max(worst_j, ej / bound_j);
      err_rho = std::max(err_rho, er), err_j = std::max(err_j, ej);
      max_rho = std::max(max_rho, direct.density[n]);
    }
    std::printf(
        "FFT %dD %-8s h/w = %.2f: max|drho| = %.3e (rho_max %.3e), max|dj| = %.3e; largest "
        "error/bound: rho %.3f, j %.3f\n",
        dim, std::string(kernel_shape_name(fc.shape)).c_str(), fc.h_over_w, err_rho, max_rho, err_j,
        worst_rho, worst_j);
  }
}

TEST(Fft, BoundIsAttainedByOneParticle) {
  // One 1D Lucy particle at a cell midpoint: the error at the node beside it is
  // h^2/8 |phi''(0)| to leading order, the bound itself (so the bound is not loose per particle).
  const Kernel k(KernelShape::lucy, 1, 0.1);
  UniformGrid g;
  g.dim = 1;
  g.origin[0] = 0.0, g.spacing[0] = 0.01, g.count[0] = 101;
  const Particles p{1, {0.505}, {0.0}, {1.0}};
  const Fields d = grid_fields(p, k, g), f = grid_fields_fft(p, k, g);
  double err = 0;
  for (std::size_t n = 0; n < g.size(); ++n)
    err = std::max(err, std::abs(f.density[n] - d.density[n]));
  const double bound = fft_error_bound(k, g);
  EXPECT_LE(err, bound);
  EXPECT_GT(err, 0.9 * bound);
}

TEST(Fft, SmoothKernelErrorConvergesAtSecondOrder) {
  // The bound says O(h^2) for Lucy: halving h divides the measured error by ~4.
  const int dim = 2;
  const double w = 0.1;
  const Kernel k(KernelShape::lucy, dim, w);
  const Particles p = random_particles(dim, 500, 0.0, 1.0, 23);
  double prev = 0;
  for (double h_over_w : {0.4, 0.2, 0.1}) {
    UniformGrid g;
    g.dim = dim;
    for (int a = 0; a < dim; ++a)
      g.origin[a] = 0.0, g.spacing[a] = h_over_w * w,
      g.count[a] = static_cast<std::size_t>(1.0 / (h_over_w * w)) + 1;
    const Fields d = grid_fields(p, k, g), f = grid_fields_fft(p, k, g);
    double err = 0;
    for (std::size_t n = 0; n < g.size(); ++n)
      err = std::max(err, std::abs(f.density[n] - d.density[n]));
    if (prev > 0) {
      EXPECT_GT(prev / err, 2.5) << h_over_w;
      EXPECT_LT(prev / err, 6.5) << h_over_w;
    }
    prev = err;
  }
}

TEST(Fft, GalileanShiftKeepsTheStressOfAFastBed) {
  // A bed translating at 1e4 times its thermal speed: sigma from the FFT sums relative to the
  // mean velocity stays as accurate as the density (no cancellation of rho V^2).
  const int dim = 1;
  const Kernel k(KernelShape::lucy, dim, 0.1);
  const Particles p = random_particles(dim, 400, 0.0, 1.0, 29, 1e4);
  UniformGrid g;
  g.dim = dim;
  g.origin[0] = 0.0, g.spacing[0] = 0.01, g.count[0] = 101;
  const Fields d = grid_fields(p, k, g), f = grid_fields_fft(p, k, g);
  double err = 0, scale = 0;
  for (std::size_t n = 0; n < g.size(); ++n) {
    err = std::max(err, std::abs(f.kinetic_stress[n] - d.kinetic_stress[n]));
    scale = std::max(scale, d.kinetic_stress[n]);
  }
  EXPECT_LT(err, 0.05 * scale);
}

// --- Time smoothing ---

TEST(TimeSmoothing, IdentityConservationAndLinearSeries) {
  const Kernel k(KernelShape::gaussian, 1, 0.2);
  const auto edges = uniform_edges(-1.0, 0.1, 50);
  std::vector<Fields> series;
  std::vector<double> times;
  for (int s = 0; s < 21; ++s) {
    // One particle moving at constant velocity: rho(z, t) translates.
    const double t = 0.01 * s;
    times.push_back(t);
    series.push_back(profile_cells(Particles{1, {0.5 + 3.0 * t}, {3.0}, {1.0}}, k, edges));
  }
  const auto same = time_smooth(series, times, 0.0);
  for (std::size_t s = 0; s < series.size(); ++s) EXPECT_EQ(same[s].density, series[s].density);
  const auto sm = time_smooth(series, times, 0.021);
  for (std::size_t s = 0; s < sm.size(); ++s) {
    double m = 0, j = 0;
    for (std::size_t i = 0; i < sm[s].points; ++i)
      m += sm[s].density[i] * 0.1, j += sm[s].momentum[i] * 0.1;
    EXPECT_NEAR(m, 1.0, 1e-13);
    EXPECT_NEAR(j, 3.0, 1e-12);
  }
  // An interior snapshot is the psi-weighted mean of its neighbours (the definition, written
  // out here with the weights of the snapshots within 3 tau).
  const std::size_t mid = 10;
  for (std::size_t i = 0; i < sm[mid].points; ++i) {
    double num = 0, den = 0;
    for (std::size_t s = 0; s < series.size(); ++s) {
      const double dt = times[s] - times[mid];
      if (std::abs(dt) > 3 * 0.021) continue;
      const double w = std::exp(-dt * dt / (2 * 0.021 * 0.021));
      num += w * series[s].density[i];
      den += w;
    }
    EXPECT_NEAR(sm[mid].density[i], num / den, 1e-13);
  }
  // The window mixes positions with one velocity: no spurious temperature where filled.
  for (std::size_t i = 0; i < sm[mid].points; ++i)
    if (sm[mid].density[i] > 1e-3) {
      EXPECT_NEAR(sm[mid].granular_temperature[i], 0.0, 1e-9);
    }
}

TEST(Input, BadArgumentsAreInputErrors) {
  EXPECT_THROW(Kernel(KernelShape::gaussian, 4, 1.0), InputError);
  EXPECT_THROW(Kernel(KernelShape::lucy, 1, 0.0), InputError);
  EXPECT_THROW(parse_kernel_shape("box"), InputError);
  const Kernel k(KernelShape::lucy, 1, 0.1);
  const std::vector<double> bad{0.0, 0.0, 1.0};
  EXPECT_THROW(profile_cells(Particles{1, {0.1}, {0.0}, {1.0}}, k, bad), InputError);
  EXPECT_THROW(profile_cells(Particles{2, {0.1, 0.2}, {0.0, 0.0}, {1.0}}, k, bad), InputError);
}

}  // namespace
}  // namespace tapdecay::bridge
