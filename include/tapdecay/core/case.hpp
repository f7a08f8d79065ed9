// Case files (TOML): the key registry, strict validation, --set overrides, sweeps, and the fully
// resolved case that every output stores. Core holds the machinery only: each module registers its
// own key table (app::register_case_keys() assembles them), and docs/cases.md's key table is
// generated from the registry (`tapdecay schema --markdown`).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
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

// One key of the schema. Numbers carry an allowed range; strings may carry choices: a fixed list,
// or a function that returns the names of a registry when a value is validated (so that a name
// registered at run time is accepted).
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
  std::function<std::vector<std::string>()> choices_from;  // replaces `choices` when set
  std::string_view unit;
  std::string_view doc;
  // Strings: a further check of the text; returns why the value is refused, empty when it is fine
  // (a safe file name, no control characters).
  std::function<std::string(const std::string&)> check_text = {};

  std::vector<std::string> choice_names() const;  // empty: any string
  std::string allowed() const;                    // "(0, 1]", "one of: a, b", "true or false"
};

// Builders of a key table's lines (paths, units and docs are string literals: KeySpec keeps views).
// A range is [lo, hi], "(" with lo_exclusive, ")" with hi_exclusive.
KeySpec real_key(std::string_view path, double def, double lo, double hi, bool lo_exclusive,
                 bool hi_exclusive, std::string_view unit, std::string_view doc);
// A real key whose default is the resolved value of the key `from`.
KeySpec real_key_from(std::string_view path, std::string_view from, double lo, double hi,
                      bool lo_exclusive, bool hi_exclusive, std::string_view unit,
                      std::string_view doc);
KeySpec integer_key(std::string_view path, std::int64_t def, double lo, double hi,
                    std::string_view doc);
KeySpec bool_key(std::string_view path, bool def, std::string_view doc);
KeySpec choice_key(std::string_view path, std::string_view def,
                   std::vector<std::string_view> choices, std::string_view doc);
KeySpec choice_key(std::string_view path, std::string_view def,
                   std::function<std::vector<std::string>()> choices_from, std::string_view doc);
KeySpec string_key(std::string_view path, std::string_view def, std::string_view doc);
// A string key whose values must also pass `check_text` (see KeySpec::check_text).
KeySpec string_key(std::string_view path, std::string_view def, std::string_view doc,
                   std::function<std::string(const std::string&)> check_text);

// Checks for string keys: why `s` is not a safe file name (only [A-Za-z0-9._-], not starting with
// '.', at most kMaxFileNameLength characters), or why it holds a NUL or control character; empty
// when it is fine.
inline constexpr std::size_t kMaxFileNameLength = 200;
std::string file_name_problem(const std::string& s);
std::string control_character_problem(const std::string& s);

// Limits of the case loader, refused before the TOML parser sees the text: the size of a case file
// (the largest real case is a few kB) and the nesting of arrays, inline tables and dotted keys
// (the parser recurses once per level).
inline constexpr std::size_t kMaxCaseBytes = std::size_t{4} << 20;  // 4 MiB
inline constexpr std::size_t kMaxNestingDepth = 64;

// The key registry. Tables are registered before any case is loaded (not thread-safe against
// loading); keys keep their registration order, the order they are documented and written in.
// register_keys throws std::logic_error for a path already registered.
void register_keys(std::vector<KeySpec> table);
void unregister_keys(std::string_view section);  // every key "section.*" (tests)

// All registered keys, in registration order.
const std::vector<KeySpec>& schema();
const KeySpec* find_key(std::string_view path);
// The valid key closest to `path` (edit distance), for "did you mean" messages.
std::string nearest_key(std::string_view path);
// The registry as the Markdown table of docs/cases.md (`tapdecay schema --markdown`) and as plain
// text (`tapdecay schema`).
std::string schema_markdown();
std::string schema_text();

std::string format_value(const Value& v);  // TOML literal
std::string_view type_name(Type t);

// A sweep: the Cartesian product of the listed values of each axis, each point run `ensemble` times
// with tap.amplitude_relative_shift = member * perturbation (the chaotic spread of tau_r). The
// [sweep] section is the loader's own: its keys (sweep_keys()) configure the sweep and cannot be
// swept.
struct SweepAxis {
  std::string key;
  std::vector<Value> values;
};
struct SweepSpec {
  std::vector<SweepAxis> axes;
  std::int64_t ensemble = 1;
  double perturbation = 0.0;
  std::int64_t jobs = 0;
  // The product of the axes' lengths, saturated at SIZE_MAX (it cannot wrap around).
  std::size_t point_count() const;
};
// sweep.ensemble, sweep.perturbation, sweep.jobs.
std::vector<KeySpec> sweep_keys();

class Case {
 public:
  // Parse, apply overrides ("key=value", value in TOML syntax or a bare word of letters, digits and
  // _ - . / taken as a string), fill defaults and validate. Throws InputError listing every
  // problem. from_file reads at most kMaxCaseBytes of a regular file; a read error is an InputError
  // naming the file and the system's reason.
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
