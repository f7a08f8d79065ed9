// The definitions of EulerianColumn's members (eulerian.hpp), in a header so that a kernel defined
// outside src/ can be instantiated (bsr/registry.hpp); src/bsr/eulerian.cpp instantiates the
// built-in kernels.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "tapdecay/bsr/eulerian.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr {
namespace eulerian_detail {

inline double minmod(double a, double b) {
  if (a > 0.0 && b > 0.0) return std::min(a, b);
  if (a < 0.0 && b < 0.0) return std::max(a, b);
  return 0.0;
}

// What is wrong with a grid, for every Eulerian column (a kernel's own column adds its checks).
inline std::vector<std::string> grid_problems(const EulerianGrid& g) {
  std::vector<std::string> p;
  if (g.cells < 3) p.push_back("eulerian grid: at least 3 cells needed");
  if (!(std::isfinite(g.height) && g.height > 0.0))
    p.push_back("eulerian grid: height must be finite and > 0");
  if (!(std::isfinite(g.vacuum_density) && g.vacuum_density > 0.0))
    p.push_back("eulerian grid: vacuum_density must be finite and > 0");
  return p;
}

// The cell velocity with the vacuum floor (eulerian.hpp, "Vacuum"): q/rho at rho >= rho_vac,
// q rho/rho_vac^2 below, 0 at rho <= 0; never a division by zero.
inline double vacuum_safe_velocity(double rho, double q, double rho_vac) {
  if (rho >= rho_vac) return q / rho;
  return rho > 0.0 ? q * rho / (rho_vac * rho_vac) : 0.0;
}

// phi = min(1, max(rho, 0)/rho_vac)^2, the weight of a cell's pair interactions (eulerian.hpp).
inline double vacuum_weight(double rho, double rho_vac) {
  const double r = rho / rho_vac;
  return rho >= rho_vac ? 1.0 : (rho > 0.0 ? r * r : 0.0);
}

inline EulerianGrid validated(EulerianGrid g) {
  const std::vector<std::string> p = grid_problems(g);
  if (!p.empty()) throw InputError(p);
  return g;
}

// The wall kernel's mean over the material of a cell whose upper face is `top` above the base
// (eulerian.hpp, "The base"): the material occupies [top - l, top], packed against the upper face
// at the density rho_ref of the cell above where that is denser, l = dz rho/rho_ref. Two-point
// Gauss-Legendre on [top - l, min(top, h_c)], where theta is linear and phi_w quadratic in h
// (exact), divided by l. Shared by the 1D column and every column of the 2D/3D grid.
template <class Wall>
WallAverage packed_wall_average(const Wall& wall, double top, double dz, double rho, double rho_ref,
                                double u) {
  const double hc = wall.support();
  if (top - dz >= hc) return {};           // the whole cell is above the base's support
  if (!(rho > 0.0) || !(rho_ref > 0.0)) {  // no material: the value at the top of the cell
    return {wall.theta(top, u), wall.potential(top)};
  }
  const double l = dz * rho / rho_ref;
  const double bottom = top - l, upper = std::min(top, hc);
  if (bottom >= upper) return {};
  const double half = 0.5 * (upper - bottom), mid = 0.5 * (upper + bottom);
  const double x = half / std::sqrt(3.0);
  const double scale = half / l;
  return {scale * (wall.theta(mid - x, u) + wall.theta(mid + x, u)),
          scale * (wall.potential(mid - x) + wall.potential(mid + x))};
}

// packed_wall_average on cell k of a column of n cells of width dz, rho(k) its density (kg/m^D),
// the base's contact surface `wall` above the column's z = 0.
template <class Wall, class Rho>
WallAverage cell_wall_average(const Wall& wall, double wall_height, double dz, std::size_t n,
                              const Rho& rho, std::size_t k, double u) {
  const double top = (static_cast<double>(k) + 1.0) * dz - wall_height;
  const double r = rho(k);
  const double r_ref = std::max(r, k + 1 < n ? rho(k + 1) : r);
  return packed_wall_average(wall, top, dz, r, r_ref, u);
}

// The base's force per unit mass on the cells of one column (eulerian.hpp, "The base"), for the
// 1D column and every column of the 2D/3D grid: psi_k = (1/dz) dE_w/d rho_k of the packed-material
// base energy E_w = sum_k rho_ref,k I(b_k, top_k) (b = top - l, l = dz rho_k/rho_ref, rho_ref =
// max(rho_k, rho_k+1)), J/kg; the conservative force minus the upwind difference of psi across
// the open face the cell's outflow crosses, blended smoothly over |u| ~ 1 mm/s so that the
// right-hand side stays continuous (its power differs from -dE_w/dt only for |u| below that
// scale); the viscous force the dashpot's mean over the cell's material. rho(k) and u(k) are the
// cells' density and velocity, floor the lowest face mass crosses; psi is overwritten, cons and
// visc are written from floor to the last cell within the base's support (and one above).
template <class Wall, class Rho, class U>
void packed_base_forces(const Wall& wall, const GridFrame& frame, std::size_t n, double dz,
                        std::size_t floor, const Rho& rho, const U& u, double* psi, double* cons,
                        double* visc) {
  const double hc = wall.support();
  // Integral of phi_w over [b, top] within the support (Simpson: exact, phi_w is quadratic).
  auto integral = [&](double b, double top) {
    const double t = std::min(top, hc);
    if (!(b < t)) return 0.0;
    return (t - b) / 6.0 *
           (wall.potential(b) + 4.0 * wall.potential(0.5 * (b + t)) + wall.potential(t));
  };
  std::fill(psi, psi + n, 0.0);
  std::size_t last = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double top = (static_cast<double>(k) + 1.0) * dz - frame.wall;
    if (top - dz >= hc) break;
    last = k + 1;
    const double r = std::max(rho(k), 0.0);
    const double next = k + 1 < n ? std::max(rho(k + 1), 0.0) : 0.0;
    if (next > r) {
      const double l = dz * r / next, b = top - l;
      psi[k] += wall.potential(b);
      if (k + 1 < n) psi[k + 1] += (integral(b, top) - l * wall.potential(b)) / dz;
    } else {
      psi[k] += integral(top - dz, top) / dz;
    }
  }
  constexpr double u_blend = 1e-3;  // m/s
  for (std::size_t k = floor; k < std::min(last + 1, n); ++k) {
    const double up = k + 1 < n ? psi[k + 1] - psi[k] : -psi[k];
    const double down = k > floor ? psi[k] - psi[k - 1] : 0.0;
    const double s = 0.5 * (1.0 + std::tanh(u(k) / u_blend));
    cons[k] = -(s * up + (1.0 - s) * down) / dz;
    const double w = u(k) - frame.wall_velocity;
    visc[k] = cell_wall_average(wall, frame.wall, dz, n, rho, k, w).theta -
              cell_wall_average(wall, frame.wall, dz, n, rho, k, 0.0).theta;
  }
}

}  // namespace eulerian_detail

