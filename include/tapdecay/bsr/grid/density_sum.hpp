// The density_aware kernel (kernels/density_aware.hpp, docs/bsr.md "density_aware") on 2D/3D cell
// grids by convolutions (docs/bsr.md, "2D/3D kernel sums by FFT"):
//
//   rho_bar_i = sum_j m_j W(x_i - x_j)             (j = i included; m_j = rho_j h^D)
//   F_i = -sum_j m_j (A_i + A_j) grad W(x_i - x_j)  (A = P(rho_bar)/rho_bar^2)
//         + sum_j m_j (mu_i + mu_j)/(rho_bar_i rho_bar_j) (W'(r)/r) (u_i - u_j)   (Morris),
//   E = sum_i m_i e(rho_bar_i),   m_i F_c,i = -dE/dx_i exactly (the 1D derivation, docs/bsr.md).
//
// W is the Wendland C2 weight of the dimension, radius r (the kernel's `radius`):
//   W = C (1 - q)^4 (1 + 4 q), q = |s|/r < 1,  C = 7/(pi r^2) (2D), 21/(2 pi r^3) (3D),
// integral 1. P, e and mu are the kernel's own functions, so its parameters are read in the units
// of the dimension: close_packing_density in kg/m^D, modulus (P) in N/m^(D-1), viscosity in
// N s/m^(D-1); the 1D defaults of Parameters::from_material do not carry over (the 2D/3D solver
// sets them).
//
// Separation: rho_bar is one convolution (W * m); the conservative force is
//   F_c = -A (grad W * m) - grad W * (m A),
// the viscous one, with V = W'(r)/r (even) and the sources m/rho_bar, m mu/rho_bar, m u/rho_bar,
// m mu u/rho_bar,
//   F_v = (1/rho_bar) [mu u (V * m/rho_bar) - mu (V * m u/rho_bar) + u (V * m mu/rho_bar)
//                      - V * (m mu u/rho_bar)],
// i.e. rho_bar first (1 forward, 1 inverse transform), then 2 (+ 2 + 2 D viscous) forward and
// 2 D (+ 2 + 2 D) inverse transforms. compression_only = 1 (the viscosity only between approaching
// material, a sign test on (u_i - u_j).s per pair) does not separate: forces() then refuses the
// FFT and direct methods (std::invalid_argument) and forces_pointwise() computes it.
#pragma once

#include <array>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "tapdecay/bsr/grid/kernel_sum.hpp"
#include "tapdecay/bsr/kernels/density_aware.hpp"

namespace tapdecay::bsr::grid {

// Wendland C2 in 2D or 3D: W(s), and W'(|s|)/|s| (finite at 0).
class WendlandC2 {
 public:
  WendlandC2(int dim, double radius) : inv_r_(1.0 / radius) {
    const double pi = std::numbers::pi;
    c_ = dim == 2 ? 7.0 / (pi * radius * radius) : 21.0 / (2.0 * pi * radius * radius * radius);
  }
  double weight(const Vec& s) const {
    const double q = norm(s) * inv_r_;
    if (q >= 1.0) return 0.0;
    const double a = 1.0 - q, a2 = a * a;
    return c_ * a2 * a2 * (1.0 + 4.0 * q);
  }
  // W'(r)/r = -20 C (1 - q)^3 / r^2.
  double derivative_over_r(const Vec& s) const {
    const double q = norm(s) * inv_r_;
    if (q >= 1.0) return 0.0;
    const double a = 1.0 - q;
    return -20.0 * c_ * a * a * a * inv_r_ * inv_r_;
  }

 private:
  double inv_r_, c_ = 0.0;
};

class DensityAwareSum {
 public:
  DensityAwareSum(DensityAware kernel, const CellGrid& grid,
                  PlanRigour rigour = PlanRigour::estimate)
      : k_(std::move(kernel)),
        w_(grid.dim, k_.parameters().radius),
        dim_(grid.dim),
        viscous_(k_.parameters().viscosity > 0.0),
        conv_(grid, k_.parameters().radius, position_kernels(w_, grid.dim), rigour) {
    const std::size_t d = static_cast<std::size_t>(dim_);
    // Kernels: 0 W, 1..D grad_a W, D + 1 V (self term 0). Pass 2 sources: 0 m, 1 m A, then
    // 2 m/rb, 3 m mu/rb, 4..4+D-1 m u_b/rb, 4+D.. m mu u_b/rb.
    density_terms_ = {{{0, 0}}};
    for (std::size_t a = 0; a < d; ++a) force_terms_.push_back({{1 + a, 0}});  // X_a
    for (std::size_t a = 0; a < d; ++a) force_terms_.push_back({{1 + a, 1}});  // Y_a
    if (viscous_) {
      const std::size_t v = d + 1;
      force_terms_.push_back({{v, 2}});                                              // S1
      force_terms_.push_back({{v, 3}});                                              // S2
      for (std::size_t b = 0; b < d; ++b) force_terms_.push_back({{v, 4 + b}});      // T_b
      for (std::size_t b = 0; b < d; ++b) force_terms_.push_back({{v, 4 + d + b}});  // U_b
    }
  }

