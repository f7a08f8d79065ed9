// The tap: the motion of the base, shared by the DEM and the continuum engines (docs/model.md).
// The waveforms form a registry by name: a new waveform is a class (a new file) plus one line in
// the built-in table of src/core/tap.cpp, or a register_waveform() call at run time (a test, a
// plug-in). tap.waveform takes its choices from waveform_names().
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace tapdecay::core {

class Waveform {
 public:
  virtual ~Waveform() = default;
  virtual double position(double t) const = 0;      // z_b(t), m
  virtual double velocity(double t) const = 0;      // dz_b/dt, m/s
  virtual double acceleration(double t) const = 0;  // d^2 z_b/dt^2 inside the tap, m/s^2
  virtual double end_time() const = 0;       // the base rests at position(end_time()) after it
  virtual double peak_velocity() const = 0;  // v_peak, defines E0 = 1/2 M v_peak^2
  virtual double max_position() const = 0;   // highest z_b during the tap (free-flight bound)
  // Highest d^2 z_b/dt^2 over [t0, t1], t0 <= t1 (the free-flight jump of dem/engine.hpp proves
  // with it that the moving base cannot meet the bed); +inf: unknown, no jump below
  // max_position() during the tap.
  virtual double highest_acceleration(double t0, double t1) const {
    (void)t0, (void)t1;
    return std::numeric_limits<double>::infinity();
  }
  // Velocity every particle starts with at t = 0 (0 unless the waveform is a prescribed launch).
  virtual double initial_bed_velocity() const { return 0.0; }
};

// A base motion of angular frequency omega = 2 pi f and amplitude A during `cycles` periods
// (end_time() = cycles / f), at rest at z_b = 0 outside: what HalfSine and RaisedCosine share.
class HarmonicTap : public Waveform {
 public:
  double end_time() const final;
  double max_position() const final { return amplitude_; }
  // Both waveforms' d^2 z_b/dt^2 (-A w^2 sin, A w^2 cos / 2) has no interior maximum in the tap:
  // the highest of [t0, t1] is at an end (0 outside the tap).
  double highest_acceleration(double t0, double t1) const final;

 protected:
  HarmonicTap(double frequency, double amplitude, double cycles);
  bool outside(double t) const { return t < 0.0 || t > end_time(); }

  double omega_, amplitude_, cycles_;
};

// z_b = A sin(2 pi f t) for 0 <= t <= 1/(2f), then 0: the base starts already moving at
// v_peak = 2 pi f A, so a bed at rest is struck, not lifted (the paper's tap).
class HalfSine final : public HarmonicTap {
 public:
  HalfSine(double frequency, double amplitude);
  double position(double t) const override;
  double velocity(double t) const override;
  double acceleration(double t) const override;
  double peak_velocity() const override;
};

// z_b = A (1 - cos(2 pi f t))/2 for 0 <= t <= 1/f: starts and ends at rest; v_peak = pi f A.
class RaisedCosine final : public HarmonicTap {
 public:
  RaisedCosine(double frequency, double amplitude);
  double position(double t) const override;
  double velocity(double t) const override;
  double acceleration(double t) const override;
  double peak_velocity() const override;
};

// The base stays still; every particle starts with v_peak = 2 pi f A: the theory's assumption (Sec.
// III).
class LaunchVelocity final : public Waveform {
 public:
  LaunchVelocity(double frequency, double amplitude);
  double position(double) const override { return 0.0; }
  double velocity(double) const override { return 0.0; }
  double acceleration(double) const override { return 0.0; }
  double end_time() const override { return 0.0; }
  double peak_velocity() const override { return v_peak_; }
  double max_position() const override { return 0.0; }
  double initial_bed_velocity() const override { return v_peak_; }

 private:
  double v_peak_;
};

// Builds a waveform of tap frequency f [Hz] and amplitude A [m].
using WaveformFactory =
    std::function<std::unique_ptr<Waveform>(double frequency, double amplitude)>;

// Adds a waveform under a new name (doc: one line for tapdecay schema). Throws
// std::invalid_argument for an empty or already registered name or an empty factory. Thread-safe.
void register_waveform(std::string name, WaveformFactory factory, std::string doc);

// The registered names, in registration order (the built-ins first: half_sine, raised_cosine,
// launch_velocity).
std::vector<std::string> waveform_names();

// The doc line a waveform was registered with; throws std::invalid_argument for an unknown name.
std::string waveform_doc(std::string_view name);

// The waveform registered as name; throws std::invalid_argument naming the registered choices.
std::unique_ptr<Waveform> make_waveform(std::string_view name, double frequency, double amplitude);

}  // namespace tapdecay::core
