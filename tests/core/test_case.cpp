// The case loader (include/tapdecay/core/case.hpp): strict validation that reports every problem at
// once, each naming the key and what is allowed; --set overrides; [sweep.vary]; the derived default
// of contact.wall_restitution; the resolved TOML that every output stores.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::core {
namespace {

using Sets = std::vector<std::string>;

// The problems of a case that must fail to load; an empty list (and a test failure) if it loads.
std::vector<std::string> problems(std::string_view toml, const Sets& sets = {}) {
  try {
    (void)Case::from_string(toml, "test.toml", sets);
  } catch (const InputError& e) {
    return e.problems();
  }
  ADD_FAILURE() << "the case loaded without an InputError:\n" << toml;
  return {};
}

// The single problem of a case that must fail with exactly one.
std::string problem(std::string_view toml, const Sets& sets = {}) {
  const auto p = problems(toml, sets);
  EXPECT_EQ(p.size(), 1u);
  std::string all;
  for (const auto& s : p) all += s + "\n";
  return all;
}

::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << part << "' not found in:\n" << text;
}

std::string allowed(std::string_view key) {
  const KeySpec* spec = find_key(key);
  EXPECT_NE(spec, nullptr) << key;
  return spec ? spec->allowed() : std::string();
}

// ---------------------------------------------------------------------------------------------
// Unknown keys

TEST(CaseUnknownKey, NamesTheKeyAndSuggestsTheNearest) {
  const std::string p = problem("[contact]\nrestitutin = 0.5\n");
  EXPECT_TRUE(contains(p, "'contact.restitutin'"));
  EXPECT_TRUE(contains(p, "did you mean 'contact.restitution'"));
}

TEST(CaseUnknownKey, MisspelledLeafInAnotherTable) {
  const std::string p = problem("[particles]\ndiametr = 0.004\n");
  EXPECT_TRUE(contains(p, "'particles.diametr'"));
  EXPECT_TRUE(contains(p, "did you mean 'particles.diameter'"));
}

TEST(CaseUnknownKey, RightLeafInTheWrongTableSuggestsTheRightTable) {
  const std::string p = problem("[tap]\nrestitution = 0.5\n");
  EXPECT_TRUE(contains(p, "'tap.restitution'"));
  EXPECT_TRUE(contains(p, "did you mean 'contact.restitution'"));
}

TEST(CaseUnknownKey, UnknownTableAndDottedTopLevelKey) {
  EXPECT_TRUE(contains(problem("[contacts]\nrestitution = 0.5\n"), "'contacts.restitution'"));
  EXPECT_TRUE(contains(problem("[contacts]\nrestitution = 0.5\n"), "'contact.restitution'"));
  // A dotted key at the top level is the same key as in its table.
  const Case c = Case::from_string("contact.restitution = 0.6\n", "test.toml");
  EXPECT_EQ(c.real("contact.restitution"), 0.6);
}

TEST(CaseUnknownKey, NearestKeyAndFindKey) {
  EXPECT_EQ(nearest_key("contact.restitutin"), "contact.restitution");
  EXPECT_EQ(nearest_key("particles.diametr"), "particles.diameter");
  EXPECT_EQ(nearest_key("tap.restitution"), "contact.restitution");
  EXPECT_EQ(nearest_key("scene.n_particle"), "scene.n_particles");
  EXPECT_EQ(find_key("contact.restitutin"), nullptr);
  ASSERT_NE(find_key("contact.restitution"), nullptr);
  EXPECT_EQ(find_key("contact.restitution")->path, "contact.restitution");
}

// ---------------------------------------------------------------------------------------------
// Types

TEST(CaseType, StringForARealNamesKeyAndTypes) {
  const std::string p = problem("[contact]\nrestitution = \"high\"\n");
  EXPECT_TRUE(contains(p, "contact.restitution"));
  EXPECT_TRUE(contains(p, "expected a real number"));
  EXPECT_TRUE(contains(p, "string"));
}

