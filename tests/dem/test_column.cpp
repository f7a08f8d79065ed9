// The tapped column against independent references: the static equilibrium, the closed-form
// bouncing ball (N = 1), energy conservation at eps = 1, the impulsive launch, and free-flight
// skipping against plain stepping (ensembles for N > 2, whose tau_r is chaotic), slow taps
// included.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "support/dem_ensemble.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

DemParameters params(const std::vector<std::string>& sets) {
  return dem_parameters(core::Case::from_string("", "test", sets));
}

using test_support::rest_time_ensemble;

// Records the energy of each free flight of a single ball: a new flight starts when the sampled
// velocity has gone up (a bounce) since the previous sample; in flight it only goes down.
class FlightEnergies : public core::SampleSink {
 public:
  void sample(const core::Sample& s) override {
    if (s.contacts == 0 && (energies.empty() || s.v_cm > last_v_)) energies.push_back(s.energy);
    last_v_ = s.v_cm;
  }
  std::vector<double> energies;

 private:
  double last_v_ = 0.0;
};

TEST(Column, EquilibriumIsStaticAndTouchingStartSettlesToIt) {
  // Closed form: the contact below particle i carries (N - i) m g. Velocity-Verlet keeps it at
  // rest.
  const auto p = params({"scene.n_particles=4", "contact.restitution=0.5"});
  Column1D eq(4, p.diameter, p.mass, p.gravity, p.law);
  eq.place_at_equilibrium();
  // Overlaps (~1e-10 m) are differences of positions (~1e-2 m): round-off leaves ~1e-8 of m g.
  for (double a : eq.a()) EXPECT_NEAR(a, 0.0, 1e-6 * p.gravity);
  const double base_overlap = 0.5 * p.diameter - eq.z()[0];
  EXPECT_NEAR(base_overlap, 4 * p.mass * p.gravity / p.law.wall.stiffness, 1e-8 * base_overlap);

  Column1D settled(4, p.diameter, p.mass, p.gravity, p.law);
  Protocol pr = p.protocol;
  pr.start_at_equilibrium = false;
  pr.relax_max_time = 0.5;
  pr.relax_kinetic_tol = 1e-20;
  pr.max_time = 1e-3;
  const TapResult r = run_tap(settled, LaunchVelocity(30.0, 0.0), pr);
  ASSERT_TRUE(r.relax_converged);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(r.rest_z[i], eq.z()[i], 1e-4 * base_overlap);
}

// tau_r of a ball launched at v_L (measured) at t_L: flights 2 v_k/g with v_k = v_L eps^k, contacts
// of t_c; the energy 1/2 m v_k^2 first falls below threshold E0 during contact n.
double bouncing_ball_rest_time(double t_l, double v_l, double eps, double g, double t_c,
                               double v_peak, double threshold) {
  double t = t_l, v = v_l;
  while (v * v > threshold * v_peak * v_peak) {
    t += 2.0 * v / g + t_c;
    v *= eps;
  }
  return t;
}

TEST(Column, SingleBallRestTimeMatchesTheClosedFormBouncingBall) {
  for (double eps : {0.9, 0.98}) {
    for (double ad : {0.5, 2.0}) {
      const auto p = params({"scene.n_particles=1", "contact.restitution=" + std::to_string(eps),
                             "tap.amplitude_over_d=" + std::to_string(ad)});
      const TapResult r = run_dem(p);
      ASSERT_TRUE(r.at_rest);
      const double cf =
          bouncing_ball_rest_time(r.launch_time, r.launch_velocity, eps, p.gravity, p.contact_time,
                                  r.v_peak, p.protocol.rest_threshold);
      EXPECT_NEAR(r.tau_r / cf, 1.0, 0.005) << "eps " << eps << " A/d " << ad;
    }
  }
}

TEST(Column, ImpulsiveTapLaunchesASingleBallAtOnePlusEpsTimesVPeak) {
  // A ball at rest struck by a wall moving at v_peak leaves at (1 + eps) v_peak; the wall barely
  // decelerates during one contact (A omega^2 t_c << v_peak), so the flight energy is (1 + eps)^2
  // E0. E_max can exceed it: during the strike the dashpot has not yet taken its whole share.
  for (double eps : {0.7, 0.9, 0.98}) {
    const auto p = params({"scene.n_particles=1", "contact.restitution=" + std::to_string(eps)});
    const TapResult r = run_dem(p);
    EXPECT_NEAR(r.launch_velocity / r.v_peak, 1.0 + eps, 0.01 * (1 + eps)) << eps;
    EXPECT_GE(r.e_max / r.e0, 0.98 * (1 + eps) * (1 + eps)) << eps;
    if (eps >= 0.9) {
      EXPECT_NEAR(r.e_max / r.e0, (1 + eps) * (1 + eps), 0.02 * (1 + eps) * (1 + eps));
    }
  }
}

