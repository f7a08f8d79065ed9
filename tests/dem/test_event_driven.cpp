// The DEM against an independent second method: an event-driven (ED) simulation of inelastic hard
// spheres with the TC model (event_driven.hpp), the limit that the soft contacts (t_c = 1e-5 s,
// dt = t_c/50) should approach for steel spheres. Both start from the same state: the DEM runs the
// tap, and at the first sample after the tap at which no contact is active (the bed in flight) its
// z_i, v_i are handed to the ED, which runs on from that time t0. The DEM's own run goes on to its
// tau_r. The tests print their numbers (ensemble means +- standard errors).
//
// What they show (8-member ensembles, amplitude shifts k * 1e-9):
// - N = 1: the ensemble-mean tau_r agrees to 0.02 % (A/d = 1) and 0.01 % (A/d = 2); 0.5 % is asked.
// - N = 2, 5, 10: while the ED's collisions are binary (fewer than 1 % needed the TC rule) the time
//   to reach E <= f E0 agrees within errors (0.02-0.45 %), with the DEM's number of collisions.
//   Once the bed becomes dense the ED enters inelastic collapse, TC makes nearly all its collisions
//   elastic and its decay stalls: its tau_r is 18 % (eps 0.9) and 25 % (eps 0.98) longer than the
//   DEM's at N = 5, 72 % (eps 0.98) and several-fold or never (eps 0.9) at N = 10, and at N = 2 it
//   never comes to rest (the bottom sphere, at rest on the base, rattles faster than 1/t_c, so
//   every collision it takes part in is elastic; E stays at ~2.5e-2 E0). The DEM's tau_r moves by
//   <= 1.5 % per decade of t_c (1e-4 .. 1e-6 s), so this is a limit of the hard-sphere + TC model,
//   not a DEM error. So the ED checks the DEM's decay only down to the levels reached through
//   binary collisions; a strict comparison of tau_r itself (numbers in docs/model.md) fails for
//   that reason and is not kept as a test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "event_driven.hpp"
#include "support/dem_ensemble.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

constexpr double kSampleInterval = 1e-5;  // DEM samples, s: the hand-off time and level crossings
const std::vector<double> kLevels = {1e-1, 1e-2, 1e-3, 1e-4, 1e-5};

DemParameters params(const std::vector<std::string>& sets) {
  return dem_parameters(core::Case::from_string("", "test", sets));
}

ed::Parameters ed_parameters(const DemParameters& p, double e0) {
  ed::Parameters e;
  e.diameter = p.diameter;
  e.mass = p.mass;
  e.gravity = p.gravity;
  e.restitution = p.restitution;  // the nominal eps, not the DEM's effective one
  e.wall_restitution = p.wall_restitution;
  e.tc = p.contact_time;
  e.e0 = e0;
  e.rest_threshold = p.protocol.rest_threshold;
  return e;
}

// ---- The event-driven code on its own ----

TEST(EventDriven, SingleBallBouncesFollowTheGeometricSeries) {
  // Launched up from the base at v: flights 2 v eps^k/g; E after bounce k is 1/2 m v^2 eps^(2k).
  // From a height h the first landing is at (v + sqrt(v^2 + 2 g h))/g with speed sqrt(v^2 + 2 g h).
  const double g = 9.81, d = 0.005, m = 5e-4, eps = 0.9, t0 = 0.3;
  for (const double h : {0.0, 0.01}) {
    ed::Parameters p;
    p.diameter = d;
    p.mass = m;
    p.gravity = g;
    p.restitution = p.wall_restitution = eps;
    p.e0 = 0.5 * m * 1.0;  // v_peak = 1 m/s
    const double v = 1.8;
    ed::Column c(p, {0.5 * d + h}, {v}, t0);
    EXPECT_NEAR(c.energy(), 0.5 * m * v * v + m * g * h, 1e-15);
    const ed::Result r = c.run();
    ASSERT_TRUE(r.at_rest);
    const double v_land = std::sqrt(v * v + 2 * g * h);
    double t = t0 + (v + v_land) / g, u = eps * v_land;
    std::size_t k = 0;
    for (; 0.5 * m * u * u > p.rest_threshold * p.e0; ++k, u *= eps) {
      ASSERT_LT(k, r.bounce_times.size());
      EXPECT_NEAR(r.bounce_times[k], t, 1e-10 * t) << "bounce " << k;
      t += 2 * u / g;
    }
    ASSERT_EQ(r.bounce_times.size(), k + 1);
    EXPECT_NEAR(r.tau_r, t, 1e-10 * t);
    EXPECT_NEAR(r.bounce_times.back(), t, 1e-10 * t);
    EXPECT_EQ(r.elastic_by_tc, 0);
  }
}

