// The DEM engine's checkpoint state (DemEngine::save/restore, the scenes' save/restore): a tap
// stopped at a checkpoint and continued from its snapshot in a freshly built scene ends in the
// uninterrupted run's state bit for bit, also when the box resumes on another thread count (the
// Verlet list is stored in its order, and the chunks do not depend on the threads).
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::dem {
namespace {

DemParameters params(const std::vector<std::string>& sets) {
  return dem_parameters(core::Case::from_string("", "test", sets));
}

struct Stop {};

// Keeps the first checkpoint's snapshot and stops the run there.
class Capture final : public core::CheckpointHook {
 public:
  explicit Capture(std::int64_t every) : every_(every) {}
  std::int64_t interval() const override { return every_; }
  bool due() override { return true; }
  void write(const core::Snapshot& s) override {
    snapshot = s;
    throw Stop{};
  }
  std::optional<core::Snapshot> snapshot;

 private:
  std::int64_t every_;
};

void expect_same(const TapResult& a, const TapResult& b) {
  EXPECT_EQ(a.final_z, b.final_z);
  EXPECT_EQ(a.final_v, b.final_v);
  EXPECT_EQ(a.rest_z, b.rest_z);
  EXPECT_EQ(a.collisions_pp, b.collisions_pp);
  EXPECT_EQ(a.collisions_pw, b.collisions_pw);
  EXPECT_EQ(a.steps_taken, b.steps_taken);
  EXPECT_EQ(a.steps_plain, b.steps_plain);
  EXPECT_EQ(a.skips, b.skips);
  EXPECT_EQ(a.e_max, b.e_max);
  EXPECT_EQ(a.final_time, b.final_time);
  EXPECT_EQ(a.launch_velocity, b.launch_velocity);
  EXPECT_TRUE(a.tau_r == b.tau_r || (a.tau_r != a.tau_r && b.tau_r != b.tau_r));
}

TEST(DemCheckpoint, BoxResumesOnAnotherThreadCountBitForBit) {
  for (const char* mu : {"0", "0.3"}) {
    const std::vector<std::string> sets = {"scene.type=box3d",
                                           "scene.n_particles=600",
                                           "scene.width_x_over_d=6",
                                           "scene.width_y_over_d=5",
                                           std::string("contact.friction=") + mu,
                                           "contact.contact_time=1e-4",
                                           "protocol.relax_max_time=0.004",
                                           "protocol.max_time=0.004",
                                           "neighbour.sort_every=2"};
    auto one = sets, two = sets;
    one.push_back("parallel.threads=1");
    two.push_back("parallel.threads=2");
    const DemParameters p1 = params(one), p2 = params(two);
    const auto tap = make_waveform(p1.waveform, p1.frequency, p1.amplitude);
    AnyScene a = make_scene(p1);
    const TapResult ra = run_dem(p1, a, *tap, nullptr);
    AnyScene b = make_scene(p1);
    Capture hook(1000);
    EXPECT_THROW((void)run_dem(p1, b, *tap, nullptr, {&hook, nullptr}), Stop);
    ASSERT_TRUE(hook.snapshot.has_value());
    AnyScene c = make_scene(p2);
    const TapResult rc = run_dem(p2, c, *tap, nullptr, {nullptr, &*hook.snapshot});
    expect_same(ra, rc);
    EXPECT_GT(ra.collisions_pp, 50) << "mu = " << mu;
  }
}

TEST(DemCheckpoint, ColumnResumesAcrossAFreeFlightPlanBitForBit) {
  // Stops at several points of the run (inside flights too), each resumed in a fresh scene.
  const DemParameters p = params({"scene.n_particles=8", "contact.restitution=0.9"});
  const auto tap = make_waveform(p.waveform, p.frequency, p.amplitude);
  AnyScene a = make_scene(p);
  const TapResult ra = run_dem(p, a, *tap, nullptr);
  EXPECT_GT(ra.skips, 100);
  for (std::int64_t every : {1, 7, 5000, 100000}) {
    AnyScene b = make_scene(p);
    Capture hook(every);
    EXPECT_THROW((void)run_dem(p, b, *tap, nullptr, {&hook, nullptr}), Stop);
    ASSERT_TRUE(hook.snapshot.has_value());
    AnyScene c = make_scene(p);
    expect_same(ra, run_dem(p, c, *tap, nullptr, {nullptr, &*hook.snapshot}));
  }
}

TEST(DemCheckpoint, ASnapshotOfAnotherSceneIsRefused) {
  const DemParameters col = params({"scene.n_particles=8"});
  const DemParameters box = params({"scene.type=box3d", "scene.n_particles=20",
                                    "contact.contact_time=1e-4", "protocol.relax_max_time=0.005"});
  const auto tap = make_waveform(col.waveform, col.frequency, col.amplitude);
  AnyScene a = make_scene(col);
  Capture hook(10);
  EXPECT_THROW((void)run_dem(col, a, *tap, nullptr, {&hook, nullptr}), Stop);
  AnyScene b = make_scene(box);
  EXPECT_THROW((void)run_dem(box, b, *tap, nullptr, {nullptr, &*hook.snapshot}), InputError);
}

}  // namespace
}  // namespace tapdecay::dem
