// The collisional_eulerian kernel (kernels/collisional_eulerian.hpp) on the Eulerian finite-volume
// grid of eulerian.hpp (docs/bsr.md, "collisional_eulerian"): the cells, frame, vacuum floor and
// kinetic upwind fluxes of EulerianColumn, with one density field per particle (a multi-material
// grid: particle p is the material of field p, rho = sum_p rho^p), so that the particles' labels
// are carried by the fields instead of by tracked surfaces. Unknowns (rho^p_k, q^p_k), interleaved
// by cell: y[2 (k N + p)], y[2 (k N + p) + 1], N particles. Each field is advected by its own flux
// (two touching particles' material may share a cell) and is a rigid body:
//
//   Z_p = sum_k rho^p_k z_k dz / m_p,   V_p = sum_k rho^p_k u^p_k dz / m_p   (centre of mass),
//   f_p = contact_force(d - (Z_p+1 - Z_p), V_p+1 - V_p)          (on p + 1 upwards, on p down),
//   f_w = wall_force(h_b + d/2 - (Z_0 - wall), V_0 - v_wall)     (on particle 0 upwards),
//   d q^p_k/dt = -(Q^p_{k+1/2} - Q^p_{k-1/2})/dz + rho^p_k phi^p_k (-g - A + F_p/m_p),
//
// F_p the net contact force on particle p, h_b the base's surface above the wall (the wall
// kernel's contact distance, 2 d here, where EulerianModel starts the column: the column's lowest
// material rests at h_b, and the cells below stay free for material to move into). E_pot =
// sum_p k delta_p^2/2 + k_w delta_w^2/2 (delta > 0); the contact laws are
// kernels/collisional.hpp's.
//
// Why exact: for the first-order flux, sum_faces M^p = sum_k rho^p_k u^p_k as long as no mass of
// field p reaches the grid's bottom face, so dZ_p/dt = V_p exactly; the force is uniform per unit
// mass, so each field keeps a uniform velocity, on which the fluxes do no work. Each particle's
// centre of mass then obeys the DEM's equation of motion with the one-sided dashpot, and E(t)
// changes only by the dashpots and the base's work: restitution e(beta) = eps at any cell width.
// MUSCL makes dZ_p/dt = V_p hold to O(dz^2) only (its residual is measured in docs/bsr.md).
// What keeps the mass off the grid's bottom face over many landings is reproject() below.
//
// The Jacobian: the force on field p depends on every cell of fields p and p +- 1 (about 3 n cells
// for n cells per d); that is the band CVODE gets.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/bsr/eulerian_impl.hpp"  // the grid, eulerian_detail::minmod
#include "tapdecay/bsr/kernels/collisional_eulerian.hpp"
#include "tapdecay/bsr/kernels/wall.hpp"
#include "tapdecay/bsr/lagrangian.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr {

class CollisionalEulerianColumn {
 public:
  // particles: the number of fields; wall: its contact distance is the base's surface h_b.
  CollisionalEulerianColumn(CollisionalEulerian kernel, const WallKernel& wall, EulerianGrid grid,
                            double gravity, std::size_t particles)
      : k_(std::move(kernel)),
        grid_(valid(grid, particles)),
        n_(grid_.cells),
        np_(particles),
        dz_(grid_.height / static_cast<double>(grid_.cells)),
        g_(gravity),
        rho_vac_(grid_.vacuum_density),
        base_surface_(wall.support()),
        u_(n_ * np_),
        phi_(n_ * np_),
        slope_rho_(n_ * np_),
        slope_u_(n_ * np_),
        mass_flux_(n_ + 1),
        mom_flux_(n_ + 1),
        hat_(n_),
        z_(np_),
        v_(np_),
        m_(np_),
        force_(np_) {}

