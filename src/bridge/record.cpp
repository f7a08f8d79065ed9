// Coarse-grained time series of DEM runs: case keys, recorder, /coarse_grain, `tapdecay cg`.
#include "tapdecay/bridge/record.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>

#include "tapdecay/bridge/continuum.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::bridge {
namespace {

// The settings without the checks that only a run needs (`tapdecay cg` ignores enabled).
CgSettings read_settings(const core::Case& c) {
  CgSettings s;
  const double d = c.real("particles.diameter");
  s.enabled = c.boolean("coarse_grain.enabled");
  s.kernel = parse_kernel_shape(c.string("coarse_grain.kernel"));
  s.boundary = parse_boundary(c.string("coarse_grain.boundary"));
  s.width = c.real("coarse_grain.width_over_d") * d;
  s.spacing = c.real("coarse_grain.spacing_over_d") * d;
  s.interval = c.real("coarse_grain.interval");
  s.time_width = c.real("coarse_grain.time_width");
  return s;
}

// Snapshot selection shared by the recorder and `tapdecay cg`: the first sample at or after each
// multiple of the interval (every sample when it is 0).
bool take_snapshot(double t, double interval, double& next) {
  if (!(interval > 0.0)) return true;
  if (t < next - 1e-9 * interval) return false;
  while (next <= t + 1e-9 * interval) next += interval;
  return true;
}

std::string utc_now() {
  const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// Refuse grids whose fields would not fit in memory (a bed thrown high with fine cells).
constexpr double kMaxValuesPerField = 2.5e7;

}  // namespace

CgSettings cg_settings(const core::Case& c) {
  CgSettings s = read_settings(c);
  if (!s.enabled) return s;
  std::vector<std::string> problems;
  if (c.string("scene.engine") != "dem")
    problems.push_back(
        "coarse_grain.enabled = true: coarse-graining applies to DEM runs (scene.engine = "
        "\"dem\")");
  if (!(c.real("output.sample_interval") > 0.0))
    problems.push_back("coarse_grain.enabled = true needs samples: set output.sample_interval > 0");
  if (s.interval > 0.0 && s.interval < c.real("output.sample_interval"))
    problems.push_back(
        "coarse_grain.interval must be 0 (every sample) or >= "
        "output.sample_interval: snapshots are taken from the samples");
  if (!problems.empty()) throw InputError(problems);
  return s;
}

double base_position(const core::Waveform& tap, double t) {
  return t > tap.end_time() ? tap.position(tap.end_time() + 1.0) : tap.position(t);
}

void coarse_grain_column(CgSeries& s) {
  const Kernel k(s.settings.kernel, 1, s.settings.width);
  const double c = k.cutoff(), h = s.settings.spacing;
  const bool mirror = s.settings.boundary == Boundary::mirror_base;
  s.fields.clear();
  s.edges.clear();
  if (s.time.empty()) return;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t t = 0; t < s.time.size(); ++t) {
    lo = std::min(lo, s.base[t]);
    for (double z : s.z[t]) {
      if (!mirror) lo = std::min(lo, z - c);
      hi = std::max(hi, z + c);
    }
    if (s.z[t].empty()) hi = std::max(hi, s.base[t] + h);
  }
  // Edges at multiples of h from z = 0: the cells of a continuum grid on [0, H].
  const long i0 = static_cast<long>(std::floor(lo / h)), i1 = static_cast<long>(std::ceil(hi / h));
  const double cells = static_cast<double>(i1 - i0);
  if (cells * static_cast<double>(s.time.size()) > kMaxValuesPerField)
    throw InputError({"coarse-graining: " + std::to_string(static_cast<long>(cells)) + " cells x " +
                      std::to_string(s.time.size()) +
                      " snapshots is too large; raise coarse_grain.spacing_over_d or "
                      "coarse_grain.interval"});
  for (long i = i0; i <= i1; ++i) s.edges.push_back(static_cast<double>(i) * h);
  std::vector<Fields> raw;
  raw.reserve(s.time.size());
  for (std::size_t t = 0; t < s.time.size(); ++t) {
    Particles p;
    p.dim = 1;
    p.x = s.z[t];
    p.v = s.v[t];
    p.m.assign(p.x.size(), s.mass);
    CgOptions o;
    o.boundary = s.settings.boundary;
    o.base = s.base[t];
    raw.push_back(profile_cells(p, k, s.edges, o));
  }
  s.fields = time_smooth(raw, s.time, s.settings.time_width);
}

