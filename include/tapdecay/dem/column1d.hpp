// The 1D column scene: N spheres stacked on a base, each touching only its neighbours below and
// above (no neighbour search). Holds the particle state as arrays and supplies the scene policy of
// the DEM loop (engine.hpp): forces, integration sweeps, energies and exact free-flight prediction.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tapdecay/core/physics.hpp"

namespace tapdecay::dem {

// Linear spring-dashpot normal law (Eq. 1, 3, 4) with constants computed per contact type from that
// contact's reduced mass: pair (m_ij = m/2) and wall (m_ij = m).
struct LinearSpringDashpot {
  NormalContact pair;
  NormalContact wall;
  bool clip_attractive = false;

  // Force along n on the particle above (n points from the lower body to the upper one) for overlap
  // delta > 0 and normal relative velocity v_n = v_upper - v_lower.
  static double force(const NormalContact& c, double delta, double v_n, bool clip) {
    const double f = c.stiffness * delta - c.damping * v_n;
    return (clip && f < 0.0) ? 0.0 : f;
  }
};

struct BaseState {
  double position = 0.0;
  double velocity = 0.0;
};

// What one force evaluation found.
struct ContactSweep {
  double elastic_energy = 0.0;  // sum of 1/2 k delta^2 over active contacts, J
  int active = 0;               // active contacts (pairs and base)
  int new_pair = 0;             // pair contacts that opened since the previous evaluation
  int new_wall = 0;
  bool base_contact = false;
  double max_overlap = 0.0;    // largest overlap, m
  int max_overlap_index = -1;  // contact index: 0 base, i+1 pair (i, i+1)
};

class Column1D {
 public:
  static constexpr bool supports_free_flight = true;

  Column1D(int n, double diameter, double mass, double gravity, LinearSpringDashpot law);

  std::size_t size() const { return z_.size(); }
  double mass() const { return mass_; }
  double total_mass() const { return mass_ * static_cast<double>(z_.size()); }
  double diameter() const { return diameter_; }
  double gravity() const { return g_; }
  const LinearSpringDashpot& law() const { return law_; }

  // Static equilibrium of the linear law under gravity on a base at z = 0: the contact below
  // particle i carries the weight of the particles above it, delta = (weight above) / k.
  void place_at_equilibrium();
  // Spheres touching at zero overlap, at rest; they settle dynamically.
  void place_touching();
  void set_velocities(double v);

  // Velocity-Verlet pieces. Accelerations include gravity. The dashpot sees the half-step velocity
  // (as in LAMMPS' velocity-Verlet), which is what the restitution test measures.
  void kick_drift(double half_dt, double dt) {
    for (std::size_t i = 0; i < z_.size(); ++i) {
      v_[i] += half_dt * a_[i];
      z_[i] += dt * v_[i];
    }
  }
  ContactSweep compute_forces(const BaseState& base);
  // Second half kick; returns the sums of v^2, z and v (kinetic and gravitational energy, centre of
  // mass), which the loop needs every step.
  void kick(double half_dt, double& sum_v2, double& sum_z, double& sum_v) {
    double s2 = 0.0, sz = 0.0, sv = 0.0;
    for (std::size_t i = 0; i < z_.size(); ++i) {
      v_[i] += half_dt * a_[i];
      s2 += v_[i] * v_[i];
      sz += z_[i];
      sv += v_[i];
    }
    sum_v2 = s2;
    sum_z = sz;
    sum_v = sv;
  }
  void sums(double& sum_v2, double& sum_z, double& sum_v) const;

  // Exact free flight (DESIGN.md section 6): with no contact active and the base at rest at
  // base_position, relative motion of neighbours is linear and the lowest particle follows a
  // parabola, so the time to the next contact is known in closed form. +inf if none ever.
  double time_to_next_contact(double base_position) const;
  // Ballistic motion for a time tau: z += v tau - g tau^2/2, v -= g tau (what velocity-Verlet does
  // step by step under gravity alone, exactly).
  void advance_ballistic(double tau);

  // Largest stable dt of velocity-Verlet for these springs and dashpots (see the .cpp for the
  // derivation); 2/omega_max without damping.
  double stability_limit() const;

  // Finds a non-finite or overlapping particle for a diagnostic; empty if the state is sane.
  std::string diagnose(double max_overlap) const;
  std::string describe_contact(int index) const;

  std::vector<double>& z() { return z_; }
  std::vector<double>& v() { return v_; }
  const std::vector<double>& z() const { return z_; }
  const std::vector<double>& v() const { return v_; }
  const std::vector<double>& a() const { return a_; }

 private:
  std::vector<double> z_, v_, a_;
  std::vector<std::uint8_t> touching_;  // contact state at the last evaluation: 0 base, i+1 pair
  double diameter_, radius_, mass_, g_;
  LinearSpringDashpot law_;
};

}  // namespace tapdecay::dem
