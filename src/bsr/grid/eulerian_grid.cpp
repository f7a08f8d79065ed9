// The 2D/3D Eulerian solver (include/tapdecay/bsr/grid/eulerian_grid.hpp): fluxes per axis, the
// kernel force by FFT, the base per column as on the 1D grid (eulerian_impl.hpp), side walls.
#include "tapdecay/bsr/grid/eulerian_grid.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "tapdecay/bsr/eulerian_impl.hpp"  // eulerian_detail
#include "tapdecay/bsr/kernels/pure_bsr.hpp"
#include "tapdecay/bsr/kernels/smooth.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr::grid {

std::string_view to_string(LateralSide s) {
  switch (s) {
    case LateralSide::periodic:
      return "periodic";
    case LateralSide::mirror:
      return "mirror";
    case LateralSide::wall:
      return "wall";
  }
  return "?";
}

namespace {

// The cell grid of the kernel sums: lateral periodic/mirror as given, a wall side is vacuum to
// the sum (its force is the wall kernel); z is vacuum on both sides (the base is a wall kernel).
CellGrid kernel_grid(const EulerianBoxGrid& g) {
  CellGrid c;
  c.dim = g.dim;
  c.cells = g.cells;
  c.spacing = g.spacing;
  if (g.dim == 2) c.cells[2] = 1, c.spacing[2] = 1.0;
  auto side = [](LateralSide s) {
    return s == LateralSide::periodic ? Side::periodic
                                      : (s == LateralSide::mirror ? Side::mirror : Side::vacuum);
  };
  for (int a = 0; a + 1 < g.dim; ++a) c.sides[a] = {side(g.sides[a][0]), side(g.sides[a][1])};
  c.sides[g.dim - 1] = {Side::vacuum, Side::vacuum};
  if (g.dim == 2) c.sides[2] = {Side::periodic, Side::periodic};
  return c;
}

// What validate() (cell_grid.hpp) does not check: the solver's own bounds (the header).
std::vector<std::string> box_problems(const EulerianBoxGrid& g, double radius, double base_support,
                                      bool side_wall) {
  std::vector<std::string> p;
  auto add = [&](const std::string& s) { p.push_back("eulerian box: " + s); };
  if (g.dim != 2 && g.dim != 3) {
    add("dim = " + std::to_string(g.dim) + " must be 2 or 3");
    return p;
  }
  const int z = g.dim - 1;
  if (g.cells[z] < 4) add("cells[z] = " + std::to_string(g.cells[z]) + " must be >= 4");
  if (!(std::isfinite(g.vacuum_density) && g.vacuum_density > 0.0))
    add("vacuum_density must be finite and > 0");
  const double height = static_cast<double>(g.cells[z]) * g.spacing[z];
  if (std::isfinite(height) && height < radius + base_support) {
    std::ostringstream s;
    s << "height = cells[z] spacing[z] = " << height
      << " m is below the kernel radius r + the base's support h_c = " << radius + base_support
      << " m (the box is smaller than the kernel support)";
    add(s.str());
  }
  for (int a = 0; a < z; ++a) {
    const char* n = a == 0 ? "x" : "y";
    const bool walled = g.sides[a][0] == LateralSide::wall || g.sides[a][1] == LateralSide::wall;
    const double extent = static_cast<double>(g.cells[a]) * g.spacing[a];
    if (walled && !side_wall)
      add(std::string("sides[") + n + "]: a wall side needs the side walls' wall kernel");
    if (walled && extent < radius) {
      std::ostringstream s;
      s << "extent[" << n << "] = " << extent << " m between walls is below r = " << radius
        << " m (the box is smaller than the kernel support)";
      add(s.str());
    }
    const bool lo = g.sides[a][0] == LateralSide::periodic,
               hi = g.sides[a][1] == LateralSide::periodic;
    if (lo != hi) add(std::string("sides[") + n + "]: periodic on one side only (both or neither)");
  }
  return p;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

template <PairKernel K>
struct EulerianBox<K>::Work {
  Work(const K& k, const CellGrid& g) : sum(k, g) {}
  PairKernelSum<K> sum;
  std::array<std::vector<double>, 3> u, zeros, side, side_visc;
  std::vector<double> phi, rho_eff, psi, base_cons, base_visc;
  VectorField force, force0;
};

template <PairKernel K>
EulerianBox<K>::EulerianBox(K kernel, WallKernel base, std::optional<WallKernel> side_wall,
                            EulerianBoxGrid grid, double gravity)
    : kernel_(std::move(kernel)),
      base_(std::move(base)),
      side_(std::move(side_wall)),
      grid_(grid),
      g_(gravity),
      rho_vac_(grid.vacuum_density) {
  const double r = kernel_.capabilities().radius;
  std::vector<std::string> p = box_problems(grid_, r, base_.support(), side_.has_value());
  if (p.empty()) {
    cells_ = kernel_grid(grid_);
    try {
      validate(cells_, r);
    } catch (const InputError& e) {
      p.insert(p.end(), e.problems().begin(), e.problems().end());
    }
  }
  if (!p.empty()) throw InputError(p);
  n_ = cells_.size();
  nv_ = 1 + static_cast<std::size_t>(grid_.dim);
  reach_ = grid::kernel_reach(cells_, r);
  stride_ = {cells_.cells[1] * cells_.cells[2], cells_.cells[2], 1};
  if (grid_.dim == 2) stride_ = {cells_.cells[1], 1, 1};
  work_ = std::make_unique<Work>(kernel_, cells_);
  Work& w = *work_;
  for (int a = 0; a < grid_.dim; ++a) {
    w.u[a].assign(n_, 0.0);
    w.zeros[a].assign(n_, 0.0);
    w.side[a].assign(n_, 0.0);
    w.side_visc[a].assign(n_, 0.0);
  }
  w.phi.assign(n_, 0.0);
  w.rho_eff.assign(n_, 0.0);
  w.psi.assign(n_, 0.0);
  w.base_cons.assign(n_, 0.0);
  w.base_visc.assign(n_, 0.0);
}

template <PairKernel K>
EulerianBox<K>::~EulerianBox() = default;
template <PairKernel K>
EulerianBox<K>::EulerianBox(EulerianBox&&) noexcept = default;
template <PairKernel K>
EulerianBox<K>& EulerianBox<K>::operator=(EulerianBox&&) noexcept = default;

template <PairKernel K>
double EulerianBox<K>::velocity(std::span<const double> y, std::size_t c, int a) const {
  return eulerian_detail::vacuum_safe_velocity(y[nv_ * c], y[nv_ * c + 1 + a], rho_vac_);
}

template <PairKernel K>
bool EulerianBox<K>::admissible(std::span<const double> y) {
  for (std::size_t c = 0; c < n_; ++c) {
    const double rho = y[nv_ * c];
    bool finite = std::isfinite(rho);
    for (std::size_t b = 1; b < nv_; ++b) finite = finite && std::isfinite(y[nv_ * c + b]);
    const bool negative = grid_.refuse_negative_density && rho < -rho_vac_;
    if (!finite || negative) {
      const auto i = cells_.index(c);
      std::ostringstream why;
      why << "eulerian box cell (" << i[0] << ", " << i[1] << ", " << i[2] << "): rho = " << rho
          << (negative ? " (below -rho_vac)" : " (a component not finite)");
      failure_ = why.str();
      return false;
    }
  }
  return true;
}

template <PairKernel K>
void EulerianBox<K>::velocities(std::span<const double> y) {
  Work& w = *work_;
  for (std::size_t c = 0; c < n_; ++c) {
    const double rho = y[nv_ * c];
    for (int a = 0; a < grid_.dim; ++a) w.u[a][c] = velocity(y, c, a);
    w.phi[c] = eulerian_detail::vacuum_weight(rho, rho_vac_);
    w.rho_eff[c] = rho > 0.0 ? rho * w.phi[c] : 0.0;
  }
}

// F_c = phi_c sum_j phi_j m_j Theta (the header): the sum with rho phi as its density.
template <PairKernel K>
void EulerianBox<K>::kernel_forces(bool with_velocity) {
  Work& w = *work_;
  const auto& u = with_velocity ? w.u : w.zeros;
  VectorField& f = with_velocity ? w.force : w.force0;
  w.sum.forces(method_, {w.rho_eff, {u[0], u[1], u[2]}}, f);
  for (int a = 0; a < grid_.dim; ++a)
    for (std::size_t c = 0; c < n_; ++c) f[a][c] *= w.phi[c];
}

template <PairKernel K>
std::size_t EulerianBox<K>::floor_face(const GridFrame& frame) const {
  const int z = grid_.dim - 1;
  const double hz = grid_.spacing[z];
  const double f = std::floor((frame.wall + base_.support()) / hz - 0.5);
  return static_cast<std::size_t>(std::clamp(f, 0.0, static_cast<double>(grid_.cells[z] - 1)));
}

// eulerian_impl.hpp's wall_average on cell k of the column starting at c0.
template <PairKernel K>
typename EulerianBox<K>::WallAverage EulerianBox<K>::base_average(double wall,
                                                                  std::span<const double> y,
                                                                  std::size_t c0, std::size_t k,
                                                                  double u) const {
  return eulerian_detail::cell_wall_average(
      base_, wall, grid_.spacing[grid_.dim - 1], grid_.cells[grid_.dim - 1],
      [&](std::size_t j) { return y[nv_ * (c0 + j)]; }, k, u);
}

// The 1D column's base force (eulerian_detail::packed_base_forces) on the column starting at c0.
template <PairKernel K>
void EulerianBox<K>::base_forces(const GridFrame& frame, std::span<const double> y,
                                 std::size_t c0) {
  Work& w = *work_;
  const int z = grid_.dim - 1;
  eulerian_detail::packed_base_forces(
      base_, frame, grid_.cells[z], grid_.spacing[z], floor_face(frame),
      [&](std::size_t k) { return y[nv_ * (c0 + k)]; },
      [&](std::size_t k) { return w.u[z][c0 + k]; }, w.psi.data() + c0, w.base_cons.data() + c0,
      w.base_visc.data() + c0);
}

template <PairKernel K>
double EulerianBox<K>::base_energy(const GridFrame& frame, std::span<const double> y,
                                   std::size_t c0) const {
  const int z = grid_.dim - 1;
  const double v = cells_.cell_volume();
  double e = 0.0;
  for (std::size_t k = 0; k < grid_.cells[z]; ++k)
    e += y[nv_ * (c0 + k)] * v * base_average(frame.wall, y, c0, k, 0.0).potential;
  return e;
}

// A cell whose material spans the distances [lo, lo + h] from a side wall, w the rate at which the
// distance grows (WallKernel's w = u - v_b along the wall's normal): the means over the cell's
// width (uniform material) of theta and phi_w, two-point Gauss-Legendre on the part inside the
// support (exact: theta is linear and phi_w quadratic there).
template <PairKernel K>
typename EulerianBox<K>::WallAverage EulerianBox<K>::side_average(double lo, double h,
                                                                  double w) const {
  const double hc = side_->support();
  const double upper = std::min(lo + h, hc);
  if (lo >= upper) return {};
  const double half = 0.5 * (upper - lo), mid = 0.5 * (upper + lo);
  const double x = half / std::sqrt(3.0), scale = half / h;
  return {scale * (side_->theta(mid - x, w) + side_->theta(mid + x, w)),
          scale * (side_->potential(mid - x) + side_->potential(mid + x))};
}

// Side walls' force per unit mass (side: spring and dashpot, side_visc: the dashpot) on the cells
// within the wall kernel's support of a wall side (the header).
template <PairKernel K>
void EulerianBox<K>::side_forces(std::span<const double> y) {
  (void)y;
  if (!side_) return;
  Work& w = *work_;
  for (int a = 0; a + 1 < grid_.dim; ++a) {
    std::fill(w.side[a].begin(), w.side[a].end(), 0.0);
    std::fill(w.side_visc[a].begin(), w.side_visc[a].end(), 0.0);
    const std::size_t na = grid_.cells[a], s = stride_[a];
    const double h = grid_.spacing[a];
    for (int side = 0; side < 2; ++side) {
      if (grid_.sides[a][side] != LateralSide::wall) continue;
      const double sign = side == 0 ? 1.0 : -1.0;  // the wall pushes towards the interior
      for (std::size_t c = 0; c < n_; ++c) {
        const std::size_t ia = (c / s) % na;
        const double lo = static_cast<double>(side == 0 ? ia : na - 1 - ia) * h;
        if (lo >= side_->support()) continue;
        const double away = sign * w.u[a][c];  // the rate at which the distance grows
        const double total = side_average(lo, h, away).theta;
        const double still = side_average(lo, h, 0.0).theta;
        w.side[a][c] += sign * total;
        w.side_visc[a][c] += sign * (total - still);
      }
    }
  }
}

template <PairKernel K>
double EulerianBox<K>::side_energy(std::span<const double> y) const {
  if (!side_) return 0.0;
  const double v = cells_.cell_volume();
  double e = 0.0;
  for (int a = 0; a + 1 < grid_.dim; ++a) {
    const std::size_t na = grid_.cells[a], s = stride_[a];
    for (int side = 0; side < 2; ++side) {
      if (grid_.sides[a][side] != LateralSide::wall) continue;
      for (std::size_t c = 0; c < n_; ++c) {
        const std::size_t ia = (c / s) % na;
        const double lo = static_cast<double>(side == 0 ? ia : na - 1 - ia) * grid_.spacing[a];
        if (lo < side_->support())
          e += y[nv_ * c] * v * side_average(lo, grid_.spacing[a], 0.0).potential;
      }
    }
  }
  return e;
}

// The flux divergence into ydot (which it overwrites), axis by axis (the header's boundaries).
template <PairKernel K>
void EulerianBox<K>::fluxes(const GridFrame& frame, std::span<const double> y,
                            std::span<double> ydot) const {
  std::fill(ydot.begin(), ydot.end(), 0.0);
  const Work& w = *work_;
  const int dim = grid_.dim, z = dim - 1;
  const std::size_t floor = floor_face(frame);
  for (int a = 0; a < dim; ++a) {
    const std::size_t s = stride_[a], na = grid_.cells[a];
    const double inv_h = 1.0 / grid_.spacing[a];
    // The kinetic split flux from cell l (below) to cell r (above) along a.
    auto face = [&](std::size_t l, std::size_t r) {
      const double ml = y[nv_ * l] * std::max(w.u[a][l], 0.0);
      const double mr = y[nv_ * r] * std::min(w.u[a][r], 0.0);
      const double m = (ml + mr) * inv_h;
      ydot[nv_ * l] -= m;
      ydot[nv_ * r] += m;
      for (int b = 0; b < dim; ++b) {
        const double q = (ml * w.u[b][l] + mr * w.u[b][r]) * inv_h;
        ydot[nv_ * l + 1 + b] -= q;
        ydot[nv_ * r + 1 + b] += q;
      }
    };
    const LateralSide lower = a < z ? grid_.sides[a][0] : LateralSide::wall;
    const LateralSide upper = a < z ? grid_.sides[a][1] : LateralSide::wall;
    for (std::size_t c = 0; c < n_; ++c) {
      const std::size_t ia = (c / s) % na;
      const double rho = y[nv_ * c], ua = w.u[a][c];
      if (ia + 1 < na) {
        if (!(a == z && ia + 1 <= floor)) face(c, c + s);  // the base floor (eulerian.hpp)
      } else if (a == z) {                                 // the free surface: outflow only
        const double m = rho * std::max(ua, 0.0) * inv_h;
        ydot[nv_ * c] -= m;
        for (int b = 0; b < dim; ++b) ydot[nv_ * c + 1 + b] -= m * w.u[b][c];
      } else if (upper == LateralSide::periodic) {
        face(c, c - (na - 1) * s);
      } else if (upper == LateralSide::mirror) {  // M = 0, Q_a = 2 rho u_a^2 into the wall
        ydot[nv_ * c + 1 + a] -= 2.0 * rho * std::max(ua, 0.0) * ua * inv_h;
      }
      if (ia == 0 && a < z && lower == LateralSide::mirror)
        ydot[nv_ * c + 1 + a] += 2.0 * rho * std::min(ua, 0.0) * ua * inv_h;
    }
  }
}

template <PairKernel K>
int EulerianBox<K>::rhs(const GridFrame& frame, std::span<const double> y, std::span<double> ydot) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!admissible(y)) return 1;
  velocities(y);
  const auto tk = std::chrono::steady_clock::now();
  kernel_forces(true);
  stats_.kernel_seconds += seconds_since(tk);
  Work& w = *work_;
  std::fill(w.base_cons.begin(), w.base_cons.end(), 0.0);
  std::fill(w.base_visc.begin(), w.base_visc.end(), 0.0);
  const std::size_t nz = grid_.cells[grid_.dim - 1];
  for (std::size_t c0 = 0; c0 < n_; c0 += nz) base_forces(frame, y, c0);
  side_forces(y);
  fluxes(frame, y, ydot);
  const int z = grid_.dim - 1;
  for (std::size_t c = 0; c < n_; ++c) {
    const double rho = y[nv_ * c], phi = w.phi[c];
    for (int b = 0; b < grid_.dim; ++b) {
      double external = side_ && b < z ? w.side[b][c] : 0.0;
      if (b == z) external = -g_ - frame.acceleration + w.base_cons[c] + w.base_visc[c];
      ydot[nv_ * c + 1 + b] += rho * (w.force[b][c] + phi * external);
    }
  }
  ++stats_.calls;
  stats_.total_seconds += seconds_since(t0);
  return 0;
}

