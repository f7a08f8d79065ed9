// The collisional kernel's Lagrangian discretisation (kernels/collisional.hpp, docs/bsr.md
// "collisional"): n nodes per particle at the centres of n equal mass elements, node mass mu = m/n,
// spacing h = d/n at rest. Neighbouring nodes of one particle are joined by the body's bond (a
// finite difference of d sigma/dz: spring E/h with rest length h and dashpot eta/h, both signs,
// eta the body's Kelvin-Voigt viscosity, which damps what impacts leave in its vibration); nodes
// of two particles carry the surface contact between them, overlap delta = h - (z_j - z_i), the
// whole DEM force k delta + zeta max(-v_n, 0) (one pair per contact, so the force does not depend
// on n); node 0 carries the base contact, delta_w = h/2 - (z_0 - z_b). Only neighbours interact:
// the nodes stay ordered (a step that would make two cross, or node 0 pass the base, is refused as
// a recoverable error), so the Jacobian's half-band is 3. With n = 1 the bonds vanish and this is
// the DEM's chain with the one-sided dashpot.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/kernels/collisional.hpp"
#include "tapdecay/bsr/lagrangian.hpp"
#include "tapdecay/bsr/models.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/snapshot.hpp"

namespace tapdecay::bsr {

class CollisionalColumn {
 public:
  CollisionalColumn(Collisional kernel, std::size_t particles, std::size_t nodes_per_particle,
                    double gravity)
      : k_(std::move(kernel)),
        per_(nodes_per_particle),
        n_(particles * nodes_per_particle),
        mu_(k_.parameters().mass / static_cast<double>(nodes_per_particle)),
        h_(k_.parameters().diameter / static_cast<double>(nodes_per_particle)),
        bond_(k_.body_modulus() / h_),
        bond_damping_(k_.body_viscosity() / h_),
        g_(gravity) {}

  std::size_t nodes() const { return n_; }
  std::size_t size() const { return 2 * n_; }
  double node_mass() const { return mu_; }
  double spacing() const { return h_; }
  const Collisional& kernel() const { return k_; }
  // Nodes i and i + 1 belong to one particle (a bond) or to two (a contact).
  bool bonded(std::size_t i) const { return (i + 1) % per_ != 0; }
  // The base's overlap with the lowest surface.
  double wall_overlap(BaseMotion b, std::span<const double> y) const {
    return 0.5 * h_ - (y[0] - b.position);
  }

  // 0, or 1 (recoverable) if two nodes crossed or node 0 passed the base.
  int rhs(BaseMotion b, std::span<const double> y, std::span<double> yd) const {
    if (!(y[0] > b.position)) return refuse_below_base(y[0], b.position);
    for (std::size_t i = 0; i + 1 < n_; ++i)
      if (!(y[2 * i + 2] > y[2 * i])) return refuse_crossing(i, y[2 * i], y[2 * i + 2]);
    for (std::size_t i = 0; i < n_; ++i) yd[2 * i] = y[2 * i + 1], yd[2 * i + 1] = -g_;
    const double inv_mu = 1.0 / mu_;
    yd[1] += k_.wall_force(wall_overlap(b, y), y[1] - b.velocity) * inv_mu;
    for (std::size_t i = 0; i + 1 < n_; ++i) {
      const double f = link_force(i, y);  // on node i + 1, > 0 upwards
      yd[2 * i + 1] -= f * inv_mu;
      yd[2 * i + 3] += f * inv_mu;
    }
    return 0;
  }
  NodeEnergies energies(BaseMotion b, std::span<const double> y) const {
    NodeEnergies e;
    for (std::size_t i = 0; i < n_; ++i) {
      e.kinetic += 0.5 * mu_ * y[2 * i + 1] * y[2 * i + 1];
      e.gravitational += mu_ * g_ * y[2 * i];
    }
    for (std::size_t i = 0; i + 1 < n_; ++i) {
      const double delta = h_ - (y[2 * i + 2] - y[2 * i]);
      e.interaction += bonded(i) ? 0.5 * bond_ * delta * delta : k_.contact_energy(delta);
    }
    e.wall = k_.wall_energy(wall_overlap(b, y));
    return e;
  }
  // dE/dt of E = energies().total() (Eq. 17 summed): the contacts' dashpots (<= 0), the base's
  // dashpot on node 0 and the moving base's spring work v_b k_w delta_w.
  double power(BaseMotion b, std::span<const double> y) const { return power(b, y, y); }
  // The same with the non-conservative forces of state y acting on the velocities of u: the
  // velocity-Verlet step's exact work (engine.hpp: forces at the half-step velocity, times the
  // full-step velocity, the mean of the two half steps they kick).
  double power(BaseMotion b, std::span<const double> y, std::span<const double> u) const {
    const double dw = wall_overlap(b, y), w = y[1] - b.velocity;
    return u[1] * k_.wall_viscous(dw, w) + b.velocity * k_.wall_conservative(dw) +
           contact_dissipation(y, u) + body_dissipation(y, u);
  }
  // The kernel's own dissipation alone (<= 0): the contacts' dashpots, pairs only.
  double contact_dissipation(std::span<const double> y) const { return contact_dissipation(y, y); }
  double contact_dissipation(std::span<const double> y, std::span<const double> u) const {
    double p = 0.0;
    for (std::size_t i = 0; i + 1 < n_; ++i) {
      if (bonded(i)) continue;
      const double v_n = y[2 * i + 3] - y[2 * i + 1];
      p += (u[2 * i + 3] - u[2 * i + 1]) * k_.contact_viscous(h_ - (y[2 * i + 2] - y[2 * i]), v_n);
    }
    return p;
  }
  // The bodies' internal (Kelvin-Voigt) dissipation (<= 0): -c_b v_n^2 per bond.
  double body_dissipation(std::span<const double> y, std::span<const double> u) const {
    double p = 0.0;
    for (std::size_t i = 0; i + 1 < n_; ++i) {
      if (!bonded(i)) continue;
      const double v_n = y[2 * i + 3] - y[2 * i + 1];
      p -= bond_damping_ * v_n * (u[2 * i + 3] - u[2 * i + 1]);
    }
    return p;
  }
  std::string last_failure() const { return failure_; }

