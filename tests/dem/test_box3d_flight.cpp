// The whole-bed free-flight jump of box3d (box3d/flight.hpp, integrator.flight_jump) against plain
// velocity-Verlet stepping, which is exact under gravity alone: the same state where a jump lands
// (to round-off), every contact begun at the same step (none missed: pairs, side walls, the
// resting and the moving base), bit-identical results for any thread count, and a checkpoint taken
// after a jump resumed bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/engine.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

DemParameters params(const std::vector<std::string>& sets) {
  return dem_parameters(core::Case::from_string("", "test", sets));
}

// The largest difference of two states, positions and velocities.
double state_difference(const Box3D<false>::State& a, const Box3D<false>::State& b) {
  double worst = 0.0;
  auto cmp = [&](const std::vector<double>& u, const std::vector<double>& w) {
    for (std::size_t i = 0; i < u.size(); ++i) worst = std::max(worst, std::abs(u[i] - w[i]));
  };
  cmp(a.x, b.x), cmp(a.y, b.y), cmp(a.z, b.z), cmp(a.vx, b.vx), cmp(a.vy, b.vy), cmp(a.vz, b.vz);
  return worst;
}

// A flight from a prescribed state, through the engine's loop: the steps at which a contact
// begins (the step count drops from none to some), and the state at `until`.
struct Flight {
  std::vector<double> onsets;
  Box3D<false>::State final;  // with friction also omega
  TapResult result;
};

template <class Box = Box3D<false>>
Flight fly(BoxSpec spec, const Box3D<false>::State& s0, const Waveform& tap, double dt,
           double until) {
  Box scene(spec);
  scene.end_relaxation();
  typename Box::State s;
  s.x = s0.x, s.y = s0.y, s.z = s0.z, s.vx = s0.vx, s.vy = s0.vy, s.vz = s0.vz;
  scene.set_state_by_id(s);
  Protocol pr;
  pr.dt = dt;
  pr.max_time = until;
  pr.max_overlap = spec.diameter;
  DemEngine<Box> engine(scene, pr);
  Flight f;
  f.result.e0 = 1e9;  // the energy guard out of the way: no relaxation defines E = 0 here
  engine.tap_begin(tap, f.result);
  core::Advance a;
  bool open = true;
  while (engine.advance(a)) {
    if (a.jump) {
      engine.finish_jump(a);
      continue;
    }
    core::Sample smp;
    engine.fill_sample(smp);
    if (open && smp.contacts > 0) f.onsets.push_back(engine.time());
    open = smp.contacts == 0;
  }
  engine.finish(f.result);
  const auto fin = scene.state_by_id();
  f.final = {fin.x, fin.y, fin.z, fin.vx, fin.vy, fin.vz, fin.wx, fin.wy, fin.wz};
  return f;
}

BoxSpec spec_of(int n, bool jump, int threads = 1) {
  const DemParameters p = params({"scene.type=box3d", "scene.n_particles=" + std::to_string(n),
                                  "scene.width_x_over_d=6", "scene.width_y_over_d=6",
                                  "contact.restitution=0.9", "contact.contact_time=1e-4"});
  BoxSpec s = p.box;
  s.flight_jump = jump;
  s.threads = threads;
  return s;
}

// Both runs; the contacts must begin at the same steps and the states agree to round-off.
void expect_same_flight(const BoxSpec& spec, const Box3D<false>::State& s0, const Waveform& tap,
                        double until, std::size_t min_onsets, const char* what) {
  const double dt = 2e-6;
  BoxSpec plain = spec, jump = spec;
  plain.flight_jump = false, jump.flight_jump = true;
  const Flight a = fly(plain, s0, tap, dt, until), b = fly(jump, s0, tap, dt, until);
  ASSERT_GE(a.onsets.size(), min_onsets) << what;
  ASSERT_EQ(a.onsets.size(), b.onsets.size()) << what;
  double late = 0.0;
  for (std::size_t k = 0; k < a.onsets.size(); ++k)
    late = std::max(late, std::abs(a.onsets[k] - b.onsets[k]));
  EXPECT_LE(late, 1.01 * dt) << what;
  const double diff = state_difference(a.final, b.final);
  EXPECT_LT(diff, 1e-11) << what;  // m and m/s; the states are of order 1e-2 m, 1 m/s
  EXPECT_GE(b.result.skips, 1) << what;
  EXPECT_LT(b.result.steps_taken, a.result.steps_taken / 2) << what;
  EXPECT_EQ(a.result.steps_plain, b.result.steps_plain) << what;
  std::printf(
      "%s: %zu contact onsets, the latest %.1f dt apart; states differ by %.2e; steps "
      "%lld -> %lld in %lld jumps\n",
      what, a.onsets.size(), late / dt, diff, static_cast<long long>(a.result.steps_taken),
      static_cast<long long>(b.result.steps_taken), static_cast<long long>(b.result.skips));
}

