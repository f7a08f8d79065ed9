// The linear spring-dashpot normal law of Eq. 1, 3, 4: the paper's contact, and the default one.
#pragma once

#include <string_view>

#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/contact.hpp"

namespace tapdecay::dem {

// f_n = k_n delta - zeta_n v_n (Eq. 1) with k_n and zeta_n from the contact's reduced mass, its
// restitution and the contact time (Eq. 3, 4; NormalContact). The type also holds a case's
// constants (NormalConstants), as its callers have always built them.
struct LinearSpringDashpot : NormalConstants {
  static constexpr std::string_view name = "linear_spring_dashpot";

  // Force along n on the body n points to (n from the lower body to the upper one in a column) for
  // overlap delta > 0 and normal relative velocity v_n of that body (Eq. 1).
  static double force(const NormalContact& c, double delta, double v_n, bool clip) {
    const double f = c.stiffness * delta - c.damping * v_n;
    return (clip && f < 0.0) ? 0.0 : f;
  }
  // 1/2 k_n delta^2.
  static double energy(const NormalContact& c, double delta) {
    return 0.5 * c.stiffness * delta * delta;
  }
  // Eq. 3, 4.
  static NormalContact constants(double reduced_mass, double restitution, double contact_time) {
    return NormalContact::from_restitution(reduced_mass, restitution, contact_time);
  }
};

}  // namespace tapdecay::dem
