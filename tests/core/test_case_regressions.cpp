// Regression tests for case-loader bugs (each comment says which).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::core {
namespace {

std::vector<std::string> problems(std::string_view toml,
                                  const std::vector<std::string>& sets = {}) {
  try {
    (void)Case::from_string(toml, "test.toml", sets);
  } catch (const InputError& e) {
    return e.problems();
  }
  ADD_FAILURE() << "the case loaded without an InputError:\n" << toml;
  return {};
}

// case.hpp documents KeySpec::allowed() as "(0, 1]", "one of: a, b"; the code gives "(0.0, 1.0]"
// (fmt_real appends ".0" to integral bounds) and "one of a, b".
TEST(CaseKnownBugs, AllowedTextMatchesTheDocumentedFormat) {
  EXPECT_EQ(find_key("contact.restitution")->allowed(), "(0, 1]");
  EXPECT_EQ(find_key("tap.waveform")->allowed(),
            "one of: half_sine, raised_cosine, launch_velocity");
  const auto above = problems("[contact]\nrestitution = 1.5\n");
  ASSERT_EQ(above.size(), 1u);
  EXPECT_NE(above[0].find("(0, 1]"), std::string::npos) << above[0];
  const auto zero = problems("[contact]\nrestitution = 0\n");
  ASSERT_EQ(zero.size(), 1u);
  EXPECT_NE(zero[0].find("(0, 1]"), std::string::npos) << zero[0];
}

// Sweeping a sweep.* key is refused with "did you mean 'sweep.ensemble'?": the suggestion is the
// key the user wrote. The message should say that sweep keys cannot be swept.
TEST(CaseKnownBugs, SweptSweepKeyDoesNotSuggestItself) {
  const auto p = problems("[sweep.vary]\n\"sweep.ensemble\" = [1, 2]\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].find("did you mean 'sweep.ensemble'"), std::string::npos) << p[0];
}

// In TOML, `scene.n_particles = [1, 2]` under [sweep.vary] is a dotted key (a table scene with a
// key n_particles). The loader takes only quoted keys there and reports "unknown key 'scene'; did
// you mean 'scene.type'?", while dotted keys work everywhere else in a case file.
TEST(CaseKnownBugs, DottedKeysInSweepVary) {
  const Case c = Case::from_string("[sweep.vary]\nscene.n_particles = [1, 2]\n", "t");
  ASSERT_EQ(c.sweep().axes.size(), 1u);
  EXPECT_EQ(c.sweep().axes[0].key, "scene.n_particles");
}

// format_value() escapes only " and \: a string with a newline (legal in a case file as "\n") is
// written raw into a basic string, and the resolved text stored in every run file is not valid
// TOML.
TEST(CaseKnownBugs, StringWithControlCharactersRoundTrips) {
  const Case c = Case::from_string("[bsr]\nkernel_parameters = \"two\\nlines\\u0001\"\n", "t");
  ASSERT_EQ(c.string("bsr.kernel_parameters"), "two\nlines\x01");
  const Case back = Case::from_string(c.to_toml(), "resolved");
  EXPECT_EQ(back.string("bsr.kernel_parameters"), c.string("bsr.kernel_parameters"));
}

}  // namespace
}  // namespace tapdecay::core
