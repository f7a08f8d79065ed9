// The two discretisations of Eq. 16 in the terms of the continuum engine (bsr/engine.hpp): the
// Lagrangian mass-coordinate nodes (lagrangian.hpp) and the Eulerian finite-volume grid
// (eulerian.hpp), each templated on its kernel, so that a kernel defined anywhere (a test, a user's
// file) runs on both grids once registered (bsr/registry.hpp). docs/bsr.md derives both.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/eulerian_impl.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/lagrangian_impl.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/snapshot.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr {

// The density at which a density kernel's pressure sets in (rho_c); m/d for pair kernels.
template <class K>
double onset_density(const K& k, const Material& mat) {
  if constexpr (requires { k.parameters().close_packing_density; })
    return k.parameters().close_packing_density;
  else
    return close_packing_density(mat);
}

// L(h) = h sum_j W(j h) over the infinite uniform lattice of spacing h: its smoothed density is
// L(h) times its mean density (docs/bsr.md, "The lattice sum"); 1 for pair kernels.
template <class K>
double lattice_factor(const K& k, double h) {
  if constexpr (requires { requires K::kind == KernelKind::density; }) {
    double sum = k.weight(0.0);
    for (int j = 1; j * h < k.capabilities().radius; ++j) sum += 2.0 * k.weight(j * h);
    return h * sum;
  } else {
    (void)k;
    (void)h;
    return 1.0;
  }
}

inline std::vector<double> every_other(std::span<const double> y, std::size_t offset) {
  std::vector<double> v(y.size() / 2);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = y[2 * i + offset];
  return v;
}

// What every grid whose nodes are material points in the lab frame shares (LagrangianModel, the
// collisional column's CollisionalModel): the centre of mass of n equal nodes, no frame of its own
// (nothing to change at the base's velocity jumps, to follow in flight or to checkpoint), mass
// conserved by construction (crossing nodes are refused by the right-hand side), and the node
// positions and velocities as the profiles.
class LabFrameNodes {
 public:
  explicit LabFrameNodes(std::size_t nodes) : n_(nodes) {}

  std::size_t nodes() const { return n_; }
  double z_cm(BaseMotion, std::span<const double> y) const { return mean(y, 0); }
  double v_cm(BaseMotion, std::span<const double> y) const { return mean(y, 1); }
  void save(core::Snapshot&) const {}
  void restore(const core::Snapshot&) {}
  void change_frame(std::vector<double>&, BaseMotion, BaseMotion) const {}
  bool update_frame(BaseMotion, std::vector<double>&) const { return false; }
  double grid_position(BaseMotion) const { return 0.0; }
  template <class BaseAt>
  double frame_step_limit(double, double t_limit, std::span<const double>, const BaseAt&) const {
    return t_limit;
  }
  double mass_lost(std::span<const double>) const { return 0.0; }
  // Node positions, m, and velocities, m/s.
  std::vector<double> profile(std::span<const double> y) const { return every_other(y, 0); }
  std::vector<double> velocity_profile(std::span<const double> y) const {
    return every_other(y, 1);
  }
  void set_uniform_velocity(std::vector<double>& y, double v) const {
    for (std::size_t i = 0; i < n_; ++i) y[2 * i + 1] = v;
  }
  double cell_width() const { return 0.0; }
  double grid_top() const { return 0.0; }

 private:
  double mean(std::span<const double> y, std::size_t offset) const {
    double a = 0.0;
    for (std::size_t i = 0; i < n_; ++i) a += y[2 * i + offset];
    return a / static_cast<double>(n_);
  }
  std::size_t n_;
};

