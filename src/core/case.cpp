// Case loading and validation. Every problem is collected and reported at once, each naming the
// key, the value and what is allowed.
#include "tapdecay/core/case.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>
#include <toml.hpp>
#include <utility>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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
    if (spec.check_text) {
      if (const std::string problem = spec.check_text(s); !problem.empty()) {
        why = std::string(spec.path) + " = " + format_value(v) + " " + problem;
        return false;
      }
    }
  }
  return true;
}

std::string did_you_mean(std::string_view path) {
  const std::string near = nearest_key(path);
  return near.empty() ? "" : "; did you mean '" + near + "'?";
}

std::string unknown_key_message(std::string_view path, std::string_view where) {
  // A value given for a table (`scene = 5`): name the table's keys rather than a near miss.
  const std::string prefix = std::string(path) + ".";
  std::string keys;
  int listed = 0;
  for (const auto& spec : schema())
    if (spec.path.starts_with(prefix) && listed++ < 3)
      keys += std::string(listed > 1 ? ", " : "") + std::string(spec.path);
  if (listed > 0)
    return "'" + std::string(path) + "'" + std::string(where) + " is a table of keys (" + keys +
           (listed > 3 ? ", ..." : "") + "), not a value";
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

// --- Limits checked before the TOML parser sees a text (it recurses once per nesting level and
// takes any bytes).

std::string line_of(std::string_view text, std::size_t pos) {
  return "line " + std::to_string(1 + std::count(text.begin(), text.begin() + pos, '\n'));
}

// The length of the UTF-8 sequence at text[i] (1 to 4), 0 if it is not valid UTF-8 (overlong,
// surrogate, above U+10FFFF or truncated).
std::size_t utf8_length(std::string_view text, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
  const unsigned char c = b(0);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if ((c & 0xE0) == 0xC0)
    n = 2, cp = c & 0x1F;
  else if ((c & 0xF0) == 0xE0)
    n = 3, cp = c & 0x0F;
  else if ((c & 0xF8) == 0xF0)
    n = 4, cp = c & 0x07;
  else
    return 0;
  if (i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b(k) & 0x3F);
  }
  const std::uint32_t least[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < least[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

// NUL bytes and invalid UTF-8: TOML text is UTF-8, and a NUL would cut a value short where it is
// used as a C string (a file name).
std::string encoding_problem(std::string_view text, std::string_view source) {
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] == '\0')
      return std::string(source) + ": a NUL byte at " + line_of(text, i) +
             "; a case file is UTF-8 text without NUL bytes";
    const std::size_t n = utf8_length(text, i);
    if (n == 0)
      return std::string(source) + ": invalid UTF-8 at " + line_of(text, i) +
             "; a case file is UTF-8 text";
    i += n;
  }
  return "";
}

// The end of the string that starts at text[i] (one past its closing quote, or where a one-line
// string ends at a newline or the text's end: the parser then reports it).
std::size_t skip_string(std::string_view text, std::size_t i) {
  const char q = text[i];
  const bool basic = q == '"';
  if (text.substr(i, 3) == std::string(3, q)) {  // multi-line
    for (std::size_t k = i + 3; k < text.size(); ++k) {
      if (basic && text[k] == '\\') {
        ++k;
      } else if (text.substr(k, 3) == std::string(3, q)) {
        std::size_t run = 3;  // up to two quotes before the closing three belong to the string
        while (run < 5 && k + run < text.size() && text[k + run] == q) ++run;
        return k + run;
      }
    }
    return text.size();
  }
  for (std::size_t k = i + 1; k < text.size(); ++k) {
    if (text[k] == '\n') return k;
    if (basic && text[k] == '\\' && k + 1 < text.size() && text[k + 1] != '\n')
      ++k;
    else if (text[k] == q)
      return k + 1;
  }
  return text.size();
}

