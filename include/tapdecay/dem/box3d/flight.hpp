// BoxScene (box3d.hpp): the whole bed in free flight. With every contact open (no pair, side wall
// or base contact, and so no tangential history: a contact's spring is dropped when it opens,
// forces.hpp and walls.hpp) every particle follows z(t) = z + v_z t - g t^2/2 and moves linearly
// in x and y, under the same gravity: a pair's separation changes linearly, a side wall is met at a
// linear time and the base at a parabola's root (as in column1d.hpp). The engine (engine.hpp
// plan_jump) lands the jump one step before the first grid point at which stepping could see a
// contact, and steps on from there.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "tapdecay/dem/box3d.hpp"

namespace tapdecay::dem {

// The earliest pair contact, never later than the true one. Pairs on the Verlet list: the exact
// root of |r + u t| = d (u = v_i - v_j, free of gravity). Pairs off the list were at least d + skin
// apart at its build, and each particle has moved at most `drift` since, so they are at least
// skin - 2 drift from touching; their separation shrinks at most at 2 max_i |v_i - <v>|.
template <class Law>
double BoxScene<Law>::time_to_pair_contact() const {
  const std::size_t n = x_.size();
  double t = std::numeric_limits<double>::infinity();
  if (n < 2) return t;
  double mx = 0.0, my = 0.0, mz = 0.0;
  for (std::size_t i = 0; i < n; ++i) mx += vx_[i], my += vy_[i], mz += vz_[i];
  const double inv_n = 1.0 / static_cast<double>(n);
  mx *= inv_n, my *= inv_n, mz *= inv_n;
  double spread2 = 0.0, drift2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ux = vx_[i] - mx, uy = vy_[i] - my, uz = vz_[i] - mz;
    spread2 = std::max(spread2, ux * ux + uy * uy + uz * uz);
    const double dx = x_[i] - x0_[i], dy = y_[i] - y0_[i], dz = z_[i] - z0_[i];
    drift2 = std::max(drift2, dx * dx + dy * dy + dz * dz);
  }
  if (spread2 > 0.0)
    t = std::max(0.0, spec_.skin - 2.0 * std::sqrt(drift2)) / (2.0 * std::sqrt(spread2));
  const double d2 = diameter_ * diameter_;
  const double lx = spec_.width_x, ly = spec_.width_y, hx = 0.5 * lx, hy = 0.5 * ly;
  for (std::size_t k = 0; k < pi_.size(); ++k) {
    const std::size_t i = pi_[k], j = pj_[k];
    double dx = x_[i] - x_[j], dy = y_[i] - y_[j];
    const double dz = z_[i] - z_[j];
    // The nearest image stays the touching one: within t the pair moves by at most the skin.
    if (spec_.periodic) box3d_detail::nearest_image(dx, dy, lx, ly, hx, hy);
    const double ux = vx_[i] - vx_[j], uy = vy_[i] - vy_[j], uz = vz_[i] - vz_[j];
    const double b = dx * ux + dy * uy + dz * uz;
    if (b >= 0.0) continue;  // not closing
    const double c = dx * dx + dy * dy + dz * dz - d2, a = ux * ux + uy * uy + uz * uz;
    const double disc = b * b - a * c;
    if (disc < 0.0) continue;  // passes by
    // The smaller root c / (-b + sqrt(disc)), in the form without cancellation.
    t = std::min(t, std::max(0.0, c) / (-b + std::sqrt(disc)));
  }
  return t;
}

// The earliest side-wall contact (linear in x and y); +inf with periodic sides.
template <class Law>
double BoxScene<Law>::time_to_side_wall() const {
  double t = std::numeric_limits<double>::infinity();
  if (spec_.periodic) return t;
  const double r = radius_, lx = spec_.width_x, ly = spec_.width_y;
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (vx_[i] < 0.0) t = std::min(t, (x_[i] - r) / -vx_[i]);
    if (vx_[i] > 0.0) t = std::min(t, (lx - r - x_[i]) / vx_[i]);
    if (vy_[i] < 0.0) t = std::min(t, (y_[i] - r) / -vy_[i]);
    if (vy_[i] > 0.0) t = std::min(t, (ly - r - y_[i]) / vy_[i]);
  }
  return std::max(0.0, t);
}

template <class Law>
double BoxScene<Law>::time_to_next_contact(double base_position) const {
  // The base: each bottom h(tau) = h0 + v tau - g tau^2/2 reaches base_position at its positive
  // root (as column1d.hpp, for every particle: any can be the first down).
  double t = std::min(time_to_pair_contact(), time_to_side_wall());
  for (std::size_t i = 0; i < z_.size(); ++i) {
    const double h0 = z_[i] - radius_ - base_position, v0 = vz_[i];
    if (g_ > 0.0)
      t = std::min(t, (v0 + std::sqrt(std::max(0.0, v0 * v0 + 2.0 * g_ * h0))) / g_);
    else if (v0 < 0.0)
      t = std::min(t, h0 / -v0);
  }
  return std::max(0.0, t);
}

template <class Law>
double BoxScene<Law>::lowest_bottom(double tau) const {
  double low = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < z_.size(); ++i) low = std::min(low, z_[i] + vz_[i] * tau);
  return low - 0.5 * g_ * tau * tau - radius_;
}

template <class Law>
double BoxScene<Law>::lowest_velocity(double tau) const {
  return *std::min_element(vz_.begin(), vz_.end()) - g_ * tau;
}

template <class Law>
void BoxScene<Law>::advance_ballistic(double tau) {
  const double dz = -0.5 * g_ * tau * tau, dv = -g_ * tau;
  box3d_detail::for_chunks(spec_.threads, x_.size(),
                           [&](std::size_t, std::size_t b, std::size_t e) {
                             for (std::size_t i = b; i < e; ++i) {
                               x_[i] += vx_[i] * tau, y_[i] += vy_[i] * tau;
                               z_[i] += vz_[i] * tau + dz;
                               vz_[i] += dv;
                             }
                           });
  // The flight moved the particles far: a new list where they landed (the accelerations of the
  // last evaluation, gravity alone, hold there too).
  build_list();
  kinematics_fresh_ = false;
}

template <class Law>
void BoxScene<Law>::flight_observables(double tau, core::Sample& smp, std::vector<double>& profile,
                                       bool trajectories) const {
  // Every velocity changes by the same -g tau: the temperatures are the current ones.
  temperatures(smp.temperature_x, smp.temperature_y, smp.temperature_z);
  const double dz = -0.5 * g_ * tau * tau;
  flight_z_.resize(z_.size());
  for (std::size_t i = 0; i < z_.size(); ++i) flight_z_[i] = z_[i] + vz_[i] * tau + dz;
  smp.packing_fraction = packing_fraction_of(flight_z_);
  profile_of(flight_z_, profile);
  smp.packing_profile = &profile;
  if (!trajectories) return;
  Lateral& l = lateral_by_id_;
  const std::size_t n = x_.size();
  l.x.resize(n), l.y.resize(n), l.vx.resize(n), l.vy.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(id_[i]);
    double x = x_[i] + vx_[i] * tau, y = y_[i] + vy_[i] * tau;
    if (spec_.periodic) {
      x -= spec_.width_x * std::floor(x / spec_.width_x);
      y -= spec_.width_y * std::floor(y / spec_.width_y);
    }
    l.x[k] = x, l.y[k] = y, l.vx[k] = vx_[i], l.vy[k] = vy_[i];
  }
  smp.x = &l.x, smp.y = &l.y, smp.vx = &l.vx, smp.vy = &l.vy;
}

}  // namespace tapdecay::dem
