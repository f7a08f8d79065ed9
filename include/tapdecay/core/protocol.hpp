// The tap protocol, written once for every engine (docs/architecture.md, "The protocol"): relax
// under gravity, record the rest state, reset t = 0, tap, and follow E(t) (relative to the rest
// state) until the bed is at rest (E(t) <= threshold E0, tau_r) or protocol.max_time. Launch
// detection, E_max, the rest reference, the rest monitor, the sampling cadence and the progress
// reports live here; an engine (the DEM scenes in dem/engine.hpp, the continuum grids in
// bsr/engine.hpp) only advances its state and reports it through the small interface
// `TapEngine` below. docs/model.md defines E(t), E0 and tau_r.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tapdecay/core/error.hpp"
#include "tapdecay/core/guard.hpp"
#include "tapdecay/core/rest.hpp"
#include "tapdecay/core/snapshot.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::core {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One sample of the time series, relative to the rest state (J, m, m/s). What an engine does not
// have stays NaN or null; docs/output.md lists which /series datasets each engine writes.
struct Sample {
  double time = 0, energy = 0, kinetic = 0, gravitational = 0, elastic = 0, z_cm = 0, v_cm = 0;
  int contacts = 0;
  // The elastic energy's share in the material and at the base (continuum; NaN for the DEM).
  double interaction = kNaN, wall = kNaN;
  // Particles (with output.trajectories): z and v of every particle; multi-column scenes also x, y,
  // v_x, v_y, in creation order.
  const std::vector<double>* z = nullptr;
  const std::vector<double>* v = nullptr;
  const std::vector<double>* x = nullptr;
  const std::vector<double>* y = nullptr;
  const std::vector<double>* vx = nullptr;
  const std::vector<double>* vy = nullptr;
  // Collisions since the tap began (contacts that opened), particle-particle and particle-wall.
  std::int64_t collisions_pp = 0, collisions_pw = 0;
  // Multi-column scenes: granular temperature per axis T_k = <(v_k - <v_k>)^2> (m^2/s^2), the bed's
  // packing fraction and its z profile.
  double temperature_x = kNaN, temperature_y = kNaN, temperature_z = kNaN;
  double packing_fraction = kNaN;
  const std::vector<double>* packing_profile = nullptr;
  // Continuum (with output.trajectories): the node positions (m) or cell densities (kg/m) and the
  // lab height of the grid's z = 0 (m; the Eulerian grid moves).
  const std::vector<double>* profile = nullptr;
  double grid_position = kNaN;
};

// Where an engine's samples go (the run file's writer, the coarse-graining recorder, a test).
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void sample(const Sample&) {}
  // About four times a second of wall time on long runs.
  virtual void progress(double /*t*/, double /*energy_over_e0*/, double /*threshold*/) {}
};

// The protocol's settings that are the same for every engine.
struct ProtocolSettings {
  double rest_threshold = 1e-5;      // E_r / E0
  double max_time = 1000.0;          // s
  double sample_interval = 0.0;      // s; 0: no samples
  double relax_kinetic_tol = 1e-16;  // relaxation ends below this fraction of M g d
  // Beds whose rest state moves with the tap (random packings, the Eulerian grid with the mirror
  // base): settled once the kinetic energy has stayed below settle_kinetic_fraction x threshold for
  // settle_window seconds (core/rest.hpp).
  double settle_window = 0.05;           // s
  double settle_kinetic_fraction = 0.1;  // of the rest threshold
};

