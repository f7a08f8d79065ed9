// Rest of a bed whose rest state moves with the tap (random packings, the Eulerian continuum
// grid): tau_r is the first time E(t) came within the threshold of the energy of the state it
// finally settles in, known once the kinetic energy has stayed below kinetic_fraction x threshold
// for `window` seconds (docs/model.md, "Rest in a random packing"). Shared by the DEM loop
// (dem/engine.hpp) and the continuum protocol (src/bsr/run.cpp).
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "tapdecay/core/snapshot.hpp"

namespace tapdecay::core {

class SettledRest {
 public:
  // threshold: the rest threshold in J (rest_threshold x E0).
  SettledRest(double threshold, double kinetic_fraction, double window)
      : threshold_(threshold), kinetic_limit_(kinetic_fraction * threshold), window_(window) {}

  // One step at time t: E(t) relative to the old rest state and the kinetic energy (J). armed:
  // E has exceeded the threshold; after_tap: t is past the tap. Lows count only after the tap:
  // during the first contact steps E rises through the threshold, and such a low is within the
  // threshold of a settled state above the old rest state (tau_r would be one step). Returns true
  // once the bed has settled; tau_r() and final_energy() are then set.
  bool update(double t, double energy, double kinetic, bool armed, bool after_tap) {
    if (armed && after_tap && energy < low_energy_) {
      lows_.emplace_back(t, energy);
      low_energy_ = energy;
    }
    if (!(armed && kinetic <= kinetic_limit_)) {
      quiet_since_ = -1.0;
      return false;
    }
    if (!(quiet_since_ >= 0.0)) quiet_since_ = t;
    if (t - quiet_since_ < window_) return false;
    final_energy_ = energy;
    for (const auto& [tl, el] : lows_)
      if (el <= energy + threshold_) {
        tau_r_ = tl;
        break;
      }
    return true;
  }
  double tau_r() const { return tau_r_; }
  double final_energy() const { return final_energy_; }

  // For a checkpoint (core/snapshot.hpp): the lows and the quiet window so far.
  void save(Snapshot& s, const std::string& prefix) const {
    std::vector<double> t, e;
    for (const auto& [tl, el] : lows_) t.push_back(tl), e.push_back(el);
    s.put(prefix + "lows_time", t);
    s.put(prefix + "lows_energy", e);
    s.put(prefix + "low_energy", low_energy_);
    s.put(prefix + "quiet_since", quiet_since_);
    s.put(prefix + "tau_r", tau_r_);
    s.put(prefix + "final_energy", final_energy_);
  }
  void restore(const Snapshot& s, const std::string& prefix) {
    std::vector<double> t, e;
    s.get(prefix + "lows_time", t);
    s.get(prefix + "lows_energy", e);
    lows_.clear();
    for (std::size_t k = 0; k < t.size() && k < e.size(); ++k) lows_.emplace_back(t[k], e[k]);
    s.get(prefix + "low_energy", low_energy_);
    s.get(prefix + "quiet_since", quiet_since_);
    s.get(prefix + "tau_r", tau_r_);
    s.get(prefix + "final_energy", final_energy_);
  }

 private:
  double threshold_, kinetic_limit_, window_;
  std::vector<std::pair<double, double>> lows_;  // (t, E) at each new low of E after the tap
  double low_energy_ = std::numeric_limits<double>::infinity(), quiet_since_ = -1.0;
  double tau_r_ = std::numeric_limits<double>::quiet_NaN(), final_energy_ = 0.0;
};

}  // namespace tapdecay::core
