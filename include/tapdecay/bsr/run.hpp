// The tap protocol for the continuum column, identical to the DEM's (docs/model.md, "Protocol and
// definitions"): a relaxed column of N particle lengths on the base, the tap, E(t) relative to the
// relaxed state including the kernel's and the base's potential energy, E0 = 1/2 M v_peak^2, tau_r,
// E_max, and the energy budget of Eq. 17 (Lagrangian): the power of the non-conservative forces
// integrated by Gauss-Legendre over each CVODE step on the step's interpolant, against E(t) - E(0).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay::bsr {

struct BsrSample {
  double time, energy, kinetic, gravitational, interaction, wall, z_cm, v_cm;
};

struct BsrResult {
  bool at_rest = false;
  double tau_r = std::numeric_limits<double>::quiet_NaN();
  double e0 = 0, e_max = 0, v_peak = 0;
  double launch_velocity = std::numeric_limits<double>::quiet_NaN();
  double relaxed_height = 0;  // top node - bottom node + d/nodes_per_particle, m
  double rest_energy = 0;     // J
  double final_time = 0;
  // Eq. 17 budget along the tap: the work of the non-conservative forces W(t) =
  // integral of P dt and max_t |E(t) - E(0) - W(t)| / E0; NaN where not computed (the mirror
  // base on the Eulerian grid). On the Eulerian grid it holds the fluxes' numerical dissipation.
  double dissipated_work = std::numeric_limits<double>::quiet_NaN();
  double energy_budget_residual = std::numeric_limits<double>::quiet_NaN();
  double mass_lost = 0;  // Eulerian: largest fraction of the mass that left the grid
  // With the settled rule: E of the settled state relative to the relaxed one, J.
  double final_rest_energy = 0;
  CvodeStats relax_stats, tap_stats;
  std::vector<BsrSample> series;
  // With BsrSettings::profiles: at each sample time, the node positions (m, Lagrangian) or the
  // cell densities (kg/m, Eulerian, cell k centred at (k + 1/2) dz above the grid's z = 0, which
  // is at profile_base, m, in the lab: the grid moves, docs/bsr.md).
  std::vector<double> profile_time, profile_base;
  std::vector<std::vector<double>> profiles;
  double cell_width = 0.0;  // m, Eulerian
  // Relaxed and final state: node positions (Lagrangian) or cell densities (Eulerian); final
  // velocities.
  std::vector<double> rest_z, final_z, final_u;
};

BsrResult run_bsr(const BsrSettings& s, const Material& material, const core::Waveform& tap);

}  // namespace tapdecay::bsr
