// The DEM engine: velocity-Verlet over a scene policy, written once (docs/architecture.md). A
// scene holds the particles and supplies kick_drift / compute_forces / kick, energies, and
// optionally exact free-flight prediction (column1d.hpp, box3d.hpp). The tap protocol that drives
// it (relaxation, tap, launch, rest) is core/protocol.hpp's, shared with the continuum engine.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tapdecay/core/error.hpp"
#include "tapdecay/core/guard.hpp"
#include "tapdecay/core/protocol.hpp"
#include "tapdecay/dem/column1d.hpp"
#include "tapdecay/dem/tap.hpp"

namespace tapdecay::dem {

struct Protocol {
  double dt = 0.0;  // s
  bool start_at_equilibrium = true;
  double relax_max_time = 2.0;       // s
  double relax_kinetic_tol = 1e-16;  // fraction of N m g d
  double rest_threshold = 1e-5;      // E_r / E0
  double max_time = 1000.0;          // s
  bool skip_free_flight = true;
  double sample_interval = 0.0;  // s; 0: no samples
  bool trajectories = false;
  double max_overlap = 0.0;  // m; a larger overlap stops the run
  // The energy guard (docs/model.md): E(t) may rise this much (in E0) above its lowest value
  // after the tap, and during the tap exceed 2 (4 E0 + M g z_b,max) by this much.
  double max_energy_rise = 1e-2;

  core::ProtocolSettings common() const {
    return {rest_threshold,    max_time,      sample_interval,
            relax_kinetic_tol, settle_window, settle_kinetic_fraction};
  }
  // Scenes whose rest state moves with the tap (random packings, box3d.hpp): the bed counts as
  // settled once its kinetic energy has stayed below settle_kinetic_fraction x rest_threshold x E0
  // for settle_window seconds.
  double settle_window = 0.05;           // s
  double settle_kinetic_fraction = 0.1;  // of the rest threshold
};

using TapResult = core::TapResult;

// One velocity-Verlet step of any scene, t -> t + dt, with the base at its state at t + dt. Returns
// the contacts found; sum_v2, sum_z, sum_v receive the sums the energies need.
template <class Scene>
ContactSweep verlet_step(Scene& s, const BaseState& base_next, double dt, double& sum_v2,
                         double& sum_z, double& sum_v) {
  const double h = 0.5 * dt;
  s.kick_drift(h, dt);
  ContactSweep c = s.compute_forces(base_next);
  s.kick(h, sum_v2, sum_z, sum_v);
  return c;
}

// A scene in the terms of the tap protocol (core::TapEngine).
template <class Scene>
class DemEngine {
 public:
  DemEngine(Scene& scene, const Protocol& p) : s_(scene), p_(p) {}

  double total_mass() const { return s_.total_mass(); }
  double gravity() const { return s_.gravity(); }
  double diameter() const { return s_.diameter(); }
  double time() const { return t_; }
  bool rest_state_moves() const {
    if constexpr (requires(const Scene& x) { x.rest_state_moves(); })
      return s_.rest_state_moves();
    else
      return false;
  }

  void relax_begin() {
    if (p_.start_at_equilibrium)
      s_.place_at_equilibrium();
    else
      s_.place_touching();
    relax_max_steps_ =
        static_cast<std::int64_t>(std::min(std::ceil(p_.relax_max_time / p_.dt), 0x1p62));
  }
  // Relaxation in chunks of 1000 steps, at least one chunk.
  bool relax_chunk() {
    if (!(relax_steps_ < relax_max_steps_ || relax_steps_ == 0)) return false;
    constexpr std::int64_t chunk = 1000;
    for (std::int64_t k = 0; k < chunk; ++k) c_ = step({});
    relax_steps_ += chunk;
    check(c_, relax_kinetic(), static_cast<double>(relax_steps_) * p_.dt, "relaxation");
    return true;
  }
  double relax_kinetic() const { return 0.5 * s_.mass() * sum_v2_; }
  void relax_end(TapResult& r) {
    // Scenes that settle with an extra drag (random packings, box3d.hpp) switch it off here.
    if constexpr (requires(Scene & x) { x.end_relaxation(); }) s_.end_relaxation();
    r.relax_steps = relax_steps_;
    r.relax_time = static_cast<double>(relax_steps_) * p_.dt;
    s_.sums(sum_v2_, sum_z_, sum_v_);
    r.rest_kinetic = rest_kinetic_ = 0.5 * s_.mass() * sum_v2_;
    r.rest_elastic = rest_elastic_ = c_.elastic_energy;
    rest_sum_z_ = sum_z_;
    r.rest_z = s_.z();
  }

