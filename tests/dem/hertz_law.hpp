// A second normal law, for the tests only: the elastic Hertz contact f_n = k_h delta^(3/2) (no
// dashpot), composed with the scenes' tangential sub-models as any registered law would be.
#pragma once

#include <cmath>
#include <numbers>
#include <string_view>

#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/contact.hpp"

namespace tapdecay::dem::testing {

// Hertz (elastic): NormalContact::stiffness holds k_h (N/m^(3/2)); damping and restitution are not
// used.
struct ElasticHertz {
  static constexpr std::string_view name = "elastic_hertz";

  static double force(const NormalContact& c, double delta, double /*v_n*/, bool /*clip*/) {
    return c.stiffness * delta * std::sqrt(delta);
  }
  // The work of the force: 2/5 k_h delta^(5/2).
  static double energy(const NormalContact& c, double delta) {
    return 0.4 * c.stiffness * delta * delta * std::sqrt(delta);
  }
  // k_h for which a head-on impact of reduced mass m_ij at 1 m/s lasts contact_time:
  // t_c = 2 J delta_max / v with 1/2 m_ij v^2 = 2/5 k_h delta_max^(5/2) and
  // J = int_0^1 (1 - x^(5/2))^(-1/2) dx = 2/5 B(2/5, 1/2).
  static NormalContact constants(double reduced_mass, double /*restitution*/, double contact_time) {
    const double j = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    const double v = 1.0, delta_max = contact_time * v / (2.0 * j);
    return {1.25 * reduced_mass * v * v / std::pow(delta_max, 2.5), 0.0};
  }
};

}  // namespace tapdecay::dem::testing