  // The velocity-Verlet step bound of the column (the engine's bsr.method = verlet): per mode the
  // leapfrog map with the dashpot on the half-step velocity is stable iff h^2 omega^2 + 2 h gamma
  // <= 4 (docs/model.md, "Stability limit"), omega^2 and gamma bounded by the largest row sums of
  // |K|/mu and |C|/mu (Gershgorin) over the chain of bonds and contacts, as the DEM column's.
  double verlet_stability_limit() const {
    const OneSidedContact c = k_.particle_contact(), w = k_.base_contact();
    const double k_link = per_ > 1 ? std::max(c.stiffness, bond_) : c.stiffness;
    const double c_link = per_ > 1 ? std::max(c.damping, bond_damping_) : c.damping;
    double k_row = w.stiffness, c_row = w.damping;  // one node: the base contact alone
    if (n_ > 1) {
      k_row = std::max(w.stiffness + 2.0 * k_link, 4.0 * k_link);
      c_row = std::max(w.damping + 2.0 * c_link, 4.0 * c_link);
    }
    const double w2 = k_row / mu_, gamma = c_row / mu_;
    return (std::sqrt(gamma * gamma + 4.0 * w2) - gamma) / w2;
  }
  // The switching functions of the one-sided law's kinks, for CVODE's root finding
  // (BsrSettings::contact_events): per contact and for the base the overlap delta (closing,
  // opening) and, while it is positive, the normal velocity v_n (the dashpot's switch; +1 out of
  // contact, where it does not act).
  std::size_t switching_count() const { return 2 * (n_ / per_); }
  void switching_functions(BaseMotion b, std::span<const double> y, std::span<double> g) const {
    const double dw = wall_overlap(b, y);
    g[0] = dw, g[1] = dw > 0.0 ? y[1] - b.velocity : 1.0;
    std::size_t k = 2;
    for (std::size_t i = 0; i + 1 < n_; ++i) {
      if (bonded(i)) continue;
      const double delta = h_ - (y[2 * i + 2] - y[2 * i]);
      g[k++] = delta;
      g[k++] = delta > 0.0 ? y[2 * i + 3] - y[2 * i + 1] : 1.0;
    }
  }
  // In a free flight over the base at rest (every contact and the base open, one node per
  // particle: no bonds) every node falls with -g, so each gap changes linearly and node 0's gap to
  // the base quadratically: the time until the first one can close, exactly. 0 when a contact or
  // the base is closed, or the particles are bodies of several nodes (their bonds always act).
  double flight_horizon(BaseMotion b, std::span<const double> y) const {
    if (per_ > 1) return 0.0;
    const double gap_w = -wall_overlap(b, y), v0 = y[1] - b.velocity;
    if (!(gap_w > 0.0)) return 0.0;
    double t = g_ > 0.0   ? (v0 + std::sqrt(v0 * v0 + 2.0 * g_ * gap_w)) / g_
               : v0 < 0.0 ? gap_w / -v0
                          : HUGE_VAL;
    for (std::size_t i = 0; i + 1 < n_; ++i) {
      const double gap = (y[2 * i + 2] - y[2 * i]) - h_, v_n = y[2 * i + 3] - y[2 * i + 1];
      if (!(gap > 0.0)) return 0.0;
      if (v_n < 0.0) t = std::min(t, gap / -v_n);
    }
    return t;
  }