// The Lagrangian discretisation in the protocol's terms.
template <class K>
class LagrangianModel : public LabFrameNodes {
 public:
  LagrangianModel(const K& kernel, const BsrSettings& s, const Material& mat)
      : LabFrameNodes(static_cast<std::size_t>(s.n_particles * s.nodes_per_particle)),
        col_(kernel, make_wall_kernel(mat, s.wall_overrides),
             static_cast<std::size_t>(s.n_particles * s.nodes_per_particle),
             mat.mass * s.n_particles, s.gravity, s.base),
        base_(s.base),
        reach_(kernel.capabilities().radius),
        wall_(make_wall_kernel(mat, s.wall_overrides)) {
    const double h0 = mat.diameter / s.nodes_per_particle;
    if constexpr (requires { kernel.max_node_mass(); }) {
      if (!(col_.node_mass() < kernel.max_node_mass())) {
        std::ostringstream msg;
        msg << "bsr.nodes_per_particle = " << s.nodes_per_particle << ": a " << K::name
            << " node of mass " << col_.node_mass()
            << " kg is compressed by itself (m W(0) > rho_c:"
            << " it repels every neighbour at any spacing); nodes must be lighter than "
            << kernel.max_node_mass() << " kg, i.e. bsr.nodes_per_particle >= "
            << static_cast<int>(std::floor(mat.mass / kernel.max_node_mass())) + 1
            << " (or a larger kernel radius)";
        throw InputError({msg.str()});
      }
    }
    // Close packing: the spacing at which the lattice's smoothed density is rho_c, h = h0 L(h)
    // (density kernels; h0 = d/n otherwise), so that the bulk starts pressureless and unstrained.
    spacing_ = h0;
    for (int it = 0; it < 100; ++it) spacing_ = h0 * lattice_factor(kernel, spacing_);
  }

  std::size_t size() const { return col_.size(); }
  // Close-packed nodes at rest. Pair kernels: node i at (i + 1/2) d/n, the DEM column's material
  // spread evenly over [0, N d] (one node per particle: the DEM's centres). Density kernels: the
  // lowest node at the base's contact distance and the equilibrium spacing above it, so that no
  // node starts inside the base's support, where it would be shot into the pressureless column
  // end (measured: with the pair start, 1.27 N d after the relaxation at 2 nodes per particle,
  // and crossing nodes from 3 per particle on).
  std::vector<double> initial_state() const {
    std::vector<double> y(size(), 0.0);
    const double bottom = K::kind == KernelKind::density && base_ == BaseTreatment::wall_kernel
                              ? wall_.support()
                              : 0.5 * spacing_;
    for (std::size_t i = 0; i < nodes(); ++i) y[2 * i] = bottom + static_cast<double>(i) * spacing_;
    return y;
  }
  void configure(CvodeOptions& opt, std::span<const double> y) const {
    opt.upper_band = opt.lower_band = col_.band(y);
  }
  int rhs(BaseMotion b, std::span<const double> y, std::span<double> yd) const {
    return col_.rhs(b, y, yd);
  }
  std::string last_failure() const { return col_.last_failure(); }
  NodeEnergies energies(BaseMotion b, std::span<const double> y) const {
    return col_.energies(b, y);
  }
  bool on_base(BaseMotion b, std::span<const double> y) const {
    // The mirror acts on a node within half the kernel's reach (it meets its own image).
    if (base_ == BaseTreatment::mirror) return y[0] - b.position < 0.5 * reach_;
    return y[0] - b.position < wall_.support();
  }
  // Top node - bottom node + one close-packed spacing.
  double height(std::span<const double> y) const { return y[2 * (nodes() - 1)] - y[0] + spacing_; }
  double power(BaseMotion b, std::span<const double> y) const { return col_.power(b, y); }

 private:
  LagrangianColumn<K> col_;
  BaseTreatment base_;
  double reach_;
  WallKernel wall_;
  double spacing_ = 0.0;
};

// The default height of the Eulerian grid: the column, plus 1.5 times the apex of a flight
// launched at 2 v_peak (the launch speed measured in the DEM is 1.9-2 v_peak, docs/model.md),
// plus the tap's stroke, plus 4 d.
inline double automatic_grid_height(const BsrSettings& s, const Material& mat,
                                    const core::Waveform& tap) {
  const double v = 2.0 * tap.peak_velocity();
  return s.n_particles * mat.diameter + 1.5 * v * v / (2.0 * s.gravity) + tap.max_position() +
         4.0 * mat.diameter;
}