// What the protocol measures; the engine adds its own counters in finish().
struct TapResult {
  bool at_rest = false;
  double tau_r = kNaN;  // s, from the start of the tap
  double e0 = 0.0;      // 1/2 M v_peak^2, J
  double e_max = 0.0, t_e_max = kNaN;
  double v_peak = 0.0;
  double launch_velocity = kNaN;  // centre of mass, m/s
  double launch_time = kNaN;
  double final_rest_energy = 0.0;  // settled rule: E of the settled state, J
  double final_time = 0.0;         // s, where the run stopped
  bool relax_converged = false;
  // Engine counters (DEM: Verlet steps and collisions; continuum: CVODE's statistics).
  std::int64_t collisions_pp = 0, collisions_pw = 0;
  std::int64_t steps_taken = 0;    // DEM: Verlet steps after the tap; continuum: CVODE steps
  std::int64_t steps_plain = 0;    // DEM: steps a plain stepper would take to the same time
  std::int64_t contact_steps = 0;  // DEM: steps with at least one active contact
  std::int64_t skips = 0;          // DEM: free flights jumped over
  std::int64_t relax_steps = 0;
  double relax_time = 0.0;
  double rest_kinetic = 0.0, rest_elastic = 0.0;  // DEM: J
  // Continuum: relaxed height (m), the Eq. 17 budget, the mass that left the grid, CVODE.
  double relaxed_height = kNaN, dissipated_work = kNaN, energy_budget_residual = kNaN;
  double mass_lost = 0.0, rest_energy = 0.0;
  std::int64_t cvode_rhs_evals = 0, cvode_jac_evals = 0, cvode_nonlinear_iters = 0,
               cvode_linear_iters = 0, cvode_error_test_fails = 0;
  // Relaxed and final state: particle (node) positions or cell densities, velocities.
  std::vector<double> rest_z, final_z, final_v;
  // Set when a guard stopped the run (core/guard.hpp); final_z, final_v are then the last state
  // that passed the guard.
  GuardStop guard;
};

// Checkpoints of the tap (app/checkpoint.hpp): the protocol asks due() every interval() of its
// steps (a cheap check, like the progress reports) and, when due, hands the whole state to write()
// at a step boundary. write() may throw to end the run (the tests' stop after a checkpoint).
class CheckpointHook {
 public:
  virtual ~CheckpointHook() = default;
  virtual std::int64_t interval() const { return 4096; }
  virtual bool due() = 0;
  virtual void write(const Snapshot& state) = 0;
};

// How a run is driven beyond its settings: checkpoints to `hook`, or the tap continued from
// `resume` (a Snapshot a hook was given) instead of relaxing and starting it.
struct RunControl {
  CheckpointHook* hook = nullptr;
  const Snapshot* resume = nullptr;
};

// The protocol's result so far, for a checkpoint: one list of fields, visited to save and to
// restore (R is TapResult or const TapResult).
template <class R, class F>
void visit_result_fields(R& r, F&& f) {
  f("at_rest", r.at_rest), f("tau_r", r.tau_r), f("e0", r.e0), f("e_max", r.e_max);
  f("t_e_max", r.t_e_max), f("v_peak", r.v_peak), f("launch_velocity", r.launch_velocity);
  f("launch_time", r.launch_time), f("final_rest_energy", r.final_rest_energy);
  f("final_time", r.final_time), f("relax_converged", r.relax_converged);
  f("relax_steps", r.relax_steps), f("relax_time", r.relax_time);
  f("rest_kinetic", r.rest_kinetic), f("rest_elastic", r.rest_elastic);
  f("relaxed_height", r.relaxed_height), f("rest_energy", r.rest_energy), f("rest_z", r.rest_z);
}
inline void save_result(Snapshot& s, const TapResult& r) {
  visit_result_fields(
      r, [&](const char* name, const auto& v) { s.put(std::string("result.") + name, v); });
}
inline void restore_result(const Snapshot& s, TapResult& r) {
  visit_result_fields(r,
                      [&](const char* name, auto& v) { s.get(std::string("result.") + name, v); });
}

// The state after a step, relative to the rest state.
struct EngineState {
  double time = 0.0;
  double energy = 0.0;            // E(t), J
  double kinetic_absolute = 0.0;  // the rest monitor's kinetic energy, J
  bool base_contact = true;       // the bed touches the base (launch detection)
  double v_cm = 0.0;              // m/s
};

// One call of advance(): a step to `time`, or a jump over a free flight from `from` to `time`,
// planned but not yet made (samples inside it are read with flight_sample(), then finish_jump()).
struct Advance {
  double time = 0.0, from = 0.0;
  bool jump = false;
};

