// collisional: elastic bodies that touch through surface contacts (docs/bsr.md, "collisional").
//
// The continuum is the column's material labelled by its mass coordinate M (in 1D the material
// never reorders, so M = integral_0^z rho dz is a function of the state): the material of particle
// p is M in [p m, (p + 1) m). Inside a particle it is a Kelvin-Voigt body, modulus E (1D: a
// force) and viscosity eta: rho (u_t + u u_z) = -rho g + d sigma/dz, sigma = E (rho_c/rho - 1)
// + eta (strain rate), both signs (cohesion);
// between particles p and p + 1 it touches through a surface contact at M = (p + 1) m, the DEM law
// of Eq. 3-4 with a dashpot that acts only while the surfaces approach:
//   f = k delta + zeta max(-v_n, 0)   for delta > 0, else 0,   E_c = k delta^2/2,
// delta the overlap of the two surfaces, v_n their normal velocity (> 0 separating). The base is
// the same contact with k_w, zeta_w at the column's lowest surface. The dashpot never acts in
// tension (separating material) or at rest, and only in a contact; with it acting only while
// delta grows, the restitution of a contact of reduced mass m_r is (closed form, docs/bsr.md)
//   e(beta) = exp(-(beta/sqrt(1 - beta^2)) atan(sqrt(1 - beta^2)/beta))   (beta < 1),
//   beta = zeta/(2 sqrt(k m_r)),
// inverted here for zeta from eps (pair: m_r = m/2; base: m_r = m). k and k_w are the DEM's (Eq.
// 3). A rigid body gives e exactly; an elastic one, e to O(1/R^2) with R the ratio of the body's
// lowest free-free frequency pi sqrt(E/(m d)) to the pair contact's sqrt(2 k/m) (the `rigidity`);
// eta gives that mode the damping ratio `body_damping`.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"

namespace tapdecay::bsr {

// The restitution of a linear spring k with a dashpot zeta that acts only during compression, at
// damping ratio beta = zeta/(2 sqrt(k m_r)): the compression is the damped oscillator up to the
// largest overlap delta_max (at t_1, where d delta/dt = 0), the expansion the undamped spring, so
// e = omega_0 delta_max/v_0. Underdamped (beta < 1): delta = (v_0/omega_d) e^{-b t} sin(omega_d
// t), t_1 = atan(omega_d/b)/omega_d, e = e^{-b t_1}; overdamped: delta = v_0 (e^{r_1 t} - e^{r_2
// t})/(r_1 - r_2), t_1 = ln(r_2/r_1)/(r_1 - r_2). Decreasing from 1 (beta = 0) to 0 (beta -> inf).
inline double one_sided_dashpot_restitution(double beta) {
  if (!(beta > 0.0)) return 1.0;
  if (beta < 1.0) {
    const double wd = std::sqrt((1.0 - beta) * (1.0 + beta));
    return std::exp(-(beta / wd) * std::atan2(wd, beta));
  }
  if (beta == 1.0) return std::exp(-1.0);
  const double s = std::sqrt((beta - 1.0) * (beta + 1.0));  // in units of omega_0
  const double r1 = -1.0 / (beta + s), r2 = -(beta + s);    // r1 = -(beta - s), stably
  const double t1 = std::log(r2 / r1) / (r1 - r2);
  return (std::exp(r1 * t1) - std::exp(r2 * t1)) / (r1 - r2);
}

// The damping ratio beta whose one-sided restitution is eps, 0 < eps <= 1 (bisection in ln beta:
// e(beta) is monotone; 1 ulp of eps).
inline double one_sided_damping_ratio(double eps) {
  if (!(eps < 1.0)) return 0.0;
  double lo = 1e-12, hi = 1e12;  // e(1e-12) = 1 - 1.6e-12, e(1e12) ~ 5e-13
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(lo * hi);
    (one_sided_dashpot_restitution(mid) > eps ? lo : hi) = mid;
    if (hi / lo < 1.0 + 1e-15) break;
  }
  return std::sqrt(lo * hi);
}

// zeta from eps for a contact of stiffness k and reduced mass m_r.
inline double one_sided_damping(double stiffness, double reduced_mass, double eps) {
  return 2.0 * one_sided_damping_ratio(eps) * std::sqrt(stiffness * reduced_mass);
}

// A linear spring k with a dashpot zeta acting only while the surfaces approach and overlap
// (Eq. 3-4 with the one-sided dashpot): overlap delta, separating velocity v_n (> 0 apart); the
// force is on the upper surface, > 0 pushing the surfaces apart.
struct OneSidedContact {
  double stiffness = 0.0, damping = 0.0;

  double force(double delta, double v_n) const {
    return delta > 0.0 ? stiffness * delta + damping * std::max(-v_n, 0.0) : 0.0;
  }
  double conservative(double delta) const { return delta > 0.0 ? stiffness * delta : 0.0; }
  double viscous(double delta, double v_n) const {
    return delta > 0.0 ? damping * std::max(-v_n, 0.0) : 0.0;
  }
  double energy(double delta) const { return delta > 0.0 ? 0.5 * stiffness * delta * delta : 0.0; }
  // The closed-form restitution of this contact on a rigid reduced mass m_r.
  double restitution(double reduced_mass) const {
    return one_sided_dashpot_restitution(0.5 * damping / std::sqrt(stiffness * reduced_mass));
  }
};

class Collisional {
 public:
  static constexpr std::string_view name = "collisional";
  static constexpr std::string_view summary =
      "elastic bodies (modulus from the rigidity) with surface contacts k_n, one-sided dashpot "
      "from eps (Lagrangian grid)";

