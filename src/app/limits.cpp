// Up-front limits (limits.hpp): estimates from the case's keys, refused with the estimate, the
// bound and the keys to change, before a run or sweep allocates or writes anything.
#include "tapdecay/app/limits.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "tapdecay/app/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/theory/theory.hpp"

namespace tapdecay::app {
namespace {

constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;

bool finite_positive(double x) {
  return std::isfinite(x) && x > 0.0;
}

// The height the continuum's Eulerian grid or the coarse-grained cells span: the column plus 1.5
// times the apex of a launch at 2 v_peak (as bsr.grid_height_over_d = 0 chooses it).
double span_height(const core::Case& c, double v_peak) {
  const double d = c.real("particles.diameter");
  const double column = static_cast<double>(c.integer("scene.n_particles")) * d;
  return column + 1.5 * (2.0 * v_peak) * (2.0 * v_peak) / (2.0 * c.real("scene.gravity"));
}

double v_peak_of(const core::Case& c) {
  const double amplitude = c.real("tap.amplitude_over_d") * c.real("particles.diameter") *
                           (1.0 + c.real("tap.amplitude_relative_shift"));
  return core::make_waveform(c.string("tap.waveform"), c.real("tap.frequency"), amplitude)
      ->peak_velocity();
}

// The run is named after output.name or, when that is empty, the case file's stem: both are file
// names in output.directory and must not leave it.
void check_run_name(const core::Case& c) {
  if (!c.string("output.name").empty()) return;  // the loader checked it
  const std::string name = run_name(c);
  if (const std::string p = core::file_name_problem(name); !p.empty())
    throw InputError({"output.name is empty, so the run is named after the case file " +
                      core::format_value(core::Value{c.source()}) + ": the name " +
                      core::format_value(core::Value{name}) + " " + p +
                      "; set output.name to such a name"});
}

// Derived quantities that every engine divides by or integrates with: finite and positive.
void check_derived(const core::Case& c, std::vector<std::string>& problems) {
  const double d = c.real("particles.diameter"), rho = c.real("particles.density");
  const double m = sphere_mass(d, rho), g = c.real("scene.gravity");
  const double v_peak = v_peak_of(c);
  const double e0 = 0.5 * static_cast<double>(c.integer("scene.n_particles")) * m * v_peak * v_peak;
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) problems.push_back(what);
  };
  need(finite_positive(m) && finite_positive(m * g * d),
       fmt::format("particles.diameter = {:g} m and particles.density = {:g} kg/m^3 give m = {:g} "
                   "kg and m g d = {:g} J: not finite and positive",
                   d, rho, m, m * g * d));
  need(
      finite_positive(e0),
      fmt::format("E0 = N m v_peak^2 / 2 = {:g} J (v_peak = {:g} m/s from tap.frequency = {:g} Hz, "
                  "tap.amplitude_over_d = {:g}) is not finite and positive",
                  e0, v_peak, c.real("tap.frequency"), c.real("tap.amplitude_over_d")));
  const auto tap = core::make_waveform(c.string("tap.waveform"), c.real("tap.frequency"), 1.0);
  need(std::isfinite(tap->end_time()) && std::isfinite(c.real("protocol.max_time")),
       fmt::format("tap.frequency = {:g} Hz gives a tap of {:g} s: not finite",
                   c.real("tap.frequency"), tap->end_time()));
  if (c.string("scene.engine") == "dem") {
    const double dt = c.real("integrator.dt_over_tc") * c.real("contact.contact_time");
    need(finite_positive(dt),
         fmt::format("integrator.dt_over_tc x contact.contact_time = dt = {:g} "
                     "s is not finite and positive",
                     dt));
  }
}

// A column of spheres on a line (and the continuum, its 1D model) has no tangential motion and no
// sides: keys of the multi-column scenes that would change nothing are refused, not ignored.
void check_column_keys(const core::Case& c, std::vector<std::string>& problems) {
  if (c.string("scene.type") != "column1d") return;
  for (const char* key : {"contact.friction", "contact.base_friction", "walls.friction"})
    if (c.real(key) > 0.0)
      problems.push_back(fmt::format(
          "{} = {:g} with scene.type = \"column1d\": a column on a line has no tangential "
          "motion, so friction would be ignored; allowed 0 here (friction needs slot2d or box3d)",
          key, c.real(key)));
  if (c.string("scene.lateral_boundary") == "periodic")
    problems.push_back(
        "scene.lateral_boundary = \"periodic\" with scene.type = \"column1d\": a column has no "
        "sides, so the boundary would be ignored; allowed \"walls\" here (periodic sides need "
        "box3d)");
}

// The largest of the theory's rest times (Eq. 5: self-consistent, as printed, and with a launch at
// (1 + eps) v_peak) for the case's column; infinite for eps = 1.
double theory_rest_time(const core::Case& c) {
  const double eps = c.real("contact.restitution");
  if (!(eps < 1.0)) return std::numeric_limits<double>::infinity();
  const double v_peak = v_peak_of(c);
  const auto p =
      theory::rest_time_predictions(static_cast<int>(c.integer("scene.n_particles")), eps,
                                    theory::Tap{v_peak, c.real("scene.gravity")},
                                    c.real("protocol.rest_threshold"), (1.0 + eps) * v_peak);
  double tau = 0.0;
  for (double t : {p.self_consistent.tau_r, p.printed.tau_r, p.launch.tau_r})
    if (!(t <= tau)) tau = t;  // a NaN counts as unbounded
  return tau;
}

