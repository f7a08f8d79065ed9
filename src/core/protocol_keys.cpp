// The tap protocol's case keys, one line each (docs/cases.md is generated from them).
#include "tapdecay/core/protocol_keys.hpp"

#include "tapdecay/core/tap.hpp"

namespace tapdecay::core {

std::vector<KeySpec> protocol_keys() {
  return {
      choice_key(
          "tap.waveform", "half_sine", waveform_names,
          "Base motion: half_sine z_b = A sin(2 pi f t) for t <= 1/(2f); raised_cosine z_b = "
          "A (1 - cos(2 pi f t))/2 for t <= 1/f; launch_velocity: the base stays still and every "
          "particle starts with v_peak (the theory's assumption)."),
      real_key("tap.frequency", 30.0, 1e-3, 1e5, false, false, "Hz",
               "f, tap frequency (a tap lasts 1/(2f) or 1/f: at most 1000 s)."),
      real_key("tap.amplitude_over_d", 2.0, 1e-6, 1000.0, false, false, "",
               "A/d, tap amplitude in particle diameters (from 1e-6, far below any launch, "
               "to 1000)."),
      real_key("tap.amplitude_relative_shift", 0.0, -1e-2, 1e-2, false, false, "",
               "A is multiplied by (1 + this); sweeps set it per ensemble member."),

      choice_key("protocol.initial", "equilibrium", {"equilibrium", "touching"},
                 "Start of the relaxation: the static equilibrium of the column under gravity, or "
                 "touching spheres at zero overlap that settle dynamically."),
      real_key("protocol.relax_max_time", 2.0, 0.0, 1e4, false, false, "s",
               "Longest relaxation under gravity before the tap."),
      real_key("protocol.relax_kinetic_tol", 1e-16, 0.0, 1.0, true, false, "",
               "Relaxation ends when the kinetic energy is below this fraction of N m g d."),
      real_key("protocol.rest_threshold", 1e-5, 1e-15, 1.0, false, true, "",
               "E_r/E0: tau_r is the first time E(t) <= this times E0."),
      real_key("protocol.max_time", 1000.0, 1e-6, 1e7, false, false, "s",
               "Physical time after which a run that has not come to rest stops (status "
               "not_at_rest)."),
  };
}

}  // namespace tapdecay::core
