// The key registry: the tables the modules register (app::register_case_keys() assembles them),
// the builders of their lines, and the key table of docs/cases.md generated from them. Core knows
// the names of no module's keys.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "tapdecay/core/case.hpp"

namespace tapdecay::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<KeySpec>& registry() {
  static std::vector<KeySpec> keys;
  return keys;
}

KeySpec string_spec(std::string_view path, std::string_view def, std::string_view doc) {
  return KeySpec{
      path, Type::string, Value{std::string(def)}, {}, -kInf, kInf, false, false, {}, {}, "", doc,
      {}};
}

std::string default_text(const KeySpec& k) {
  return k.default_from.empty() ? format_value(k.default_value)
                                : "= " + std::string(k.default_from);
}

}  // namespace

KeySpec real_key(std::string_view path, double def, double lo, double hi, bool lo_exclusive,
                 bool hi_exclusive, std::string_view unit, std::string_view doc) {
  return KeySpec{path,         Type::real, Value{def}, {},   lo,  hi, lo_exclusive,
                 hi_exclusive, {},         {},         unit, doc, {}};
}
KeySpec real_key_from(std::string_view path, std::string_view from, double lo, double hi,
                      bool lo_exclusive, bool hi_exclusive, std::string_view unit,
                      std::string_view doc) {
  KeySpec k = real_key(path, 0.0, lo, hi, lo_exclusive, hi_exclusive, unit, doc);
  k.default_from = from;
  return k;
}
KeySpec integer_key(std::string_view path, std::int64_t def, double lo, double hi,
                    std::string_view doc) {
  return KeySpec{path, Type::integer, Value{def}, {}, lo, hi, false, false, {}, {}, "", doc, {}};
}
KeySpec bool_key(std::string_view path, bool def, std::string_view doc) {
  return KeySpec{path, Type::boolean, Value{def}, {}, -kInf, kInf, false, false, {}, {},
                 "",   doc,           {}};
}
KeySpec choice_key(std::string_view path, std::string_view def,
                   std::vector<std::string_view> choices, std::string_view doc) {
  KeySpec k = string_spec(path, def, doc);
  k.choices = std::move(choices);
  return k;
}
KeySpec choice_key(std::string_view path, std::string_view def,
                   std::function<std::vector<std::string>()> choices_from, std::string_view doc) {
  KeySpec k = string_spec(path, def, doc);
  k.choices_from = std::move(choices_from);
  return k;
}
KeySpec string_key(std::string_view path, std::string_view def, std::string_view doc) {
  return string_spec(path, def, doc);
}
KeySpec string_key(std::string_view path, std::string_view def, std::string_view doc,
                   std::function<std::string(const std::string&)> check_text) {
  KeySpec k = string_spec(path, def, doc);
  k.check_text = std::move(check_text);
  return k;
}

std::string control_character_problem(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto u = static_cast<unsigned char>(s[i]);
    if (u < 0x20 || u == 0x7f)
      return "holds a control character (code " + std::to_string(u) + ") at position " +
             std::to_string(i) + "; allowed: no NUL, newline or other control character";
  }
  return "";
}

std::string file_name_problem(const std::string& s) {
  const std::string rule =
      "allowed: letters, digits and . _ - only, not starting with '.', at most " +
      std::to_string(kMaxFileNameLength) + " characters";
  if (s.size() > kMaxFileNameLength)
    return "is " + std::to_string(s.size()) + " characters long; " + rule;
  if (!s.empty() && s.front() == '.') return "starts with '.'; " + rule;
  for (char ch : s) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '.' || ch == '_' || ch == '-';
    if (!ok) {
      const auto u = static_cast<unsigned char>(ch);
      std::string what = "the byte ";
      if (u < 0x20 || u == 0x7f || u >= 0x80) {
        what += std::to_string(u);
      } else {
        what = "'";
        what += ch;
        what += '\'';
      }
      return "holds " + what + " (a run name is a file name in output.directory); " + rule;
    }
  }
  return "";
}

void register_keys(std::vector<KeySpec> table) {
  for (const auto& k : table)
    if (find_key(k.path))
      throw std::logic_error("case key registered twice: " + std::string(k.path));
  auto& keys = registry();
  for (auto& k : table) keys.push_back(std::move(k));
}

void unregister_keys(std::string_view section) {
  const std::string prefix = std::string(section) + ".";
  std::erase_if(registry(), [&](const KeySpec& k) { return k.path.starts_with(prefix); });
}

const std::vector<KeySpec>& schema() {
  return registry();
}

const KeySpec* find_key(std::string_view path) {
  const auto& keys = schema();
  auto it =
      std::find_if(keys.begin(), keys.end(), [&](const KeySpec& k) { return k.path == path; });
  return it == keys.end() ? nullptr : &*it;
}

std::string schema_markdown() {
  std::string out =
      "| key | type | default | allowed | unit | meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& k : schema())
    out += "| `" + std::string(k.path) + "` | " + std::string(type_name(k.type)) + " | `" +
           default_text(k) + "` | " + k.allowed() + " | " + std::string(k.unit) + " | " +
           std::string(k.doc) + " |\n";
  return out;
}

std::string schema_text() {
  std::string out;
  for (const auto& k : schema()) {
    char line[512];
    std::snprintf(line, sizeof line, "%-34s %-10s default %-14s allowed ",
                  std::string(k.path).c_str(), std::string(type_name(k.type)).substr(2).c_str(),
                  default_text(k).c_str());
    out += line + k.allowed() + "\n";
  }
  return out;
}

}  // namespace tapdecay::core
