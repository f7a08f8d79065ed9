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
  if (need_build_) build_list();
  const std::size_t n = x_.size();
  std::vector<ChunkSweep> pc(box3d_detail::chunks(n)), wc(box3d_detail::chunks(n));
  own_sum_.assign(3 * n, 0.0);
  if constexpr (has_friction) own_torque_.assign(3 * n, 0.0);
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
  const double *const X = x_.data(), *const Y = y_.data(), *const Z = z_.data();
  const double *const VX = vx_.data(), *const VY = vy_.data(), *const VZ = vz_.data();
  const std::int32_t *const PI = pi_.data(), *const PJ = pj_.data();
  std::uint8_t* const TOUCH = touch_.data();
  double* const PF = pf_.data();
  double* const OWN = own_sum_.data();
  double* const OWNT = has_friction ? own_torque_.data() : nullptr;
  const std::int32_t* const OWNB = own_.data();
  ChunkSweep acc;
  for (std::size_t ip = begin; ip < end; ++ip) {
    double ox = 0.0, oy = 0.0, oz = 0.0, qx = 0.0, qy = 0.0, qz = 0.0;
    for (std::size_t k = OWNB[ip]; k < static_cast<std::size_t>(OWNB[ip + 1]); ++k) {
      const std::size_t i = PI[k], j = PJ[k];
      double dx = X[i] - X[j], dy = Y[i] - Y[j];
      const double dz = Z[i] - Z[j];
      if (per) box3d_detail::nearest_image(dx, dy, lx, ly, hx, hy);
      const double rr = dx * dx + dy * dy + dz * dz;
      if (rr >= d2) {
        // An open pair holds zero force (and no history: dropped when the contact opens).
        if (TOUCH[k]) {
          TOUCH[k] = 0;
          PF[3 * k] = PF[3 * k + 1] = PF[3 * k + 2] = 0.0;
          if constexpr (has_friction)
            xix_[k] = xiy_[k] = xiz_[k] = pt_[3 * k] = pt_[3 * k + 1] = pt_[3 * k + 2] = 0.0;
        }
        continue;
      }
      const double dist = std::sqrt(rr), inv = 1.0 / dist, delta = d - dist;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // from j to i
      double vx = VX[i] - VX[j], vy = VY[i] - VY[j], vz = VZ[i] - VZ[j];
      const double vn = vx * nx + vy * ny + vz * nz;
      const double fn = Law::normal(cp, delta, vn, clip, acc.elastic);
      double fx = fn * nx, fy = fn * ny, fz = fn * nz;
      if constexpr (has_friction) {
        // Velocity of i's contact point relative to j's: v_i - v_j - r (w_i + w_j) x n.
        const double sx = wx_[i] + wx_[j], sy = wy_[i] + wy_[j], sz = wz_[i] + wz_[j];
        vx -= r * (sy * nz - sz * ny), vy -= r * (sz * nx - sx * nz), vz -= r * (sx * ny - sy * nx);
        const TangentialForce t = Law::Tangential::force(pair_t_, mu, fn, nx, ny, nz, vx, vy, vz,
                                                         TOUCH[k], dt, xix_[k], xiy_[k], xiz_[k]);
        fx += t.fx, fy += t.fy, fz += t.fz;
        acc.elastic += t.energy;
        // Torque on both spheres: (-r n) x f_t.
        pt_[3 * k] = -r * (ny * t.fz - nz * t.fy);
        pt_[3 * k + 1] = -r * (nz * t.fx - nx * t.fz);
        pt_[3 * k + 2] = -r * (nx * t.fy - ny * t.fx);
        qx += pt_[3 * k], qy += pt_[3 * k + 1], qz += pt_[3 * k + 2];
      } else {
        (void)r, (void)dt, (void)mu;
      }
      PF[3 * k] = fx, PF[3 * k + 1] = fy, PF[3 * k + 2] = fz;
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
  const double* const pt = has_friction ? pt_.data() : nullptr;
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
      l.fx -= pf[3 * k], l.fy -= pf[3 * k + 1], l.fz -= pf[3 * k + 2];
      if constexpr (has_friction) l.tx += pt[3 * k], l.ty += pt[3 * k + 1], l.tz += pt[3 * k + 2];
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
      (void)inv_i, (void)own_t, (void)pt;
    }
  }
  return acc;
}

}  // namespace tapdecay::dem
