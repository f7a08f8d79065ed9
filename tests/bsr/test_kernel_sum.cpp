// The 2D/3D kernel sums (include/tapdecay/bsr/grid/kernel_sum.hpp) against independent
// references: the FFT path against the direct stencil and the pair-by-pair sum on random fields
// (periodic, vacuum and mirror sides), momentum conservation of the antisymmetric pair forces, the
// conservative force as the finite-difference gradient of the discrete energy summed pair by pair,
// a laterally uniform field against the 1D sum (the loop of the 1D Eulerian grid,
// eulerian_impl.hpp) with the laterally summed kernel, the FFT box sized to the material, and the
// refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tapdecay/bsr/grid/kernel_sum.hpp"
#include "tapdecay/bsr/kernels/pure_bsr.hpp"
#include "tapdecay/bsr/kernels/smooth.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::bsr::grid {
namespace {

constexpr double kD = 0.005;  // particle diameter, m: the kernels' range

Material steel() {
  return {sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
}
PureBsr pure_bsr() {
  return PureBsr(PureBsr::Parameters::from_material(steel()));
}
Smooth smooth() {
  return Smooth(Smooth::Parameters::from_material(steel()));
}

// A random state: rho in [0.5, 1.5] m/d^D with a fifth of the cells empty, u normal (1 m/s).
struct RandomState {
  std::vector<double> rho;
  std::array<std::vector<double>, 3> u;
  RandomState(const CellGrid& g, unsigned seed, double empty_fraction = 0.2) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double rho_c = steel().mass / std::pow(kD, g.dim);
    rho.resize(g.size());
    for (double& r : rho) r = uni(rng) < empty_fraction ? 0.0 : rho_c * (0.5 + uni(rng));
    for (int a = 0; a < g.dim; ++a) {
      u[a].resize(g.size());
      for (double& v : u[a]) v = normal(rng);
    }
  }
  CellState state() const { return {rho, {u[0], u[1], u[2]}}; }
};

// max |a - b| / max |b| over the components.
double relative_difference(const CellGrid& g, const VectorField& a, const VectorField& b) {
  double diff = 0.0, peak = 0.0;
  for (int c = 0; c < g.dim; ++c)
    for (std::size_t i = 0; i < g.size(); ++i) {
      diff = std::max(diff, std::abs(a[c][i] - b[c][i]));
      peak = std::max(peak, std::abs(b[c][i]));
    }
  return diff / peak;
}

using Sides = std::array<std::array<Side, 2>, 3>;
constexpr Side P = Side::periodic, V = Side::vacuum, M = Side::mirror;

CellGrid grid_2d(std::size_t nx, std::size_t nz, std::array<Side, 2> xs, std::array<Side, 2> zs) {
  return slot_grid(nx, nz, kD / 4, kD / 4.5, xs, zs);
}
CellGrid grid_3d(std::array<std::size_t, 3> n, const Sides& s) {
  return box_grid(n, {kD / 4, kD / 4.5, kD / 4}, s);
}

template <class K>
void expect_fft_matches_direct(K kernel, const CellGrid& g, unsigned seed) {
  PairKernelSum<K> sum(kernel, g);
  const RandomState st(g, seed);
  VectorField fft, direct, pointwise;
  sum.forces(Method::fft, st.state(), fft);
  sum.forces(Method::direct, st.state(), direct);
  sum.forces_pointwise(st.state(), pointwise);
  SCOPED_TRACE(std::string(K::name) + ", " + std::to_string(g.dim) + "D, sides " +
               std::string(to_string(g.sides[0][0])) + "/" + std::string(to_string(g.sides[0][1])) +
               ", " + std::string(to_string(g.sides[g.dim - 1][0])) + "/" +
               std::string(to_string(g.sides[g.dim - 1][1])));
  EXPECT_LE(relative_difference(g, fft, direct), 1e-10);
  EXPECT_LE(relative_difference(g, fft, pointwise), 1e-10);
  EXPECT_LE(relative_difference(g, direct, pointwise), 1e-10);
  // And the energy's two paths.
  const double ef = sum.energy(Method::fft, st.rho), ed = sum.energy(Method::direct, st.rho);
  EXPECT_NEAR(ef, ed, 1e-10 * std::abs(ed));
}

TEST(KernelSum, FftMatchesTheDirectSumsIn2D) {
  unsigned seed = 1;
  for (const auto& [xs, zs] :
       std::vector<std::pair<std::array<Side, 2>, std::array<Side, 2>>>{{{P, P}, {V, V}},
                                                                        {{M, M}, {M, V}},
                                                                        {{V, V}, {V, V}},
                                                                        {{P, P}, {P, P}},
                                                                        {{V, M}, {M, M}}}) {
    expect_fft_matches_direct(pure_bsr(), grid_2d(20, 17, xs, zs), seed++);
    expect_fft_matches_direct(smooth(), grid_2d(20, 17, xs, zs), seed++);
  }
}

TEST(KernelSum, FftMatchesTheDirectSumsIn3D) {
  unsigned seed = 100;
  for (const Sides& s : std::vector<Sides>{{{{P, P}, {P, P}, {V, V}}},
                                           {{{M, M}, {M, M}, {M, V}}},
                                           {{{V, V}, {V, V}, {V, V}}},
                                           {{{P, P}, {M, V}, {P, P}}}}) {
    expect_fft_matches_direct(pure_bsr(), grid_3d({12, 11, 13}, s), seed++);
    expect_fft_matches_direct(smooth(), grid_3d({12, 11, 13}, s), seed++);
  }
}

// Newton's third law: without mirror walls the pair forces cancel, sum_i m_i F_i = 0.
TEST(KernelSum, PairForcesConserveMomentum) {
  for (const CellGrid& g :
       {grid_2d(20, 17, {P, P}, {V, V}), grid_3d({12, 11, 13}, {{{P, P}, {V, V}, {V, V}}})}) {
    PairKernelSum<PureBsr> sum(pure_bsr(), g);
    const RandomState st(g, 7);
    for (Method m : {Method::fft, Method::direct}) {
      VectorField f;
      sum.forces(m, st.state(), f);
      for (int a = 0; a < g.dim; ++a) {
        double total = 0.0, scale = 0.0;
        for (std::size_t i = 0; i < g.size(); ++i) {
          total += st.rho[i] * f[a][i];
          scale += std::abs(st.rho[i] * f[a][i]);
        }
        EXPECT_LE(std::abs(total), 1e-13 * scale) << g.dim << "D, component " << a;
      }
    }
  }
}

// The copies and images of a parcel at x that the grid's sums include: each axis either as is,
// shifted by +-L (periodic), or reflected in a mirror wall; x itself (no transform) first.
std::vector<Vec> copies(const CellGrid& g, const Vec& x) {
  std::vector<Vec> out{x};
  for (int a = 0; a < g.dim; ++a) {
    const std::size_t n = out.size();
    for (std::size_t i = 0; i < n; ++i) {
      const double lo = g.origin[a], hi = g.origin[a] + g.extent(a);
      if (g.periodic(a)) {
        Vec p = out[i], q = out[i];
        p[a] += g.extent(a), q[a] -= g.extent(a);
        out.push_back(p), out.push_back(q);
        continue;
      }
      if (g.sides[a][0] == Side::mirror) {
        Vec p = out[i];
        p[a] = 2.0 * lo - p[a];
        out.push_back(p);
      }
      if (g.sides[a][1] == Side::mirror) {
        Vec p = out[i];
        p[a] = 2.0 * hi - p[a];
        out.push_back(p);
      }
    }
  }
  return out;
}

// The discrete energy E = 1/2 sum_i sum_j m_i m_j phi(x_i - x_j'), j' over the copies and images
// of j, summed pair by pair at parcel positions x (no convolution). part_of: only the terms that
// involve parcel k (their sum has the same gradient in x_k as E and less round-off).
template <class K>
double pair_energy(const RadialPairKernel<K>& k, const CellGrid& g, const std::vector<Vec>& x,
                   const std::vector<double>& m, long part_of = -1) {
  double e = 0.0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    if (m[j] == 0.0) continue;
    const std::vector<Vec> images = copies(g, x[j]);
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (part_of >= 0 && static_cast<long>(i) != part_of && static_cast<long>(j) != part_of)
        continue;
      for (const Vec& y : images) {
        const Vec s{x[i][0] - y[0], x[i][1] - y[1], x[i][2] - y[2]};
        e += 0.5 * m[i] * m[j] * k.potential(s);
      }
    }
  }
  return e;
}

