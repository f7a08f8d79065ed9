// Eulerian finite-volume discretisation of the 1D BSR equations (Eq. 16), docs/bsr.md.
//
// Grid: n cells of width dz = H/n on [0, H], centres z_k = (k + 1/2) dz. The grid moves with the
// base: z is the height above the base, u the velocity relative to it, and the frame's
// pseudo-force -a_b(t) joins gravity (energies() takes the base's state and returns lab-frame
// energies). Unknowns per cell: rho_k (mass per unit length, kg/m) and q_k = rho_k u_k (kg/s),
// interleaved y = (rho_0, q_0, rho_1, q_1, ...). Conservation form (the method of lines):
//
//   d rho_k/dt = -(M_{k+1/2} - M_{k-1/2}) / dz
//   d q_k/dt   = -(Q_{k+1/2} - Q_{k-1/2}) / dz + rho_k (F_k + phi_k (-g - a_b + A_k))
//   F_k        = sum_l phi_k phi_l rho_l dz Theta(z_k - z_l, u_k - u_l, rho_bar_k, rho_bar_l)
//   rho_bar_k  = sum_l rho_l dz W(z_k - z_l)     (density kernels only, l = k included)
//
// F is the midpoint quadrature of Eq. 16's integral over the cells l with |z_k - z_l| < r; it is
// antisymmetric pair by pair (Newton's third law), so the interaction conserves momentum exactly.
// phi_k = 1 except below the vacuum floor (below). A_k is the base, the wall kernel at z = 0: the
// mean of WallKernel::theta(h, u_k) over the heights h that the material of cell k occupies
// within the kernel's support (below, "The base").
//
// Fluxes: the kinetic flux-vector splitting of the pressureless gas (the zero-temperature kinetic
// scheme; Bouchut, Jin & Li 2003): at the face between a left state (rho^L, u^L) and a right one,
//
//   (M, Q) = rho^L max(u^L, 0) (1, u^L) + rho^R min(u^R, 0) (1, u^R).
//
// First order: rho^L = rho_k, u^L = u_k, rho^R = rho_{k+1}, u^R = u_{k+1}. MUSCL: rho and u are
// reconstructed linearly, rho^L = rho_k + s_k/2, rho^R = rho_{k+1} - s_{k+1}/2 with the minmod
// slope s_k = minmod(rho_k - rho_{k-1}, rho_{k+1} - rho_k), the same for the (vacuum-safe) u; both
// slopes are 0 in the first and last cell. The outflow of cell k is proportional to its own face
// densities, which minmod keeps between its neighbours' values (and 0 when rho_k = 0), so
// d rho_k/dt >= 0 whenever rho_k = 0 and its neighbours are >= 0: the semi-discrete system
// preserves positivity, for both reconstructions. For the first-order flux, sum_faces M = sum_k
// rho_k u_k, so the centre of mass moves exactly with the momentum (free fall is exact on any
// grid); MUSCL makes that hold to O(dz^2). Boundaries: a wall at z = 0 (M = Q = 0; the base kernel
// keeps the mass off it), free outflow into vacuum at z = H (only the upwind, outgoing part of the
// flux; mass that leaves is gone, outflow_rate()). Mass is conserved to round-off by the flux form
// as long as nothing leaves through the top.
//
// Vacuum. The velocity of a cell is
//   u_k = q_k / rho_k                       for rho_k >= rho_vac,
//   u_k = q_k max(rho_k, 0) / rho_vac^2     below (0 at rho_k <= 0),
// never a division by zero, and continuous in rho at rho_vac (a hard u := 0 below the floor would
// put a jump into the Newton iteration's difference-quotient Jacobian). It is the u of the fluxes,
// of the kernel's velocity differences, of the base's dashpot and of the kinetic energy (q u / 2).
// Below the floor the forces are switched off continuously as well, with
// phi_k = min(1, max(rho_k, 0)/rho_vac)^2: the pair interactions (both partners, so momentum stays
// exact) and gravity and the base. Without this, a sub-floor cell inside the base's support (A ~
// 1e8 m/s^2) accumulates momentum that its vanishing velocity never carries away, and the viscous
// part of density_aware (mu/(rho_bar_k rho_bar_l)) overflows next to vacuum when
// viscosity_exponent = 0. Mass below the floor thus is inert and moves only as it is carried in
// and out. rho_vac is a parameter: 1e-12 of close packing (default_vacuum_density). CVODE's
// absolute tolerance on rho must be well below it (1e-2 rho_vac or less; atol on q below rho_vac
// times a velocity scale): a cell just above the floor has u = q/rho with an error atol_q/rho_vac
// (docs/bsr.md, "Why the Eulerian scheme is built so").
//
// The base. The support h < h_c (d/2 by default) of the wall kernel is of the order of the cells,
// but a resting column penetrates it by only delta = sqrt(2 M g m/(rho_c k_w)) ~ 2 um. With the
// kernel sampled at the cell centre the force per unit mass of a cell is a fixed function of z,
// independent of its content, so no static equilibrium exists on the grid (a column sinks into
// the base, held up by a grid-scale "fountain"). Instead the material of cell k is taken to be
// packed against the cell's upper face at the density of the cell above where that is denser (the
// interface reconstruction of the lowest, partly filled cell of a column): it occupies heights
// [h_top - l, h_top], h_top = z_{k+1/2}, l = dz rho_k/max(rho_k, rho_{k+1}); the base energy is
// the mean of phi_w over that interval, and A_k is its dashpot's mean there plus, for the spring,
// minus the upwind difference of psi_k = (1/dz) dE_w/d rho_k across the face the cell's outflow
// crosses: its power is then exactly -dE_w/dt under first-order fluxes (docs/bsr.md, "Energy
// budget (Eq. 17)"; the mean of the spring over the material would do work that its energy does
// not pay for). A partly filled cell then adjusts its mass until its packed material penetrates
// the support by delta. A small grid-scale circulation remains at the base (docs/bsr.md, "Why
// the Eulerian scheme is built so").
// The base floor: with the wall kernel, no mass crosses the faces more than half a cell below
// the contact distance h_c (above the wall); the cells below stay empty (mass carried into them
// took the spring's energy at once: docs/bsr.md, Eq. 17 on this grid).
// Why the base's frame: on a grid fixed in the lab the base sweeps through the cells during a
// tap, and the packed-material mean then does work on the column that its energy does not
// account for (launches above the 2 v_peak that bounds any launch; docs/bsr.md, "Why the
// Eulerian scheme is built so"); in the base's frame the wall is at rest in the grid.
//
// Positivity is never enforced by clipping the state. The intended use is CVODE's constraints
// (constraints(): rho >= 0 on every accepted step, cvode.hpp) with stop_at_output, so that every
// output has rho >= 0; rhs() then accepts the negative values of CVODE's Newton iterates and treats
// them as vacuum (u = 0, phi = 0, no outflow, reconstructed face densities max(., 0)). A violation
// that CVODE projects onto rho = 0 changes the mass by a fraction of atol_rho dz: where the mass
// must hold to 1e-12, keep atol_rho at 1e-12 of the typical density. Without constraints,
// EulerianGrid::refuse_negative_density makes rhs() refuse (return 1, recoverable: CVODE retries
// with a smaller step) any rho_k < -rho_vac; that needs atol_rho well below rho_vac, or the step
// size collapses until CVODE reports a stale state as success (docs/bsr.md, "Why the Eulerian
// scheme is built so"). A non-finite component is always refused.
//
// Band: the equations of cell k involve cells k - c .. k + c, c = max(flux stencil (1 first order,
// 2 MUSCL; the base's packing uses k + 1), k_r (pair kernels) or 2 k_r (density kernels: rho_bar_l
// depends on l's neighbours)), k_r the largest j with j dz < r; in interleaved unknowns the
// half-width is 2c + 1.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"
#include "tapdecay/bsr/kernels/wall.hpp"
#include "tapdecay/bsr/lagrangian.hpp"  // BaseMotion, NodeEnergies

