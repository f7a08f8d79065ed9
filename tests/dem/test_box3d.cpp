// The multi-column scenes (box3d, slot2d) against independent references: the 1D engine (a box of
// L = d holding one column), brute-force pair search, Newton's third law (momentum), energy
// conservation at eps = 1, bit-identical results for any thread count, and the case loader's
// checks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "support/dem_ensemble.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

DemParameters params(const std::vector<std::string>& sets) {
  return dem_parameters(core::Case::from_string("", "test", sets));
}

using test_support::rest_time_ensemble;

TEST(Box3D, OneColumnBoxReproducesThe1DEngine) {
  // A box of L1 = L2 = d with frictionless elastic side walls holds one column: the same physics
  // as column1d. tau_r of several particles is chaotic (docs/cases.md, "Sweeps"), so ensemble means
  // are compared.
  for (int n : {1, 5}) {
    const std::vector<std::string> base{"scene.n_particles=" + std::to_string(n),
                                        "contact.restitution=0.9", "contact.contact_time=1e-4",
                                        "output.sample_interval=0"};
    auto box = base;
    for (const char* s : {"scene.type=box3d", "scene.width_x_over_d=1", "scene.width_y_over_d=1"})
      box.push_back(s);
    const int members = n == 1 ? 1 : 10;
    const auto a = rest_time_ensemble(base, members), b = rest_time_ensemble(box, members);
    std::printf("N = %d: column1d tau_r = %.6f +- %.6f s, box3d L = d %.6f +- %.6f s (%+.3f %%)\n",
                n, a.mean, a.sd, b.mean, b.sd, 100.0 * (b.mean / a.mean - 1.0));
    // N = 1 is not chaotic, but the phase at which each contact starts moves with round-off: the
    // 1D engine's own plain stepping differs from its skipping by 5.5e-4 here (61 bounces).
    EXPECT_NEAR(b.mean / a.mean, 1.0, n == 1 ? 1e-3 : 1e-2) << "N = " << n;
  }
}

TEST(Box3D, SlotOfOneColumnWidthIsAlsoTheColumn) {
  const auto p1 = params({"scene.n_particles=3", "contact.restitution=0.9",
                          "contact.contact_time=1e-4", "output.sample_interval=0"});
  const auto p2 =
      params({"scene.n_particles=3", "contact.restitution=0.9", "contact.contact_time=1e-4",
              "output.sample_interval=0", "scene.type=slot2d", "scene.width_x_over_d=1.5"});
  const TapResult a = run_dem(p1), b = run_dem(p2);
  // Same physics, different round-off (and skipping in 1D): the launch is not yet chaotic.
  EXPECT_NEAR(b.launch_velocity / a.launch_velocity, 1.0, 1e-6);
  EXPECT_NEAR(b.e_max / a.e_max, 1.0, 1e-6);
}

// A periodic box without gravity with random velocities: a gas of colliding spheres.
BoxSpec gas_spec(double eps, bool periodic) {
  BoxSpec s;
  s.n_particles = 400;
  s.diameter = 0.005;
  s.mass = 0.0005;
  s.gravity = 0.0;
  s.law.pair = NormalContact::from_restitution(0.5 * s.mass, eps, 1e-4);
  s.law.wall = NormalContact::from_restitution(s.mass, eps, 1e-4);
  s.side = NormalContact::from_restitution(s.mass, 1.0, 1e-4);
  s.width_x = s.width_y = 8 * s.diameter;
  s.periodic = periodic;
  s.skin = 0.1 * s.diameter;
  s.sort_every = 3;
  return s;
}