template <class K>
void expect_force_is_energy_gradient(K kernel, const CellGrid& g) {
  PairKernelSum<K> sum(kernel, g);
  RandomState st(g, 11, 0.1);
  for (int a = 0; a < g.dim; ++a) std::fill(st.u[a].begin(), st.u[a].end(), 0.0);  // F = F_c
  VectorField f;
  sum.forces(Method::fft, st.state(), f);
  std::vector<Vec> x(g.size());
  std::vector<double> m(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) x[i] = g.center(i), m[i] = st.rho[i] * g.cell_volume();
  // The convolution's energy is the pair sum's.
  const double e = pair_energy(sum.radial(), g, x, m);
  EXPECT_NEAR(sum.energy(Method::fft, st.rho), e, 1e-12 * e);
  // m_k F_k = -dE/dx_k by central differences, at cells near the walls and inside.
  double worst = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i) peak = std::max(peak, std::abs(m[i] * f[0][i]));
  for (std::size_t k : {std::size_t{0}, g.size() / 3, g.size() / 2 + 1, g.size() - 1}) {
    if (m[k] == 0.0) continue;
    for (int a = 0; a < g.dim; ++a) {
      // pure_bsr's phi'' jumps at |s| = d, where grid pairs sit exactly: central differences err
      // by O(h) there (2.8e-6 of the peak at h = 1e-5 of a cell), hence the small step.
      const double h = 1e-6 * g.spacing[a];
      std::vector<Vec> xp = x, xm = x;
      xp[k][a] += h, xm[k][a] -= h;
      const long part = static_cast<long>(k);
      const double grad =
          (pair_energy(sum.radial(), g, xp, m, part) - pair_energy(sum.radial(), g, xm, m, part)) /
          (2.0 * h);
      worst = std::max(worst, std::abs(m[k] * f[a][k] + grad));
    }
  }
  EXPECT_LE(worst, 1e-6 * peak) << K::name << ", " << g.dim << "D";
}

