#include "tapdecay/dem/column1d.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace tapdecay::dem {

Column1D::Column1D(int n, double diameter, double mass, double gravity, LinearSpringDashpot law)
    : z_(n),
      v_(n, 0.0),
      a_(n, -gravity),
      touching_(n, 0),
      diameter_(diameter),
      radius_(0.5 * diameter),
      mass_(mass),
      g_(gravity),
      law_(law) {}

void Column1D::place_at_equilibrium() {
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

void Column1D::place_touching() {
  for (std::size_t i = 0; i < z_.size(); ++i) z_[i] = radius_ + static_cast<double>(i) * diameter_;
  std::fill(v_.begin(), v_.end(), 0.0);
  compute_forces({});
}

void Column1D::set_velocities(double v) {
  std::fill(v_.begin(), v_.end(), v);
}

ContactSweep Column1D::compute_forces(const BaseState& base) {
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
      const double f = LinearSpringDashpot::force(law_.wall, delta, v_[0] - base.velocity, clip);
      a_[0] += f * inv_m;
      s.elastic_energy += 0.5 * law_.wall.stiffness * delta * delta;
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
      const double f = LinearSpringDashpot::force(law_.pair, delta, v_[i + 1] - v_[i], clip);
      a_[i + 1] += f * inv_m;
      a_[i] -= f * inv_m;
      s.elastic_energy += 0.5 * law_.pair.stiffness * delta * delta;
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

void Column1D::sums(double& sum_v2, double& sum_z, double& sum_v) const {
  sum_v2 = sum_z = sum_v = 0.0;
  for (std::size_t i = 0; i < z_.size(); ++i) {
    sum_v2 += v_[i] * v_[i];
    sum_z += z_[i];
    sum_v += v_[i];
  }
}

double Column1D::time_to_next_contact(double base_position) const {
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

void Column1D::advance_ballistic(double tau) {
  const double dz = -0.5 * g_ * tau * tau;
  const double dv = -g_ * tau;
  for (std::size_t i = 0; i < z_.size(); ++i) {
    z_[i] += v_[i] * tau + dz;
    v_[i] += dv;
  }
}

double Column1D::stability_limit() const {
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

std::string Column1D::describe_contact(int index) const {
  std::ostringstream s;
  if (index == 0)
    s << "particle 0 and the base";
  else
    s << "particles " << index - 1 << " and " << index;
  return s.str();
}

std::string Column1D::diagnose(double max_overlap) const {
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