// The Eulerian grid's frame (docs/bsr.md, "The Eulerian grid in flight"), shared by the 1D column
// (EulerianModel) and the 2D/3D box (grid/box_model.hpp): the grid moves with the base, the wall at
// a fixed height in it, or, once the column's lowest material is more than two cells above the
// base's support and moving away from it, it follows the column's free fall (X(t) ballistic from
// the column's centre-of-mass velocity), so that the flying column is at rest in it and the upwind
// fluxes do not smear it; when the material comes back within one cell of the support, the grid
// moves with the base again, the wall at the height in the grid where the flight left it.
// Positions stay continuous; only the frame's velocity jumps (a Galilean boost of the momenta,
// which the model applies). The protocol runs one model once, in time order, so the models hold
// this state mutable behind their const interface.
class FlightFrame {
 public:
  FlightFrame(double gravity, bool follow) : g_(gravity), follow_(follow) {}
  bool active() const { return flight_.active; }
  // The grid's motion at b.time.
  GridFrame at(BaseMotion b) const {
    if (!flight_.active)
      return {b.position - wall_offset_, b.velocity, b.acceleration, wall_offset_, 0.0};
    const double tau = b.time - flight_.start;
    const double x = flight_.position + flight_.velocity * tau - 0.5 * g_ * tau * tau;
    const double v = flight_.velocity - g_ * tau;
    return {x, v, -g_, b.position - x, b.velocity - v};
  }
  // The switches, at base state b: lowest() is the column's lowest material in the grid (m),
  // `support` the base's support (m), dz the cell width; mean_velocity() the column's mean velocity
  // relative to the base (m/s; asked for only on the base). Returns the velocity dv by which the
  // new frame is slower than the old one (the model boosts the momenta by it), or nothing.
  // Both are asked for only when the frame follows flights.
  template <class Lowest, class MeanVelocity>
  std::optional<double> update(BaseMotion b, const Lowest& lowest, double support, double dz,
                               const MeanVelocity& mean_velocity) {
    if (!follow_) return std::nullopt;
    const GridFrame f = at(b);
    const double gap = lowest() - f.wall - support;
    if (!flight_.active) {
      const double v = mean_velocity();
      if (!(gap > 2.0 * dz && v > 0.0)) return std::nullopt;
      flight_ = {true, b.time, f.position, f.velocity + v};
      return f.velocity - flight_.velocity;
    }
    if (gap > dz) return std::nullopt;
    wall_offset_ = f.wall;
    flight_.active = false;
    return f.velocity - b.velocity;
  }
  // In flight the column is at rest in the grid and CVODE's steps grow long: a step must end
  // before the base, moving in the grid, reaches `level` (the lowest material less the support and
  // a cell; scanned in steps of 1e-4 s, the switch back then happens in update()).
  template <class BaseAt>
  double step_limit(double t, double t_limit, double level, const BaseAt& base_at) const {
    for (double tt = t; tt < t_limit; tt += 1e-4)
      if (at(base_at(tt)).wall >= level) return std::max(tt, t + 1e-9);
    return t_limit;
  }
  // The cells relabelled by dx (m) upwards (the window of a spreading column): the frame moves
  // down by as much.
  void shift(double dx) {
    if (flight_.active)
      flight_.position -= dx;
    else
      wall_offset_ += dx;
  }
  // The frame's state, for a checkpoint (core/snapshot.hpp).
  void save(core::Snapshot& s) const {
    s.put("model.flight_active", flight_.active);
    s.put("model.frame",
          std::vector<double>{flight_.start, flight_.position, flight_.velocity, wall_offset_});
  }
  void restore(const core::Snapshot& s) {
    std::vector<double> f;
    s.get("model.flight_active", flight_.active), s.get("model.frame", f);
    if (f.size() != 4) throw InputError({"checkpoint: the Eulerian frame has the wrong size"});
    flight_.start = f[0], flight_.position = f[1], flight_.velocity = f[2], wall_offset_ = f[3];
  }

 private:
  struct Flight {
    bool active = false;
    double start = 0.0, position = 0.0, velocity = 0.0;  // t0, X(t0), V(t0)
  };
  double g_;
  bool follow_;
  Flight flight_;
  double wall_offset_ = 0.0;  // the wall's height in the grid while on the base, m
};

// The Eulerian finite-volume discretisation in the protocol's terms.
template <class K>
class EulerianModel {
  // A column with one density field per particle (collisional_eulerian) lays out its cells itself.
  static constexpr bool multi_field =
      requires(const typename EulerianColumnOf<K>::type& c, std::span<const double> y) {
    c.density(y, std::size_t{0});
  };

