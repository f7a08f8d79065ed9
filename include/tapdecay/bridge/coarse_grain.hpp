// Coarse-graining of particle states into continuum fields (docs/bridge.md). Definitions after
// Goldhirsch (2010, Granular Matter 12, 239) and Weinhart, Thornton, Luding & Bokhove (2012,
// Granular Matter 14, 289), with a kernel phi of width w:
//
//   rho(r)   = sum_i m_i phi(r - r_i)                         density
//   j(r)     = sum_i m_i v_i phi(r - r_i)                     momentum density
//   V(r)     = j / rho                                        velocity
//   sigma(r) = sum_i m_i (v_i - V(r)) (v_i - V(r)) phi(r - r_i)   kinetic stress
//   T(r)     = tr(sigma) / (D rho)                            granular temperature (m^2/s^2)
//
// Empty regions (no 0/0): where rho < the density floor (CgOptions::density_floor), V = 0 and
// T = 0; sigma is then sum_i m_i v_i v_i phi (V = 0), so the energy identity
// sum_i m_i |v_i|^2 / 2 = integral (rho |V|^2 + tr sigma) / 2 holds in every cell, empty or not.
//
// Positions are plain arrays of dimension D = 1, 2, 3; the last coordinate is the vertical z (the
// axis of the column, of the profiles and of the base). Nothing here depends on a DEM scene.
//
// Boundary: none (the kernel spills below the base), or mirror_base: every particle has an image
// at 2 z_b - z with the same mass and the same velocity, and the fields are zero below z_b. By the
// kernel's symmetry, the integral over z >= z_b of a particle plus its image is 1, so mass and
// momentum integrate to their totals exactly for any width (an even extension of the fields; it
// does not impose V_z = 0 at the base).
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace tapdecay::bridge {

enum class KernelShape { gaussian, lucy };
KernelShape parse_kernel_shape(std::string_view name);  // "gaussian" | "lucy"; throws InputError
std::vector<std::string> kernel_shape_names();          // the names parse_kernel_shape() accepts
std::string_view kernel_shape_name(KernelShape s);

// A normalised, radially symmetric kernel phi(|x|) in D dimensions with support radius c.
//   gaussian: phi = A exp(-r^2 / (2 w^2)) for r < c = 3 w, A normalising it over that truncated
//             ball (Weinhart et al. 2012; MercuryCG's cut-off Gaussian).
//   lucy:     phi = C_D (1 + 3 r/c)(1 - r/c)^3 for r < c (Lucy 1977, AJ 82, 1013), C_1 = 5/(4c),
//             C_2 = 5/(pi c^2), C_3 = 105/(16 pi c^3); c is chosen so that the standard deviation
//             of each coordinate is w: c^2 = 21/2 w^2 (1D), 56/5 w^2 (2D), 12 w^2 (3D).
// So `width` is the per-axis standard deviation for the Lucy kernel and the untruncated one for
// the Gaussian (whose truncated std is 0.9866 w in 1D).
class Kernel {
 public:
  Kernel(KernelShape shape, int dim, double width);

  KernelShape shape() const { return shape_; }
  int dim() const { return dim_; }
  double width() const { return w_; }
  double cutoff() const { return c_; }

  double operator()(double r) const;  // phi(r), 1/m^D; 0 for r >= c
  // Radial derivatives phi'(r), phi''(r) inside the support (for the FFT error bound).
  double derivative(double r) const;
  double second_derivative(double r) const;

  // The marginal of one coordinate: phi_z(z) = integral of phi over the other D - 1 coordinates,
  // 1/m. A laterally averaged profile in a laterally unbounded (or periodic) domain is
  // sum_i m_i phi_z(z - z_i) / A_lateral. For D = 1 it is phi itself.
  double marginal(double z) const;
  // Its cumulative distribution, exactly 0 at z <= -c and 1 at z >= c (analytic in 1D, a table of
  // Gauss-Legendre integrals with cubic Hermite interpolation in 2D and 3D).
  double marginal_cdf(double z) const;

  // sup over x of |d^2 phi/dx_a^2| for any axis a, and sup |grad phi| (the FFT path's bound).
  double max_second_derivative() const;
  double max_gradient() const;
  // Jump of phi at the cutoff (the truncated Gaussian is discontinuous there; Lucy is C^2).
  double cutoff_jump() const;

 private:
  double marginal_direct(double z) const;
  KernelShape shape_;
  int dim_;
  double w_, c_, a_;  // a_: normalisation (A or C_D)
  std::vector<double> cdf_table_, pdf_table_;
  double table_step_ = 0.0;
};

// Particle states: n particles in D dimensions, positions and velocities row-major (n x D).
struct Particles {
  int dim = 1;
  std::vector<double> x, v, m;
  std::size_t size() const { return m.size(); }
};

enum class Boundary { none, mirror_base };
Boundary parse_boundary(std::string_view name);  // "none" | "mirror_base"
std::string_view boundary_name(Boundary b);

struct CgOptions {
  Boundary boundary = Boundary::none;
  double base = 0.0;  // z_b, the mirror plane (mirror_base only)
  // Lateral area (2D: length) that a profile is averaged over: profile densities are per unit
  // volume (per unit area in 2D) when set, per unit length of z when 1 (the 1D column: kg/m).
  double lateral_area = 1.0;
  // rho below this is empty (V = T = 0). <= 0: 1e-12 x mean particle mass x the kernel's peak
  // (phi(0) for grids, phi_z(0) / lateral_area for profiles).
  double density_floor = 0.0;
};

// Fields on n points in D dimensions. Vectors are n x D and tensors n x D x D, row-major.
struct Fields {
  int dim = 1;
  std::size_t points = 0;
  std::vector<double> density, momentum, velocity, kinetic_stress, granular_temperature;
  double density_floor = 0.0;  // the floor that was applied
};

// Laterally averaged profiles along z: cell averages over [edges[k], edges[k+1]] (edges strictly
// increasing), exact integrals of the marginal kernel, so sum_k rho_k (edges[k+1] - edges[k])
// lateral_area = total mass to round-off whenever the cells cover every particle's support. The
// kinetic stress of cell k uses the cell's own V_k. In 1D, these are the Eulerian solver's cells.
Fields profile_cells(const Particles& p, const Kernel& k, std::span<const double> edges,
                     const CgOptions& o = {});
// Point values of the laterally averaged profile at heights z (e.g. Lagrangian nodes).
Fields profile_points(const Particles& p, const Kernel& k, std::span<const double> z,
                      const CgOptions& o = {});

// A uniform D-dimensional grid of nodes origin + i * spacing, i in [0, count); flattened
// row-major with the last axis (z) fastest.
struct UniformGrid {
  int dim = 1;
  std::array<double, 3> origin{}, spacing{1, 1, 1};
  std::array<std::size_t, 3> count{1, 1, 1};
  std::size_t size() const;
  std::array<double, 3> node(std::size_t flat) const;
};

// Point values on a full grid, by the direct sum over the particles within the cutoff.
Fields grid_fields(const Particles& p, const Kernel& k, const UniformGrid& g,
                   const CgOptions& o = {});

// The same by the FFT path: mass, momentum and second moments (velocities relative to the mean
// velocity, which keeps sigma = S - j j / rho free of cancellation in a translating bed) deposited
// on the grid's nodes with multilinear (cloud-in-cell) weights, convolved with the kernel sampled
// on the nodes (FFTW, zero-padded: no wrap-around). The error at a node, per unit mass, is the
// multilinear interpolation error of phi (docs/bridge.md): fft_error_bound().
Fields grid_fields_fft(const Particles& p, const Kernel& k, const UniformGrid& g,
                       const CgOptions& o = {});
// Bound on |phi_fft - phi| at any node for one particle of unit mass, grid spacing h per axis:
//   smooth kernel (Lucy):  sum_a h_a^2 / 8 max|d^2 phi / dx_a^2|
//   truncated Gaussian:    the larger of that and the oscillation of phi over a cell straddling
//                          the cutoff, phi(c - |h|) (with |h| the cell diagonal).
double fft_error_bound(const Kernel& k, const UniformGrid& g);

// Gaussian time smoothing (Weinhart et al. 2012: the sums are averaged in time with a kernel
// psi): each output is sum_n psi(t_k - t_n) F_n / sum_n psi(t_k - t_n) with
// psi = exp(-(t_k - t_n)^2 / (2 tau^2)) cut off at 3 tau, normalised over the snapshots available
// (so mass stays exact and tau -> 0 is the identity). The sums rho, j and S = sum m v v phi are
// averaged; V = <j>/<rho> and sigma = <S> - <j><j>/<rho> follow from them, so sigma includes the
// temporal fluctuations of the velocity within the window (as in the space-time CG).
std::vector<Fields> time_smooth(std::span<const Fields> series, std::span<const double> times,
                                double tau);

}  // namespace tapdecay::bridge
