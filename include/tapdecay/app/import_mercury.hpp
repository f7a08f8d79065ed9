// `tapdecay import mercury`: a MercuryDPM run (its .data time steps and its .ene energies) read
// into an ImportedRun (app/import.hpp). docs/import.md lists which of MercuryDPM's columns map to
// what and how its axes become this engine's.
#pragma once

#include <filesystem>
#include <optional>

#include "tapdecay/app/import.hpp"
#include "tapdecay/core/case.hpp"

namespace tapdecay::app {

struct MercuryOptions {
  // MercuryDPM's time of the tap's start (its rest state, frame 0); default: the first time step's.
  // Earlier time steps (the relaxation) are left out.
  std::optional<double> tap_start;
  // MercuryDPM's height of the base at rest (z in 3D, y in 2D); default: the domain's zmin (ymin).
  std::optional<double> base;
};

// Reads PREFIX.data (every time step in one file) or PREFIX.data.N (one file per time step, N
// numbered or zero-padded) and PREFIX.ene for the case `c` (its scene, density and tap: what the
// files do not carry). Throws InputError naming the file and line of anything malformed: a
// truncated time step, a wrong particle count N, a value that is not a finite number, a missing
// file, a particle count other than the case's scene.n_particles.
ImportedRun read_mercury(const core::Case& c, const std::filesystem::path& prefix,
                         const MercuryOptions& options = {});

}  // namespace tapdecay::app
