// The multi-column scenes: spheres in a box of L1 x L2 footprint with an open top and a
// tapped base; side walls or periodic lateral boundaries. slot2d is this box with L2 = d. It is a
// scene policy of the one DEM loop (engine.hpp), like Column1D.
//
// Data layout and parallelism: particle data are structure-of-arrays, re-sorted by linked cell
// every few neighbour-list builds. Pairs come from linked cells into a half Verlet list with a
// skin, rebuilt when a particle has moved more than half the skin. The force loop is deterministic
// for any thread count: each pair's force is computed once, by the pair's first particle (which
// keeps the sum over its own pairs, contiguous in the list), into the pair's own slot; then every
// particle adds the pairs it is second in, in list order; sums over particles are taken in fixed
// chunks combined in chunk order.
//
// The scene is instantiated per contact law (contact.hpp): with the tangential sub-model
// NoFriction it compiles without tangential history and rotation (mu = 0 costs nothing);
// LinearHistoryCoulomb adds Eq. 2, torques and rotation with I = 2/5 m r^2. Box3D<Friction> names
// the two scenes of the default normal law. The member definitions live in box3d/ by concern:
// state.hpp (state, integration, diagnostics), packing.hpp (the initial bed), broad_phase.hpp
// (cells and the Verlet list), forces.hpp (the force loop) and walls.hpp (the wall contacts).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <type_traits>

#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/protocol.hpp"
#include "tapdecay/core/snapshot.hpp"
#include "tapdecay/dem/box3d/chunks.hpp"
#include "tapdecay/dem/contact.hpp"
#include "tapdecay/dem/linear_spring_dashpot.hpp"
#include "tapdecay/dem/scene.hpp"

namespace tapdecay::dem {

struct BoxSpec {
  int n_particles = 1;
  double diameter = 0.0, mass = 0.0, gravity = 0.0;
  NormalConstants law;                  // pair and base normal contacts (Eq. 1, 3, 4)
  NormalContact side;                   // side walls, from m_ij = m and the side walls' restitution
  double width_x = 0.0, width_y = 0.0;  // L1, L2, m
  bool periodic = false;                // lateral boundaries periodic instead of walls
  double friction = 0.0;                // mu, particle-particle
  double base_friction = 0.0;           // mu at the base
  double side_friction = 0.0;           // mu_w at the side walls
  double skin = 0.0;                    // Verlet skin, m
  int sort_every = 20;                  // re-sort by cell every this many list builds (0: never)
  int threads = 1;
  std::uint64_t seed = 1;      // random deposition
  double relax_damping = 0.0;  // 1/s, viscous drag on every particle during the relaxation only
  double lattice_gap = 0.1;    // deposition lattice spacing is (1 + gap) d
  // Jump over the tap's intervals with every contact open (the whole bed in ballistic flight,
  // box3d/flight.hpp) instead of stepping through them: exact but for round-off, so off by default.
  bool flight_jump = false;
};

// The footprint holds one column only (L1, L2 < 2d, walls): particles are stacked exactly as in
// Column1D, so that the box reproduces the 1D engine.
inline bool single_column(const BoxSpec& s) {
  return !s.periodic && s.width_x < 2.0 * s.diameter && s.width_y < 2.0 * s.diameter;
}

namespace box3d_detail {
// Periodic sides: the nearest image of a separation (|dx| <= L1/2, |dy| <= L2/2, h = L/2), for
// boxes of at least three cells across (run.cpp checks the width).
inline void nearest_image(double& dx, double& dy, double lx, double ly, double hx, double hy) {
  dx -= dx > hx ? lx : (dx < -hx ? -lx : 0.0);
  dy -= dy > hy ? ly : (dy < -hy ? -ly : 0.0);
}
}  // namespace box3d_detail

template <class Law>
class BoxScene {
 public:
  static constexpr bool supports_free_flight = true;
  static constexpr bool has_friction = Law::has_history;
  // Walls a particle can touch, each with its own history: base, x = 0, x = L1, y = 0, y = L2.
  static constexpr int kWalls = 5;

  explicit BoxScene(const BoxSpec& spec);

  std::size_t size() const { return x_.size(); }
  double mass() const { return mass_; }
  double total_mass() const { return mass_ * static_cast<double>(x_.size()); }
  double diameter() const { return diameter_; }
  double gravity() const { return g_; }
  const BoxSpec& spec() const { return spec_; }

