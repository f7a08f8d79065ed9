// The recipes of docs/architecture.md, done as a user would, outside src/: a BSR kernel defined
// here and registered with one line runs a case through the case file and run_case, like a
// built-in one.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tapdecay/app/run.hpp"
#include "tapdecay/bsr/kernels/pure_bsr.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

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
  // On the Eulerian grid too: the registry instantiates both discretisations.
  const auto eulerian = [](const std::string& k) {
    return app::run_case(
        continuum_case(k).with("bsr.discretisation", std::string("eulerian")).with("bsr.kernel", k),
        {});
  };
  EXPECT_EQ(eulerian("pair_law_copy").tau_r, eulerian("pure_bsr").tau_r);
}

}  // namespace
}  // namespace tapdecay