  std::size_t cells() const { return n_; }
  std::size_t size() const { return 2 * n_ * np_; }
  std::size_t particles() const { return np_; }
  double cell_width() const { return dz_; }
  double height() const { return grid_.height; }
  double center(std::size_t k) const { return (static_cast<double>(k) + 0.5) * dz_; }
  const EulerianGrid& grid() const { return grid_; }
  const CollisionalEulerian& kernel() const { return k_; }
  double base_surface() const { return base_surface_; }
  // The index of rho^p_k (q^p_k follows it).
  std::size_t at(std::size_t k, std::size_t p) const { return 2 * (k * np_ + p); }

  int rhs(const GridFrame& frame, std::span<const double> y, std::span<double> ydot) const {
    if (!admissible(y)) return 1;
    flux_part(y, ydot);
    bodies(frame, y);
    for (std::size_t k = 0; k < n_; ++k)
      for (std::size_t p = 0; p < np_; ++p) {
        const std::size_t i = at(k, p);
        const double a = m_[p] > 0.0 ? force_[p] / m_[p] : 0.0;
        ydot[i + 1] += y[i] * phi_[i / 2] * (-g_ - frame.acceleration + a);
      }
    return 0;
  }
  // The fluxes' part of the right-hand side alone (the budget's split,
  // eulerian_collisional_checks.hpp).
  void flux_rhs(std::span<const double> y, std::span<double> ydot) const { flux_part(y, ydot); }

  // Kinetic, gravitational (lab frame, as EulerianColumn::energies), the pair contacts'
  // (interaction) and the base contact's (wall) energy, J.
  NodeEnergies energies(const GridFrame& frame, std::span<const double> y) const {
    NodeEnergies e;
    velocities(y);
    for (std::size_t k = 0; k < n_; ++k)
      for (std::size_t p = 0; p < np_; ++p) {
        const std::size_t i = at(k, p);
        const double m = y[i] * dz_, q = y[i + 1];
        e.kinetic += 0.5 * q * u_[i / 2] * dz_ + q * dz_ * frame.velocity +
                     0.5 * m * frame.velocity * frame.velocity;
        e.gravitational += m * g_ * (center(k) + frame.position);
      }
    bodies(frame, y);
    const Collisional& c = k_.contacts();
    for (std::size_t p = 0; p + 1 < np_; ++p) e.interaction += c.contact_energy(overlap(p));
    e.wall = c.wall_energy(wall_overlap(frame));
    return e;
  }
  // dE/dt of Eq. 17 for E = energies().total(), lab frame: the pair dashpots (<= 0), the base's
  // dashpot on particle 0 and the moving base's spring work (as CollisionalColumn::power).
  double power(const GridFrame& frame, std::span<const double> y) const {
    velocities(y);
    bodies(frame, y);
    double p = 0.0;
    for (std::size_t b = 0; b + 1 < np_; ++b) {
      const double vn = v_[b + 1] - v_[b];
      p += vn * k_.contacts().contact_viscous(overlap(b), vn);
    }
    const Collisional& c = k_.contacts();
    const double dw = wall_overlap(frame), w = v_[0] - frame.wall_velocity;
    return p + (v_[0] + frame.velocity) * c.wall_viscous(dw, w) +
           (frame.velocity + frame.wall_velocity) * c.wall_conservative(dw);
  }
  // The particles' centres of mass and their velocities, in the grid.
  std::vector<double> body_positions(const GridFrame& f, std::span<const double> y) const {
    velocities(y), bodies(f, y);
    return z_;
  }
  std::vector<double> body_velocities(const GridFrame& f, std::span<const double> y) const {
    velocities(y), bodies(f, y);
    return v_;
  }