 private:
  // The force between nodes i and i + 1 on i + 1 (> 0: pushes them apart).
  double link_force(std::size_t i, std::span<const double> y) const {
    const double delta = h_ - (y[2 * i + 2] - y[2 * i]);
    const double v_n = y[2 * i + 3] - y[2 * i + 1];
    if (bonded(i)) return bond_ * delta - bond_damping_ * v_n;
    return k_.contact_force(delta, v_n);
  }
  // The two states the right-hand side refuses (recoverable: CVODE retries a shorter step), with
  // the reason kept for CVODE's message.
  int refuse_below_base(double z0, double zb) const {
    std::ostringstream why;
    why.precision(17);
    why << "node 0 passed the base (z_0 = " << z0 << " m, z_b = " << zb << " m)";
    failure_ = why.str();
    return 1;
  }
  int refuse_crossing(std::size_t i, double a, double b) const {
    std::ostringstream why;
    why.precision(17);
    why << "nodes " << i << " and " << i + 1 << " crossed (z = " << a << ", " << b << " m)";
    failure_ = why.str();
    return 1;
  }

  Collisional k_;
  std::size_t per_, n_;
  double mu_, h_, bond_, bond_damping_, g_;
  mutable std::string failure_;
};

// The collisional column in the protocol's terms (models.hpp's LagrangianModel interface; the
// lab-frame members from LabFrameNodes).
class CollisionalModel : public LabFrameNodes {
 public:
  CollisionalModel(const Collisional& kernel, const BsrSettings& s)
      : LabFrameNodes(static_cast<std::size_t>(s.n_particles * s.nodes_per_particle)),
        col_(kernel, static_cast<std::size_t>(s.n_particles),
             static_cast<std::size_t>(s.nodes_per_particle), s.gravity) {}

  const CollisionalColumn& column() const { return col_; }
  std::size_t size() const { return col_.size(); }
  // Nodes at the centres of their mass elements, every contact and bond at rest length: node i at
  // (i + 1/2) h (one node per particle: the DEM's column of touching particles).
  std::vector<double> initial_state() const {
    std::vector<double> y(size(), 0.0);
    for (std::size_t i = 0; i < col_.nodes(); ++i)
      y[2 * i] = (static_cast<double>(i) + 0.5) * col_.spacing();
    return y;
  }
  void configure(CvodeOptions& opt, std::span<const double>) const {
    opt.upper_band = opt.lower_band = std::min<long>(3, static_cast<long>(size()) - 1);
  }
  int rhs(BaseMotion b, std::span<const double> y, std::span<double> yd) const {
    return col_.rhs(b, y, yd);
  }
  std::string last_failure() const { return col_.last_failure(); }
  NodeEnergies energies(BaseMotion b, std::span<const double> y) const {
    return col_.energies(b, y);
  }
  bool on_base(BaseMotion b, std::span<const double> y) const {
    return col_.wall_overlap(b, y) > 0.0;
  }
  double height(std::span<const double> y) const {
    return y[2 * (col_.nodes() - 1)] - y[0] + col_.spacing();
  }
  double power(BaseMotion b, std::span<const double> y) const { return col_.power(b, y); }
  // For the root events (BsrSettings::contact_events) and bsr.method = verlet (engine.hpp).
  std::size_t switching_count() const { return col_.switching_count(); }
  void switching_functions(BaseMotion b, std::span<const double> y, std::span<double> g) const {
    col_.switching_functions(b, y, g);
  }
  double power(BaseMotion b, std::span<const double> y, std::span<const double> u) const {
    return col_.power(b, y, u);
  }
  double verlet_stability_limit() const { return col_.verlet_stability_limit(); }
  double flight_horizon(BaseMotion b, std::span<const double> y) const {
    return col_.flight_horizon(b, y);
  }

 private:
  CollisionalColumn col_;
};

struct KernelEntry;
// The registry entry (src/bsr/collisional.cpp; registered after the AnyKernel list).
KernelEntry collisional_entry();

}  // namespace tapdecay::bsr