  void tap_begin(const Waveform& tap, TapResult& r) {
    tap_ = &tap;
    t_end_ = tap.end_time();
    base_rest_ = base_at(t_end_ + p_.dt).position;
    // Bounded so that the step count stays an integer for any max_time / dt.
    max_step_ = static_cast<std::int64_t>(std::min(std::ceil(p_.max_time / p_.dt), 0x1p62));
    BaseState base0 = base_at(0.0);
    if (tap.initial_bed_velocity() != 0.0) {
      // A prescribed launch: the bed leaves the base with v0 at t = 0, so the base contact it rests
      // in carries no dashpot force at that instant (as if the base moved with it).
      s_.set_velocities(tap.initial_bed_velocity());
      base0.velocity = tap.initial_bed_velocity();
    }
    c_ = s_.compute_forces(base0);
    s_.sums(sum_v2_, sum_z_, sum_v_);
    e_ = energy(sum_v2_, sum_z_, c_.elastic_energy);
    begin_watch(r);
  }

  // One Verlet step, or a planned jump over a free flight (exact ballistic motion).
  bool advance(core::Advance& a) {
    if (step_index_ >= max_step_) return false;
    if constexpr (Scene::supports_free_flight)
      if (p_.skip_free_flight && c_.active == 0 && flight_jumps()) {
        // Before each flight the guard looks too: a column's steps are few where it flies.
        if (!look()) return false;
        if (plan_jump(a)) return true;
      }
    ++step_index_;
    t_ = static_cast<double>(step_index_) * p_.dt;
    c_ = step(base_at(t_));
    ++steps_taken_;
    contact_steps_ += c_.active > 0;
    collisions_pp_ += c_.new_pair;
    collisions_pw_ += c_.new_wall;
    e_ = energy(sum_v2_, sum_z_, c_.elastic_energy);
    check(c_, e_.total(), t_, "the tap");
    if ((steps_taken_ & (kWatchEvery - 1)) == 0) [[unlikely]]
      if (!look()) return false;
    a = {t_, t_, false};
    return true;
  }
  void finish_jump(const core::Advance& a) {
    if constexpr (Scene::supports_free_flight) s_.advance_ballistic(a.time - t_);
    step_index_ += jump_;
    t_ = a.time;
    s_.sums(sum_v2_, sum_z_, sum_v_);
    ++skips_;
  }
  void end_of_step() {}

  // A state set in the scene from outside (a frame of an imported run, app/import.hpp): its
  // contacts with the base where the tap has it at t, its sums and E(t), as a step leaves them.
  // Before tap_begin() the base is at rest at z = 0 (relax_end() then takes it as the rest state).
  void load_state(double t) {
    t_ = t;
    c_ = s_.compute_forces(base_at(t));
    s_.sums(sum_v2_, sum_z_, sum_v_);
    e_ = energy(sum_v2_, sum_z_, c_.elastic_energy);
  }

