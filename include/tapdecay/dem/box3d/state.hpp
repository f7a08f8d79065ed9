// BoxScene (box3d.hpp): construction, the state by particle id, the velocity-Verlet sweeps, the
// stability limit, diagnostics and the observables of the time series.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "tapdecay/dem/box3d.hpp"

namespace tapdecay::dem {

template <class Law>
BoxScene<Law>::BoxScene(const BoxSpec& spec)
    : spec_(spec),
      diameter_(spec.diameter),
      radius_(0.5 * spec.diameter),
      mass_(spec.mass),
      g_(spec.gravity),
      inertia_over_m_(0.4 * 0.25 * spec.diameter * spec.diameter),
      pair_t_(LinearHistoryCoulomb::constants(spec.law.pair)),
      base_t_(LinearHistoryCoulomb::constants(spec.law.wall)),
      side_t_(LinearHistoryCoulomb::constants(spec.side)) {
  const std::size_t n = static_cast<std::size_t>(spec.n_particles);
  for (auto* a : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_, &x0_, &y0_, &z0_})
    a->assign(n, 0.0);
  if constexpr (has_friction)
    for (auto* a : {&wx_, &wy_, &wz_, &alx_, &aly_, &alz_}) a->assign(n, 0.0);
  id_.resize(n);
  for (std::size_t i = 0; i < n; ++i) id_[i] = static_cast<std::int32_t>(i);
  wall_touch_.assign(n * kWalls, 0);
  if constexpr (has_friction) wall_xi_.assign(n * kWalls * 3, 0.0);
  kin_.assign(n * kKin, 0.0);
  place_touching();
}

template <class Law>
void BoxScene<Law>::set_velocities(double v_z) {
  std::fill(vx_.begin(), vx_.end(), 0.0);
  std::fill(vy_.begin(), vy_.end(), 0.0);
  std::fill(vz_.begin(), vz_.end(), v_z);
  if constexpr (has_friction)
    for (auto* a : {&wx_, &wy_, &wz_}) std::fill(a->begin(), a->end(), 0.0);
}

template <class Law>
typename BoxScene<Law>::State BoxScene<Law>::state_by_id() const {
  const std::size_t n = x_.size();
  State s;
  for (auto* a : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz}) a->assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = id_[i];
    s.x[k] = x_[i], s.y[k] = y_[i], s.z[k] = z_[i];
    s.vx[k] = vx_[i], s.vy[k] = vy_[i], s.vz[k] = vz_[i];
    if constexpr (has_friction) s.wx[k] = wx_[i], s.wy[k] = wy_[i], s.wz[k] = wz_[i];
  }
  return s;
}

template <class Law>
void BoxScene<Law>::set_state_by_id(const State& s) {
  const std::size_t n = x_.size();
  auto get = [&](const std::vector<double>& a, std::size_t k) { return a.empty() ? 0.0 : a[k]; };
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = id_[i];
    x_[i] = get(s.x, k), y_[i] = get(s.y, k), z_[i] = get(s.z, k);
    vx_[i] = get(s.vx, k), vy_[i] = get(s.vy, k), vz_[i] = get(s.vz, k);
    if constexpr (has_friction) wx_[i] = get(s.wx, k), wy_[i] = get(s.wy, k), wz_[i] = get(s.wz, k);
  }
  // A new state: no contact history.
  std::fill(wall_touch_.begin(), wall_touch_.end(), 0);
  std::fill(wall_xi_.begin(), wall_xi_.end(), 0.0);
  pi_.clear(), pj_.clear(), touch_.clear();
  pf_.clear();
  need_build_ = true;
  compute_forces({});
}

template <class Law>
void BoxScene<Law>::kick_drift(double half_dt, double dt) {
  dt_ = dt;
  const std::size_t n = x_.size();
  partial_.assign(box3d_detail::chunks(n), 0.0);
  const double half_skin2 = 0.25 * spec_.skin * spec_.skin;
  box3d_detail::for_chunks(spec_.threads, n, [&](std::size_t c, std::size_t b, std::size_t e) {
    double worst = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      vx_[i] += half_dt * ax_[i], vy_[i] += half_dt * ay_[i], vz_[i] += half_dt * az_[i];
      x_[i] += dt * vx_[i], y_[i] += dt * vy_[i], z_[i] += dt * vz_[i];
      if constexpr (has_friction)
        wx_[i] += half_dt * alx_[i], wy_[i] += half_dt * aly_[i], wz_[i] += half_dt * alz_[i];
      const double dx = x_[i] - x0_[i], dy = y_[i] - y0_[i], dz = z_[i] - z0_[i];
      worst = std::max(worst, dx * dx + dy * dy + dz * dz);
    }
    pack_kinematics(b, e);
    partial_[c] = worst;
  });
  for (double w : partial_)
    if (w > half_skin2) need_build_ = true;
  kinematics_fresh_ = true;
}

