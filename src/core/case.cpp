// Case loading and validation. Every problem is collected and reported at once, each naming the
// key, the value and what is allowed.
#include "tapdecay/core/case.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <toml.hpp>

#include "tapdecay/core/error.hpp"

namespace tapdecay {

namespace {
std::string join_problems(const std::vector<std::string>& problems) {
  std::string s;
  for (const auto& p : problems) s += (s.empty() ? "" : "\n") + p;
  return s;
}
}  // namespace

InputError::InputError(std::vector<std::string> problems)
    : std::runtime_error(join_problems(problems)), problems_(std::move(problems)) {}

namespace core {
namespace {

constexpr std::string_view kVaryPrefix = "sweep.vary.";

std::string fmt_real(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  if (std::isnan(x)) return "nan";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, x);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string_view leaf(std::string_view path) {
  auto dot = path.rfind('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

std::string toml_type_name(const toml::value& v) {
  switch (v.type()) {
    case toml::value_t::boolean:
      return "a boolean";
    case toml::value_t::integer:
      return "an integer";
    case toml::value_t::floating:
      return "a real number";
    case toml::value_t::string:
      return "a string";
    case toml::value_t::array:
      return "an array";
    case toml::value_t::table:
      return "a table";
    default:
      return "a date/time";
  }
}

// Convert a TOML scalar to the key's type, or explain why not.
bool convert(const KeySpec& spec, const toml::value& v, Value& out, std::string& why) {
  switch (spec.type) {
    case Type::boolean:
      if (v.is_boolean()) {
        out = v.as_boolean();
        return true;
      }
      break;
    case Type::integer:
      if (v.is_integer()) {
        out = static_cast<std::int64_t>(v.as_integer());
        return true;
      }
      break;
    case Type::real:
      if (v.is_floating()) {
        out = static_cast<double>(v.as_floating());
        return true;
      }
      if (v.is_integer()) {
        out = static_cast<double>(v.as_integer());
        return true;
      }
      break;
    case Type::string:
      if (v.is_string()) {
        out = std::string(v.as_string().str);
        return true;
      }
      break;
  }
  why = std::string(spec.path) + ": expected " + std::string(type_name(spec.type)) + ", got " +
        toml_type_name(v);
  return false;
}

// Range and choice check of a converted value.
bool check(const KeySpec& spec, const Value& v, std::string& why) {
  if (spec.type == Type::real || spec.type == Type::integer) {
    const double x = spec.type == Type::real ? std::get<double>(v)
                                             : static_cast<double>(std::get<std::int64_t>(v));
    const bool ok = std::isfinite(x) && (spec.min_exclusive ? x > spec.min : x >= spec.min) &&
                    (spec.max_exclusive ? x < spec.max : x <= spec.max);
    if (!ok) {
      why = std::string(spec.path) + " = " + format_value(v) + " is out of range: allowed " +
            spec.allowed();
      return false;
    }
  }
  if (spec.type == Type::string) {
    const auto& s = std::get<std::string>(v);
    const auto names = spec.choice_names();
    if (!names.empty() && std::find(names.begin(), names.end(), s) == names.end()) {
      why = std::string(spec.path) + " = " + format_value(v) + " is not allowed: " + spec.allowed();
      return false;
    }
  }
  return true;
}

std::string did_you_mean(std::string_view path) {
  const std::string near = nearest_key(path);
  return near.empty() ? "" : "; did you mean '" + near + "'?";
}

std::string unknown_key_message(std::string_view path, std::string_view where) {
  return "unknown key '" + std::string(path) + "'" + std::string(where) + did_you_mean(path);
}

// The [sweep] keys are the loader's own (sweep_keys()); a schema without them runs no ensembles.
void read_sweep_settings(const std::map<std::string, Value, std::less<>>& values, SweepSpec& s) {
  auto get = [&](std::string_view key) -> const Value* {
    auto it = values.find(key);
    return it == values.end() ? nullptr : &it->second;
  };
  if (const Value* v = get("sweep.ensemble")) s.ensemble = std::get<std::int64_t>(*v);
  if (const Value* v = get("sweep.perturbation")) s.perturbation = std::get<double>(*v);
  if (const Value* v = get("sweep.jobs")) s.jobs = std::get<std::int64_t>(*v);
}

struct Loader {
  std::map<std::string, Value, std::less<>> values;
  std::map<std::string, std::vector<Value>, std::less<>> vary;
  std::vector<std::string> vary_order;
  std::vector<std::string> problems;
  std::string where;  // " in FILE"

  void set_scalar(const std::string& path, const toml::value& v) {
    const KeySpec* spec = find_key(path);
    if (!spec) {
      problems.push_back(unknown_key_message(path, where));
      return;
    }
    Value out;
    std::string why;
    if (!convert(*spec, v, out, why) || !check(*spec, out, why)) {
      problems.push_back(why);
      return;
    }
    values[path] = out;
  }

  void set_vary(const std::string& key, const toml::value& v) {
    const KeySpec* spec = find_key(key);
    if (key.starts_with("sweep.")) {
      problems.push_back("sweep.vary: '" + key + "'" + where +
                         " cannot be swept: the keys of [sweep] configure the sweep itself");
      return;
    }
    if (!spec) {
      problems.push_back("sweep.vary: " + unknown_key_message(key, where));
      return;
    }
    std::vector<Value> list;
    auto add = [&](const toml::value& item) {
      Value out;
      std::string why;
      if (!convert(*spec, item, out, why) || !check(*spec, out, why)) {
        problems.push_back("sweep.vary: " + why);
        return;
      }
      list.push_back(out);
    };
    if (v.is_array()) {
      for (const auto& item : v.as_array()) add(item);
      if (v.as_array().empty()) problems.push_back("sweep.vary." + key + ": empty list");
    } else {
      add(v);
    }
    if (!vary.count(key)) vary_order.push_back(key);
    vary[key] = std::move(list);
  }

  // Walks the tables of a case. Inside [sweep.vary] (in_vary) the path restarts: a swept key may
  // be quoted ("scene.n_particles") or dotted (scene.n_particles, which TOML reads as nested
  // tables).
  void walk(const toml::value& table, const std::string& prefix, bool in_vary = false) {
    std::vector<std::string> keys;
    for (const auto& [k, _] : table.as_table()) keys.push_back(k);
    std::sort(keys.begin(), keys.end());
    for (const auto& k : keys) {
      const toml::value& v = table.as_table().at(k);
      const std::string path = prefix.empty() ? k : prefix + "." + k;
      if (in_vary) {
        if (v.is_table())
          walk(v, path, true);
        else
          set_vary(path, v);
      } else if (path == "sweep.vary") {
        if (!v.is_table()) {
          problems.push_back("sweep.vary: expected a table of key = [values]");
          continue;
        }
        walk(v, "", true);
      } else if (v.is_table()) {
        walk(v, path);
      } else {
        set_scalar(path, v);
      }
    }
  }

  void apply_override(const std::string& text) {
    const auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0) {
      problems.push_back("--set '" + text + "': expected key=value");
      return;
    }
    std::string key = text.substr(0, eq);
    key.erase(key.find_last_not_of(" \t") + 1);
    const std::string raw = text.substr(eq + 1);
    toml::value parsed;
    try {
      std::istringstream in("v = " + raw);
      parsed = toml::parse(in, "--set").as_table().at("v");
    } catch (const std::exception&) {
      parsed = toml::value(raw);  // a bare word: take it as a string
    }
    if (key.starts_with(kVaryPrefix)) {
      set_vary(key.substr(kVaryPrefix.size()), parsed);
    } else if (parsed.is_array() || parsed.is_table()) {
      problems.push_back("--set " + key + ": expected a single value, got " +
                         toml_type_name(parsed));
    } else {
      set_scalar(key, parsed);
    }
  }
};

}  // namespace

std::string_view type_name(Type t) {
  switch (t) {
    case Type::boolean:
      return "a boolean";
    case Type::integer:
      return "an integer";
    case Type::real:
      return "a real number";
    case Type::string:
      return "a string";
  }
  return "?";
}

std::string format_value(const Value& v) {
  struct {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double x) const { return fmt_real(x); }
    std::string operator()(const std::string& s) const {
      std::string out = "\"";
      for (char ch : s) {
        const auto u = static_cast<unsigned char>(ch);
        if (ch == '"' || ch == '\\') {
          out += '\\';
          out += ch;
        } else if (ch == '\n') {
          out += "\\n";
        } else if (ch == '\t') {
          out += "\\t";
        } else if (ch == '\r') {
          out += "\\r";
        } else if (u < 0x20 || u == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", u);
          out += buf;
        } else {
          out += ch;
        }
      }
      return out + "\"";
    }
  } visitor;
  return std::visit(visitor, v);
}

std::vector<std::string> KeySpec::choice_names() const {
  if (choices_from) return choices_from();
  return {choices.begin(), choices.end()};
}

std::string KeySpec::allowed() const {
  switch (type) {
    case Type::boolean:
      return "true or false";
    case Type::string: {
      const auto names = choice_names();
      if (names.empty()) return "any string";
      std::string s = "one of: ";
      for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
      return s;
    }
    case Type::integer:
    case Type::real: {
      auto num = [&](double x) {
        if (type == Type::integer && std::isfinite(x))
          return std::to_string(static_cast<long long>(x));
        std::string t = fmt_real(x);
        if (t.size() > 2 && t.ends_with(".0"))
          t.resize(t.size() - 2);  // "(0, 1]", not "(0.0, 1.0]"
        return t;
      };
      return std::string(min_exclusive ? "(" : "[") + num(min) + ", " + num(max) +
             (max_exclusive ? ")" : "]") + (type == Type::integer ? " (integer)" : "");
    }
  }
  return "";
}

std::string nearest_key(std::string_view path) {
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& spec : schema()) {
    // Full-path distance, with a bonus for the same leaf name under another table.
    std::size_t d = edit_distance(path, spec.path);
    d = std::min(d, edit_distance(leaf(path), leaf(spec.path)) + 2);
    if (d < best_d) {
      best_d = d;
      best = std::string(spec.path);
    }
  }
  return best;
}

std::vector<KeySpec> sweep_keys() {
  return {
      integer_key("sweep.ensemble", 1, 1, 1000,
                  "Runs per sweep point, member k with tap.amplitude_relative_shift = k * "
                  "sweep.perturbation."),
      real_key("sweep.perturbation", 1e-9, 0.0, 1e-3, false, false, "",
               "Relative change of A between ensemble members."),
      integer_key("sweep.jobs", 0, 0, 1024, "Parallel runs; 0 = all cores."),
  };
}

std::size_t SweepSpec::point_count() const {
  std::size_t n = 1;
  for (const auto& a : axes) n *= a.values.size();
  return n;
}

Case Case::from_file(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  std::ifstream in(file);
  if (!in) throw InputError({"cannot open case file '" + file.string() + "'"});
  std::stringstream ss;
  ss << in.rdbuf();
  return from_string(ss.str(), file.string(), overrides);
}

Case Case::from_string(std::string_view toml_text, std::string_view source_name,
                       const std::vector<std::string>& overrides) {
  Loader l;
  l.where = source_name.empty() ? "" : " in " + std::string(source_name);
  try {
    std::istringstream in{std::string(toml_text)};
    const toml::value root = toml::parse(in, std::string(source_name));
    l.walk(root, "");
  } catch (const toml::syntax_error& e) {
    throw InputError({std::string("TOML syntax error: ") + e.what()});
  }
  for (const auto& o : overrides) l.apply_override(o);
  std::set<std::string, std::less<>> explicit_keys;
  for (const auto& [k, _] : l.values) explicit_keys.insert(k);

  for (const auto& spec : schema()) {
    if (l.values.count(spec.path)) continue;
    if (!spec.default_from.empty()) {
      auto it = l.values.find(spec.default_from);
      l.values[std::string(spec.path)] =
          it != l.values.end() ? it->second : find_key(spec.default_from)->default_value;
    } else {
      l.values[std::string(spec.path)] = spec.default_value;
    }
  }
  if (!l.problems.empty()) throw InputError(std::move(l.problems));

  Case c;
  c.values_ = std::move(l.values);
  c.explicit_ = std::move(explicit_keys);
  c.source_ = std::string(source_name);
  read_sweep_settings(c.values_, c.sweep_);
  for (const auto& key : l.vary_order) c.sweep_.axes.push_back({key, l.vary.at(key)});
  return c;
}

const Value& Case::value(std::string_view path) const {
  auto it = values_.find(path);
  if (it == values_.end()) throw std::logic_error("case key not in schema: " + std::string(path));
  return it->second;
}
double Case::real(std::string_view path) const {
  return std::get<double>(value(path));
}
std::int64_t Case::integer(std::string_view path) const {
  return std::get<std::int64_t>(value(path));
}
bool Case::boolean(std::string_view path) const {
  return std::get<bool>(value(path));
}
const std::string& Case::string(std::string_view path) const {
  return std::get<std::string>(value(path));
}

Case Case::with(std::string_view path, const Value& v) const {
  const KeySpec* spec = find_key(path);
  if (!spec) throw InputError({unknown_key_message(path, "")});
  Value converted = v;
  if (spec->type == Type::real && std::holds_alternative<std::int64_t>(v))
    converted = static_cast<double>(std::get<std::int64_t>(v));
  const bool type_ok =
      (spec->type == Type::boolean && std::holds_alternative<bool>(converted)) ||
      (spec->type == Type::integer && std::holds_alternative<std::int64_t>(converted)) ||
      (spec->type == Type::real && std::holds_alternative<double>(converted)) ||
      (spec->type == Type::string && std::holds_alternative<std::string>(converted));
  if (!type_ok)
    throw InputError({std::string(path) + ": expected " + std::string(type_name(spec->type))});
  std::string why;
  if (!check(*spec, converted, why)) throw InputError({why});
  Case c = *this;
  c.values_[std::string(path)] = converted;
  c.explicit_.insert(std::string(path));
  // Keys whose default follows this one (eps_w follows eps) follow it, unless set explicitly.
  for (const auto& dep : schema())
    if (dep.default_from == path && !c.explicit_.count(dep.path))
      c.values_[std::string(dep.path)] = converted;
  return c;
}

Case Case::without_sweep() const {
  // What one run of a sweep runs: the [sweep] keys back at their defaults, so that a run's resolved
  // case (and the reuse of its file) does not depend on how the sweep around it is configured.
  Case c = *this;
  c.sweep_ = SweepSpec{};
  for (const auto& spec : schema())
    if (spec.path.starts_with("sweep.")) {
      c.values_[std::string(spec.path)] = spec.default_value;
      c.explicit_.erase(std::string(spec.path));
    }
  read_sweep_settings(c.values_, c.sweep_);
  return c;
}

std::string Case::to_toml() const {
  std::ostringstream out;
  std::string section;
  for (const auto& spec : schema()) {
    const auto dot = spec.path.find('.');
    const std::string sec(spec.path.substr(0, dot));
    if (sec != section) {
      out << (section.empty() ? "" : "\n") << "[" << sec << "]\n";
      section = sec;
    }
    const std::string line = std::string(spec.path.substr(dot + 1)) + " = " +
                             format_value(values_.at(std::string(spec.path)));
    // A derived default stays derived when the text is read back (eps_w keeps following eps).
    if (!spec.default_from.empty() && !explicit_.count(spec.path))
      out << "# " << line << "  (follows " << spec.default_from << ")\n";
    else
      out << line << "\n";
  }
  if (!sweep_.axes.empty()) {
    out << "\n[sweep.vary]\n";
    for (const auto& axis : sweep_.axes) {
      out << "\"" << axis.key << "\" = [";
      for (std::size_t i = 0; i < axis.values.size(); ++i)
        out << (i ? ", " : "") << format_value(axis.values[i]);
      out << "]\n";
    }
  }
  return out.str();
}

}  // namespace core
}  // namespace tapdecay