TEST(CaseType, RealForAnIntegerIsRejected) {
  const std::string p = problem("[scene]\nn_particles = 2.5\n");
  EXPECT_TRUE(contains(p, "scene.n_particles"));
  EXPECT_TRUE(contains(p, "expected an integer"));
  EXPECT_TRUE(contains(p, "real"));
  // Even an integral real: integer keys are strict.
  EXPECT_TRUE(contains(problem("[scene]\nn_particles = 3.0\n"), "expected an integer"));
}

TEST(CaseType, IntegerIsAcceptedForAReal) {
  const Case c = Case::from_string("[contact]\nrestitution = 1\n[scene]\ngravity = 10\n", "t");
  ASSERT_TRUE(std::holds_alternative<double>(c.value("contact.restitution")));
  EXPECT_EQ(c.real("contact.restitution"), 1.0);
  EXPECT_EQ(c.real("scene.gravity"), 10.0);
}

TEST(CaseType, BooleanStringAndArrayMismatches) {
  EXPECT_TRUE(contains(problem("[integrator]\nallow_unstable = \"yes\"\n"), "expected a boolean"));
  EXPECT_TRUE(contains(problem("[integrator]\nallow_unstable = 1\n"), "expected a boolean"));
  EXPECT_TRUE(contains(problem("[tap]\nwaveform = 3\n"), "expected a string"));
  const std::string p = problem("[contact]\nrestitution = [0.5, 0.6]\n");
  EXPECT_TRUE(contains(p, "contact.restitution"));
  EXPECT_TRUE(contains(p, "array"));
}

// ---------------------------------------------------------------------------------------------
// Ranges and choices

TEST(CaseRange, OutOfRangeNamesKeyValueAndAllowedInterval) {
  const std::string above = problem("[contact]\nrestitution = 1.5\n");
  EXPECT_TRUE(contains(above, "contact.restitution"));
  EXPECT_TRUE(contains(above, "1.5"));
  EXPECT_TRUE(contains(above, allowed("contact.restitution")));
  const std::string zero = problem("[contact]\nrestitution = 0\n");
  EXPECT_TRUE(contains(zero, "contact.restitution"));
  EXPECT_TRUE(contains(zero, allowed("contact.restitution")));
  // The interval is open at 0 and closed at 1 (the exact number format is checked in
  // test_case_regressions.cpp).
  const std::string a = allowed("contact.restitution");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.front(), '(');
  EXPECT_EQ(a.back(), ']');
}

TEST(CaseRange, BoundsAreInclusiveOrExclusiveAsDeclared) {
  EXPECT_EQ(Case::from_string("[contact]\nrestitution = 1.0\n", "t").real("contact.restitution"),
            1.0);
  EXPECT_TRUE(contains(problem("[protocol]\nrest_threshold = 1.0\n"), "protocol.rest_threshold"));
  EXPECT_EQ(allowed("protocol.rest_threshold").back(), ')');
  EXPECT_EQ(
      Case::from_string("[output]\nsample_interval = 0.0\n", "t").real("output.sample_interval"),
      0.0);
  EXPECT_EQ(allowed("output.sample_interval").front(), '[');
}

TEST(CaseRange, IntegerRangeAndNonFiniteReals) {
  const std::string p = problem("[scene]\nn_particles = 0\n");
  EXPECT_TRUE(contains(p, "scene.n_particles"));
  EXPECT_TRUE(contains(p, allowed("scene.n_particles")));
  EXPECT_TRUE(contains(allowed("scene.n_particles"), "integer"));
  EXPECT_TRUE(contains(problem("[tap]\namplitude_over_d = inf\n"), "tap.amplitude_over_d"));
  EXPECT_TRUE(contains(problem("[contact]\nrestitution = nan\n"), "contact.restitution"));
}

TEST(CaseChoice, ListsTheAllowedValues) {
  const std::string p = problem("[scene]\ntype = \"box4d\"\n");
  EXPECT_TRUE(contains(p, "scene.type"));
  EXPECT_TRUE(contains(p, "box4d"));
  EXPECT_TRUE(contains(p, "column1d"));
  EXPECT_TRUE(contains(p, "slot2d, box3d"));
  const std::string w = problem("[tap]\nwaveform = \"square\"\n");
  for (const char* choice : {"half_sine", "raised_cosine", "launch_velocity"})
    EXPECT_TRUE(contains(w, choice));
  EXPECT_EQ(Case::from_string("[tap]\nwaveform = \"raised_cosine\"\n", "t").string("tap.waveform"),
            "raised_cosine");
}

