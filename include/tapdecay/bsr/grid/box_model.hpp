// The 2D/3D Eulerian grid (eulerian_grid.hpp, EulerianBox) as a model of the continuum engine
// (bsr/engine.hpp, BsrEngine), so that a box runs the one tap protocol (core/protocol.hpp) as
// the 1D grid does: relaxation, launch, the flight frame, landing and the rest monitor; and
// ColumnPreconditioned, which gives any such model BDF + GMRES with the column preconditioner of
// column_preconditioner.hpp (docs/bsr.md, "The 2D/3D Eulerian solver").
//
// The box: n_x (x n_y) periodic, mirror or wall columns of the 1D grid's cells (the same height,
// d / bsr.nodes_per_particle cells, automatic_grid_height of models.hpp), the bed N d deep at
// fill_density (default m/d^D) from the base's support up, as EulerianModel fills the 1D grid.
// Energies are per unit depth (2D); the engine's mass M is the box's (engine_material()).
// Tolerances are taken per 1D component: CVODE's WRMS norm runs over 1 + D unknowns per cell, of
// which a laterally uniform state's lateral momenta carry no error, so rtol and atol are scaled
// by sqrt(2 / (1 + D)): a laterally uniform box then takes the 1D grid's steps.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tapdecay/bsr/grid/column_preconditioner.hpp"
#include "tapdecay/bsr/grid/eulerian_grid.hpp"
#include "tapdecay/bsr/models.hpp"

namespace tapdecay::bsr::grid {

struct BoxGeometry {
  int dim = 2;
  std::array<std::size_t, 2> lateral_cells{4, 1};   // n_x, n_y (3D)
  std::array<double, 2> lateral_spacing{0.0, 0.0};  // h_x, h_y, m; 0: the vertical d/cells
  std::array<std::array<LateralSide, 2>, 2> sides{{{LateralSide::periodic, LateralSide::periodic},
                                                   {LateralSide::periodic, LateralSide::periodic}}};
  double fill_density = 0.0;  // kg/m^D; 0: m/d^D
};

template <PairKernel K>
class EulerianBoxModel {
 public:
  EulerianBoxModel(const K& kernel, const BsrSettings& s, const Material& mat,
                   const core::Waveform& tap, const BoxGeometry& geo)
      : wall_(make_wall_kernel(mat, s.wall_overrides)),
        box_(kernel, wall_, side_wall(geo, wall_), grid(s, mat, tap, geo), s.gravity),
        frame_(s.gravity, s.follow_flight) {
    if (s.reconstruction != Reconstruction::first_order)
      throw InputError(
          {"bsr.reconstruction: the 2D/3D Eulerian grid is first order (allowed: "
           "first_order)"});
    if (s.base != BaseTreatment::wall_kernel)
      throw InputError(
          {"bsr.base: the 2D/3D Eulerian grid has the wall-kernel base only "
           "(allowed: wall_kernel)"});
    fill_ = fill_density(mat, geo);
    const double top = wall_.support() + s.n_particles * mat.diameter;
    if (top + tap.max_position() >= box_.height())
      throw InputError({"bsr.grid_height_over_d: the grid (" + std::to_string(box_.height()) +
                        " m) must be taller than the column and the tap's stroke (" +
                        std::to_string(top + tap.max_position()) + " m)"});
    mass_ = fill_ * s.n_particles * mat.diameter * lateral_extent();
    layers_ = s.n_particles;
  }

  // The engine's material: the mass of one layer across the box (M = N m, E0 = M v^2 / 2).
  Material engine_material(const Material& mat) const {
    Material m = mat;
    m.mass = mass_ / layers_;
    return m;
  }
  const EulerianBox<K>& box() const { return box_; }
  std::size_t size() const { return box_.size(); }
  std::size_t components() const { return box_.components(); }
  // The columns of the preconditioner: z fastest, 1 + D unknowns per cell.
  std::size_t columns() const { return box_.cells() / nz(); }
  std::size_t column_length() const { return nz() * box_.components(); }
  double tolerance_scale() const { return std::sqrt(2.0 / static_cast<double>(components())); }

