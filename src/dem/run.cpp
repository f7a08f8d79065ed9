#include "tapdecay/dem/run.hpp"

#include <omp.h>

#include <sstream>

#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/box3d_impl.hpp"  // the scenes of laws other than the default

namespace tapdecay::dem {

namespace {

// The normal law's constants of one contact type, from its own reduced mass (Eq. 3, 4 for the
// linear spring-dashpot).
NormalContact law_constants(const DemParameters& p, double m_ij, double eps) {
  return with_contact_law(p.contact_law,
                          [&]<class N>() { return N::constants(m_ij, eps, p.contact_time); });
}

// Particles, contact, tap and time step; the contact constants per contact type.
void read_physics(const core::Case& c, DemParameters& p) {
  p.n_particles = static_cast<int>(c.integer("scene.n_particles"));
  p.diameter = c.real("particles.diameter");
  p.density = c.real("particles.density");
  p.mass = sphere_mass(p.diameter, p.density);
  p.gravity = c.real("scene.gravity");
  p.restitution = c.real("contact.restitution");
  p.wall_restitution = c.real("contact.wall_restitution");
  p.contact_time = c.real("contact.contact_time");
  p.frequency = c.real("tap.frequency");
  p.amplitude =
      c.real("tap.amplitude_over_d") * p.diameter * (1.0 + c.real("tap.amplitude_relative_shift"));
  p.waveform = c.string("tap.waveform");
  p.dt = c.real("integrator.dt_over_tc") * p.contact_time;
  p.allow_unstable = c.boolean("integrator.allow_unstable");
  p.contact_law = c.string("contact.law");

  p.law.pair = law_constants(p, reduced_mass(p.mass, p.mass), p.restitution);
  p.law.wall = law_constants(p, wall_reduced_mass(p.mass), p.wall_restitution);
  p.law.clip_attractive = c.boolean("contact.clip_attractive");
}

void read_protocol(const core::Case& c, DemParameters& p) {
  Protocol& pr = p.protocol;
  pr.dt = p.dt;
  pr.start_at_equilibrium = c.string("protocol.initial") == "equilibrium";
  pr.relax_max_time = c.real("protocol.relax_max_time");
  pr.relax_kinetic_tol = c.real("protocol.relax_kinetic_tol");
  pr.rest_threshold = c.real("protocol.rest_threshold");
  pr.max_time = c.real("protocol.max_time");
  pr.skip_free_flight = c.boolean("integrator.skip_free_flight");
  pr.sample_interval = c.real("output.sample_interval");
  pr.trajectories = c.boolean("output.trajectories");
  pr.max_overlap = c.real("integrator.max_overlap_fraction") * p.diameter;
  pr.max_energy_rise = c.real("integrator.max_energy_rise");
}

// Multi-column scenes (slot2d, box3d: docs/model.md, "Slots and boxes"). Throws InputError.
void read_box(const core::Case& c, DemParameters& p) {
  BoxSpec& b = p.box;
  b.n_particles = p.n_particles;
  b.diameter = p.diameter;
  b.mass = p.mass;
  b.gravity = p.gravity;
  b.law = p.law;
  b.side = law_constants(p, wall_reduced_mass(p.mass), c.real("walls.restitution"));
  b.width_x = c.real("scene.width_x_over_d") * p.diameter;
  b.width_y = p.scene_type == "slot2d" ? p.diameter : c.real("scene.width_y_over_d") * p.diameter;
  b.periodic = c.string("scene.lateral_boundary") == "periodic";
  b.friction = c.real("contact.friction");
  b.base_friction = c.real("contact.base_friction");
  b.side_friction = c.real("walls.friction");
  b.skin = c.real("neighbour.skin_over_d") * p.diameter;
  b.sort_every = static_cast<int>(c.integer("neighbour.sort_every"));
  const auto threads = c.integer("parallel.threads");
  b.threads = threads > 0 ? static_cast<int>(threads) : omp_get_num_procs();
  b.seed = static_cast<std::uint64_t>(c.integer("packing.seed"));
  b.relax_damping = c.real("packing.relax_damping");
  b.flight_jump = c.boolean("integrator.flight_jump");
  std::vector<std::string> problems;
  if (b.periodic && p.scene_type == "slot2d")
    problems.push_back(
        "scene.lateral_boundary = \"periodic\" is not available for scene.type = \"slot2d\" "
        "(the slot's faces at y = 0, d are walls); use box3d with periodic boundaries");
  const double min_width = 3.0 * (1.0 + c.real("neighbour.skin_over_d"));
  if (b.periodic && !(p.scene_type == "slot2d"))
    for (const char* key : {"scene.width_x_over_d", "scene.width_y_over_d"})
      if (c.real(key) < min_width)
        problems.push_back(std::string(key) + " = " + std::to_string(c.real(key)) +
                           " is too narrow for periodic boundaries: allowed [" +
                           std::to_string(min_width) + ", 10000] (3 (1 + neighbour.skin_over_d))");
  if (!problems.empty()) throw InputError(problems);
}

// dt against velocity-Verlet's stability limit of the scene's stiffest contact. Throws InputError.
void check_time_step(const core::Case& c, DemParameters& p, double limit) {
  if (p.dt > limit && !p.allow_unstable) {
    std::ostringstream msg;
    msg << "integrator.dt_over_tc = " << c.real("integrator.dt_over_tc") << " gives dt = " << p.dt
        << " s, above the stability limit " << limit
        << " s of velocity-Verlet for these contacts (dt_over_tc <= " << limit / p.contact_time
        << "); the paper uses 0.02. Set integrator.allow_unstable = true to run anyway.";
    throw InputError({msg.str()});
  }
  if (p.dt > 0.1 * p.contact_time)
    p.warnings.push_back(
        "integrator.dt_over_tc > 0.1: a contact is resolved by fewer than 10 steps; the "
        "restitution "
        "is then off by percent and some collisions gain energy (docs/model.md)");
}

}  // namespace

DemParameters dem_parameters(const core::Case& c, std::optional<AnyScene>* built) {
  DemParameters p{};
  read_physics(c, p);
  read_protocol(c, p);
  p.scene_type = c.string("scene.type");
  if (p.scene_type != "column1d") read_box(c, p);

  AnyScene scene = make_scene(p);
  const double limit = std::visit([](const auto& s) { return s.stability_limit(); }, scene);
  if (built) built->emplace(std::move(scene));
  check_time_step(c, p, limit);
  return p;
}

AnyScene make_scene(const DemParameters& p) {
  return with_contact_law(p.contact_law, [&]<class N>() -> AnyScene {
    if (p.scene_type == "column1d")
      return ColumnScene<ContactLaw<N, NoFriction>>(p.n_particles, p.diameter, p.mass, p.gravity,
                                                    p.law);
    const BoxSpec& b = p.box;
    if (b.friction > 0.0 || b.base_friction > 0.0 || b.side_friction > 0.0)
      return BoxScene<ContactLaw<N, LinearHistoryCoulomb>>(b);
    return BoxScene<ContactLaw<N, NoFriction>>(b);
  });
}

std::vector<std::string> scene_names() {
  return {"column1d", "slot2d", "box3d"};
}

TapResult run_dem(const DemParameters& p, core::SampleSink* observer) {
  return run_dem(p, *make_waveform(p.waveform, p.frequency, p.amplitude), observer);
}

TapResult run_dem(const DemParameters& p, const Waveform& tap, core::SampleSink* sink) {
  AnyScene scene = make_scene(p);
  return run_dem(p, scene, tap, sink);
}

TapResult run_dem(const DemParameters& p, AnyScene& scene, const Waveform& tap,
                  core::SampleSink* sink, const core::RunControl& control) {
  return std::visit([&](auto& s) { return run_tap(s, tap, p.protocol, sink, control); }, scene);
}

}  // namespace tapdecay::dem
