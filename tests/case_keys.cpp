// Registers every module's case keys before main(), as the CLI's main() does; linked into every
// test that loads a case (tests/CMakeLists.txt). An object file, so the linker keeps it.
#include "tapdecay/app/keys.hpp"

namespace {
[[maybe_unused]] const bool registered = (tapdecay::app::register_case_keys(), true);
}  // namespace
