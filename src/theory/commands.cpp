#include "tapdecay/theory/commands.hpp"

#include <charconv>
#include <cmath>
#include <functional>
#include <istream>
#include <map>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tapdecay/theory/fit.hpp"

namespace tapdecay::theory {

namespace {

// Shortest round-trip text of x (exact for Python's float()); null when not finite.
std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += (c == '\n' || c == '\t') ? ' ' : c;
  }
  return out + '"';
}

// A JSON object written key by key, in order.
class Object {
 public:
  Object& num(const std::string& key, double x) { return raw(key, json_number(x)); }
  Object& str(const std::string& key, const std::string& s) { return raw(key, json_string(s)); }
  Object& raw(const std::string& key, const std::string& json) {
    text_ += (text_.empty() ? "{" : ", ") + json_string(key) + ": " + json;
    return *this;
  }
  std::string done() const { return text_.empty() ? "{}" : text_ + "}"; }

 private:
  std::string text_;
};

// One Prediction's coefficients under a suffix ("", "_printed", "_launch").
void add_coefficients(Object& o, const Prediction& p, const std::string& suffix) {
  o.num("gamma" + suffix, p.gamma).num("n_r" + suffix, p.n_r).num("alpha" + suffix, p.alpha);
}

std::string rest_times_json(const TheoryQuery& q) {
  std::string list = "[";
  for (std::size_t i = 0; i < q.n.size(); ++i) {
    const auto p =
        rest_time_predictions(q.n[i], q.restitution, q.tap, q.threshold, q.launch_velocity);
    list += (i ? ", " : "") + Object()
                                  .num("n", q.n[i])
                                  .num("tau_r", p.self_consistent.tau_r)
                                  .num("tau_r_printed", p.printed.tau_r)
                                  .num("tau_r_launch", p.launch.tau_r)
                                  .done();
  }
  return list + "]";
}

// Eq. 26 and 22 when <eta> is given, else their inputs with null results.
std::string walls_json(const TheoryQuery& q) {
  double ratio = std::nan(""), eps_tilde = std::nan("");
  if (std::isfinite(q.packing_fraction)) {
    ratio = wall_collision_ratio(q.diameter, q.width, q.packing_fraction);
    eps_tilde = restitution_with_walls(q.restitution, q.wall_restitution, ratio);
  }
  return Object()
      .num("wall_restitution", q.wall_restitution)
      .num("width", q.width)
      .num("packing_fraction", q.packing_fraction)
      .num("collision_ratio", ratio)
      .num("restitution", eps_tilde)
      .done();
}

}  // namespace

std::string predictions_json(const TheoryQuery& q) {
  Object o;
  o.str("waveform", q.waveform)
      .num("frequency", q.frequency)
      .num("amplitude", q.amplitude)
      .num("diameter", q.diameter)
      .num("gravity", q.tap.gravity)
      .num("v_peak", peak_velocity(q.tap))
      .num("restitution", q.restitution)
      .num("threshold", q.threshold)
      .num("launch_velocity", q.launch_velocity);
  const auto p = rest_time_predictions(1, q.restitution, q.tap, q.threshold, q.launch_velocity);
  add_coefficients(o, p.self_consistent, "");
  add_coefficients(o, p.printed, "_printed");
  add_coefficients(o, p.launch, "_launch");
  o.raw("rest_times", rest_times_json(q));
  if (std::isfinite(q.friction)) {
    o.raw("friction", Object()
                          .num("mu", q.friction)
                          .num("factor", friction_factor(q.friction))
                          .num("restitution", restitution_with_friction(q.restitution, q.friction))
                          .done());
  }
  o.raw("walls", walls_json(q));
  return o.done() + "\n";
}

