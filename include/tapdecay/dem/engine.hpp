// The DEM loop, written once over a scene policy (DESIGN.md section 6). A scene holds the particles
// and supplies kick_drift / compute_forces / kick (velocity-Verlet), energies, and optionally exact
// free-flight prediction. The 1D column (column1d.hpp) is the first instantiation; 2D/3D scenes add
// policies, not a second loop.
//
// Protocol (DESIGN.md section 2): build the bed, relax under gravity, record the rest state, reset
// t = 0, tap, and step until E(t) <= threshold E0 (tau_r) or protocol.max_time.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "tapdecay/core/error.hpp"
#include "tapdecay/core/rest.hpp"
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
  // Scenes whose rest state moves with the tap (random packings, box3d.hpp): the bed counts as
  // settled once its kinetic energy has stayed below settle_kinetic_fraction x rest_threshold x E0
  // for settle_window seconds.
  double settle_window = 0.05;           // s
  double settle_kinetic_fraction = 0.1;  // of the rest threshold
};

// One sample of the time series. Energies are relative to the relaxed rest state, J.
struct Sample {
  double time, energy, kinetic, gravitational, elastic, z_cm, v_cm;
  int contacts;
  const std::vector<double>* z = nullptr;  // set only when trajectories are requested
  const std::vector<double>* v = nullptr;
  // Multi-column scenes with trajectories: x, y, v_x, v_y of every particle in creation order
  // (the coarse-graining of slot2d/box3d needs them, issue #5); null for the 1D column.
  const std::vector<double>* x = nullptr;
  const std::vector<double>* y = nullptr;
  const std::vector<double>* vx = nullptr;
  const std::vector<double>* vy = nullptr;
  // Collisions since the tap began (contacts that opened), particle-particle and particle-wall.
  std::int64_t collisions_pp = 0, collisions_pw = 0;
  // Multi-column scenes only (box3d.hpp); NaN and null for the 1D column. Granular temperature
  // per axis T_k = <(v_k - <v_k>)^2> (m^2/s^2), the bed's packing fraction and its z profile.
  double temperature_x = std::numeric_limits<double>::quiet_NaN();
  double temperature_y = std::numeric_limits<double>::quiet_NaN();
  double temperature_z = std::numeric_limits<double>::quiet_NaN();
  double packing_fraction = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double>* packing_profile = nullptr;
};

class Observer {
 public:
  virtual ~Observer() = default;
  virtual void sample(const Sample&) {}
  // Called about four times a second of wall time on long runs.
  virtual void progress(double /*t*/, double /*energy_over_e0*/, double /*threshold*/) {}
};

struct TapResult {
  bool at_rest = false;
  double tau_r = std::numeric_limits<double>::quiet_NaN();  // s, from the start of the tap
  double e0 = 0.0;                                          // 1/2 N m v_peak^2, J
  double e_max = 0.0, t_e_max = 0.0;
  double v_peak = 0.0;
  double launch_velocity = std::numeric_limits<double>::quiet_NaN();  // centre of mass, m/s
  double launch_time = std::numeric_limits<double>::quiet_NaN();
  std::int64_t collisions_pp = 0, collisions_pw = 0;
  std::int64_t steps_taken = 0;    // Verlet steps after the tap
  std::int64_t steps_plain = 0;    // steps a plain stepper would take to the same time
  std::int64_t contact_steps = 0;  // steps with at least one active contact
  std::int64_t skips = 0;          // free flights jumped over
  std::int64_t relax_steps = 0;
  // Scenes whose rest state moves: E(t) of the state the bed settled in after the tap, relative to
  // the rest state before it (J); tau_r is timed against it. 0 for the column.
  double final_rest_energy = 0.0;
  double relax_time = 0.0;
  bool relax_converged = false;
  double final_time = 0.0;
  double rest_kinetic = 0.0, rest_elastic = 0.0;  // J
  std::vector<double> rest_z, final_z, final_v;
};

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

template <class Scene>
class TapRun {
 public:
  TapRun(Scene& scene, const Waveform& tap, const Protocol& p, Observer* obs)
      : s_(scene), tap_(tap), p_(p), obs_(obs) {}

  TapResult run() {
    relax();
    tap();
    return r_;
  }

 private:
  using clock = std::chrono::steady_clock;

  struct Energy {
    double kinetic, gravitational, elastic;
    double total() const { return kinetic + gravitational + elastic; }
  };

  Energy energy(double sum_v2, double sum_z, double elastic) const {
    const double m = s_.mass();
    return {0.5 * m * sum_v2 - r_.rest_kinetic, m * s_.gravity() * (sum_z - rest_sum_z_),
            elastic - r_.rest_elastic};
  }

  ContactSweep step(const BaseState& base_next, double& sum_v2, double& sum_z, double& sum_v) {
    return verlet_step(s_, base_next, p_.dt, sum_v2, sum_z, sum_v);
  }

