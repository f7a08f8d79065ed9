// The DEM's case keys, one line each (docs/cases.md is generated from them).
#include "tapdecay/dem/keys.hpp"

#include "tapdecay/dem/contact_laws.hpp"

namespace tapdecay::dem {

using namespace core;

std::vector<KeySpec> scene_keys() {
  return {
      integer_key("scene.n_particles", 10, 1, 100000, "N, the number of particles."),
      real_key("scene.gravity", 9.81, 1e-3, 1000.0, false, false, "m/s^2",
               "g, along -z; from 1e-4 g (a drop tower's residual) to 100 g."),
      // Multi-column scenes (scene.type = slot2d or box3d; column1d ignores these keys).
      real_key("scene.width_x_over_d", 10.0, 1.0, 10000.0, false, false, "",
               "L1/d, the box's width along x. With walls and L1, L2 < 2 d the box holds one "
               "column, stacked as in column1d."),
      real_key("scene.width_y_over_d", 10.0, 1.0, 10000.0, false, false, "",
               "L2/d, the box's width along y (box3d; slot2d has L2 = d)."),
      choice_key("scene.lateral_boundary", "walls", {"walls", "periodic"},
                 "Side walls at x = 0, L1 and y = 0, L2, or periodic in x and y (box3d; needs "
                 "L >= 3 (1 + skin) d)."),

      real_key("particles.diameter", 0.005, 1e-6, 10.0, false, false, "m",
               "d, sphere diameter (1 um powders to 10 m boulders; smaller values make m = rho pi "
               "d^3/6 and E0 underflow)."),
      real_key("particles.density", 7850.0, 1.0, 1e5, false, false, "kg/m^3",
               "Material density (steel); from a light foam (1) to above osmium (2.3e4)."),

      real_key("contact.restitution", 0.98, 0.0, 1.0, true, false, "",
               "eps, particle-particle normal restitution (Eq. 3, 4)."),
      real_key_from("contact.wall_restitution", "contact.restitution", 0.0, 1.0, true, false, "",
                    "eps_w, particle-base restitution; defaults to contact.restitution."),
      real_key("contact.contact_time", 1e-5, 1e-9, 1.0, false, false, "s",
               "t_c, the duration of every contact (Eq. 3, 4); the paper uses 1e-5. From 1 ns "
               "(stiffer than any solid contact at d = 1 um) to 1 s; shorter ones make k_n = m "
               "(pi^2 + ln^2 eps)/t_c^2 overflow."),
      bool_key("contact.clip_attractive", false,
               "Clip the small attractive dashpot force at the end of a contact (the restitution "
               "formula assumes no clipping)."),
      // Friction (slot2d, box3d).
      real_key("contact.friction", 0.0, 0.0, 10.0, false, false, "",
               "mu, particle-particle Coulomb friction (Eq. 2, k_t = 2/7 k_n, zeta_t = zeta_n). "
               "With every mu = 0 the engine runs without tangential history and rotation."),
      real_key_from("contact.base_friction", "contact.friction", 0.0, 10.0, false, false, "",
                    "mu at the tapped base; defaults to contact.friction."),
      choice_key(
          "contact.law", "linear_spring_dashpot", [] { return contact_law_names(); },
          "Normal contact law, from the registry of include/tapdecay/dem/contact_laws.hpp: "
          "linear_spring_dashpot is Eq. 1, 3, 4 (k_n, zeta_n from eps and t_c)."),
  };
}

std::vector<KeySpec> integrator_keys() {
  return {
      real_key("integrator.dt_over_tc", 0.02, 1e-4, 1.0, false, false, "",
               "dt/t_c; 0.02 is the paper's t_c/50 (finer than t_c/10^4 changes nothing but the "
               "run time). Also the continuum's step with bsr.method = verlet."),
      bool_key("integrator.skip_free_flight", true,
               "Jump exactly over contact-free intervals (exact ballistic flight)."),
      bool_key("integrator.flight_jump", false,
               "slot2d, box3d: jump over the tap's intervals in which every contact is open (the "
               "whole bed in ballistic flight, docs/performance.md) to one step before the next "
               "contact; exact up to round-off, which moves the chaotic bed's results (so off by "
               "default). Needs integrator.skip_free_flight."),
      bool_key("integrator.allow_unstable", false,
               "Run even if dt exceeds the stability limit of the contact stiffness (for tests)."),
      real_key("integrator.max_overlap_fraction", 0.5, 0.0, 2.0, true, false, "",
               "A run stops with a diagnostic if an overlap exceeds this fraction of d."),
      real_key("integrator.max_energy_rise", 1e-2, 0.0, 1e6, true, false, "E0",
               "Energy guard: after the tap E(t) may rise this much above its lowest value since "
               "the tap ended, and during the tap exceed 2 (4 E0 + M g z_b,max) by this much; "
               "past it the run stops (status unstable, exit 1) with the last good state saved "
               "(docs/model.md)."),

      // Side walls, packings, neighbour lists, threads (slot2d, box3d).
      real_key("walls.restitution", 1.0, 0.0, 1.0, true, false, "",
               "eps_w of the four side walls (Eq. 3, 4 with m_ij = m); 1: elastic."),
      real_key("walls.friction", 0.0, 0.0, 10.0, false, false, "",
               "mu_w, Coulomb friction at the side walls; 0: frictionless."),
      integer_key("packing.seed", 1, 0, 2147483647.0,
                  "Seed of the random deposition (a jittered lattice dropped under gravity); "
                  "sweep ensemble member k uses seed + k."),
      real_key("packing.relax_damping", 20.0, 0.0, 1e6, false, false, "1/s",
               "Viscous drag on every particle during the relaxation only (settles a deposited "
               "bed sooner; off during the tap)."),
      real_key("neighbour.skin_over_d", 0.1, 1e-3, 1.0, false, false, "",
               "Verlet skin in units of d; the list is rebuilt when a particle has moved half of "
               "it."),
      integer_key("neighbour.sort_every", 20, 0, 1e6,
                  "Re-sort the particle arrays by linked cell every this many list builds (0: "
                  "never)."),
      integer_key("parallel.threads", 1, 0, 1024,
                  "OpenMP threads of one run's force loop (0: all cores). Results are identical "
                  "bit for bit for any number."),
  };
}

}  // namespace tapdecay::dem