template <class Law>
void randomise(BoxScene<Law>& box, double speed) {
  constexpr bool F = BoxScene<Law>::has_friction;
  auto st = box.state_by_id();
  std::uint64_t seed = 12345;
  auto u = [&] {
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(seed >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  };
  for (std::size_t i = 0; i < st.x.size(); ++i) {
    st.vx[i] = speed * u(), st.vy[i] = speed * u(), st.vz[i] = speed * u();
    if constexpr (F) st.wx[i] = 50 * speed * u(), st.wy[i] = 50 * speed * u();
  }
  box.set_state_by_id(st);
}

TEST(Box3D, NeighbourListFindsEveryOverlapOfABruteForceSearch) {
  for (bool periodic : {false, true}) {
    Box3D<false> box(gas_spec(0.9, periodic));
    randomise(box, 0.5);
    const double dt = 2e-6, d = 0.005, lx = 8 * d;
    double s2, sz, sv;
    int checked = 0;
    for (int step = 0; step < 3000; ++step) {
      const ContactSweep c = verlet_step(box, {-1.0, 0.0}, dt, s2, sz, sv);  // base far below
      if (step % 100 != 0) continue;
      const auto st = box.state_by_id();
      int brute = 0;
      for (std::size_t i = 0; i < st.x.size(); ++i) {
        for (std::size_t j = i + 1; j < st.x.size(); ++j) {
          double dx = st.x[i] - st.x[j], dy = st.y[i] - st.y[j], dz = st.z[i] - st.z[j];
          if (periodic) dx -= lx * std::round(dx / lx), dy -= lx * std::round(dy / lx);
          brute += dx * dx + dy * dy + dz * dz < d * d;
        }
        if (!periodic) {  // side walls
          brute += st.x[i]<0.5 * d, brute += st.x[i]> lx - 0.5 * d;
          brute += st.y[i]<0.5 * d, brute += st.y[i]> lx - 0.5 * d;
        }
      }
      EXPECT_EQ(c.active, brute) << "step " << step;
      checked += brute > 0;
    }
    EXPECT_GT(checked, 10);
    EXPECT_GT(box.list_builds(), 5);
  }
}

TEST(Box3D, PeriodicGasConservesMomentumAndElasticGasConservesEnergy) {
  // Newton's third law: in a periodic box without gravity the total momentum stays at its start
  // value to round-off. At eps = 1 velocity-Verlet keeps the energy within its O(dt^2) band.
  Box3D<false> box(gas_spec(1.0, true));
  randomise(box, 0.5);
  const double dt = 2e-6, m = 0.0005;
  auto momentum = [&] {
    const auto st = box.state_by_id();
    double p[3] = {0, 0, 0};
    for (std::size_t i = 0; i < st.x.size(); ++i)
      p[0] += st.vx[i], p[1] += st.vy[i], p[2] += st.vz[i];
    return std::vector<double>{p[0], p[1], p[2]};
  };
  const auto p0 = momentum();
  double s2, sz, sv;
  ContactSweep c = verlet_step(box, {-1.0, 0.0}, dt, s2, sz, sv);
  const double e0 = 0.5 * m * s2 + c.elastic_energy;
  double worst = 0;
  int collisions = 0;
  for (int step = 0; step < 20000; ++step) {
    c = verlet_step(box, {-1.0, 0.0}, dt, s2, sz, sv);
    collisions += c.new_pair;
    worst = std::max(worst, std::abs(0.5 * m * s2 + c.elastic_energy - e0) / e0);
  }
  const auto p1 = momentum();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p1[k], p0[k], 1e-12) << "axis " << k;
  EXPECT_GT(collisions, 500);
  // The energy error of a contact at dt = t_c/50 is ~(pi dt/t_c)^2/8 of its elastic energy; a
  // bound of 1e-3 E is that with a margin for overlapping contacts.
  EXPECT_LT(worst, 1e-3);
  std::printf("%d collisions, largest relative energy error %.2e\n", collisions, worst);
}

TEST(Box3D, ResultsAreIdenticalForAnyThreadCount) {
  for (const char* mu : {"0", "0.3"}) {
    std::vector<std::vector<double>> z, v;
    for (const char* threads : {"1", "2"}) {
      const auto p = params({"scene.type=box3d", "scene.n_particles=600", "scene.width_x_over_d=6",
                             "scene.width_y_over_d=5", std::string("contact.friction=") + mu,
                             "contact.contact_time=1e-4", "protocol.relax_max_time=0.01",
                             "protocol.max_time=0.01", "output.sample_interval=0",
                             "neighbour.sort_every=2", std::string("parallel.threads=") + threads});
      const TapResult r = run_dem(p);
      z.push_back(r.final_z);
      v.push_back(r.final_v);
      EXPECT_GT(r.collisions_pp, 500);
    }
    for (std::size_t k = 1; k < z.size(); ++k) {
      EXPECT_EQ(z[k], z[0]) << "mu = " << mu << ", thread set " << k;
      EXPECT_EQ(v[k], v[0]) << "mu = " << mu << ", thread set " << k;
    }
  }
}