// ---------------------------------------------------------------------------------------------
// Syntax and several problems

TEST(CaseSyntax, TomlSyntaxErrorIsAnInputError) {
  const auto p = problems("[contact\nrestitution = 0.5\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE(contains(p[0], "TOML syntax error"));
  EXPECT_TRUE(contains(problem("[contact]\nrestitution = \n"), "TOML syntax error"));
}

TEST(CaseSyntax, EveryProblemIsReportedAtOnce) {
  const std::string toml =
      "[contact]\nrestitutin = 0.5\ncontact_time = -1.0\n"
      "[scene]\nn_particles = 2.5\ntype = \"box4d\"\n";
  try {
    (void)Case::from_string(toml, "test.toml", {"tap.frequency=-3", "nonsense.key=1"});
    FAIL() << "loaded";
  } catch (const InputError& e) {
    const auto& p = e.problems();
    EXPECT_EQ(p.size(), 6u);
    const std::string what = e.what();
    for (const char* key : {"contact.restitutin", "contact.contact_time", "scene.n_particles",
                            "scene.type", "tap.frequency", "nonsense.key"})
      EXPECT_TRUE(contains(what, key));
    // what() is the problems, one per line.
    std::string joined;
    for (const auto& s : p) joined += (joined.empty() ? "" : "\n") + s;
    EXPECT_EQ(what, joined);
  }
}

// ---------------------------------------------------------------------------------------------
// --set overrides

TEST(CaseSet, OverridesOfEachType) {
  const Case c = Case::from_string(
      "[contact]\nrestitution = 0.5\n[scene]\nn_particles = 2\n", "t",
      {"contact.restitution=0.7", "scene.n_particles=3", "integrator.skip_free_flight=false",
       "tap.waveform=raised_cosine", "output.name=\"my_run\"",
       "output.directory=\"/tmp/some dir/x\"", "scene.gravity = 9"});
  EXPECT_EQ(c.real("contact.restitution"), 0.7);
  EXPECT_EQ(c.integer("scene.n_particles"), 3);
  EXPECT_FALSE(c.boolean("integrator.skip_free_flight"));
  EXPECT_EQ(c.string("tap.waveform"), "raised_cosine");
  EXPECT_EQ(c.string("output.name"), "my_run");
  EXPECT_EQ(c.string("output.directory"), "/tmp/some dir/x");
  EXPECT_EQ(c.real("scene.gravity"), 9.0);
}

TEST(CaseSet, LastOverrideWins) {
  const Case c = Case::from_string("", "t", {"contact.restitution=0.7", "contact.restitution=0.8"});
  EXPECT_EQ(c.real("contact.restitution"), 0.8);
}

TEST(CaseSet, BadOverridesAreReported) {
  const std::string unknown = problem("", {"contact.restitutin=0.5"});
  EXPECT_TRUE(contains(unknown, "'contact.restitutin'"));
  EXPECT_TRUE(contains(unknown, "'contact.restitution'"));
  const std::string list = problem("", {"contact.restitution=[0.5, 0.6]"});
  EXPECT_TRUE(contains(list, "contact.restitution"));
  EXPECT_TRUE(contains(list, "single value"));
  EXPECT_TRUE(contains(problem("", {"contact.restitution"}), "key=value"));
  EXPECT_TRUE(contains(problem("", {"=0.5"}), "key=value"));
  EXPECT_TRUE(contains(problem("", {"contact.restitution=2"}), allowed("contact.restitution")));
  // A bare word for a number key is a string, hence a type error, not a silent zero.
  EXPECT_TRUE(contains(problem("", {"contact.restitution=high"}), "expected a real number"));
  EXPECT_TRUE(contains(problem("", {"scene.type=box4d"}), "column1d"));
}

// ---------------------------------------------------------------------------------------------
// [sweep.vary]

TEST(CaseSweep, AxesFromTheFileAndPointCount) {
  const Case c = Case::from_string(
      "[sweep]\nensemble = 3\nperturbation = 1e-8\njobs = 2\n"
      "[sweep.vary]\n\"contact.restitution\" = [0.5, 0.9]\n\"scene.n_particles\" = [1, 2, 3]\n",
      "t");
  const SweepSpec& s = c.sweep();
  ASSERT_EQ(s.axes.size(), 2u);
  EXPECT_EQ(s.axes[0].key, "contact.restitution");
  EXPECT_EQ(s.axes[1].key, "scene.n_particles");
  EXPECT_EQ(s.axes[0].values, (std::vector<Value>{0.5, 0.9}));
  EXPECT_EQ(s.axes[1].values,
            (std::vector<Value>{std::int64_t{1}, std::int64_t{2}, std::int64_t{3}}));
  EXPECT_EQ(s.point_count(), 6u);
  EXPECT_EQ(s.ensemble, 3);
  EXPECT_EQ(s.perturbation, 1e-8);
  EXPECT_EQ(s.jobs, 2);
  EXPECT_EQ(SweepSpec{}.point_count(), 1u);
  EXPECT_EQ(Case::from_string("", "t").sweep().point_count(), 1u);
}

TEST(CaseSweep, IntegerElementsOfARealAxisAreReals) {
  const Case c = Case::from_string("[sweep.vary]\n\"tap.amplitude_over_d\" = [1, 0.5]\n", "t");
  ASSERT_EQ(c.sweep().axes.size(), 1u);
  EXPECT_EQ(c.sweep().axes[0].values, (std::vector<Value>{1.0, 0.5}));
}

TEST(CaseSweep, UnknownSweptKeySuggests) {
  const std::string p = problem("[sweep.vary]\n\"contact.restitutin\" = [0.5]\n");
  EXPECT_TRUE(contains(p, "sweep.vary"));
  EXPECT_TRUE(contains(p, "'contact.restitutin'"));
  EXPECT_TRUE(contains(p, "'contact.restitution'"));
}

TEST(CaseSweep, SweepKeysThemselvesCannotBeSwept) {
  EXPECT_TRUE(contains(problem("[sweep.vary]\n\"sweep.ensemble\" = [1, 2]\n"), "sweep.ensemble"));
}

TEST(CaseSweep, WrongElementTypeAndOutOfRangeElement) {
  const std::string type = problem("[sweep.vary]\n\"scene.n_particles\" = [1, \"two\"]\n");
  EXPECT_TRUE(contains(type, "sweep.vary"));
  EXPECT_TRUE(contains(type, "scene.n_particles"));
  EXPECT_TRUE(contains(type, "expected an integer"));
  const std::string range = problem("[sweep.vary]\n\"contact.restitution\" = [0.5, 1.5]\n");
  EXPECT_TRUE(contains(range, "contact.restitution"));
  EXPECT_TRUE(contains(range, "1.5"));
  EXPECT_TRUE(contains(range, allowed("contact.restitution")));
  // One problem per bad element.
  EXPECT_EQ(problems("[sweep.vary]\n\"contact.restitution\" = [0.0, 0.5, 1.5]\n").size(), 2u);
}

TEST(CaseSweep, EmptyListIsAnError) {
  const std::string p = problem("[sweep.vary]\n\"contact.restitution\" = []\n");
  EXPECT_TRUE(contains(p, "contact.restitution"));
  EXPECT_TRUE(contains(p, "empty"));
}

TEST(CaseSweep, ScalarIsAOneElementList) {
  const Case c = Case::from_string("[sweep.vary]\n\"contact.restitution\" = 0.6\n", "t");
  ASSERT_EQ(c.sweep().axes.size(), 1u);
  EXPECT_EQ(c.sweep().axes[0].values, (std::vector<Value>{0.6}));
  EXPECT_EQ(c.sweep().point_count(), 1u);
}

TEST(CaseSweep, VaryNotATable) {
  EXPECT_TRUE(contains(problem("[sweep]\nvary = [1, 2]\n"), "sweep.vary"));
}

TEST(CaseSweep, VaryBySet) {
  const Case c = Case::from_string(
      "", "t", {"sweep.vary.scene.n_particles=[1,2,3]", "sweep.vary.contact.restitution=0.7"});
  ASSERT_EQ(c.sweep().axes.size(), 2u);
  EXPECT_EQ(c.sweep().axes[0].key, "scene.n_particles");
  EXPECT_EQ(c.sweep().axes[0].values,
            (std::vector<Value>{std::int64_t{1}, std::int64_t{2}, std::int64_t{3}}));
  EXPECT_EQ(c.sweep().axes[1].key, "contact.restitution");
  EXPECT_EQ(c.sweep().axes[1].values, (std::vector<Value>{0.7}));
  // --set replaces the file's list of the same key.
  const Case r = Case::from_string("[sweep.vary]\n\"scene.n_particles\" = [4, 5]\n", "t",
                                   {"sweep.vary.scene.n_particles=[1,2,3]"});
  ASSERT_EQ(r.sweep().axes.size(), 1u);
  EXPECT_EQ(r.sweep().axes[0].values.size(), 3u);
  EXPECT_TRUE(contains(problem("", {"sweep.vary.scene.n_particle=[1,2]"}), "'scene.n_particles'"));
}

TEST(CaseSweep, WithoutSweepDropsTheAxes) {
  const Case c = Case::from_string(
      "[sweep]\nensemble = 4\n[sweep.vary]\n\"scene.n_particles\" = [1, 2]\n", "t");
  const Case one = c.without_sweep();
  EXPECT_TRUE(one.sweep().axes.empty());
  EXPECT_EQ(one.sweep().ensemble, 1);
  EXPECT_EQ(one.sweep().point_count(), 1u);
  EXPECT_EQ(c.sweep().axes.size(), 1u);  // the original is unchanged
}

// ---------------------------------------------------------------------------------------------
// The derived default: contact.wall_restitution follows contact.restitution

TEST(CaseDerived, WallRestitutionFollowsRestitutionWhenAbsent) {
  EXPECT_EQ(
      Case::from_string("[contact]\nrestitution = 0.6\n", "t").real("contact.wall_restitution"),
      0.6);
  EXPECT_EQ(
      Case::from_string("", "t", {"contact.restitution=0.7"}).real("contact.wall_restitution"),
      0.7);
  const Case d = Case::from_string("", "t");
  EXPECT_EQ(d.real("contact.wall_restitution"), d.real("contact.restitution"));
  EXPECT_EQ(d.real("contact.restitution"),
            std::get<double>(find_key("contact.restitution")->default_value));
}

TEST(CaseDerived, ExplicitWallRestitutionStays) {
  const Case c = Case::from_string("[contact]\nrestitution = 0.6\nwall_restitution = 0.9\n", "t");
  EXPECT_EQ(c.real("contact.wall_restitution"), 0.9);
  EXPECT_EQ(Case::from_string("", "t", {"contact.restitution=0.6", "contact.wall_restitution=0.8"})
                .real("contact.wall_restitution"),
            0.8);
}

TEST(CaseDerived, WithFollowsUnlessExplicit) {
  const Case follows = Case::from_string("[contact]\nrestitution = 0.6\n", "t");
  const Case a = follows.with("contact.restitution", Value{0.7});
  EXPECT_EQ(a.real("contact.restitution"), 0.7);
  EXPECT_EQ(a.real("contact.wall_restitution"), 0.7);
  EXPECT_EQ(follows.real("contact.wall_restitution"), 0.6);  // with() returns a copy

  const Case fixed =
      Case::from_string("[contact]\nrestitution = 0.6\nwall_restitution = 0.9\n", "t");
  EXPECT_EQ(fixed.with("contact.restitution", Value{0.7}).real("contact.wall_restitution"), 0.9);

  // Set through with() itself: explicit from then on.
  const Case w =
      follows.with("contact.wall_restitution", Value{0.8}).with("contact.restitution", Value{0.5});
  EXPECT_EQ(w.real("contact.wall_restitution"), 0.8);
  EXPECT_EQ(w.real("contact.restitution"), 0.5);
}

TEST(CaseWith, ValidatesLikeASet) {
  const Case c = Case::from_string("", "t");
  EXPECT_EQ(c.with("contact.restitution", Value{std::int64_t{1}}).real("contact.restitution"), 1.0);
  EXPECT_EQ(c.with("scene.n_particles", Value{std::int64_t{3}}).integer("scene.n_particles"), 3);
  EXPECT_THROW((void)c.with("contact.restitution", Value{1.5}), InputError);
  EXPECT_THROW((void)c.with("scene.n_particles", Value{2.0}), InputError);
  EXPECT_THROW((void)c.with("scene.type", Value{std::string("box4d")}), InputError);
  EXPECT_THROW((void)c.with("tap.waveform", Value{true}), InputError);
  try {
    (void)c.with("contact.restitutin", Value{0.5});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "'contact.restitution'"));
  }
  try {
    (void)c.with("contact.restitution", Value{1.5});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), allowed("contact.restitution")));
  }
}