// Nesting deeper than kMaxNestingDepth: arrays and inline tables ([ and { outside strings and
// comments) and dotted keys (the dots of one key or header, each a table level).
std::string nesting_problem(std::string_view text, std::string_view source) {
  std::size_t depth = 0, dots = 0;
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '"' || c == '\'') {
      i = skip_string(text, i);
      continue;
    }
    if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    if (c == '[' || c == '{') {
      if (++depth > kMaxNestingDepth)
        return std::string(source) + ": arrays or inline tables nested deeper than " +
               std::to_string(kMaxNestingDepth) + " levels at " + line_of(text, i) +
               " (the limit of the case loader)";
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
    // A dotted key's parts: counted up to the next separator (values' dots, as in 1.5, too).
    if (c == '\n' || c == ',' || c == '=' || c == '[' || c == ']' || c == '{' || c == '}') dots = 0;
    if (c == '.' && ++dots > kMaxNestingDepth)
      return std::string(source) + ": a dotted key of more than " +
             std::to_string(kMaxNestingDepth) + " parts at " + line_of(text, i) +
             " (the limit of the case loader)";
    ++i;
  }
  return "";
}

// Every limit of a text before it is parsed; throws InputError.
void check_text_limits(std::string_view text, std::string_view source) {
  if (text.size() > kMaxCaseBytes)
    throw InputError({std::string(source) + " is larger than " +
                      std::to_string(kMaxCaseBytes >> 20) + " MiB (" + std::to_string(text.size()) +
                      " bytes; the limit of the case loader)"});
  if (std::string p = encoding_problem(text, source); !p.empty()) throw InputError({p});
  if (std::string p = nesting_problem(text, source); !p.empty()) throw InputError({p});
}

// A --set value taken as a string without quotes: a word of letters, digits and _ - . /.
bool is_bare_word(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
           ch == '_' || ch == '-' || ch == '.' || ch == '/';
  });
}

std::string_view trim(std::string_view v) {
  while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
  while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
  return v;
}

std::string first_line(const std::string& s) {
  std::string line = s.substr(0, s.find('\n'));
  return line.empty() ? s : line;
}

struct Loader {
  std::map<std::string, Value, std::less<>> values;
  std::map<std::string, std::vector<Value>, std::less<>> vary;
  std::vector<std::string> vary_order;
  std::vector<std::string> problems;
  std::string where;    // " in FILE"
  std::string context;  // "--set 'key=value': " while an override is applied

  void problem(const std::string& why) { problems.push_back(context + why); }

  void set_scalar(const std::string& path, const toml::value& v) {
    const KeySpec* spec = find_key(path);
    if (!spec) {
      problem(unknown_key_message(path, where));
      return;
    }
    Value out;
    std::string why;
    if (!convert(*spec, v, out, why) || !check(*spec, out, why)) {
      problem(why);
      return;
    }
    values[path] = out;
  }