  // The lowest and the highest surface of the column in the grid: Z_0 - d/2 and Z_N-1 + d/2 (the
  // rigid bodies' surfaces; EulerianModel's flight frame and relaxed height use them, where the
  // smeared cells' edges would misplace the column).
  double lowest_surface(std::span<const double> y) const {
    return body_positions(GridFrame(), y).front() - 0.5 * k_.parameters().diameter;
  }
  double highest_surface(std::span<const double> y) const {
    return body_positions(GridFrame(), y).back() + 0.5 * k_.parameters().diameter;
  }
  // The cell's total density, kg/m, and its mixture's (vacuum-safe) velocity, m/s.
  double density(std::span<const double> y, std::size_t k) const {
    double r = 0.0;
    for (std::size_t p = 0; p < np_; ++p) r += y[at(k, p)];
    return r;
  }
  double velocity(std::span<const double> y, std::size_t k) const {
    double r = 0.0, q = 0.0;
    for (std::size_t p = 0; p < np_; ++p) r += y[at(k, p)], q += y[at(k, p) + 1];
    return safe_velocity(r, q);
  }
  std::vector<double> densities(std::span<const double> y) const {
    std::vector<double> r(n_);
    for (std::size_t k = 0; k < n_; ++k) r[k] = density(y, k);
    return r;
  }
  // The column at density rho over [bottom, bottom + N mass/rho], particle p its p-th part.
  void fill(std::vector<double>& y, double bottom, double rho) const {
    const double length = k_.parameters().mass / rho;
    for (std::size_t p = 0; p < np_; ++p)
      for (std::size_t k = 0; k < n_; ++k) {
        const double lo =
            std::max(static_cast<double>(k) * dz_, bottom + static_cast<double>(p) * length);
        const double hi = std::min(static_cast<double>(k + 1) * dz_,
                                   bottom + static_cast<double>(p + 1) * length);
        if (hi > lo) y[at(k, p)] = rho * (hi - lo) / dz_;
      }
  }
  // q = rho v in every field; boost: momenta in a grid slower by dv (as EulerianModel's boost).
  void set_uniform_velocity(std::vector<double>& y, double v) const {
    for (std::size_t i = 0; i < y.size(); i += 2) y[i + 1] = y[i] * v;
  }
  void boost(std::vector<double>& y, double dv, double roundoff) const {
    for (std::size_t i = 0; i < y.size(); i += 2) {
      if (y[i] < 0.0 && y[i] > -roundoff) y[i] = y[i + 1] = 0.0;
      y[i + 1] += y[i] * dv;
    }
  }

  double total_mass(std::span<const double> y) const {
    double m = 0.0;
    for (std::size_t i = 0; i < y.size(); i += 2) m += y[i];
    return m * dz_;
  }
  double momentum(std::span<const double> y) const {
    double q = 0.0;
    for (std::size_t i = 0; i < y.size(); i += 2) q += y[i + 1];
    return q * dz_;
  }
  double center_of_mass(std::span<const double> y) const {
    double m = 0.0, mz = 0.0;
    for (std::size_t k = 0; k < n_; ++k) {
      const double r = density(y, k);
      m += r, mz += r * center(k);
    }
    return mz / m;
  }
  double outflow_rate(std::span<const double> y) const {
    double out = 0.0;
    for (std::size_t p = 0; p < np_; ++p) {
      const std::size_t i = at(n_ - 1, p);
      out += y[i] * std::max(safe_velocity(y[i], y[i + 1]), 0.0);
    }
    return out;
  }
  // Half-width (the header): fields p, p +- 1 over about 3 n + 2 cells (n + 2 for one particle).
  long band() const {
    const auto per = static_cast<std::size_t>(std::ceil(k_.parameters().diameter / dz_ - 1e-9));
    const std::size_t c = np_ > 1 ? 3 * per + 2 : per + 2;
    return static_cast<long>(std::min(2 * np_ * (c + 1) - 1, size() - 1));
  }
  std::vector<double> constraints() const {
    std::vector<double> c(size(), 0.0);
    for (std::size_t i = 0; i < c.size(); i += 2) c[i] = 1.0;
    return c;
  }
  std::vector<double> absolute_tolerances(double atol_rho, double atol_q) const {
    std::vector<double> a(size());
    for (std::size_t i = 0; i < a.size(); i += 2) a[i] = atol_rho, a[i + 1] = atol_q;
    return a;
  }
  std::string last_failure() const { return failure_; }

