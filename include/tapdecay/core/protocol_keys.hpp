// The case keys of the tap protocol, which drives every engine: the tap (tap.*) and the
// relaxation and rest criteria (protocol.*).
#pragma once

#include <vector>

#include "tapdecay/core/case.hpp"

namespace tapdecay::core {

std::vector<KeySpec> protocol_keys();

}  // namespace tapdecay::core