template <PairKernel K>
NodeEnergies EulerianBox<K>::energies(const GridFrame& frame, std::span<const double> y) {
  NodeEnergies e;
  const int z = grid_.dim - 1;
  const double v = cells_.cell_volume();
  std::vector<double> rho(n_);
  for (std::size_t c = 0; c < n_; ++c) {
    rho[c] = y[nv_ * c];
    const double m = rho[c] * v, zc = cells_.center(c)[z];
    double ke = 0.0;
    for (int b = 0; b < grid_.dim; ++b) ke += y[nv_ * c + 1 + b] * velocity(y, c, b);
    // The lab frame: u_z = u_z' + V, z = z' + X.
    e.kinetic += 0.5 * ke * v + y[nv_ * c + 1 + z] * v * frame.velocity +
                 0.5 * m * frame.velocity * frame.velocity;
    e.gravitational += m * g_ * (zc + frame.position);
  }
  e.interaction = work_->sum.energy(Method::fft, rho);
  const std::size_t nz = grid_.cells[z];
  for (std::size_t c0 = 0; c0 < n_; c0 += nz) e.wall += base_energy(frame, y, c0);
  e.wall += side_energy(y);
  return e;
}

template <PairKernel K>
double EulerianBox<K>::power(const GridFrame& frame, std::span<const double> y) {
  velocities(y);
  Work& w = *work_;
  kernel_forces(true);
  kernel_forces(false);
  std::fill(w.base_cons.begin(), w.base_cons.end(), 0.0);
  std::fill(w.base_visc.begin(), w.base_visc.end(), 0.0);
  const int z = grid_.dim - 1;
  const std::size_t nz = grid_.cells[z];
  for (std::size_t c0 = 0; c0 < n_; c0 += nz) base_forces(frame, y, c0);
  side_forces(y);
  const double v = cells_.cell_volume();
  double p = 0.0;
  for (std::size_t c = 0; c < n_; ++c) {
    const double m = y[nv_ * c] * v, phi = w.phi[c];
    for (int b = 0; b < grid_.dim; ++b) {
      p += m * w.u[b][c] * (w.force[b][c] - w.force0[b][c]);  // the kernel's viscous part
      if (side_ && b < z) p += phi * m * w.u[b][c] * w.side_visc[b][c];
    }
    // The base, lab velocities (u_z = u_z' + V, v_b = V + wall_velocity), as eulerian_impl.hpp.
    p += phi * m *
         ((w.u[z][c] + frame.velocity) * w.base_visc[c] +
          (frame.velocity + frame.wall_velocity) * w.base_cons[c]);
  }
  return p;
}