 public:
  EulerianModel(const K& kernel, const BsrSettings& s, const Material& mat,
                const core::Waveform& tap)
      : col_(EulerianColumnOf<K>::make(kernel, EulerianColumnOf<K>::wall(mat, s.wall_overrides),
                                       grid(s, mat, tap), s.gravity,
                                       static_cast<std::size_t>(s.n_particles))),
        wall_(EulerianColumnOf<K>::wall(mat, s.wall_overrides)),
        mass_(mat.mass * s.n_particles),
        rho_c_(onset_density(kernel, mat)),
        length_(s.n_particles * mat.diameter),
        frame_(s.gravity, s.follow_flight && s.base != BaseTreatment::mirror) {
    mirror_ = s.base == BaseTreatment::mirror;
    reach_ = kernel.capabilities().radius;
    const double top =
        (mirror_ ? 0.0 : wall_.support()) + length_ * lattice_factor(kernel, col_.cell_width());
    if (top + tap.max_position() >= col_.height())
      throw InputError({"bsr.grid_height_over_d: the grid (" + std::to_string(col_.height()) +
                        " m) must be taller than the column and the tap's stroke (" +
                        std::to_string(top + tap.max_position()) + " m)"});
    fill_ = rho_c_ / lattice_factor(kernel, col_.cell_width());
  }

  std::size_t size() const { return col_.size(); }
  // Cells filled at the density whose smoothed density is rho_c, over [h_c, h_c + N d L]: the
  // same column as the Lagrangian nodes' (partly filled end cells hold the exact mass N m).
  std::vector<double> initial_state() const {
    std::vector<double> y(size(), 0.0);
    const double dz = col_.cell_width(), bottom = mirror_ ? 0.0 : wall_.support();
    if constexpr (multi_field) {  // one field per particle (eulerian_collisional.hpp)
      col_.fill(y, bottom, fill_);
      return y;
    }
    const double top = bottom + mass_ / fill_;
    for (std::size_t k = 0; k < col_.cells(); ++k) {
      const double a = std::max(static_cast<double>(k) * dz, bottom);
      const double b = std::min(static_cast<double>(k + 1) * dz, top);
      if (b > a) y[2 * k] = fill_ * (b - a) / dz;
    }
    return y;
  }
  // Per-component absolute tolerances well below the vacuum floor (eulerian.hpp), constraints
  // rho >= 0 on every accepted step; the band is fixed by the kernel's reach.
  void configure(CvodeOptions& opt, std::span<const double>) const {
    const double floor = col_.grid().vacuum_density;
    opt.atol_vector = col_.absolute_tolerances(1e-2 * floor, 1e-2 * floor * 1.0 /* m/s */);
    opt.constraints = col_.constraints();
    opt.upper_band = opt.lower_band = col_.band();
  }
  int rhs(BaseMotion b, std::span<const double> y, std::span<double> yd) const {
    return col_.rhs(frame(b), y, yd);
  }
  std::string last_failure() const { return col_.last_failure(); }
  NodeEnergies energies(BaseMotion b, std::span<const double> y) const {
    return col_.energies(frame(b), y);
  }
  // The grid moves (eulerian.hpp, frame() below): lab-frame centre of mass.
  double z_cm(BaseMotion b, std::span<const double> y) const {
    return col_.center_of_mass(y) + frame(b).position;
  }
  double v_cm(BaseMotion b, std::span<const double> y) const {
    return col_.momentum(y) / col_.total_mass(y) + frame(b).velocity;
  }
  // Where the base's velocity jumps (t = 0, the end of the tap) the momenta relative to a grid
  // that moves with the base shift: u' = u - v_b with u continuous. A grid in flight does not
  // follow the base.
  void change_frame(std::vector<double>& y, BaseMotion from, BaseMotion to) const {
    if (frame_.active()) return;
    boost(y, from.velocity - to.velocity);
  }
  bool on_base(BaseMotion b, std::span<const double> y) const {
    if (mirror_) return bottom(y) < 0.5 * reach_;
    return bottom(y) - frame(b).wall < wall_.support();
  }
  // The flight frame (FlightFrame above; the wall at rest in the grid during every contact, so
  // the base's work stays consistent with its energy). Returns true when the frame
  // changed or a field was re-projected (CVODE must restart): a column of rigid fields
  // (collisional_eulerian) re-projects the fields the upwind flux has smeared
  // (eulerian_collisional.hpp, reproject()).
  bool update_frame(BaseMotion b, std::vector<double>& y) const {
    const bool switched = switch_frame(b, y);
    if constexpr (requires { col_.reproject(y); }) {
      const bool shifted = shift_window(y);
      const std::size_t c = col_.reproject(y);
      if (c > 0) boost(y, 0.0);  // the restart's round-off below zero (boost())
      return c > 0 || switched || shifted;
    }
    return switched;
  }
  // In flight, a step ends before the base comes within a cell of the support
  // (FlightFrame::step_limit); a spreading column's step also before a body reaches the window's
  // edge (window_step_limit).
  template <class BaseAt>
  double frame_step_limit(double t, double t_limit, std::span<const double> y,
                          const BaseAt& base_at) const {
    if constexpr (multi_field) t_limit = std::min(t_limit, t + window_step_limit(y));
    if (!frame_.active()) return t_limit;
    return frame_.step_limit(t, t_limit, bottom(y) - wall_.support() - col_.cell_width(), base_at);
  }
  // The lab height of the grid's z = 0, m.
  double grid_position(BaseMotion b) const { return frame(b).position; }
  // The frame's state, for a checkpoint (core/snapshot.hpp).
  void save(core::Snapshot& s) const { frame_.save(s); }
  void restore(const core::Snapshot& s) { frame_.restore(s); }
  double height(std::span<const double> y) const { return top(y) - bottom(y); }
  // Mass leaves only through the grid's top; the fraction that has.
  double mass_lost(std::span<const double> y) const { return 1.0 - col_.total_mass(y) / mass_; }
  // Eq. 17's non-conservative power; what E(t) does beyond it is the fluxes' numerical dissipation.
  double power(BaseMotion b, std::span<const double> y) const { return col_.power(frame(b), y); }
  double grid_top() const { return col_.height(); }
  // Cell densities, kg/m, and (vacuum-safe) velocities, m/s.
  std::vector<double> profile(std::span<const double> y) const {
    if constexpr (multi_field) return col_.densities(y);
    return every_other(y, 0);
  }
  std::vector<double> velocity_profile(std::span<const double> y) const {
    std::vector<double> u(col_.cells());
    for (std::size_t k = 0; k < u.size(); ++k) u[k] = col_.velocity(y, k);
    return u;
  }
  void set_uniform_velocity(std::vector<double>& y, double v) const {
    if constexpr (multi_field) return col_.set_uniform_velocity(y, v);
    for (std::size_t k = 0; k < col_.cells(); ++k) y[2 * k + 1] = y[2 * k] * v;  // q = rho u
  }
  double cell_width() const { return col_.cell_width(); }