  void set_vary(const std::string& key, const toml::value& v) {
    const KeySpec* spec = find_key(key);
    if (key.starts_with("sweep.")) {
      problem("sweep.vary: '" + key + "'" + where +
              " cannot be swept: the keys of [sweep] configure the sweep itself");
      return;
    }
    if (!spec) {
      problem("sweep.vary: " + unknown_key_message(key, where));
      return;
    }
    std::vector<Value> list;
    auto add = [&](const toml::value& item) {
      Value out;
      std::string why;
      if (!convert(*spec, item, out, why) || !check(*spec, out, why)) {
        problem("sweep.vary: " + why);
        return;
      }
      list.push_back(out);
    };
    if (v.is_array()) {
      for (const auto& item : v.as_array()) add(item);
      if (v.as_array().empty()) problem("sweep.vary." + key + ": empty list");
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
          problem("sweep.vary: expected a table of key = [values]");
          continue;
        }
        walk(v, "", true);
      } else if (v.is_table() && !find_key(path)) {
        walk(v, path);
      } else {
        set_scalar(path, v);  // a table for a key's value: a type error
      }
    }
  }

  // The value of a --set as TOML ("v = VALUE" must parse to that one key), or a bare word as a
  // string. False (and a problem) otherwise.
  bool parse_override_value(const std::string& raw, toml::value& parsed) {
    if (std::string p = nesting_problem(raw, "the value"); !p.empty()) {
      problem(p);
      return false;
    }
    try {
      std::istringstream in("v = " + raw + "\n");
      const toml::value t = toml::parse(in, "--set");
      if (t.as_table().size() != 1 || !t.as_table().count("v")) {
        problem("text after the value; one key=value per --set");
        return false;
      }
      parsed = t.as_table().at("v");
      return true;
    } catch (const std::exception& e) {
      const std::string_view word = trim(raw);
      if (word.empty() || is_bare_word(word)) {
        parsed = toml::value(std::string(word));
        return true;
      }
      problem("not a TOML value (" + first_line(e.what()) +
              "); a string other than a bare word of letters, digits and _ - . / needs quotes: "
              "key=\"text\"");
      return false;
    }
  }

  void apply_override(const std::string& text) {
    context = "--set " + format_value(Value{text}) + ": ";
    const std::string saved_where = std::exchange(where, "");
    apply_override_text(text);
    where = saved_where;
    context.clear();
  }

  void apply_override_text(const std::string& text) {
    const auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0) {
      problem("expected key=value");
      return;
    }
    const std::string key(trim(std::string_view(text).substr(0, eq)));
    if (key.empty()) {
      problem("expected key=value");
      return;
    }
    toml::value parsed;
    if (!parse_override_value(text.substr(eq + 1), parsed)) return;
    if (key.starts_with(kVaryPrefix)) {
      set_vary(key.substr(kVaryPrefix.size()), parsed);
    } else if (parsed.is_array() || parsed.is_table()) {
      problem(key + ": expected a single value, got " + toml_type_name(parsed));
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
  for (const auto& a : axes) {
    const std::size_t k = a.values.size();
    if (k != 0 && n > std::numeric_limits<std::size_t>::max() / k)
      return std::numeric_limits<std::size_t>::max();
    n *= k;
  }
  return n;
}

namespace {

// The text of a case file: a regular file of at most kMaxCaseBytes, read in a bounded loop (a
// device or /proc file is refused or fails with the system's reason, never taken as empty).
std::string read_case_file(const std::filesystem::path& file) {
  const std::string name = file.string();
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError({"cannot open case file '" + name + "': " + std::strerror(errno)});
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw InputError({"cannot read case file '" + name + "': " + std::strerror(errno)});
  if (S_ISDIR(st.st_mode))
    throw InputError({"case file '" + name + "' is a directory, not a file"});
  if (!S_ISREG(st.st_mode))
    throw InputError({"case file '" + name + "' is not a regular file (a device, pipe or socket)"});
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxCaseBytes)
    throw InputError({"case file '" + name + "' is larger than " +
                      std::to_string(kMaxCaseBytes >> 20) + " MiB (" + std::to_string(st.st_size) +
                      " bytes; the limit of the case loader)"});
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0)
      throw InputError({"cannot read case file '" + name + "': " + std::strerror(errno)});
    if (got == 0) break;
    if (text.size() + static_cast<std::size_t>(got) > kMaxCaseBytes)  // grew while read
      throw InputError({"case file '" + name + "' is larger than " +
                        std::to_string(kMaxCaseBytes >> 20) +
                        " MiB (the limit of the case loader)"});
    text.append(buf, static_cast<std::size_t>(got));
  }
  return text;
}

}  // namespace

Case Case::from_file(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return from_string(read_case_file(file), file.string(), overrides);
}

Case Case::from_string(std::string_view toml_text, std::string_view source_name,
                       const std::vector<std::string>& overrides) {
  check_text_limits(toml_text, source_name.empty() ? "the case" : source_name);
  Loader l;
  l.where = source_name.empty() ? "" : " in " + std::string(source_name);
  try {
    std::istringstream in{std::string(toml_text)};
    const toml::value root = toml::parse(in, std::string(source_name));
    l.walk(root, "");
  } catch (const toml::syntax_error& e) {
    throw InputError({std::string("TOML syntax error: ") + e.what()});
  } catch (const toml::exception& e) {
    throw InputError({std::string("TOML error: ") + e.what()});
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