  // Single column: the static equilibrium of Column1D. Otherwise a seeded random deposition (a
  // jittered lattice above the base, at rest) that the relaxation lets fall and settle.
  void place_at_equilibrium();
  void place_touching();
  void set_velocities(double v_z);
  // A random packing settles after the tap into another packing (engine.hpp times tau_r against
  // that final state); a single column returns to its own rest state, as in column1d.
  bool rest_state_moves() const { return !single_column(spec_); }
  // Called by the loop when the relaxation ends: the relaxation drag is switched off.
  void end_relaxation() { relaxing_ = false; }

  // Velocity-Verlet pieces (engine.hpp). The dashpots see the half-step velocities.
  void kick_drift(double half_dt, double dt);
  ContactSweep compute_forces(const BaseState& base);
  // sum_v2 includes the rotation as (I/m) |omega|^2, so that 1/2 m sum_v2 is the kinetic energy.
  void kick(double half_dt, double& sum_v2, double& sum_z, double& sum_v);
  void sums(double& sum_v2, double& sum_z, double& sum_v) const;

  double stability_limit() const;
  std::string diagnose(double max_overlap) const;
  std::string describe_contact(int index) const;

  // z and v_z of every particle in the order of creation (the arrays are re-sorted internally).
  const std::vector<double>& z() const;
  const std::vector<double>& v() const;
  // x, y, v_x, v_y of every particle in the order of creation (the trajectories of the
  // multi-column scenes, which their coarse-graining needs).
  struct Lateral {
    std::vector<double> x, y, vx, vy;
  };
  const Lateral& lateral() const;

  // Diagnostics of the time series. Granular temperature per axis, T_k = <(v_k - <v_k>)^2>
  // (m^2/s^2); packing fraction N V_p / (L1 L2 2 <z>) (a bed of uniform density from the base at
  // z = 0 to twice its centre of mass); profile: the solid fraction in slabs of thickness d from
  // z = 0 (exact sphere slices), profile_bins() slabs.
  void temperatures(double& t_x, double& t_y, double& t_z) const;
  double packing_fraction() const;
  void packing_profile(std::vector<double>& phi) const;
  int profile_bins() const;

  // Direct access for tests and diagnostics, in the current (sorted) order; id() maps back.
  struct State {
    std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz;
  };
  State state_by_id() const;
  void set_state_by_id(const State& s);
  const std::vector<std::int32_t>& id() const { return id_; }
  std::int64_t list_builds() const { return builds_; }
  std::size_t pair_count() const { return pi_.size(); }
  // Tangential spring of the contact of particle `id` with wall w (0 base); zero when open.
  std::array<double, 3> wall_spring(int particle_id, int wall) const;
  // Number of pair contacts holding a non-zero tangential spring.
  int pairs_with_history() const;

  // Exact free flight of the whole bed (box3d/flight.hpp; engine.hpp plans the jump). With every
  // contact open each particle flies on its own parabola under the same gravity, so pair
  // separations change linearly and the walls and the base are met at closed-form times.
  bool flight_jump() const { return spec_.flight_jump; }
  // A lower bound, within round-off exact, of the time to the next contact with the base at rest
  // at base_position (pairs: the exact linear hit of each listed pair, the skin left for the
  // others); +inf if none ever.
  double time_to_next_contact(double base_position) const;
  // The lowest particle bottom after a flight of tau, and the lowest v_z then: together they bound
  // every particle's gap to a moving base from below (engine.hpp clear_of_base).
  double lowest_bottom(double tau) const;
  double lowest_velocity(double tau) const;
  // Ballistic motion of every particle for tau (what velocity-Verlet does step by step under
  // gravity alone, exactly), then a new neighbour list.
  void advance_ballistic(double tau);
  // A sample's box observables after a flight of tau from the current state: the temperatures
  // (a flight does not change them), the packing fraction and profile, and with trajectories the
  // lateral state by id.
  void flight_observables(double tau, core::Sample& smp, std::vector<double>& profile,
                          bool trajectories) const;

  // A checkpoint's state (box3d/checkpoint.hpp): restore() into a scene built from the same spec.
  void save(core::Snapshot& s) const;
  void restore(const core::Snapshot& s);

 private:
  template <class Self, class F>
  static void for_each_state(Self& self, F&& f);
  using ChunkSweep = box3d_detail::ChunkSweep;
  using Load = box3d_detail::Load;
  struct Open;  // a contact open at the last list build (broad_phase.hpp)

  // kick() and sums() in one loop: with do_kick the half kick precedes each particle's terms.
  // Self is BoxScene or const BoxScene; partial holds the per-chunk sums.
  template <bool do_kick, class Self>
  static void kick_and_sum(Self& self, double half_dt, std::vector<double>& partial, double& sum_v2,
                           double& sum_z, double& sum_v);