TEST(Column, PrescribedLaunchVelocityMeetsTheTheorysAssumption) {
  const auto p =
      params({"scene.n_particles=1", "tap.waveform=launch_velocity", "contact.restitution=0.9"});
  const TapResult r = run_dem(p);
  EXPECT_NEAR(r.launch_velocity / r.v_peak, 1.0, 1e-3);
  EXPECT_NEAR(r.e_max / r.e0, 1.0, 1e-3);
}

TEST(Column, ElasticBallConservesEnergyOver1000Bounces) {
  // eps = 1: flights conserve E exactly (velocity-Verlet is exact under constant gravity); a
  // contact changes E only through the steps that straddle its start and end. Their second-order
  // errors cancel by the time symmetry of the scheme, leaving |Delta E|/E <= C (omega dt)^4 per
  // bounce, omega = pi/t_c; a scan of entry phases gives C ~ 2, we allow C = 4 per bounce, and the
  // sum over the bounces for the whole run.
  const auto p =
      params({"scene.n_particles=1", "contact.restitution=1.0", "tap.waveform=launch_velocity",
              "tap.amplitude_over_d=0.2", "protocol.max_time=40", "output.sample_interval=2e-3"});
  FlightEnergies obs;
  const TapResult r = run_dem(p, &obs);
  EXPECT_FALSE(r.at_rest);
  ASSERT_GE(obs.energies.size(), 1000u);
  const double wdt = std::numbers::pi / p.contact_time * p.dt;
  const double per_bounce = 4.0 * std::pow(wdt, 4);
  const double e_first = obs.energies.front();
  for (std::size_t k = 1; k < obs.energies.size(); ++k) {
    ASSERT_LE(std::abs(obs.energies[k] - obs.energies[k - 1]), per_bounce * e_first) << k;
    ASSERT_LE(std::abs(obs.energies[k] - e_first), double(k) * per_bounce * e_first) << k;
  }
}

TEST(Column, EnergyStartsAtZeroAndReachesThreshold) {
  const auto p =
      params({"scene.n_particles=3", "contact.restitution=0.9", "output.sample_interval=1e-3"});
  struct First : core::SampleSink {
    double e0 = -1;
    void sample(const core::Sample& s) override {
      if (e0 < 0 && s.time == 0.0) e0 = std::abs(s.energy);
    }
  } obs;
  const TapResult r = run_dem(p, &obs);
  ASSERT_TRUE(r.at_rest);
  EXPECT_LE(obs.e0, 1e-12 * r.e0);  // the relaxed state is the zero of E
  EXPECT_GT(r.collisions_pp, 0);
  EXPECT_GT(r.collisions_pw, 0);
}

TEST(Column, SkippingReproducesPlainSteppingToRoundOff) {
  // Skipping lands on the step grid one step before a contact, and velocity-Verlet is exact under
  // gravity alone, so it reproduces plain stepping up to round-off. Plain stepping itself drifts by
  // round-off: it adds the same increment -g dt/2 to v at every half kick, and the rounding of a
  // constant increment is biased (~1e-11 m/s after 1e6 kicks). Through the first flight the two
  // agree to that level (N = 1); collisions inside the bed amplify it (N = 3). After a few landings
  // a round-off change can move a contact's first step across the grid, which changes its
  // restitution by ~4e-3 (test_contact.cpp): from there on only ensembles compare (next test).
  struct Case {
    int n;
    double max_time, tol_z, tol_v;
  };
  for (const Case k : {Case{1, 0.15, 1e-11, 1e-10}, Case{3, 0.15, 1e-9, 1e-8}}) {
    auto on =
        params({"scene.n_particles=" + std::to_string(k.n), "contact.restitution=0.9",
                "tap.amplitude_over_d=0.5", "protocol.max_time=" + std::to_string(k.max_time)});
    auto off = on;
    off.protocol.skip_free_flight = false;
    const TapResult a = run_dem(on), b = run_dem(off);
    ASSERT_EQ(a.steps_plain, b.steps_plain);
    EXPECT_GE(a.skips, 1);
    EXPECT_LT(a.steps_taken * 5, b.steps_taken);
    EXPECT_EQ(a.collisions_pw, b.collisions_pw);
    EXPECT_EQ(a.collisions_pp, b.collisions_pp);
    for (int i = 0; i < k.n; ++i) {
      EXPECT_NEAR(a.final_z[i], b.final_z[i], k.tol_z) << "N " << k.n << " particle " << i;
      EXPECT_NEAR(a.final_v[i], b.final_v[i], k.tol_v) << "N " << k.n << " particle " << i;
    }
  }
}

