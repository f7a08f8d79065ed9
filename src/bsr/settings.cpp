#include "tapdecay/bsr/settings.hpp"

#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::bsr {

Material case_material(const core::Case& c) {
  const double d = c.real("particles.diameter");
  return {sphere_mass(d, c.real("particles.density")), d, c.real("contact.restitution"),
          c.real("contact.wall_restitution"), c.real("contact.contact_time")};
}

BsrSettings case_settings(const core::Case& c) {
  BsrSettings s;
  s.kernel = c.string("bsr.kernel");
  s.kernel_overrides = parse_overrides(c.string("bsr.kernel_parameters"), "bsr.kernel_parameters");
  s.wall_overrides = parse_overrides(c.string("bsr.wall_parameters"), "bsr.wall_parameters");
  s.discretisation = parse_discretisation(c.string("bsr.discretisation"));
  s.reconstruction = parse_reconstruction(c.string("bsr.reconstruction"));
  {
    const std::string rr = c.string("bsr.rest_reference");
    s.rest_reference = rr == "relaxed"   ? RestReference::relaxed
                       : rr == "settled" ? RestReference::settled
                                         : RestReference::automatic;
  }
  s.base = c.string("bsr.base") == "mirror" ? BaseTreatment::mirror : BaseTreatment::wall_kernel;
  s.grid_height = c.real("bsr.grid_height_over_d") * c.real("particles.diameter");
  s.n_particles = static_cast<int>(c.integer("scene.n_particles"));
  s.nodes_per_particle = static_cast<int>(c.integer("bsr.nodes_per_particle"));
  s.gravity = c.real("scene.gravity");
  s.cvode.method = parse_method(c.string("bsr.method"));
  s.cvode.rtol = c.real("bsr.rtol");
  s.cvode.atol = c.real("bsr.atol");
  s.cvode.max_steps = 10'000'000;
  s.relax_time = c.real("bsr.relax_time");
  s.rest_threshold = c.real("protocol.rest_threshold");
  s.max_time = c.real("protocol.max_time");
  s.sample_interval = c.real("output.sample_interval");
  s.profiles = c.boolean("output.trajectories");
  s.energy_budget = c.boolean("bsr.energy_budget");
  s.max_budget_error = c.real("bsr.max_budget_error");
  s.follow_flight = c.boolean("bsr.follow_flight");
  return s;
}

}  // namespace tapdecay::bsr