// ---------------------------------------------------------------------------------------------
// The schema and the resolved case

TEST(CaseSchema, DefaultsHaveTheKeyTypeAndLieInRange) {
  const Case c = Case::from_string("", "t");
  std::set<std::string_view> seen;
  for (const auto& spec : schema()) {
    EXPECT_TRUE(seen.insert(spec.path).second) << "duplicate key " << spec.path;
    EXPECT_NE(spec.path.find('.'), std::string_view::npos) << spec.path;
    const Value& v = c.value(spec.path);
    const std::size_t want = spec.type == Type::boolean   ? 0
                             : spec.type == Type::integer ? 1
                             : spec.type == Type::real    ? 2
                                                          : 3;
    EXPECT_EQ(v.index(), want) << spec.path;
    EXPECT_EQ(spec.default_value.index(), want) << spec.path;
    if (!spec.default_from.empty()) {
      EXPECT_NE(find_key(spec.default_from), nullptr) << spec.path;
    } else {
      EXPECT_EQ(v, spec.default_value) << spec.path;
    }
    // The resolved default passes its own validation.
    EXPECT_NO_THROW((void)c.with(spec.path, v)) << spec.path;
    EXPECT_FALSE(spec.doc.empty()) << spec.path;
  }
  EXPECT_THROW((void)c.value("contact.nothing"), std::logic_error);
}

