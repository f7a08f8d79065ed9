// The continuum engine: a discretisation of Eq. 16 (bsr/models.hpp) integrated by CVODE, in the
// terms of the tap protocol (core/protocol.hpp, core::TapEngine). Beyond the protocol it keeps the
// Eq. 17 budget (Lagrangian grid, and the Eulerian grid with the wall-kernel base): the power of
// the non-conservative forces integrated by 3-point Gauss-Legendre over each CVODE step on the
// step's interpolant, against E(t) - E(0); on the Eulerian grid the residual holds the fluxes'
// numerical dissipation (docs/bsr.md). With bsr.method = verlet the tap is integrated instead by
// the DEM's fixed-step velocity-Verlet on the same equations (a column whose model bounds the
// step, the collisional one; the relaxation stays on CVODE): docs/bsr.md, "how fast".
#pragma once

#include <cmath>
#include <memory>
#include <numbers>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/models.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/protocol.hpp"

namespace tapdecay::bsr {

template <class Model>
class BsrEngine {
  // A model that bsr.method = verlet can integrate: it bounds the step, knows its free flights and
  // the work of its non-conservative forces on given velocities (the collisional column).
  static constexpr bool verlet_capable =
      requires(const Model& m, BaseMotion b, std::span<const double> y) {
    { m.verlet_stability_limit() } -> std::convertible_to<double>;
    { m.flight_horizon(b, y) } -> std::convertible_to<double>;
    { m.power(b, y, y) } -> std::convertible_to<double>;
  };

 public:
  BsrEngine(Model model, const BsrSettings& s, const Material& mat)
      : model_(std::move(model)), s_(s), mat_(mat), opt_(s.cvode) {
    if (opt_.method == Method::verlet) check_verlet();
  }

  double total_mass() const { return mat_.mass * s_.n_particles; }
  double gravity() const { return s_.gravity; }
  double diameter() const { return mat_.diameter; }
  double time() const { return t_; }
  // The state the column settles in after the tap is not the relaxed one on the Eulerian grid
  // with the mirror base (its numerical diffusion smears the free surface): the rule of the DEM's
  // random packings then.
  bool rest_state_moves() const {
    return s_.rest_reference == RestReference::settled ||
           (s_.rest_reference == RestReference::automatic &&
            s_.discretisation == Discretisation::eulerian && s_.base == BaseTreatment::mirror);
  }
  const CvodeStats& relax_stats() const { return relax_stats_; }
  const CvodeStats& tap_stats() const { return tap_stats_; }
  double cell_width() const { return model_.cell_width(); }

  // Relaxation under gravity with an extra damping -c u (relaxation only), c about the frequency
  // of the column's slowest wave so that it settles in a few periods.
  void relax_begin() {
    y_ = model_.initial_state();
    model_.configure(opt_, y_);
    const double c_relax =
        s_.relax_damping > 0
            ? s_.relax_damping
            : std::numbers::pi / (2.0 * s_.n_particles * mat_.contact_time * std::sqrt(2.0));
    const std::size_t n = y_.size();
    CvodeOptions relax_opt = opt_;
    if (verlet_) relax_opt.method = Method::bdf_band;  // the relaxation stays on CVODE
    cv_ = std::make_unique<Cvode>(
        n,
        [this, c_relax, n](double, std::span<const double> yy, std::span<double> yd) {
          const int rc = model_.rhs(rest_base_, yy, yd);
          if (rc) {
            if (cv_) cv_->set_rhs_failure_reason(model_.last_failure());
            return rc;
          }
          for_each_momentum(n, [&](std::size_t i) { yd[i] -= c_relax * yy[i]; });
          return 0;
        },
        relax_opt);
    cv_->initialize(0.0, y_);
  }
  bool relax_chunk() {
    if (!(relax_t_ < s_.relax_time)) return false;
    // At most 1e6 chunks, so that the loop ends for any contact time.
    const double chunk = std::max(50 * mat_.contact_time, 1e-6 * s_.relax_time);
    try {
      relax_t_ = cv_->advance(std::min(s_.relax_time, relax_t_ + chunk), y_);
    } catch (const SolverError& e) {
      throw failure("relaxation", e, cv_->worst_component());
    }
    if (const double lost = model_.mass_lost(y_); std::abs(lost) > 1e-12)
      throw SimulationError(mass_lost_message("relaxation", relax_t_, lost, model_.grid_top()));
    return true;
  }
  double relax_kinetic() const { return model_.energies(rest_base_, y_).kinetic; }
  void relax_end(core::TapResult& r) {
    relax_stats_ = cv_->stats();
    cv_.reset();
    for_each_momentum(y_.size(), [&](std::size_t i) { y_[i] = 0.0; });
    rest_ = model_.energies(rest_base_, y_);
    r.rest_energy = rest_.total();
    r.relaxed_height = model_.height(y_);
    r.rest_z = model_.profile(y_);
  }