// What the protocol asks of an engine. Relaxation: relax_begin(), then relax_chunk() while it
// returns true (false: the relaxation's time is used up), relax_kinetic() after each chunk,
// relax_end() once. The tap: tap_begin(tap) at t = 0, then advance() while it returns true
// (false: max_time reached), state() after each step, sample() when one is due.
template <class E>
concept TapEngine = requires(E e, const E ce, const Waveform& w, Advance& a, Sample& s,
                             TapResult& r, double t) {
  { ce.total_mass() } -> std::convertible_to<double>;
  { ce.gravity() } -> std::convertible_to<double>;
  { ce.diameter() } -> std::convertible_to<double>;
  { ce.time() } -> std::convertible_to<double>;
  e.relax_begin();
  { e.relax_chunk() } -> std::same_as<bool>;
  { ce.relax_kinetic() } -> std::convertible_to<double>;
  e.relax_end(r);
  e.tap_begin(w, r);
  { e.advance(a) } -> std::same_as<bool>;
  e.finish_jump(a);
  { ce.state() } -> std::same_as<EngineState>;
  ce.fill_sample(s);
  e.end_of_step();
  { ce.rest_state_moves() } -> std::same_as<bool>;
  e.finish(r);
};

// An engine whose state can be checkpointed: save() everything that influences later steps,
// restore() it into an engine built from the same case (the waveform is the run's).
template <class E>
concept CheckpointableEngine = requires(E e, const E ce, Snapshot& s, const Snapshot& cs,
                                        const Waveform& w) {
  ce.save(s);
  e.restore(cs, w);
};

template <TapEngine Engine>
class TapProtocol {
 public:
  TapProtocol(Engine& engine, const Waveform& tap, const ProtocolSettings& s, SampleSink* sink)
      : e_(engine), tap_(tap), s_(s), sink_(sink) {}

  TapResult run(const RunControl& control = {}) {
    hook_ = control.hook;
    if (hook_ || control.resume) {
      if constexpr (!CheckpointableEngine<Engine>)
        throw InputError(
            {"checkpoints: this engine cannot save its state (--checkpoint-every, "
             "--resume)"});
    }
    if (control.resume) {
      restore(*control.resume);
    } else {
      relax();
      begin_tap();
    }
    follow_tap();
    e_.finish(r_);
    return r_;
  }

 private:
  using clock = std::chrono::steady_clock;

  void relax() {
    e_.relax_begin();
    const double tol = s_.relax_kinetic_tol * e_.total_mass() * e_.gravity() * e_.diameter();
    while (e_.relax_chunk())
      if (e_.relax_kinetic() <= tol) {
        r_.relax_converged = true;
        break;
      }
    e_.relax_end(r_);
  }

  void emit(const EngineState& st) {
    Sample smp;
    smp.time = st.time;
    e_.fill_sample(smp);
    sink_->sample(smp);
  }

  // Samples that fall inside a planned jump over a free flight, from the exact ballistic motion.
  void emit_in_flight(const Advance& a) {
    if (!sink_ || !(s_.sample_interval > 0.0)) return;
    if constexpr (requires(const Engine& x, Sample& smp) { x.flight_sample(0.0, smp); })
      while (next_sample_ <= a.time) {
        Sample smp;
        e_.flight_sample(next_sample_, smp);
        sink_->sample(smp);
        next_sample_ += s_.sample_interval;
      }
  }

  // The measurements after each step: launch, E_max, samples, the rest monitor. True: at rest.
  bool observe(const EngineState& st, double t_end) {
    const double t = st.time;
    if (base_contact_ && !st.base_contact && (t <= t_end || !launched_)) {
      // The bed leaves the base: its centre-of-mass velocity is the launch speed (the last
      // separation within the tap counts; after the tap, the first one).
      r_.launch_velocity = st.v_cm;
      r_.launch_time = t;
      launched_ = true;
    }
    base_contact_ = st.base_contact;
    if (st.energy > r_.e_max) {
      r_.e_max = st.energy;
      r_.t_e_max = t;
    }
    if (st.energy > threshold_) armed_ = true;
    if (sink_ && s_.sample_interval > 0.0 && t >= next_sample_) {
      emit(st);
      while (next_sample_ <= t) next_sample_ += s_.sample_interval;
    }
    if (rest_moves_) {
      // A bed that comes to rest in another state than the one it started from: core/rest.hpp.
      if (settled_.update(t, st.energy, st.kinetic_absolute, armed_, t >= t_end)) {
        r_.final_rest_energy = settled_.final_energy();
        r_.tau_r = settled_.tau_r();
        return true;
      }
    } else if (armed_ && st.energy <= threshold_) {
      r_.tau_r = t;
      return true;
    }
    return false;
  }