Box3D<false>::State empty_state(std::size_t n) {
  Box3D<false>::State s;
  for (auto* a : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz}) a->assign(n, 0.0);
  return s;
}

TEST(Box3DFlight, JumpStopsAtTheSideWalls) {
  // Two spheres high above the base, far apart, each flying at a side wall (elastic): the first
  // contacts are the walls, at x - r = |v_x| t.
  const BoxSpec spec = spec_of(2, false);
  const double d = spec.diameter;
  Box3D<false>::State s = empty_state(2);
  s.x = {2.0 * d, 4.0 * d}, s.y = {3.0 * d, 3.0 * d}, s.z = {40.0 * d, 40.0 * d};
  s.vx = {-0.31, 0.0}, s.vy = {0.0, 0.23}, s.vz = {0.5, -0.1};
  const auto tap = make_waveform("half_sine", 1000.0, 1e-12);  // a base at rest, in effect
  expect_same_flight(spec, s, *tap, 0.1, 2, "side walls");
}

TEST(Box3DFlight, JumpStopsAtTheMovingBase) {
  // Nine spheres just above the base, falling, while the half-sine tap raises it: below the
  // base's highest point the jump must prove each interval clear (engine.hpp clear_of_base).
  const BoxSpec spec = spec_of(9, false);
  const double d = spec.diameter;
  Box3D<false>::State s = empty_state(9);
  for (int k = 0; k < 9; ++k) {
    s.x[k] = (1.0 + 2.0 * (k % 3)) * d, s.y[k] = (1.0 + 2.0 * (k / 3)) * d;
    s.z[k] = (0.5 + 0.3 + 0.05 * k) * d;
    s.vz[k] = -0.01 * k;
  }
  const auto tap = make_waveform("half_sine", 5.0, 2.0 * d);
  expect_same_flight(spec, s, *tap, 0.06, 9, "moving base");
}

// A loose gas of n <= 27 spheres in the 6 d x 6 d box, high above the base, thrown up.
Box3D<false>::State gas(int n) {
  const double d = spec_of(1, false).diameter;
  Box3D<false>::State s = empty_state(static_cast<std::size_t>(n));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (int k = 0; k < n; ++k) {
    s.x[k] = (1.0 + 2.0 * (k % 3)) * d, s.y[k] = (1.0 + 2.0 * ((k / 3) % 3)) * d;
    s.z[k] = (20.0 + 2.0 * (k / 9)) * d;
    s.vx[k] = u(rng), s.vy[k] = u(rng), s.vz[k] = 0.3 + u(rng);
  }
  return s;
}

TEST(Box3DFlight, JumpStopsAtPairContactsInAGas) {
  // Pairs, walls and the resting base, in whatever order they come.
  const BoxSpec spec = spec_of(27, false);
  const Box3D<false>::State s = gas(27);
  const auto tap = make_waveform("half_sine", 1000.0, 1e-12);
  expect_same_flight(spec, s, *tap, 0.05, 3, "gas");
}

struct Stop {};

// Checkpoints at every advance; keeps the first taken after `jumps` jumps (right after that jump)
// and stops the run there.
class AfterJump final : public core::CheckpointHook {
 public:
  explicit AfterJump(std::int64_t jumps) : jumps_(jumps) {}
  std::int64_t interval() const override { return 1; }
  bool due() override { return true; }
  void write(const core::Snapshot& s) override {
    std::vector<std::int64_t> counters;
    s.get("engine.counters", counters);
    if (counters.at(7) < jumps_) return;  // skips (engine.hpp save)
    snapshot = s;
    throw Stop{};
  }
  std::optional<core::Snapshot> snapshot;

 private:
  std::int64_t jumps_;
};

// The run of a settled bed launched as a whole (launch_velocity: every particle at v_peak).
std::vector<std::string> launched_bed(bool jump) {
  return {"scene.type=box3d",
          "scene.n_particles=20",
          "scene.width_x_over_d=3",
          "scene.width_y_over_d=3",
          "contact.restitution=0.8",
          "contact.contact_time=1e-4",
          "tap.waveform=launch_velocity",
          "tap.frequency=30",
          "tap.amplitude_over_d=1",
          "protocol.relax_max_time=0.3",
          "output.sample_interval=0",
          std::string("integrator.flight_jump=") + (jump ? "true" : "false")};
}

// Every sample's time, energy and contact count.
class Trace final : public core::SampleSink {
 public:
  void sample(const core::Sample& s) override {
    t.push_back(s.time), e.push_back(s.energy), contacts.push_back(s.contacts);
    phi.push_back(s.packing_fraction), tz.push_back(s.temperature_z);
  }
  std::vector<double> t, e, phi, tz;
  std::vector<int> contacts;
};

