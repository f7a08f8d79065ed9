#include "tapdecay/bsr/settings.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::bsr {
namespace {

// An override lies within this factor of its default (derived from the contact keys): a model the
// integrator can resolve in double precision. 0 is left to the kernel's own check (damping = 0 is
// an elastic kernel).
constexpr double kOverrideSpan = 1e6;

void check_override_ranges(const KernelOverrides& overrides, const std::vector<ParameterInfo>& info,
                           const char* key, std::vector<std::string>& problems) {
  for (const auto& [name, value] : overrides) {
    for (const auto& p : info) {
      if (p.name != name || !(p.default_value > 0.0) || value == 0.0) continue;
      const double lo = p.default_value / kOverrideSpan, hi = p.default_value * kOverrideSpan;
      if (!(value >= lo && value <= hi)) {
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "%s: %s = %.17g is out of range: allowed [%.6g, %.6g] %.*s (within a "
                      "factor 1e6 of its default %.6g, derived from the contact keys)",
                      key, name.c_str(), value, lo, hi, static_cast<int>(p.unit.size()),
                      p.unit.data(), p.default_value);
        problems.emplace_back(buf);
      }
    }
  }
}

}  // namespace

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
  {
    const Material m = case_material(c);
    std::vector<std::string> problems;
    check_override_ranges(s.kernel_overrides, kernel_parameters(s.kernel, m),
                          "bsr.kernel_parameters", problems);
    check_override_ranges(s.wall_overrides, wall_parameters(m), "bsr.wall_parameters", problems);
    if (auto it = s.wall_overrides.find("contact_distance");
        it != s.wall_overrides.end() && !(it->second > 0.0)) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "bsr.wall_parameters: contact_distance = %g is out of range: allowed > 0 (with "
                    "h_c = 0 the base never acts and the column falls through it)",
                    it->second);
      problems.emplace_back(buf);
    }
    if (!problems.empty()) throw InputError(std::move(problems));
  }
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
  s.verlet_step = c.real("integrator.dt_over_tc") * c.real("contact.contact_time");
  if (s.cvode.method == Method::verlet && s.discretisation != Discretisation::lagrangian)
    throw InputError(
        {"bsr.method = verlet with bsr.discretisation = " + to_string(s.discretisation) +
         ": the fixed-step velocity-Verlet integrates node positions and velocities "
         "(allowed: lagrangian)"});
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