  // The tap: two segments, the tap (the base moves) and after it (the base rests); CVODE restarts
  // at the end of the tap, where the base's velocity jumps.
  void tap_begin(const core::Waveform& tap, core::TapResult& r) {
    tap_ = &tap;
    e0_ = r.e0;
    if (tap.initial_bed_velocity() != 0.0)
      model_.set_uniform_velocity(y_, tap.initial_bed_velocity());
    model_.change_frame(y_, rest_base_, base_at(0.0));
    model_.configure(opt_, y_);
    configure_events();
    budget_ = s_.energy_budget && !std::isnan(model_.power(base_at(0.0), y_));
    scratch_.resize(y_.size());
    if (budget_) residual_ = 0.0;
    // protocol.max_time ends the run in whichever segment it falls, the tap's included.
    if (tap.end_time() > 0.0 && tap.end_time() < s_.max_time)
      segment_ends_.push_back(tap.end_time());
    segment_ends_.push_back(s_.max_time);
    start_segment();
    evaluate();
  }

  bool advance(core::Advance& a) {
    while (!(t_ < segment_ends_[segment_index_])) {
      close_segment();
      if (++segment_index_ == segment_ends_.size()) return false;
      model_.change_frame(y_, base_in(0, t_), base_in(1, t_));
      segment_ = 1;
      start_segment();
    }
    // Each step is limited to a fixed horizon ahead, not to the segment's end: CVODE's first step
    // depends on the first stop time, and with the segment's end there the result of a run
    // depended on protocol.max_time (docs/performance.md).
    constexpr double step_horizon = 0.25;  // s
    const double limit = std::min(segment_ends_[segment_index_], t_ + step_horizon);
    if (verlet_) {
      if constexpr (verlet_capable) verlet_advance(segment_ends_[segment_index_]);
      evaluate();
      if (guard_.stopped()) [[unlikely]]
        return false;
      a = {t_, t_, false};
      return true;
    }
    const auto base = [this](double t) { return base_at(t); };
    t_before_ = t_;
    try {
      t_ = cv_->step(model_.frame_step_limit(t_, limit, y_, base), y_);
    } catch (const SolverError& e) {
      throw failure(t_ <= tap_->end_time() ? "tap" : "decay after the tap", e,
                    cv_->worst_component());
    }
    evaluate();
    if (cv_->at_root()) {  // a kink of the contact law (BsrSettings::contact_events): a fresh start
      add(tap_stats_, cv_->stats());
      cv_->initialize(t_, y_);
    }
    if (guard_.stopped()) [[unlikely]]
      return false;
    a = {t_, t_, false};
    return true;
  }
  void finish_jump(const core::Advance&) {}
  // The Eulerian grid starts or ends a flight: CVODE restarts from the boosted state.
  void end_of_step() {
    if (model_.update_frame(base_at(t_), y_)) {
      add(tap_stats_, cv_->stats());
      cv_->initialize(t_, y_);
    }
  }

  core::EngineState state() const { return state_; }
  void fill_sample(core::Sample& smp) const {
    smp.energy = state_.energy;
    smp.kinetic = now_.kinetic - rest_.kinetic;
    smp.gravitational = now_.gravitational - rest_.gravitational;
    smp.interaction = now_.interaction - rest_.interaction;
    smp.wall = now_.wall - rest_.wall;
    smp.elastic = smp.interaction + smp.wall;
    smp.z_cm = z_cm_, smp.v_cm = state_.v_cm;
    if (s_.profiles) {
      profile_ = model_.profile(y_);
      smp.profile = &profile_;
      smp.grid_position = model_.grid_position(base_at(t_));
    }
  }