// The nodes or cells of a continuum run: N x bsr.nodes_per_particle Lagrangian nodes, or the
// Eulerian grid's height over its cell d / bsr.nodes_per_particle.
double continuum_nodes(const core::Case& c) {
  const double per_d = static_cast<double>(c.integer("bsr.nodes_per_particle"));
  if (c.string("bsr.discretisation") != "eulerian")
    return static_cast<double>(c.integer("scene.n_particles")) * per_d;
  const double d = c.real("particles.diameter"), grid = c.real("bsr.grid_height_over_d");
  return (grid > 0.0 ? grid * d : span_height(c, v_peak_of(c))) / d * per_d;
}

void check_output_size(const core::Case& c, std::vector<std::string>& problems) {
  const OutputEstimate e = estimate_output(c);
  if (!(e.bytes() <= kMaxOutputGiB * kGiB)) {
    std::string msg = fmt::format(
        "output.sample_interval = {:g} s with protocol.max_time = {:g} s: an estimated run of "
        "{:.4g} "
        "s ({:g} x the theory's rest time, or max_time), {:.3g} samples of {:g} bytes, an "
        "estimated {:.3g} GiB of output (limit {:g} GiB); raise output.sample_interval or lower "
        "protocol.max_time",
        c.real("output.sample_interval"), c.real("protocol.max_time"), e.run_time,
        kRunTimeOverRestTime, e.samples, e.bytes_per_sample, e.bytes() / kGiB, kMaxOutputGiB);
    if (c.boolean("output.trajectories")) msg += ", or set output.trajectories = false";
    problems.push_back(msg);
  }
  if (c.string("scene.engine") == "bsr" && !(continuum_nodes(c) <= kMaxContinuumNodes))
    problems.push_back(fmt::format(
        "bsr.nodes_per_particle = {} with scene.n_particles = {} ({} grid{}): {:.3g} nodes, above "
        "the limit of {:g}; lower bsr.nodes_per_particle{}",
        c.integer("bsr.nodes_per_particle"), c.integer("scene.n_particles"),
        c.string("bsr.discretisation"),
        c.string("bsr.discretisation") == "eulerian"
            ? fmt::format(", bsr.grid_height_over_d = {:g}", c.real("bsr.grid_height_over_d"))
            : std::string(),
        continuum_nodes(c), kMaxContinuumNodes,
        c.string("bsr.discretisation") == "eulerian" ? " or bsr.grid_height_over_d" : ""));
}

}  // namespace

OutputEstimate estimate_output(const core::Case& c) {
  OutputEstimate e;
  const double interval = c.real("output.sample_interval");
  if (!(interval > 0.0)) return e;
  const double tap =
      core::make_waveform(c.string("tap.waveform"), c.real("tap.frequency"), 1.0)->end_time();
  e.run_time =
      std::min(c.real("protocol.max_time"), tap + kRunTimeOverRestTime * theory_rest_time(c));
  e.samples = std::floor(e.run_time / interval) + 1.0;
  const bool dem = c.string("scene.engine") == "dem";
  const bool multi = c.string("scene.type") != "column1d";
  const double n = static_cast<double>(c.integer("scene.n_particles"));
  const double d = c.real("particles.diameter");
  double values = 7.0 + (dem ? 0.5 : 0.0);  // time, energies, z_cm, v_cm; the int32 contacts
  if (dem && multi) values += 9.0;          // temperatures, collisions, rates, packing fraction
  const bool cg = dem && c.boolean("coarse_grain.enabled");
  if (dem && (c.boolean("output.trajectories") || cg)) values += n * (multi ? 6.0 : 2.0);
  if (!dem && c.boolean("output.trajectories")) {
    const double per_d = static_cast<double>(c.integer("bsr.nodes_per_particle"));
    const double grid = c.real("bsr.grid_height_over_d");
    const double height = grid > 0.0 ? grid * d : span_height(c, v_peak_of(c));
    values += 1.0 + (c.string("bsr.discretisation") == "eulerian" ? height / d * per_d : n * per_d);
  }
  if (cg)  // five profiles over the cells of the span
    values += 5.0 * span_height(c, v_peak_of(c)) / (c.real("coarse_grain.spacing_over_d") * d);
  e.bytes_per_sample = 8.0 * values;
  return e;
}

void check_run_limits(const core::Case& c) {
  check_run_name(c);
  std::vector<std::string> problems;
  check_derived(c, problems);
  check_column_keys(c, problems);
  check_output_size(c, problems);
  if (!problems.empty()) throw InputError(std::move(problems));
}

void check_sweep_limits(const core::Case& c) {
  const core::SweepSpec& s = c.sweep();
  const std::size_t points = s.point_count();  // saturates instead of wrapping
  const auto members = static_cast<std::size_t>(s.ensemble);
  if (points > kMaxSweepRuns / members) {
    std::string axes;
    for (const auto& a : s.axes)
      axes += fmt::format("{}{} ({} values)", axes.empty() ? "" : " x ", a.key, a.values.size());
    throw InputError({fmt::format(
        "the sweep has {} points ({}) x sweep.ensemble = {}: {:.4g} runs, above the limit of {} "
        "runs; shorten the lists of [sweep.vary] or lower sweep.ensemble",
        points == std::numeric_limits<std::size_t>::max() ? std::string("more than 1.8e19")
                                                          : std::to_string(points),
        axes, members, static_cast<double>(points) * static_cast<double>(members), kMaxSweepRuns)});
  }
  check_run_limits(c.without_sweep());
}

}  // namespace tapdecay::app