  std::vector<double> initial_state() const {
    std::vector<double> y(size(), 0.0);
    const double dz = cell_width(), bottom = wall_.support();
    const double top = bottom + mass_ / (fill_ * lateral_extent());
    for (std::size_t c = 0; c < box_.cells(); ++c) {
      const double k = static_cast<double>(c % nz());
      const double a = std::max(k * dz, bottom), b = std::min((k + 1.0) * dz, top);
      if (b > a) y[components() * c] = fill_ * (b - a) / dz;
    }
    return y;
  }
  // As EulerianModel: per-component atol below the vacuum floor, rho >= 0, the vertical band;
  // both tolerances per 1D component (the header).
  void configure(CvodeOptions& opt, std::span<const double>) const {
    const double floor = box_.grid().vacuum_density, scale = tolerance_scale();
    grid::configure(box_, opt, 1e-2 * floor * scale, 1e-2 * floor * 1.0 /* m/s */ * scale);
    opt.rtol *= scale;
    opt.stop_at_output = false;  // the engine steps (CV_ONE_STEP), as for EulerianModel
  }
  int rhs(BaseMotion b, std::span<const double> y, std::span<double> yd) const {
    return box_.rhs(frame(b), y, yd);
  }
  std::string last_failure() const { return box_.last_failure(); }
  NodeEnergies energies(BaseMotion b, std::span<const double> y) const {
    return box_.energies(frame(b), y);
  }
  double z_cm(BaseMotion b, std::span<const double> y) const {
    return box_.center_of_mass(y, z()) + frame(b).position;
  }
  double v_cm(BaseMotion b, std::span<const double> y) const {
    return box_.momentum(y, z()) / box_.total_mass(y) + frame(b).velocity;
  }
  void change_frame(std::vector<double>& y, BaseMotion from, BaseMotion to) const {
    if (frame_.active()) return;
    boost(y, from.velocity - to.velocity);
  }
  bool on_base(BaseMotion b, std::span<const double> y) const {
    return bottom(y) - frame(b).wall < wall_.support();
  }
  // The flight frame (FlightFrame, models.hpp), on the box's lowest material over all columns.
  bool update_frame(BaseMotion b, std::vector<double>& y) const {
    const auto dv = frame_.update(
        b, [&] { return bottom(y); }, wall_.support(), cell_width(),
        [&] { return box_.momentum(y, z()) / box_.total_mass(y); });  // relative to the base
    if (dv) boost(y, *dv);
    return dv.has_value();
  }
  template <class BaseAt>
  double frame_step_limit(double t, double t_limit, std::span<const double> y,
                          const BaseAt& base_at) const {
    if (!frame_.active()) return t_limit;
    return frame_.step_limit(t, t_limit, bottom(y) - wall_.support() - cell_width(), base_at);
  }
  double grid_position(BaseMotion b) const { return frame(b).position; }
  void save(core::Snapshot& s) const { frame_.save(s); }
  void restore(const core::Snapshot& s) { frame_.restore(s); }
  double height(std::span<const double> y) const { return top(y) - bottom(y); }
  double mass_lost(std::span<const double> y) const { return 1.0 - box_.total_mass(y) / mass_; }
  double power(BaseMotion b, std::span<const double> y) const { return box_.power(frame(b), y); }
  double grid_top() const { return box_.height(); }
  // The laterally averaged density per z cell, kg/m^D, and the mass-weighted u_z, m/s.
  std::vector<double> profile(std::span<const double> y) const {
    std::vector<double> p(nz(), 0.0);
    for (std::size_t c = 0; c < box_.cells(); ++c) p[c % nz()] += y[components() * c];
    for (double& v : p) v /= static_cast<double>(columns());
    return p;
  }
  std::vector<double> velocity_profile(std::span<const double> y) const {
    std::vector<double> m(nz(), 0.0), q(nz(), 0.0), u(nz(), 0.0);
    for (std::size_t c = 0; c < box_.cells(); ++c) {
      m[c % nz()] += y[components() * c];
      q[c % nz()] += y[components() * c + 1 + z()];
    }
    for (std::size_t k = 0; k < nz(); ++k)
      u[k] = eulerian_detail::vacuum_safe_velocity(m[k], q[k], box_.grid().vacuum_density);
    return u;
  }
  void set_uniform_velocity(std::vector<double>& y, double v) const {
    for (std::size_t c = 0; c < box_.cells(); ++c)
      y[components() * c + 1 + z()] = y[components() * c] * v;
  }
  double cell_width() const { return box_.grid().spacing[z()]; }