 private:
  // The flight frame's switches (update_frame above).
  bool switch_frame(BaseMotion b, std::vector<double>& y) const {
    const auto dv = frame_.update(
        b, [&] { return bottom(y); }, wall_.support(), col_.cell_width(),
        [&] { return col_.momentum(y) / col_.total_mass(y); });  // relative to the base
    if (dv) boost(y, *dv);
    return dv.has_value();
  }
  // The window (docs/bsr.md, "The window"): the fields of a column that spreads in flight (its
  // bodies fly apart at constant relative velocities, in any one frame) move through the grid,
  // and dZ_p/dt = V_p holds only while no mass of field p reaches the grid's bottom face (which
  // stops the mass, not the momentum) or leaves through its top. So when the lowest body comes
  // within h_b of the bottom, or the highest within h_b of the top, every field is shifted by
  // whole cells so that the free room is shared between both ends, and the frame moves down by
  // the same cells (in flight its X, on the base the wall's height in the grid): an exact
  // relabelling of the cells. Returns true when it shifted (CVODE must restart). A grid too small
  // for the spread column loses mass through its top (the mass guard stops the run).
  bool shift_window(std::vector<double>& y) const {
    if constexpr (requires { col_.shift(y, 0L); }) {
      const double dz = col_.cell_width(), room = wall_.support();
      const double below = bottom(y) - room, above = col_.height() - room - top(y);
      if (!(below < -0.5 * dz || above < -0.5 * dz)) return false;
      const long cells = std::lround((above - below) / (2.0 * dz));
      if (cells == 0) return false;
      col_.shift(y, cells);
      frame_.shift(static_cast<double>(cells) * dz);
      return true;
    }
    return false;
  }
  // A step must end before a body reaches the edge of the window's room (shift_window() acts
  // after each step): the time for the lowest (highest) body to move from where it is to one
  // cell above the grid's bottom (below its top) at its velocity in the grid, s. A single body
  // needs none (it rests in the flight frame, and the frame switches to flight two cells above
  // the base), and gets none, so that its steps stay as they were.
  double window_step_limit(std::span<const double> y) const {
    const std::vector<double> v = col_.body_velocities(GridFrame(), y);
    const double dz = col_.cell_width();
    double t = std::numeric_limits<double>::infinity();
    if (v.size() < 2) return t;  // one body: at rest in flight, caught by the base or in flight
    if (v.front() < 0.0) t = std::min(t, std::max(bottom(y) - dz, dz) / -v.front());
    if (v.back() > 0.0) t = std::min(t, std::max(col_.height() - dz - top(y), dz) / v.back());
    return t;
  }
  static EulerianGrid grid(const BsrSettings& s, const Material& mat, const core::Waveform& tap) {
    EulerianGrid g;
    g.height = s.grid_height > 0 ? s.grid_height : automatic_grid_height(s, mat, tap);
    const double dz = mat.diameter / s.nodes_per_particle;
    g.cells = static_cast<std::size_t>(std::ceil(g.height / dz));
    g.height = static_cast<double>(g.cells) * dz;  // dz exactly d / cells per particle
    g.reconstruction = s.reconstruction;
    g.vacuum_density = default_vacuum_density(mat);
    g.base = s.base;
    return g;
  }
  // Where the material of the lowest (highest) occupied cell ends, packed against its neighbour
  // at the neighbour's density (the interface reconstruction of eulerian.hpp, "The base").
  double bottom(std::span<const double> y) const {
    if constexpr (multi_field) return col_.lowest_surface(y);
    const double dz = col_.cell_width(), floor = 1e-3 * fill_;
    for (std::size_t k = 0; k < col_.cells(); ++k) {
      const double r = rho(y, k);
      if (r <= floor) continue;
      const double next = k + 1 < col_.cells() ? rho(y, k + 1) : 0.0;
      return static_cast<double>(k + 1) * dz - dz * r / std::max(r, next);
    }
    return 0.0;
  }
  double top(std::span<const double> y) const {
    if constexpr (multi_field) return col_.highest_surface(y);
    const double dz = col_.cell_width(), floor = 1e-3 * fill_;
    for (std::size_t k = col_.cells(); k-- > 0;) {
      const double r = rho(y, k);
      if (r <= floor) continue;
      const double below = k > 0 ? rho(y, k - 1) : 0.0;
      return static_cast<double>(k) * dz + dz * r / std::max(r, below);
    }
    return 0.0;
  }
  // The grid's motion at b.time (FlightFrame).
  GridFrame frame(BaseMotion b) const { return frame_.at(b); }
  // The momenta in a grid whose velocity is lower by dv. CVODE restarts from this state, and
  // CVodeInit refuses an initial state outside the constraints rho >= 0: where its projection left
  // round-off below zero (values like -5e-140 kg/m, eulerian.hpp), those cells are set to 0, the
  // value the projection aims at (mass change < 1e-6 rho_vac dz per cell); anything more negative
  // is left for CVODE to refuse.
  void boost(std::vector<double>& y, double dv) const {
    const double roundoff = 1e-6 * col_.grid().vacuum_density;
    if constexpr (multi_field) return col_.boost(y, dv, roundoff);
    for (std::size_t k = 0; k < col_.cells(); ++k) {
      if (y[2 * k] < 0.0 && y[2 * k] > -roundoff) y[2 * k] = y[2 * k + 1] = 0.0;
      y[2 * k + 1] += y[2 * k] * dv;
    }
  }
  // The cell's density: y[2 k], or the sum of a multi-field column's fields.
  double rho(std::span<const double> y, std::size_t k) const {
    if constexpr (multi_field) return col_.density(y, k);
    return y[2 * k];
  }
  typename EulerianColumnOf<K>::type col_;
  WallKernel wall_;
  double mass_, rho_c_, length_, fill_ = 0.0, reach_ = 0.0;
  bool mirror_ = false;
  mutable FlightFrame frame_;
};

inline std::string mass_lost_message(const char* phase, double t, double lost, double top) {
  std::ostringstream why;
  why << "bsr " << phase << ": at t = " << t << " s a fraction " << lost
      << " of the mass has left the Eulerian grid through its top (z = " << top
      << " m); raise bsr.grid_height_over_d";
  return why.str();
}

inline void add(CvodeStats& total, const CvodeStats& st) {
  total.steps += st.steps;
  total.rhs_evals += st.rhs_evals;
  total.jac_evals += st.jac_evals;
  total.nonlinear_iters += st.nonlinear_iters;
  total.linear_iters += st.linear_iters;
  total.error_test_fails += st.error_test_fails;
}

}  // namespace tapdecay::bsr
