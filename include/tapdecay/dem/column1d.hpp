// The 1D column scene: N spheres stacked on a base, each touching only its neighbours below and
// above (no neighbour search). Holds the particle state as arrays and supplies the scene policy of
// the DEM loop (engine.hpp): forces, integration sweeps, energies and exact free-flight prediction.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/snapshot.hpp"
#include "tapdecay/dem/contact.hpp"
#include "tapdecay/dem/linear_spring_dashpot.hpp"
#include "tapdecay/dem/scene.hpp"

namespace tapdecay::dem {

// The column has no tangential contact: its laws are ContactLaw<Normal, NoFriction>.
template <class Law>
class ColumnScene {
 public:
  static_assert(!Law::has_history, "the 1D column has no tangential contact");
  static constexpr bool supports_free_flight = true;

  ColumnScene(int n, double diameter, double mass, double gravity, const NormalConstants& law);

  std::size_t size() const { return z_.size(); }
  double mass() const { return mass_; }
  double total_mass() const { return mass_ * static_cast<double>(z_.size()); }
  double diameter() const { return diameter_; }
  double gravity() const { return g_; }
  const NormalConstants& law() const { return law_; }

  // Static equilibrium of the linear law under gravity on a base at z = 0: the contact below
  // particle i carries the weight of the particles above it, delta = (weight above) / k (for
  // another law, a start close to rest that the relaxation settles).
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

  // Exact free flight (the loop of engine.hpp jumps over it): with no contact active and the base
  // at rest at base_position, relative motion of neighbours is linear and the lowest particle
  // follows a parabola, so the time to the next contact is known in closed form. +inf if none ever.
  double time_to_next_contact(double base_position) const;
  // Height of the lowest particle's bottom and its velocity after a free flight of tau (what the
  // jump checks against a moving base, engine.hpp).
  double lowest_velocity(double tau) const { return v_[0] - g_ * tau; }
  double lowest_bottom(double tau) const {
    return z_[0] + v_[0] * tau - 0.5 * g_ * tau * tau - radius_;
  }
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

  // A checkpoint's state (core/snapshot.hpp): positions, velocities, the accelerations of the last
  // force evaluation and the contact states (new collisions are counted against them).
  void save(core::Snapshot& s) const {
    s.put("scene.z", z_), s.put("scene.v", v_), s.put("scene.a", a_);
    s.put("scene.touching", touching_);
  }
  void restore(const core::Snapshot& s) {
    const std::size_t n = z_.size();
    s.get("scene.z", z_), s.get("scene.v", v_), s.get("scene.a", a_);
    s.get("scene.touching", touching_);
    if (z_.size() != n || v_.size() != n || a_.size() != n || touching_.size() != n)
      throw InputError({"checkpoint: the column's state is of another size"});
  }

 private:
  std::vector<double> z_, v_, a_;
  std::vector<std::uint8_t> touching_;  // contact state at the last evaluation: 0 base, i+1 pair
  double diameter_, radius_, mass_, g_;
  NormalConstants law_;
};

// The default law's column, compiled once (src/dem/column1d.cpp).
using Column1D = ColumnScene<ContactLaw<LinearSpringDashpot, NoFriction>>;
extern template class ColumnScene<ContactLaw<LinearSpringDashpot, NoFriction>>;
static_assert(Scene<Column1D>);

template <class Law>
ColumnScene<Law>::ColumnScene(int n, double diameter, double mass, double gravity,
                              const NormalConstants& law)
    : z_(n),
      v_(n, 0.0),
      a_(n, -gravity),
      touching_(n, 0),
      diameter_(diameter),
      radius_(0.5 * diameter),
      mass_(mass),
      g_(gravity),
      law_(law) {}

template <class Law>
void ColumnScene<Law>::place_at_equilibrium() {
  const std::size_t n = z_.size();
  const double weight = mass_ * g_;
  z_[0] = radius_ - static_cast<double>(n) * weight / law_.wall.stiffness;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double carried = static_cast<double>(n - 1 - i) * weight;
    z_[i + 1] = z_[i] + diameter_ - carried / law_.pair.stiffness;
  }
  std::fill(v_.begin(), v_.end(), 0.0);
  compute_forces({});
}

template <class Law>
void ColumnScene<Law>::place_touching() {
  for (std::size_t i = 0; i < z_.size(); ++i) z_[i] = radius_ + static_cast<double>(i) * diameter_;
  std::fill(v_.begin(), v_.end(), 0.0);
  compute_forces({});
}

template <class Law>
void ColumnScene<Law>::set_velocities(double v) {
  std::fill(v_.begin(), v_.end(), v);
}

