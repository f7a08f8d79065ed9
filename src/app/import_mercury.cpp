#include "tapdecay/app/import_mercury.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::app {
namespace {

namespace fs = std::filesystem;

// A text file read line by line, each error naming the file and the line.
class Lines {
 public:
  explicit Lines(const fs::path& file) : file_(file), in_(file) {
    if (!in_) throw InputError({file.string() + ": cannot be opened"});
  }
  // The next line's whitespace-separated tokens; false at the end of the file. Blank lines skip.
  bool next(std::vector<std::string_view>& tokens) {
    while (std::getline(in_, text_)) {
      ++line_;
      tokens.clear();
      std::size_t i = 0;
      while (i < text_.size()) {
        while (i < text_.size() && std::isspace(static_cast<unsigned char>(text_[i]))) ++i;
        std::size_t j = i;
        while (j < text_.size() && !std::isspace(static_cast<unsigned char>(text_[j]))) ++j;
        if (j > i) tokens.emplace_back(text_.data() + i, j - i);
        i = j;
      }
      if (!tokens.empty()) return true;
    }
    return false;
  }
  InputError error(const std::string& what) const {
    return InputError({fmt::format("{}:{}: {}", file_.string(), line_, what)});
  }
  // A finite real number, all of the token.
  double real(std::string_view t, const char* what) const {
    double x = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), x);
    if (ec != std::errc{} || end != t.data() + t.size() || !std::isfinite(x))
      throw error(fmt::format("{} = '{}' is not a finite number", what, t));
    return x;
  }
  bool is_number(std::string_view t) const {
    double x = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), x);
    return ec == std::errc{} && end == t.data() + t.size();
  }
  const fs::path& file() const { return file_; }
  int line() const { return line_; }

 private:
  fs::path file_;
  std::ifstream in_;
  std::string text_;
  int line_ = 0;
};