 private:
  int z() const { return box_.dim() - 1; }
  std::size_t nz() const { return box_.grid().cells[z()]; }
  double lateral_extent() const {
    double a = box_.cell_grid().extent(0);
    if (box_.dim() == 3) a *= box_.cell_grid().extent(1);
    return a;
  }
  // The side walls' kernel (the base's) only where a side is a wall: no wall terms otherwise.
  static std::optional<WallKernel> side_wall(const BoxGeometry& geo, const WallKernel& w) {
    for (const auto& axis : geo.sides)
      for (LateralSide side : axis)
        if (side == LateralSide::wall) return w;
    return std::nullopt;
  }
  static double fill_density(const Material& mat, const BoxGeometry& geo) {
    return geo.fill_density > 0.0 ? geo.fill_density : mat.mass / std::pow(mat.diameter, geo.dim);
  }
  static EulerianBoxGrid grid(const BsrSettings& s, const Material& mat, const core::Waveform& tap,
                              const BoxGeometry& geo) {
    const double height = s.grid_height > 0 ? s.grid_height : automatic_grid_height(s, mat, tap);
    const double dz = mat.diameter / s.nodes_per_particle;
    EulerianBoxGrid g;
    g.dim = geo.dim;
    const auto cells = static_cast<std::size_t>(std::ceil(height / dz));
    const double hx = geo.lateral_spacing[0] > 0 ? geo.lateral_spacing[0] : dz;
    const double hy = geo.lateral_spacing[1] > 0 ? geo.lateral_spacing[1] : dz;
    if (geo.dim == 3) {
      g.cells = {geo.lateral_cells[0], geo.lateral_cells[1], cells};
      g.spacing = {hx, hy, dz};
    } else {
      g.cells = {geo.lateral_cells[0], cells, 1};
      g.spacing = {hx, dz, 1.0};
    }
    g.sides = geo.sides;
    g.vacuum_density = 1e-12 * fill_density(mat, geo);  // as default_vacuum_density in 1D
    return g;
  }
  // EulerianModel's interface reconstruction (models.hpp), per column; the lowest (highest).
  double bottom(std::span<const double> y) const {
    const double dz = cell_width(), floor = 1e-3 * fill_;
    double lowest = box_.height();
    bool any = false;
    for (std::size_t c0 = 0; c0 < box_.cells(); c0 += nz())
      for (std::size_t k = 0; k < nz(); ++k) {
        const double r = y[components() * (c0 + k)];
        if (r <= floor) continue;
        const double next = k + 1 < nz() ? y[components() * (c0 + k + 1)] : 0.0;
        lowest = std::min(lowest, static_cast<double>(k + 1) * dz - dz * r / std::max(r, next));
        any = true;
        break;
      }
    return any ? lowest : 0.0;
  }
  double top(std::span<const double> y) const {
    const double dz = cell_width(), floor = 1e-3 * fill_;
    double highest = 0.0;
    for (std::size_t c0 = 0; c0 < box_.cells(); c0 += nz())
      for (std::size_t k = nz(); k-- > 0;) {
        const double r = y[components() * (c0 + k)];
        if (r <= floor) continue;
        const double below = k > 0 ? y[components() * (c0 + k - 1)] : 0.0;
        highest = std::max(highest, static_cast<double>(k) * dz + dz * r / std::max(r, below));
        break;
      }
    return highest;
  }
  GridFrame frame(BaseMotion b) const { return frame_.at(b); }
  // EulerianModel's boost (models.hpp): the z momenta in a grid slower by dv, round-off below
  // zero set to zero.
  void boost(std::vector<double>& y, double dv) const {
    const double roundoff = 1e-6 * box_.grid().vacuum_density;
    const std::size_t nv = components();
    for (std::size_t c = 0; c < box_.cells(); ++c) {
      if (y[nv * c] < 0.0 && y[nv * c] > -roundoff)
        for (std::size_t b = 0; b < nv; ++b) y[nv * c + b] = 0.0;
      y[nv * c + 1 + z()] += y[nv * c] * dv;
    }
  }
  WallKernel wall_;
  mutable EulerianBox<K> box_;  // its right-hand side keeps work arrays and counters
  double fill_ = 0.0, mass_ = 0.0;
  int layers_ = 1;
  mutable FlightFrame frame_;
};

// Any protocol model with BDF + GMRES and the column preconditioner (column_preconditioner.hpp):
// the model's columns (columns(), column_length(); one column of the whole state otherwise), the
// band its configure() sets, its tolerance scale. The preconditioner's right-hand side is the
// model's at the base of the last rhs() call: CVODE sets up the preconditioner right after it
// evaluates f at the step's predicted state (cvode_nls.c), so that base is the set-up's.
template <class Model>
class ColumnPreconditioned : public Model {
 public:
  explicit ColumnPreconditioned(Model m) : Model(std::move(m)) {}
  int rhs(BaseMotion b, std::span<const double> y, std::span<double> yd) const {
    last_ = b;
    return Model::rhs(b, y, yd);
  }
  void configure(CvodeOptions& opt, std::span<const double> y) const {
    Model::configure(opt, y);
    if (opt.method != bsr::Method::bdf_gmres) return;
    std::size_t cols = 1, length = Model::size();
    double scale = 1.0;
    if constexpr (requires(const Model& m) { m.columns(); })
      cols = Model::columns(), length = Model::column_length(), scale = Model::tolerance_scale();
    preconditioner_ = std::make_shared<ColumnPreconditioner>(cols, length, opt.upper_band, scale);
    opt.preconditioner = make_user_preconditioner(preconditioner_, [this](double) {
      return [this](std::span<const double> yy, std::span<double> yd) {
        return Model::rhs(last_, yy, yd);
      };
    });
  }
  // The preconditioner's counters (set-ups' right-hand sides, Jacobians) since configure().
  long preconditioner_rhs_evals() const {
    return preconditioner_ ? preconditioner_->rhs_evals() : 0;
  }

 private:
  mutable BaseMotion last_{};
  mutable std::shared_ptr<ColumnPreconditioner> preconditioner_;
};

}  // namespace tapdecay::bsr::grid