void write_coarse_grain(io::Location& where, const CgSeries& s) {
  io::Group g = where.create_group("coarse_grain");
  const Kernel k(s.settings.kernel, 1, s.settings.width);
  g.attr("kernel", std::string(kernel_shape_name(s.settings.kernel)));
  g.attr("boundary", std::string(boundary_name(s.settings.boundary)));
  g.attr("dimension", std::int64_t{1});
  g.attr("width", s.settings.width);
  g.attr("cutoff", k.cutoff());
  g.attr("spacing", s.settings.spacing);
  g.attr("interval", s.settings.interval);
  g.attr("time_width", s.settings.time_width);
  g.attr("particle_mass", s.mass);
  g.attr("n_particles",
         static_cast<std::int64_t>(s.z.empty() ? 0 : static_cast<std::int64_t>(s.z[0].size())));
  g.attr("density_floor", s.fields.empty() ? 0.0 : s.fields[0].density_floor);
  g.write("time", s.time);
  g.write("base", s.base);
  g.write("z_edges", s.edges);
  std::vector<double> centres;
  for (std::size_t i = 0; i + 1 < s.edges.size(); ++i)
    centres.push_back(0.5 * (s.edges[i] + s.edges[i + 1]));
  g.write("z", centres);
  const std::size_t nt = s.fields.size(), nz = centres.size();
  auto matrix = [&](const char* name, auto get) {
    std::vector<double> m;
    m.reserve(nt * nz);
    for (const Fields& f : s.fields) {
      const std::vector<double>& v = get(f);
      m.insert(m.end(), v.begin(), v.end());
    }
    g.write_matrix(name, nt, nz, m);
  };
  matrix("density", [](const Fields& f) -> const std::vector<double>& { return f.density; });
  matrix("momentum", [](const Fields& f) -> const std::vector<double>& { return f.momentum; });
  matrix("velocity", [](const Fields& f) -> const std::vector<double>& { return f.velocity; });
  matrix("kinetic_stress",
         [](const Fields& f) -> const std::vector<double>& { return f.kinetic_stress; });
  matrix("granular_temperature",
         [](const Fields& f) -> const std::vector<double>& { return f.granular_temperature; });
  // Integrals over the cells: the conservation checks and the energy split of the fields.
  std::vector<double> mass, momentum, flow, thermal;
  for (const Fields& f : s.fields) {
    double m = 0, p = 0, ef = 0, et = 0;
    for (std::size_t i = 0; i < nz; ++i) {
      const double dz = s.edges[i + 1] - s.edges[i];
      m += f.density[i] * dz;
      p += f.momentum[i] * dz;
      ef += 0.5 * f.density[i] * f.velocity[i] * f.velocity[i] * dz;
      et += 0.5 * f.kinetic_stress[i] * dz;
    }
    mass.push_back(m), momentum.push_back(p), flow.push_back(ef), thermal.push_back(et);
  }
  g.write("total_mass", mass);
  g.write("total_momentum", momentum);
  g.write("kinetic_energy_flow", flow);
  g.write("kinetic_energy_thermal", thermal);
}

CgRecorder::CgRecorder(const CgSettings& s, double mass, const core::Waveform& tap,
                       dem::Observer* forward)
    : tap_(tap), forward_(forward) {
  series_.settings = s;
  series_.mass = mass;
}

void CgRecorder::sample(const dem::Sample& smp) {
  if (smp.z && smp.v && take_snapshot(smp.time, series_.settings.interval, next_)) {
    series_.time.push_back(smp.time);
    series_.base.push_back(base_position(tap_, smp.time));
    series_.z.push_back(*smp.z);
    series_.v.push_back(*smp.v);
  }
  if (forward_) forward_->sample(smp);
}

