// The key registry: a module's key table and a registry of choices registered at run time (here a
// fake module defined in this file), and the generated key table of docs/cases.md.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tapdecay/app/keys.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::core {
namespace {

// The fake module's registry of flavours: names are added at run time.
std::vector<std::string>& flavours() {
  static std::vector<std::string> names{"vanilla"};
  return names;
}

std::vector<KeySpec> fake_keys() {
  return {
      choice_key(
          "fake.flavour", "vanilla", [] { return flavours(); }, "The flavour."),
      real_key("fake.scoop_mass", 0.1, 0.0, 1.0, true, false, "kg", "Mass of a scoop."),
      integer_key("fake.scoops", 2, 1, 5, "Scoops per cone."),
  };
}

// Registers the fake table for one test, and removes it again.
struct FakeModule {
  FakeModule() { register_keys(fake_keys()); }
  ~FakeModule() {
    unregister_keys("fake");
    flavours() = {"vanilla"};
  }
};

std::vector<std::string> problems(std::string_view toml) {
  try {
    (void)Case::from_string(toml, "t.toml");
  } catch (const InputError& e) {
    return e.problems();
  }
  ADD_FAILURE() << "the case loaded without an InputError:\n" << toml;
  return {};
}

TEST(KeyRegistry, AFakeModulesKeysLoadWithTheirDefaultsAndRanges) {
  const FakeModule fake;
  const Case c = Case::from_string("[fake]\nscoops = 3\n", "t.toml");
  EXPECT_EQ(c.integer("fake.scoops"), 3);
  EXPECT_EQ(c.real("fake.scoop_mass"), 0.1);
  EXPECT_EQ(c.string("fake.flavour"), "vanilla");
  EXPECT_EQ(c.real("contact.restitution"), 0.98);  // the registered modules' keys are still there
  // Appended after the registered tables, in its own section.
  const std::string text = c.to_toml();
  EXPECT_NE(text.find("\n[fake]\nflavour = \"vanilla\"\nscoop_mass = 0.1\nscoops = 3\n"),
            std::string::npos)
      << text;
  const auto p = problems("[fake]\nscoops = 6\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "fake.scoops = 6 is out of range: allowed [1, 5] (integer)");
}

TEST(KeyRegistry, AChoiceRegisteredAtRunTimeIsAccepted) {
  const FakeModule fake;
  const auto before = problems("[fake]\nflavour = \"pistachio\"\n");
  ASSERT_EQ(before.size(), 1u);
  EXPECT_EQ(before[0], "fake.flavour = \"pistachio\" is not allowed: one of: vanilla");
  flavours().push_back("pistachio");  // registered after the key table, before the case is loaded
  EXPECT_EQ(Case::from_string("[fake]\nflavour = \"pistachio\"\n", "t").string("fake.flavour"),
            "pistachio");
  EXPECT_EQ(find_key("fake.flavour")->allowed(), "one of: vanilla, pistachio");
  EXPECT_EQ(Case::from_string("", "t", {"fake.flavour=pistachio"}).string("fake.flavour"),
            "pistachio");
  const auto sweep =
      Case::from_string("[sweep.vary]\n\"fake.flavour\" = [\"vanilla\", \"pistachio\"]\n", "t");
  EXPECT_EQ(sweep.sweep().point_count(), 2u);
}

TEST(KeyRegistry, MisspelledKeysOfAFakeModuleGetDidYouMean) {
  const FakeModule fake;
  const auto p = problems("[fake]\nscoop = 3\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "unknown key 'fake.scoop' in t.toml; did you mean 'fake.scoops'?");
  EXPECT_EQ(nearest_key("fake.flavor"), "fake.flavour");
  EXPECT_EQ(nearest_key("restitution.scoops"), "fake.scoops");
  EXPECT_EQ(problems("[contact]\nrestitutin = 0.9\n")[0],
            "unknown key 'contact.restitutin' in t.toml; did you mean 'contact.restitution'?");
}

TEST(KeyRegistry, UnregisteredKeysAreUnknownAgain) {
  { const FakeModule fake; }
  EXPECT_EQ(find_key("fake.scoops"), nullptr);
  const auto p = problems("[fake]\nscoops = 3\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("unknown key 'fake.scoops'"), std::string::npos) << p[0];
}

TEST(KeyRegistry, AKeyRegisteredTwiceIsRefused) {
  const FakeModule fake;
  EXPECT_THROW(register_keys({integer_key("fake.scoops", 1, 1, 5, "again")}), std::logic_error);
  EXPECT_THROW(register_keys({bool_key("contact.restitution", true, "taken")}), std::logic_error);
  EXPECT_EQ(find_key("fake.scoops")->doc, "Scoops per cone.");  // the first registration stays
  app::register_case_keys();                                    // a second assembly does nothing
  EXPECT_EQ(schema().size(), [] {
    std::size_t n = 3;
    for (const auto& t : app::case_key_tables()) n += t.size();
    return n;
  }());
}

// The resolved case lists the sections in the order of app::case_key_tables() (the `case`
// attribute of every run file depends on it).
TEST(KeyRegistry, SectionsOfTheResolvedCaseInTheirDocumentedOrder) {
  std::vector<std::string> sections;
  std::istringstream in(Case::from_string("", "t").to_toml());
  for (std::string line; std::getline(in, line);)
    if (line.starts_with("[")) sections.push_back(line);
  EXPECT_EQ(sections, (std::vector<std::string>{"[scene]", "[particles]", "[contact]", "[tap]",
                                                "[protocol]", "[integrator]", "[walls]",
                                                "[packing]", "[neighbour]", "[parallel]", "[bsr]",
                                                "[output]", "[coarse_grain]", "[sweep]"}));
}

// docs/cases.md ends with the key table generated from the registry; regenerate it as that file
// says when a key changes.
TEST(KeyRegistry, TheKeyTableOfDocsCasesIsUpToDate) {
  std::ifstream in(std::string(TAPDECAY_SOURCE_DIR) + "/docs/cases.md");
  ASSERT_TRUE(in) << "docs/cases.md not found";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string marker =
      "<!-- generated by `tapdecay schema --markdown`: do not edit below -->\n";
  const auto at = doc.find(marker);
  ASSERT_NE(at, std::string::npos) << "the marker line is missing from docs/cases.md";
  EXPECT_EQ(doc.substr(at + marker.size()), schema_markdown())
      << "docs/cases.md is stale: regenerate its key table (docs/cases.md, section Every key)";
}

}  // namespace
}  // namespace tapdecay::core