TEST(EventDriven, SimultaneousContactsResolveAsAFiniteCradle) {
  // Three touching spheres far above the base, the lowest moving up at u: (0,1) collides with eps;
  // (1,2) and then (0,1) again follow at the same instant, elastic under TC: (0, u(1-e)/2,
  // u(1+e)/2).
  const double d = 0.005, u = 1.0, eps = 0.9, t0 = 2.0;
  ed::Parameters p;
  p.diameter = d;
  p.restitution = p.wall_restitution = eps;
  p.max_events = 3;
  ed::Column c(p, {1.0, 1.0 + d, 1.0 + 2 * d}, {u, 0.0, 0.0}, t0);
  const ed::Result r = c.run();
  // The gaps are zero up to round-off (~1e-16 m): the three events lie within ~1e-14 s.
  EXPECT_NEAR(c.time(), t0, 1e-12);
  EXPECT_EQ(r.collisions_pp, 3);
  EXPECT_EQ(r.elastic_by_tc, 2);
  EXPECT_NEAR(c.v()[0], 0.0, 1e-12);
  EXPECT_NEAR(c.v()[1], 0.5 * u * (1 - eps), 1e-12);
  EXPECT_NEAR(c.v()[2], 0.5 * u * (1 + eps), 1e-12);
  // Then the bed flies apart and falls: the next event is at a later time.
  ed::Parameters q = p;
  q.max_events = 4;
  ed::Column c4(q, {1.0, 1.0 + d, 1.0 + 2 * d}, {u, 0.0, 0.0}, t0);
  c4.run();
  EXPECT_GT(c4.time(), t0);
}

TEST(EventDriven, TcModelCarriesABallThroughInelasticCollapse) {
  // Without TC a ball with eps = 0.5 dropped at 0.1 m/s makes infinitely many bounces before
  // t* = 2 v/(g (1 - eps)) = 0.041 s; the zero-time guard stops that run. With TC, bounces closer
  // than t_c are elastic and the run passes t* (the ball then rattles elastically with E > 0).
  ed::Parameters p;
  p.restitution = p.wall_restitution = 0.5;
  p.rest_threshold = 0.0;
  p.max_time = 0.1;
  p.tc = 0.0;
  EXPECT_THROW(ed::Column(p, {0.5 * p.diameter}, {0.1}, 0.0).run(), std::runtime_error);
  p.tc = 1e-5;
  ed::Column c(p, {0.5 * p.diameter}, {0.1}, 0.0);
  const ed::Result r = c.run();
  EXPECT_GE(c.time(), p.max_time);
  EXPECT_GT(r.elastic_by_tc, 0);
  EXPECT_LT(r.collisions_pw, 2'000'000);
  EXPECT_GT(c.energy(), 0.0);
}

// ---- DEM against ED from the same post-tap state ----

// From one DEM run: the state at the first contact-free sample after the tap, and the first sample
// at which E <= f E0 for each level f.
class DemRecorder : public core::SampleSink {
 public:
  DemRecorder(double after, double e0)
      : after_(after),
        e0_(e0),
        crossing(kLevels.size(), std::numeric_limits<double>::quiet_NaN()) {}
  void sample(const core::Sample& s) override {
    if (s.time <= after_) return;
    if (!found && s.contacts == 0) {
      found = true;
      t0 = s.time;
      z = *s.z;
      v = *s.v;
    }
    for (; next_ < kLevels.size() && s.energy <= kLevels[next_] * e0_; ++next_)
      crossing[next_] = s.time;
  }
  bool found = false;
  double t0 = 0.0;
  std::vector<double> z, v;

 private:
  double after_, e0_;
  std::size_t next_ = 0;

 public:
  std::vector<double> crossing;  // NaN until reached
};

struct Member {
  DemParameters p;
  TapResult dem;
  double t0;
  std::vector<double> z, v, dem_crossing;
  ed::Result ed;
};

