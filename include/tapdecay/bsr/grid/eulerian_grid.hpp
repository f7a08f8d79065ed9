// The Eulerian finite-volume discretisation of the BSR equations (Eq. 16) in 2D (x-z, the slot)
// and 3D (x-y-z) for rho and the momentum vector q = rho u (docs/bsr.md, "The 2D/3D Eulerian
// solver"): the 1D Eulerian grid's scheme (eulerian.hpp) dimension by dimension, with the kernel
// force from the FFT sums of kernel_sum.hpp.
//
// Grid: the CellGrid of cell_grid.hpp, z (vertical, the last axis) over [0, H] in the frame of
// eulerian.hpp's GridFrame (z the height in the grid, u relative to it; the frame's pseudo-force
// -A joins gravity; energies() returns lab-frame energies). Unknowns per cell c (flat index of
// cell_grid.hpp), 1 + D of them interleaved: y[(1 + D) c] = rho_c, y[(1 + D) c + 1 + a] = q_a,c.
// Conservation form (the method of lines):
//
//   d rho_c/dt = - sum_a (M^a_{c+1/2} - M^a_{c-1/2}) / h_a
//   d q_b,c/dt = - sum_a (Q^a_b,{c+1/2} - Q^a_b,{c-1/2}) / h_a
//                + rho_c (F_b,c + phi_c (-(g + A) delta_bz + A^base_c delta_bz + A^side_b,c))
//   F_c        = phi_c sum_j phi_j m_j Theta(x_c - x_j, u_c - u_j),   m_j = rho_j h^D,
//
// F the midpoint quadrature of Eq. 16's integral (PairKernelSum, by FFT), j over the cells,
// periodic copies and mirror images within the reach; phi the vacuum weight of eulerian.hpp
// (eulerian_detail::vacuum_weight; the sum runs with rho phi as its density and the result is
// multiplied by phi_c, so both partners carry their weight as in 1D).
//
// Fluxes (per axis a, at the face between a lower state L and an upper state R): the kinetic
// flux-vector splitting of the pressureless gas of eulerian.hpp, along the face normal,
//
//   (M, Q_b) = rho^L max(u_a^L, 0) (1, u_b^L) + rho^R min(u_a^R, 0) (1, u_b^R),
//
// first order (the cell values). The outflow of a cell is proportional to its own density, so
// d rho_c/dt >= 0 whenever rho_c = 0 (positivity, with CVODE's constraints as in 1D; never by
// clipping), and the flux form conserves mass to round-off while nothing leaves through the top.
// The velocity is eulerian_detail::vacuum_safe_velocity (the vacuum floor rho_vac).
//
// Sides. z: the base at the bottom (the wall kernel as a function of the height above it, per
// column exactly the 1D grid's packed-material mean and upwind chemical potential, the base floor
// and the closed face z = 0: eulerian.hpp, "The base") and a free surface into vacuum at the top
// (outflow only). Lateral axes (x; y in 3D), per side:
//   periodic - the grid repeats (the kernel sum wraps, so do the fluxes);
//   mirror   - the kernel sum sees the mirror images (cell_grid.hpp) and the face reflects: zero
//              mass flux, the mirror state's momentum flux (the 1D mirror base of eulerian.hpp);
//   wall     - a wall kernel (its own k_w, zeta_w, eps_w) as a function of the distance to the
//              wall, averaged over the cell's width (the cell's material taken as uniform across
//              it), and a closed face; the kernel sum sees nothing beyond (vacuum).
// A scene without wall sides computes no wall terms.
//
// Band: the equations of cell c involve the cells of its column within c_z = max(2, K_z) (the
// base's packing and chemical potential reach two cells, the pair kernel K_z) and the lateral
// neighbours within K_x (K_y); in the interleaved unknowns the vertical part is a band of
// half-width (1 + D)(c_z + 1) - 1, which band() returns: the preconditioner of BDF + GMRES
// (cvode.hpp's bdf_gmres, CVODE's band preconditioner from difference quotients) then holds each
// column's vertical coupling exactly and drops the lateral one.
//
// Pair kernels only (PairKernelSum); density_aware (DensityAwareSum) is not wired in (its vacuum
// weights enter rho_bar as well).
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/eulerian.hpp"  // GridFrame
#include "tapdecay/bsr/grid/kernel_sum.hpp"
#include "tapdecay/bsr/kernels/wall.hpp"
#include "tapdecay/bsr/lagrangian.hpp"  // NodeEnergies

