// The kernel integral of Eq. 16 on 2D/3D cell grids (docs/bsr.md, "2D/3D kernel sums by FFT"):
//
//   F(x_i) = sum_j m_j Theta(x_i - x_j, u_i - u_j),    m_j = rho_j h^D (the midpoint quadrature of
//            integral over B_r(x) of rho(z) Theta(x, z, u(x), u(z)) dz, as the 1D Eulerian grid),
//
// j over the cells, their periodic copies and mirror images within the kernel's reach
// (cell_grid.hpp).
//
// The pair kernels in 2D/3D. A 1D pair kernel (kernel.hpp: Theta = f(s) - c(s) w) acts along the
// line of centres, as the DEM's normal contact between two parcels (RadialPairKernel):
//
//   Theta(s, w) = [f(|s|) - c(|s|) (s_hat . w)] s_hat,      phi(s) = phi_1D(|s|),
//
// so f = -d phi/d|s| and the conservative part is -grad phi. It separates into convolutions of the
// cell masses m and momenta m u_b with the position kernels G_a = f(|s|) s_a/|s| and
// H_ab = c(|s|) s_a s_b/|s|^2:
//
//   F_a = (G_a * m) + sum_b (H_ab * (m u_b)) - sum_b u_b (H_ab * m),
//
// D + D (D + 1)/2 convolutions from 1 + D transformed sources (D and 1 without damping).
// PairKernelSum evaluates them by FFT or by the direct stencil (convolution.hpp);
// pointwise_pair_sum evaluates Theta pair by pair for any kernel, separable or not (the reference).
//
// Properties (tests/bsr/test_kernel_sum*.cpp): G is odd and H even in s, so every pair's forces
// are equal and opposite, and sum_i m_i F_i = 0 without mirror walls (the walls take the reaction
// of the images); the conservative force is the exact gradient of the discrete energy
//   E = 1/2 sum_i sum_j m_i m_j phi(x_i - x_j)   (j = i included, j over copies and images),
// m_i F_c,i = -dE/dx_i, for the material of cell i displaced as a parcel (the Eulerian analogue of
// the Lagrangian identity, docs/bsr.md "Energy"); E = 1/2 sum_i m_i (phi * m)_i is one more
// convolution.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "tapdecay/bsr/grid/convolution.hpp"
#include "tapdecay/bsr/kernel.hpp"

namespace tapdecay::bsr::grid {

// A 2D/3D state: rho per cell (kg/m^2 in 2D, kg/m^3 in 3D) and the velocity components u[a] per
// cell for a < dim (m/s).
struct CellState {
  std::span<const double> rho;
  std::array<std::span<const double>, 3> u;
};

// One field per component a < dim, each one value per cell.
using VectorField = std::array<std::vector<double>, 3>;

// A 1D pair kernel along the line of centres (the header).
template <PairKernel K>
class RadialPairKernel {
 public:
  explicit RadialPairKernel(K kernel) : k_(std::move(kernel)) {}
  const K& kernel() const { return k_; }
  double radius() const { return k_.capabilities().radius; }
  bool dissipative() const { return k_.capabilities().dissipative; }

  Vec theta(const Vec& s, const Vec& w) const {
    const double r = norm(s);
    if (r == 0.0) return {0.0, 0.0, 0.0};
    const double wn = (s[0] * w[0] + s[1] * w[1] + s[2] * w[2]) / r;
    const double f = (k_.theta_conservative(r) + k_.theta_viscous(r, wn)) / r;
    return {f * s[0], f * s[1], f * s[2]};
  }
  double potential(const Vec& s) const { return k_.pair_potential(norm(s)); }
  // G_a(s) = f(|s|) s_a/|s|.
  double conservative(const Vec& s, int a) const {
    const double r = norm(s);
    return r == 0.0 ? 0.0 : k_.theta_conservative(r) * s[a] / r;
  }
  // H_ab(s) = c(|s|) s_a s_b/|s|^2, with c(r) = -theta_viscous(r, 1) (Theta_v = -c w).
  double friction(const Vec& s, int a, int b) const {
    const double r = norm(s);
    return r == 0.0 ? 0.0 : -k_.theta_viscous(r, 1.0) * s[a] * s[b] / (r * r);
  }