Member run_member(int n, double eps, double ad, int k, std::int64_t ed_max_events) {
  const std::string shift = test_support::member_shift(k);
  Member m;
  m.p = params({"scene.n_particles=" + std::to_string(n),
                "contact.restitution=" + std::to_string(eps),
                "tap.amplitude_over_d=" + std::to_string(ad),
                "output.sample_interval=" + std::to_string(kSampleInterval),
                "output.trajectories=true", shift});
  const auto tap = make_waveform(m.p.waveform, m.p.frequency, m.p.amplitude);
  const double e0 = 0.5 * n * m.p.mass * tap->peak_velocity() * tap->peak_velocity();
  DemRecorder rec(tap->end_time(), e0);
  m.dem = run_dem(m.p, &rec);
  EXPECT_TRUE(m.dem.at_rest);
  EXPECT_TRUE(rec.found) << "no contact-free sample after the tap";
  EXPECT_NEAR(m.dem.e0, e0, 1e-12 * e0);
  m.t0 = rec.t0;
  m.z = rec.z;
  m.v = rec.v;
  m.dem_crossing = rec.crossing;
  // The run stops at tau_r, possibly before a sample: for the rest level take the engine's own
  // step.
  for (std::size_t j = 0; j < kLevels.size(); ++j)
    if (kLevels[j] == m.p.protocol.rest_threshold) m.dem_crossing[j] = m.dem.tau_r;
  ed::Parameters ep = ed_parameters(m.p, e0);
  ep.levels = kLevels;
  ep.max_events = ed_max_events;
  ep.max_time = 100.0;
  m.ed = ed::Column(ep, m.z, m.v, m.t0).run();
  return m;
}