namespace tapdecay::bsr::grid {

// How a lateral side bounds the material (the header).
enum class LateralSide { periodic, mirror, wall };

std::string_view to_string(LateralSide s);

struct EulerianBoxGrid {
  int dim = 3;  // 2 (x, z) or 3 (x, y, z)
  // Per axis in CellGrid's order, z last: 3D {n_x, n_y, n_z}, 2D {n_x, n_z, 1}; the height of the
  // grid is n_z h_z.
  std::array<std::size_t, 3> cells{1, 1, 1};
  Vec spacing{1.0, 1.0, 1.0};  // h_a, m
  // [lateral axis: x, then y in 3D][lower, upper]
  std::array<std::array<LateralSide, 2>, 2> sides{{{LateralSide::periodic, LateralSide::periodic},
                                                   {LateralSide::periodic, LateralSide::periodic}}};
  double vacuum_density = 0.0;  // rho_vac > 0, kg/m^D
  // rhs() refuses (recoverable) a state with some rho_c < -rho_vac (eulerian.hpp).
  bool refuse_negative_density = false;
};

// What rhs() did, for the benches: calls and the time in the kernel sum.
struct BoxRhsStats {
  long calls = 0;
  double kernel_seconds = 0.0, total_seconds = 0.0;
};

template <PairKernel K>
class EulerianBox {
 public:
  // Throws InputError naming the key and the bound for an invalid grid: dim, cells (z >= 4; a
  // lateral axis >= 1), a spacing too coarse for the kernel radius r (h_a > r/2), a box smaller
  // than the kernel support (a periodic extent below 2 r, a walled or mirrored extent below r, a
  // height below r + the base's support), rho_vac not finite and > 0.
  EulerianBox(K kernel, WallKernel base, std::optional<WallKernel> side_wall, EulerianBoxGrid grid,
              double gravity);
  ~EulerianBox();
  EulerianBox(EulerianBox&&) noexcept;
  EulerianBox& operator=(EulerianBox&&) noexcept;

  const CellGrid& cell_grid() const { return cells_; }
  const EulerianBoxGrid& grid() const { return grid_; }
  int dim() const { return grid_.dim; }
  std::size_t cells() const { return n_; }
  std::size_t components() const { return nv_; }  // 1 + D per cell
  std::size_t size() const { return nv_ * n_; }
  double height() const { return cells_.extent(dim() - 1); }
  std::array<long, 3> kernel_reach() const { return reach_; }

  // Right-hand side for CVODE: 0, or 1 (recoverable) for a non-finite value or, with
  // refuse_negative_density, rho_c < -rho_vac; last_failure() says which cell and why.
  int rhs(const GridFrame& frame, std::span<const double> y, std::span<double> ydot);
  // Kinetic (sum q.u V/2, lab frame), gravitational (sum m g z, lab), interaction (pair kernels:
  // 1/2 sum_ij m_i m_j phi, PairKernelSum::energy) and wall (base and side walls), J (per unit
  // depth in 2D).
  NodeEnergies energies(const GridFrame& frame, std::span<const double> y);
  // The power of the non-conservative forces (the right-hand side of Eq. 20 in the lab): the
  // kernel's viscous part, the dashpots of the base and of the side walls, and the work of the
  // base's spring on the moving base (as eulerian.hpp's power()), W.
  double power(const GridFrame& frame, std::span<const double> y);