 private:
  K k_;
};

// F_i = sum_j m_j theta(x_i - x_j, u_i - u_j) pair by pair at the cells of the window (0
// elsewhere), j over every cell, copy and image within the reach of i (j = i excluded); theta(s, w)
// returns the vector force per unit mass^2. Mirror images carry the reflected velocity.
template <class Theta>
void pointwise_pair_sum(const CellGrid& g, double radius, const Theta& theta,
                        const CellState& state, VectorField& force, const Window& window) {
  const std::array<long, 3> k = kernel_reach(g, radius);
  const double volume = g.cell_volume();
  for (int a = 0; a < 3; ++a) force[a].assign(a < g.dim ? g.size() : 0, 0.0);
  auto velocity = [&](std::size_t c, const std::array<bool, 3>& reflected) {
    Vec u{0.0, 0.0, 0.0};
    for (int a = 0; a < g.dim; ++a) u[a] = reflected[a] ? -state.u[a][c] : state.u[a][c];
    return u;
  };
  const std::array<bool, 3> none{false, false, false};
  for (std::size_t i0 = window.lo[0]; i0 < window.hi[0]; ++i0)
    for (std::size_t i1 = window.lo[1]; i1 < window.hi[1]; ++i1)
      for (std::size_t i2 = window.lo[2]; i2 < window.hi[2]; ++i2) {
        const std::size_t i = g.flat(i0, i1, i2);
        const std::array<long, 3> ii{static_cast<long>(i0), static_cast<long>(i1),
                                     static_cast<long>(i2)};
        const Vec ui = velocity(i, none);
        Vec f{0.0, 0.0, 0.0};
        for (long q0 = -k[0]; q0 <= k[0]; ++q0)
          for (long q1 = -k[1]; q1 <= k[1]; ++q1)
            for (long q2 = -k[2]; q2 <= k[2]; ++q2) {
              if (q0 == 0 && q1 == 0 && q2 == 0) continue;
              const std::array<long, 3> q{q0, q1, q2};
              const Image im = image_of(g, {ii[0] - q0, ii[1] - q1, ii[2] - q2});
              if (!im.exists) continue;
              const double mj = state.rho[im.cell] * volume;
              if (mj == 0.0) continue;
              const Vec uj = velocity(im.cell, im.reflected);
              Vec s{0.0, 0.0, 0.0}, w{0.0, 0.0, 0.0};
              for (int a = 0; a < g.dim; ++a) {
                s[a] = static_cast<double>(q[a]) * g.spacing[a];
                w[a] = ui[a] - uj[a];
              }
              const Vec t = theta(s, w);
              for (int a = 0; a < g.dim; ++a) f[a] += mj * t[a];
            }
        for (int a = 0; a < g.dim; ++a) force[a][i] = f[a];
      }
}

// The pair-kernel sum by convolutions (the header), with the plans and spectra of its grid kept.
template <PairKernel K>
class PairKernelSum {
  // A convolution needs Theta to depend on x, z only through x - z (kernel.hpp's flag); other
  // kernels go through pointwise_pair_sum.
  static_assert(K::translation_invariant, "PairKernelSum needs a translation-invariant kernel");

 public:
  PairKernelSum(K kernel, const CellGrid& grid, PlanRigour rigour = PlanRigour::estimate)
      : radial_(std::move(kernel)),
        dim_(grid.dim),
        viscous_(radial_.dissipative()),
        conv_(grid, radial_.radius(), position_kernels(radial_, grid.dim), rigour) {
    const std::size_t d = static_cast<std::size_t>(dim_);
    // Outputs 0..D-1: A_a = G_a * m + sum_b H_ab * (m u_b); then B_ab = H_ab * m (a <= b).
    for (int a = 0; a < dim_; ++a) {
      std::vector<Term> terms{{static_cast<std::size_t>(a), 0}};
      if (viscous_)
        for (int b = 0; b < dim_; ++b)
          terms.push_back({friction_index(a, b), 1 + static_cast<std::size_t>(b)});
      force_terms_.push_back(std::move(terms));
    }
    if (viscous_)
      for (int a = 0; a < dim_; ++a)
        for (int b = a; b < dim_; ++b) force_terms_.push_back({{friction_index(a, b), 0}});
    energy_terms_.push_back({{d + d * (d + 1) / 2, 0}});
    results_.resize(force_terms_.size());
  }

  const RadialPairKernel<K>& radial() const { return radial_; }
  GridConvolution& convolution() { return conv_; }
  const CellGrid& grid() const { return conv_.grid(); }