  const DensityAware& kernel() const { return k_; }
  const WendlandC2& weight() const { return w_; }
  GridConvolution& convolution() { return conv_; }

  // rho_bar at the cells of rho's material window (0 elsewhere).
  void smoothed_density(Method method, std::span<const double> rho, std::vector<double>& rb) {
    masses(rho);
    std::vector<SourceField> src{{mass_, {1, 1, 1}}};
    std::vector<std::vector<double>> out(1);
    conv_.apply(method, src, density_terms_, out, conv_.material_window(rho));
    rb = std::move(out[0]);
  }

  // E = sum_i m_i e(rho_bar_i), J (per unit depth in 2D).
  double energy(Method method, std::span<const double> rho) {
    smoothed_density(method, rho, rho_bar_);
    double e = 0.0;
    for (std::size_t c = 0; c < rho.size(); ++c)
      if (mass_[c] != 0.0) e += mass_[c] * k_.internal_energy(rho_bar_[c]);
    return e;
  }

  void forces(Method method, const CellState& st, VectorField& force) {
    if (k_.parameters().compression_only != 0.0)
      throw std::invalid_argument(
          "density_aware with compression_only = 1 does not separate into convolutions: use "
          "forces_pointwise");
    smoothed_density(method, st.rho, rho_bar_);
    const CellGrid& g = conv_.grid();
    const std::size_t n = g.size(), d = static_cast<std::size_t>(dim_);
    a_.assign(n, 0.0), mu_.assign(n, 0.0);
    const std::size_t nsrc = viscous_ ? 4 + 2 * d : 2;
    fields_.resize(nsrc);
    for (auto& f : fields_) f.assign(n, 0.0);
    for (std::size_t c = 0; c < n; ++c) {
      const double m = mass_[c];
      if (m == 0.0) continue;
      const double rb = rho_bar_[c];
      a_[c] = k_.pressure_over_rho2(rb);
      fields_[0][c] = m;
      fields_[1][c] = m * a_[c];
      if (!viscous_) continue;
      mu_[c] = k_.viscosity(rb);
      fields_[2][c] = m / rb;
      fields_[3][c] = m * mu_[c] / rb;
      for (std::size_t b = 0; b < d; ++b) {
        fields_[4 + b][c] = m * st.u[b][c] / rb;
        fields_[4 + d + b][c] = m * mu_[c] * st.u[b][c] / rb;
      }
    }
    std::vector<SourceField> src;
    for (std::size_t f = 0; f < nsrc; ++f) {
      std::array<int, 3> parity{1, 1, 1};
      if (f >= 4) parity[(f - 4) % d] = -1;  // the momenta of mirror images are reversed
      src.push_back({fields_[f], parity});
    }
    results_.resize(force_terms_.size());
    conv_.apply(method, src, force_terms_, results_, conv_.material_window(st.rho));
    for (int a = 0; a < 3; ++a) force[a].assign(a < dim_ ? n : 0, 0.0);
    for (std::size_t a = 0; a < d; ++a)
      for (std::size_t c = 0; c < n; ++c) {
        if (mass_[c] == 0.0) continue;
        double f = -a_[c] * results_[a][c] - results_[d + a][c];
        if (viscous_) {
          const double u = st.u[a][c], s1 = results_[2 * d][c], s2 = results_[2 * d + 1][c];
          const double t = results_[2 * d + 2 + a][c], v = results_[3 * d + 2 + a][c];
          f += (mu_[c] * u * s1 - mu_[c] * t + u * s2 - v) / rho_bar_[c];
        }
        force[a][c] = f;
      }
  }

