// Lagrangian mass-coordinate discretisation of the 1D BSR equations (Eq. 16), docs/bsr.md.
//
//   dz_i/dt = u_i
//   du_i/dt = -g + sum_j m_j Theta(z_i - z_j, u_i - u_j, rho_bar_i, rho_bar_j)
//                + Theta_w(z_i - z_b(t), u_i - v_b(t))
//   rho_bar_i = sum_j m_j W(z_i - z_j)           (density kernels only)
//
// n nodes carry the mass M = N m of the column in equal parts m_i = M/n: continuity holds by
// construction and vacuum is the absence of nodes. The integral of Eq. 16 over rho(eta) d eta is
// the sum over the nodes' masses. The state is interleaved, y = (z_0, u_0, z_1, u_1, ...), so that
// the Jacobian is banded with half-width 2k+1 (pair kernels) or 4k+1 (density kernels: rho_bar_j
// itself depends on j's neighbours), k the largest index distance of two nodes within the kernel's
// support. Nodes stay ordered in z; a step that would make two cross is refused as a recoverable
// error.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"
#include "tapdecay/bsr/kernels/wall.hpp"

namespace tapdecay::bsr {

struct BaseMotion {
  double position = 0.0, velocity = 0.0, acceleration = 0.0;
  double time = 0.0;  // s, the time this state is of (the Eulerian grid's flight frame uses it)
};

// How the base acts on the continuum (docs/bsr.md, "The base"):
//   wall_kernel  the wall kernel Theta_w(z - z_b, u - v_b) per unit mass (the DEM's base law);
//   mirror       the base is a mirror: the material's image below it (z -> 2 z_b - z,
//                u -> 2 v_b - u) enters rho_bar and the pair sum, so the base pushes with the
//                kernel's own pressure and viscosity (a DEM base with eps_w = eps).
enum class BaseTreatment { wall_kernel, mirror };

// Energies of a state, J: kinetic, gravitational (m g z), kernel potential and base potential.
struct NodeEnergies {
  double kinetic = 0, gravitational = 0, interaction = 0, wall = 0;
  double total() const { return kinetic + gravitational + interaction + wall; }
};

template <class K>
class LagrangianColumn {
 public:
  LagrangianColumn(K kernel, WallKernel wall, std::size_t nodes, double total_mass, double gravity,
                   BaseTreatment base = BaseTreatment::wall_kernel);

  std::size_t nodes() const { return n_; }
  std::size_t size() const { return 2 * n_; }
  double node_mass() const { return m_; }
  const K& kernel() const { return kernel_; }

  // Right-hand side for CVODE: 0, or 1 (recoverable) if two nodes have crossed.
  int rhs(BaseMotion base, std::span<const double> y, std::span<double> ydot) const;
  NodeEnergies energies(BaseMotion base, std::span<const double> y) const;
  // The power of the non-conservative forces, W: dE/dt of the semi-discrete system for E =
  // energies().total() (Eq. 17 summed over the nodes, with the base's terms):
  //   P = sum_{i<j} m^2 w_ij Theta_v,ij + sum_i m [u_i Theta_w,v(h_i, u_i - v_b) + v_b
  //   Theta_w,c(h_i)]
  // (the kernel's dissipation, <= 0; the base's dashpot; the work of the moving base's spring).
  // NaN with the mirror base (its work is not split out yet).
  double power(BaseMotion base, std::span<const double> y) const;
  // Half-width of the Jacobian's band for the current state (see the header comment).
  long band(std::span<const double> y) const;
  std::string last_failure() const { return failure_; }

 private:
  void smoothed_density(BaseMotion base, std::span<const double> y, std::vector<double>& rho) const;

  K kernel_;
  WallKernel wall_;
  std::size_t n_;
  double m_, g_, radius_;
  BaseTreatment base_;
  mutable std::vector<double> rho_;
  mutable std::string failure_;
};

}  // namespace tapdecay::bsr