  double total_mass(std::span<const double> y) const;                // kg (per unit depth in 2D)
  double momentum(std::span<const double> y, int axis) const;        // kg m/s
  double center_of_mass(std::span<const double> y, int axis) const;  // m, in the grid
  // Mass flux out through the top, kg/s (per unit depth in 2D).
  double outflow_rate(std::span<const double> y) const;
  double velocity(std::span<const double> y, std::size_t cell, int axis) const;

  // Half-width of the vertical band (the header).
  long band() const;
  // CVODE constraints: 1 (>= 0) for every rho_c, 0 for the momenta.
  std::vector<double> constraints() const;
  std::vector<double> absolute_tolerances(double atol_rho, double atol_q) const;
  std::string last_failure() const { return failure_; }
  BoxRhsStats stats() const { return stats_; }
  // The kernel sum's method (fft by default; direct: the stencil, cheaper on tiny grids).
  void set_kernel_method(Method m) { method_ = m; }

 private:
  struct Work;
  bool admissible(std::span<const double> y);
  void velocities(std::span<const double> y);
  void kernel_forces(bool with_velocity);
  std::size_t floor_face(const GridFrame& frame) const;
  // The 1D base of eulerian_impl.hpp on the column starting at cell c0 (z stride 1).
  void base_forces(const GridFrame& frame, std::span<const double> y, std::size_t c0);
  double base_energy(const GridFrame& frame, std::span<const double> y, std::size_t c0) const;
  using WallAverage = eulerian_detail::WallAverage;
  WallAverage base_average(double wall, std::span<const double> y, std::size_t c, std::size_t k,
                           double u) const;
  // Side walls: the mean force and energy per unit mass of a cell spanning the distances
  // [lo, lo + h] from a wall, w the rate at which the distance grows.
  WallAverage side_average(double lo, double h, double w) const;
  void side_forces(std::span<const double> y);
  double side_energy(std::span<const double> y) const;
  void fluxes(const GridFrame& frame, std::span<const double> y, std::span<double> ydot) const;

  K kernel_;
  WallKernel base_;
  std::optional<WallKernel> side_;
  EulerianBoxGrid grid_;
  CellGrid cells_;
  std::size_t n_, nv_;
  double g_, rho_vac_;
  std::array<long, 3> reach_{0, 0, 0};
  std::array<std::size_t, 3> stride_{0, 0, 1};
  std::unique_ptr<Work> work_;
  std::string failure_;
  BoxRhsStats stats_;
  Method method_ = Method::fft;
};

// CVODE options for a box, as EulerianModel sets them for the 1D grid: absolute tolerances well
// below the vacuum floor (atol_rho on rho, atol_q on q), rho >= 0 on every accepted step, every
// output an accepted step, and the vertical band (BDF + GMRES: the band preconditioner's width).
template <PairKernel K>
void configure(const EulerianBox<K>& box, CvodeOptions& opt, double atol_rho, double atol_q) {
  opt.atol_vector = box.absolute_tolerances(atol_rho, atol_q);
  opt.constraints = box.constraints();
  opt.stop_at_output = true;
  opt.upper_band = opt.lower_band = box.band();
}

// Integrates y from t0 through the output times (increasing, > t0) with CVODE, the grid in the
// frame frame_at(t) (a GridFrame); calls at(t, y) after each output. Returns CVODE's counters.
template <PairKernel K, class FrameAt, class At>
CvodeStats integrate(EulerianBox<K>& box, const FrameAt& frame_at, const CvodeOptions& opt,
                     double t0, std::vector<double>& y, const std::vector<double>& outputs,
                     const At& at) {
  Cvode* self = nullptr;
  Cvode cv(
      box.size(),
      [&](double t, std::span<const double> yy, std::span<double> yd) {
        const int rc = box.rhs(frame_at(t), yy, yd);
        if (rc != 0 && self) self->set_rhs_failure_reason(box.last_failure());
        return rc;
      },
      opt);
  self = &cv;
  cv.initialize(t0, y);
  for (double t : outputs) {
    cv.advance(t, y);
    at(t, y);
  }
  return cv.stats();
}

}  // namespace tapdecay::bsr::grid
