// Physics shared by every engine (docs/model.md, "Contact law"): particle mass, reduced mass and
// the linear spring-dashpot normal contact of Eq. 1, 3, 4.
#pragma once

#include <cmath>
#include <numbers>

namespace tapdecay {

// Mass of a sphere of diameter d (m) and density rho (kg/m^3).
inline double sphere_mass(double diameter, double density) {
  return density * std::numbers::pi * diameter * diameter * diameter / 6.0;
}

// m_ij = m_i m_j/(m_i + m_j) (Sec. II A). A wall has infinite mass: m_ij = m_i, use
// wall_reduced_mass.
inline double reduced_mass(double m_i, double m_j) {
  return m_i * m_j / (m_i + m_j);
}
inline double wall_reduced_mass(double m_i) {
  return m_i;
}

// Normal spring k_n and dashpot zeta_n of one contact, from that contact's reduced mass, its
// restitution eps and the contact duration t_c. Eq. 3 is printed with a minus sign; the plus sign
// used here is the one for which a damped oscillator of reduced mass m_ij has half-period t_c and
// restitution eps (omega_d^2 = k/m_ij - (zeta/2 m_ij)^2 = (pi/t_c)^2). See docs/model.md.
struct NormalContact {
  double stiffness = 0.0;  // k_n, N/m (Eq. 3)
  double damping = 0.0;    // zeta_n, kg/s (Eq. 4)

  static NormalContact from_restitution(double reduced_mass, double restitution,
                                        double contact_time) {
    const double log_eps = std::log(restitution);
    const double w = std::numbers::pi / contact_time;
    const double l = log_eps / contact_time;
    return {reduced_mass * (w * w + l * l), -2.0 * reduced_mass * l};
  }
};

}  // namespace tapdecay
