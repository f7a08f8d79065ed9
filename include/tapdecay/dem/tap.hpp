// The tap waveforms live in core (shared with the continuum engine); the DEM uses them by these
// names.
#pragma once

#include "tapdecay/core/tap.hpp"

namespace tapdecay::dem {
using core::HalfSine;
using core::LaunchVelocity;
using core::make_waveform;
using core::RaisedCosine;
using core::Waveform;
}  // namespace tapdecay::dem