namespace tapdecay::bsr {

enum class Reconstruction {
  first_order,  // piecewise-constant cells
  muscl,        // piecewise-linear rho and u with minmod-limited slopes
};

// "first_order", "muscl"; anything else throws std::invalid_argument.
Reconstruction parse_reconstruction(std::string_view name);
std::vector<std::string> reconstruction_names();  // the names parse_reconstruction() accepts
std::string to_string(Reconstruction r);

// 1e-12 of close packing m/d, kg/m.
inline double default_vacuum_density(const Material& m) {
  return 1e-12 * close_packing_density(m);
}

struct EulerianGrid {
  std::size_t cells = 0;  // n >= 3
  double height = 0.0;    // H, m: the grid is [0, H], dz = H/n
  Reconstruction reconstruction = Reconstruction::first_order;
  double vacuum_density = 0.0;  // rho_vac > 0, kg/m
  // rhs() refuses (recoverable) a state with some rho_k < -rho_vac; for runs without CVODE
  // constraints, with atol_rho << rho_vac (see the header).
  bool refuse_negative_density = false;
  // wall_kernel: the base is the wall kernel at z = 0 (the "The base" paragraph above). mirror:
  // the images of the cells below z = 0 enter rho_bar and the pair sum, and the face z = 0
  // reflects (zero mass flux, the mirror state's momentum flux). Either way the grid moves with
  // the base.
  BaseTreatment base = BaseTreatment::wall_kernel;
};

// The motion of the grid in the lab, and the base relative to it. with_base: the grid moves with
// the base, the wall at z = 0 (the default; the mirror base needs it). In general (the flight
// frame of the protocol, run.cpp) the grid is at X(t) with velocity V and acceleration A, and the
// wall kernel sits at z = wall with velocity wall_velocity in the grid.
struct GridFrame {
  double position = 0.0, velocity = 0.0, acceleration = 0.0;  // X (m), V (m/s), A (m/s^2), lab
  double wall = 0.0, wall_velocity = 0.0;                     // z_b - X (m), v_b - V (m/s)
  GridFrame() = default;
  GridFrame(double x, double v, double a, double w, double wv)
      : position(x), velocity(v), acceleration(a), wall(w), wall_velocity(wv) {}
  // Implicit on purpose: a base's state is the frame that moves with it.
  GridFrame(BaseMotion b)  // NOLINT(google-explicit-constructor)
      : position(b.position), velocity(b.velocity), acceleration(b.acceleration) {}
};

namespace eulerian_detail {
// The base's force and energy per unit mass of a cell (packed_wall_average, eulerian_impl.hpp).
struct WallAverage {
  double theta = 0.0, potential = 0.0;
};
}  // namespace eulerian_detail

template <class K>
class EulerianColumn {
 public:
  // Throws InputError for an invalid grid (fewer than 3 cells, H or rho_vac not finite and > 0).
  EulerianColumn(K kernel, WallKernel wall, EulerianGrid grid, double gravity);