  core::EngineState state() const {
    return {t_, e_.total(), 0.5 * s_.mass() * sum_v2_, c_.base_contact,
            sum_v_ / static_cast<double>(s_.size())};
  }
  void fill_sample(core::Sample& smp) const {
    const double n = static_cast<double>(s_.size());
    smp.energy = e_.total(), smp.kinetic = e_.kinetic, smp.gravitational = e_.gravitational;
    smp.elastic = e_.elastic, smp.z_cm = sum_z_ / n, smp.v_cm = sum_v_ / n;
    smp.contacts = c_.active;
    if (p_.trajectories) {
      smp.z = &s_.z();
      smp.v = &s_.v();
      if constexpr (requires(const Scene& x) { x.lateral(); }) {
        const auto& lat = s_.lateral();
        smp.x = &lat.x, smp.y = &lat.y, smp.vx = &lat.vx, smp.vy = &lat.vy;
      }
    }
    smp.collisions_pp = collisions_pp_;
    smp.collisions_pw = collisions_pw_;
    if constexpr (requires(const Scene& x, std::vector<double>& b) { x.packing_profile(b); }) {
      s_.temperatures(smp.temperature_x, smp.temperature_y, smp.temperature_z);
      smp.packing_fraction = s_.packing_fraction();
      s_.packing_profile(profile_);
      smp.packing_profile = &profile_;
    }
  }
  // A sample at time t inside a planned jump, from the exact ballistic motion.
  void flight_sample(double t, core::Sample& smp) const {
    const double n = static_cast<double>(s_.size()), g = s_.gravity(), tau = t - t_;
    const double v2 = sum_v2_ - 2.0 * g * tau * sum_v_ + n * g * g * tau * tau;
    const double sz = sum_z_ + tau * sum_v_ - 0.5 * n * g * tau * tau;
    const double sv = sum_v_ - n * g * tau;
    const Energy e = energy(v2, sz, c_.elastic_energy);
    smp.time = t, smp.energy = e.total(), smp.kinetic = e.kinetic;
    smp.gravitational = e.gravitational, smp.elastic = e.elastic;
    smp.z_cm = sz / n, smp.v_cm = sv / n, smp.contacts = 0;
    smp.collisions_pp = collisions_pp_;
    smp.collisions_pw = collisions_pw_;
    if (p_.trajectories) {
      flight_z_ = s_.z();
      flight_v_ = s_.v();
      for (std::size_t i = 0; i < flight_z_.size(); ++i) {
        flight_z_[i] += flight_v_[i] * tau - 0.5 * g * tau * tau;
        flight_v_[i] -= g * tau;
      }
      smp.z = &flight_z_;
      smp.v = &flight_v_;
    }
    // Multi-column scenes: temperatures, packing and the lateral state after the flight so far.
    if constexpr (requires(const Scene& x, core::Sample& m, std::vector<double>& b) {
                    x.flight_observables(0.0, m, b, false);
                  })
      s_.flight_observables(tau, smp, profile_, p_.trajectories);
  }

