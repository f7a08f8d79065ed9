// density_aware: an SPH-form kernel that resists compression only above close packing
// (docs/bsr.md, "density_aware").
//
//   Theta = -(P(rb_z)/rb_z^2 + P(rb_eta)/rb_eta^2) W'(s)
//           + (mu(rb_z) + mu(rb_eta)) / (rb_z rb_eta) * (W'(s)/s) * w          (Morris et al. 1997)
//   P(rho) = K (rho/rho_c - 1) for rho > rho_c, else 0;   K = k_n d (chain of springs)
//   e(rho) = integral_{rho_c}^{rho} P/r^2 dr = (K/rho_c) [ln(rho/rho_c) + rho_c/rho - 1]
//   mu(rho) = mu min(1, rho/rho_c)^p (p = 2);         mu = zeta_n d (chain of dashpots)
//   W(s) = 5/(4 r) (1 - q)^3 (1 + 3 q), q = |s|/r < 1   (1D Wendland C2, integral 1)
// rb = rho_bar, the W-smoothed density. E_pot = sum_i m_i e(rho_bar_i); the conservative force is
// exactly -(1/m_i) dE_pot/dz_i, the viscous part only dissipates. Long-wave limit:
// F = (1/rho) d/dz (-P(rho) + mu u_z).
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"

namespace tapdecay::bsr {

class DensityAware {
 public:
  static constexpr std::string_view name = "density_aware";
  static constexpr std::string_view summary =
      "SPH pressure K (rho_bar/rho_c - 1)_+ with K = k_n d, viscosity zeta_n d, Wendland C2 weight";
  static constexpr KernelKind kind = KernelKind::density;
  static constexpr bool needs_smoothed_density = true;
  static constexpr bool translation_invariant = true;
  // Default support of W in particle diameters (docs/bsr.md: the relaxed column is shorter than
  // N d by about 0.5-0.6 r, so r is kept small; Lagrangian nodes then need masses below
  // max_node_mass()).
  static constexpr double default_radius_over_d = 1.0;

  struct Parameters {
    double close_packing_density = 0.0;  // rho_c, kg/m
    double modulus = 0.0;                // K, N (1D: force)
    double viscosity = 0.0;              // mu, N s
    double radius = 0.0;                 // r, support of W, m
    // mu(rho) = mu min(1, rho/rho_c)^p, p = viscosity_exponent. Continuous: a gate at rho_c (mu
    // only above it) makes the right-hand side discontinuous and tau_r unreproducible under tiny
    // perturbations (docs/bsr.md, "Why the ramp"; docs/performance.md). p = 2 keeps mu/rho^2, hence
    // the kinematic viscosity of a dilute gas, bounded (p = 0, mu everywhere, makes the Eulerian
    // grid stiff without bound next to vacuum), and a dilute gas nearly lossless, as free-flying
    // particles.
    double viscosity_exponent = 2.0;
    // 1: the viscosity acts only between approaching material (w s < 0), as a dashpot that never
    // pulls; continuous in w (the force is proportional to w). 0 (default): also in tension.
    double compression_only = 0.0;

    static Parameters from_material(const Material& m) {
      const NormalContact c = pair_contact(m);
      return {bsr::close_packing_density(m),
              c.stiffness * m.diameter,
              c.damping * m.diameter,
              default_radius_over_d * m.diameter,
              2.0,
              0.0};
    }
    static constexpr std::array<ParameterField<Parameters>, 6> fields() {
      return {{{"close_packing_density", &Parameters::close_packing_density, "kg/m",
                "rho_c, above which the pressure acts; default: m/d"},
               {"modulus", &Parameters::modulus, "N", "K, P = K (rho/rho_c - 1); default: k_n d"},
               {"viscosity", &Parameters::viscosity, "N s", "mu; default: zeta_n d"},
               {"radius", &Parameters::radius, "m", "r, support of the weight W; default: d"},
               {"viscosity_exponent", &Parameters::viscosity_exponent, "",
                "p in mu(rho) = mu min(1, rho/rho_c)^p; 0: mu everywhere; default: 2"},
               {"compression_only", &Parameters::compression_only, "",
                "1: the viscosity acts only between approaching material; default 0"}}};
    }
    std::vector<std::string> problems() const {
      std::vector<std::string> p;
      check_positive(p, "close_packing_density", close_packing_density);
      check_positive(p, "modulus", modulus);
      check_positive(p, "viscosity", viscosity, true);
      check_positive(p, "radius", radius);
      check_positive(p, "viscosity_exponent", viscosity_exponent, true);
      if (compression_only != 0.0 && compression_only != 1.0)
        p.push_back("compression_only = " + std::to_string(compression_only) + " must be 0 or 1");
      return p;
    }
  };