// The .data files of PREFIX: PREFIX.data, else PREFIX.data.N in the order of N.
std::vector<fs::path> data_files(const fs::path& prefix) {
  const fs::path one = fs::path(prefix.string() + ".data");
  if (fs::is_regular_file(one)) return {one};
  const fs::path dir = prefix.has_parent_path() ? prefix.parent_path() : fs::path(".");
  const std::string stem = prefix.filename().string() + ".data.";
  std::vector<std::pair<unsigned long long, fs::path>> numbered;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (!name.starts_with(stem) || name.size() == stem.size()) continue;
    const std::string_view digits = std::string_view(name).substr(stem.size());
    if (digits.size() > 18 ||
        !std::all_of(digits.begin(), digits.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      continue;
    numbered.emplace_back(std::stoull(std::string(digits)), e.path());
  }
  if (numbered.empty())
    throw InputError({fmt::format("{}: no such file (nor {}N, one file per time step)",
                                  one.string(), (dir / stem).string())});
  std::sort(numbered.begin(), numbered.end());
  std::vector<fs::path> files;
  for (auto& [n, p] : numbered) files.push_back(std::move(p));
  return files;
}

// One MercuryDPM time step in its own axes (3D: x y z; 2D: x y, y up).
struct MercuryStep {
  double time = 0.0, min[3] = {0, 0, 0};
  std::vector<double> pos[3], vel[3], omega[3], radius;
};

// The time steps of one .data file; dim is 2 or 3, fixed by the first header read (0: not yet).
void read_data_file(const fs::path& file, std::size_t n_case, int& dim,
                    std::vector<MercuryStep>& steps) {
  Lines in(file);
  std::vector<std::string_view> t;
  while (in.next(t)) {
    // The header: N time xmin ymin zmin xmax ymax zmax (3D) or N time xmin ymin xmax ymax (2D).
    if (dim == 0) dim = t.size() == 8 ? 3 : t.size() == 6 ? 2 : 0;
    if (dim == 0 || t.size() != static_cast<std::size_t>(dim == 3 ? 8 : 6))
      throw in.error(fmt::format(
          "expected a time step's header 'N time xmin ymin{} xmax ymax{}' ({} values), found {} "
          "values (a wrong particle count N in the step before?)",
          dim == 2 ? "" : " zmin", dim == 2 ? "" : " zmax", dim == 2 ? 6 : 8, t.size()));
    const double n_real = in.real(t[0], "N");
    if (!(n_real >= 0.0 && n_real == std::floor(n_real)))
      throw in.error(fmt::format("N = '{}' is not a particle count", t[0]));
    const auto n = static_cast<std::size_t>(n_real);
    if (n != n_case)
      throw in.error(
          fmt::format("N = {} particles; the case has scene.n_particles = {}", n, n_case));
    MercuryStep s;
    s.time = in.real(t[1], "time");
    for (int a = 0; a < dim; ++a) s.min[a] = in.real(t[2 + a], "the domain's minimum");
    for (auto* v : {&s.pos, &s.vel, &s.omega})
      for (auto& a : *v) a.reserve(n);
    // Particles: x y z vx vy vz radius alpha beta gamma omex omey omez info (3D, 14 values),
    // x y vx vy radius alpha omega info (2D, 8 values); more values (MPI flags) are ignored.
    const std::size_t width = dim == 3 ? 14 : 8;
    for (std::size_t i = 0; i < n; ++i) {
      if (!in.next(t))
        throw in.error(fmt::format(
            "the time step at t = {} ends after {} of its N = {} particles (a truncated file)",
            s.time, i, n));
      if (t.size() < width)
        throw in.error(
            fmt::format("particle {} of N = {}: {} values, expected {} (a wrong "
                        "particle count N?)",
                        i, n, t.size(), width));
      auto at = [&](std::size_t k) { return in.real(t[k], "a particle's value"); };
      if (dim == 3) {
        for (int a = 0; a < 3; ++a) {
          s.pos[a].push_back(at(a));
          s.vel[a].push_back(at(3 + a));
          s.omega[a].push_back(at(10 + a));
        }
        s.radius.push_back(at(6));
      } else {
        s.pos[0].push_back(at(0)), s.pos[1].push_back(at(1));
        s.vel[0].push_back(at(2)), s.vel[1].push_back(at(3));
        s.radius.push_back(at(4));
        // MercuryDPM reads the 2D angular velocity back with the opposite sign
        // (DPMBase::readNextDataFile): omega_z = -column 7.
        s.omega[2].push_back(-at(6));
      }
    }
    steps.push_back(std::move(s));
  }
}

// .ene: time gravitEnergy traKineticEnergy rotKineticEnergy elasticEnergy centerOfMassX Y Z, after
// a header line (DPMBase::writeEneHeader); a header repeated later (one per file) is skipped.
std::map<double, ImportedEnergy> read_ene(const fs::path& file) {
  if (!fs::is_regular_file(file))
    throw InputError({file.string() + ": no such file (MercuryDPM's energies, the cross-check of "
                                      "E(t))"});
  Lines in(file);
  std::map<double, ImportedEnergy> rows;
  std::vector<std::string_view> t;
  while (in.next(t)) {
    if (!in.is_number(t[0])) {
      if (t[0] == "time") continue;  // the header
      throw in.error(fmt::format("'{}' is neither a number nor the header's 'time'", t[0]));
    }
    if (t.size() < 5)
      throw in.error(
          fmt::format("{} values; expected time gravitEnergy traKineticEnergy "
                      "rotKineticEnergy elasticEnergy ...",
                      t.size()));
    const double time = in.real(t[0], "time");
    ImportedEnergy e;
    e.gravitational = in.real(t[1], "gravitEnergy");
    e.kinetic = in.real(t[2], "traKineticEnergy");
    e.rotational = in.real(t[3], "rotKineticEnergy");
    e.elastic = in.real(t[4], "elasticEnergy");
    rows[time] = e;
  }
  return rows;  // none: no cross-check
}

// The .ene row at a .data time step's time (both print the same clock), if any.
std::optional<ImportedEnergy> energy_at(const std::map<double, ImportedEnergy>& rows, double t) {
  const double tol = 1e-12 * std::abs(t);
  auto it = rows.lower_bound(t - tol);
  if (it != rows.end() && std::abs(it->first - t) <= tol) return it->second;
  return std::nullopt;
}

// One time step in this engine's axes: z up, the base's rest height at z = 0, the domain's
// minimum corner at x = y = 0; 2D (x, y up) becomes the slot's (x, z) at y = d/2, its out-of-plane
// axis -y (right-handed).
ImportedFrame to_frame(const MercuryStep& s, int dim, const double origin[3], double t0,
                       double half_d) {
  ImportedFrame f;
  f.time = s.time - t0;
  const std::size_t n = s.radius.size();
  auto shifted = [](const std::vector<double>& a, double by) {
    std::vector<double> out(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) out[i] = a[i] - by;
    return out;
  };
  f.x = shifted(s.pos[0], origin[0]);
  f.vx = s.vel[0];
  if (dim == 3) {
    f.y = shifted(s.pos[1], origin[1]);
    f.z = shifted(s.pos[2], origin[2]);
    f.vy = s.vel[1], f.vz = s.vel[2];
    f.wx = s.omega[0], f.wy = s.omega[1], f.wz = s.omega[2];
  } else {
    f.z = shifted(s.pos[1], origin[1]);
    f.vz = s.vel[1];
    f.y.assign(n, half_d);
    f.vy.assign(n, 0.0);
    f.wx.assign(n, 0.0), f.wz.assign(n, 0.0);
    f.wy.resize(n);
    for (std::size_t i = 0; i < n; ++i) f.wy[i] = -s.omega[2][i];
  }
  return f;
}

}  // namespace