struct Stats {
  double mean = 0, sem = 0, sd = 0;
};
Stats stats(const std::vector<double>& x) {
  Stats s;
  if (x.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  const double n = static_cast<double>(x.size());
  for (double a : x) s.mean += a / n;
  double var = 0;
  for (double a : x) var += (a - s.mean) * (a - s.mean) / (n - 1);
  s.sd = std::sqrt(var);
  s.sem = s.sd / std::sqrt(n);
  return s;
}

// The DEM's typical effective restitution at this dt: the median over the entry phase of one base
// contact at 1 m/s without gravity (test_contact.cpp measures the same; 0.89969 for eps = 0.9).
double dem_median_restitution(const DemParameters& p) {
  std::vector<double> e;
  for (int i = 0; i < 64; ++i) {
    Column1D c(1, p.diameter, p.mass, 0.0, p.law);
    c.z()[0] = 0.5 * p.diameter + (1.0 + (i + 0.5) / 64) * p.dt;
    c.v()[0] = -1.0;
    c.compute_forces({});
    double s2, sz, sv;
    bool touched = false;
    for (int step = 0; step < 100000; ++step) {
      const bool on = verlet_step(c, {}, p.dt, s2, sz, sv).active > 0;
      if (touched && !on) break;
      touched = touched || on;
    }
    e.push_back(c.v()[0]);
  }
  std::sort(e.begin(), e.end());
  return 0.5 * (e[31] + e[32]);
}

constexpr int kMembers = 8;

TEST(DemVsEventDriven, SingleBallRestTimeAgreesWithinHalfAPercent) {
  // The ED uses the nominal eps = 0.9; the DEM's typical contact has e_eff = 0.89969, which alone
  // would make the DEM's tau_r 0.3 % shorter (d ln tau/d eps = 1/(1 - eps)). About 6 % of entry
  // phases end the contact one step early and give e = 0.9036 instead: such a contact early in the
  // run moves a single DEM tau_r by up to ~0.4 %, so the ensemble means are compared, and each
  // member is printed.
  for (const double ad : {1.0, 2.0}) {
    std::vector<double> dem, ed;
    for (int k = 0; k < kMembers; ++k) {
      const Member m = run_member(1, 0.9, ad, k, 1'000'000);
      ASSERT_TRUE(m.ed.at_rest);
      dem.push_back(m.dem.tau_r);
      ed.push_back(m.ed.tau_r);
      std::printf(
          "N 1 eps 0.9 A/d %.0f k %d: t0 %.5f s  tau_r DEM %.5f s (%ld bounces)  ED %.5f s "
          "(%ld bounces)  ED/DEM - 1 = %+.3f %%\n",
          ad, k, m.t0, m.dem.tau_r, static_cast<long>(m.dem.collisions_pw), m.ed.tau_r,
          static_cast<long>(m.ed.collisions_pw), 100 * (m.ed.tau_r / m.dem.tau_r - 1));
    }
    const Stats a = stats(dem), b = stats(ed);
    std::printf(
        "N 1 eps 0.9 A/d %.0f: DEM %.5f +- %.5f s (sd %.5f)  ED %.5f +- %.5f s  diff %+.3f %%\n",
        ad, a.mean, a.sem, a.sd, b.mean, b.sem, 100 * (b.mean / a.mean - 1));
    EXPECT_NEAR(b.mean / a.mean, 1.0, 0.005) << "A/d " << ad;
  }
}

struct ColumnCase {
  int n;
  double eps, ad;
};
const std::vector<ColumnCase> kColumns = {{2, 0.9, 2},  {2, 0.98, 1}, {5, 0.9, 1},
                                          {5, 0.98, 1}, {10, 0.9, 1}, {10, 0.98, 1}};

TEST(DemVsEventDriven, ColumnDecayAgreesWhileCollisionsAreBinary) {
  // For each level f, the first time E <= f E0. The hard-sphere limit is defined, independently of
  // the TC regularisation, while collisions are binary: a level is compared if in every member
  // fewer than 0.25 % of the ED's collisions up to it were made elastic by TC. (Measured: at 0.2 %
  // the two agree to 0.1 %; at 0.3-0.9 % the ED is already 0.3-0.4 % slower, the onset of the
  // multi-body contacts that the two models treat differently.) Tolerance: 3 combined
  // standard errors plus a systematic allowance, the sum of
  //  - restitution: the DEM's typical e_eff differs from eps by de (3.1e-4 at eps = 0.9, 1.5e-5 at
  //  0.98);
  //    a decay time T scales as 1/(1 - eps), so (T - t0) de/(1 - eps);
  //  - contact duration: a soft contact holds its partners' relative motion for t_c, which a sphere
  //    meets (2 C_pp + C_pw)/N times: t_c (2 C_pp + C_pw)/N;
  //  - the DEM's crossing is read from samples every 1e-5 s (+ one step).
  // Levels outside the binary regime are printed, not tested.
  for (const ColumnCase& cc : kColumns) {
    std::vector<Member> ms;
    for (int k = 0; k < kMembers; ++k) ms.push_back(run_member(cc.n, cc.eps, cc.ad, k, 500'000));
    const double de = std::abs(dem_median_restitution(ms[0].p) - cc.eps);
    int compared = 0;
    for (std::size_t j = 0; j < kLevels.size(); ++j) {
      std::vector<double> dem, ed;
      bool binary = true, reached = true;
      double contacts = 0, tc_fraction = 0;
      for (const Member& m : ms) {
        const ed::Crossing& c = m.ed.crossings[j];
        const double coll = static_cast<double>(c.collisions_pp + c.collisions_pw);
        const double f = coll > 0 ? static_cast<double>(c.elastic_by_tc) / coll : 0.0;
        reached = reached && std::isfinite(c.time);
        binary = binary && f < 0.0025;
        tc_fraction = std::max(tc_fraction, f);
        contacts += static_cast<double>(2 * c.collisions_pp + c.collisions_pw) / kMembers;
        dem.push_back(m.dem_crossing[j]);
        ed.push_back(c.time);
      }
      const Stats a = stats(dem), b = stats(ed);
      std::printf("N %2d eps %.2f A/d %.0f E <= %.0e E0: DEM %.5f +- %.5f s  ", cc.n, cc.eps, cc.ad,
                  kLevels[j], a.mean, a.sem);
      if (!reached) {
        const ed::Result& r = ms[0].ed;
        const double coll = static_cast<double>(r.collisions_pp + r.collisions_pw);
        std::printf(
            "ED (member 0) stopped at its event cap at E = %.2e E0: %.0f collisions, %.1f %% "
            "TC-elastic\n",
            r.final_energy / ms[0].dem.e0, coll, 100 * static_cast<double>(r.elastic_by_tc) / coll);
        continue;
      }
      // Contact count from the ED: equal to the DEM's while collisions are binary (only then used).
      const double sys = (b.mean - ms[0].t0) * de / (1 - cc.eps) +
                         ms[0].p.contact_time * contacts / cc.n + kSampleInterval + ms[0].p.dt;
      const double tol = 3 * std::hypot(a.sem, b.sem) + sys;
      std::printf("ED %.5f +- %.5f s  diff %+.5f s (%+.2f %%)  TC-elastic up to %.1f %%", b.mean,
                  b.sem, b.mean - a.mean, 100 * (b.mean / a.mean - 1), 100 * tc_fraction);
      if (!binary) {
        std::printf(" -> not binary, not compared\n");
        continue;
      }
      std::printf("  tol %.5f (sys %.5f)\n", tol, sys);
      ++compared;
      EXPECT_NEAR(b.mean, a.mean, tol)
          << "N " << cc.n << " eps " << cc.eps << " level " << kLevels[j];
    }
    // The first level is reached through a few hundred binary collisions in every case.
    EXPECT_GE(compared, 1) << "N " << cc.n << " eps " << cc.eps;
  }
}

}  // namespace
}  // namespace tapdecay::dem