template <PairKernel K>
double EulerianBox<K>::total_mass(std::span<const double> y) const {
  double m = 0.0;
  for (std::size_t c = 0; c < n_; ++c) m += y[nv_ * c];
  return m * cells_.cell_volume();
}

template <PairKernel K>
double EulerianBox<K>::momentum(std::span<const double> y, int a) const {
  double p = 0.0;
  for (std::size_t c = 0; c < n_; ++c) p += y[nv_ * c + 1 + a];
  return p * cells_.cell_volume();
}

template <PairKernel K>
double EulerianBox<K>::center_of_mass(std::span<const double> y, int a) const {
  double m = 0.0, mx = 0.0;
  for (std::size_t c = 0; c < n_; ++c) {
    m += y[nv_ * c];
    mx += y[nv_ * c] * cells_.center(c)[a];
  }
  return mx / m;
}

template <PairKernel K>
double EulerianBox<K>::outflow_rate(std::span<const double> y) const {
  const int z = grid_.dim - 1;
  const std::size_t nz = grid_.cells[z];
  double f = 0.0;
  for (std::size_t c = nz - 1; c < n_; c += nz) f += y[nv_ * c] * std::max(velocity(y, c, z), 0.0);
  return f * cells_.cell_volume() / grid_.spacing[z];
}

template <PairKernel K>
long EulerianBox<K>::band() const {
  const long cz = std::max(2L, reach_[grid_.dim - 1]);
  const long nv = static_cast<long>(nv_);
  return std::min(nv * (cz + 1) - 1, static_cast<long>(size()) - 1);
}

template <PairKernel K>
std::vector<double> EulerianBox<K>::constraints() const {
  std::vector<double> c(size(), 0.0);
  for (std::size_t i = 0; i < n_; ++i) c[nv_ * i] = 1.0;
  return c;
}

template <PairKernel K>
std::vector<double> EulerianBox<K>::absolute_tolerances(double atol_rho, double atol_q) const {
  std::vector<double> a(size(), atol_q);
  for (std::size_t i = 0; i < n_; ++i) a[nv_ * i] = atol_rho;
  return a;
}

template class EulerianBox<PureBsr>;
template class EulerianBox<Smooth>;

}  // namespace tapdecay::bsr::grid
