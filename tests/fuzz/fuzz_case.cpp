// A mutation fuzzer for the case loader and --set (docs/cases.md, "Bad input"): each mutant of a
// seed case (the files of cases/) is loaded with Case::from_string and, if it loads, cross-checked
// with app::validate_case, as `tapdecay check` does. Every mutant must load or be refused with an
// InputError; any other exception, a mutant slower than --max-seconds, and (built with
// -DTAPDECAY_SANITIZE=ON) any AddressSanitizer/UBSan report is a finding. Deterministic for a given
// --seed. Findings are saved as fuzz_finding_I.toml in the working folder (--set overrides as
// trailing comments), the mutant being checked as fuzz_last.toml.
//   fuzz_case --seeds cases --count 10000 [--seed 1] [--max-seconds 5] [--verbose]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tapdecay/app/keys.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"

namespace {

using namespace tapdecay;

// Tokens a mutation inserts: TOML syntax, extreme numbers, and the schema's own key names.
std::vector<std::string> dictionary() {
  std::vector<std::string> d = {"[",
                                "]",
                                "{",
                                "}",
                                "=",
                                "\"",
                                "'",
                                "\"\"\"",
                                "'''",
                                "\n",
                                "#",
                                ",",
                                ".",
                                "[[",
                                "]]",
                                "\\",
                                "\\u0000",
                                "\\n",
                                "nan",
                                "inf",
                                "-inf",
                                "1e308",
                                "1e-308",
                                "5e-324",
                                "-0.0",
                                "0",
                                "-1",
                                "1e9",
                                "100000",
                                "true",
                                "false",
                                "\"\"",
                                "[]",
                                "{}",
                                "[sweep.vary]",
                                "[sweep]",
                                "ensemble = 1000",
                                "9223372036854775807",
                                "-9223372036854775808",
                                "1979-05-27T07:32:00Z",
                                "\"../../x\"",
                                "\"/tmp/x\"",
                                "\xff",
                                "\xc3",
                                "\r\n"};
  for (const auto& k : core::schema()) {
    const std::string path(k.path);
    d.push_back(path);
    d.push_back(fmt::format("{} = ", path));
    d.push_back(fmt::format("\"{}\" = [1, 2]\n", path));
  }
  return d;
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed), dict_(dictionary()) {}

  std::string mutate(std::string s) {
    const std::size_t n = 1 + pick(6);
    for (std::size_t i = 0; i < n; ++i) mutate_once(s);
    return s;
  }

  // A --set override: key=value from the schema, then mutated a little.
  std::string override_text() {
    std::string s = dict_[pick(dict_.size())];
    if (s.find('=') == std::string::npos) s += "=" + dict_[pick(dict_.size())];
    if (pick(2)) mutate_once(s);
    return s;
  }

  std::size_t pick(std::size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }

 private:
  void mutate_once(std::string& s) {
    const std::size_t at = pick(s.size() + 1);
    switch (pick(7)) {
      case 0:  // flip a byte
        if (!s.empty()) s[std::min(at, s.size() - 1)] ^= static_cast<char>(1 << pick(8));
        break;
      case 1:  // delete a range
        if (!s.empty()) s.erase(std::min(at, s.size() - 1), 1 + pick(16));
        break;
      case 2:  // duplicate a range
        if (!s.empty()) {
          const std::size_t from = pick(s.size());
          s = s.substr(0, at) + s.substr(from, 1 + pick(64)) + s.substr(at);
        }
        break;
      case 3:  // insert a token
      case 4:
        s = s.substr(0, at) + dict_[pick(dict_.size())] + s.substr(at);
        break;
      case 5: {  // replace a number by an extreme
        const auto digit = s.find_first_of("0123456789", at);
        if (digit != std::string::npos) {
          const auto end = s.find_first_not_of("0123456789.eE+-", digit);
          static const char* extremes[] = {"1e308", "5e-324", "0", "-1", "nan", "1e6", "100000"};
          s.replace(digit, (end == std::string::npos ? s.size() : end) - digit,
                    extremes[pick(std::size(extremes))]);
        }
        break;
      }
      default:  // nest
        s = s.substr(0, at) + std::string(1 + pick(pick(4) ? 200 : 20000), pick(2) ? '[' : '{') +
            s.substr(at);
        break;
    }
  }

