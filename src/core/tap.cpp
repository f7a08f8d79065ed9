#include "tapdecay/core/tap.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace tapdecay::core {

HalfSine::HalfSine(double frequency, double amplitude)
    : omega_(2.0 * std::numbers::pi * frequency), amplitude_(amplitude) {}
double HalfSine::end_time() const {
  return std::numbers::pi / omega_;
}
double HalfSine::position(double t) const {
  return (t < 0.0 || t > end_time()) ? 0.0 : amplitude_ * std::sin(omega_ * t);
}
double HalfSine::velocity(double t) const {
  return (t < 0.0 || t > end_time()) ? 0.0 : amplitude_ * omega_ * std::cos(omega_ * t);
}
double HalfSine::acceleration(double t) const {
  return (t < 0.0 || t > end_time()) ? 0.0 : -amplitude_ * omega_ * omega_ * std::sin(omega_ * t);
}
double HalfSine::peak_velocity() const {
  return amplitude_ * omega_;
}

RaisedCosine::RaisedCosine(double frequency, double amplitude)
    : omega_(2.0 * std::numbers::pi * frequency), amplitude_(amplitude) {}
double RaisedCosine::end_time() const {
  return 2.0 * std::numbers::pi / omega_;
}
double RaisedCosine::position(double t) const {
  return (t < 0.0 || t > end_time()) ? 0.0 : 0.5 * amplitude_ * (1.0 - std::cos(omega_ * t));
}
double RaisedCosine::velocity(double t) const {
  return (t < 0.0 || t > end_time()) ? 0.0 : 0.5 * amplitude_ * omega_ * std::sin(omega_ * t);
}
double RaisedCosine::acceleration(double t) const {
  return (t < 0.0 || t > end_time()) ? 0.0
                                     : 0.5 * amplitude_ * omega_ * omega_ * std::cos(omega_ * t);
}
double RaisedCosine::peak_velocity() const {
  return 0.5 * amplitude_ * omega_;
}

LaunchVelocity::LaunchVelocity(double frequency, double amplitude)
    : v_peak_(2.0 * std::numbers::pi * frequency * amplitude) {}

std::unique_ptr<Waveform> make_waveform(std::string_view name, double frequency, double amplitude) {
  if (name == "half_sine") return std::make_unique<HalfSine>(frequency, amplitude);
  if (name == "raised_cosine") return std::make_unique<RaisedCosine>(frequency, amplitude);
  if (name == "launch_velocity") return std::make_unique<LaunchVelocity>(frequency, amplitude);
  throw std::invalid_argument("tap.waveform: unknown waveform '" + std::string(name) + "'");
}

std::vector<std::string> waveform_names() {
  return {"half_sine", "raised_cosine", "launch_velocity"};
}

}  // namespace tapdecay::core
