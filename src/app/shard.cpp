#include "tapdecay/app/shard.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>

#include <fmt/format.h>

#include "tapdecay/io/files.hpp"
#include "tapdecay/io/hdf5.hpp"
#include "tapdecay/theory/theory.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::app {
namespace fs = std::filesystem;

Shard parse_shard(std::string_view text) {
  const auto bad = [&] {
    return InputError({"--shard '" + std::string(text) +
                       "': expected I/N with integers 1 <= I <= N (N >= 1), e.g. --shard 2/8"});
  };
  const auto slash = text.find('/');
  if (slash == std::string_view::npos) throw bad();
  const auto number = [&](std::string_view s) {
    if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string_view::npos)
      throw bad();
    return static_cast<std::size_t>(std::stoul(std::string(s)));
  };
  const Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.count < 1 || s.index < 1 || s.index > s.count) throw bad();
  return s;
}

namespace {

// Three significant digits, exactly representable steps: a last-bit difference of libm between
// machines moves a cost only when it sits on a rounding boundary.
double round_3_digits(double x) {
  if (!(x > 0.0) || !std::isfinite(x)) return 0.0;
  const double unit = std::pow(10.0, std::floor(std::log10(x)) - 2.0);
  return std::round(x / unit) * unit;
}

// The simulated time a run is expected to take after the tap starts: the waveform's end plus the
// theory's tau_r (Eq. 5 with self-consistent alpha and gamma, Eq. 7, 12, 15), at most max_time.
double expected_duration(const PreparedRun& run) {
  const core::Case& c = run.c;
  const double max_time = c.real("protocol.max_time");
  double tau = max_time;
  const double eps = c.real("contact.restitution");
  if (eps < 1.0) {
    try {
      const auto th = theory::rest_time_predictions(
          static_cast<int>(c.integer("scene.n_particles")), eps,
          theory::tap_of(*run.tap, c.real("scene.gravity")), c.real("protocol.rest_threshold"));
      if (std::isfinite(th.self_consistent.tau_r) && th.self_consistent.tau_r > 0)
        tau = std::min(tau, th.self_consistent.tau_r);
    } catch (const std::exception&) {
      // No prediction for this tap: the run may take max_time.
    }
  }
  return run.tap->end_time() + tau;
}

}  // namespace

double run_cost(const PreparedRun& run) {
  const double t = expected_duration(run);
  if (run.continuum)
    return round_3_digits(static_cast<double>(run.bsr.n_particles * run.bsr.nodes_per_particle) *
                          t / run.c.real("contact.contact_time"));
  return round_3_digits(static_cast<double>(run.dem.n_particles) * t / run.dem.dt);
}

std::vector<std::size_t> assign_runs(const std::vector<double>& costs, std::size_t count) {
  std::vector<std::size_t> order(costs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  std::vector<double> load(count, 0.0);
  std::vector<std::size_t> shard(costs.size(), 0);
  for (std::size_t i : order) {
    const auto least = std::min_element(load.begin(), load.end()) - load.begin();
    load[static_cast<std::size_t>(least)] += costs[i];
    shard[i] = static_cast<std::size_t>(least) + 1;
  }
  return shard;
}

fs::path shard_manifest_path(const fs::path& folder, Shard shard) {
  return folder / fmt::format("shard-{}-of-{}.h5", shard.index, shard.count);
}

ShardAssignment assign_shard(const core::Case& c, const std::vector<PreparedRun>& prepared,
                             const SweepResult& res, Shard shard) {
  ShardAssignment a;
  a.shard = shard;
  a.manifest = shard_manifest_path(res.folder, shard);
  a.case_text = c.to_toml();
  a.case_name = run_name(c);
  a.sweep_hash = sweep_hash(c);
  for (const auto& p : prepared) a.cost.push_back(run_cost(p));
  const std::vector<std::size_t> of = assign_runs(a.cost, shard.count);
  for (std::size_t i = 0; i < of.size(); ++i)
    if (of[i] == shard.index) {
      a.runs.push_back(i);
      a.files.push_back(res.folder / res.runs[i].file);
    }
  return a;
}

void write_shard_manifest(const ShardAssignment& a, const SweepResult& res) {
  std::vector<std::int64_t> run;
  std::vector<std::string> file, status, message;
  std::vector<double> cost;
  for (std::size_t i : a.runs) {
    const SweepRunRow& r = res.runs[i];
    run.push_back(static_cast<std::int64_t>(i));
    file.push_back(r.file.string());
    cost.push_back(a.cost[i]);
    status.push_back(a.complete ? r.record.status : "planned");
    message.push_back(a.complete ? r.record.message : "");
  }
  double total = 0.0, mine = 0.0;
  for (double x : a.cost) total += x;
  for (double x : cost) mine += x;
  io::write_atomically(a.manifest, [&](io::File& f) {
    f.attr("shard_index", static_cast<std::int64_t>(a.shard.index));
    f.attr("shard_count", static_cast<std::int64_t>(a.shard.count));
    f.attr("case", a.case_text);
    f.attr("case_name", a.case_name);
    f.attr("sweep_hash", a.sweep_hash);
    f.attr("n_runs", static_cast<std::int64_t>(res.runs.size()));
    f.attr("complete", static_cast<std::int64_t>(a.complete));
    f.attr("cost_share", total > 0 ? mine / total : 0.0);
    f.attr("tapdecay_version", std::string(kVersion));
    f.attr("created_utc", io::utc_now());
    f.write("run", run);
    f.write("file", file);
    f.write("cost", cost);
    f.write("status", status);
    f.write("message", message);
  });
}

ShardManifest read_shard_manifest(const fs::path& file) {
  try {
    io::File f(file, io::File::Mode::read);
    ShardManifest m;
    m.file = file;
    m.shard.index = static_cast<std::size_t>(f.attr_integer("shard_index"));
    m.shard.count = static_cast<std::size_t>(f.attr_integer("shard_count"));
    m.case_text = f.attr_string("case");
    m.case_name = f.attr_string("case_name");
    m.sweep_hash = f.attr_string("sweep_hash");
    m.version = f.attr_string("tapdecay_version");
    m.n_runs = f.attr_integer("n_runs");
    m.complete = f.attr_integer("complete") != 0;
    m.runs = f.read_integers("run");
    m.status = f.read_strings("status");
    m.message = f.read_strings("message");
    if (m.status.size() != m.runs.size() || m.message.size() != m.runs.size())
      throw std::runtime_error("its run, status and message lists differ in length");
    return m;
  } catch (const std::exception& e) {
    throw InputError({file.string() + ": not a readable shard manifest (" + e.what() + ")"});
  }
}

std::vector<fs::path> shard_manifests(const fs::path& folder) {
  std::vector<std::pair<std::pair<std::size_t, std::size_t>, fs::path>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    std::size_t i = 0, n = 0;
    char tail[4] = {};
    if (std::sscanf(name.c_str(), "shard-%zu-of-%zu.%3s", &i, &n, tail) == 3 &&
        std::string_view(tail) == "h5" && name == fmt::format("shard-{}-of-{}.h5", i, n))
      found.push_back({{n, i}, e.path()});
  }
  std::sort(found.begin(), found.end());
  std::vector<fs::path> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

}  // namespace tapdecay::app