TEST(KernelSum, ConservativeForceIsTheGradientOfTheDiscreteEnergy) {
  expect_force_is_energy_gradient(smooth(), slot_grid(10, 12, kD / 3, kD / 3, {M, M}, {M, V}));
  expect_force_is_energy_gradient(pure_bsr(), slot_grid(10, 12, kD / 3, kD / 3.5, {P, P}, {V, V}));
  expect_force_is_energy_gradient(
      smooth(), box_grid({6, 7, 8}, {kD / 3, kD / 3, kD / 3}, {{{P, P}, {M, V}, {M, V}}}));
  expect_force_is_energy_gradient(
      pure_bsr(), box_grid({6, 6, 7}, {kD / 3, kD / 3, kD / 3}, {{{P, P}, {P, P}, {V, V}}}));
}

// rho(z), u_z(z) the same in every column: F_x = F_y = 0 and F_z is the 1D sum with the kernel
// summed over the lateral offsets, Theta_1(s_z, w_z) = h_x (h_y) sum over lateral offsets of
// Theta_z, evaluated as the 1D Eulerian grid does (each pair once, k < l, antisymmetry).
void expect_laterally_uniform_is_1d(const CellGrid& g) {
  PairKernelSum<PureBsr> sum(pure_bsr(), g);
  const RadialPairKernel<PureBsr>& k = sum.radial();
  const int z = g.dim - 1;
  const std::size_t nz = g.cells[z];
  const RandomState layer(slot_grid(1, nz, kD / 4, kD / 4, {P, P}, {V, V}), 5, 0.0);
  std::vector<double> rho(g.size());
  std::array<std::vector<double>, 3> u;
  for (int a = 0; a < g.dim; ++a) u[a].assign(g.size(), 0.0);
  for (std::size_t c = 0; c < g.size(); ++c) {
    const std::size_t iz = g.index(c)[z];
    rho[c] = layer.rho[iz];
    u[z][c] = layer.u[1][iz];
  }
  VectorField f;
  sum.forces(Method::fft, {rho, {u[0], u[1], u[2]}}, f);
  // The laterally summed kernel.
  const std::array<long, 3> reach = kernel_reach(g, k.radius());
  const double lateral_area = g.cell_volume() / g.spacing[z];
  auto theta_1d = [&](double sz, double wz) {
    double t = 0.0;
    for (long q0 = -reach[0]; q0 <= reach[0]; ++q0)
      for (long q1 = (g.dim == 3 ? -reach[1] : 0); q1 <= (g.dim == 3 ? reach[1] : 0); ++q1) {
        Vec s{static_cast<double>(q0) * g.spacing[0], 0.0, 0.0}, w{0.0, 0.0, 0.0};
        if (g.dim == 3) s[1] = static_cast<double>(q1) * g.spacing[1];
        s[z] = sz, w[z] = wz;
        t += k.theta(s, w)[z];
      }
    return t * lateral_area;
  };
  std::vector<double> f1(nz, 0.0);
  const double hz = g.spacing[z];
  for (std::size_t kk = 0; kk < nz; ++kk)
    for (std::size_t l = kk + 1; l < nz && static_cast<long>(l - kk) <= reach[z]; ++l) {
      const double th = theta_1d(-static_cast<double>(l - kk) * hz, layer.u[1][kk] - layer.u[1][l]);
      f1[kk] += layer.rho[l] * hz * th;
      f1[l] -= layer.rho[kk] * hz * th;
    }
  double peak = 0.0;
  for (double v : f1) peak = std::max(peak, std::abs(v));
  double dz = 0.0, dlat = 0.0;
  for (std::size_t c = 0; c < g.size(); ++c) {
    if (rho[c] == 0.0) continue;
    dz = std::max(dz, std::abs(f[z][c] - f1[g.index(c)[z]]));
    for (int a = 0; a < z; ++a) dlat = std::max(dlat, std::abs(f[a][c]));
  }
  EXPECT_LE(dz, 1e-12 * peak) << g.dim << "D, lateral sides " << to_string(g.sides[0][0]);
  EXPECT_LE(dlat, 1e-12 * peak) << g.dim << "D, lateral sides " << to_string(g.sides[0][0]);
}

