// The continuum engine's settings (the case keys bsr.*, with the protocol's): docs/bsr.md.
#pragma once

#include <string>
#include <string_view>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/eulerian.hpp"
#include "tapdecay/bsr/kernel.hpp"
#include "tapdecay/bsr/lagrangian.hpp"
#include "tapdecay/core/case.hpp"

namespace tapdecay::bsr {

// The two discretisations of the same equations (docs/bsr.md).
enum class Discretisation { lagrangian, eulerian };
// "lagrangian", "eulerian"; anything else throws std::invalid_argument.
Discretisation parse_discretisation(std::string_view name);
std::string to_string(Discretisation d);

// What E(t) must come back to for the column to be at rest: the relaxed state (the DEM column's
// rule) or the state it settles in after the tap (E(t) within the threshold of the settled energy);
// automatic: relaxed, except settled on the Eulerian grid with the mirror base, where the grid's
// numerical diffusion leaves the column above the relaxed state (docs/bsr.md).
enum class RestReference { automatic, relaxed, settled };

struct BsrSettings {
  std::string kernel = "density_aware";
  Discretisation discretisation = Discretisation::lagrangian;
  KernelOverrides kernel_overrides;
  KernelOverrides wall_overrides;
  int n_particles = 10;
  int nodes_per_particle = 1;  // Lagrangian nodes, or Eulerian cells, per particle length d
  Reconstruction reconstruction = Reconstruction::muscl;  // Eulerian only
  BaseTreatment base = BaseTreatment::wall_kernel;        // lagrangian.hpp
  double grid_height = 0.0;  // m, Eulerian only; 0: column + 1.5 x the apex of a 2 v_peak launch
  double gravity = 9.81;
  CvodeOptions cvode;        // band widths are set from the kernel's support
  double verlet_step = 0.0;  // s, cvode.method = verlet; 0: t_c/50
  // The collisional law's kinks as CVODE root events (docs/bsr.md, "how fast": measured, they do
  // not pay; not a case key, so that run files and case hashes stay as they were: the work-
  // precision bench's --contact-events and the tests set it).
  bool contact_events = false;
  double relax_time = 0.05;          // s, relaxation under gravity with extra damping
  double relax_damping = 0.0;        // 1/s; 0: chosen from the column's slowest wave
  double relax_kinetic_tol = 1e-14;  // fraction of M g d
  double rest_threshold = 1e-5;
  double max_time = 100.0;
  double sample_interval = 1e-3;  // s; 0: none
  bool profiles = false;          // store the node positions / cell densities at each sample
  // Eulerian: the largest fraction of the mass that may leave through the grid's top during the
  // tap (grid-scale spray from the base, docs/bsr.md) before the run stops; it is reported.
  double max_mass_lost = 1e-6;
  RestReference rest_reference = RestReference::automatic;
  // Monitor Eq. 17 (Lagrangian): three power evaluations per CVODE step, ~10 % of a run's time
  // (docs/bsr.md, "Energy budget (Eq. 17)").
  bool energy_budget = true;
  // A budget error past this (in E0) stops the run with status budget_exceeded (docs/bsr.md).
  double max_budget_error = 1.0;
  // Eulerian, wall-kernel base: the grid follows the column's free fall during flights
  // (docs/bsr.md, "The Eulerian grid in flight"); false: it moves with the base throughout.
  bool follow_flight = true;
  double settle_window = 0.05;           // s, as dem::Protocol
  double settle_kinetic_fraction = 0.1;  // of the rest threshold
};

// The material and the settings of a case (its keys bsr.*, contact.*, particles.*, protocol.*).
Material case_material(const core::Case& c);
BsrSettings case_settings(const core::Case& c);

}  // namespace tapdecay::bsr