  // Checkpoints (core::CheckpointableEngine): the state vector, the protocol's segment, the Eq. 17
  // budget so far, the statistics and the grid's frame. CVODE's own history (order, step size,
  // Nordsieck array) is not kept: restore() restarts CVODE from the saved state, as at the end of
  // the tap, so a resumed run agrees with an uninterrupted one to the tolerances (docs/output.md).
  void save(core::Snapshot& s) const {
    const std::string p = "engine.";
    s.put(p + "y", y_);
    s.put(p + "rest_base", std::vector<double>{rest_base_.position, rest_base_.velocity,
                                               rest_base_.acceleration, rest_base_.time});
    s.put(p + "rest_energies", energies_vector(rest_));
    s.put(p + "now_energies", energies_vector(now_));
    s.put(p + "state",
          std::vector<double>{state_.time, state_.energy, state_.kinetic_absolute, state_.v_cm});
    s.put(p + "state_base_contact", state_.base_contact);
    s.put(p + "reals",
          std::vector<double>{relax_t_, t_, e0_, z_cm_, work_, e_start_, residual_, mass_lost_});
    s.put(p + "budget", budget_), s.put(p + "first", first_), s.put(p + "segment", segment_);
    s.put(p + "segment_ends", segment_ends_), s.put(p + "segment_index", segment_index_);
    s.put(p + "band", std::vector<std::int64_t>{opt_.upper_band, opt_.lower_band});
    CvodeStats tap = tap_stats_;
    if (cv_ && !segment_closed_) add(tap, cv_->stats());
    s.put(p + "tap_stats", stats_vector(tap));
    s.put(p + "relax_stats", stats_vector(relax_stats_));
    model_.save(s);
  }
  void restore(const core::Snapshot& s, const core::Waveform& tap) {
    const std::string p = "engine.";
    tap_ = &tap;
    const std::size_t n = model_.initial_state().size();
    std::vector<double> rb, re, ne, st, reals;
    std::vector<std::int64_t> band, ts, rs;
    s.get(p + "y", y_), s.get(p + "rest_base", rb), s.get(p + "rest_energies", re);
    s.get(p + "now_energies", ne), s.get(p + "state", st), s.get(p + "reals", reals);
    s.get(p + "band", band), s.get(p + "tap_stats", ts), s.get(p + "relax_stats", rs);
    if (y_.size() != n || rb.size() != 4 || re.size() != 4 || ne.size() != 4 || st.size() != 4 ||
        reals.size() != 8 || band.size() != 2 || ts.size() != 6 || rs.size() != 6)
      throw InputError({"checkpoint: the continuum engine's state has the wrong size"});
    rest_base_ = {rb[0], rb[1], rb[2], rb[3]};
    rest_ = {re[0], re[1], re[2], re[3]};
    now_ = {ne[0], ne[1], ne[2], ne[3]};
    state_ = {st[0], st[1], st[2], true, st[3]};
    s.get(p + "state_base_contact", state_.base_contact);
    relax_t_ = reals[0], t_ = reals[1], e0_ = reals[2], z_cm_ = reals[3], work_ = reals[4];
    e_start_ = reals[5], residual_ = reals[6], mass_lost_ = reals[7];
    s.get(p + "budget", budget_), s.get(p + "first", first_), s.get(p + "segment", segment_);
    s.get(p + "segment_ends", segment_ends_), s.get(p + "segment_index", segment_index_);
    if (segment_ends_.empty() || segment_index_ >= segment_ends_.size())
      throw InputError({"checkpoint: the continuum engine's segment is out of range"});
    // The tolerances and constraints as tap_begin() set them; the band of the state it saw.
    model_.configure(opt_, y_);
    configure_events();
    opt_.upper_band = band[0], opt_.lower_band = band[1];
    tap_stats_ = from_stats_vector(ts), relax_stats_ = from_stats_vector(rs);
    model_.restore(s);
    scratch_.resize(y_.size());
    start_segment();
  }

  void finish(core::TapResult& r) {
    if (cv_ && !segment_closed_) close_segment();
    r.dissipated_work = budget_ ? work_ : std::nan("");
    r.energy_budget_residual = residual_;
    r.guard = guard_;
    r.mass_lost = mass_lost_;
    r.final_z = model_.profile(y_);
    r.final_v = model_.velocity_profile(y_);
    r.steps_taken = tap_stats_.steps;
    r.relax_steps = relax_stats_.steps;
    r.cvode_rhs_evals = tap_stats_.rhs_evals;
    r.cvode_jac_evals = tap_stats_.jac_evals;
    r.cvode_nonlinear_iters = tap_stats_.nonlinear_iters;
    r.cvode_linear_iters = tap_stats_.linear_iters;
    r.cvode_error_test_fails = tap_stats_.error_test_fails;
  }