  // Broad phase (broad_phase.hpp).
  void build_list();
  std::vector<Open> open_contacts() const;
  void wrap_periodic();
  void fill_cells(std::vector<std::int32_t>& cell);
  void list_pairs(const std::vector<std::int32_t>& cell);
  void restore_history(const std::vector<Open>& open);
  void list_incoming();
  void sort_by_cell();
  void cell_grid();
  // Flight (flight.hpp).
  double time_to_pair_contact() const;
  double time_to_side_wall() const;
  void profile_of(const std::vector<double>& z, std::vector<double>& phi) const;
  double packing_fraction_of(const std::vector<double>& z) const;
  int cell_of(double x, double y, double z) const;
  // Force loop (forces.hpp, walls.hpp).
  void pack_kinematics(std::size_t begin, std::size_t end);
  ChunkSweep pair_forces(std::size_t begin, std::size_t end);
  ChunkSweep particle_forces(std::size_t begin, std::size_t end, const BaseState& base);
  void walls(std::size_t i, const BaseState& base, Load& load, ChunkSweep& acc);
  void wall_contact(std::size_t i, int w, double delta, double nx, double ny, double nz, double vwz,
                    const NormalContact& cn, const NormalContact& ct, double mu, Load& load,
                    ChunkSweep& acc);

  BoxSpec spec_;
  double diameter_, radius_, mass_, g_, inertia_over_m_;
  NormalContact pair_t_, base_t_, side_t_;  // tangential k_t = 2/7 k_n, zeta_t = zeta_n

  // Particles (structure of arrays).
  std::vector<double> x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_;
  std::vector<double> wx_, wy_, wz_, alx_, aly_, alz_;  // omega and its derivative (Friction)
  std::vector<double> x0_, y0_, z0_;                    // positions at the last list build
  // With friction, a copy of x y z . vx vy vz . wx wy wz . per particle side by side for the pair
  // loop: two cache lines per neighbour instead of nine (without friction the copy cost more than
  // it saved: docs/performance.md). Written by kick_drift; valid for the compute_forces() that
  // follows it (kinematics_fresh_), repacked otherwise.
  static constexpr std::size_t kKin = has_friction ? 12 : 0;
  std::vector<double> kin_;
  bool kinematics_fresh_ = false;
  std::vector<std::int32_t> id_;
  std::vector<std::uint8_t> wall_touch_;  // kWalls per particle
  std::vector<double> wall_xi_;           // 3 kWalls per particle (Friction)

  // Half neighbour list: pair k = (pi_[k], pj_[k]), pi_ < pj_, sorted by pi_; own_[i] .. own_[i+1]
  // are i's own pairs, in_[in_begin_[i] ..] the pairs in which i is the second particle.
  std::vector<std::int32_t> pi_, pj_, own_, in_begin_, in_;
  std::vector<std::uint8_t> touch_;
  // Each pair's slot, kSlot doubles side by side: the force on pi_ (minus on pj_), x y z; with
  // friction then the torque on both and the tangential elastic displacement (the history), so
  // that the pair loop streams one array and the gather reads one record per pair.
  static constexpr std::size_t kSlot = has_friction ? 9 : 3, kTorque = 3, kXi = 6;
  std::vector<double> pf_;
  std::vector<double> own_sum_, own_torque_;  // per particle: the sum over its own pairs

  // Linked cells.
  int ncx_ = 1, ncy_ = 1, ncz_ = 1;
  double cwx_ = 1, cwy_ = 1, cwz_ = 1, zlo_ = 0;
  std::vector<std::int32_t> cell_start_, cell_list_;

  bool need_build_ = true, relaxing_ = true;
  double dt_ = 0.0;
  std::int64_t builds_ = 0;
  mutable std::vector<double> z_by_id_, v_by_id_;
  mutable Lateral lateral_by_id_;
  mutable std::vector<double> flight_z_;  // positions inside a flight (flight_observables)
  std::vector<double> partial_;           // per-chunk partial sums
};

// The two scenes of the default law: without and with friction (some mu > 0). Compiled once
// (src/dem/box3d.cpp); other laws are instantiated where they are used, from box3d_impl.hpp.
template <bool Friction>
using Box3D = BoxScene<ContactLaw<LinearSpringDashpot,
                                  std::conditional_t<Friction, LinearHistoryCoulomb, NoFriction>>>;
extern template class BoxScene<ContactLaw<LinearSpringDashpot, NoFriction>>;
extern template class BoxScene<ContactLaw<LinearSpringDashpot, LinearHistoryCoulomb>>;
static_assert(Scene<Box3D<false>> && Scene<Box3D<true>>);

}  // namespace tapdecay::dem
