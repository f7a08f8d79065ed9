// Event-driven (hard-sphere) simulation of a 1D column: the independent second method against which
// test_event_driven.cpp checks the soft-sphere DEM in its hard-sphere limit. Test code only.
//
// N equal spheres (mass m, diameter d) on a line under gravity g > 0, above a fixed base at z = 0
// (the base after the tap). Sphere 0 is the lowest; spheres never pass each other.
//
// Flight (exact): z_i(t + tau) = z_i + v_i tau - g tau^2/2, v_i(t + tau) = v_i - g tau. All spheres
// feel the same g, so the gaps s_i = z_{i+1} - z_i - d change linearly, s_i(tau) = s_i - (v_i -
// v_{i+1}) tau. Next event: the earliest of
//   pair (i, i+1): tau = max(s_i, 0)/(v_i - v_{i+1}), only if closing (v_i > v_{i+1});
//   base:          h = z_0 - d/2 reaches 0, tau = max(0, (v_0 + sqrt(v_0^2 + 2 g h))/g).
// Collisions (instantaneous, normal restitution):
//   pair: u = v_{i+1} - v_i < 0, v_i' = v_i + (1 + e)/2 u, v_{i+1}' = v_{i+1} - (1 + e)/2 u
//   (momentum
//         kept, relative velocity -> -e u, kinetic energy loses (1 - e^2) m u^2/4);
//   base: v_0' = -e_w v_0 if v_0 < 0.
// TC model (Luding & McNamara, Granular Matter 1, 113 (1998)): a collision in which a sphere takes
// part that had another collision less than t_c before is elastic (e = 1, or e_w = 1 at the base).
// This is the regime where soft contacts of duration t_c overlap in time, and it stops inelastic
// collapse (infinitely many collisions in finite time): collision sequences faster than t_c
// conserve energy. Limitation: a sphere at rest on the base (or on a resting sphere) rattles faster
// than 1/t_c, so TC makes every collision it takes part in elastic and a dense column stops
// dissipating; the soft contact instead lasts and damps. test_event_driven.cpp measures where this
// sets in. Zero-time events (spheres touching several neighbours, the lowest one touching the
// base): a pair (or sphere and base) is only resolved while it approaches, it is put at exact
// contact, and the collisions that follow at the same instant are elastic under TC, so a cascade is
// a finite Newton's cradle. More than 100 N^2 + 100 events in a row without time advancing (< 1e-12
// s) throw.
//
// Energy relative to the touching rest column z_i = d/2 + i d: E = sum [1/2 m v_i^2 + m g (z_i -
// d/2
// - i d)]. E is constant in flight and changes only at collisions, so tau_r, the first time at
// which E <= threshold E0, is the time of a collision (likewise the crossing of each optional
// level).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace tapdecay::dem::ed {

struct Parameters {
  double diameter = 0.005, mass = 1.0, gravity = 9.81;
  double restitution = 0.9, wall_restitution = 0.9;
  double tc = 1e-5;              // TC model cutoff, s (0: never elastic)
  double e0 = 1.0;               // reference energy, J
  double rest_threshold = 1e-5;  // tau_r: E <= rest_threshold * e0
  std::vector<double> levels;    // also record when E first falls to each level * e0 (descending)
  double max_time = 1000.0;      // s, absolute
  std::int64_t max_events = 2'000'000'000;
};

struct Crossing {
  double time = std::numeric_limits<double>::quiet_NaN();  // absolute, s; NaN: not reached
  std::int64_t collisions_pp = 0, collisions_pw = 0, elastic_by_tc = 0;  // up to then
};

struct Result {
  bool at_rest = false;
  double tau_r = std::numeric_limits<double>::quiet_NaN();  // absolute time, s
  double final_time = 0.0, final_energy = 0.0;
  std::int64_t collisions_pp = 0, collisions_pw = 0;
  std::int64_t elastic_by_tc = 0;    // collisions made elastic by the TC model
  std::vector<double> bounce_times;  // base collisions (kept for N = 1 only)
  std::vector<Crossing> crossings;   // one per Parameters::levels
};

class Column {
 public:
  Column(const Parameters& p, std::vector<double> z, std::vector<double> v, double t0)
      : p_(p),
        z_(std::move(z)),
        v_(std::move(v)),
        t_(t0),
        last_(z_.size(), -std::numeric_limits<double>::infinity()) {
    if (z_.empty() || z_.size() != v_.size() || !(p_.gravity > 0.0))
      throw std::invalid_argument("ed::Column: needs N >= 1 positions and velocities and g > 0");
  }

