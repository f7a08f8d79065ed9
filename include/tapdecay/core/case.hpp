// Case files (TOML): the schema of every key, strict validation, --set overrides, sweeps, and the
// fully resolved case that every output stores. docs/cases.md documents the keys (generated from
// schema()).
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace tapdecay::core {

using Value = std::variant<bool, std::int64_t, double, std::string>;
enum class Type { boolean, integer, real, string };

// One key of the schema. Numbers carry an allowed range; strings may carry a list of choices.
struct KeySpec {
  std::string_view path;  // "contact.restitution"
  Type type;
  Value default_value;            // used when the key is absent and default_from is empty
  std::string_view default_from;  // when absent, copy the resolved value of this key
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  std::vector<std::string_view> choices;
  std::string_view unit;
  std::string_view doc;

  std::string allowed() const;  // "(0, 1]", "one of: a, b", "true or false"
};

// All keys, in the order they are documented and written.
const std::vector<KeySpec>& schema();
const KeySpec* find_key(std::string_view path);
// The valid key closest to `path` (edit distance), for "did you mean" messages.
std::string nearest_key(std::string_view path);

std::string format_value(const Value& v);  // TOML literal
std::string_view type_name(Type t);

// A sweep: the Cartesian product of the listed values of each axis, each point run `ensemble` times
// with tap.amplitude_relative_shift = member * perturbation (the chaotic spread of tau_r, issue
// #2).
struct SweepAxis {
  std::string key;
  std::vector<Value> values;
};
struct SweepSpec {
  std::vector<SweepAxis> axes;
  std::int64_t ensemble = 1;
  double perturbation = 0.0;
  std::int64_t jobs = 0;
  std::size_t point_count() const;
};

class Case {
 public:
  // Parse, apply overrides ("key=value", value in TOML syntax or a bare string), fill defaults and
  // validate. Throws InputError listing every problem.
  static Case from_file(const std::filesystem::path& file,
                        const std::vector<std::string>& overrides = {});
  static Case from_string(std::string_view toml_text, std::string_view source_name,
                          const std::vector<std::string>& overrides = {});

  double real(std::string_view path) const;
  std::int64_t integer(std::string_view path) const;
  bool boolean(std::string_view path) const;
  const std::string& string(std::string_view path) const;
  const Value& value(std::string_view path) const;

  // A copy with one key changed, validated like a --set.
  Case with(std::string_view path, const Value& v) const;
  // The same case without its [sweep] section (what one sweep point runs).
  Case without_sweep() const;

  const SweepSpec& sweep() const { return sweep_; }
  const std::string& source() const { return source_; }
  // Every key with its resolved value, in schema order, plus the sweep section if any.
  std::string to_toml() const;

 private:
  std::map<std::string, Value, std::less<>> values_;
  std::set<std::string, std::less<>> explicit_;  // keys set by the file or --set, not by a default
  SweepSpec sweep_;
  std::string source_;
};

}  // namespace tapdecay::core