ImportedRun read_mercury(const core::Case& c, const fs::path& prefix, const MercuryOptions& o) {
  const auto n = static_cast<std::size_t>(c.integer("scene.n_particles"));
  ImportedRun run;
  run.source = "mercury";
  run.case_text = c.without_sweep().to_toml();
  const std::vector<fs::path> files = data_files(prefix);
  const fs::path ene_file = fs::path(prefix.string() + ".ene");
  int dim = 0;
  std::vector<MercuryStep> steps;
  for (const auto& f : files) read_data_file(f, n, dim, steps);
  const auto energies = read_ene(ene_file);
  if (steps.empty()) throw InputError({files.front().string() + ": no time step"});
  if (dim == 2 && c.string("scene.type") == "box3d")
    throw InputError({files.front().string() +
                      ": a 2D MercuryDPM run (x, y up) needs scene.type = \"slot2d\" or "
                      "\"column1d\", not \"box3d\""});
  // The tap's start: the first time step at or after --tap-start (the relaxation before it is
  // left out); it must be that time.
  std::size_t first = 0;
  if (o.tap_start) {
    while (first < steps.size() && steps[first].time < *o.tap_start) ++first;
    if (first == steps.size() ||
        std::abs(steps[first].time - *o.tap_start) > 1e-12 * std::abs(*o.tap_start))
      throw InputError({fmt::format("--tap-start {}: no time step at that time in {}", *o.tap_start,
                                    files.front().string())});
  }
  const MercuryStep& rest = steps[first];
  // The domain's minimum corner, its vertical axis (z in 3D, y in 2D) at the base's height.
  const double base = o.base ? *o.base : rest.min[dim - 1];
  const double origin[3] = {rest.min[0], dim == 3 ? rest.min[1] : base, base};
  const double half_d = 0.5 * c.real("particles.diameter");
  const double density = c.real("particles.density");
  run.radius = rest.radius;
  for (double r : run.radius) run.mass.push_back(sphere_mass(2.0 * r, density));
  for (std::size_t k = first; k < steps.size(); ++k) {
    if (steps[k].radius != rest.radius)
      throw InputError(
          {fmt::format("{}: the radii change at t = {} s (MercuryDPM time); this "
                       "engine's particles keep theirs",
                       files.size() == 1 ? files[0].string() : files[k].string(), steps[k].time)});
    ImportedFrame f = to_frame(steps[k], dim, origin, rest.time, half_d);
    f.energy = energy_at(energies, steps[k].time);
    run.frames.push_back(std::move(f));
  }
  for (const auto& f : files) run.files.push_back(f.string());
  run.files.push_back(ene_file.string());
  return run;
}

}  // namespace tapdecay::app