  // F (force per unit mass, m/s^2) at the cells of the material window of rho (grown by margin
  // cells), 0 elsewhere.
  void forces(Method method, const CellState& state, VectorField& force, std::size_t margin = 0) {
    const CellGrid& g = conv_.grid();
    check(state.rho);
    sources(state);
    const Window w = conv_.material_window(state.rho, margin);
    std::vector<SourceField> src{{mass_, {1, 1, 1}}};
    if (viscous_)
      for (int b = 0; b < dim_; ++b) {
        std::array<int, 3> parity{1, 1, 1};
        parity[b] = -1;  // the normal momentum of a mirror image is reversed
        src.push_back({momentum_[b], parity});
      }
    conv_.apply(method, src, force_terms_, results_, w);
    for (int a = 0; a < 3; ++a) force[a].assign(a < dim_ ? g.size() : 0, 0.0);
    for (int a = 0; a < dim_; ++a) {
      std::vector<double>& fa = force[a];
      fa = results_[a];
      if (!viscous_) continue;
      for (int b = 0; b < dim_; ++b) {
        const std::vector<double>& hab = results_[dim_ + pair_index(a, b)];
        for (std::size_t c = 0; c < g.size(); ++c) fa[c] -= state.u[b][c] * hab[c];
      }
    }
  }

  // E = 1/2 sum_i m_i (phi * m)_i, J (per unit depth in 2D), self pairs and half of each image pair
  // included (as the 1D grid's interaction energy, eulerian.hpp).
  double energy(Method method, std::span<const double> rho) {
    check(rho);
    const double v = conv_.grid().cell_volume();
    mass_.resize(rho.size());
    for (std::size_t c = 0; c < rho.size(); ++c) mass_[c] = rho[c] * v;
    std::vector<SourceField> src{{mass_, {1, 1, 1}}};
    std::vector<std::vector<double>> out(1);
    conv_.apply(method, src, energy_terms_, out, conv_.material_window(rho));
    double e = 0.0;
    for (std::size_t c = 0; c < rho.size(); ++c) e += mass_[c] * out[0][c];
    return 0.5 * e;
  }

  // The pair-by-pair reference (pointwise_pair_sum with this kernel).
  void forces_pointwise(const CellState& state, VectorField& force, std::size_t margin = 0) {
    check(state.rho);
    pointwise_pair_sum(
        conv_.grid(), radial_.radius(),
        [this](const Vec& s, const Vec& w) { return radial_.theta(s, w); }, state, force,
        conv_.material_window(state.rho, margin));
  }

 private:
  // (a, b), a <= b, numbered row by row: 0..D(D+1)/2 - 1.
  static std::size_t pair_index(int a, int b, int dim) {
    if (a > b) std::swap(a, b);
    return static_cast<std::size_t>(a * dim - a * (a - 1) / 2 + (b - a));
  }
  std::size_t pair_index(int a, int b) const { return pair_index(a, b, dim_); }
  std::size_t friction_index(int a, int b) const {
    return static_cast<std::size_t>(dim_) + pair_index(a, b);
  }
  // Kernels: G_a (a < D), H_ab (a <= b), phi.
  static std::vector<PositionKernel> position_kernels(const RadialPairKernel<K>& k, int dim) {
    std::vector<PositionKernel> out;
    for (int a = 0; a < dim; ++a)
      out.push_back([k, a](const Vec& s) { return k.conservative(s, a); });
    for (int a = 0; a < dim; ++a)
      for (int b = a; b < dim; ++b)
        out.push_back([k, a, b](const Vec& s) { return k.friction(s, a, b); });
    out.push_back([k](const Vec& s) { return k.potential(s); });
    return out;
  }
  void check(std::span<const double> rho) const {
    if (rho.size() != conv_.grid().size())
      throw std::invalid_argument("kernel sum: rho must have one value per cell");
  }
  void sources(const CellState& state) {
    const double v = conv_.grid().cell_volume();
    const std::size_t n = state.rho.size();
    mass_.resize(n);
    for (std::size_t c = 0; c < n; ++c) mass_[c] = state.rho[c] * v;
    if (!viscous_) return;
    for (int b = 0; b < dim_; ++b) {
      if (state.u[b].size() != n)
        throw std::invalid_argument("kernel sum: u must have one value per cell and component");
      momentum_[b].resize(n);
      for (std::size_t c = 0; c < n; ++c) momentum_[b][c] = mass_[c] * state.u[b][c];
    }
  }

  RadialPairKernel<K> radial_;
  int dim_;
  bool viscous_;
  GridConvolution conv_;
  std::vector<std::vector<Term>> force_terms_, energy_terms_;
  std::vector<std::vector<double>> results_;
  std::vector<double> mass_;
  std::array<std::vector<double>, 3> momentum_;
};

}  // namespace tapdecay::bsr::grid
