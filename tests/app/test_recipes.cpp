// The recipes of docs/architecture.md, done as a user would, outside src/: a BSR kernel and a tap
// waveform defined here and registered with one line each run a case through the case file and
// run_case, like built-in ones.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "tapdecay/app/run.hpp"
#include "tapdecay/bsr/kernels/pure_bsr.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/tap.hpp"

namespace tapdecay {
namespace {

// A kernel of this file: pure_bsr's law under another name (so that the registered path can be
// compared bit for bit with the built-in one).
class PairLawCopy : public bsr::PureBsr {
 public:
  static constexpr std::string_view name = "pair_law_copy";
  static constexpr std::string_view summary = "pure_bsr's law, registered by a test";
  using PureBsr::PureBsr;
};
static_assert(bsr::Kernel<PairLawCopy>);

core::Case continuum_case(const std::string& kernel) {
  return core::Case::from_string(
      "", "recipe",
      {"scene.engine=bsr", "scene.n_particles=2", "contact.restitution=0.9",
       "tap.amplitude_over_d=0.5", "bsr.kernel=" + kernel, "output.write_file=false"});
}

TEST(Recipes, AKernelDefinedOutsideSrcRunsACaseOnceRegistered) {
  EXPECT_THROW(continuum_case("pair_law_copy"), InputError);  // not a choice yet
  bsr::register_kernel<PairLawCopy>();                        // the one registry line
  const app::RunRecord mine = app::run_case(continuum_case("pair_law_copy"), {});
  const app::RunRecord builtin = app::run_case(continuum_case("pure_bsr"), {});
  ASSERT_EQ(mine.status, "at_rest");
  EXPECT_EQ(mine.tau_r, builtin.tau_r);  // the same law on the same grid: bit for bit
  EXPECT_EQ(mine.cvode_steps, builtin.cvode_steps);
  EXPECT_EQ(bsr::kernel_summary("pair_law_copy"), PairLawCopy::summary);
  // On the Eulerian grid too: the registry instantiates both discretisations. One cell per d does
  // not resolve this column (its Eq. 17 budget is off by 4e5 E0, which bsr.max_budget_error would
  // stop): the registry's two paths are compared, not the physics.
  const auto eulerian = [](const std::string& k) {
    return app::run_case(continuum_case(k)
                             .with("bsr.discretisation", std::string("eulerian"))
                             .with("bsr.kernel", k)
                             .with("bsr.max_budget_error", 1e300),
                         {});
  };
  EXPECT_EQ(eulerian("pair_law_copy").tau_r, eulerian("pure_bsr").tau_r);
}

// A waveform of this file: the base stays still and the bed starts with v0 = f A (not the
// built-in launch_velocity's 2 pi f A, so that the factory's arguments are seen to arrive).
class SlowLaunch final : public core::Waveform {
 public:
  SlowLaunch(double frequency, double amplitude) : v0_(frequency * amplitude) {}
  double position(double) const override { return 0.0; }
  double velocity(double) const override { return 0.0; }
  double acceleration(double) const override { return 0.0; }
  double end_time() const override { return 0.0; }
  double peak_velocity() const override { return v0_; }
  double max_position() const override { return 0.0; }
  double initial_bed_velocity() const override { return v0_; }

 private:
  double v0_;
};

TEST(Recipes, AWaveformDefinedOutsideSrcRunsACaseOnceRegistered) {
  const std::vector<std::string> sets = {"scene.n_particles=1",      "contact.restitution=0.9",
                                         "tap.frequency=30",         "tap.amplitude_over_d=2",
                                         "tap.waveform=slow_launch", "output.write_file=false"};
  EXPECT_THROW(core::Case::from_string("", "recipe", sets), InputError);  // not a choice yet
  core::register_waveform(                                                // the one registry line
      "slow_launch", [](double f, double a) { return std::make_unique<SlowLaunch>(f, a); },
      "a launch at f A (test)");
  const app::RunRecord r = app::run_case(core::Case::from_string("", "recipe", sets), {});
  ASSERT_EQ(r.status, "at_rest");
  const double v0 = 30.0 * 2.0 * 0.005, g = 9.81, eps = 0.9;
  EXPECT_DOUBLE_EQ(r.v_peak, v0);  // E0 and the theory take the waveform's own v_peak
  // Closed form of a ball launched at v0 from a base at rest: flights 2 v0 eps^k / g until the
  // energy 1/2 m (v0 eps^K)^2 is below 1e-5 E0, at the K-th impact (contacts of t_c = 1e-5 s add
  // K t_c, 0.1 %).
  const int K = static_cast<int>(std::ceil(std::log(1e-5) / (2.0 * std::log(eps))));
  const double tau = 2.0 * v0 / g * (1.0 - std::pow(eps, K)) / (1.0 - eps);
  EXPECT_NEAR(r.tau_r / tau, 1.0, 5e-3);
}

}  // namespace
}  // namespace tapdecay
