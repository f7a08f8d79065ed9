// The base (wall) kernel: the DEM base law per unit mass (docs/bsr.md, "The base").
//
// The base at z_b(t), velocity v_b, acts on the mass at height h = z - z_b with w = u - v_b:
//   Theta_w(h, w) = [k_w (h_c - h) - zeta_w w] / m  for h < h_c = d/2, 0 otherwise (N/kg),
//   phi_w(h)      = k_w (h_c - h)^2 / (2 m)         (J/kg; E_wall = sum_i m_i phi_w(h_i)),
// k_w, zeta_w from the wall's reduced mass m_ij = m and eps_w. A node of mass m feels exactly the
// DEM base force. Not a member of AnyKernel: every interior kernel uses this base.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"

namespace tapdecay::bsr {

class WallKernel {
 public:
  static constexpr std::string_view name = "wall";

  struct Parameters {
    double stiffness = 0.0;         // k_w, N/m
    double damping = 0.0;           // zeta_w, kg/s
    double mass = 0.0;              // m: Theta_w is the base force on a particle divided by m, kg
    double contact_distance = 0.0;  // h_c: acts for h < h_c, m

    static Parameters from_material(const Material& m) {
      const NormalContact c = wall_contact(m);
      return {c.stiffness, c.damping, m.mass, 0.5 * m.diameter};
    }
    static constexpr std::array<ParameterField<Parameters>, 4> fields() {
      return {{{"stiffness", &Parameters::stiffness, "N/m", "k_w; default: wall value (m_ij = m)"},
               {"damping", &Parameters::damping, "kg/s", "zeta_w; default: wall value, eps_w"},
               {"mass", &Parameters::mass, "kg", "m; default: m"},
               {"contact_distance", &Parameters::contact_distance, "m",
                "h_c, the base acts on mass below z_b + h_c; default: d/2"}}};
    }
    std::vector<std::string> problems() const {
      std::vector<std::string> p;
      check_positive(p, "stiffness", stiffness);
      check_positive(p, "damping", damping, true);
      check_positive(p, "mass", mass);
      check_positive(p, "contact_distance", contact_distance, true);
      return p;
    }
  };

  explicit WallKernel(const Parameters& p) : p_(p) { require_valid(name, p.problems()); }
  const Parameters& parameters() const { return p_; }
  double support() const { return p_.contact_distance; }
  bool dissipative() const { return p_.damping > 0.0; }

  // Force per unit mass on the mass at height h, relative velocity w = u - v_b (N/kg).
  double theta(double h, double w) const {
    if (h >= p_.contact_distance) return 0.0;
    return (p_.stiffness * (p_.contact_distance - h) - p_.damping * w) / p_.mass;
  }
  double theta_conservative(double h) const {
    if (h >= p_.contact_distance) return 0.0;
    return p_.stiffness * (p_.contact_distance - h) / p_.mass;
  }
  double theta_viscous(double h, double w) const {
    if (h >= p_.contact_distance) return 0.0;
    return -p_.damping * w / p_.mass;
  }
  double potential(double h) const {
    if (h >= p_.contact_distance) return 0.0;
    const double delta = p_.contact_distance - h;
    return 0.5 * p_.stiffness * delta * delta / p_.mass;
  }

 private:
  Parameters p_;
};

}  // namespace tapdecay::bsr