  // Checkpoints (core::CheckpointableEngine): the loop's sums, counters and the jump planner's
  // state, then the scene's (every member that influences later steps). Only scenes that can
  // save their state make the engine checkpointable.
  void save(core::Snapshot& s) const requires requires(const Scene& x, core::Snapshot& y) {
    x.save(y);
  }
  {
    const std::string p = "engine.";
    s.put(p + "elastic_energy", c_.elastic_energy), s.put(p + "active", c_.active);
    s.put(p + "new_pair", c_.new_pair), s.put(p + "new_wall", c_.new_wall);
    s.put(p + "base_contact", c_.base_contact), s.put(p + "max_overlap", c_.max_overlap);
    s.put(p + "max_overlap_index", c_.max_overlap_index);
    s.put(p + "energy", std::vector<double>{e_.kinetic, e_.gravitational, e_.elastic});
    s.put(p + "sums", std::vector<double>{sum_v2_, sum_z_, sum_v_});
    s.put(p + "rest", std::vector<double>{rest_kinetic_, rest_elastic_, rest_sum_z_});
    s.put(p + "times", std::vector<double>{t_, t_end_, base_rest_});
    s.put(p + "counters", std::vector<std::int64_t>{relax_steps_, relax_max_steps_, step_index_,
                                                    max_step_, jump_, steps_taken_, contact_steps_,
                                                    skips_, collisions_pp_, collisions_pw_});
    // The energy guard: its bound so far and the last state that passed it.
    s.put(p + "energy_watch", watch_.state());
    s.put(p + "good_state", std::vector<double>{good_t_, e0_});
    s.put(p + "good_z", good_z_), s.put(p + "good_v", good_v_);
    s_.save(s);
  }
  void restore(const core::Snapshot& s, const Waveform& tap) requires
      requires(Scene& x, const core::Snapshot& y) {
    x.restore(y);
  }
  {
    const std::string p = "engine.";
    tap_ = &tap;
    s.get(p + "elastic_energy", c_.elastic_energy), s.get(p + "active", c_.active);
    s.get(p + "new_pair", c_.new_pair), s.get(p + "new_wall", c_.new_wall);
    s.get(p + "base_contact", c_.base_contact), s.get(p + "max_overlap", c_.max_overlap);
    s.get(p + "max_overlap_index", c_.max_overlap_index);
    std::vector<double> e, sums, rest, times;
    std::vector<std::int64_t> n;
    s.get(p + "energy", e), s.get(p + "sums", sums), s.get(p + "rest", rest);
    s.get(p + "times", times), s.get(p + "counters", n);
    if (e.size() != 3 || sums.size() != 3 || rest.size() != 3 || times.size() != 3 ||
        n.size() != 10)
      throw InputError({"checkpoint: the DEM engine's state has the wrong size"});
    e_ = {e[0], e[1], e[2]};
    sum_v2_ = sums[0], sum_z_ = sums[1], sum_v_ = sums[2];
    rest_kinetic_ = rest[0], rest_elastic_ = rest[1], rest_sum_z_ = rest[2];
    t_ = times[0], t_end_ = times[1], base_rest_ = times[2];
    relax_steps_ = n[0], relax_max_steps_ = n[1], step_index_ = n[2], max_step_ = n[3];
    jump_ = n[4], steps_taken_ = n[5], contact_steps_ = n[6], skips_ = n[7];
    collisions_pp_ = n[8], collisions_pw_ = n[9];
    std::vector<double> watch, good;
    s.get(p + "energy_watch", watch), s.get(p + "good_state", good);
    s.get(p + "good_z", good_z_), s.get(p + "good_v", good_v_);
    if (!watch_.set_state(watch) || good.size() != 2)
      throw InputError({"checkpoint: the DEM engine's energy guard has the wrong size"});
    good_t_ = good[0], e0_ = good[1];
    s_.restore(s);
  }

  void finish(TapResult& r) const {
    r.collisions_pp = collisions_pp_;
    r.collisions_pw = collisions_pw_;
    r.steps_taken = steps_taken_;
    r.steps_plain = step_index_;
    r.contact_steps = contact_steps_;
    r.skips = skips_;
    r.final_z = s_.z();
    r.final_v = s_.v();
    if (guard_.stopped()) {
      r.guard = guard_;
      r.final_z = good_z_;
      r.final_v = good_v_;
    }
  }

 private:
  // The energy guard looks at every kWatchEvery-th step and before each jumped-over flight, and
  // copies the state that passed: one bit test per step, and box3d's O(N) copy by id is small next
  // to kWatchEvery force sweeps.
  static constexpr std::int64_t kWatchEvery = 256;
  struct Energy {
    double kinetic, gravitational, elastic;
    double total() const { return kinetic + gravitational + elastic; }
  };

  Energy energy(double sum_v2, double sum_z, double elastic) const {
    const double m = s_.mass();
    return {0.5 * m * sum_v2 - rest_kinetic_, m * s_.gravity() * (sum_z - rest_sum_z_),
            elastic - rest_elastic_};
  }

  // Scenes whose jump is a choice of the case (box3d.hpp: it moves results at round-off).
  bool flight_jumps() const {
    if constexpr (requires(const Scene& x) { x.flight_jump(); })
      return s_.flight_jump();
    else
      return true;
  }

  ContactSweep step(const BaseState& base_next) {
    return verlet_step(s_, base_next, p_.dt, sum_v2_, sum_z_, sum_v_);
  }

  BaseState base_at(double t) const {
    if (!tap_) return {};
    if (t > t_end_) return {tap_->position(t_end_ + 1.0), 0.0};
    return {tap_->position(t), tap_->velocity(t)};
  }