  std::mt19937_64 rng_;
  std::vector<std::string> dict_;
};

std::vector<std::string> read_seeds(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());  // a fixed order: the run is deterministic
  std::vector<std::string> seeds;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::stringstream ss;
    ss << in.rdbuf();
    seeds.push_back(ss.str());
  }
  return seeds;
}

struct Args {
  std::filesystem::path seeds = "cases";
  long count = 1000;
  std::uint64_t seed = 1;
  double max_seconds = 5.0;
  bool verbose = false;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", k.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (k == "--seeds")
      a.seeds = next();
    else if (k == "--count")
      a.count = std::stol(next());
    else if (k == "--seed")
      a.seed = std::stoull(next());
    else if (k == "--max-seconds")
      a.max_seconds = std::stod(next());
    else if (k == "--verbose")
      a.verbose = true;
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      std::exit(2);
    }
  }
  return a;
}

// One mutant as `tapdecay check` sees it; returns a finding or an empty string.
std::string check_mutant(const std::string& text, const std::vector<std::string>& sets,
                         long& loaded) {
  try {
    const core::Case c = core::Case::from_string(text, "mutant.toml", sets);
    ++loaded;
    (void)app::validate_case(c.without_sweep());
    (void)c.to_toml();
  } catch (const InputError&) {
    // refused: what a bad case must get
  } catch (const std::exception& e) {
    return std::string("unexpected exception: ") + e.what();
  }
  return {};
}

void save_mutant(const std::string& name, const std::string& text,
                 const std::vector<std::string>& sets) {
  std::ofstream out(name, std::ios::binary);
  out << text;
  for (const auto& s : sets) out << "\n# --set " << s;
}

}  // namespace

int main(int argc, char** argv) {
  app::register_case_keys();
  const Args a = parse(argc, argv);
  const std::vector<std::string> seeds = read_seeds(a.seeds);
  if (seeds.empty()) {
    std::fprintf(stderr, "no seed cases (*.toml) in %s\n", a.seeds.c_str());
    return 2;
  }
  Mutator m(a.seed);
  long findings = 0, loaded = 0;
  double slowest = 0.0;
  for (long i = 0; i < a.count; ++i) {
    const std::string text = m.mutate(seeds[m.pick(seeds.size())]);
    std::vector<std::string> sets;
    if (m.pick(4) == 0) sets.push_back(m.override_text());
    // On a crash (a signal, a sanitizer's abort) the mutant that did it stays in fuzz_last.toml.
    save_mutant("fuzz_last.toml", text, sets);
    const auto t0 = std::chrono::steady_clock::now();
    std::string finding = check_mutant(text, sets, loaded);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    slowest = std::max(slowest, s);
    if (finding.empty() && s > a.max_seconds)
      finding = "took " + std::to_string(s) + " s (limit " + std::to_string(a.max_seconds) + " s)";
    if (!finding.empty()) {
      ++findings;
      std::fprintf(stderr, "mutant %ld: %s\n", i, finding.c_str());
      const std::string name = "fuzz_finding_" + std::to_string(i) + ".toml";
      save_mutant(name, text, sets);
      std::fprintf(stderr, "  saved as %s\n", name.c_str());
    } else if (a.verbose) {
      std::fprintf(stderr, "mutant %ld ok (%.3f s)\n", i, s);
    }
  }
  std::printf("%ld mutants (seed %llu): %ld loaded, %ld refused, %ld findings; slowest %.3f s\n",
              a.count, static_cast<unsigned long long>(a.seed), loaded, a.count - loaded, findings,
              slowest);
  return findings ? 1 : 0;
}
