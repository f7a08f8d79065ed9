// collisional_eulerian: the collisional kernel's surface contacts on the Eulerian grid
// (docs/bsr.md, "collisional_eulerian"). The material of particle p is the mass coordinate M in [p
// m, (p + 1) m) of the cell densities (a function of the state in 1D); each particle is a rigid
// body whose centre of mass Z_p is the mean height of that material; neighbouring bodies touch
// through the DEM's contact with the one-sided dashpot of kernels/collisional.hpp (Eq. 3-4, the
// dashpot only while the surfaces approach), on the overlap delta = d - (Z_p+1 - Z_p), and body 0
// touches the base. The contact force acts on the body as a uniform acceleration of its material,
// so a body keeps a uniform velocity and its restitution is the closed form e(beta) = eps at any
// cell width.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"
#include "tapdecay/bsr/kernels/collisional.hpp"

namespace tapdecay::bsr {

class CollisionalEulerian {
 public:
  static constexpr std::string_view name = "collisional_eulerian";
  static constexpr std::string_view summary =
      "rigid bodies labelled by the mass coordinate, surface contacts k_n with the one-sided "
      "dashpot from eps (Eulerian grid)";

  struct Parameters {
    double stiffness = 0.0, damping = 0.0;            // k (N/m), zeta (kg/s) of a pair contact
    double wall_stiffness = 0.0, wall_damping = 0.0;  // k_w, zeta_w of the base contact
    double mass = 0.0, diameter = 0.0;                // m (kg), d (m)

    // The Lagrangian collisional kernel's defaults: the DEM's k_n, the one-sided dashpot from eps.
    static Parameters from_material(const Material& m) {
      const auto c = Collisional::Parameters::from_material(m);
      return {c.stiffness, c.damping, c.wall_stiffness, c.wall_damping, c.mass, c.diameter};
    }
    static constexpr std::array<ParameterField<Parameters>, 6> fields() {
      return {{{"stiffness", &Parameters::stiffness, "N/m",
                "k of the particle contact; default: the DEM's k_n (m_ij = m/2)"},
               {"damping", &Parameters::damping, "kg/s",
                "zeta of the one-sided dashpot; default: restitution eps at m_ij = m/2"},
               {"wall_stiffness", &Parameters::wall_stiffness, "N/m",
                "k_w of the base contact; default: the DEM's (m_ij = m)"},
               {"wall_damping", &Parameters::wall_damping, "kg/s",
                "zeta_w of the base's one-sided dashpot; default: restitution eps_w at m_ij = m"},
               {"mass", &Parameters::mass, "kg", "m, a particle's mass; default: m"},
               {"diameter", &Parameters::diameter, "m", "d, a particle's length; default: d"}}};
    }
    std::vector<std::string> problems() const {
      std::vector<std::string> p;
      check_positive(p, "stiffness", stiffness);
      check_positive(p, "damping", damping, true);
      check_positive(p, "wall_stiffness", wall_stiffness);
      check_positive(p, "wall_damping", wall_damping, true);
      check_positive(p, "mass", mass);
      check_positive(p, "diameter", diameter);
      return p;
    }
  };

  explicit CollisionalEulerian(const Parameters& p)
      : p_(p),
        contacts_(Collisional::Parameters{p.stiffness, p.damping, p.wall_stiffness, p.wall_damping,
                                          p.mass, p.diameter, 30.0, 1.0}) {
    require_valid(name, p.problems());
  }
  const Parameters& parameters() const { return p_; }
  // The contact laws (force, its parts, energy) are the Lagrangian kernel's; the body terms of
  // that kernel (rigidity, body_damping) do not enter: the bodies here are rigid.
  const Collisional& contacts() const { return contacts_; }
  Capabilities capabilities() const {
    Capabilities c;
    c.radius = p_.diameter;
    c.dissipative = p_.damping > 0.0 || p_.wall_damping > 0.0;
    return c;
  }

 private:
  Parameters p_;
  Collisional contacts_;
};

}  // namespace tapdecay::bsr
