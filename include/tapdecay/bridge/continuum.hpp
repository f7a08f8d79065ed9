// A continuum (BSR, Eulerian) run started from a coarse-grained DEM state: the cell averages rho_k,
// j_k of a /coarse_grain snapshot are the Eulerian column's state (bsr/eulerian.hpp: cells [k dz,
// (k+1) dz] on [0, H]) at the snapshot's time t0; the column is then integrated by CVODE with the
// same base motion, and compared with the DEM at every later snapshot: centre of mass, kinetic
// energy and the L1 distance of the density profiles. Uses the solver's public interface only;
// docs/bridge.md.
#pragma once

#include <string>
#include <vector>

#include "tapdecay/bridge/record.hpp"
#include "tapdecay/bsr/eulerian.hpp"
#include "tapdecay/bsr/kernel.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bridge {

struct ContinuumStart {
  std::string kernel = "density_aware";  // a name of the BSR kernel registry (docs/bsr.md)
  double start_time = 0.0;               // s: the run starts at the first snapshot at or after it
  double end_time = 0.0;  // s: compare up to the last snapshot at or before it; 0: the last
  bsr::Reconstruction reconstruction = bsr::Reconstruction::first_order;
  double rtol = 1e-6;
  // The continuum grid is this many times as high as the CG grid (the same cells, more above):
  // the CG grid ends at the DEM's highest reach, and the continuum's mass, spread by the scheme's
  // numerical diffusion, would otherwise leave through the open top.
  double height_factor = 2.0;
};

// The two descriptions at the DEM's snapshot times from t0 on.
struct ContinuumComparison {
  std::string kernel;
  double start_time = 0.0;
  std::vector<double> time;
  std::vector<double> dem_z_cm, bsr_z_cm;        // m: mean particle centre; sum rho z dz / M
  std::vector<double> dem_kinetic, bsr_kinetic;  // J: sum m v^2/2; the cells' sum q u dz/2
  std::vector<double> bsr_mass;                  // kg: sum rho dz (mass leaves through the top)
  std::vector<double> density_l1;                // sum |rho_bsr - rho_cg| dz / (N m)
  std::vector<double> z_edges;  // the continuum cells: the CG cells, extended upwards (m)
  std::vector<std::vector<double>> bsr_density;   // per time and continuum cell (kg/m)
  std::vector<std::vector<double>> bsr_velocity;  // m/s, the solver's vacuum-safe u
  long cvode_steps = 0;
};

// Runs the continuum from the snapshot of `dem` (its fields, cells and base positions) and
// compares. Requires the profiles of a mirror_base CG whose cells start at z = 0 (the default for
// the paper's waveforms, whose base never goes below 0). Throws InputError otherwise.
ContinuumComparison continue_with_bsr(const CgSeries& dem, const bsr::Material& material,
                                      double gravity, const core::Waveform& tap,
                                      const ContinuumStart& start);

// The material of a case ([particles], [contact]), as the continuum engine reads it.
bsr::Material case_material(const core::Case& c);

// Writes /continuum (docs/output.md) under `where`.
void write_continuum(io::Location& where, const ContinuumComparison& c);

}  // namespace tapdecay::bridge