  explicit DensityAware(const Parameters& p) : p_(p) {
    require_valid(name, p.problems());
    inv_r_ = 1.0 / p.radius;
    w0_ = 1.25 * inv_r_;
    d0_ = -15.0 * inv_r_ * inv_r_ * inv_r_;
  }
  const Parameters& parameters() const { return p_; }
  Capabilities capabilities() const {
    return {kind, p_.radius, needs_smoothed_density, translation_invariant, p_.viscosity > 0.0};
  }

  // The smoothing weight and its derivative; W'(s)/s, which is finite at s = 0.
  double weight(double s) const {
    const double q = std::abs(s) * inv_r_;
    if (q >= 1.0) return 0.0;
    const double a = 1.0 - q;
    return w0_ * a * a * a * (1.0 + 3.0 * q);
  }
  double weight_derivative(double s) const { return s * weight_derivative_over_s(s); }
  double weight_derivative_over_s(double s) const {
    const double q = std::abs(s) * inv_r_;
    if (q >= 1.0) return 0.0;
    const double a = 1.0 - q;
    return d0_ * a * a;
  }

  // A Lagrangian node heavier than this is "compressed" by itself (m_i W(0) > rho_c: it repels
  // every neighbour at any spacing); nodes must be lighter, i.e. spaced below r/1.25 at rho_c.
  double max_node_mass() const { return p_.close_packing_density / w0_; }

  double pressure(double rho) const {
    const double x = rho / p_.close_packing_density;
    return x > 1.0 ? p_.modulus * (x - 1.0) : 0.0;
  }
  // P/rho^2 = de/drho; 0 at and below rho_c (so vacuum never divides by zero).
  double pressure_over_rho2(double rho) const {
    return rho > p_.close_packing_density ? pressure(rho) / (rho * rho) : 0.0;
  }
  // e(rho) = (K/rho_c) [ln(1 + x) - x/(1 + x)], x = rho/rho_c - 1 > 0 (series for small x, where
  // the closed form cancels: sum_{n>=2} (-1)^n (n - 1)/n x^n).
  double internal_energy(double rho) const {
    const double x = rho / p_.close_packing_density - 1.0;
    if (!(x > 0.0)) return 0.0;
    double bracket;
    if (x < 1e-2) {
      bracket = 0.0;
      double xn = -x;
      for (int n = 2; n <= 10; ++n) {
        xn *= -x;  // (-1)^n x^n
        bracket += (n - 1.0) / n * xn;
      }
    } else {
      bracket = std::log1p(x) - x / (1.0 + x);
    }
    return p_.modulus / p_.close_packing_density * bracket;
  }
  double viscosity(double rho) const {
    if (!(rho > 0.0)) return 0.0;
    if (rho >= p_.close_packing_density || p_.viscosity_exponent == 0.0) return p_.viscosity;
    const double x = rho / p_.close_packing_density;
    return p_.viscosity *
           (p_.viscosity_exponent == 2.0 ? x * x : std::pow(x, p_.viscosity_exponent));
  }

  double theta_conservative(double s, double rho_z, double rho_eta) const {
    const double a = pressure_over_rho2(rho_z) + pressure_over_rho2(rho_eta);
    return a == 0.0 ? 0.0 : -a * weight_derivative(s);
  }
  double theta_viscous(double s, double w, double rho_z, double rho_eta) const {
    const double mu = viscosity(rho_z) + viscosity(rho_eta);
    if (mu == 0.0 || !(rho_z > 0.0) || !(rho_eta > 0.0)) return 0.0;
    if (p_.compression_only != 0.0 && w * s >= 0.0) return 0.0;  // separating: no pull
    return mu / (rho_z * rho_eta) * weight_derivative_over_s(s) * w;
  }
  double theta(double s, double w, double rho_z, double rho_eta) const {
    return theta_conservative(s, rho_z, rho_eta) + theta_viscous(s, w, rho_z, rho_eta);
  }

  double long_wave_pressure(double rho) const { return pressure(rho); }
  double long_wave_viscosity(double rho) const { return viscosity(rho); }

 private:
  Parameters p_;
  double inv_r_ = 1.0, w0_ = 0.0, d0_ = 0.0;
};

static_assert(DensityKernel<DensityAware>);

}  // namespace tapdecay::bsr
