// The continuum engine's case keys, one line each (docs/cases.md is generated from them). The
// kernels, CVODE methods and reconstructions are named by their registries.
#include "tapdecay/bsr/keys.hpp"

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/eulerian.hpp"
#include "tapdecay/bsr/kernels.hpp"

namespace tapdecay::bsr {

using namespace core;

namespace {
std::vector<std::string> kernel_choices() {
  const auto names = kernel_names();
  return {names.begin(), names.end()};
}
}  // namespace

std::vector<KeySpec> case_keys() {
  return {
      choice_key("bsr.kernel", "pure_bsr", kernel_choices,
                 "Interaction kernel Theta of Eq. 16 (docs/bsr.md)."),
      choice_key("bsr.discretisation", "lagrangian", {"lagrangian", "eulerian"},
                 "Lagrangian mass-coordinate nodes or the Eulerian finite-volume grid "
                 "(docs/bsr.md)."),
      string_key("bsr.kernel_parameters", "",
                 "Kernel parameters overriding the defaults derived from the contact keys, as "
                 "\"name = value, ...\" (each kernel's parameter names: docs/bsr.md)."),
      string_key("bsr.wall_parameters", "",
                 "Base (wall kernel) parameters as \"name = value, ...\": stiffness, damping, "
                 "contact_distance, mass."),
      integer_key("bsr.nodes_per_particle", 1, 1, 1000,
                  "Lagrangian nodes (or Eulerian cells) per particle length; 1 node with "
                  "pure_bsr is the DEM's equation of motion."),
      choice_key("bsr.base", "wall_kernel", {"wall_kernel", "mirror"},
                 "The base: the DEM's wall law as a kernel at z_b(t), or a mirror (the material's "
                 "image below the base enters the kernel; eps_w = eps). The Eulerian grid moves "
                 "with the base. docs/bsr.md."),
      bool_key("bsr.follow_flight", true,
               "Eulerian grid, wall-kernel base: follow the column's free fall during flights, so "
               "that the upwind fluxes do not smear the flying column (docs/bsr.md); false: the "
               "grid moves with the base throughout."),
      bool_key("bsr.energy_budget", true,
               "Monitor the energy budget of Eq. 17 along the tap (Lagrangian grid; three power "
               "evaluations per CVODE step)."),
      real_key("bsr.max_budget_error", 1.0, 0.0, 1e300, true, false, "E0",
               "With bsr.energy_budget: a budget error max |E(t) - E(0) - W(t)| past this stops "
               "the run (status budget_exceeded, exit 1; the run file is written). The Eulerian "
               "grid's numerical dissipation alone is 0.1-0.4 E0 (docs/bsr.md)."),
      choice_key("bsr.rest_reference", "auto", {"auto", "relaxed", "settled"},
                 "At rest when E(t) is back within the threshold of the relaxed state, or of the "
                 "state the column settles in after the tap (kinetic energy below 0.1 x the "
                 "threshold for 0.05 s); auto: relaxed, except settled on the Eulerian grid with "
                 "the mirror base (its numerical diffusion leaves the column above the relaxed "
                 "state)."),
      choice_key("bsr.reconstruction", "muscl", reconstruction_names,
                 "Eulerian grid: piecewise-constant cells or minmod-limited linear "
                 "reconstruction."),
      real_key("bsr.grid_height_over_d", 0.0, 0.0, 1e5, false, false, "d",
               "Eulerian grid height; 0: the column plus 1.5 times the apex of a launch at 2 "
               "v_peak."),
      choice_key("bsr.method", "bdf_band", method_names,
                 "CVODE method: BDF with a banded Jacobian, BDF with GMRES and a band "
                 "preconditioner, or Adams; or verlet, the DEM's fixed-step velocity-Verlet at "
                 "integrator.dt_over_tc (collisional kernel, Lagrangian grid; docs/bsr.md)."),
      real_key("bsr.rtol", 1e-6, 1e-15, 1.0, false, true, "",
               "CVODE relative tolerance (from 1e-15, a few units of double round-off)."),
      real_key("bsr.atol", 1e-12, 0.0, 1.0, true, true, "", "CVODE absolute tolerance (m, m/s)."),
      real_key("bsr.relax_time", 0.05, 0.0, 1e3, true, false, "s",
               "Longest relaxation under gravity (with extra damping) before the tap."),
  };
}

}  // namespace tapdecay::bsr
