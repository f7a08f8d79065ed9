// The bridge's case keys (coarse_grain.*): coarse-grained profiles of a DEM run, stored as
// /coarse_grain in its run file; `tapdecay cg` reads the same keys (docs/bridge.md).
#pragma once

#include <vector>

#include "tapdecay/core/case.hpp"

namespace tapdecay::bridge {

std::vector<core::KeySpec> case_keys();

}  // namespace tapdecay::bridge