  std::size_t cells() const { return n_; }
  std::size_t size() const { return 2 * n_; }
  double cell_width() const { return dz_; }
  double height() const { return grid_.height; }
  double center(std::size_t k) const { return (static_cast<double>(k) + 0.5) * dz_; }
  const EulerianGrid& grid() const { return grid_; }
  const K& kernel() const { return kernel_; }
  // k_r: cells l != k within the kernel's support of cell k satisfy |k - l| <= k_r.
  std::size_t kernel_reach() const { return reach_; }

  // Right-hand side for CVODE: 0, or 1 (recoverable) for a non-finite value or, with
  // refuse_negative_density, rho_k < -rho_vac; last_failure() says which cell and why.
  int rhs(const GridFrame& frame, std::span<const double> y, std::span<double> ydot) const;
  // Kinetic (sum q u dz/2), gravitational (sum rho g z dz), interaction (pair kernels:
  // 1/2 sum_kl rho_k rho_l dz^2 phi(z_k - z_l), k = l included: the quadrature of the continuum
  // double integral; density kernels: sum rho_k dz e(rho_bar_k)) and base (sum rho_k dz phi_w), J.
  NodeEnergies energies(const GridFrame& frame, std::span<const double> y) const;
  // The power of the non-conservative forces, W (the right-hand side of Eq. 17 in the lab): the
  // kernel's viscous part, the base's dashpot, and the work of the base's spring on the moving base
  // (as LagrangianColumn::power). E(t) - E(0) - its integral is what the discretisation does
  // beyond Eq. 17 (the upwind fluxes, the base's packed-material means; docs/bsr.md measures it).
  // NaN with the mirror base.
  double power(const GridFrame& frame, std::span<const double> y) const;