TEST(KernelSum, LaterallyUniformFieldReproducesTheOneDimensionalSum) {
  expect_laterally_uniform_is_1d(grid_2d(9, 30, {P, P}, {V, V}));
  expect_laterally_uniform_is_1d(grid_2d(7, 30, {M, M}, {V, V}));
  expect_laterally_uniform_is_1d(grid_3d({8, 10, 24}, {{{P, P}, {P, P}, {V, V}}}));
  expect_laterally_uniform_is_1d(grid_3d({6, 10, 24}, {{{M, M}, {P, P}, {V, V}}}));
}

// A blob in a large vacuum box: the FFT box is sized to the blob (plus the reach on each side),
// the forces on the blob are the pair-by-pair ones over the whole grid, and nothing outside it is
// computed.
TEST(KernelSum, TheFftBoxIsSizedToTheMaterial) {
  const CellGrid g = grid_3d({40, 40, 48}, {{{V, V}, {V, V}, {M, V}}});
  PairKernelSum<Smooth> sum(smooth(), g);
  RandomState st(g, 3, 0.0);
  for (std::size_t c = 0; c < g.size(); ++c) {
    const auto i = g.index(c);
    if (i[0] < 3 || i[0] >= 11 || i[1] < 20 || i[1] >= 26 || i[2] >= 9) st.rho[c] = 0.0;
  }
  VectorField fft, reference;
  sum.forces(Method::fft, st.state(), fft);
  const std::array<long, 3> box = sum.convolution().stats().box, k = sum.convolution().reach();
  EXPECT_EQ(box[0], fft_size(8 + 2 * k[0]));
  EXPECT_EQ(box[1], fft_size(6 + 2 * k[1]));
  EXPECT_EQ(box[2], fft_size(9 + 2 * k[2]));
  const PairKernelSum<Smooth>& ref = sum;
  pointwise_pair_sum(
      g, ref.radial().radius(),
      [&](const Vec& s, const Vec& w) { return ref.radial().theta(s, w); }, st.state(), reference,
      sum.convolution().whole());
  double diff = 0.0, peak = 0.0, outside = 0.0;
  for (int a = 0; a < 3; ++a)
    for (std::size_t c = 0; c < g.size(); ++c) {
      if (st.rho[c] == 0.0) {
        const auto i = g.index(c);
        const bool in_box = i[0] >= 3 && i[0] < 11 && i[1] >= 20 && i[1] < 26 && i[2] < 9;
        if (!in_box) outside = std::max(outside, std::abs(fft[a][c]));
        continue;
      }
      diff = std::max(diff, std::abs(fft[a][c] - reference[a][c]));
      peak = std::max(peak, std::abs(reference[a][c]));
    }
  EXPECT_LE(diff, 1e-10 * peak);
  EXPECT_EQ(outside, 0.0);
  // An empty grid costs nothing and gives no force.
  std::fill(st.rho.begin(), st.rho.end(), 0.0);
  const std::size_t before = sum.convolution().stats().transforms;
  sum.forces(Method::fft, st.state(), fft);
  EXPECT_EQ(sum.convolution().stats().transforms, before);
  for (int a = 0; a < 3; ++a)
    EXPECT_TRUE(std::all_of(fft[a].begin(), fft[a].end(), [](double v) { return v == 0.0; }));
}