  // Moves every field by `cells` whole cells (up for cells > 0), the window's shift
  // (EulerianModel::shift_window, docs/bsr.md, "The window"): a relabelling of the cells, so the
  // bodies' lab positions, velocities, momenta and E are unchanged once the frame moves the other
  // way by the same whole cells (centre(k) + X is the same sum). Material pushed past an edge
  // (at most the vacuum tail, the window keeps h_b free at both ends) is added to the edge cell,
  // so that the mass and the momentum stay exact.
  void shift(std::vector<double>& y, long cells) const {
    if (cells == 0) return;
    std::vector<double> out(y.size(), 0.0);
    const long last = static_cast<long>(n_) - 1;
    for (std::size_t k = 0; k < n_; ++k) {
      const auto to = static_cast<std::size_t>(std::clamp(static_cast<long>(k) + cells, 0L, last));
      for (std::size_t p = 0; p < np_; ++p) {
        out[at(to, p)] += y[at(k, p)];
        out[at(to, p) + 1] += y[at(k, p) + 1];
      }
    }
    y.swap(out);
  }

  // The rigid-body re-projection (docs/bsr.md, "Keeping the smeared tail off the grid's bottom"):
  // the upwind flux adds about one dz^2 to a moving field's variance per cell it crosses, and the
  // smeared tail ahead of a body that lands again and again reaches the grid's bottom face, where
  // dZ_p/dt = V_p fails. A field's profile does not enter its dynamics (the contact forces depend
  // on Z_p and V_p only, the force per unit mass is uniform), so once the variance of field p
  // exceeds that of its rigid-body profile (density m_p/d over [Z_p - d/2, Z_p + d/2], cell
  // averages) by spread_limit dz^2, the field is replaced by that profile with q = rho P_p/m_p:
  // m_p, Z_p (cell-centre moments, as total_mass and energies) and P_p are unchanged to
  // round-off, and so is E, up to the field's internal kinetic energy sum rho (u - V_p)^2 dz/2,
  // which is zero for the uniform velocity the fields keep. A field whose profile would leave the
  // grid is left as it is. Returns the number of fields re-projected (CVODE must then restart).
  static constexpr double spread_limit = 1.0;  // in dz^2
  std::size_t reproject(std::vector<double>& y) const {
    std::size_t changed = 0;
    const double d = k_.parameters().diameter;
    for (std::size_t p = 0; p < np_; ++p) {
      double m = 0.0, mz = 0.0, q = 0.0;  // sums over the cells (times dz: mass, moment, P_p)
      for (std::size_t k = 0; k < n_; ++k) {
        const std::size_t i = at(k, p);
        m += y[i], mz += y[i] * center(k), q += y[i + 1];
      }
      if (!(m > 0.0)) continue;
      const double z = mz / m;
      if (z - 0.5 * d - dz_ < 0.0 || z + 0.5 * d + dz_ > grid_.height) continue;
      // The top-hat's lower end a such that its cell-centre moment is z: exact at the first pass
      // when d is a whole number of cells (the two end cells' errors cancel), corrected otherwise.
      double a = z - 0.5 * d, c = top_hat(a, d, m);
      for (int it = 0; it < 3 && c != z; ++it) a += z - c, c = top_hat(a, d, m);
      auto variance = [&](auto rho) {
        double s = 0.0;
        for (std::size_t k = 0; k < n_; ++k) s += rho(k) * (center(k) - z) * (center(k) - z);
        return s / m;
      };
      const double excess = variance([&](std::size_t k) { return y[at(k, p)]; }) -
                            variance([&](std::size_t k) { return hat_[k]; });
      if (!(excess > spread_limit * dz_ * dz_)) continue;
      const double v = q / m;  // P_p / m_p
      for (std::size_t k = 0; k < n_; ++k) {
        const std::size_t i = at(k, p);
        y[i] = hat_[k], y[i + 1] = hat_[k] * v;
      }
      ++changed;
    }
    return changed;
  }