  double total_mass(std::span<const double> y) const;      // sum rho_k dz, kg
  double momentum(std::span<const double> y) const;        // sum q_k dz, kg m/s
  double center_of_mass(std::span<const double> y) const;  // sum rho_k z_k dz / mass, m
  // Mass flux out through the top face z = H, kg/s (>= 0 for rho >= 0).
  double outflow_rate(std::span<const double> y) const;
  // The vacuum-safe velocity of cell k (see the header comment), m/s.
  double velocity(std::span<const double> y, std::size_t k) const;
  // rho_bar_k for every cell (density kernels; pair kernels: the same quadrature of W is not
  // defined, returns rho_k).
  std::vector<double> smoothed_density(std::span<const double> y) const;

  // Half-width of the Jacobian's band (state-independent; see the header comment).
  long band() const;
  // CVODE constraints: 1 (>= 0) for every rho_k, 0 for every q_k.
  std::vector<double> constraints() const;
  // Per-component absolute tolerances (rho_k: atol_rho, kg/m; q_k: atol_q, kg/s).
  std::vector<double> absolute_tolerances(double atol_rho, double atol_q) const;
  std::string last_failure() const { return failure_; }

 private:
  // The base's mean force and energy per unit mass of cell k; u: its velocity relative to the wall.
  eulerian_detail::WallAverage wall_average(double wall, std::span<const double> y, std::size_t k,
                                            double u) const;
  // The lowest face that mass crosses (the base floor; 0 with the mirror).
  std::size_t floor_face(const GridFrame& frame) const;
  // The base's force per unit mass on every cell, after velocities(): base_cons_ from the
  // chemical potential psi_k = (1/dz) dE_w/d rho_k of the base energy E_w (upwind differences, so
  // that its power is exactly -dE_w/dt under the first-order fluxes), base_visc_ the dashpot's
  // mean over the cell's packed material.
  void base_forces(const GridFrame& frame, std::span<const double> y) const;
  void velocities(std::span<const double> y) const;
  void smooth(std::span<const double> y) const;
  // The steps of rhs(), in its order. admissible(): false (failure_ set) for a state rhs() refuses.
  bool admissible(std::span<const double> y) const;
  // force_: the kernel's force per unit mass, each pair once, then the mirror's images.
  void pair_forces(std::span<const double> y) const;
  void mirror_forces(std::span<const double> y) const;
  // slope_rho_, slope_u_ (MUSCL), then mass_flux_ and mom_flux_ on every face.
  void slopes(std::span<const double> y) const;
  void fluxes(const GridFrame& frame, std::span<const double> y) const;
  // The reconstructed state of cell k at its face above (side = 1) or below (side = -1).
  void face_state(std::span<const double> y, std::size_t k, double side, double& rho,
                  double& u) const;

  K kernel_;
  WallKernel wall_;
  EulerianGrid grid_;
  std::size_t n_;
  double dz_, g_, rho_vac_;
  std::size_t reach_;
  std::vector<double> weights_;  // W(j dz), j = 0 .. k_r (density kernels)
  mutable std::vector<double> u_, phi_, rho_bar_, force_, slope_rho_, slope_u_, mass_flux_,
      mom_flux_, psi_, base_cons_, base_visc_;
  mutable std::string failure_;
};

}  // namespace tapdecay::bsr