TEST(Box3DFlight, LaunchedBedLandsAsThePlainStepperHasIt) {
  // v_peak = 2 pi 30 Hz 5 mm = 0.94 m/s: the bed decompresses and flies, its spheres meeting now
  // and then. The state where each of the first jumps lands (from a checkpoint taken there)
  // against plain stepping to that step, and every step's samples (energy, packing fraction,
  // temperature, contact count) over the first contacts.
  const DemParameters pj = params(launched_bed(true)), ps = params(launched_bed(false));
  const auto tap = make_waveform(pj.waveform, pj.frequency, pj.amplitude);
  double worst = 0.0;
  for (std::int64_t jumps : {1, 2, 3}) {
    AnyScene b = make_scene(pj);
    AfterJump hook(jumps);
    EXPECT_THROW((void)run_dem(pj, b, *tap, nullptr, {&hook, nullptr}), Stop);
    ASSERT_TRUE(hook.snapshot.has_value());
    std::vector<double> times;
    std::vector<std::int32_t> id;
    hook.snapshot->get("engine.times", times);
    hook.snapshot->get("scene.id", id);
    DemParameters p = ps;
    p.protocol.max_time = times.at(0) - 0.5 * p.dt;  // ends on the landing's step
    AnyScene a = make_scene(p);
    (void)run_dem(p, a, *tap, nullptr);
    const auto sa = std::get<Box3D<false>>(a).state_by_id();
    Box3D<false>::State sb = empty_state(id.size());
    const char* names[] = {"x", "y", "z", "vx", "vy", "vz"};
    std::vector<double>* by_id[] = {&sb.x, &sb.y, &sb.z, &sb.vx, &sb.vy, &sb.vz};
    for (int c = 0; c < 6; ++c) {
      std::vector<double> sorted;
      hook.snapshot->get(std::string("scene.") + names[c], sorted);
      for (std::size_t i = 0; i < id.size(); ++i) (*by_id[c])[id[i]] = sorted[i];
    }
    const double diff = state_difference(sa, sb);
    worst = std::max(worst, diff);
    EXPECT_LT(diff, 1e-11) << "landing of jump " << jumps << " at t = " << times[0];
  }

  std::vector<Trace> traces(2);
  std::vector<TapResult> results;
  for (bool jump : {false, true}) {
    DemParameters q = jump ? pj : ps;
    q.protocol.max_time = 0.25;
    q.protocol.sample_interval = q.dt;  // every step; in a jump from the ballistic motion
    results.push_back(run_dem(q, &traces[jump]));
  }
  // Every contact onset at the same step over the first ten (after more the contacts in flight
  // are chaotic and round-off decides their order), and the samples while all is open to
  // round-off. Inside a jump the samples fall at the sampling clock's own times, off the step grid
  // by round-off: matched by time.
  auto onsets = [](const Trace& tr) {
    std::vector<double> on;
    for (std::size_t k = 1; k < tr.t.size(); ++k)
      if (tr.contacts[k] > 0 && tr.contacts[k - 1] == 0) on.push_back(tr.t[k]);
    return on;
  };
  const Trace &a = traces[0], &b = traces[1];
  const std::vector<double> oa = onsets(a), ob = onsets(b);
  const double dt = pj.dt;
  const std::size_t first = 10;
  ASSERT_GT(oa.size(), first);
  ASSERT_GT(ob.size(), first);
  double late = 0.0;
  for (std::size_t k = 0; k < first; ++k) late = std::max(late, std::abs(oa[k] - ob[k]));
  EXPECT_LE(late, 1.01 * dt);
  double de = 0.0, dphi = 0.0, dtz = 0.0;
  std::size_t matched = 0, in_flight = 0;
  for (std::size_t k = 0; k < b.t.size(); ++k) {
    if (b.contacts[k] > 0 || b.t[k] > oa[first - 1]) continue;
    ++in_flight;
    const auto it = std::lower_bound(a.t.begin(), a.t.end(), b.t[k] - 0.25 * dt);
    if (it == a.t.end() || std::abs(*it - b.t[k]) > 0.25 * dt) continue;
    const std::size_t q = static_cast<std::size_t>(it - a.t.begin());
    ++matched;
    de = std::max(de, std::abs(a.e[q] - b.e[k]) / results[0].e0);
    dphi = std::max(dphi, std::abs(a.phi[q] - b.phi[k]));
    dtz = std::max(dtz, std::abs(a.tz[q] - b.tz[k]) / std::max(a.tz[q], 1e-300));
  }
  EXPECT_GT(matched, 9 * in_flight / 10);
  EXPECT_LT(de, 1e-9);
  EXPECT_LT(dphi, 1e-9);
  EXPECT_LT(dtz, 1e-9);
  EXPECT_GE(results[1].skips, 3);
  std::printf(
      "launched bed: the first 3 landings' states differ by %.2e at most; the first %zu "
      "contact onsets (to t = %.5f s) at most %.1f dt apart; %zu of %zu open samples "
      "matched: E by %.2e E0, phi by %.2e, T_z by %.2e (relative); to 0.25 s %lld -> %lld "
      "steps (%lld jumps)\n",
      worst, first, oa[first - 1], late / dt, matched, in_flight, de, dphi, dtz,
      static_cast<long long>(results[0].steps_taken),
      static_cast<long long>(results[1].steps_taken), static_cast<long long>(results[1].skips));
}