  struct Parameters {
    double stiffness = 0.0;       // k of a particle-particle contact, N/m
    double damping = 0.0;         // zeta of the one-sided dashpot, kg/s
    double wall_stiffness = 0.0;  // k_w of the base contact, N/m
    double wall_damping = 0.0;    // zeta_w, kg/s
    double mass = 0.0;            // m, kg
    double diameter = 0.0;        // d, m
    double rigidity = 30.0;       // R: the body's lowest frequency over the contact's
    double body_damping = 1.0;    // damping ratio of the body's lowest mode (Kelvin-Voigt)

    static Parameters from_material(const Material& m) {
      const NormalContact c = pair_contact(m), w = wall_contact(m);
      return {c.stiffness,
              one_sided_damping(c.stiffness, reduced_mass(m.mass, m.mass), m.restitution),
              w.stiffness,
              one_sided_damping(w.stiffness, wall_reduced_mass(m.mass), m.wall_restitution),
              m.mass,
              m.diameter,
              30.0,
              1.0};
    }
    static constexpr std::array<ParameterField<Parameters>, 8> fields() {
      return {{{"stiffness", &Parameters::stiffness, "N/m",
                "k of the particle contact; default: the DEM's k_n (m_ij = m/2)"},
               {"damping", &Parameters::damping, "kg/s",
                "zeta of the one-sided dashpot; default: restitution eps at m_ij = m/2"},
               {"wall_stiffness", &Parameters::wall_stiffness, "N/m",
                "k_w of the base contact; default: the DEM's (m_ij = m)"},
               {"wall_damping", &Parameters::wall_damping, "kg/s",
                "zeta_w of the base's one-sided dashpot; default: restitution eps_w at m_ij = m"},
               {"mass", &Parameters::mass, "kg", "m, a particle's mass; default: m"},
               {"diameter", &Parameters::diameter, "m", "d, a particle's length; default: d"},
               {"rigidity", &Parameters::rigidity, "",
                "R = pi sqrt(E/(m d)) / sqrt(2 k/m): body modulus E = 2 R^2 k d/pi^2; default "
                "30"},
               {"body_damping", &Parameters::body_damping, "",
                "damping ratio of the body's lowest mode (Kelvin-Voigt viscosity eta = 2 zeta_b "
                "E/omega_1); 0: an ideally elastic body; default 1"}}};
    }
    std::vector<std::string> problems() const {
      std::vector<std::string> p;
      check_positive(p, "stiffness", stiffness);
      check_positive(p, "damping", damping, true);
      check_positive(p, "wall_stiffness", wall_stiffness);
      check_positive(p, "wall_damping", wall_damping, true);
      check_positive(p, "mass", mass);
      check_positive(p, "diameter", diameter);
      check_positive(p, "rigidity", rigidity);
      check_positive(p, "body_damping", body_damping, true);
      return p;
    }
  };

  explicit Collisional(const Parameters& p) : p_(p) { require_valid(name, p.problems()); }
  const Parameters& parameters() const { return p_; }

  // E, N: the body's lowest free-free mode pi sqrt(E/(m d)) is R times the pair contact's
  // undamped frequency sqrt(k/(m/2)).
  double body_modulus() const {
    return 2.0 * p_.rigidity * p_.rigidity * p_.stiffness * p_.diameter /
           (std::numbers::pi * std::numbers::pi);
  }
  // omega_1 = pi sqrt(E/(m d)), the body's lowest free-free frequency, and the body's Kelvin-Voigt
  // viscosity eta = 2 zeta_b E/omega_1 (N s: sigma = E strain + eta strain rate), which gives the
  // lowest mode the damping ratio zeta_b (and every higher mode more).
  double body_frequency() const {
    return std::numbers::pi * std::sqrt(body_modulus() / (p_.mass * p_.diameter));
  }
  double body_viscosity() const {
    return 2.0 * p_.body_damping * body_modulus() / body_frequency();
  }
  // The particle contact (m_r = m/2) and the base contact (m_r = m): one law, two constants.
  OneSidedContact particle_contact() const { return {p_.stiffness, p_.damping}; }
  OneSidedContact base_contact() const { return {p_.wall_stiffness, p_.wall_damping}; }
  double contact_force(double delta, double v_n) const {
    return particle_contact().force(delta, v_n);
  }
  double contact_conservative(double delta) const { return particle_contact().conservative(delta); }
  double contact_viscous(double delta, double v_n) const {
    return particle_contact().viscous(delta, v_n);
  }
  double contact_energy(double delta) const { return particle_contact().energy(delta); }
  double wall_force(double delta, double v_n) const { return base_contact().force(delta, v_n); }
  double wall_conservative(double delta) const { return base_contact().conservative(delta); }
  double wall_viscous(double delta, double v_n) const { return base_contact().viscous(delta, v_n); }
  double wall_energy(double delta) const { return base_contact().energy(delta); }

  // The restitution of a rigid pair (m_r = m/2) and of a rigid body on the base (m_r = m): the
  // closed form above. The reference of the resolution study (bench/bsr_restitution.cpp).
  double pair_restitution() const { return particle_contact().restitution(0.5 * p_.mass); }
  double wall_restitution() const { return base_contact().restitution(p_.mass); }

  // Long-wave limit of a packed column (contacts and bodies in series): the pressure
  // K_eff (rho/rho_c - 1) in compression, 0 in tension, 1/K_eff = 1/(k d) + 1/E.
  double long_wave_modulus() const {
    return 1.0 / (1.0 / (p_.stiffness * p_.diameter) + 1.0 / body_modulus());
  }

 private:
  Parameters p_;
};

}  // namespace tapdecay::bsr