  void relax() {
    if (p_.start_at_equilibrium)
      s_.place_at_equilibrium();
    else
      s_.place_touching();
    const double tol = p_.relax_kinetic_tol * s_.total_mass() * s_.gravity() * s_.diameter();
    const std::int64_t chunk = 1000;
    const std::int64_t max_steps = static_cast<std::int64_t>(std::ceil(p_.relax_max_time / p_.dt));
    double sum_v2 = 0.0, sum_z = 0.0, sum_v = 0.0;
    ContactSweep c{};
    while (r_.relax_steps < max_steps || r_.relax_steps == 0) {
      for (std::int64_t k = 0; k < chunk; ++k) c = step({}, sum_v2, sum_z, sum_v);
      r_.relax_steps += chunk;
      check(c, 0.5 * s_.mass() * sum_v2, static_cast<double>(r_.relax_steps) * p_.dt, "relaxation");
      if (0.5 * s_.mass() * sum_v2 <= tol) {
        r_.relax_converged = true;
        break;
      }
    }
    // Scenes that settle with an extra drag (random packings, box3d.hpp) switch it off here.
    if constexpr (requires(Scene & x) { x.end_relaxation(); }) s_.end_relaxation();
    r_.relax_time = static_cast<double>(r_.relax_steps) * p_.dt;
    s_.sums(sum_v2, sum_z, sum_v);
    r_.rest_kinetic = 0.5 * s_.mass() * sum_v2;
    r_.rest_elastic = c.elastic_energy;
    rest_sum_z_ = sum_z;
    r_.rest_z = s_.z();
  }