 private:
  // The phase, CVODE's message (flag, time, the right-hand side's reason) and the node or cell
  // whose local error was largest (the state is interleaved: component 2 k, 2 k + 1 are node or
  // cell k's position and velocity, or density and momentum).
  SolverError failure(const std::string& phase, const SolverError& e, long component) const {
    std::string where;
    if (component >= 0) {
      const bool cells = model_.cell_width() > 0.0;
      where = std::string(" (") + (cells ? "cell " : "node ") + std::to_string(component / 2) +
              (component % 2 ? (cells ? ", momentum" : ", velocity")
                             : (cells ? ", density" : ", position")) +
              ")";
    }
    return SolverError("bsr " + phase + ": " + e.what() + where, e.flag());
  }
  static std::vector<double> energies_vector(const NodeEnergies& e) {
    return {e.kinetic, e.gravitational, e.interaction, e.wall};
  }
  static std::vector<std::int64_t> stats_vector(const CvodeStats& st) {
    return {st.steps,           st.rhs_evals,    st.jac_evals,
            st.nonlinear_iters, st.linear_iters, st.error_test_fails};
  }
  static CvodeStats from_stats_vector(const std::vector<std::int64_t>& v) {
    CvodeStats st;
    st.steps = v[0], st.rhs_evals = v[1], st.jac_evals = v[2];
    st.nonlinear_iters = v[3], st.linear_iters = v[4], st.error_test_fails = v[5];
    return st;
  }
  // The momentum (velocity) components of the state: every other one from 1 on the 1D grids; a
  // model with components() unknowns per cell (the 2D/3D grid: rho and 1 + D - 1 momenta) has
  // them at every offset but 0.
  template <class F>
  void for_each_momentum(std::size_t n, const F& f) const {
    if constexpr (requires { model_.components(); }) {
      const std::size_t nv = model_.components();
      for (std::size_t i = 0; i < n; ++i)
        if (i % nv != 0) f(i);
    } else {
      for (std::size_t i = 1; i < n; i += 2) f(i);
    }
  }
  // The base during the tap (segment 0) and after it (segment 1); at the tap's end both are valid.
  BaseMotion base_in(int segment, double t) const {
    if (segment > 0 || t > tap_->end_time())
      return BaseMotion{tap_->position(tap_->end_time() + 1.0), 0.0, 0.0, t};
    return BaseMotion{tap_->position(t), tap_->velocity(t), tap_->acceleration(t), t};
  }
  BaseMotion base_at(double t) const {
    if (!tap_) return rest_base_;
    return base_in(segment_, t);
  }

  void start_segment() {
    segment_closed_ = false;
    if (verlet_) {
      acceleration_.resize(y_.size());
      const BaseMotion b = base_at(t_);
      if (model_.rhs(b, y_, acceleration_) != 0) verlet_refused("start");
      kicked_ = y_, mean_velocity_ = y_;
      return;
    }
    cv_ = std::make_unique<Cvode>(
        y_.size(),
        [this](double tt, std::span<const double> yy, std::span<double> yd) {
          const int rc = model_.rhs(base_at(tt), yy, yd);
          if (rc && cv_) cv_->set_rhs_failure_reason(model_.last_failure());
          return rc;
        },
        opt_);
    cv_->initialize(t_, y_);
    segment_closed_ = false;
  }
  void close_segment() {
    if (!verlet_) add(tap_stats_, cv_->stats());
    segment_closed_ = true;
  }

