// BoxScene (box3d.hpp): the wall contacts of one particle. The base (n = +z, moving with the tap)
// and, unless the sides are periodic, the four side walls, each with its own contact history;
// normal force and friction from the contact law, as for a pair with m_ij = m.
#pragma once

#include <cstdint>

#include "tapdecay/dem/box3d.hpp"

namespace tapdecay::dem {

template <class Law>
void BoxScene<Law>::walls(std::size_t i, const BaseState& base, Load& l, ChunkSweep& acc) {
  // Most particles touch no wall: the overlaps are tested here, inline, and a wall's contact is
  // worked out (or its history dropped) only where it overlaps or touched at the last evaluation.
  const double r = radius_;
  const std::uint8_t* const touching = &wall_touch_[i * kWalls];
  const double db = r - (z_[i] - base.position);
  if (db > 0.0 || touching[0])
    wall_contact(i, 0, db, 0, 0, 1, base.velocity, spec_.law.wall, base_t_, spec_.base_friction, l,
                 acc);
  if (spec_.periodic) return;
  const double lx = spec_.width_x, ly = spec_.width_y;
  const NormalContact& cs = spec_.side;
  const double ms = spec_.side_friction;
  const double d1 = r - x_[i], d2 = r - (lx - x_[i]), d3 = r - y_[i], d4 = r - (ly - y_[i]);
  if (d1 > 0.0 || touching[1]) wall_contact(i, 1, d1, 1, 0, 0, 0, cs, side_t_, ms, l, acc);
  if (d2 > 0.0 || touching[2]) wall_contact(i, 2, d2, -1, 0, 0, 0, cs, side_t_, ms, l, acc);
  if (d3 > 0.0 || touching[3]) wall_contact(i, 3, d3, 0, 1, 0, 0, cs, side_t_, ms, l, acc);
  if (d4 > 0.0 || touching[4]) wall_contact(i, 4, d4, 0, -1, 0, 0, cs, side_t_, ms, l, acc);
}

// Wall w of particle i at overlap delta, normal n into the particle, the wall moving at vwz along
// z. Most particles touch none: the overlap is tested first, the contact worked out only then.
template <class Law>
void BoxScene<Law>::wall_contact(std::size_t i, int w, double delta, double nx, double ny,
                                 double nz, double vwz, const NormalContact& cn,
                                 const NormalContact& ct, double mu, Load& l, ChunkSweep& acc) {
  std::uint8_t& touching = wall_touch_[i * kWalls + w];
  if (!(delta > 0.0)) {
    if (touching) {
      touching = 0;
      if constexpr (has_friction) {
        double* xi = &wall_xi_[(i * kWalls + w) * 3];
        xi[0] = xi[1] = xi[2] = 0.0;
      }
    }
    return;
  }
  const double r = radius_;
  double vx = vx_[i], vy = vy_[i], vz = vz_[i] - vwz;
  const double vn = vx * nx + vy * ny + vz * nz;
  const double fn = Law::normal(cn, delta, vn, spec_.law.clip_attractive, acc.elastic);
  l.fx += fn * nx, l.fy += fn * ny, l.fz += fn * nz;
  if constexpr (has_friction) {
    // Contact point velocity v - r w x n (the wall does not rotate).
    vx -= r * (wy_[i] * nz - wz_[i] * ny);
    vy -= r * (wz_[i] * nx - wx_[i] * nz);
    vz -= r * (wx_[i] * ny - wy_[i] * nx);
    double* xi = &wall_xi_[(i * kWalls + w) * 3];
    const TangentialForce t = Law::Tangential::force(ct, mu, fn, nx, ny, nz, vx, vy, vz, touching,
                                                     dt_, xi[0], xi[1], xi[2]);
    l.fx += t.fx, l.fy += t.fy, l.fz += t.fz;
    acc.elastic += t.energy;
    l.tx += -r * (ny * t.fz - nz * t.fy);
    l.ty += -r * (nz * t.fx - nx * t.fz);
    l.tz += -r * (nx * t.fy - ny * t.fx);
  } else {
    (void)ct, (void)mu, (void)r;
  }
  ++acc.active;
  acc.new_wall += touching == 0;
  touching = 1;
  if (w == 0) acc.base = true;
  acc.overlap(delta, -2 - static_cast<int>(i * kWalls + w));
}

}  // namespace tapdecay::dem
