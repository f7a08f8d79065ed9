// The case schema: every key a case file may hold, its type, default, range and meaning.
// Adding a key is one line here; docs/cases.md is generated from this table (`tapdecay schema`).
#include <algorithm>
#include <limits>

#include "tapdecay/core/case.hpp"

namespace tapdecay::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

KeySpec real(std::string_view path, double def, double lo, double hi, bool lo_ex, bool hi_ex,
             std::string_view unit, std::string_view doc) {
  return KeySpec{path, Type::real, Value{def}, {}, lo, hi, lo_ex, hi_ex, {}, unit, doc};
}
KeySpec real_from(std::string_view path, std::string_view from, double lo, double hi, bool lo_ex,
                  bool hi_ex, std::string_view unit, std::string_view doc) {
  return KeySpec{path, Type::real, Value{0.0}, from, lo, hi, lo_ex, hi_ex, {}, unit, doc};
}
KeySpec integer(std::string_view path, std::int64_t def, double lo, double hi,
                std::string_view doc) {
  return KeySpec{path, Type::integer, Value{def}, {}, lo, hi, false, false, {}, "", doc};
}
KeySpec boolean(std::string_view path, bool def, std::string_view doc) {
  return KeySpec{path, Type::boolean, Value{def}, {}, -kInf, kInf, false, false, {}, "", doc};
}
KeySpec choice(std::string_view path, std::string_view def, std::vector<std::string_view> choices,
               std::string_view doc) {
  return KeySpec{path,  Type::string, Value{std::string(def)}, {}, -kInf, kInf,
                 false, false,        std::move(choices),      "", doc};
}
KeySpec text(std::string_view path, std::string_view def, std::string_view doc) {
  return KeySpec{path, Type::string, Value{std::string(def)}, {}, -kInf, kInf, false, false, {},
                 "",   doc};
}