 private:
  // hat_ = the cell averages of a body of length d over [a, a + d] whose cells sum to m (m dz its
  // mass); returns their cell-centre moment.
  double top_hat(double a, double d, double m) const {
    double mz = 0.0, mass = 0.0;
    for (std::size_t k = 0; k < n_; ++k) {
      const double lo = std::max(static_cast<double>(k) * dz_, a);
      const double hi = std::min(static_cast<double>(k + 1) * dz_, a + d);
      hat_[k] = hi > lo ? m * (hi - lo) / d : 0.0;
      mass += hat_[k], mz += hat_[k] * center(k);
    }
    return mz / mass;
  }
  static EulerianGrid valid(EulerianGrid g, std::size_t particles) {
    std::vector<std::string> p = eulerian_detail::grid_problems(g);
    if (particles < 1) p.push_back("collisional_eulerian: at least one particle");
    if (g.base != BaseTreatment::wall_kernel)
      p.push_back("bsr.base = mirror: collisional_eulerian has its own base contact");
    if (!p.empty()) throw InputError(p);
    return g;
  }
  double safe_velocity(double rho, double q) const {
    return eulerian_detail::vacuum_safe_velocity(rho, q, rho_vac_);
  }
  bool admissible(std::span<const double> y) const {
    for (std::size_t i = 0; i < y.size(); ++i)
      if (!std::isfinite(y[i])) {
        const std::size_t k = i / (2 * np_);
        std::ostringstream why;
        why << "eulerian cell " << k << " (z = " << center(k) << " m), particle " << (i / 2) % np_
            << ": " << (i % 2 ? "q" : "rho") << " = " << y[i] << " (not finite)";
        failure_ = why.str();
        return false;
      }
    return true;
  }
  void velocities(std::span<const double> y) const {
    for (std::size_t j = 0; j < n_ * np_; ++j) {
      const double rho = y[2 * j];
      u_[j] = safe_velocity(rho, y[2 * j + 1]);
      phi_[j] = eulerian_detail::vacuum_weight(rho, rho_vac_);
    }
  }
  // Z_p, V_p, m_p and the net contact force on every particle (after velocities()).
  void bodies(const GridFrame& frame, std::span<const double> y) const {
    std::fill(z_.begin(), z_.end(), 0.0);
    std::fill(v_.begin(), v_.end(), 0.0);
    std::fill(m_.begin(), m_.end(), 0.0);
    for (std::size_t k = 0; k < n_; ++k)
      for (std::size_t p = 0; p < np_; ++p) {
        const std::size_t i = at(k, p);
        const double m = std::max(y[i], 0.0) * dz_;
        m_[p] += m, z_[p] += m * center(k), v_[p] += m * u_[i / 2];
      }
    for (std::size_t p = 0; p < np_; ++p)
      if (m_[p] > 0.0) z_[p] /= m_[p], v_[p] /= m_[p];
    const Collisional& c = k_.contacts();
    std::fill(force_.begin(), force_.end(), 0.0);
    force_[0] = c.wall_force(wall_overlap(frame), v_[0] - frame.wall_velocity);
    for (std::size_t p = 0; p + 1 < np_; ++p) {
      const double f = c.contact_force(overlap(p), v_[p + 1] - v_[p]);
      force_[p + 1] += f, force_[p] -= f;
    }
  }
  double overlap(std::size_t p) const { return k_.parameters().diameter - (z_[p + 1] - z_[p]); }
  double wall_overlap(const GridFrame& f) const {
    return f.wall + base_surface_ + 0.5 * k_.parameters().diameter - z_[0];
  }
  // ydot = each field's flux divergence (rho) and momentum flux (q); sets u_ and phi_.
  void flux_part(std::span<const double> y, std::span<double> ydot) const {
    velocities(y);
    const bool muscl = grid_.reconstruction == Reconstruction::muscl;
    for (std::size_t p = 0; p < np_; ++p) {
      auto rho = [&](std::size_t k) { return y[at(k, p)]; };
      auto u = [&](std::size_t k) { return u_[k * np_ + p]; };
      if (muscl) {
        const std::size_t last = (n_ - 1) * np_ + p;
        slope_rho_[p] = slope_rho_[last] = slope_u_[p] = slope_u_[last] = 0.0;
        for (std::size_t k = 1; k + 1 < n_; ++k) {
          slope_rho_[k * np_ + p] =
              eulerian_detail::minmod(rho(k) - rho(k - 1), rho(k + 1) - rho(k));
          slope_u_[k * np_ + p] = eulerian_detail::minmod(u(k) - u(k - 1), u(k + 1) - u(k));
        }
      }
      auto face = [&](std::size_t k, double side, double& r, double& w) {
        r = rho(k), w = u(k);
        if (muscl)
          r = std::max(r + side * 0.5 * slope_rho_[k * np_ + p], 0.0),
          w += side * 0.5 * slope_u_[k * np_ + p];
      };
      mass_flux_[0] = mom_flux_[0] = 0.0;  // the grid's bottom is a wall
      for (std::size_t f = 1; f <= n_; ++f) {
        double rl, ul, rr = 0.0, ur = 0.0;
        face(f - 1, 1.0, rl, ul);
        if (f < n_) face(f, -1.0, rr, ur);  // the top: outflow only
        const double ml = std::max(rl, 0.0) * std::max(ul, 0.0);
        const double mr = std::max(rr, 0.0) * std::min(ur, 0.0);
        mass_flux_[f] = ml + mr, mom_flux_[f] = ml * ul + mr * ur;
      }
      for (std::size_t k = 0; k < n_; ++k) {
        const std::size_t i = at(k, p);
        ydot[i] = (mass_flux_[k] - mass_flux_[k + 1]) / dz_;
        ydot[i + 1] = (mom_flux_[k] - mom_flux_[k + 1]) / dz_;
      }
    }
  }