  // BsrSettings::contact_events: the model's switching functions as CVODE's roots (tap only).
  void configure_events() {
    if (!s_.contact_events) return;
    if constexpr (requires(BaseMotion b, std::span<const double> y, std::span<double> g) {
                    model_.switching_functions(b, y, g);
                  }) {
      if (verlet_)
        throw InputError(
            {"contact_events: root events need a CVODE method (allowed "
             "with bsr.method = bdf_band, bdf_gmres, adams; not verlet)"});
      opt_.root_count = static_cast<int>(model_.switching_count());
      opt_.roots = [this](double t, std::span<const double> y, std::span<double> g) {
        model_.switching_functions(base_at(t), y, g);
      };
    } else {
      throw InputError(
          {"contact_events: only with bsr.kernel = collisional on the "
           "Lagrangian grid (allowed: false)"});
    }
  }
  // bsr.method = verlet: only a model that bounds the step (its stiffest link's stability limit)
  // and a step within that bound (InputError naming the keys).
  void check_verlet() {
    verlet_ = true;
    dt_ = s_.verlet_step > 0.0 ? s_.verlet_step : 0.02 * mat_.contact_time;
    if constexpr (verlet_capable) {
      const double limit = model_.verlet_stability_limit();
      if (!(dt_ <= limit)) {
        std::ostringstream m;
        m << "bsr.method = verlet: integrator.dt_over_tc = " << dt_ / mat_.contact_time
          << " gives dt = " << dt_ << " s, above the stability limit " << limit
          << " s of velocity-Verlet for this column's contacts and bonds (allowed dt_over_tc <= "
          << limit / mat_.contact_time << "; bonds of several nodes per particle are stiffer)";
        throw InputError({m.str()});
      }
    } else {
      throw InputError(
          {"bsr.method = verlet: only with bsr.kernel = collisional on the "
           "Lagrangian grid (allowed here: bdf_band, bdf_gmres, adams; bsr.kernel = " +
           s_.kernel + ")"});
    }
  }
  // One advance() of bsr.method = verlet: `substeps` velocity-Verlet steps of dt (the DEM's half
  // kick, drift, forces, half kick; docs/model.md), the forces' dashpots on the predicted
  // full-step velocity v_n + a_n dt (second order: the DEM's half-step velocity lags by a_n dt/2,
  // and a dashpot that acts in compression only does not cancel that lag in the expansion, which
  // biased e by -0.1 % and the single ball's tau_r by -2 % at t_c/50; docs/bsr.md),
  // the last one shortened to end on the segment's end; or, in a free flight after the tap, one
  // exact ballistic step to 1.5 dt before the first contact can close (Verlet under gravity alone
  // is exact for any step), no farther than the next sample time. Eq. 17's work: each half
  // kick's non-conservative forces times its mean velocity (kick_power).
  void verlet_advance(double t_stop) {
    constexpr int substeps = 25;  // t_c/2 per advance() at dt = t_c/50: the rest monitor's cadence
    if (segment_ == 1) {
      const double horizon = model_.flight_horizon(base_at(t_), y_);
      // Land 1.5 dt before the closing, so that the contact begins half a step before a step's
      // end (a fixed phase, the same for every landing; 1 dt measured no better).
      double jump = std::min(horizon - 1.5 * dt_, t_stop - t_);
      if (s_.sample_interval > 0.0)
        jump =
            std::min(jump, (std::floor(t_ / s_.sample_interval) + 1.0) * s_.sample_interval - t_);
      if (jump > substeps * dt_) return verlet_step(jump, t_stop);
    }
    for (int k = 0; k < substeps && t_ < t_stop; ++k) verlet_step(dt_, t_stop);
  }
  void verlet_step(double h, double t_stop) {
    const bool last = !(t_ + h < t_stop);
    if (last) h = t_stop - t_;
    const BaseMotion b = base_at(last ? t_stop : t_ + h);
    const std::size_t n = y_.size();
    if (budget_) work_ += 0.5 * h * kick_power(base_at(t_), 0.25 * h);
    for (std::size_t i = 1; i < n; i += 2) {
      kicked_[i] = y_[i] + h * acceleration_[i];  // the predicted full-step velocity
      y_[i] += 0.5 * h * acceleration_[i];
    }
    for (std::size_t i = 0; i < n; i += 2) kicked_[i] = y_[i] += h * y_[i + 1];
    if (model_.rhs(b, kicked_, acceleration_) != 0) verlet_refused("step");
    if (budget_) work_ += 0.5 * h * kick_power(b, 0.25 * h);
    for (std::size_t i = 1; i < n; i += 2) y_[i] += 0.5 * h * acceleration_[i];
    t_ = last ? t_stop : t_ + h;
    ++tap_stats_.steps, ++tap_stats_.rhs_evals;
  }
  // The power of a half kick of length 2 q: the non-conservative forces of the state kicked_ (whose
  // rhs is acceleration_) on the kick's mean velocity v + q a, and the base's work on them; summed
  // over both half kicks of a step this is the kicks' own energy change (the base's by the
  // trapezoidal rule over the step), so the budget holds at every step, not only on average.
  double kick_power(BaseMotion b, double q) {
    for (std::size_t i = 1; i < y_.size(); i += 2) mean_velocity_[i] = y_[i] + q * acceleration_[i];
    return model_.power(b, kicked_, mean_velocity_);
  }
  [[noreturn]] void verlet_refused(const char* where) const {
    std::ostringstream m;
    m.precision(17);
    m << "bsr " << (t_ <= tap_->end_time() ? "tap" : "decay after the tap") << ": velocity-Verlet "
      << where << " at t = " << t_ << " s (dt = " << dt_
      << " s): right-hand side: " << model_.last_failure()
      << "; a smaller integrator.dt_over_tc may help";
    throw SimulationError(m.str());
  }

