// What the DEM loop (engine.hpp) requires of a scene: the particles' state, the velocity-Verlet
// pieces, the energies' sums and the diagnostics of a failed step. Column1D (column1d.hpp) and the
// multi-column scenes (box3d.hpp) model it; each header checks its scenes with static_assert.
#pragma once

#include <concepts>
#include <cstddef>
#include <string>
#include <vector>

#include "tapdecay/dem/contact.hpp"

namespace tapdecay::dem {

template <class S>
concept Scene = requires(S& s, const S& cs, const BaseState& base, double x, double& out, int i) {
  // Exact free flight (time_to_next_contact, advance_ballistic) where true.
  { S::supports_free_flight } -> std::convertible_to<bool>;
  { cs.size() } -> std::convertible_to<std::size_t>;
  { cs.mass() } -> std::convertible_to<double>;  // of one particle, kg
  { cs.total_mass() } -> std::convertible_to<double>;
  { cs.diameter() } -> std::convertible_to<double>;
  { cs.gravity() } -> std::convertible_to<double>;
  // The bed before the relaxation.
  s.place_at_equilibrium();
  s.place_touching();
  s.set_velocities(x);
  // Velocity-Verlet: kick_drift(dt/2, dt), compute_forces(base at t + dt), kick(dt/2, sums...);
  // the sums are of v^2 (kinetic energy / (m/2)), z and v_z.
  s.kick_drift(x, x);
  { s.compute_forces(base) } -> std::same_as<ContactSweep>;
  s.kick(x, out, out, out);
  cs.sums(out, out, out);
  { cs.stability_limit() } -> std::convertible_to<double>;
  // z and v_z of every particle, in the order of creation.
  { cs.z() } -> std::convertible_to<const std::vector<double>&>;
  { cs.v() } -> std::convertible_to<const std::vector<double>&>;
  // A failed step: the offending particle or contact (empty if the state is sane), and the
  // contact of a ContactSweep::max_overlap_index.
  { cs.diagnose(x) } -> std::convertible_to<std::string>;
  { cs.describe_contact(i) } -> std::convertible_to<std::string>;
}
&&(!S::supports_free_flight || requires(S & s, const S& cs, double x) {
  { cs.time_to_next_contact(x) } -> std::convertible_to<double>;
  s.advance_ballistic(x);
});

}  // namespace tapdecay::dem