Case rich_case() {
  return Case::from_string(
      "[scene]\nn_particles = 3\ngravity = 9.80665\n"
      "[particles]\ndiameter = 0.004\n"
      "[contact]\nrestitution = 0.7\ncontact_time = 2.5e-5\nclip_attractive = true\n"
      "[tap]\nwaveform = \"raised_cosine\"\namplitude_over_d = 0.3\namplitude_relative_shift = "
      "-1e-9\n"
      "[protocol]\nmax_time = 1000\nrest_threshold = 0.1\n"
      "[bsr]\nkernel_parameters = \"a \\\"quoted\\\" \\\\ name\"\n"
      "[output]\nname = \"rich-run\"\ndirectory = \"/tmp/x y\"\n"
      "sample_interval = 0.0\n"
      "[sweep]\nensemble = 2\nperturbation = 3e-9\n"
      "[sweep.vary]\n\"contact.restitution\" = [0.5, 0.9]\n\"scene.n_particles\" = [1, 2, 3]\n"
      "\"tap.waveform\" = [\"half_sine\", \"launch_velocity\"]\n",
      "rich.toml");
}

void expect_same_case(const Case& a, const Case& b) {
  for (const auto& spec : schema()) EXPECT_EQ(a.value(spec.path), b.value(spec.path)) << spec.path;
  ASSERT_EQ(a.sweep().axes.size(), b.sweep().axes.size());
  for (std::size_t k = 0; k < a.sweep().axes.size(); ++k) {
    EXPECT_EQ(a.sweep().axes[k].key, b.sweep().axes[k].key);
    EXPECT_EQ(a.sweep().axes[k].values, b.sweep().axes[k].values) << a.sweep().axes[k].key;
  }
  EXPECT_EQ(a.sweep().ensemble, b.sweep().ensemble);
  EXPECT_EQ(a.sweep().perturbation, b.sweep().perturbation);
  EXPECT_EQ(a.sweep().jobs, b.sweep().jobs);
}