  // With no contact active, every particle flies ballistically. After the tap the base rests at
  // base_rest_; during it, no particle can touch the base while it stays above the base's highest
  // point, and the jump is re-checked at the end of the tap. Below that point (a slow tap: the
  // bed bounces on a base that is still rising) the base's true motion must be checked.
  bool plan_jump(core::Advance& a) requires Scene::supports_free_flight {
    const bool tapping = t_ < t_end_;
    double tau = s_.time_to_next_contact(tapping ? tap_->max_position() : base_rest_);
    if (tapping) {
      tau = std::min(tau, t_end_ - t_);
      if (tau >= 2.0 * p_.dt && !(s_.lowest_bottom(0.0) >= tap_->max_position()))
        tau = clear_of_base(tau);
    }
    // Land one step before the grid point at which plain stepping would first see the contact;
    // stepping resumes there as a plain stepper would, up to round-off (velocity-Verlet is exact
    // under gravity alone, in exact arithmetic).
    std::int64_t jump =
        std::isfinite(tau) ? static_cast<std::int64_t>(std::floor(tau / p_.dt)) - 1 : max_step_;
    jump = std::min(jump, max_step_ - step_index_);
    if (jump < 2) return false;
    jump_ = jump;
    a = {static_cast<double>(step_index_ + jump) * p_.dt, t_, true};
    return true;
  }

  // The longest [0, tau] in [0, tau_max] over which the lowest particle provably stays above the
  // moving base, to within a step. Their gap G(s) has G'' = -g - z_b'' >= -c on an interval, c =
  // g + the waveform's highest z_b'' there, so G >= G(0) + G'(0) s - c s^2/2: the interval is clear
  // if that bound is positive at its lowest point. Grows the interval
  // after a clear one, halves it after a doubtful one: O(log(tau_max / dt)) looks.
  double clear_of_base(double tau_max) const requires Scene::supports_free_flight {
    const double g = s_.gravity();
    double tau = 0.0, span = tau_max;
    for (int k = 0; k < 256 && tau < tau_max; ++k) {
      const double end = std::min(tau + span, tau_max), s = end - tau;
      const double gap = s_.lowest_bottom(tau) - tap_->position(t_ + tau);
      const double rate = s_.lowest_velocity(tau) - tap_->velocity(t_ + tau);
      const double c = g + tap_->highest_acceleration(t_ + tau, t_ + end);
      // The bound's lowest point on [0, s]: its end, or its vertex where it is convex.
      const double low = c >= 0.0 || rate >= 0.0 ? s : std::min(s, rate / c);
      if (gap >= 0.0 && gap + rate * low - 0.5 * c * low * low > 0.0) {
        tau = end;
        span *= 2.0;
      } else if (span > p_.dt) {
        span *= 0.5;
      } else {
        break;
      }
    }
    return tau;
  }

  void check(const ContactSweep& c, double e, double t, const char* phase) const {
    if (std::isfinite(e) && c.max_overlap <= p_.max_overlap) return;
    std::string why = s_.diagnose(p_.max_overlap);
    if (why.empty() && c.max_overlap > p_.max_overlap)
      why = s_.describe_contact(c.max_overlap_index) + " overlap by " +
            std::to_string(c.max_overlap / s_.diameter()) + " d";
    if (why.empty()) why = "the energy is not finite";
    throw SimulationError("the run stopped during " + std::string(phase) +
                          " at t = " + std::to_string(t) + " s: " + why + " (limit " +
                          std::to_string(p_.max_overlap / s_.diameter()) +
                          " d). The time step may be too large for the contact stiffness "
                          "(integrator.dt_over_tc) or the contact law is unstable.");
  }

