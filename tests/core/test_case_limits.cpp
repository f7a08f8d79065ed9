// Hostile input to the case loader (src/core/case.cpp): limits checked before the TOML parser sees
// a text, files that are not case files, --set values that are not one value, ranges that let
// non-finite numbers through and run names that would leave output.directory. One test per
// finding; each failed before the fix (a crash, a silent default, or a value accepted).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::core {
namespace {

namespace fs = std::filesystem;

std::string problem_text(const std::string& toml, const std::vector<std::string>& sets = {}) {
  try {
    (void)Case::from_string(toml, "test.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "loaded without an InputError:\n" << toml.substr(0, 200);
  return "";
}

std::string file_problem(const fs::path& file) {
  try {
    (void)Case::from_file(file);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "loaded " << file;
  return "";
}

::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << part << "' not in:\n" << text;
}

fs::path temp_dir() {
  std::random_device rd;
  const fs::path d = fs::temp_directory_path() /
                     ("tapdecay_limits_" + std::to_string(rd()) + "_" + std::to_string(rd()));
  fs::create_directories(d);
  return d;
}

// Deep nesting crashed the parser (stack overflow at depth ~6000 for arrays, ~4000 for inline
// tables) and took > 20 s at depth 10^5; files that are no case files were read without bound
// (/dev/zero) or taken as empty (/proc/self/mem); NUL and invalid UTF-8 reached the parser.
TEST(CaseLimits, ParserLimitsAndFilesThatAreNoCaseFiles) {
  const std::size_t deep = 100000;
  const auto start = std::chrono::steady_clock::now();
  const std::string arrays = problem_text("x = " + std::string(deep, '[') + std::string(deep, ']'));
  const std::string tables = [&] {
    std::string t = "x = ";
    for (std::size_t i = 0; i < deep; ++i) t += "{a = ";
    return problem_text(t + "1" + std::string(deep, '}'));
  }();
  std::string key = "a";
  for (std::size_t i = 0; i < deep / 2; ++i) key += ".a";
  const std::string dotted = problem_text(key + " = 1\n");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  EXPECT_TRUE(contains(arrays, "nested deeper than 64 levels"));
  EXPECT_TRUE(contains(tables, "nested deeper than 64 levels"));
  EXPECT_TRUE(contains(dotted, "more than 64 parts"));
  // Brackets inside strings and comments are text, not nesting; 64 levels reach the loader.
  const std::string many(200, '[');
  EXPECT_NO_THROW((void)Case::from_string(
      "# " + many + "\n[output]\nname = \"x\" # " + many + "\n[bsr]\nkernel_parameters = '" + many +
          "'\nwall_parameters = \"\"\"\n" + many + "\\\"\"\"\"\n",
      "strings.toml"));
  const std::string at_limit = problem_text("x = " + std::string(64, '[') + std::string(64, ']'));
  EXPECT_TRUE(contains(at_limit, "unknown key 'x'"));
  EXPECT_TRUE(
      contains(problem_text("x = " + std::string(65, '[') + std::string(65, ']')), "64 levels"));
  EXPECT_TRUE(contains(problem_text(std::string("[output]\nname = \"a\0b\"\n", 22)), "NUL byte"));
  EXPECT_TRUE(contains(problem_text("[output]\nname = \"\xff\xfe\"\n"), "invalid UTF-8 at line 2"));
  EXPECT_TRUE(
      contains(problem_text("[output]\nname = \"\xc0\xaf\"\n"), "invalid UTF-8"));  // overlong
  EXPECT_TRUE(contains(problem_text(std::string(kMaxCaseBytes + 1, '#')), "larger than 4 MiB"));

  EXPECT_TRUE(contains(file_problem("/dev/zero"), "is not a regular file"));
  EXPECT_TRUE(contains(file_problem("/proc/self/mem"), "cannot read case file '/proc/self/mem'"));
  const fs::path dir = temp_dir();
  EXPECT_TRUE(contains(file_problem(dir), "is a directory"));
  {
    std::ofstream big(dir / "big.toml");
    big << std::string(kMaxCaseBytes + 1, '#');
  }
  EXPECT_TRUE(contains(file_problem(dir / "big.toml"), "is larger than 4 MiB"));
  fs::remove_all(dir);

  // Every case of cases/ still loads.
  int cases = 0;
  for (const auto& e : fs::directory_iterator(fs::path(TAPDECAY_SOURCE_DIR) / "cases"))
    if (e.path().extension() == ".toml") {
      EXPECT_NO_THROW((void)Case::from_file(e.path())) << e.path();
      ++cases;
    }
  EXPECT_GT(cases, 10);
}

// A --set value that is not TOML fell back to a bare string (output.name="a gave the file
// "a.h5), text after the value was dropped, and --set errors blamed the case file; `scene = 5`
// was "unknown key 'scene'".
TEST(CaseLimits, SetTakesOneValueAndBlamesItself) {
  EXPECT_TRUE(contains(problem_text("", {"output.name=\"a"}), "--set \"output.name=\\\"a\""));
  EXPECT_TRUE(contains(problem_text("", {"output.name=\"a"}), "not a TOML value"));
  EXPECT_TRUE(contains(problem_text("", {"scene.gravity=1 2"}), "--set"));
  EXPECT_TRUE(
      contains(problem_text("", {"scene.n_particles=1\nscene.gravity=2"}), "text after the value"));
  EXPECT_TRUE(contains(problem_text("", {"output.name=[a"}), "not a TOML value"));
  const std::string range = problem_text("", {"contact.restitution=2"});
  EXPECT_TRUE(contains(range, "--set \"contact.restitution=2\": contact.restitution = 2.0"));
  const std::string unknown = problem_text("", {"contact.restitutin=0.5"});
  EXPECT_TRUE(contains(unknown, "--set"));
  EXPECT_FALSE(contains(unknown, "test.toml"));
  // Bare words stay strings; quoted strings and TOML values work as before.
  const Case c = Case::from_string("", "t",
                                   {"tap.waveform=raised_cosine", "output.directory=/tmp/a-b_c.d",
                                    "output.name=\"x\"", "output.name = y ", "scene.gravity=9"});
  EXPECT_EQ(c.string("tap.waveform"), "raised_cosine");
  EXPECT_EQ(c.string("output.directory"), "/tmp/a-b_c.d");
  EXPECT_EQ(c.string("output.name"), "y");
  EXPECT_EQ(c.real("scene.gravity"), 9.0);
  // A scalar where a table of keys is expected, and a table where a value is expected.
  const std::string scene = problem_text("scene = 5\n");
  EXPECT_TRUE(contains(scene, "'scene' in test.toml is a table of keys (scene.type, scene.engine"));
  EXPECT_TRUE(contains(scene, "not a value"));
  EXPECT_TRUE(contains(problem_text("", {"scene=5"}), "'scene' is a table of keys"));
  EXPECT_TRUE(contains(problem_text("[contact.restitution]\n"),
                       "contact.restitution: expected a real number, got a table"));
}

// contact_time 5e-324, diameter or density 1e-300, frequency 5e-324 passed validation and ended
// in NaN; now every real key has a finite, physically meaningful range.
TEST(CaseLimits, RealKeysHaveFiniteMeaningfulRanges) {
  for (const char* set :
       {"contact.contact_time=5e-324", "particles.diameter=1e-300", "particles.density=1e-300",
        "tap.frequency=5e-324", "scene.gravity=1e-300", "integrator.dt_over_tc=1e-300",
        "tap.amplitude_over_d=1e-300", "protocol.max_time=1e-300",
        "coarse_grain.spacing_over_d=1e-300", "bsr.rtol=5e-324"}) {
    const std::string p = problem_text("", {set});
    const std::string key = std::string(set).substr(0, std::string(set).find('='));
    EXPECT_TRUE(contains(p, key + " = ")) << set;
    EXPECT_TRUE(contains(p, "is out of range: allowed " + find_key(key)->allowed())) << set;
  }
  for (const auto& spec : schema())
    if (spec.type == Type::real) {
      EXPECT_TRUE(std::isfinite(spec.min) && std::isfinite(spec.max)) << spec.path;
    }
  EXPECT_EQ(find_key("contact.contact_time")->allowed(), "[1e-09, 1]");
  EXPECT_EQ(find_key("particles.diameter")->allowed(), "[1e-06, 10]");
  EXPECT_EQ(find_key("particles.density")->allowed(), "[1, 1e+05]");
  EXPECT_EQ(find_key("tap.frequency")->allowed(), "[0.001, 1e+05]");
}

// A NUL in output.name left one file holding the summary written over the data; "../../x",
// "s/../../y" and absolute names wrote outside output.directory; newlines reached file names.
TEST(CaseLimits, OutputNameIsASafeFileName) {
  for (const std::string& name :
       {std::string("a\\u0000b"), std::string("../../x"), std::string("s/../../y"),
        std::string("/tmp/abs"), std::string("two\\nlines"), std::string(".hidden"),
        std::string("a b"), std::string(201, 'n')}) {
    const std::string p = problem_text("[output]\nname = \"" + name + "\"\n");
    EXPECT_TRUE(contains(p, "output.name = ")) << name;
    EXPECT_TRUE(contains(p, "letters, digits and . _ - only, not starting with '.', at most 200"))
        << name;
  }
  EXPECT_TRUE(contains(problem_text("", {"output.name=a/../x"}), "'/'"));
  EXPECT_EQ(Case::from_string("[output]\nname = \"fig7_tc1e-5.mu-1\"\n", "t").string("output.name"),
            "fig7_tc1e-5.mu-1");
  EXPECT_EQ(Case::from_string("", "t", {"output.name=" + std::string(200, 'n')})
                .string("output.name")
                .size(),
            200u);
  EXPECT_TRUE(contains(problem_text("[output]\ndirectory = \"a\\nb\"\n"),
                       "output.directory = \"a\\nb\" holds a control character"));
  EXPECT_TRUE(contains(problem_text("[output]\ndirectory = \"a\\u0000b\"\n"), "control character"));
  // A sweep axis and Case::with go through the same check.
  EXPECT_TRUE(contains(problem_text("[sweep.vary]\n\"output.name\" = [\"ok\", \"../no\"]\n"),
                       "output.name"));
  EXPECT_THROW((void)Case::from_string("", "t").with("output.name", Value{std::string("a/b")}),
               InputError);
}

// A sweep's point count wrapped around (the product of the axes' lengths in size_t).
TEST(CaseLimits, PointCountSaturates) {
  SweepSpec s;
  for (int k = 0; k < 5; ++k) s.axes.push_back({"x", std::vector<Value>(1u << 16, Value{1.0})});
  EXPECT_EQ(s.point_count(), std::numeric_limits<std::size_t>::max());
  s.axes.resize(2);
  EXPECT_EQ(s.point_count(), std::size_t{1} << 32);
}

}  // namespace
}  // namespace tapdecay::core
