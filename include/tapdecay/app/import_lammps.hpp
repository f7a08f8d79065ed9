// `tapdecay import lammps`: the output of a deck written by `tapdecay export lammps`
// (app/export_lammps.hpp, docs/lammps.md) read into an ImportedRun (app/import.hpp), which
// write_imported_run() turns into a run file with this engine's E(t), tau_r and trajectories.
#pragma once

#include <cstdint>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include "tapdecay/app/import.hpp"
#include "tapdecay/app/record.hpp"

namespace tapdecay::app {

// One frame of a LAMMPS custom dump, by atom id (1..n), in SI units.
struct LammpsFrame {
  std::int64_t step = 0;
  std::vector<double> radius, mass, x, y, z, vx, vy, vz, wx, wy, wz;
};

// Every frame of a custom dump with the columns id, radius, mass, x, y, z, vx, vy, vz and
// optionally omegax, omegay, omegaz (any order; atoms in any order). `name` is the file's name
// in messages. Throws InputError naming the file and line of anything malformed.
std::vector<LammpsFrame> read_lammps_dump(std::istream& in, const std::string& name);

// The export folder's run: case.toml, tap.info and tap.dump; tap.thermo, where present, is checked
// against the dump (its kinetic and rotational energies). Frame 0 is the rest state (the dump's
// first frame); later frames at the same time are dropped. Throws InputError.
ImportedRun read_lammps_run(const std::filesystem::path& outdir);

// read_lammps_run() then write_imported_run() into `file`.
RunRecord import_lammps(const std::filesystem::path& outdir, const std::filesystem::path& file);

}  // namespace tapdecay::app