void CgRecorder::progress(double t, double e, double thr) {
  if (forward_) forward_->progress(t, e, thr);
}

void CgRecorder::finish(io::Location& f) {
  coarse_grain_column(series_);
  write_coarse_grain(f, series_);
}

CgFileResult coarse_grain_run_file(const std::filesystem::path& run,
                                   const std::filesystem::path& out,
                                   const std::vector<std::string>& overrides,
                                   const ContinuumStart* continuum) {
  if (!std::filesystem::exists(run)) throw InputError({run.string() + ": no such file"});
  if (std::filesystem::exists(out) && std::filesystem::equivalent(run, out))
    throw InputError({"the output file must differ from the run file " + run.string()});
  CgFileResult result;
  CgSeries& s = result.series;
  std::string case_text;
  std::unique_ptr<core::Waveform> tap;
  bsr::Material material;
  double gravity = 0.0;
  {
    io::File f(run, io::File::Mode::read);
    if (!f.has_attr("case") || !f.has("summary"))
      throw InputError({run.string() + ": not a complete tapdecay run file"});
    case_text = f.attr_string("case");
    {
      io::Group summary = f.open_group("summary");
      if (summary.has_attr("engine") && summary.attr_string("engine") != "dem")
        throw InputError({run.string() + ": a " + summary.attr_string("engine") +
                          " (continuum) run has no particles to coarse-grain"});
    }
    if (!f.has("trajectories"))
      throw InputError({run.string() +
                        ": no /trajectories; rerun the case with output.trajectories = true (or "
                        "with coarse_grain.enabled = true, which stores /coarse_grain directly)"});
    const core::Case c = core::Case::from_string(case_text, run.string(), overrides);
    s.settings = read_settings(c);
    io::Group summary = f.open_group("summary");
    s.mass = summary.attr_real("mass");
    const auto n = static_cast<std::size_t>(summary.attr_integer("n_particles"));
    tap = core::make_waveform(c.string("tap.waveform"), summary.attr_real("frequency"),
                              summary.attr_real("amplitude"));
    material = case_material(c);
    gravity = c.real("scene.gravity");
    const std::vector<double> time = f.open_group("series").read_reals("time");
    io::Group traj = f.open_group("trajectories");
    const std::vector<double> z = traj.read_reals("z"), v = traj.read_reals("v");
    if (z.size() != time.size() * n || v.size() != z.size())
      throw InputError({run.string() + ": /trajectories do not match /series/time and N"});
    double next = 0.0;
    for (std::size_t t = 0; t < time.size(); ++t) {
      if (!take_snapshot(time[t], s.settings.interval, next)) continue;
      s.time.push_back(time[t]);
      s.base.push_back(base_position(*tap, time[t]));
      s.z.emplace_back(z.begin() + t * n, z.begin() + (t + 1) * n);
      s.v.emplace_back(v.begin() + t * n, v.begin() + (t + 1) * n);
    }
    case_text = c.to_toml();
  }
  coarse_grain_column(s);
  if (continuum)
    result.continuum = std::make_shared<ContinuumComparison>(
        continue_with_bsr(s, material, gravity, *tap, *continuum));
  std::filesystem::create_directories(out.parent_path().empty() ? std::filesystem::path(".")
                                                                : out.parent_path());
  const std::filesystem::path part = out.string() + ".part";
  try {
    {
      io::File f(part, io::File::Mode::create);
      f.attr("tapdecay_version", std::string(kVersion));
      f.attr("source", run.string());
      f.attr("case", case_text);
      f.attr("created_utc", utc_now());
      write_coarse_grain(f, s);
      if (result.continuum) write_continuum(f, *result.continuum);
    }
    std::filesystem::rename(part, out);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(part, ec);
    throw;
  }
  return result;
}

}  // namespace tapdecay::bridge
