// The energy drift after the tap and the number of landings, from a continuum run's series: the
// eps = 1 checks of both collisional kernels (test_collisional.cpp,
// test_eulerian_collisional_protocol.cpp) measure conservation the same way.
#pragma once

#include <algorithm>
#include <cmath>

#include "tapdecay/bsr/run.hpp"

namespace tapdecay::bsr::test {

struct EnergyDrift {
  double drift = 0.0;  // max |E(t) - E(t_tap)| over t > t_tap (J)
  int landings = 0;    // the centre of mass turning from falling to rising
};

inline EnergyDrift energy_drift_after(const BsrResult& r, double t_tap) {
  EnergyDrift d;
  double e_ref = NAN, v_last = 0.0;
  for (const BsrSample& x : r.series) {
    if (x.time <= t_tap) continue;
    if (std::isnan(e_ref)) e_ref = x.energy;
    d.drift = std::max(d.drift, std::abs(x.energy - e_ref));
    if (v_last < 0.0 && x.v_cm > 0.0) ++d.landings;
    v_last = x.v_cm;
  }
  return d;
}

}  // namespace tapdecay::bsr::test
