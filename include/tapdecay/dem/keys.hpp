// The DEM's case keys. Two tables, because the protocol's keys stand between them in every
// resolved case (app::register_case_keys() assembles the order).
#pragma once

#include <vector>

#include "tapdecay/core/case.hpp"

namespace tapdecay::dem {

// scene.* (the system's size), particles.*, contact.*.
std::vector<core::KeySpec> scene_keys();
// integrator.*, walls.*, packing.*, neighbour.*, parallel.*.
std::vector<core::KeySpec> integrator_keys();

}  // namespace tapdecay::dem
