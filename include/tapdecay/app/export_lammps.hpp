// A case as a LAMMPS run (docs/lammps.md): the input deck, the data file of the bed as this
// engine builds it, the resolved case and a README, written by `tapdecay export lammps`; the
// deck's dump and thermo files are what `tapdecay import lammps` (app/import_lammps.hpp) reads.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"

namespace tapdecay::app {

// The files of an export, by name, in OUTDIR; and those the deck makes LAMMPS write there.
inline constexpr const char* kLammpsDeck = "in.tapdecay";
inline constexpr const char* kLammpsData = "data.tapdecay";
inline constexpr const char* kLammpsCase = "case.toml";
inline constexpr const char* kLammpsReadme = "README.txt";
inline constexpr const char* kLammpsDump = "tap.dump";
inline constexpr const char* kLammpsThermo = "tap.thermo";
inline constexpr const char* kLammpsInfo = "tap.info";

// What LAMMPS is told for one contact type: Eq. 3, 4 from the type's reduced mass (k_n in N/m,
// zeta_n in kg/s for `damping velocity`), the tangential spring k_t = 2/7 k_n and its dashpot as a
// multiple of zeta_n (1: zeta_t = zeta_n), and Coulomb's mu; history false: no tangential force.
struct LammpsContact {
  double k_n = 0.0, zeta_n = 0.0, k_t = 0.0, x_gamma_t = 1.0, mu = 0.0;
  bool history = false;
};

struct LammpsExport {
  std::string deck, data, case_text, readme;
  // The pieces the deck was written from (for tests and the README).
  LammpsContact pair, base, side;
  int n_particles = 0;
  std::int64_t sample_every = 0;  // steps between dump frames
};

// Builds the export of a case (its sweep section dropped, as `tapdecay run` does). Throws
// InputError naming each key LAMMPS cannot express the same way (docs/lammps.md).
LammpsExport export_lammps(const core::Case& c);

// Writes the export's four files into outdir, each atomically, all built before any is written:
// nothing is written when the case is refused.
void write_lammps_export(const LammpsExport& e, const std::filesystem::path& outdir);

}  // namespace tapdecay::app