// Plans and kernel spectra are made once per box and reused; FFTW_MEASURE plans give the same sums.
TEST(KernelSum, PlansAreMadeOncePerBoxAndReused) {
  const CellGrid g = grid_3d({12, 12, 12}, {{{P, P}, {P, P}, {M, V}}});
  PairKernelSum<PureBsr> sum(pure_bsr(), g);
  PairKernelSum<PureBsr> measured(pure_bsr(), g, PlanRigour::measure);
  const RandomState st(g, 9, 0.0);
  VectorField a, b, c;
  sum.forces(Method::fft, st.state(), a);
  sum.forces(Method::fft, st.state(), b);
  measured.forces(Method::fft, st.state(), c);
  EXPECT_EQ(sum.convolution().stats().plans, 1u);
  // Per call: 1 + D forward transforms of the sources, D + D (D + 1)/2 inverse ones.
  const std::size_t kernels = 3 + 6 + 1;
  EXPECT_EQ(sum.convolution().stats().transforms, kernels + 2 * (4 + 3 + 6));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k], b[k]);  // bit for bit
  EXPECT_LE(relative_difference(g, c, a), 1e-12);
}

TEST(KernelSum, GridsTheKernelCannotUseAreRefused) {
  auto message = [](const CellGrid& g) {
    try {
      PairKernelSum<PureBsr> sum(pure_bsr(), g);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // Too coarse: one cell per radius.
  EXPECT_NE(message(slot_grid(20, 20, kD, kD / 4, {P, P}, {V, V}))
                .find("spacing[x] = 0.005 m is too coarse"),
            std::string::npos);
  // A periodic box smaller than the support (2 r = 0.01 m).
  EXPECT_NE(message(slot_grid(6, 20, kD / 4, kD / 4, {P, P}, {V, V}))
                .find("extent[x] = 0.0075 m of a periodic axis is below 2 r"),
            std::string::npos);
  // Mirror walls closer than r.
  EXPECT_NE(message(grid_3d({12, 12, 3}, {{{V, V}, {V, V}, {M, M}}})).find("extent[z]"),
            std::string::npos);
  EXPECT_NE(
      message(slot_grid(20, 20, kD / 4, kD / 4, {P, V}, {V, V})).find("periodic on one side only"),
      std::string::npos);
  EXPECT_EQ(message(grid_2d(20, 17, {P, P}, {M, V})), "accepted");
}

TEST(KernelSum, FftSizesHaveOnlySmallPrimeFactors) {
  EXPECT_EQ(fft_size(1), 1);
  EXPECT_EQ(fft_size(11), 12);
  EXPECT_EQ(fft_size(13), 15);
  EXPECT_EQ(fft_size(70), 72);
  EXPECT_EQ(fft_size(17), 18);
  EXPECT_EQ(fft_size(71), 72);
  EXPECT_EQ(fft_size(121), 125);
}

}  // namespace
}  // namespace tapdecay::bsr::grid
