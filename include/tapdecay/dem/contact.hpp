// The contact-law seam of the DEM scenes: a contact law is a normal and a tangential sub-model
// composed at compile time, ContactLaw<Normal, Tangential> (the sub-model idea of LAMMPS' granular
// pair style; each scene is instantiated per law, so no virtual call happens per contact). Every
// scene (column1d.hpp, box3d.hpp; slot2d is box3d with L2 = d) evaluates its contacts through the
// law's functions, written once here and in the normal laws' own headers. The laws a case can
// name are listed in contact_laws.hpp.
#pragma once

#include <cmath>
#include <concepts>
#include <string_view>

#include "tapdecay/core/physics.hpp"

namespace tapdecay::dem {

// The tapped base: position and velocity of its top surface (z, m and m/s).
struct BaseState {
  double position = 0.0;
  double velocity = 0.0;
};

// What one force evaluation found.
struct ContactSweep {
  double elastic_energy = 0.0;  // sum of the contacts' elastic energies, J
  int active = 0;               // active contacts (pairs and walls)
  int new_pair = 0;             // pair contacts that opened since the previous evaluation
  int new_wall = 0;
  bool base_contact = false;
  double max_overlap = 0.0;    // largest overlap, m
  int max_overlap_index = -1;  // contact index, as the scene's describe_contact reads it
};

// The constants of a case's normal contacts, per contact type, each from its own reduced mass: pair
// (m_ij = m/2) and wall (m_ij = m). Their meaning (k_n and zeta_n of Eq. 3, 4 for the linear law)
// belongs to the normal law; clip_attractive sets a negative (attractive) normal force to zero.
struct NormalConstants {
  NormalContact pair;
  NormalContact wall;
  bool clip_attractive = false;
};

// A normal sub-model: the force along n on the body n points to, for an overlap delta > 0 and the
// normal relative velocity v_n of that body (Eq. 1 for the linear law), its elastic energy, and its
// constants for one contact type from the reduced mass, the restitution and the contact time.
template <class N>
concept NormalModel = requires(const NormalContact& c, double x, bool clip) {
  { N::name } -> std::convertible_to<std::string_view>;
  { N::force(c, x, x, clip) } -> std::same_as<double>;
  { N::energy(c, x) } -> std::same_as<double>;
  { N::constants(x, x, x) } -> std::same_as<NormalContact>;
};

// Tangential force of one contact and the energy of its spring.
struct TangentialForce {
  double fx, fy, fz, energy;
};

// No tangential force: no history and no rotation (the scene compiles without them).
struct NoFriction {
  static constexpr std::string_view name = "none";
  static constexpr bool has_history = false;
};

// Tangential part of Eq. 2: a linear spring on the elastic tangential displacement with
// k_t = 2/7 k_n and a dashpot zeta_t = zeta_n (Sec. II A, after Eq. 4), truncated at the Coulomb
// limit mu |f_n|; the scene adds torques and rotation.
struct LinearHistoryCoulomb {
  static constexpr std::string_view name = "linear_history_coulomb";
  static constexpr bool has_history = true;

  // k_t = 2/7 k_n, zeta_t = zeta_n (Sec. II A, after Eq. 4).
  static NormalContact constants(const NormalContact& n) {
    return {2.0 / 7.0 * n.stiffness, n.damping};
  }

  // f_t = -k_t xi - zeta_t v_t (Eq. 2), xi the elastic tangential displacement, kept in the tangent
  // plane (rotated with the contact, its length kept) and truncated where |f_t| would exceed
  // mu |f_n| (static yield, Sec. II A). n is the contact normal, v the velocity of the contact
  // point of the body n points to relative to the other's. xi is updated in place; returns the
  // force on the body n points to, and the spring's energy.
  static TangentialForce force(const NormalContact& ct, double mu, double fn, double nx, double ny,
                               double nz, double vx, double vy, double vz, bool was_touching,
                               double dt, double& xix, double& xiy, double& xiz) {
    if (mu == 0.0) {  // no friction: no tangential force and no spring
      xix = xiy = xiz = 0.0;
      return {0.0, 0.0, 0.0, 0.0};
    }
    const double vn = vx * nx + vy * ny + vz * nz;
    const double vtx = vx - vn * nx, vty = vy - vn * ny, vtz = vz - vn * nz;
    if (!was_touching) {
      xix = xiy = xiz = 0.0;
    } else {
      const double old2 = xix * xix + xiy * xiy + xiz * xiz;
      const double xn = xix * nx + xiy * ny + xiz * nz;
      xix -= xn * nx, xiy -= xn * ny, xiz -= xn * nz;
      const double new2 = xix * xix + xiy * xiy + xiz * xiz;
      if (new2 > 0.0) {
        const double scale = std::sqrt(old2 / new2);
        xix *= scale, xiy *= scale, xiz *= scale;
      }
    }
    xix += vtx * dt, xiy += vty * dt, xiz += vtz * dt;
    double fx = -ct.stiffness * xix - ct.damping * vtx;
    double fy = -ct.stiffness * xiy - ct.damping * vty;
    double fz = -ct.stiffness * xiz - ct.damping * vtz;
    const double f2 = fx * fx + fy * fy + fz * fz, cap = mu * std::abs(fn);
    if (f2 > cap * cap) {
      const double scale = cap / std::sqrt(f2);
      fx *= scale, fy *= scale, fz *= scale;
      xix = -(fx + ct.damping * vtx) / ct.stiffness;
      xiy = -(fy + ct.damping * vty) / ct.stiffness;
      xiz = -(fz + ct.damping * vtz) / ct.stiffness;
    }
    return {fx, fy, fz, 0.5 * ct.stiffness * (xix * xix + xiy * xiy + xiz * xiz)};
  }
};

template <class T>
concept TangentialModel = requires {
  { T::name } -> std::convertible_to<std::string_view>;
  { T::has_history } -> std::convertible_to<bool>;
};

// A contact law: what a scene is instantiated with.
template <NormalModel N, TangentialModel T>
struct ContactLaw {
  using Normal = N;
  using Tangential = T;
  static constexpr bool has_history = T::has_history;

  // The normal force of one contact (the body n points to; v_n its normal relative velocity) and
  // its elastic energy, added to `elastic`.
  static double normal(const NormalContact& c, double delta, double v_n, bool clip,
                       double& elastic) {
    const double f = N::force(c, delta, v_n, clip);
    elastic += N::energy(c, delta);
    return f;
  }
};

}  // namespace tapdecay::dem