  void report_progress(const EngineState& st) {
    if (!sink_ || ++since_clock_ < 4096) return;
    since_clock_ = 0;
    const auto now = clock::now();
    if (now - last_report_ > std::chrono::milliseconds(250)) {
      last_report_ = now;
      sink_->progress(st.time, st.energy / r_.e0, s_.rest_threshold);
    }
  }

  void begin_tap() {
    r_.v_peak = tap_.peak_velocity();
    r_.e0 = 0.5 * e_.total_mass() * r_.v_peak * r_.v_peak;
    threshold_ = s_.rest_threshold * r_.e0;
    rest_moves_ = e_.rest_state_moves();
    settled_ = SettledRest(threshold_, s_.settle_kinetic_fraction, s_.settle_window);
    const double t_end = tap_.end_time();
    last_report_ = clock::now();
    e_.tap_begin(tap_, r_);
    // t = 0 is observed like every later step: the bed rests on the base.
    r_.at_rest = observe(e_.state(), t_end);
  }

  void follow_tap() {
    const double t_end = tap_.end_time();
    const std::int64_t every = hook_ ? std::max<std::int64_t>(1, hook_->interval()) : 0;
    EngineState st;
    Advance a;
    while (!r_.at_rest) {
      // At a step boundary: nothing of the loop's own lives across it.
      if (hook_ && ++since_checkpoint_ >= every) {
        since_checkpoint_ = 0;
        if (hook_->due()) checkpoint();
      }
      e_.end_of_step();
      if (!e_.advance(a)) break;
      if (a.jump) {
        emit_in_flight(a);
        e_.finish_jump(a);
        continue;
      }
      st = e_.state();
      r_.at_rest = observe(st, t_end);
      if (!r_.at_rest) report_progress(st);
    }
    r_.final_time = e_.time();
  }

  // Everything the loop carries from one step to the next, with the engine's state.
  void checkpoint() {
    if constexpr (CheckpointableEngine<Engine>) {
      Snapshot s;
      save_result(s, r_);
      const std::string p = "protocol.";
      s.put(p + "threshold", threshold_), s.put(p + "next_sample", next_sample_);
      s.put(p + "base_contact", base_contact_), s.put(p + "armed", armed_);
      s.put(p + "launched", launched_), s.put(p + "rest_moves", rest_moves_);
      s.put(p + "time", e_.time());
      settled_.save(s, "protocol.settled.");
      e_.save(s);
      hook_->write(s);
    }
  }
  void restore(const Snapshot& s) {
    if constexpr (CheckpointableEngine<Engine>) {
      restore_result(s, r_);
      const std::string p = "protocol.";
      s.get(p + "threshold", threshold_), s.get(p + "next_sample", next_sample_);
      s.get(p + "base_contact", base_contact_), s.get(p + "armed", armed_);
      s.get(p + "launched", launched_), s.get(p + "rest_moves", rest_moves_);
      settled_ = SettledRest(threshold_, s_.settle_kinetic_fraction, s_.settle_window);
      settled_.restore(s, "protocol.settled.");
      e_.restore(s, tap_);
      last_report_ = clock::now();
    }
  }

  Engine& e_;
  const Waveform& tap_;
  ProtocolSettings s_;
  SampleSink* sink_;
  TapResult r_;
  double threshold_ = 0.0, next_sample_ = 0.0;
  bool base_contact_ = true, armed_ = false, launched_ = false, rest_moves_ = false;
  SettledRest settled_{0.0, 0.0, 0.0};
  clock::time_point last_report_;
  std::int64_t since_clock_ = 0;
  CheckpointHook* hook_ = nullptr;
  std::int64_t since_checkpoint_ = 0;
};

// Relaxation and tap of any engine.
template <TapEngine Engine>
TapResult run_protocol(Engine& engine, const Waveform& tap, const ProtocolSettings& s,
                       SampleSink* sink = nullptr, const RunControl& control = {}) {
  return TapProtocol<Engine>(engine, tap, s, sink).run(control);
}

}  // namespace tapdecay::core