template <class Law>
void BoxScene<Law>::pack_kinematics(std::size_t begin, std::size_t end) {
  if constexpr (has_friction) {
    double* const k = kin_.data();
    for (std::size_t i = begin; i < end; ++i) {
      double* const q = k + kKin * i;
      q[0] = x_[i], q[1] = y_[i], q[2] = z_[i], q[4] = vx_[i], q[5] = vy_[i], q[6] = vz_[i];
      q[8] = wx_[i], q[9] = wy_[i], q[10] = wz_[i];
    }
  } else {
    (void)begin, (void)end;
  }
}

template <class Law>
template <bool do_kick, class Self>
void BoxScene<Law>::kick_and_sum(Self& self, double half_dt, std::vector<double>& partial,
                                 double& sum_v2, double& sum_z, double& sum_v) {
  const std::size_t n = self.x_.size();
  partial.assign(3 * box3d_detail::chunks(n), 0.0);
  const double io = self.inertia_over_m_;
  box3d_detail::for_chunks(self.spec_.threads, n, [&](std::size_t c, std::size_t b, std::size_t e) {
    auto &vx = self.vx_, &vy = self.vy_, &vz = self.vz_;
    double s2 = 0.0, sz = 0.0, sv = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      if constexpr (do_kick)
        vx[i] += half_dt * self.ax_[i], vy[i] += half_dt * self.ay_[i],
            vz[i] += half_dt * self.az_[i];
      s2 += vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i];
      if constexpr (has_friction) {
        auto &wx = self.wx_, &wy = self.wy_, &wz = self.wz_;
        if constexpr (do_kick)
          wx[i] += half_dt * self.alx_[i], wy[i] += half_dt * self.aly_[i],
              wz[i] += half_dt * self.alz_[i];
        s2 += io * (wx[i] * wx[i] + wy[i] * wy[i] + wz[i] * wz[i]);
      }
      sz += self.z_[i];
      sv += vz[i];
    }
    partial[3 * c] = s2, partial[3 * c + 1] = sz, partial[3 * c + 2] = sv;
  });
  sum_v2 = sum_z = sum_v = 0.0;
  for (std::size_t c = 0; c < partial.size(); c += 3)
    sum_v2 += partial[c], sum_z += partial[c + 1], sum_v += partial[c + 2];
}

template <class Law>
void BoxScene<Law>::kick(double half_dt, double& sum_v2, double& sum_z, double& sum_v) {
  kick_and_sum<true>(*this, half_dt, partial_, sum_v2, sum_z, sum_v);
}

template <class Law>
void BoxScene<Law>::sums(double& sum_v2, double& sum_z, double& sum_v) const {
  std::vector<double> partial;
  kick_and_sum<false>(*this, 0.0, partial, sum_v2, sum_z, sum_v);
}

template <class Law>
double BoxScene<Law>::stability_limit() const {
  // As Column1D::stability_limit (h^2 omega^2 + 2 h gamma <= 4), with Gershgorin bounds over at
  // most 12 pair contacts, the base and two side walls; friction adds tangential springs whose
  // modes have the normal frequency (k_t / m_eff = k_n / m with m_eff = 2/7 m), counted twice.
  double k_row =
      24.0 * spec_.law.pair.stiffness + spec_.law.wall.stiffness + 2.0 * spec_.side.stiffness;
  double c_row = 24.0 * spec_.law.pair.damping + spec_.law.wall.damping + 2.0 * spec_.side.damping;
  if constexpr (has_friction) k_row *= 2.0, c_row *= 2.0;
  const double w2 = k_row / mass_, gamma = c_row / mass_;
  return (std::sqrt(gamma * gamma + 4.0 * w2) - gamma) / w2;
}

template <class Law>
std::string BoxScene<Law>::describe_contact(int index) const {
  std::ostringstream s;
  static const char* names[kWalls] = {"the base", "the wall x = 0", "the wall x = L1",
                                      "the wall y = 0", "the wall y = L2"};
  if (index >= 0 && static_cast<std::size_t>(index) < pi_.size())
    s << "particles " << id_[pi_[index]] << " and " << id_[pj_[index]];
  else if (index <= -2) {
    const int q = -2 - index;
    s << "particle " << id_[q / kWalls] << " and " << names[q % kWalls];
  } else
    s << "a contact";
  return s.str();
}

template <class Law>
std::string BoxScene<Law>::diagnose(double max_overlap) const {
  std::ostringstream s;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (!std::isfinite(x_[i] + y_[i] + z_[i] + vx_[i] + vy_[i] + vz_[i])) {
      s << "particle " << id_[i] << " has a non-finite state (x = " << x_[i] << ", " << y_[i]
        << ", " << z_[i] << " m)";
      return s.str();
    }
  for (std::size_t k = 0; k < pi_.size(); ++k) {
    const std::size_t i = pi_[k], j = pj_[k];
    double dx = x_[i] - x_[j], dy = y_[i] - y_[j];
    const double dz = z_[i] - z_[j];
    if (spec_.periodic) {
      dx -= spec_.width_x * std::round(dx / spec_.width_x);
      dy -= spec_.width_y * std::round(dy / spec_.width_y);
    }
    const double delta = diameter_ - std::sqrt(dx * dx + dy * dy + dz * dz);
    if (delta > max_overlap) {
      s << "particles " << id_[i] << " and " << id_[j] << " overlap by " << delta / diameter_
        << " d";
      return s.str();
    }
  }
  return {};
}