  void begin_watch(const TapResult& r) {
    e0_ = r.e0;
    const double tolerance = p_.max_energy_rise * r.e0;
    const double z_b_max = std::max(tap_->max_position(), 0.0);
    // A bed struck by the base leaves at most at (1 + eps_w) v_peak <= 2 v_peak (docs/model.md),
    // riding the base it gains at most M g z_b,max: twice that is out of reach.
    watch_.begin(t_end_, 2.0 * (4.0 * r.e0 + s_.total_mass() * s_.gravity() * z_b_max) + tolerance,
                 tolerance);
    keep_good_state();
  }
  // The energy guard's look at the current step; false: it stopped the run.
  bool look() {
    if (!watch_.ok(t_, e_.total())) [[unlikely]] {
      stop_unstable();
      return false;
    }
    keep_good_state();
    return true;
  }
  void keep_good_state() {
    good_z_ = s_.z();
    good_v_ = s_.v();
    good_t_ = t_;
  }
  // Names the time, the energy against its bound, the particle with the largest kinetic energy
  // and the largest overlap.
  void stop_unstable() {
    std::vector<double> vx, vy;
    if constexpr (requires(const Scene& x) { x.lateral(); }) {
      vx = s_.lateral().vx;
      vy = s_.lateral().vy;
    }
    const std::vector<double>& v = s_.v();
    std::size_t hot = 0;
    double v2_hot = -1.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double v2 = v[i] * v[i] + (vx.empty() ? 0.0 : vx[i] * vx[i] + vy[i] * vy[i]);
      if (v2 > v2_hot) v2_hot = v2, hot = i;
    }
    std::ostringstream m;
    m.precision(4);
    m << "the energy guard stopped the run at t = " << t_ << " s: E(t) = " << e_.total() / e0_
      << " E0, above its bound " << watch_.limit() / e0_ << " E0 ("
      << (watch_.after_tap() ? "after the tap: its lowest value since the tap ended, " +
                                   fmt(watch_.lowest() / e0_) + " E0, + "
                             : "during the tap: 2 (4 E0 + M g z_b,max) + ")
      << "integrator.max_energy_rise = " << p_.max_energy_rise << " E0); particle " << hot
      << " has the largest kinetic energy, " << 0.5 * s_.mass() * v2_hot / e0_
      << " E0 (z = " << s_.z()[hot] << " m, v_z = " << v[hot] << " m/s)";
    if (c_.active > 0)
      m << "; the largest overlap: " << s_.describe_contact(c_.max_overlap_index) << ", "
        << c_.max_overlap / s_.diameter() << " d";
    m << ". The time step may be too large for the contact stiffness (integrator.dt_over_tc). "
         "/final_state holds the last state that passed the guard, at t = "
      << good_t_ << " s.";
    guard_ = {"unstable", m.str()};
  }
  static std::string fmt(double x) {
    std::ostringstream s;
    s.precision(4);
    s << x;
    return s.str();
  }

  Scene& s_;
  Protocol p_;
  core::EnergyWatch watch_;
  core::GuardStop guard_;
  std::vector<double> good_z_, good_v_;
  double good_t_ = 0.0, e0_ = 0.0;
  const Waveform* tap_ = nullptr;
  ContactSweep c_{};
  Energy e_{0.0, 0.0, 0.0};
  double sum_v2_ = 0.0, sum_z_ = 0.0, sum_v_ = 0.0;
  double rest_kinetic_ = 0.0, rest_elastic_ = 0.0, rest_sum_z_ = 0.0;
  double t_ = 0.0, t_end_ = 0.0, base_rest_ = 0.0;
  std::int64_t relax_steps_ = 0, relax_max_steps_ = 0, step_index_ = 0, max_step_ = 0, jump_ = 0;
  std::int64_t steps_taken_ = 0, contact_steps_ = 0, skips_ = 0;
  std::int64_t collisions_pp_ = 0, collisions_pw_ = 0;
  mutable std::vector<double> profile_, flight_z_, flight_v_;
};

template <class Scene>
TapResult run_tap(Scene& scene, const Waveform& tap, const Protocol& p,
                  core::SampleSink* obs = nullptr, const core::RunControl& control = {}) {
  DemEngine<Scene> engine(scene, p);
  return core::run_protocol(engine, tap, p.common(), obs, control);
}

}  // namespace tapdecay::dem
