// The collisional_eulerian column's checks outside the tap protocol, shared by its tests
// (tests/bsr/test_eulerian_collisional.cpp) and its bench (bench/bsr_eulerian_collisional.cpp):
// one collision (two bodies, or one body on the base) without gravity (docs/bsr.md,
// "collisional_eulerian").
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/eulerian_collisional.hpp"

namespace tapdecay::bsr {

// A column of `bodies` bodies of length d (kernel's mass and diameter) on a grid of `per_d` cells
// per d and height `height`; gravity g.
inline CollisionalEulerianColumn collisional_grid(const CollisionalEulerian& k, int per_d,
                                                  double height, Reconstruction r,
                                                  std::size_t bodies, double g) {
  EulerianGrid grid;
  const double d = k.parameters().diameter, dz = d / per_d;
  grid.cells = static_cast<std::size_t>(std::ceil(height / dz - 1e-9));
  grid.height = static_cast<double>(grid.cells) * dz;
  grid.reconstruction = r;
  grid.vacuum_density = 1e-12 * k.parameters().mass / d;
  WallKernel::Parameters wp;
  wp.contact_distance = 2.0 * d;  // as EulerianColumnOf<CollisionalEulerian>::wall
  wp.stiffness = k.parameters().wall_stiffness;
  wp.damping = 0.0;
  wp.mass = k.parameters().mass;
  return CollisionalEulerianColumn(k, WallKernel(wp), grid, g, bodies);
}

// Particles b = 0.. filled at m/d over [bottom + b d, bottom + (b + 1) d] with velocities v[b].
inline std::vector<double> collisional_bodies(const CollisionalEulerianColumn& col, double bottom,
                                              const std::vector<double>& v) {
  std::vector<double> y(col.size(), 0.0);
  col.fill(y, bottom, col.kernel().parameters().mass / col.kernel().parameters().diameter);
  for (std::size_t k = 0; k < col.cells(); ++k)
    for (std::size_t b = 0; b < v.size(); ++b) y[col.at(k, b) + 1] = y[col.at(k, b)] * v[b];
  return y;
}

inline CvodeOptions collisional_cvode(const CollisionalEulerianColumn& col, double rtol,
                                      std::size_t extra) {
  CvodeOptions opt;
  opt.rtol = rtol;
  const double floor = col.grid().vacuum_density;
  opt.atol_vector = col.absolute_tolerances(1e-2 * floor, 1e-2 * floor);
  opt.atol_vector.resize(col.size() + extra, 1e-14);
  opt.constraints = col.constraints();
  opt.constraints.resize(col.size() + extra, 0.0);
  opt.upper_band = opt.lower_band = col.band();
  opt.max_steps = 10'000'000;
  return opt;
}

struct CollisionResult {
  double restitution = 0.0, contact_time = 0.0;
};

// One collision at the relative speed v0 (> 0), no gravity, in a fixed frame: base = true, body 0
// moving down onto the base (its lowest material at the base's surface); else two bodies touching
// at the start, moving towards each other at +-v0/2, the base far below. Integrated until the
// contact has opened; e from the bodies' centre-of-mass velocities.
inline CollisionResult eulerian_collision(const CollisionalEulerian& k, int per_d, Reconstruction r,
                                          bool base, double v0, double rtol = 1e-10) {
  const double d = k.parameters().diameter;
  const auto col = collisional_grid(k, per_d, 6.0 * d, r, base ? 1 : 2, 0.0);
  const GridFrame frame(0.0, 0.0, 0.0, base ? 0.0 : -10.0 * d, 0.0);
  const double bottom = base ? col.base_surface() : d;
  std::vector<double> y =
      collisional_bodies(col, bottom, base ? std::vector{-v0} : std::vector{0.5 * v0, -0.5 * v0});
  Cvode cv(
      y.size(),
      [&](double, std::span<const double> yy, std::span<double> yd) {
        return col.rhs(frame, yy, yd);
      },
      collisional_cvode(col, rtol, 0));
  cv.initialize(0.0, y);
  auto overlap = [&](const std::vector<double>& s) {
    const auto z = col.body_positions(frame, s);
    return base ? frame.wall + col.base_surface() + 0.5 * d - z[0] : d - (z[1] - z[0]);
  };
  double t = 0.0, t_in = -1.0;
  const double t_end = 100.0 * std::sqrt(k.parameters().mass / k.parameters().stiffness);
  while (t < t_end) {
    t = cv.step(t_end, y);
    const double o = overlap(y);
    if (t_in < 0.0 && o > 0.0) t_in = t;
    if (t_in >= 0.0 && o < 0.0) break;
  }
  const auto v = col.body_velocities(frame, y);
  CollisionResult res;
  res.restitution = base ? v[0] / v0 : (v[1] - v[0]) / v0;
  res.contact_time = t;
  return res;
}

}  // namespace tapdecay::bsr