TEST(Column, SkippingMatchesPlainSteppingInEnsembleMeanForSeveralBalls) {
  // tau_r of N > 2 is chaotic (docs/cases.md, "Sweeps"): compare means of 6-member ensembles with
  // their spread. N = 1 too: a round-off change can move a contact's first step across the grid,
  // which changes that contact's step count and restitution (test_contact.cpp), so single runs
  // differ by ~1e-4.
  for (int n : {1, 3, 10}) {
    const std::vector<std::string> base = {"scene.n_particles=" + std::to_string(n),
                                           "contact.restitution=0.9", "tap.amplitude_over_d=0.5"};
    auto off = base;
    off.push_back("integrator.skip_free_flight=false");
    const auto a = rest_time_ensemble(base, 6), b = rest_time_ensemble(off, 6);
    ASSERT_GT(a.sem, 0.0);
    const double tol = 3.0 * std::hypot(a.sem, b.sem) + 1e-4 * a.mean;
    EXPECT_NEAR(a.mean, b.mean, tol) << "N = " << n;
  }
}

TEST(Column, SkippingMatchesPlainSteppingUnderASlowTap) {
  // A slow tap lifts the bed on a base that is still rising when the bed bounces on it, below the
  // base's highest point: a jump bounded by that point alone lands the lowest particle deep inside
  // the base (E_max 1e4-1e5 E0 against the 4 E0 + M g A of plain stepping). Skipping must match
  // plain stepping, the independent reference: for N = 1 (not chaotic) to round-off-level
  // contact-grid effects, for N = 3 within the chaotic spread of tau_r.
  struct Case {
    int n;
    double tol_e, tol_tau;
  };
  for (const char* waveform : {"half_sine", "raised_cosine"})
    for (const Case k : {Case{1, 1e-3, 1e-2}, Case{3, 1e-3, 0.05}})
      for (const char* f : {"0.5", "1", "2", "5"}) {
        const std::vector<std::string> on = {"scene.n_particles=" + std::to_string(k.n),
                                             "contact.restitution=0.9",
                                             "contact.contact_time=1e-5",
                                             "tap.amplitude_over_d=2",
                                             std::string("tap.frequency=") + f,
                                             std::string("tap.waveform=") + waveform,
                                             "protocol.max_time=20"};
        auto off = on;
        off.push_back("integrator.skip_free_flight=false");
        const TapResult a = run_dem(params(on)), b = run_dem(params(off));
        const std::string what = std::string(waveform) + " N " + std::to_string(k.n) + " f " + f;
        EXPECT_FALSE(a.guard.stopped()) << what << ": " << a.guard.message;
        ASSERT_TRUE(a.at_rest && b.at_rest) << what;
        // The raised cosine starts at rest and lifts the bed without a bounce.
        if (waveform == std::string("half_sine")) {
          EXPECT_GE(a.skips, 1) << what;
        }
        EXPECT_NEAR(a.e_max / b.e_max, 1.0, k.tol_e) << what;
        EXPECT_NEAR(a.tau_r / b.tau_r, 1.0, k.tol_tau) << what;
      }
}

TEST(Column, SkippingMatchesPlainSteppingUnderALaunch) {
  // launch_velocity kicks the bed over a base at rest: every flight is jumped over, as before.
  const std::vector<std::string> on = {"scene.n_particles=1", "contact.restitution=0.9",
                                       "tap.waveform=launch_velocity", "tap.frequency=5"};
  auto off = on;
  off.push_back("integrator.skip_free_flight=false");
  const TapResult a = run_dem(params(on)), b = run_dem(params(off));
  ASSERT_TRUE(a.at_rest && b.at_rest);
  EXPECT_FALSE(a.guard.stopped());
  EXPECT_GE(a.skips, 1);
  EXPECT_LT(a.steps_taken * 5, b.steps_taken);
  EXPECT_NEAR(a.e_max / b.e_max, 1.0, 1e-9);
  EXPECT_NEAR(a.tau_r / b.tau_r, 1.0, 3e-3);
}

TEST(Column, SkippingUnderASlowTapReproducesPlainSteppingToRoundOff) {
  // Through the first bounces on the rising base (18 at 0.5 Hz, one long flight at 5 Hz), before a
  // round-off change can move a contact's first step across the grid (see
  // SkippingReproducesPlainSteppingToRoundOff): the jumps are exact.
  for (const char* f : {"0.5", "5"}) {
    const std::vector<std::string> on = {
        "scene.n_particles=1",    "contact.restitution=0.9",         "contact.contact_time=1e-5",
        "tap.amplitude_over_d=2", std::string("tap.frequency=") + f, "protocol.max_time=0.05"};
    auto off = on;
    off.push_back("integrator.skip_free_flight=false");
    const TapResult a = run_dem(params(on)), b = run_dem(params(off));
    ASSERT_EQ(a.steps_plain, b.steps_plain) << f;
    EXPECT_GE(a.skips, 1) << f;
    EXPECT_EQ(a.collisions_pw, b.collisions_pw) << f;
    EXPECT_NEAR(a.final_z[0], b.final_z[0], 1e-11) << f;
    EXPECT_NEAR(a.final_v[0], b.final_v[0], 1e-9) << f;
  }
}

}  // namespace
}  // namespace tapdecay::dem