  // The state after a step: the mass check, Eq. 17's work over the step, the energies.
  void evaluate() {
    const double lost = model_.mass_lost(y_);
    mass_lost_ = std::max(mass_lost_, lost);
    if (lost > s_.max_mass_lost)
      throw SimulationError(mass_lost_message("tap", t_, lost, model_.grid_top()));
    if (budget_ && !first_ && !verlet_) {
      static constexpr double gx[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
      static constexpr double gw[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
      // A root return (contact_events) ends inside CVODE's last step: the part since the
      // previous return.
      const double h = cv_->at_root() ? t_ - t_before_ : cv_->last_step();
      for (int q = 0; q < 3; ++q) {
        const double tq = t_ - 0.5 * h * (1.0 - gx[q]);
        cv_->interpolate(tq, scratch_);
        work_ += 0.5 * h * gw[q] * model_.power(base_at(tq), scratch_);
      }
    }
    const BaseMotion b = base_at(t_);
    now_ = model_.energies(b, y_);
    if (first_) e_start_ = now_.total();
    if (budget_) {
      residual_ = std::max(residual_, std::abs(now_.total() - e_start_ - work_) / e0_);
      if (residual_ > s_.max_budget_error) [[unlikely]]
        stop_budget_exceeded();
    }
    first_ = false;
    z_cm_ = model_.z_cm(b, y_);
    state_ = {t_, now_.total() - rest_.total(), now_.kinetic, model_.on_base(b, y_),
              model_.v_cm(b, y_)};
  }

  void stop_budget_exceeded() {
    std::ostringstream m;
    m.precision(4);
    m << "the Eq. 17 energy budget stopped the run at t = " << t_
      << " s: max |E(t) - E(0) - W(t)| = " << residual_
      << " E0, above bsr.max_budget_error = " << s_.max_budget_error
      << " E0. The integration does not conserve energy: CVODE's tolerances (bsr.rtol, "
         "bsr.atol) may be too loose for the kernel's stiffness (docs/bsr.md). The run file "
         "holds the state reached.";
    guard_ = {"budget_exceeded", m.str()};
  }

  Model model_;
  BsrSettings s_;
  Material mat_;
  CvodeOptions opt_;
  std::vector<double> y_, scratch_;
  std::unique_ptr<Cvode> cv_;
  BaseMotion rest_base_{};
  const core::Waveform* tap_ = nullptr;
  NodeEnergies rest_{}, now_{};
  core::EngineState state_{};
  double relax_t_ = 0.0, t_ = 0.0, e0_ = 0.0, z_cm_ = 0.0;
  double work_ = 0.0, e_start_ = 0.0, residual_ = std::nan(""), mass_lost_ = 0.0;
  bool budget_ = false, first_ = true, segment_closed_ = true;
  double t_before_ = 0.0;             // t_ before the current CVODE step
  bool verlet_ = false;               // bsr.method = verlet
  double dt_ = 0.0;                   // its step
  std::vector<double> acceleration_;  // rhs at the current state (velocity slots: the kick)
  std::vector<double> kicked_, mean_velocity_;  // the state acceleration_ belongs to; kick_power()
  int segment_ = 0;
  std::vector<double> segment_ends_;
  std::size_t segment_index_ = 0;
  CvodeStats relax_stats_{}, tap_stats_{};
  core::GuardStop guard_;
  mutable std::vector<double> profile_;
};

}  // namespace tapdecay::bsr