TEST(Box3D, SlotKeepsTheMotionInItsPlane) {
  // slot2d: L2 = d, the centres start at y = d/2 and no force has a y component, with or without
  // friction (the torques then only turn about y).
  for (const char* mu : {"0", "0.4"}) {
    const auto p = params({"scene.type=slot2d", "scene.n_particles=60", "scene.width_x_over_d=8",
                           std::string("contact.friction=") + mu, "contact.contact_time=1e-4"});
    auto run = [&](auto& box) {
      double s2, sz, sv;
      const auto tap = make_waveform(p.waveform, p.frequency, p.amplitude);
      for (int k = 0; k < 30000; ++k) {
        const double t = k * p.dt;
        verlet_step(
            box,
            k < 10000 ? BaseState{} : BaseState{tap->position(t - 0.02), tap->velocity(t - 0.02)},
            p.dt, s2, sz, sv);
      }
      const auto st = box.state_by_id();
      for (std::size_t i = 0; i < st.y.size(); ++i) {
        EXPECT_EQ(st.y[i], 0.5 * p.diameter) << "sphere " << i;
        EXPECT_EQ(st.vy[i], 0.0) << "sphere " << i;
        EXPECT_EQ(st.wx[i], 0.0);
        EXPECT_EQ(st.wz[i], 0.0);
      }
    };
    if (std::string(mu) == "0") {
      Box3D<false> box(p.box);
      run(box);
    } else {
      Box3D<true> box(p.box);
      run(box);
      const auto st = box.state_by_id();
      double spin = 0;
      for (double w : st.wy) spin = std::max(spin, std::abs(w));
      EXPECT_GT(spin, 1.0);  // friction did act: the spheres turn about y (rad/s)
    }
  }
}

// Every step's energy, for a brute-force tau_r.
class EverySample : public core::SampleSink {
 public:
  void sample(const core::Sample& s) override {
    t.push_back(s.time);
    e.push_back(s.energy);
  }
  std::vector<double> t, e;
};

TEST(Box3D, RandomPackingTimesRestAgainstTheStateItSettlesIn) {
  // A random packing settles after the tap into another packing: tau_r is the first time E(t)
  // came within the threshold of its final energy. Checked against every step's E(t).
  auto p = params({"scene.type=box3d", "scene.n_particles=40", "scene.width_x_over_d=3",
                   "scene.width_y_over_d=3", "contact.restitution=0.8", "contact.contact_time=1e-4",
                   "protocol.relax_max_time=0.5", "protocol.relax_kinetic_tol=1e-12",
                   "protocol.max_time=20"});
  p.protocol.sample_interval = p.dt;  // every step
  EverySample obs;
  const TapResult r = run_dem(p, &obs);
  ASSERT_TRUE(r.at_rest);
  const double thr = p.protocol.rest_threshold * r.e0;
  // Armed once E exceeded the threshold; then the first step with E <= E_final + threshold.
  std::size_t k = 0;
  while (k < obs.e.size() && obs.e[k] <= thr) ++k;
  while (k < obs.e.size() && obs.e[k] > r.final_rest_energy + thr) ++k;
  ASSERT_LT(k, obs.e.size());
  EXPECT_NEAR(obs.t[k], r.tau_r, 0.5 * p.dt);
  std::printf("tau_r = %.5f s, final rest energy %.3e E0, run ended at %.5f s\n", r.tau_r,
              r.final_rest_energy / r.e0, r.final_time);
  // It settled: the last step's energy is the final one, and the run went on past tau_r.
  EXPECT_NEAR(obs.e.back(), r.final_rest_energy, 1e-3 * thr);
  EXPECT_GT(r.final_time, r.tau_r);
}

TEST(Box3D, CaseLoaderRejectsNarrowPeriodicBoxesAndPeriodicSlots) {
  try {
    params({"scene.type=box3d", "scene.lateral_boundary=periodic", "scene.width_x_over_d=2"});
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("scene.width_x_over_d"), std::string::npos) << what;
    EXPECT_NE(what.find("allowed [3.3"), std::string::npos) << what;
  }
  try {
    params({"scene.type=slot2d", "scene.lateral_boundary=periodic"});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("slot2d"), std::string::npos) << e.what();
  }
  EXPECT_THROW(params({"scene.type=box3d", "walls.restitution=1.5"}), InputError);
  EXPECT_THROW(params({"scene.type=box4d"}), InputError);
}

}  // namespace
}  // namespace tapdecay::dem