TEST(Box3DFlight, ResultsWithTheJumpAreIdenticalForAnyThreadCount) {
  // The gas above with and without friction, on one and two threads (the thread count reaches
  // the ballistic update and the list builds): bit for bit.
  const Box3D<false>::State s = gas(27);
  const auto tap = make_waveform("half_sine", 1000.0, 1e-12);
  for (double mu : {0.0, 0.5}) {
    std::vector<Flight> f;
    for (int threads : {1, 2}) {
      BoxSpec spec = spec_of(27, true, threads);
      spec.friction = spec.base_friction = spec.side_friction = mu;
      spec.sort_every = 1;
      f.push_back(mu > 0.0 ? fly<Box3D<true>>(spec, s, *tap, 2e-6, 0.05)
                           : fly<Box3D<false>>(spec, s, *tap, 2e-6, 0.05));
    }
    EXPECT_GE(f[0].result.skips, 10) << "mu = " << mu;
    EXPECT_EQ(f[0].result.skips, f[1].result.skips) << "mu = " << mu;
    EXPECT_EQ(f[0].result.steps_taken, f[1].result.steps_taken) << "mu = " << mu;
    EXPECT_EQ(f[0].onsets, f[1].onsets) << "mu = " << mu;
    for (auto m : {&Box3D<false>::State::x, &Box3D<false>::State::y, &Box3D<false>::State::z,
                   &Box3D<false>::State::vx, &Box3D<false>::State::vy, &Box3D<false>::State::vz,
                   &Box3D<false>::State::wx, &Box3D<false>::State::wz})
      EXPECT_EQ(f[0].final.*m, f[1].final.*m) << "mu = " << mu;
  }
}

TEST(Box3DFlight, CheckpointAcrossAJumpResumesBitForBit) {
  // A checkpoint right after the first, the second and the last jump, resumed in a fresh scene,
  // ends in the uninterrupted run's state.
  auto sets = launched_bed(true);
  sets.push_back("protocol.max_time=0.2");
  const DemParameters p = params(sets);
  auto two = sets;
  two.push_back("parallel.threads=2");
  const DemParameters p2 = params(two);
  const auto tap = make_waveform(p.waveform, p.frequency, p.amplitude);
  AnyScene a = make_scene(p);
  const TapResult ra = run_dem(p, a, *tap, nullptr);
  ASSERT_GE(ra.skips, 2);
  for (std::int64_t jumps : {std::int64_t{1}, std::int64_t{2}, ra.skips}) {
    AnyScene b = make_scene(p);
    AfterJump hook(jumps);
    EXPECT_THROW((void)run_dem(p, b, *tap, nullptr, {&hook, nullptr}), Stop);
    ASSERT_TRUE(hook.snapshot.has_value());
    // The last one on two threads (the Verlet list is stored in its order).
    const DemParameters& pc = jumps == ra.skips ? p2 : p;
    AnyScene c = make_scene(pc);
    const TapResult rc = run_dem(pc, c, *tap, nullptr, {nullptr, &*hook.snapshot});
    EXPECT_EQ(ra.final_z, rc.final_z) << jumps;
    EXPECT_EQ(ra.final_v, rc.final_v) << jumps;
    EXPECT_EQ(ra.steps_taken, rc.steps_taken) << jumps;
    EXPECT_EQ(ra.skips, rc.skips) << jumps;
    EXPECT_EQ(ra.collisions_pp, rc.collisions_pp) << jumps;
  }
}

TEST(Box3DFlight, OffByDefault) {
  // The jump changes results at round-off: without the key a box steps through every flight.
  auto sets = launched_bed(false);
  sets.pop_back();
  sets.push_back("protocol.max_time=0.25");
  const TapResult r = run_dem(params(sets));
  EXPECT_EQ(r.skips, 0);
  EXPECT_EQ(r.steps_taken, r.steps_plain);
}

}  // namespace
}  // namespace tapdecay::dem