  void check(const ContactSweep& c, double e, double t, const char* phase) {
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

  BaseState base_at(double t) const {
    if (t > tap_.end_time()) return {tap_.position(tap_.end_time() + 1.0), 0.0};
    return {tap_.position(t), tap_.velocity(t)};
  }

  void emit(double t, const Energy& e, double sum_z, double sum_v, int contacts) {
    if (!obs_) return;
    const double n = static_cast<double>(s_.size());
    Sample smp{t, e.total(), e.kinetic, e.gravitational, e.elastic, sum_z / n, sum_v / n, contacts};
    if (p_.trajectories) {
      smp.z = &s_.z();
      smp.v = &s_.v();
      if constexpr (requires(const Scene& x) { x.lateral(); }) {
        const auto& lat = s_.lateral();
        smp.x = &lat.x, smp.y = &lat.y, smp.vx = &lat.vx, smp.vy = &lat.vy;
      }
    }
    smp.collisions_pp = r_.collisions_pp;
    smp.collisions_pw = r_.collisions_pw;
    if constexpr (requires(const Scene& x, std::vector<double>& b) { x.packing_profile(b); }) {
      s_.temperatures(smp.temperature_x, smp.temperature_y, smp.temperature_z);
      smp.packing_fraction = s_.packing_fraction();
      s_.packing_profile(profile_);
      smp.packing_profile = &profile_;
    }
    obs_->sample(smp);
  }

  // Samples that fall inside a jumped-over free flight, from the exact ballistic motion.
  void emit_ballistic(double t0, double t1, double sum_v2, double sum_z, double sum_v,
                      double elastic) {
    if (!obs_ || !(p_.sample_interval > 0.0)) return;
    const double n = static_cast<double>(s_.size()), g = s_.gravity();
    std::vector<double> zs, vs;
    while (next_sample_ <= t1) {
      const double tau = next_sample_ - t0;
      const double v2 = sum_v2 - 2.0 * g * tau * sum_v + n * g * g * tau * tau;
      const double sz = sum_z + tau * sum_v - 0.5 * n * g * tau * tau;
      const double sv = sum_v - n * g * tau;
      const Energy e = energy(v2, sz, elastic);
      Sample smp{next_sample_, e.total(), e.kinetic, e.gravitational, e.elastic, sz / n, sv / n, 0};
      smp.collisions_pp = r_.collisions_pp;
      smp.collisions_pw = r_.collisions_pw;
      if (p_.trajectories) {
        zs = s_.z();
        vs = s_.v();
        for (std::size_t i = 0; i < zs.size(); ++i) {
          zs[i] += vs[i] * tau - 0.5 * g * tau * tau;
          vs[i] -= g * tau;
        }
        smp.z = &zs;
        smp.v = &vs;
      }
      obs_->sample(smp);
      next_sample_ += p_.sample_interval;
    }
  }

  void tap() {
    const double dt = p_.dt;
    const double n = static_cast<double>(s_.size());
    const double t_end = tap_.end_time();
    const double base_rest = base_at(t_end + dt).position;
    r_.v_peak = tap_.peak_velocity();
    r_.e0 = 0.5 * s_.total_mass() * r_.v_peak * r_.v_peak;
    const double threshold = p_.rest_threshold * r_.e0;
    const std::int64_t max_step = static_cast<std::int64_t>(std::ceil(p_.max_time / dt));

    BaseState base0 = base_at(0.0);
    if (tap_.initial_bed_velocity() != 0.0) {
      // A prescribed launch: the bed leaves the base with v0 at t = 0, so the base contact it rests
      // in carries no dashpot force at that instant (as if the base moved with it).
      s_.set_velocities(tap_.initial_bed_velocity());
      base0.velocity = tap_.initial_bed_velocity();
    }
    ContactSweep c = s_.compute_forces(base0);
    double sum_v2 = 0.0, sum_z = 0.0, sum_v = 0.0;
    s_.sums(sum_v2, sum_z, sum_v);
    Energy e = energy(sum_v2, sum_z, c.elastic_energy);
    next_sample_ = 0.0;
    if (p_.sample_interval > 0.0) {
      emit(0.0, e, sum_z, sum_v, c.active);
      next_sample_ = p_.sample_interval;
    }
    bool base_contact = c.base_contact, armed = false, launched = false;
    bool rest_moves = false;
    if constexpr (requires(const Scene& x) { x.rest_state_moves(); })
      rest_moves = s_.rest_state_moves();
    core::SettledRest settled(threshold, p_.settle_kinetic_fraction, p_.settle_window);
    std::int64_t step_index = 0;
    auto last_report = clock::now();
    std::int64_t since_clock = 0;
    double t = 0.0;

    while (step_index < max_step) {
      if constexpr (Scene::supports_free_flight) {
        if (p_.skip_free_flight && c.active == 0) {
          // With no contact active, every particle flies ballistically. After the tap the base
          // rests at base_rest; during it, no particle can touch the base while it stays above the
          // base's highest point, and the jump is re-checked at the end of the tap.
          const bool tapping = t < t_end;
          double tau = s_.time_to_next_contact(tapping ? tap_.max_position() : base_rest);
          if (tapping) tau = std::min(tau, t_end - t);
          // Land one step before the grid point at which plain stepping would first see the
          // contact; stepping resumes there as a plain stepper would, up to round-off
          // (velocity-Verlet is exact under gravity alone, in exact arithmetic).
          std::int64_t jump =
              std::isfinite(tau) ? static_cast<std::int64_t>(std::floor(tau / dt)) - 1 : max_step;
          jump = std::min(jump, max_step - step_index);
          if (jump >= 2) {
            const double t1 = static_cast<double>(step_index + jump) * dt;
            emit_ballistic(t, t1, sum_v2, sum_z, sum_v, c.elastic_energy);
            s_.advance_ballistic(t1 - t);
            step_index += jump;
            t = t1;
            s_.sums(sum_v2, sum_z, sum_v);
            ++r_.skips;
            continue;
          }
        }
      }
      ++step_index;
      t = static_cast<double>(step_index) * dt;
      c = step(base_at(t), sum_v2, sum_z, sum_v);
      ++r_.steps_taken;
      r_.contact_steps += c.active > 0;
      r_.collisions_pp += c.new_pair;
      r_.collisions_pw += c.new_wall;
      e = energy(sum_v2, sum_z, c.elastic_energy);
      const double et = e.total();
      check(c, et, t, "the tap");
      if (base_contact && !c.base_contact && (t <= t_end || !launched)) {
        // The bed leaves the base: its centre-of-mass velocity is the launch speed (the last
        // separation within the tap counts; after the tap, the first one).
        r_.launch_velocity = sum_v / n;
        r_.launch_time = t;
        launched = true;
      }
      base_contact = c.base_contact;
      if (et > r_.e_max) {
        r_.e_max = et;
        r_.t_e_max = t;
      }
      if (et > threshold) armed = true;
      const bool want_sample = p_.sample_interval > 0.0 && t >= next_sample_;
      if (want_sample) {
        emit(t, e, sum_z, sum_v, c.active);
        while (next_sample_ <= t) next_sample_ += p_.sample_interval;
      }
      if (rest_moves) {
        // A random packing comes to rest in another packing than the one it started from (its
        // potential energy differs by more than the threshold): core/rest.hpp.
        if (settled.update(t, et, 0.5 * s_.mass() * sum_v2, armed, t >= t_end)) {
          r_.final_rest_energy = settled.final_energy();
          r_.tau_r = settled.tau_r();
          r_.at_rest = true;
          break;
        }
      } else if (armed && et <= threshold) {
        r_.at_rest = true;
        r_.tau_r = t;
        break;
      }
      if (obs_ && ++since_clock >= 4096) {
        since_clock = 0;
        const auto now = clock::now();
        if (now - last_report > std::chrono::milliseconds(250)) {
          last_report = now;
          obs_->progress(t, et / r_.e0, p_.rest_threshold);
        }
      }
    }
    r_.final_time = t;
    r_.steps_plain = step_index;
    r_.final_z = s_.z();
    r_.final_v = s_.v();
  }

  Scene& s_;
  const Waveform& tap_;
  Protocol p_;
  Observer* obs_;
  TapResult r_;
  double rest_sum_z_ = 0.0;
  double next_sample_ = 0.0;
  std::vector<double> profile_;
};

template <class Scene>
TapResult run_tap(Scene& scene, const Waveform& tap, const Protocol& p, Observer* obs = nullptr) {
  return TapRun<Scene>(scene, tap, p, obs).run();
}

}  // namespace tapdecay::dem