  // Pair by pair (the reference, and the path for compression_only = 1): rho_bar and then F,
  // both summed over the cells, copies and images within the reach, at the material cells.
  void forces_pointwise(const CellState& st, VectorField& force) {
    const CellGrid& g = conv_.grid();
    masses(st.rho);
    const Window win = conv_.material_window(st.rho);
    std::vector<double> rb(g.size(), 0.0);
    // rho_bar pair by pair: a pair sum of the scalar "force" m_j W (the self term included).
    VectorField wsum;
    pointwise_pair_sum(
        g, k_.parameters().radius,
        [this](const Vec& s, const Vec&) {
          return Vec{w_.weight(s), 0.0, 0.0};
        },
        st, wsum, win);
    for (std::size_t c = 0; c < g.size(); ++c)
      if (mass_[c] != 0.0) rb[c] = wsum[0][c] + mass_[c] * w_.weight({0.0, 0.0, 0.0});
    // The pair sum needs rho_bar at the partner: carried as an extra "velocity" component
    // would mirror it wrongly, so the partner's rho_bar is looked up by position here.
    const std::array<long, 3> k = kernel_reach(g, k_.parameters().radius);
    for (int a = 0; a < 3; ++a) force[a].assign(a < dim_ ? g.size() : 0, 0.0);
    const bool compression_only = k_.parameters().compression_only != 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (mass_[i] == 0.0) continue;
      const std::array<std::size_t, 3> ii = g.index(i);
      Vec f{0.0, 0.0, 0.0};
      for (long q0 = -k[0]; q0 <= k[0]; ++q0)
        for (long q1 = -k[1]; q1 <= k[1]; ++q1)
          for (long q2 = -k[2]; q2 <= k[2]; ++q2) {
            if (q0 == 0 && q1 == 0 && q2 == 0) continue;
            const std::array<long, 3> q{q0, q1, q2};
            const Image im =
                image_of(g, {static_cast<long>(ii[0]) - q0, static_cast<long>(ii[1]) - q1,
                             static_cast<long>(ii[2]) - q2});
            if (!im.exists || mass_[im.cell] == 0.0) continue;
            const std::size_t j = im.cell;
            Vec s{0.0, 0.0, 0.0};
            double ws = 0.0;
            for (int a = 0; a < dim_; ++a) s[a] = static_cast<double>(q[a]) * g.spacing[a];
            const double v = w_.derivative_over_r(s);  // grad W = v s
            const double ac = k_.pressure_over_rho2(rb[i]) + k_.pressure_over_rho2(rb[j]);
            const double mu = k_.viscosity(rb[i]) + k_.viscosity(rb[j]);
            Vec w{0.0, 0.0, 0.0};
            for (int a = 0; a < dim_; ++a) {
              const double uj = im.reflected[a] ? -st.u[a][j] : st.u[a][j];
              w[a] = st.u[a][i] - uj;
              ws += w[a] * s[a];
            }
            const bool pull = compression_only && ws >= 0.0;
            const double visc = pull ? 0.0 : mu / (rb[i] * rb[j]) * v;
            for (int a = 0; a < dim_; ++a) f[a] += mass_[j] * (-ac * v * s[a] + visc * w[a]);
          }
      for (int a = 0; a < dim_; ++a) force[a][i] = f[a];
    }
  }

 private:
  static std::vector<PositionKernel> position_kernels(const WendlandC2& w, int dim) {
    std::vector<PositionKernel> out{[w](const Vec& s) { return w.weight(s); }};
    for (int a = 0; a < dim; ++a)
      out.push_back([w, a](const Vec& s) { return w.derivative_over_r(s) * s[a]; });
    out.push_back([w](const Vec& s) {
      const bool self = s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0;  // u_i - u_i = 0
      return self ? 0.0 : w.derivative_over_r(s);
    });
    return out;
  }
  void masses(std::span<const double> rho) {
    if (rho.size() != conv_.grid().size())
      throw std::invalid_argument("kernel sum: rho must have one value per cell");
    const double v = conv_.grid().cell_volume();
    mass_.resize(rho.size());
    for (std::size_t c = 0; c < rho.size(); ++c) mass_[c] = rho[c] * v;
  }

  DensityAware k_;
  WendlandC2 w_;
  int dim_;
  bool viscous_;
  GridConvolution conv_;
  std::vector<std::vector<Term>> density_terms_, force_terms_;
  std::vector<std::vector<double>> fields_, results_;
  std::vector<double> mass_, rho_bar_, a_, mu_;
};

}  // namespace tapdecay::bsr::grid