template <class Law>
const std::vector<double>& BoxScene<Law>::z() const {
  z_by_id_.resize(z_.size());
  for (std::size_t i = 0; i < z_.size(); ++i) z_by_id_[id_[i]] = z_[i];
  return z_by_id_;
}

template <class Law>
const std::vector<double>& BoxScene<Law>::v() const {
  v_by_id_.resize(vz_.size());
  for (std::size_t i = 0; i < vz_.size(); ++i) v_by_id_[id_[i]] = vz_[i];
  return v_by_id_;
}

template <class Law>
const typename BoxScene<Law>::Lateral& BoxScene<Law>::lateral() const {
  Lateral& l = lateral_by_id_;
  const std::size_t n = x_.size();
  l.x.resize(n), l.y.resize(n), l.vx.resize(n), l.vy.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(id_[i]);
    l.x[k] = x_[i], l.y[k] = y_[i], l.vx[k] = vx_[i], l.vy[k] = vy_[i];
  }
  return l;
}

template <class Law>
std::array<double, 3> BoxScene<Law>::wall_spring(int particle_id, int wall) const {
  if constexpr (has_friction) {
    for (std::size_t i = 0; i < id_.size(); ++i)
      if (id_[i] == particle_id) {
        const double* xi = &wall_xi_[(i * kWalls + wall) * 3];
        return {xi[0], xi[1], xi[2]};
      }
  }
  return {0.0, 0.0, 0.0};
}

template <class Law>
int BoxScene<Law>::pairs_with_history() const {
  int count = 0;
  if constexpr (has_friction)
    for (std::size_t k = 0; k < pi_.size(); ++k) {
      const double* xi = &pf_[kSlot * k + kXi];
      count += (xi[0] != 0.0 || xi[1] != 0.0 || xi[2] != 0.0);
    }
  return count;
}

template <class Law>
void BoxScene<Law>::temperatures(double& t_x, double& t_y, double& t_z) const {
  const double n = static_cast<double>(x_.size());
  double m[3] = {0, 0, 0}, q[3] = {0, 0, 0};
  for (std::size_t i = 0; i < x_.size(); ++i) m[0] += vx_[i], m[1] += vy_[i], m[2] += vz_[i];
  for (double& c : m) c /= n;
  for (std::size_t i = 0; i < x_.size(); ++i) {
    const double a = vx_[i] - m[0], b = vy_[i] - m[1], c = vz_[i] - m[2];
    q[0] += a * a, q[1] += b * b, q[2] += c * c;
  }
  t_x = q[0] / n, t_y = q[1] / n, t_z = q[2] / n;
}

template <class Law>
double BoxScene<Law>::packing_fraction() const {
  return packing_fraction_of(z_);
}

template <class Law>
double BoxScene<Law>::packing_fraction_of(const std::vector<double>& heights) const {
  double sz = 0.0;
  for (double z : heights) sz += z;
  const double n = static_cast<double>(heights.size()),
               vp = std::numbers::pi * diameter_ * diameter_ * diameter_ / 6.0;
  return n * vp / (spec_.width_x * spec_.width_y * 2.0 * sz / n);
}

template <class Law>
int BoxScene<Law>::profile_bins() const {
  // Twice the height of N_L = N d^2/(L1 L2) layers, and a few slabs more.
  const double layers =
      static_cast<double>(x_.size()) * diameter_ * diameter_ / (spec_.width_x * spec_.width_y);
  return static_cast<int>(std::ceil(2.0 * layers)) + 4;
}

template <class Law>
void BoxScene<Law>::packing_profile(std::vector<double>& phi) const {
  profile_of(z_, phi);
}

template <class Law>
void BoxScene<Law>::profile_of(const std::vector<double>& z, std::vector<double>& phi) const {
  const int bins = profile_bins();
  phi.assign(bins, 0.0);
  const double r = radius_, h = diameter_, slab = spec_.width_x * spec_.width_y * h;
  // Volume of the sphere of centre zc between a and b: pi [r^2 (b - a) - ((b - zc)^3 - (a -
  // zc)^3)/3].
  for (double zc : z) {
    const int lo = std::max(0, static_cast<int>(std::floor((zc - r) / h)));
    const int hi = std::min(bins - 1, static_cast<int>(std::floor((zc + r) / h)));
    for (int k = lo; k <= hi; ++k) {
      const double a = std::max(k * h, zc - r) - zc, b = std::min((k + 1) * h, zc + r) - zc;
      if (b > a)
        phi[k] += std::numbers::pi * (r * r * (b - a) - (b * b * b - a * a * a) / 3.0) / slab;
    }
  }
}

}  // namespace tapdecay::dem