TEST(CaseToml, ResolvedTextRoundTrips) {
  const Case c = rich_case();
  EXPECT_EQ(c.string("bsr.kernel_parameters"), "a \"quoted\" \\ name");
  const std::string text = c.to_toml();
  const Case back = Case::from_string(text, "resolved.toml");
  expect_same_case(c, back);
  EXPECT_EQ(back.to_toml(), text);  // a fixed point
  // Every key is written.
  for (const auto& spec : schema()) {
    const std::string_view leaf = spec.path.substr(spec.path.find('.') + 1);
    EXPECT_TRUE(contains(text, std::string(leaf) + " = ")) << spec.path;
  }
}

TEST(CaseToml, DefaultCaseAndAwkwardRealsRoundTrip) {
  const Case d = Case::from_string("", "t");
  expect_same_case(d, Case::from_string(d.to_toml(), "t"));
  // Reals that need all 17 digits, tiny, huge and integral values.
  const Case c = Case::from_string("", "t",
                                   {"contact.restitution=0.1234567890123456789",
                                    "scene.gravity=1000", "protocol.relax_kinetic_tol=4.9e-300",
                                    "protocol.max_time=1e7", "contact.contact_time=3e-5"});
  const Case back = Case::from_string(c.to_toml(), "t");
  expect_same_case(c, back);
  EXPECT_EQ(back.real("protocol.relax_kinetic_tol"), 4.9e-300);
}

