// The continuum engine's case keys (bsr.*; scene.engine = "bsr"). The contact keys give its
// kernels' defaults (docs/bsr.md).
#pragma once

#include <vector>

#include "tapdecay/core/case.hpp"

namespace tapdecay::bsr {

std::vector<core::KeySpec> case_keys();

}  // namespace tapdecay::bsr