template <class K>
EulerianColumn<K>::EulerianColumn(K kernel, WallKernel wall, EulerianGrid grid, double gravity)
    : kernel_(std::move(kernel)),
      wall_(std::move(wall)),
      grid_(eulerian_detail::validated(grid)),
      n_(grid_.cells),
      dz_(grid_.height / static_cast<double>(grid_.cells)),
      g_(gravity),
      rho_vac_(grid_.vacuum_density),
      u_(n_),
      phi_(n_),
      rho_bar_(n_),
      force_(n_),
      slope_rho_(n_),
      slope_u_(n_),
      mass_flux_(n_ + 1),
      mom_flux_(n_ + 1),
      psi_(n_),
      base_cons_(n_),
      base_visc_(n_) {
  // k_r: the largest j with j dz < r (cells farther apart do not interact).
  const double r = kernel_.capabilities().radius;
  std::size_t j = 0;
  while (j + 1 < n_ && static_cast<double>(j + 1) * dz_ < r) ++j;
  reach_ = j;
  if constexpr (K::kind == KernelKind::density) {
    weights_.resize(reach_ + 1);
    for (std::size_t i = 0; i <= reach_; ++i)
      weights_[i] = kernel_.weight(static_cast<double>(i) * dz_);
  }
}

template <class K>
double EulerianColumn<K>::velocity(std::span<const double> y, std::size_t k) const {
  return eulerian_detail::vacuum_safe_velocity(y[2 * k], y[2 * k + 1], rho_vac_);
}

