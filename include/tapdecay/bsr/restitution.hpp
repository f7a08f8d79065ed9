// The restitution of the collisional kernel's bodies, measured (docs/bsr.md, "collisional:
// measured"): two bodies of n nodes meeting at a relative speed v_0, or one body falling on the
// fixed base at v_0, without gravity, integrated by CVODE (bdf_band) until the contact has closed
// and opened again; the restitution is the ratio of the bodies' centre-of-mass velocities after
// and before. One loop for the bench (bench/bsr_restitution.cpp) and the test
// (tests/bsr/test_collisional.cpp).
#pragma once

#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

#include "tapdecay/bsr/collisional.hpp"
#include "tapdecay/bsr/cvode.hpp"

namespace tapdecay::bsr {

struct CollisionSetup {
  double v0 = 1.0;     // approach speed, m/s
  double t_end = 1.0;  // give up after this time, s
  long max_steps = 10'000'000;
  double rtol = 1e-10, atol = 1e-15;
};

struct MeasuredCollision {
  double restitution = 0.0;   // (v_upper - v_lower)/v_0 after (pair), v/v_0 after (base)
  double contact_time = 0.0;  // s, from the first step with overlap to the first without
  // Twice the kinetic energy left relative to the bodies' centres of mass (the internal
  // potential energy is as much again on average), over the kinetic energy of the relative
  // motion before (pair) or of the body (base).
  double vibration = 0.0;
  bool touched = false;  // the contact closed
  bool ordered = true;   // the nodes stayed ordered on every step
};

// `pair`: two bodies of `per` nodes a gap of 1e-3 h apart, the lower moving up at v_0/2, the
// upper down at v_0/2 (the base far below); otherwise one body 1e-3 h above the base at -v_0.
inline MeasuredCollision measure_collision(const Collisional& k, std::size_t per, bool pair,
                                           const CollisionSetup& c = {}) {
  const std::size_t bodies = pair ? 2 : 1;
  const CollisionalColumn col(k, bodies, per, 0.0);
  const BaseMotion base{pair ? -1.0 : 0.0, 0.0, 0.0, 0.0};
  const double h = col.spacing(), gap = 1e-3 * h;
  std::vector<double> y(col.size());
  for (std::size_t i = 0; i < col.nodes(); ++i) {
    const bool upper = i >= per || !pair;
    y[2 * i] = (static_cast<double>(i) + 0.5) * h + (upper ? gap : 0.0);
    y[2 * i + 1] = pair ? (upper ? -0.5 * c.v0 : 0.5 * c.v0) : -c.v0;
  }
  CvodeOptions opt;
  opt.rtol = c.rtol;
  opt.atol = c.atol;
  opt.max_steps = c.max_steps;
  opt.upper_band = opt.lower_band = std::min<long>(3, static_cast<long>(y.size()) - 1);
  Cvode cv(
      y.size(),
      [&](double, std::span<const double> yy, std::span<double> yd) {
        return col.rhs(base, yy, yd);
      },
      opt);
  cv.initialize(0.0, y);
  auto overlap = [&] {
    return pair ? h - (y[2 * per] - y[2 * per - 2]) : col.wall_overlap(base, y);
  };
  MeasuredCollision m;
  double t = 0.0, t_in = 0.0, t_out = 0.0;
  while (t < c.t_end) {
    t = cv.step(c.t_end, y);
    for (std::size_t i = 0; i + 1 < col.nodes(); ++i) m.ordered &= y[2 * i + 2] > y[2 * i];
    const double d = overlap();
    if (!m.touched && d > 0.0) m.touched = true, t_in = t;
    if (m.touched && d < 0.0) {
      t_out = t;
      break;
    }
  }
  std::vector<double> v(bodies, 0.0);
  double internal = 0.0;
  for (std::size_t b = 0; b < bodies; ++b) {
    for (std::size_t i = 0; i < per; ++i) v[b] += y[2 * (b * per + i) + 1];
    v[b] /= static_cast<double>(per);
    for (std::size_t i = 0; i < per; ++i) {
      const double du = y[2 * (b * per + i) + 1] - v[b];
      internal += 0.5 * col.node_mass() * du * du;
    }
  }
  const double mass = col.node_mass() * static_cast<double>(per);
  if (pair) {
    m.restitution = (v[1] - v[0]) / c.v0;
    m.vibration = 2.0 * internal / (0.25 * mass * c.v0 * c.v0);  // the relative motion's energy
  } else {
    m.restitution = v[0] / c.v0;
    m.vibration = 2.0 * internal / (0.5 * mass * c.v0 * c.v0);
  }
  m.contact_time = t_out - t_in;
  return m;
}

}  // namespace tapdecay::bsr
