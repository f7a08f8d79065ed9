// A run of another DEM code (LAMMPS, MercuryDPM) brought into a run file of this project
// (docs/import.md): a reader fills an ImportedRun from the other code's files; write_imported_run()
// does the rest with this engine's own pieces: each frame is loaded into the case's DEM scene and
// its E(t) comes from the engine's energy and sample code (dem/engine.hpp), tau_r, E_max and the
// launch from the tap protocol (core/protocol.hpp, core/rest.hpp) run over the frames, and the file
// from the run file's writer (app/run.hpp), so that `tapdecay cg`, the fits and postprocess/ read
// it as an engine run.
//
// Adding a reader: a function that reads the other code's files into an ImportedRun (names the
// file and line of anything malformed, InputError), then calls write_imported_run();
// import_mercury.hpp is the model. Its subcommand goes under `tapdecay import` (src/cli/main.cpp,
// add_import()).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tapdecay/app/record.hpp"

namespace tapdecay::app {

// The source's own energy components at a frame (J), where it writes them.
struct ImportedEnergy {
  double kinetic = 0.0, rotational = 0.0, gravitational = 0.0, elastic = 0.0;
  double total() const { return kinetic + rotational + gravitational + elastic; }
};

// One instant of the imported run, per particle in one fixed order, in this engine's coordinates
// (z up against gravity; the base's rest position at z = 0; slot2d and box3d: x in [0, L1] and
// y in [0, L2], y = d/2 in the slot) and SI units (m, m/s, rad/s).
struct ImportedFrame {
  double time = 0.0;  // s since the tap's start
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz;
  std::optional<ImportedEnergy> energy;  // a cross-check of E(t) where present
};

struct ImportedRun {
  // The resolved case (TOML, as a run file's `case` attribute): the scene and settings the
  // source's run was made with, which its files do not all carry.
  std::string case_text;
  std::string source;                // "lammps", "mercury"
  std::vector<std::string> files;    // the files read, for the run file's attributes
  std::vector<double> radius, mass;  // per particle, m and kg
  // Frame 0: the relaxed rest state at the tap's start (t = 0), the zero of E(t).
  std::vector<ImportedFrame> frames;
};

struct ImportOptions {
  // The largest |E(t) - E_source(t)| allowed where the source gives its energies, in E0; beyond
  // it the import is refused (a unit, axis or mass that does not match the case).
  double energy_tolerance = 1e-3;
  // Radius and mass per particle against the case's d/2 and sphere mass: relative.
  double size_tolerance = 1e-6;
  // Motion the case's scene cannot hold (column1d: lateral velocity and rotation; a scene without
  // friction: rotation): the largest |v| or r |omega| allowed, in v_peak.
  double motion_tolerance = 1e-6;
};

// Writes the run file `file` atomically (nothing is left behind on failure) and returns its
// record. The file is an engine run's (docs/output.md) with every frame in /series and
// /trajectories, and the root attributes imported_from, imported_files and the energy check's.
// Throws InputError for a run that does not fit its case (particle count, radius, mass, times,
// values that are not finite, motion the scene cannot hold, energies beyond the tolerance).
RunRecord write_imported_run(const ImportedRun& run, const std::filesystem::path& file,
                             const ImportOptions& options = {});

}  // namespace tapdecay::app