template <class K>
void EulerianColumn<K>::velocities(std::span<const double> y) const {
  for (std::size_t k = 0; k < n_; ++k) {
    u_[k] = velocity(y, k);
    phi_[k] = eulerian_detail::vacuum_weight(y[2 * k], rho_vac_);
  }
}

template <class K>
eulerian_detail::WallAverage EulerianColumn<K>::wall_average(double wall, std::span<const double> y,
                                                             std::size_t k, double u) const {
  return eulerian_detail::cell_wall_average(
      wall_, wall, dz_, n_, [&](std::size_t j) { return y[2 * j]; }, k, u);
}

template <class K>
std::size_t EulerianColumn<K>::floor_face(const GridFrame& frame) const {
  if (grid_.base == BaseTreatment::mirror) return 0;
  const double f = std::floor((frame.wall + wall_.support()) / dz_ - 0.5);
  return static_cast<std::size_t>(std::clamp(f, 0.0, static_cast<double>(n_ - 1)));
}

template <class K>
void EulerianColumn<K>::base_forces(const GridFrame& frame, std::span<const double> y) const {
  std::fill(psi_.begin(), psi_.end(), 0.0);
  std::fill(base_cons_.begin(), base_cons_.end(), 0.0);
  std::fill(base_visc_.begin(), base_visc_.end(), 0.0);
  if (grid_.base == BaseTreatment::mirror) return;
  eulerian_detail::packed_base_forces(
      wall_, frame, n_, dz_, floor_face(frame), [&](std::size_t k) { return y[2 * k]; },
      [&](std::size_t k) { return u_[k]; }, psi_.data(), base_cons_.data(), base_visc_.data());
}

template <class K>
void EulerianColumn<K>::smooth(std::span<const double> y) const {
  if constexpr (K::kind == KernelKind::density) {
    for (std::size_t k = 0; k < n_; ++k) {
      double s = weights_[0] * y[2 * k];
      for (std::size_t j = 1; j <= reach_; ++j) {
        if (k >= j) s += weights_[j] * y[2 * (k - j)];
        if (k + j < n_) s += weights_[j] * y[2 * (k + j)];
      }
      if (grid_.base == BaseTreatment::mirror)  // images at -(l + 1/2) dz: distance (k + l + 1) dz
        for (std::size_t l = 0; k + l + 1 <= reach_; ++l) s += weights_[k + l + 1] * y[2 * l];
      rho_bar_[k] = s * dz_;
    }
  } else {
    for (std::size_t k = 0; k < n_; ++k) rho_bar_[k] = y[2 * k];
  }
}

template <class K>
std::vector<double> EulerianColumn<K>::smoothed_density(std::span<const double> y) const {
  smooth(y);
  return rho_bar_;
}

template <class K>
bool EulerianColumn<K>::admissible(std::span<const double> y) const {
  for (std::size_t k = 0; k < n_; ++k) {
    const double rho = y[2 * k], q = y[2 * k + 1];
    const bool negative = grid_.refuse_negative_density && rho < -rho_vac_;
    if (negative || !std::isfinite(rho) || !std::isfinite(q)) {
      std::ostringstream why;
      why << "eulerian cell " << k << " (z = " << center(k) << " m): rho = " << rho
          << " kg/m, q = " << q << " kg/s"
          << (negative ? " (rho below -rho_vac)" : " (not finite)");
      failure_ = why.str();
      return false;
    }
  }
  return true;
}

