// BoxScene (box3d.hpp): the force loop. Pair forces (Eq. 1, 3, 4 and, with friction, Eq. 2) come
// from the contact law, each computed once by the pair's first particle into the pair's own slot;
// then every particle gathers the pairs it is second in, in list order, and adds the walls
// (walls.hpp), gravity and the relaxation drag. Deterministic for any thread count.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/box3d/walls.hpp"

namespace tapdecay::dem {

template <class Law>
ContactSweep BoxScene<Law>::compute_forces(const BaseState& base) {
  const std::size_t n = x_.size();
  if (need_build_) {
    build_list();  // may wrap and re-sort the particles
    kinematics_fresh_ = false;
  }
  if (has_friction && !kinematics_fresh_)
    box3d_detail::for_chunks(spec_.threads, n, [&](std::size_t, std::size_t b, std::size_t e) {
      pack_kinematics(b, e);
    });
  kinematics_fresh_ = false;  // the next evaluation needs a kick_drift (or a repack) first
  std::vector<ChunkSweep> pc(box3d_detail::chunks(n)), wc(box3d_detail::chunks(n));
  // Every entry is written by pair_forces: no need to clear them.
  own_sum_.resize(3 * n);
  if constexpr (has_friction) own_torque_.resize(3 * n);
    // One parallel region for both loops; the barrier between them completes every pair force.
#pragma omp parallel num_threads(spec_.threads) if (spec_.threads > 1)
  {
    box3d_detail::team_chunks(
        n, [&](std::size_t c, std::size_t b, std::size_t e) { pc[c] = pair_forces(b, e); });
    box3d_detail::team_chunks(n, [&](std::size_t c, std::size_t b, std::size_t e) {
      wc[c] = particle_forces(b, e, base);
    });
  }
  ContactSweep s;
  for (const auto& a : pc) box3d_detail::merge(s, a);
  for (const auto& a : wc) box3d_detail::merge(s, a);
  return s;
}

// The pairs of particles begin .. end - 1 as first particle (contiguous in the list): each pair's
// force into its slot, and the particle's sum over them at once.
template <class Law>
typename BoxScene<Law>::ChunkSweep BoxScene<Law>::pair_forces(std::size_t begin, std::size_t end) {
  const double d = diameter_, d2 = d * d, r = radius_, dt = dt_;
  const bool clip = spec_.law.clip_attractive, per = spec_.periodic;
  const double lx = spec_.width_x, ly = spec_.width_y, hx = 0.5 * lx, hy = 0.5 * ly;
  const NormalContact cp = spec_.law.pair;
  const double mu = spec_.friction;
  // Raw pointers: the compiler cannot otherwise keep them in registers across the stores below.
  // With friction the particles' kinematics packed side by side (kin_), else the arrays: the
  // neighbour's x y z vx vy vz (and wx wy wz) at Q(j, 0 .. 2, 4 .. 6, 8 .. 10).
  const double* const K = kin_.data();
  const double* const SOA[7] = {x_.data(),  y_.data(),  z_.data(), nullptr,
                                vx_.data(), vy_.data(), vz_.data()};
  auto Q = [&](std::size_t j, std::size_t c) {
    if constexpr (has_friction)
      return K[kKin * j + c];
    else
      return SOA[c][j];
  };
  const std::int32_t* const PJ = pj_.data();
  std::uint8_t* const TOUCH = touch_.data();
  double* const PF = pf_.data();
  double* const OWN = own_sum_.data();
  double* const OWNT = has_friction ? own_torque_.data() : nullptr;
  const std::int32_t* const OWNB = own_.data();
  ChunkSweep acc;
  for (std::size_t ip = begin; ip < end; ++ip) {
    double ox = 0.0, oy = 0.0, oz = 0.0, qx = 0.0, qy = 0.0, qz = 0.0;
    // i's own pairs (i is their first particle): its kinematics once, in registers.
    const std::size_t i = ip;
    const double pxi = Q(i, 0), pyi = Q(i, 1), pzi = Q(i, 2), vxi = Q(i, 4), vyi = Q(i, 5),
                 vzi = Q(i, 6);
    for (std::size_t k = OWNB[ip]; k < static_cast<std::size_t>(OWNB[ip + 1]); ++k) {
      const std::size_t j = PJ[k];
      double dx = pxi - Q(j, 0), dy = pyi - Q(j, 1);
      const double dz = pzi - Q(j, 2);
      if (per) box3d_detail::nearest_image(dx, dy, lx, ly, hx, hy);
      const double rr = dx * dx + dy * dy + dz * dz;
      if (rr >= d2) {
        // An open pair holds zero force (and no history: dropped when the contact opens).
        if (TOUCH[k]) {
          TOUCH[k] = 0;
          for (std::size_t u = 0; u < kSlot; ++u) PF[kSlot * k + u] = 0.0;
        }
        continue;
      }
      const double dist = std::sqrt(rr), inv = 1.0 / dist, delta = d - dist;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // from j to i
      double vx = vxi - Q(j, 4), vy = vyi - Q(j, 5), vz = vzi - Q(j, 6);
      const double vn = vx * nx + vy * ny + vz * nz;
      const double fn = Law::normal(cp, delta, vn, clip, acc.elastic);
      double fx = fn * nx, fy = fn * ny, fz = fn * nz;
      if constexpr (has_friction) {
        // Velocity of i's contact point relative to j's: v_i - v_j - r (w_i + w_j) x n.
        const double sx = Q(i, 8) + Q(j, 8), sy = Q(i, 9) + Q(j, 9), sz = Q(i, 10) + Q(j, 10);
        vx -= r * (sy * nz - sz * ny), vy -= r * (sz * nx - sx * nz), vz -= r * (sx * ny - sy * nx);
        double* const slot = PF + kSlot * k;
        double* const xi = slot + kXi;
        const TangentialForce t = Law::Tangential::force(pair_t_, mu, fn, nx, ny, nz, vx, vy, vz,
                                                         TOUCH[k], dt, xi[0], xi[1], xi[2]);
        fx += t.fx, fy += t.fy, fz += t.fz;
        acc.elastic += t.energy;
        // Torque on both spheres: (-r n) x f_t.
        double* const tq = slot + kTorque;
        tq[0] = -r * (ny * t.fz - nz * t.fy);
        tq[1] = -r * (nz * t.fx - nx * t.fz);
        tq[2] = -r * (nx * t.fy - ny * t.fx);
        qx += tq[0], qy += tq[1], qz += tq[2];
      } else {
        (void)r, (void)dt, (void)mu;
      }
      PF[kSlot * k] = fx, PF[kSlot * k + 1] = fy, PF[kSlot * k + 2] = fz;
      ox += fx, oy += fy, oz += fz;
      ++acc.active;
      acc.new_pair += TOUCH[k] == 0;
      TOUCH[k] = 1;
      acc.overlap(delta, static_cast<int>(k));
    }
    OWN[3 * ip] = ox, OWN[3 * ip + 1] = oy, OWN[3 * ip + 2] = oz;
    if constexpr (has_friction)
      OWNT[3 * ip] = qx, OWNT[3 * ip + 1] = qy, OWNT[3 * ip + 2] = qz;
    else
      (void)qx, (void)qy, (void)qz, (void)OWNT;
  }
  return acc;
}

// Particles begin .. end - 1: their own pairs' sum, the pairs they are second in (in list order),
// the walls, gravity and the relaxation drag, into the accelerations.
template <class Law>
typename BoxScene<Law>::ChunkSweep BoxScene<Law>::particle_forces(std::size_t begin,
                                                                  std::size_t end,
                                                                  const BaseState& base) {
  const double inv_m = 1.0 / mass_, inv_i = 1.0 / (inertia_over_m_ * mass_);
  const double drag = relaxing_ ? spec_.relax_damping : 0.0;
  const double* const own = own_sum_.data();
  const double* const own_t = has_friction ? own_torque_.data() : nullptr;
  const double* const pf = pf_.data();
  const std::int32_t* const in_begin = in_begin_.data();
  const std::int32_t* const in = in_.data();
  ChunkSweep acc;
  for (std::size_t i = begin; i < end; ++i) {
    Load l;
    l.fx = own[3 * i], l.fy = own[3 * i + 1], l.fz = own[3 * i + 2];
    if constexpr (has_friction)
      l.tx = own_t[3 * i], l.ty = own_t[3 * i + 1], l.tz = own_t[3 * i + 2];
    for (std::int32_t q = in_begin[i]; q < in_begin[i + 1]; ++q) {
      const std::int32_t k = in[q];
      const double* const slot = pf + kSlot * k;
      l.fx -= slot[0], l.fy -= slot[1], l.fz -= slot[2];
      if constexpr (has_friction)
        l.tx += slot[kTorque], l.ty += slot[kTorque + 1], l.tz += slot[kTorque + 2];
    }
    walls(i, base, l, acc);
    ax_[i] = l.fx * inv_m - drag * vx_[i];
    ay_[i] = l.fy * inv_m - drag * vy_[i];
    az_[i] = l.fz * inv_m - g_ - drag * vz_[i];
    if constexpr (has_friction) {
      alx_[i] = l.tx * inv_i - drag * wx_[i];
      aly_[i] = l.ty * inv_i - drag * wy_[i];
      alz_[i] = l.tz * inv_i - drag * wz_[i];
    } else {
      (void)inv_i, (void)own_t;
    }
  }
  return acc;
}

}  // namespace tapdecay::dem
