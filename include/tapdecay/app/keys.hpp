// The case schema assembled: which module's key table stands where. Every program that loads a
// case calls register_case_keys() first (the CLI in main(), the tests through
// tests/case_keys.cpp, the benches in main()).
#pragma once

#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"

namespace tapdecay::app {

// The engines run_case() dispatches to (the choices of scene.engine).
std::vector<std::string> engine_names();
// scene.type (the DEM's scene registry) and scene.engine: which system, which engine.
std::vector<core::KeySpec> selection_keys();
// output.*: where and what a run writes.
std::vector<core::KeySpec> output_keys();

// Every module's table, in the order the keys are documented and written (Case::to_toml(), the
// `case` attribute of every run file): a table's place here is part of the output format.
std::vector<std::vector<core::KeySpec>> case_key_tables();
// Registers case_key_tables() once; later calls do nothing.
void register_case_keys();

}  // namespace tapdecay::app