template <class K>
void EulerianColumn<K>::pair_forces(std::span<const double> y) const {
  constexpr bool density = K::kind == KernelKind::density;
  // Each pair once (Theta_lk = -Theta_kl).
  std::fill(force_.begin(), force_.end(), 0.0);
  for (std::size_t k = 0; k < n_; ++k) {
    const double rk = y[2 * k];
    for (std::size_t j = 1; j <= reach_ && k + j < n_; ++j) {
      const std::size_t l = k + j;
      const double rl = y[2 * l];
      const double weight = phi_[k] * phi_[l];
      if (weight == 0.0) continue;
      const double s = -static_cast<double>(j) * dz_;  // z_k - z_l
      double th;
      if constexpr (density)
        th = kernel_.theta(s, u_[k] - u_[l], rho_bar_[k], rho_bar_[l]);
      else
        th = kernel_.theta(s, u_[k] - u_[l], 0.0, 0.0);
      th *= weight;
      force_[k] += rl * dz_ * th;
      force_[l] -= rk * dz_ * th;
    }
  }
}

// The mirror base: cell k and the image of cell l (density rho_l, velocity -u_l, the same
// rho_bar) at distance (k + l + 1) dz; the reaction goes into the base.
template <class K>
void EulerianColumn<K>::mirror_forces(std::span<const double> y) const {
  constexpr bool density = K::kind == KernelKind::density;
  for (std::size_t k = 0; k <= reach_; ++k)
    for (std::size_t l = 0; k + l + 1 <= reach_; ++l) {
      const double weight = phi_[k] * phi_[l];
      if (weight == 0.0) continue;
      const double s = static_cast<double>(k + l + 1) * dz_;
      double th;
      if constexpr (density)
        th = kernel_.theta(s, u_[k] + u_[l], rho_bar_[k], rho_bar_[l]);
      else
        th = kernel_.theta(s, u_[k] + u_[l], 0.0, 0.0);
      force_[k] += y[2 * l] * dz_ * weight * th;
    }
}

// MUSCL: minmod of rho and of the vacuum-safe u (continuous in the state); 0 in the first and
// last cell.
template <class K>
void EulerianColumn<K>::slopes(std::span<const double> y) const {
  slope_rho_[0] = slope_rho_[n_ - 1] = slope_u_[0] = slope_u_[n_ - 1] = 0.0;
  for (std::size_t k = 1; k + 1 < n_; ++k) {
    const double rm = y[2 * (k - 1)], r0 = y[2 * k], rp = y[2 * (k + 1)];
    slope_rho_[k] = eulerian_detail::minmod(r0 - rm, rp - r0);
    slope_u_[k] = eulerian_detail::minmod(u_[k] - u_[k - 1], u_[k + 1] - u_[k]);
  }
}

template <class K>
void EulerianColumn<K>::face_state(std::span<const double> y, std::size_t k, double side,
                                   double& rho, double& u) const {
  rho = y[2 * k];
  u = u_[k];
  if (grid_.reconstruction == Reconstruction::muscl) {
    rho = std::max(rho + side * 0.5 * slope_rho_[k], 0.0);
    u += side * 0.5 * slope_u_[k];
  }
}

// Faces: f between cells f - 1 and f; f = 0 the wall at z = 0, f = n the outflow at z = H.
template <class K>
void EulerianColumn<K>::fluxes(const GridFrame& frame, std::span<const double> y) const {
  mass_flux_[0] = mom_flux_[0] = 0.0;
  if (grid_.base == BaseTreatment::mirror) {  // the face z = 0 between cell 0 and its image
    double rr, ur;                            // (rho_0, -u_0): M = 0
    face_state(y, 0, -1.0, rr, ur);
    mom_flux_[0] = rr * std::max(-ur, 0.0) * (-ur) + rr * std::min(ur, 0.0) * ur;
  }
  // The base's floor (wall-kernel base): no mass crosses the faces more than half a cell below
  // the base's contact distance h_c, so nothing enters the cells deep inside the support, where
  // any mass that the upwind flux carries in would take the spring's energy without the spring
  // having done work on it (docs/bsr.md, "Energy budget (Eq. 17)").
  const std::size_t floor = floor_face(frame);
  for (std::size_t f = 1; f < n_; ++f) {
    if (f <= floor) {
      mass_flux_[f] = mom_flux_[f] = 0.0;
      continue;
    }
    double rl, ul, rr, ur;
    face_state(y, f - 1, 1.0, rl, ul);
    face_state(y, f, -1.0, rr, ur);
    const double ml = rl * std::max(ul, 0.0), mr = rr * std::min(ur, 0.0);
    mass_flux_[f] = ml + mr;
    mom_flux_[f] = ml * ul + mr * ur;
  }
  double rl, ul;
  face_state(y, n_ - 1, 1.0, rl, ul);
  const double ml = rl * std::max(ul, 0.0);
  mass_flux_[n_] = ml;
  mom_flux_[n_] = ml * ul;
}

