#include "tapdecay/core/tap.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace tapdecay::core {

HarmonicTap::HarmonicTap(double frequency, double amplitude, double cycles)
    : omega_(2.0 * std::numbers::pi * frequency), amplitude_(amplitude), cycles_(cycles) {}
double HarmonicTap::end_time() const {
  return cycles_ * 2.0 * std::numbers::pi / omega_;
}

double HarmonicTap::highest_acceleration(double t0, double t1) const {
  const double end = end_time();
  const double a =
      std::max(acceleration(std::clamp(t0, 0.0, end)), acceleration(std::clamp(t1, 0.0, end)));
  return outside(t0) || outside(t1) ? std::max(a, 0.0) : a;
}

HalfSine::HalfSine(double frequency, double amplitude) : HarmonicTap(frequency, amplitude, 0.5) {}
double HalfSine::position(double t) const {
  return outside(t) ? 0.0 : amplitude_ * std::sin(omega_ * t);
}
double HalfSine::velocity(double t) const {
  return outside(t) ? 0.0 : amplitude_ * omega_ * std::cos(omega_ * t);
}
double HalfSine::acceleration(double t) const {
  return outside(t) ? 0.0 : -amplitude_ * omega_ * omega_ * std::sin(omega_ * t);
}
double HalfSine::peak_velocity() const {
  return amplitude_ * omega_;
}

RaisedCosine::RaisedCosine(double frequency, double amplitude)
    : HarmonicTap(frequency, amplitude, 1.0) {}
double RaisedCosine::position(double t) const {
  return outside(t) ? 0.0 : 0.5 * amplitude_ * (1.0 - std::cos(omega_ * t));
}
double RaisedCosine::velocity(double t) const {
  return outside(t) ? 0.0 : 0.5 * amplitude_ * omega_ * std::sin(omega_ * t);
}
double RaisedCosine::acceleration(double t) const {
  return outside(t) ? 0.0 : 0.5 * amplitude_ * omega_ * omega_ * std::cos(omega_ * t);
}
double RaisedCosine::peak_velocity() const {
  return 0.5 * amplitude_ * omega_;
}

LaunchVelocity::LaunchVelocity(double frequency, double amplitude)
    : v_peak_(2.0 * std::numbers::pi * frequency * amplitude) {}

namespace {

struct Entry {
  std::string name;
  WaveformFactory factory;
  std::string doc;
};

template <class W>
std::unique_ptr<Waveform> make(double frequency, double amplitude) {
  return std::make_unique<W>(frequency, amplitude);
}

// The registry, the built-ins first (one line per waveform); guarded by registry_mutex().
std::vector<Entry>& registry() {
  static std::vector<Entry> entries{
      {"half_sine", make<HalfSine>, "z_b = A sin(2 pi f t) for t <= 1/(2f), v_peak = 2 pi f A"},
      {"raised_cosine", make<RaisedCosine>,
       "z_b = A (1 - cos(2 pi f t))/2 for t <= 1/f, v_peak = pi f A"},
      {"launch_velocity", make<LaunchVelocity>,
       "the base stays still, every particle starts at v_peak = 2 pi f A"},
  };
  return entries;
}

std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}

const Entry* find(std::string_view name) {
  for (const auto& e : registry())
    if (e.name == name) return &e;
  return nullptr;
}

std::string unknown(std::string_view name) {
  std::string choices;
  for (const auto& e : registry()) choices += (choices.empty() ? "" : ", ") + e.name;
  return "tap.waveform: unknown waveform '" + std::string(name) + "' (registered: " + choices + ")";
}

}  // namespace

void register_waveform(std::string name, WaveformFactory factory, std::string doc) {
  if (name.empty()) throw std::invalid_argument("register_waveform: empty name");
  if (!factory) throw std::invalid_argument("register_waveform: no factory for '" + name + "'");
  const std::lock_guard lock(registry_mutex());
  if (find(name)) throw std::invalid_argument("register_waveform: '" + name + "' is registered");
  registry().push_back({std::move(name), std::move(factory), std::move(doc)});
}

std::vector<std::string> waveform_names() {
  const std::lock_guard lock(registry_mutex());
  std::vector<std::string> names;
  for (const auto& e : registry()) names.push_back(e.name);
  return names;
}

std::string waveform_doc(std::string_view name) {
  const std::lock_guard lock(registry_mutex());
  const Entry* e = find(name);
  if (!e) throw std::invalid_argument(unknown(name));
  return e->doc;
}

std::unique_ptr<Waveform> make_waveform(std::string_view name, double frequency, double amplitude) {
  WaveformFactory factory;
  {
    const std::lock_guard lock(registry_mutex());
    const Entry* e = find(name);
    if (!e) throw std::invalid_argument(unknown(name));
    factory = e->factory;
  }
  return factory(frequency, amplitude);
}

}  // namespace tapdecay::core