std::vector<KeySpec> make_schema() {
  return {
      // scene: which system and which engine. slot2d/box3d (issue #4) and the continuum engine
      // (issue #3) add choices here.
      choice("scene.type", "column1d", {"column1d", "slot2d", "box3d"},
             "The system: column1d, a 1D column of N spheres on a tapped base; slot2d, a "
             "quasi-2D slot of width L1 and depth d; box3d, a box of L1 x L2 with an open top "
             "(keys scene.width_*, scene.lateral_boundary, walls.*, packing.*)."),
      choice("scene.engine", "dem", {"dem", "bsr"},
             "The engine: dem (particles) or bsr (the continuum BSR model, Eq. 16; docs/bsr.md)."),
      integer("scene.n_particles", 10, 1, 100000, "N, the number of particles."),
      real("scene.gravity", 9.81, 0.0, 1000.0, true, false, "m/s^2", "g, along -z."),
      // Multi-column scenes (scene.type = slot2d or box3d, issue #4; column1d ignores these keys).
      real("scene.width_x_over_d", 10.0, 1.0, 10000.0, false, false, "",
           "L1/d, the box's width along x. With walls and L1, L2 < 2 d the box holds one column, "
           "stacked as in column1d."),
      real("scene.width_y_over_d", 10.0, 1.0, 10000.0, false, false, "",
           "L2/d, the box's width along y (box3d; slot2d has L2 = d)."),
      choice("scene.lateral_boundary", "walls", {"walls", "periodic"},
             "Side walls at x = 0, L1 and y = 0, L2, or periodic in x and y (box3d; needs "
             "L >= 3 (1 + skin) d)."),

      real("particles.diameter", 0.005, 0.0, 1.0, true, false, "m", "d, sphere diameter."),
      real("particles.density", 7850.0, 0.0, 1e5, true, false, "kg/m^3",
           "Material density (steel)."),

      real("contact.restitution", 0.98, 0.0, 1.0, true, false, "",
           "eps, particle-particle normal restitution (Eq. 3, 4)."),
      real_from("contact.wall_restitution", "contact.restitution", 0.0, 1.0, true, false, "",
                "eps_w, particle-base restitution; defaults to contact.restitution."),
      real("contact.contact_time", 1e-5, 0.0, 1.0, true, false, "s",
           "t_c, the duration of every contact (Eq. 3, 4); the paper uses 1e-5."),
      boolean("contact.clip_attractive", false,
              "Clip the small attractive dashpot force at the end of a contact (the restitution "
              "formula assumes no clipping)."),
      // Friction (slot2d, box3d; issue #4).
      real("contact.friction", 0.0, 0.0, 10.0, false, false, "",
           "mu, particle-particle Coulomb friction (Eq. 2, k_t = 2/7 k_n, zeta_t = zeta_n). With "
           "every mu = 0 the engine runs without tangential history and rotation."),
      real_from("contact.base_friction", "contact.friction", 0.0, 10.0, false, false, "",
                "mu at the tapped base; defaults to contact.friction."),

      choice(
          "tap.waveform", "half_sine", {"half_sine", "raised_cosine", "launch_velocity"},
          "Base motion: half_sine z_b = A sin(2 pi f t) for t <= 1/(2f); raised_cosine z_b = "
          "A (1 - cos(2 pi f t))/2 for t <= 1/f; launch_velocity: the base stays still and every "
          "particle starts with v_peak (the theory's assumption)."),
      real("tap.frequency", 30.0, 0.0, 1e5, true, false, "Hz", "f, tap frequency."),
      real("tap.amplitude_over_d", 2.0, 0.0, 1000.0, true, false, "",
           "A/d, tap amplitude in particle diameters."),
      real("tap.amplitude_relative_shift", 0.0, -1e-2, 1e-2, false, false, "",
           "A is multiplied by (1 + this); sweeps set it per ensemble member."),

      choice("protocol.initial", "equilibrium", {"equilibrium", "touching"},
             "Start of the relaxation: the static equilibrium of the column under gravity, or "
             "touching spheres at zero overlap that settle dynamically."),
      real("protocol.relax_max_time", 2.0, 0.0, 1e4, false, false, "s",
           "Longest relaxation under gravity before the tap."),
      real("protocol.relax_kinetic_tol", 1e-16, 0.0, 1.0, true, false, "",
           "Relaxation ends when the kinetic energy is below this fraction of N m g d."),
      real("protocol.rest_threshold", 1e-5, 0.0, 1.0, true, true, "",
           "E_r/E0: tau_r is the first time E(t) <= this times E0."),
      real("protocol.max_time", 1000.0, 0.0, 1e7, true, false, "s",
           "Physical time after which a run that has not come to rest stops (status not_at_rest)."),

      real("integrator.dt_over_tc", 0.02, 0.0, 1.0, true, false, "",
           "dt/t_c; 0.02 is the paper's t_c/50."),
      boolean("integrator.skip_free_flight", true,
              "Jump exactly over contact-free intervals (exact ballistic flight)."),
      boolean("integrator.allow_unstable", false,
              "Run even if dt exceeds the stability limit of the contact stiffness (for tests)."),
      real("integrator.max_overlap_fraction", 0.5, 0.0, 2.0, true, false, "",
           "A run stops with a diagnostic if an overlap exceeds this fraction of d."),

      // Side walls, packings, neighbour lists, threads (slot2d, box3d; issue #4).
      real("walls.restitution", 1.0, 0.0, 1.0, true, false, "",
           "eps_w of the four side walls (Eq. 3, 4 with m_ij = m); 1: elastic."),
      real("walls.friction", 0.0, 0.0, 10.0, false, false, "",
           "mu_w, Coulomb friction at the side walls; 0: frictionless."),
      integer("packing.seed", 1, 0, 2147483647.0,
              "Seed of the random deposition (a jittered lattice dropped under gravity); sweep "
              "ensemble member k uses seed + k."),
      real("packing.relax_damping", 20.0, 0.0, 1e6, false, false, "1/s",
           "Viscous drag on every particle during the relaxation only (settles a deposited bed "
           "sooner; off during the tap)."),
      real("neighbour.skin_over_d", 0.1, 0.0, 1.0, true, false, "",
           "Verlet skin in units of d; the list is rebuilt when a particle has moved half of it."),
      integer("neighbour.sort_every", 20, 0, 1e6,
              "Re-sort the particle arrays by linked cell every this many list builds (0: never)."),
      integer("parallel.threads", 1, 0, 1024,
              "OpenMP threads of one run's force loop (0: all cores). Results are identical bit "
              "for bit for any number."),

      // The continuum engine (scene.engine = "bsr"); the contact keys above give its kernels'
      // defaults (docs/bsr.md).
      choice("bsr.kernel", "pure_bsr", {"pure_bsr", "density_aware", "smooth"},
             "Interaction kernel Theta of Eq. 16 (docs/bsr.md)."),
      choice("bsr.discretisation", "lagrangian", {"lagrangian", "eulerian"},
             "Lagrangian mass-coordinate nodes or the Eulerian finite-volume grid (docs/bsr.md)."),
      text("bsr.kernel_parameters", "",
           "Kernel parameters overriding the defaults derived from the contact keys, as "
           "\"name = value, ...\" (each kernel's parameter names: docs/bsr.md)."),
      text("bsr.wall_parameters", "",
           "Base (wall kernel) parameters as \"name = value, ...\": stiffness, damping, "
           "contact_distance, mass."),
      integer("bsr.nodes_per_particle", 1, 1, 1000,
              "Lagrangian nodes (or Eulerian cells) per particle length; 1 node with pure_bsr is "
              "the DEM's equation of motion."),
      choice(
          "bsr.base", "wall_kernel", {"wall_kernel", "mirror"},
          "The base: the DEM's wall law as a kernel at z_b(t), or a mirror (the material's image "
          "below the base enters the kernel; eps_w = eps). The Eulerian grid moves with the "
          "base. docs/bsr.md."),
      boolean("bsr.follow_flight", true,
              "Eulerian grid, wall-kernel base: follow the column's free fall during flights, so "
              "that the upwind fluxes do not smear the flying column (docs/bsr.md); false: the "
              "grid moves with the base throughout."),
      boolean("bsr.energy_budget", true,
              "Monitor the energy budget of Eq. 17 along the tap (Lagrangian grid; three power "
              "evaluations per CVODE step)."),
      choice(
          "bsr.rest_reference", "auto", {"auto", "relaxed", "settled"},
          "At rest when E(t) is back within the threshold of the relaxed state, or of the state "
          "the column settles in after the tap (kinetic energy below 0.1 x the threshold for "
          "0.05 s); auto: relaxed, except settled on the Eulerian grid with the mirror base (its "
          "numerical diffusion leaves the column above the relaxed state)."),
      choice("bsr.reconstruction", "muscl", {"first_order", "muscl"},
             "Eulerian grid: piecewise-constant cells or minmod-limited linear reconstruction."),
      real("bsr.grid_height_over_d", 0.0, 0.0, 1e6, false, false, "d",
           "Eulerian grid height; 0: the column plus 1.5 times the apex of a launch at 2 v_peak."),
      choice(
          "bsr.method", "bdf_band", {"bdf_band", "bdf_gmres", "adams"},
          "CVODE method: BDF with a banded Jacobian, BDF with GMRES and a band preconditioner, or "
          "Adams."),
      real("bsr.rtol", 1e-6, 0.0, 1.0, true, true, "", "CVODE relative tolerance."),
      real("bsr.atol", 1e-12, 0.0, 1.0, true, true, "", "CVODE absolute tolerance (m, m/s)."),
      real("bsr.relax_time", 0.05, 0.0, 1e3, true, false, "s",
           "Longest relaxation under gravity (with extra damping) before the tap."),

      text("output.directory", "runs", "Folder for run files (created)."),
      text("output.name", "", "Run name; empty: the case file's name."),
      real("output.sample_interval", 1e-2, 0.0, 1e6, false, false, "s",
           "Time between samples of the /series datasets; 0 disables them."),
      boolean("output.trajectories", false,
              "Also store z and v of every particle at each sample (slot2d/box3d: x, y, v_x, v_y "
              "too)."),
      boolean("output.write_file", true,
              "Write the HDF5 run file (sweeps always write one per run)."),

      // The bridge (issue #5, docs/bridge.md): coarse-grained profiles of a DEM run, stored as
      // /coarse_grain in its run file; `tapdecay cg` reads the same keys.
      boolean("coarse_grain.enabled", false,
              "Store coarse-grained profiles rho, j, V, sigma_k, T(z, t) in the run file (DEM; "
              "laterally averaged in slot2d/box3d; docs/bridge.md)."),
      choice("coarse_grain.kernel", "gaussian", {"gaussian", "lucy"},
             "Kernel: Gaussian cut off at 3w (normalised over its support) or Lucy."),
      real("coarse_grain.width_over_d", 0.5, 0.0, 100.0, true, false, "",
           "w/d, the kernel width (the per-axis standard deviation; docs/bridge.md)."),
      real("coarse_grain.spacing_over_d", 0.25, 0.0, 100.0, true, false, "",
           "Cell width of the profiles over d; cells are multiples of it from z = 0."),
      real("coarse_grain.interval", 0.0, 0.0, 1e6, false, false, "s",
           "Time between snapshots (the first sample at or after each multiple); 0: every "
           "sample."),
      real("coarse_grain.time_width", 0.0, 0.0, 1e6, false, false, "s",
           "tau of the Gaussian time smoothing over the snapshots; 0: none."),
      choice("coarse_grain.boundary", "mirror_base", {"mirror_base", "none"},
             "mirror_base: image particles below the base, fields zero under it (mass and "
             "momentum integrate to the totals); none: the kernel spills below the base."),
      boolean("coarse_grain.grid", false,
              "slot2d/box3d: also store full grids of the fields, (x, z) / (x, y, z), with "
              "image particles at the side walls or periodic sides (big: off by default)."),
      real("coarse_grain.grid_spacing_over_d", 0.25, 0.0, 100.0, true, false, "",
           "Node spacing of the full grid over d (laterally rounded so that cells tile the "
           "footprint)."),
      choice("coarse_grain.method", "direct", {"direct", "fft"},
             "Full grid: direct sum over the particles, or deposit and FFT convolution "
             "(error bound in docs/bridge.md). The profiles are always direct."),

      integer("sweep.ensemble", 1, 1, 1000,
              "Runs per sweep point, member k with tap.amplitude_relative_shift = k * "
              "sweep.perturbation."),
      real("sweep.perturbation", 1e-9, 0.0, 1e-3, false, false, "",
           "Relative change of A between ensemble members."),
      integer("sweep.jobs", 0, 0, 1024, "Parallel runs; 0 = all cores."),
  };
}

}  // namespace

const std::vector<KeySpec>& schema() {
  static const std::vector<KeySpec> keys = make_schema();
  return keys;
}

const KeySpec* find_key(std::string_view path) {
  const auto& keys = schema();
  auto it =
      std::find_if(keys.begin(), keys.end(), [&](const KeySpec& k) { return k.path == path; });
  return it == keys.end() ? nullptr : &*it;
}

}  // namespace tapdecay::core