TEST(CaseToml, FormatValueIsATomlLiteral) {
  EXPECT_EQ(format_value(Value{true}), "true");
  EXPECT_EQ(format_value(Value{std::int64_t{-3}}), "-3");
  EXPECT_EQ(format_value(Value{2.0}), "2.0");
  EXPECT_EQ(format_value(Value{0.5}), "0.5");
  EXPECT_EQ(format_value(Value{std::string("a\"b\\c")}), "\"a\\\"b\\\\c\"");
}

// ---------------------------------------------------------------------------------------------
// Files

std::filesystem::path unique_temp(const std::string& stem) {
  std::random_device rd;
  return std::filesystem::temp_directory_path() /
         (stem + "_" + std::to_string(rd()) + "_" + std::to_string(rd()));
}

TEST(CaseFile, MissingFileIsAClearInputError) {
  const auto missing = unique_temp("tapdecay_no_such_case") / "case.toml";
  try {
    (void)Case::from_file(missing);
    FAIL() << "loaded a missing file";
  } catch (const InputError& e) {
    ASSERT_EQ(e.problems().size(), 1u);
    EXPECT_TRUE(contains(e.problems()[0], missing.string()));
    EXPECT_TRUE(contains(e.problems()[0], "cannot open"));
  }
}

TEST(CaseFile, FromFileNamesTheFileAndAppliesOverrides) {
  const auto dir = unique_temp("tapdecay_case_test");
  std::filesystem::create_directories(dir);
  const auto file = dir / "my_case.toml";
  {
    std::ofstream out(file);
    out << "[contact]\nrestitution = 0.6\n[scene]\nn_particles = 2\n";
  }
  const Case c = Case::from_file(file, {"scene.n_particles=3"});
  EXPECT_EQ(c.source(), file.string());
  EXPECT_EQ(c.real("contact.restitution"), 0.6);
  EXPECT_EQ(c.integer("scene.n_particles"), 3);
  {
    std::ofstream out(file);
    out << "[contact]\nrestitutin = 0.6\n";
  }
  try {
    (void)Case::from_file(file);
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), file.string()));  // the problem says where
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tapdecay::core