  CollisionalEulerian k_;
  EulerianGrid grid_;
  std::size_t n_, np_;
  double dz_, g_, rho_vac_, base_surface_;
  mutable std::vector<double> u_, phi_, slope_rho_, slope_u_, mass_flux_, mom_flux_, hat_, z_, v_,
      m_, force_;
  mutable std::string failure_;
};

}  // namespace tapdecay::bsr

namespace tapdecay::bsr {

template <>
struct EulerianColumnOf<CollisionalEulerian> {
  using type = CollisionalEulerianColumn;
  // The base's surface h_b = 2 d above the wall (EulerianModel starts the column there): room
  // below the column for what the upwind fluxes smear ahead of a landing column, which the grid's
  // bottom face would otherwise stop (dZ_p/dt = V_p holds only while no mass reaches it).
  static WallKernel wall(const Material& m, const KernelOverrides& o) {
    auto p = WallKernel::Parameters::from_material(m);
    p.contact_distance = 2.0 * m.diameter;
    (void)o;  // the registry refuses bsr.wall_parameters for this kernel
    return WallKernel(p);
  }
  static type make(const CollisionalEulerian& k, const WallKernel& wall, EulerianGrid g,
                   double gravity, std::size_t particles) {
    return type(k, wall, g, gravity, particles);
  }
};

struct KernelEntry;
// The registry entry (src/bsr/collisional_eulerian.cpp): the Eulerian grid only.
KernelEntry collisional_eulerian_entry();

}  // namespace tapdecay::bsr