namespace {

using Formula = std::function<double(const std::vector<double>&)>;

const std::map<std::string, std::pair<std::size_t, Formula>>& formulas() {
  using V = const std::vector<double>&;
  static const std::map<std::string, std::pair<std::size_t, Formula>> table{
      {"alpha", {4, [](V a) { return alpha(a[0], a[1], a[2], a[3]); }}},
      {"rest_collisions",
       {3, [](V a) { return rest_collisions(a[0], a[1], Variant::self_consistent, a[2]); }}},
      {"rest_collisions_printed",
       {2, [](V a) { return rest_collisions(a[0], a[1], Variant::printed); }}},
      {"gamma_launch", {2, [](V a) { return gamma_launch(a[0], a[1]); }}},
      {"rest_time_model", {4, [](V a) { return rest_time_model(a[0], a[1], a[2], a[3]); }}},
      {"column_height",
       {4,
        [](V a) {
          if (!(a[0] >= 1.0 && a[0] == std::floor(a[0]))) throw std::invalid_argument("N");
          return column_height(static_cast<int>(a[0]), a[1], a[2], a[3]);
        }}},
      {"friction_factor", {3, [](V a) { return friction_factor(a[0], a[1], a[2]); }}},
      {"wall_collision_ratio", {3, [](V a) { return wall_collision_ratio(a[0], a[1], a[2]); }}},
      {"restitution_with_walls", {3, [](V a) { return restitution_with_walls(a[0], a[1], a[2]); }}},
  };
  return table;
}

std::string evaluate_line(const std::string& line) {
  std::istringstream words(line);
  std::string name;
  words >> name;
  const auto it = formulas().find(name);
  if (it == formulas().end()) return "error: unknown formula '" + name + "'";
  std::vector<double> args;
  for (std::string w; words >> w;) {
    try {
      args.push_back(std::stod(w));
    } catch (const std::exception&) {
      return "error: '" + w + "' is not a number";
    }
  }
  if (args.size() != it->second.first)
    return "error: " + name + " takes " + std::to_string(it->second.first) + " arguments";
  try {
    const double x = it->second.second(args);
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    return json_number(x);
  } catch (const std::invalid_argument&) {
    return "nan";  // out of the formula's range, as numpy would give
  }
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    const auto a = cell.find_first_not_of(" \t\r");
    const auto b = cell.find_last_not_of(" \t\r");
    cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
  }
  return cells;
}

struct TableSet {
  std::string label;
  RestTimeSet data;
};

std::vector<TableSet> read_sets(std::istream& csv) {
  std::string line;
  if (!std::getline(csv, line)) throw std::invalid_argument("fit: empty table");
  const auto header = split_csv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < header.size(); ++k) col[header[k]] = k;
  if (!col.count("n") || !col.count("tau"))
    throw std::invalid_argument("fit: the header must name the columns n and tau");
  std::vector<TableSet> sets;
  std::map<std::string, std::size_t> index;
  for (int row = 2; std::getline(csv, line); ++row) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split_csv(line);
    if (cells.size() != header.size())
      throw std::invalid_argument("fit: row " + std::to_string(row) + " has " +
                                  std::to_string(cells.size()) + " cells, the header " +
                                  std::to_string(header.size()));
    const std::string label = col.count("set") ? cells[col["set"]] : "0";
    const auto [it, fresh] = index.emplace(label, sets.size());
    if (fresh) sets.push_back({label, {}});
    RestTimeSet& s = sets[it->second].data;
    try {
      s.n.push_back(std::stod(cells[col["n"]]));
      s.tau.push_back(std::stod(cells[col["tau"]]));
      if (col.count("sigma")) s.sigma.push_back(std::stod(cells[col["sigma"]]));
    } catch (const std::exception&) {
      throw std::invalid_argument("fit: row " + std::to_string(row) + ": not a number");
    }
  }
  return sets;
}

std::string fit_json(const TableSet& s, bool absolute_sigma) {
  Object o;
  o.raw("set", s.label.find_first_not_of("-0123456789") == std::string::npos && !s.label.empty()
                   ? s.label
                   : json_string(s.label));
  o.num("points", static_cast<double>(s.data.n.size()));
  FitOptions options;
  options.scale_covariance_by_chi2 = !absolute_sigma;
  try {
    const FitResult r = fit_rest_time(s.data.n, s.data.tau, s.data.sigma, options);
    o.num("alpha", r.params[0]).num("beta", r.params[1]).num("gamma", r.params[2]);
    o.num("alpha_err", r.std_errors[0])
        .num("beta_err", r.std_errors[1])
        .num("gamma_err", r.std_errors[2]);
    o.num("chi2", r.chi2).num("dof", r.dof).num("reduced_chi2", r.reduced_chi2);
    o.raw("converged", r.converged ? "true" : "false").str("message", r.message);
  } catch (const std::invalid_argument& e) {
    for (const char* k : {"alpha", "beta", "gamma", "alpha_err", "beta_err", "gamma_err", "chi2",
                          "dof", "reduced_chi2"})
      o.raw(k, "null");
    o.raw("converged", "false").str("message", e.what());
  }
  return o.done();
}

}  // namespace

long evaluate_lines(std::istream& in, std::ostream& out) {
  long count = 0;
  for (std::string line; std::getline(in, line); ++count) out << evaluate_line(line) << std::endl;
  return count;
}

std::string fit_rest_time_table(std::istream& csv, bool absolute_sigma) {
  std::string list = "[";
  const auto sets = read_sets(csv);
  for (std::size_t i = 0; i < sets.size(); ++i)
    list += (i ? ",\n " : "") + fit_json(sets[i], absolute_sigma);
  return list + "]\n";
}

}  // namespace tapdecay::theory
