// pure_bsr: the DEM pair law per unit mass of both partners (docs/bsr.md, "pure_bsr").
//
//   Theta(s, w) = [k_n (d - |s|) sgn(s) - zeta_n w] / m^2   for 0 < |s| < d, 0 otherwise,
//   phi(s)      = k_n (d - |s|)^2 / (2 m^2),
// with k_n, zeta_n of a particle pair (m_ij = m/2). Nodes of mass m at spacing < d feel exactly the
// DEM pair force. Long-wave limit: a gas, p = k_n d^3 rho^2 / (6 m^2), mu = zeta_n d^3 rho^2/(3
// m^2).
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"

namespace tapdecay::bsr {

class PureBsr {
 public:
  static constexpr std::string_view name = "pure_bsr";
  static constexpr std::string_view summary =
      "DEM pair law per unit mass^2: spring k_n (d - |s|) and dashpot zeta_n over |s| < d";
  static constexpr KernelKind kind = KernelKind::pair;
  static constexpr bool needs_smoothed_density = false;
  static constexpr bool translation_invariant = true;

  struct Parameters {
    double stiffness = 0.0;  // k_n of a particle pair, N/m
    double damping = 0.0;    // zeta_n of a particle pair, kg/s
    double range = 0.0;      // d: the spring and dashpot act for |s| < d, m
    double mass = 0.0;       // m: Theta is the pair force divided by m^2, kg

    static Parameters from_material(const Material& m) {
      const NormalContact c = pair_contact(m);
      return {c.stiffness, c.damping, m.diameter, m.mass};
    }
    static constexpr std::array<ParameterField<Parameters>, 4> fields() {
      return {
          {{"stiffness", &Parameters::stiffness, "N/m", "k_n; default: pair value (m_ij = m/2)"},
           {"damping", &Parameters::damping, "kg/s", "zeta_n; default: pair value"},
           {"range", &Parameters::range, "m", "d, the support of the kernel; default: d"},
           {"mass", &Parameters::mass, "kg", "m, Theta = pair force / m^2; default: m"}}};
    }
    std::vector<std::string> problems() const {
      std::vector<std::string> p;
      check_positive(p, "stiffness", stiffness);
      check_positive(p, "damping", damping, true);
      check_positive(p, "range", range);
      check_positive(p, "mass", mass);
      return p;
    }
  };

  explicit PureBsr(const Parameters& p) : p_(p) {
    require_valid(name, p.problems());
    m2_ = p.mass * p.mass;
  }
  const Parameters& parameters() const { return p_; }
  Capabilities capabilities() const {
    return {kind, p_.range, needs_smoothed_density, translation_invariant, p_.damping > 0.0};
  }

  // The DEM force on the upper partner, f = k_n delta - zeta_n v_n with delta = d - s, divided by
  // m^2; the same operations as dem::LinearSpringDashpot::force, so m^2 Theta is that force.
  double theta(double s, double w, double = 0.0, double = 0.0) const {
    const double a = std::abs(s);
    if (a >= p_.range || a == 0.0) return 0.0;
    const double f = s > 0.0 ? p_.stiffness * (p_.range - a) - p_.damping * w
                             : -(p_.stiffness * (p_.range - a) - p_.damping * (-w));
    return f / m2_;
  }
  double theta_conservative(double s, double = 0.0, double = 0.0) const {
    const double a = std::abs(s);
    if (a >= p_.range || a == 0.0) return 0.0;
    return std::copysign(p_.stiffness * (p_.range - a), s) / m2_;
  }
  double theta_viscous(double s, double w, double = 0.0, double = 0.0) const {
    const double a = std::abs(s);
    if (a >= p_.range || a == 0.0) return 0.0;
    return -p_.damping * w / m2_;
  }
  double pair_potential(double s) const {
    const double a = std::abs(s);
    if (a >= p_.range) return 0.0;
    const double delta = p_.range - a;
    return 0.5 * p_.stiffness * delta * delta / m2_;
  }

  // Long-wave limit (docs/bsr.md): M1 = integral s f ds = k d^3/(3 m^2), p = M1 rho^2/2;
  // M2 = integral s^2 c ds = 2 zeta d^3/(3 m^2), mu = M2 rho^2/2.
  double conservative_moment() const {
    return p_.stiffness * p_.range * p_.range * p_.range / (3.0 * m2_);
  }
  double viscous_moment() const {
    return 2.0 * p_.damping * p_.range * p_.range * p_.range / (3.0 * m2_);
  }
  double long_wave_pressure(double rho) const { return 0.5 * conservative_moment() * rho * rho; }
  double long_wave_viscosity(double rho) const { return 0.5 * viscous_moment() * rho * rho; }

 private:
  Parameters p_;
  double m2_ = 1.0;
};

static_assert(PairKernel<PureBsr>);

}  // namespace tapdecay::bsr
