#include "tapdecay/dem/run.hpp"

#include <sstream>

#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::dem {

DemParameters dem_parameters(const core::Case& c) {
  DemParameters p{};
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

  // Eq. 3, 4 per contact type, each from its own reduced mass.
  p.law.pair =
      NormalContact::from_restitution(reduced_mass(p.mass, p.mass), p.restitution, p.contact_time);
  p.law.wall = NormalContact::from_restitution(wall_reduced_mass(p.mass), p.wall_restitution,
                                               p.contact_time);
  p.law.clip_attractive = c.boolean("contact.clip_attractive");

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

  const double limit = std::visit([](const auto& s) { return s.stability_limit(); }, make_scene(p));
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
  return p;
}

Scene make_scene(const DemParameters& p) {
  return Column1D(p.n_particles, p.diameter, p.mass, p.gravity, p.law);
}

TapResult run_dem(const DemParameters& p, Observer* observer) {
  Scene scene = make_scene(p);
  const auto tap = make_waveform(p.waveform, p.frequency, p.amplitude);
  return std::visit([&](auto& s) { return run_tap(s, *tap, p.protocol, observer); }, scene);
}

}  // namespace tapdecay::dem