template <class Law>
ContactSweep ColumnScene<Law>::compute_forces(const BaseState& base) {
  ContactSweep s;
  const std::size_t n = z_.size();
  const double inv_m = 1.0 / mass_;
  const bool clip = law_.clip_attractive;
  std::fill(a_.begin(), a_.end(), -g_);
  // Base contact (index 0): only the lowest particle can reach the base in a 1D column.
  {
    const double delta = radius_ - (z_[0] - base.position);
    const bool on = delta > 0.0;
    if (on) {
      const double f = Law::normal(law_.wall, delta, v_[0] - base.velocity, clip, s.elastic_energy);
      a_[0] += f * inv_m;
      ++s.active;
      s.base_contact = true;
      s.new_wall += touching_[0] == 0;
      if (delta > s.max_overlap) {
        s.max_overlap = delta;
        s.max_overlap_index = 0;
      }
    }
    touching_[0] = on;
  }
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double delta = diameter_ - (z_[i + 1] - z_[i]);
    const bool on = delta > 0.0;
    if (on) {
      const double f = Law::normal(law_.pair, delta, v_[i + 1] - v_[i], clip, s.elastic_energy);
      a_[i + 1] += f * inv_m;
      a_[i] -= f * inv_m;
      ++s.active;
      s.new_pair += touching_[i + 1] == 0;
      if (delta > s.max_overlap) {
        s.max_overlap = delta;
        s.max_overlap_index = static_cast<int>(i + 1);
      }
    }
    touching_[i + 1] = on;
  }
  return s;
}

template <class Law>
void ColumnScene<Law>::sums(double& sum_v2, double& sum_z, double& sum_v) const {
  sum_v2 = sum_z = sum_v = 0.0;
  for (std::size_t i = 0; i < z_.size(); ++i) {
    sum_v2 += v_[i] * v_[i];
    sum_z += z_[i];
    sum_v += v_[i];
  }
}

template <class Law>
double ColumnScene<Law>::time_to_next_contact(double base_position) const {
  double t = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < z_.size(); ++i) {
    const double closing = v_[i] - v_[i + 1];  // > 0: the gap shrinks
    if (closing > 0.0) t = std::min(t, (z_[i + 1] - z_[i] - diameter_) / closing);
  }
  // Lowest particle: h(tau) = h0 + v tau - g tau^2/2 reaches 0 at its positive root.
  const double h0 = z_[0] - radius_ - base_position;
  const double v0 = v_[0];
  double tb = std::numeric_limits<double>::infinity();
  if (g_ > 0.0) {
    tb = (v0 + std::sqrt(std::max(0.0, v0 * v0 + 2.0 * g_ * h0))) / g_;
  } else if (v0 < 0.0) {
    tb = h0 / -v0;
  }
  return std::max(0.0, std::min(t, tb));
}

template <class Law>
void ColumnScene<Law>::advance_ballistic(double tau) {
  const double dz = -0.5 * g_ * tau * tau;
  const double dv = -g_ * tau;
  for (std::size_t i = 0; i < z_.size(); ++i) {
    z_[i] += v_[i] * tau + dz;
    v_[i] += dv;
  }
}

template <class Law>
double ColumnScene<Law>::stability_limit() const {
  // Velocity-Verlet with the dashpot on the half-step velocity is, per mode, the leapfrog map
  // v' = (1 - h gamma) v - h omega^2 x, x' = x + h v', with trace 2 - h^2 omega^2 - h gamma and
  // determinant 1 - h gamma: stable iff h^2 omega^2 + 2 h gamma <= 4, i.e.
  // h <= (sqrt(gamma^2 + 4 omega^2) - gamma)/omega^2 (2/omega without damping). omega^2 and gamma
  // are bounded by the largest row sums of |K|/m and |C|/m (Gershgorin) over the chain.
  const double k_pp = law_.pair.stiffness, k_w = law_.wall.stiffness;
  const double c_pp = law_.pair.damping, c_w = law_.wall.damping;
  double k_row = k_w, c_row = c_w;  // N = 1: the wall contact alone
  if (z_.size() > 1) {
    k_row = std::max(k_w + 2.0 * k_pp, 4.0 * k_pp);
    c_row = std::max(c_w + 2.0 * c_pp, 4.0 * c_pp);
  }
  const double w2 = k_row / mass_, gamma = c_row / mass_;
  return (std::sqrt(gamma * gamma + 4.0 * w2) - gamma) / w2;
}

template <class Law>
std::string ColumnScene<Law>::describe_contact(int index) const {
  std::ostringstream s;
  if (index == 0)
    s << "particle 0 and the base";
  else
    s << "particles " << index - 1 << " and " << index;
  return s.str();
}

template <class Law>
std::string ColumnScene<Law>::diagnose(double max_overlap) const {
  std::ostringstream s;
  for (std::size_t i = 0; i < z_.size(); ++i)
    if (!std::isfinite(z_[i]) || !std::isfinite(v_[i])) {
      s << "particle " << i << " has a non-finite state (z = " << z_[i] << " m, v = " << v_[i]
        << " m/s)";
      return s.str();
    }
  for (std::size_t i = 0; i + 1 < z_.size(); ++i) {
    const double delta = diameter_ - (z_[i + 1] - z_[i]);
    if (delta > max_overlap) {
      s << "particles " << i << " and " << i + 1 << " overlap by " << delta / diameter_ << " d";
      return s.str();
    }
  }
  return {};
}

}  // namespace tapdecay::dem