  double time() const { return t_; }
  const std::vector<double>& z() const { return z_; }
  const std::vector<double>& v() const { return v_; }

  double energy() const {
    const double m = p_.mass, g = p_.gravity, d = p_.diameter;
    double e = 0.0;
    for (std::size_t i = 0; i < z_.size(); ++i)
      e += 0.5 * m * v_[i] * v_[i] + m * g * (z_[i] - (0.5 * d + static_cast<double>(i) * d));
    return e;
  }

  Result run() {
    Result r;
    r.crossings.resize(p_.levels.size());
    std::size_t level = 0;
    const std::size_t n = z_.size();
    const double threshold = p_.rest_threshold * p_.e0;
    const std::int64_t max_cascade = 100 * static_cast<std::int64_t>(n * n) + 100;
    std::int64_t cascade = 0;
    for (std::int64_t k = 0; k < p_.max_events && t_ < p_.max_time; ++k) {
      int which = -1;  // -1: base, i >= 0: pair (i, i+1)
      const double tau = next_event(which);
      advance(tau);
      collide(which, r);
      cascade = tau < 1e-12 ? cascade + 1 : 0;
      if (cascade > max_cascade)
        throw std::runtime_error("ed::Column: " + std::to_string(cascade) +
                                 " events without time advancing at t = " + std::to_string(t_));
      const double e = energy();
      for (; level < p_.levels.size() && e <= p_.levels[level] * p_.e0; ++level)
        r.crossings[level] = {t_, r.collisions_pp, r.collisions_pw, r.elastic_by_tc};
      if (e <= threshold) {
        r.at_rest = true;
        r.tau_r = t_;
        break;
      }
    }
    r.final_time = t_;
    r.final_energy = energy();
    return r;
  }

 private:
  double next_event(int& which) const {
    const double g = p_.gravity, h = z_[0] - 0.5 * p_.diameter, v0 = v_[0];
    double best = std::max(0.0, (v0 + std::sqrt(std::max(0.0, v0 * v0 + 2.0 * g * h))) / g);
    which = -1;
    for (std::size_t i = 0; i + 1 < z_.size(); ++i) {
      const double closing = v_[i] - v_[i + 1];
      if (closing <= 0.0) continue;
      const double tau = std::max(0.0, z_[i + 1] - z_[i] - p_.diameter) / closing;
      if (tau < best) {
        best = tau;
        which = static_cast<int>(i);
      }
    }
    return best;
  }

  void advance(double tau) {
    const double dz = -0.5 * p_.gravity * tau * tau, dv = -p_.gravity * tau;
    for (std::size_t i = 0; i < z_.size(); ++i) {
      z_[i] += v_[i] * tau + dz;
      v_[i] += dv;
    }
    t_ += tau;
  }

  bool recent(std::size_t i) const { return t_ - last_[i] < p_.tc; }

  void collide(int which, Result& r) {
    const double d = p_.diameter;
    if (which < 0) {  // base
      z_[0] = 0.5 * d;
      if (v_[0] >= 0.0) return;  // grazing (v_0 = 0 at h = 0): nothing to resolve
      const bool elastic = recent(0);
      r.elastic_by_tc += elastic;
      v_[0] = -(elastic ? 1.0 : p_.wall_restitution) * v_[0];
      last_[0] = t_;
      ++r.collisions_pw;
      if (z_.size() == 1) r.bounce_times.push_back(t_);
      return;
    }
    const auto i = static_cast<std::size_t>(which);
    const double mid = 0.5 * (z_[i] + z_[i + 1]);
    z_[i] = mid - 0.5 * d;
    z_[i + 1] = mid + 0.5 * d;
    const bool elastic = recent(i) || recent(i + 1);
    r.elastic_by_tc += elastic;
    const double e = elastic ? 1.0 : p_.restitution;
    const double u = v_[i + 1] - v_[i];  // < 0: approaching
    v_[i] += 0.5 * (1.0 + e) * u;
    v_[i + 1] -= 0.5 * (1.0 + e) * u;
    last_[i] = last_[i + 1] = t_;
    ++r.collisions_pp;
  }

  Parameters p_;
  std::vector<double> z_, v_;
  double t_;
  std::vector<double> last_;  // time of each sphere's last collision (TC model)
};

}  // namespace tapdecay::dem::ed