// Eq. 16 in conservation form (the header's equations), step by step.
template <class K>
int EulerianColumn<K>::rhs(const GridFrame& frame, std::span<const double> y,
                           std::span<double> ydot) const {
  if (!admissible(y)) return 1;
  velocities(y);
  if constexpr (K::kind == KernelKind::density) smooth(y);
  pair_forces(y);
  if (grid_.base == BaseTreatment::mirror) mirror_forces(y);
  if (grid_.reconstruction == Reconstruction::muscl) slopes(y);
  fluxes(frame, y);
  base_forces(frame, y);

  const double inv_dz = 1.0 / dz_;
  for (std::size_t k = 0; k < n_; ++k) {
    const double rho = y[2 * k];
    // The grid's frame accelerates at A: its pseudo-force -A joins gravity.
    const double external = -g_ - frame.acceleration + base_cons_[k] + base_visc_[k];
    ydot[2 * k] = (mass_flux_[k] - mass_flux_[k + 1]) * inv_dz;
    // Below the floor phi_k < 1 switches gravity and the base off (the interactions in F already
    // carry phi_k phi_l), so that q/rho stays bounded as rho -> 0 (see the header).
    ydot[2 * k + 1] =
        (mom_flux_[k] - mom_flux_[k + 1]) * inv_dz + rho * (force_[k] + phi_[k] * external);
  }
  return 0;
}

template <class K>
NodeEnergies EulerianColumn<K>::energies(const GridFrame& frame, std::span<const double> y) const {
  NodeEnergies e;
  const bool mirror = grid_.base == BaseTreatment::mirror;
  for (std::size_t k = 0; k < n_; ++k) {
    const double m = y[2 * k] * dz_, z = center(k);
    // The lab frame: u = u' + V, z = z' + X.
    e.kinetic += 0.5 * y[2 * k + 1] * velocity(y, k) * dz_ + y[2 * k + 1] * dz_ * frame.velocity +
                 0.5 * m * frame.velocity * frame.velocity;
    e.gravitational += m * g_ * (z + frame.position);
    if (!mirror) e.wall += m * wall_average(frame.wall, y, k, 0.0).potential;
  }
  if constexpr (K::kind == KernelKind::density) {
    smooth(y);
    for (std::size_t k = 0; k < n_; ++k)
      e.interaction += y[2 * k] * dz_ * kernel_.internal_energy(rho_bar_[k]);
  } else {
    const double phi0 = kernel_.pair_potential(0.0);
    for (std::size_t k = 0; k < n_; ++k) {
      const double mk = y[2 * k] * dz_;
      if (mk == 0.0) continue;
      e.interaction += 0.5 * mk * mk * phi0;
      for (std::size_t j = 1; j <= reach_ && k + j < n_; ++j)
        e.interaction +=
            mk * y[2 * (k + j)] * dz_ * kernel_.pair_potential(static_cast<double>(j) * dz_);
      if (mirror)  // half the energy of each cell-image pair
        for (std::size_t l = 0; k + l + 1 <= reach_; ++l)
          e.interaction += 0.5 * mk * y[2 * l] * dz_ *
                           kernel_.pair_potential(static_cast<double>(k + l + 1) * dz_);
    }
  }
  return e;
}

template <class K>
double EulerianColumn<K>::power(const GridFrame& frame, std::span<const double> y) const {
  if (grid_.base == BaseTreatment::mirror) return std::nan("");
  velocities(y);
  constexpr bool density = K::kind == KernelKind::density;
  if constexpr (density) smooth(y);
  base_forces(frame, y);
  double p = 0.0;
  for (std::size_t k = 0; k < n_; ++k) {
    const double mk = y[2 * k] * dz_;
    // The base (lab velocities u = u' + V, v_b = V + wall_velocity), as in rhs().
    p += phi_[k] * mk *
         ((u_[k] + frame.velocity) * base_visc_[k] +
          (frame.velocity + frame.wall_velocity) * base_cons_[k]);
    for (std::size_t j = 1; j <= reach_ && k + j < n_; ++j) {
      const std::size_t l = k + j;
      const double weight = phi_[k] * phi_[l];
      if (weight == 0.0) continue;
      const double s = -static_cast<double>(j) * dz_, du = u_[k] - u_[l];
      const double th = density ? kernel_.theta_viscous(s, du, rho_bar_[k], rho_bar_[l])
                                : kernel_.theta_viscous(s, du, 0.0, 0.0);
      p += weight * mk * y[2 * l] * dz_ * du * th;
    }
  }
  return p;
}

template <class K>
double EulerianColumn<K>::total_mass(std::span<const double> y) const {
  double m = 0.0;
  for (std::size_t k = 0; k < n_; ++k) m += y[2 * k];
  return m * dz_;
}

template <class K>
double EulerianColumn<K>::momentum(std::span<const double> y) const {
  double p = 0.0;
  for (std::size_t k = 0; k < n_; ++k) p += y[2 * k + 1];
  return p * dz_;
}

template <class K>
double EulerianColumn<K>::center_of_mass(std::span<const double> y) const {
  double m = 0.0, mz = 0.0;
  for (std::size_t k = 0; k < n_; ++k) {
    m += y[2 * k];
    mz += y[2 * k] * center(k);
  }
  return mz / m;
}

template <class K>
double EulerianColumn<K>::outflow_rate(std::span<const double> y) const {
  const std::size_t k = n_ - 1;
  return y[2 * k] * std::max(velocity(y, k), 0.0);
}

template <class K>
long EulerianColumn<K>::band() const {
  const std::size_t flux = grid_.reconstruction == Reconstruction::muscl ? 2 : 1;
  const std::size_t kernel = K::kind == KernelKind::density ? 2 * reach_ : reach_;
  const std::size_t c = std::max(flux, kernel);
  return static_cast<long>(std::min(2 * c + 1, 2 * n_ - 1));
}

template <class K>
std::vector<double> EulerianColumn<K>::constraints() const {
  std::vector<double> c(2 * n_, 0.0);
  for (std::size_t k = 0; k < n_; ++k) c[2 * k] = 1.0;
  return c;
}

template <class K>
std::vector<double> EulerianColumn<K>::absolute_tolerances(double atol_rho, double atol_q) const {
  std::vector<double> a(2 * n_);
  for (std::size_t k = 0; k < n_; ++k) {
    a[2 * k] = atol_rho;
    a[2 * k + 1] = atol_q;
  }
  return a;
}

// The column type a kernel runs on the Eulerian grid: EulerianColumn<K>, or a kernel's own
// (eulerian_collisional.hpp specialises it for collisional_eulerian), and how EulerianModel makes
// it and its base (particles: the number of particles of the column).
template <class K>
struct EulerianColumnOf {
  using type = EulerianColumn<K>;
  static WallKernel wall(const Material& m, const KernelOverrides& o) {
    return make_wall_kernel(m, o);
  }
  static type make(const K& k, WallKernel wall, EulerianGrid g, double gravity, std::size_t) {
    return type(k, std::move(wall), g, gravity);
  }
};

}  // namespace tapdecay::bsr
