#include "tapdecay/app/run.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "tapdecay/bridge/record.hpp"
#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/io/hdf5.hpp"
#include "tapdecay/theory/theory.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::app {
namespace {

std::string utc_now() {
  const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// Streams the samples of a run into chunked datasets of /series (and /trajectories) while it runs.
class SeriesWriter final : public dem::Observer {
 public:
  SeriesWriter(io::File& f, int n, bool trajectories, dem::Observer* forward,
               bool multi_column = false)
      : series_(f.create_group("series")),
        time_(series_, "time"),
        energy_(series_, "energy"),
        kinetic_(series_, "kinetic"),
        grav_(series_, "gravitational"),
        elastic_(series_, "elastic"),
        zcm_(series_, "z_cm"),
        vcm_(series_, "v_cm"),
        contacts_(series_, "contacts"),
        n_(n),
        forward_(forward) {
    if (trajectories) traj_ = std::make_unique<io::Group>(f.create_group("trajectories"));
    if (multi_column) multi_ = std::make_unique<MultiColumn>(series_);
  }
  void sample(const dem::Sample& s) override {
    time_.push(s.time);
    energy_.push(s.energy);
    kinetic_.push(s.kinetic);
    grav_.push(s.gravitational);
    elastic_.push(s.elastic);
    zcm_.push(s.z_cm);
    vcm_.push(s.v_cm);
    contacts_.push(s.contacts);
    if (traj_ && s.z) {
      z_.insert(z_.end(), s.z->begin(), s.z->end());
      v_.insert(v_.end(), s.v->begin(), s.v->end());
      if (s.x) {
        x_.insert(x_.end(), s.x->begin(), s.x->end());
        y_.insert(y_.end(), s.y->begin(), s.y->end());
        vx_.insert(vx_.end(), s.vx->begin(), s.vx->end());
        vy_.insert(vy_.end(), s.vy->begin(), s.vy->end());
      }
    }
    if (multi_) multi_->sample(s, n_);
    if (forward_) forward_->sample(s);
  }
  void progress(double t, double e, double thr) override {
    if (forward_) forward_->progress(t, e, thr);
  }
  void finish() {
    time_.flush(), energy_.flush(), kinetic_.flush(), grav_.flush(), elastic_.flush();
    zcm_.flush(), vcm_.flush(), contacts_.flush();
    if (multi_) multi_->finish(series_);
    if (traj_) {
      const std::size_t rows = z_.size() / static_cast<std::size_t>(n_);
      traj_->write_matrix("z", rows, static_cast<std::size_t>(n_), z_);
      traj_->write_matrix("v", rows, static_cast<std::size_t>(n_), v_);
      // slot2d and box3d: the lateral coordinates too, so that `tapdecay cg` can make full grids.
      if (!x_.empty())
        for (const auto& [name, data] :
             {std::pair<const char*, const std::vector<double>*>{"x", &x_},
              {"y", &y_},
              {"vx", &vx_},
              {"vy", &vy_}})
          traj_->write_matrix(name, rows, static_cast<std::size_t>(n_), *data);
    }
  }

 private:
  io::Group series_;
  io::Appender<double> time_, energy_, kinetic_, grav_, elastic_, zcm_, vcm_;
  io::Appender<std::int32_t> contacts_;
  std::unique_ptr<io::Group> traj_;
  std::vector<double> z_, v_, x_, y_, vx_, vy_;
  int n_;
  dem::Observer* forward_;

  // Slot and box scenes (issue #4): temperatures, collision counts and rates, packing fraction
  // and its z profile (docs/output.md).
  struct MultiColumn {
    explicit MultiColumn(io::Group& g)
        : tx(g, "temperature_x"),
          ty(g, "temperature_y"),
          tz(g, "temperature_z"),
          aniso(g, "anisotropy"),
          cpp(g, "collisions_pp"),
          cpw(g, "collisions_pw"),
          zpp(g, "rate_pp"),
          zpw(g, "rate_pw"),
          phi(g, "packing_fraction") {}
    void sample(const dem::Sample& s, int n) {
      tx.push(s.temperature_x), ty.push(s.temperature_y), tz.push(s.temperature_z);
      aniso.push(s.temperature_z / s.temperature_x);
      cpp.push(static_cast<double>(s.collisions_pp));
      cpw.push(static_cast<double>(s.collisions_pw));
      // Collisions per particle per second over the interval since the previous sample.
      const double span = static_cast<double>(n) * (s.time - last_t);
      const bool first = rows == 0;
      zpp.push(first ? std::nan("") : static_cast<double>(s.collisions_pp - last_pp) / span);
      zpw.push(first ? std::nan("") : static_cast<double>(s.collisions_pw - last_pw) / span);
      last_t = s.time, last_pp = s.collisions_pp, last_pw = s.collisions_pw;
      phi.push(s.packing_fraction);
      if (s.packing_profile) {
        cols = s.packing_profile->size();
        profile.insert(profile.end(), s.packing_profile->begin(), s.packing_profile->end());
      }
      ++rows;
    }
    void finish(io::Group& g) {
      tx.flush(), ty.flush(), tz.flush(), aniso.flush(), cpp.flush(), cpw.flush();
      zpp.flush(), zpw.flush(), phi.flush();
      if (cols > 0) g.write_matrix("packing_profile", rows, cols, profile);
    }
    io::Appender<double> tx, ty, tz, aniso, cpp, cpw, zpp, zpw, phi;
    std::vector<double> profile;
    std::size_t rows = 0, cols = 0;
    double last_t = 0.0;
    std::int64_t last_pp = 0, last_pw = 0;
  };
  std::unique_ptr<MultiColumn> multi_;
};

// The theory beside the measurement (Eq. 5, 7, 12, 15): as the paper means it (v_peak), as printed,
// and with the measured launch speed. rec.v_peak is the run's waveform's peak_velocity(), so this
// is theory::tap_of(waveform, g) for every waveform.
void add_theory(RunRecord& rec) {
  if (rec.restitution < 1.0) {
    const auto p = theory::rest_time_predictions(rec.n_particles, rec.restitution,
                                                 theory::Tap{rec.v_peak, rec.gravity},
                                                 rec.threshold, rec.launch_velocity);
    rec.theory_tau_r = p.self_consistent.tau_r;
    rec.theory_tau_r_printed = p.printed.tau_r;
    rec.theory_tau_r_launch = p.launch.tau_r;
  } else {
    rec.theory_tau_r = rec.theory_tau_r_printed = rec.theory_tau_r_launch =
        std::numeric_limits<double>::infinity();
  }
}

RunRecord make_record(const core::Case& c, const dem::DemParameters& p, const dem::TapResult& r) {
  RunRecord rec;
  rec.status = r.at_rest ? "at_rest" : "not_at_rest";
  rec.n_particles = p.n_particles;
  rec.restitution = p.restitution;
  rec.wall_restitution = p.wall_restitution;
  rec.amplitude_over_d = c.real("tap.amplitude_over_d");
  rec.amplitude = p.amplitude;
  rec.frequency = p.frequency;
  rec.diameter = p.diameter;
  rec.mass = p.mass;
  rec.gravity = p.gravity;
  rec.contact_time = p.contact_time;
  rec.dt = p.dt;
  rec.threshold = p.protocol.rest_threshold;
  rec.v_peak = r.v_peak;
  rec.tau_r = r.tau_r;
  rec.e0 = r.e0;
  rec.e_max = r.e_max;
  rec.t_e_max = r.t_e_max;
  rec.launch_velocity = r.launch_velocity;
  rec.launch_time = r.launch_time;
  rec.collisions_pp = r.collisions_pp;
  rec.collisions_pw = r.collisions_pw;
  rec.steps_taken = r.steps_taken;
  rec.steps_plain = r.steps_plain;
  rec.end_time = static_cast<double>(r.steps_plain) * p.dt;
  rec.contact_steps = r.contact_steps;
  rec.relax_steps = r.relax_steps;
  add_theory(rec);
  return rec;
}

void write_record(io::Location& s, const RunRecord& r) {
  s.attr("engine", r.engine);
  s.attr("status", r.status);
  if (r.engine == "bsr") {
    s.attr("relaxed_height", r.relaxed_height);
    s.attr("energy_budget_residual", r.energy_budget_residual);
    s.attr("mass_lost", r.mass_lost);
    for (auto [name, v] : std::initializer_list<std::pair<const char*, std::int64_t>>{
             {"cvode_steps", r.cvode_steps},
             {"cvode_rhs_evals", r.cvode_rhs_evals},
             {"cvode_jac_evals", r.cvode_jac_evals},
             {"cvode_nonlinear_iters", r.cvode_nonlinear_iters},
             {"cvode_linear_iters", r.cvode_linear_iters},
             {"cvode_error_test_fails", r.cvode_error_test_fails}})
      s.attr(name, v);
  }
  s.attr("n_particles", static_cast<std::int64_t>(r.n_particles));
  for (auto [name, v] : std::initializer_list<std::pair<const char*, double>>{
           {"restitution", r.restitution},
           {"wall_restitution", r.wall_restitution},
           {"amplitude_over_d", r.amplitude_over_d},
           {"amplitude", r.amplitude},
           {"frequency", r.frequency},
           {"diameter", r.diameter},
           {"mass", r.mass},
           {"gravity", r.gravity},
           {"contact_time", r.contact_time},
           {"dt", r.dt},
           {"threshold", r.threshold},
           {"v_peak", r.v_peak},
           {"tau_r", r.tau_r},
           {"e0", r.e0},
           {"e_max", r.e_max},
           {"t_e_max", r.t_e_max},
           {"launch_velocity", r.launch_velocity},
           {"launch_time", r.launch_time},
           {"wall_time_s", r.wall_time_s},
           {"end_time", r.end_time},
           {"theory_tau_r", r.theory_tau_r},
           {"theory_tau_r_printed", r.theory_tau_r_printed},
           {"theory_tau_r_launch", r.theory_tau_r_launch}})
    s.attr(name, v);
  for (auto [name, v] : std::initializer_list<std::pair<const char*, std::int64_t>>{
           {"collisions_pp", r.collisions_pp},
           {"collisions_pw", r.collisions_pw},
           {"steps_taken", r.steps_taken},
           {"steps_plain", r.steps_plain},
           {"contact_steps", r.contact_steps},
           {"relax_steps", r.relax_steps}})
    s.attr(name, v);
}

// Writes a run file atomically: to FILE.part, renamed when complete; nothing is left on failure.
// `body` fills the file between the root attributes and the states common to both engines.
template <class Body>
void write_run_file(const std::filesystem::path& file, const core::Case& c, Body body) {
  std::filesystem::create_directories(file.parent_path().empty() ? std::filesystem::path(".")
                                                                 : file.parent_path());
  const std::filesystem::path part = file.string() + ".part";
  try {
    {
      io::File f(part, io::File::Mode::create);
      f.attr("tapdecay_version", std::string(kVersion));
      f.attr("case", c.without_sweep().to_toml());
      f.attr("created_utc", utc_now());
      body(f);
    }
    std::filesystem::rename(part, file);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(part, ec);
    throw;
  }
}

void write_outcome(io::File& f, const RunRecord& rec, const std::vector<double>& rest_z,
                   const std::vector<double>& final_z, const std::vector<double>& final_v) {
  f.attr("status", rec.status);
  io::Group s = f.create_group("summary");
  write_record(s, rec);
  f.create_group("rest_state").write("z", rest_z);
  io::Group fin = f.create_group("final_state");
  fin.write("z", final_z);
  fin.write("v", final_v);
}

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  return fmt::format("{:.17g}", x);
}

}  // namespace

std::string run_name(const core::Case& c) {
  const std::string& name = c.string("output.name");
  if (!name.empty()) return name;
  if (!c.source().empty()) return std::filesystem::path(c.source()).stem().string();
  return "run";
}

std::filesystem::path run_file_path(const core::Case& c) {
  return std::filesystem::path(c.string("output.directory")) / (run_name(c) + ".h5");
}

namespace {

bsr::Material bsr_material(const core::Case& c) {
  const double d = c.real("particles.diameter");
  return {sphere_mass(d, c.real("particles.density")), d, c.real("contact.restitution"),
          c.real("contact.wall_restitution"), c.real("contact.contact_time")};
}

bsr::BsrSettings bsr_settings(const core::Case& c) {
  bsr::BsrSettings s;
  s.kernel = c.string("bsr.kernel");
  s.kernel_overrides =
      bsr::parse_overrides(c.string("bsr.kernel_parameters"), "bsr.kernel_parameters");
  s.wall_overrides = bsr::parse_overrides(c.string("bsr.wall_parameters"), "bsr.wall_parameters");
  s.discretisation = bsr::parse_discretisation(c.string("bsr.discretisation"));
  s.reconstruction = bsr::parse_reconstruction(c.string("bsr.reconstruction"));
  {
    const std::string rr = c.string("bsr.rest_reference");
    s.rest_reference = rr == "relaxed"   ? bsr::RestReference::relaxed
                       : rr == "settled" ? bsr::RestReference::settled
                                         : bsr::RestReference::automatic;
  }
  s.base = c.string("bsr.base") == "mirror" ? bsr::BaseTreatment::mirror
                                            : bsr::BaseTreatment::wall_kernel;
  s.grid_height = c.real("bsr.grid_height_over_d") * c.real("particles.diameter");
  s.n_particles = static_cast<int>(c.integer("scene.n_particles"));
  s.nodes_per_particle = static_cast<int>(c.integer("bsr.nodes_per_particle"));
  s.gravity = c.real("scene.gravity");
  s.cvode.method = bsr::parse_method(c.string("bsr.method"));
  s.cvode.rtol = c.real("bsr.rtol");
  s.cvode.atol = c.real("bsr.atol");
  s.cvode.max_steps = 10'000'000;
  s.relax_time = c.real("bsr.relax_time");
  s.rest_threshold = c.real("protocol.rest_threshold");
  s.max_time = c.real("protocol.max_time");
  s.sample_interval = c.real("output.sample_interval");
  s.profiles = c.boolean("output.trajectories");
  s.energy_budget = c.boolean("bsr.energy_budget");
  s.follow_flight = c.boolean("bsr.follow_flight");
  return s;
}

// The continuum engine: run, then write the run file in one go (its series are kept in memory).
RunRecord run_bsr_case(const core::Case& c, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const bsr::Material mat = bsr_material(c);
  const bsr::BsrSettings s = bsr_settings(c);
  const double amplitude = c.real("tap.amplitude_over_d") * mat.diameter *
                           (1.0 + c.real("tap.amplitude_relative_shift"));
  const auto tap =
      core::make_waveform(c.string("tap.waveform"), c.real("tap.frequency"), amplitude);
  const bsr::BsrResult r = bsr::run_bsr(s, mat, *tap);
  RunRecord rec;
  rec.engine = "bsr";
  rec.status = r.at_rest ? "at_rest" : "not_at_rest";
  rec.n_particles = s.n_particles;
  rec.restitution = mat.restitution;
  rec.wall_restitution = mat.wall_restitution;
  rec.amplitude_over_d = c.real("tap.amplitude_over_d");
  rec.amplitude = amplitude;
  rec.frequency = c.real("tap.frequency");
  rec.diameter = mat.diameter;
  rec.mass = mat.mass;
  rec.gravity = s.gravity;
  rec.contact_time = mat.contact_time;
  rec.dt = std::nan("");
  rec.threshold = s.rest_threshold;
  rec.v_peak = r.v_peak;
  rec.tau_r = r.tau_r;
  rec.e0 = r.e0;
  rec.e_max = r.e_max;
  rec.t_e_max = std::nan("");
  rec.launch_velocity = r.launch_velocity;
  rec.launch_time = std::nan("");
  rec.steps_taken = rec.cvode_steps = r.tap_stats.steps;
  rec.steps_plain = 0;
  rec.end_time = r.final_time;
  rec.relaxed_height = r.relaxed_height;
  rec.energy_budget_residual = r.energy_budget_residual;
  rec.mass_lost = r.mass_lost;
  rec.cvode_rhs_evals = r.tap_stats.rhs_evals;
  rec.cvode_jac_evals = r.tap_stats.jac_evals;
  rec.cvode_nonlinear_iters = r.tap_stats.nonlinear_iters;
  rec.cvode_linear_iters = r.tap_stats.linear_iters;
  rec.cvode_error_test_fails = r.tap_stats.error_test_fails;
  rec.relax_steps = r.relax_stats.steps;
  add_theory(rec);
  rec.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options.file.empty()) return rec;
  write_run_file(options.file, c, [&](io::File& f) {
    io::Group g = f.create_group("series");
    auto col = [&](auto get) {
      std::vector<double> v;
      for (const auto& x : r.series) v.push_back(get(x));
      return v;
    };
    g.write("time", col([](const bsr::BsrSample& x) { return x.time; }));
    g.write("energy", col([](const bsr::BsrSample& x) { return x.energy; }));
    g.write("kinetic", col([](const bsr::BsrSample& x) { return x.kinetic; }));
    g.write("gravitational", col([](const bsr::BsrSample& x) { return x.gravitational; }));
    g.write("elastic", col([](const bsr::BsrSample& x) { return x.interaction + x.wall; }));
    g.write("z_cm", col([](const bsr::BsrSample& x) { return x.z_cm; }));
    g.write("v_cm", col([](const bsr::BsrSample& x) { return x.v_cm; }));
    if (!r.profiles.empty()) {
      // /profiles: the continuum state at each sample (docs/output.md).
      io::Group p = f.create_group("profiles");
      p.write("time", r.profile_time);
      std::vector<double> flat;
      for (const auto& row : r.profiles) flat.insert(flat.end(), row.begin(), row.end());
      const std::size_t cols = r.profiles.front().size();
      if (s.discretisation == bsr::Discretisation::eulerian) {
        std::vector<double> centres(cols);
        for (std::size_t k = 0; k < cols; ++k)
          centres[k] = (static_cast<double>(k) + 0.5) * r.cell_width;
        p.write("cell_centre", centres);  // in the grid, which moves (docs/bsr.md)
        p.write("grid_position", r.profile_base);
        p.write_matrix("rho", r.profiles.size(), cols, flat);
      } else {
        p.write("node_mass",
                std::vector<double>(cols, mat.mass * s.n_particles / static_cast<double>(cols)));
        p.write_matrix("z", r.profiles.size(), cols, flat);
      }
    }
    write_outcome(f, rec, r.rest_z, r.final_z, r.final_u);
  });
  return rec;
}

}  // namespace

std::vector<std::string> validate_case(const core::Case& c) {
  // bridge (issue #5): throws InputError if [coarse_grain] cannot work with the case.
  const bool cg_unstored = bridge::cg_settings(c).enabled && !c.boolean("output.write_file");
  if (c.string("scene.engine") == "bsr") {
    if (c.string("scene.type") != "column1d")
      throw InputError(
          {"scene.engine = \"bsr\": the continuum engine solves the 1D column only "
           "(scene.type = \"column1d\"), not scene.type = \"" +
           c.string("scene.type") + "\""});
    // Throw InputError for an invalid kernel, parameter or override.
    const bsr::BsrSettings s = bsr_settings(c);
    auto named = [](const char* key, const InputError& e) {
      std::vector<std::string> p;
      for (const auto& x : e.problems()) p.push_back(std::string(key) + ": " + x);
      return InputError(std::move(p));
    };
    try {
      bsr::make_kernel(s.kernel, bsr_material(c), s.kernel_overrides);
    } catch (const InputError& e) {
      throw named("bsr.kernel_parameters", e);
    }
    try {
      bsr::make_wall_kernel(bsr_material(c), s.wall_overrides);
    } catch (const InputError& e) {
      throw named("bsr.wall_parameters", e);
    }
    return {};
  }
  std::vector<std::string> warnings = dem::dem_parameters(c).warnings;
  if (cg_unstored)
    warnings.push_back(
        "coarse_grain.enabled = true with output.write_file = false: no run file, so the "
        "coarse-grained fields are not computed");
  return warnings;
}

RunRecord run_case(const core::Case& c, const RunOptions& options) {
  if (c.string("scene.engine") == "bsr") {
    validate_case(c);
    return run_bsr_case(c, options);
  }
  const dem::DemParameters p = dem::dem_parameters(c);
  const auto start = std::chrono::steady_clock::now();
  RunRecord rec;
  if (options.file.empty()) {
    const dem::TapResult r = dem::run_dem(p, options.progress);
    rec = make_record(c, p, r);
  } else {
    write_run_file(options.file, c, [&](io::File& f) {
      SeriesWriter writer(f, p.n_particles, p.protocol.trajectories, options.progress,
                          p.scene_type != "column1d");
      // --- bridge (issue #5): /coarse_grain when the case asks. The recorder needs z and v in
      // every sample, so the engine hands them out; /trajectories stays as the case says.
      const bridge::CgSettings cgs = bridge::cg_settings(c);
      dem::DemParameters pr = p;
      pr.protocol.trajectories = p.protocol.trajectories || cgs.enabled;
      const auto cg_tap = core::make_waveform(p.waveform, p.frequency, p.amplitude);
      std::optional<bridge::CgRecorder> cg;
      if (cgs.enabled) cg.emplace(cgs, p.mass, *cg_tap, &writer);
      const dem::TapResult r = dem::run_dem(pr, cg ? &*cg : static_cast<dem::Observer*>(&writer));
      writer.finish();
      if (cg) cg->finish(f);
      // --- end bridge
      rec = make_record(c, p, r);
      rec.wall_time_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      write_outcome(f, rec, r.rest_z, r.final_z, r.final_v);
    });
    return rec;  // wall_time_s as stored in the file
  }
  rec.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rec;
}

RunRecord read_run_record(const std::filesystem::path& file) {
  io::File f(file, io::File::Mode::read);
  io::Group s = f.open_group("summary");
  RunRecord r;
  if (s.has_attr("engine")) r.engine = s.attr_string("engine");
  r.status = s.attr_string("status");
  if (r.engine == "bsr") {
    r.relaxed_height = s.attr_real("relaxed_height");
    if (s.has_attr("energy_budget_residual"))
      r.energy_budget_residual = s.attr_real("energy_budget_residual");
    if (s.has_attr("mass_lost")) r.mass_lost = s.attr_real("mass_lost");
    r.cvode_steps = s.attr_integer("cvode_steps");
    r.cvode_rhs_evals = s.attr_integer("cvode_rhs_evals");
    r.cvode_jac_evals = s.attr_integer("cvode_jac_evals");
    r.cvode_nonlinear_iters = s.attr_integer("cvode_nonlinear_iters");
    r.cvode_linear_iters = s.attr_integer("cvode_linear_iters");
    r.cvode_error_test_fails = s.attr_integer("cvode_error_test_fails");
  }
  r.n_particles = static_cast<int>(s.attr_integer("n_particles"));
  auto d = [&](const char* name) { return s.attr_real(name); };
  auto i = [&](const char* name) { return s.attr_integer(name); };
  r.restitution = d("restitution");
  r.wall_restitution = d("wall_restitution");
  r.amplitude_over_d = d("amplitude_over_d");
  r.amplitude = d("amplitude");
  r.frequency = d("frequency");
  r.diameter = d("diameter");
  r.mass = d("mass");
  r.gravity = d("gravity");
  r.contact_time = d("contact_time");
  r.dt = d("dt");
  r.threshold = d("threshold");
  r.v_peak = d("v_peak");
  r.tau_r = d("tau_r");
  r.e0 = d("e0");
  r.e_max = d("e_max");
  r.t_e_max = d("t_e_max");
  r.launch_velocity = d("launch_velocity");
  r.launch_time = d("launch_time");
  r.wall_time_s = d("wall_time_s");
  // Files written before end_time was recorded: the DEM's plain steps times dt.
  r.end_time = s.has_attr("end_time") ? d("end_time")
                                      : static_cast<double>(s.attr_integer("steps_plain")) * r.dt;
  r.theory_tau_r = d("theory_tau_r");
  r.theory_tau_r_printed = d("theory_tau_r_printed");
  r.theory_tau_r_launch = d("theory_tau_r_launch");
  r.collisions_pp = i("collisions_pp");
  r.collisions_pw = i("collisions_pw");
  r.steps_taken = i("steps_taken");
  r.steps_plain = i("steps_plain");
  r.contact_steps = i("contact_steps");
  r.relax_steps = i("relax_steps");
  return r;
}

std::string read_case_text(const std::filesystem::path& file) {
  io::File f(file, io::File::Mode::read);
  return f.attr_string("case");
}

void write_summary_json(const std::filesystem::path& file, const RunRecord& r) {
  std::ofstream out(file);
  out << "{\n"
      << "  \"status\": \"" << r.status << "\",\n"
      << "  \"n_particles\": " << r.n_particles << ",\n"
      << "  \"restitution\": " << json_number(r.restitution) << ",\n"
      << "  \"amplitude_over_d\": " << json_number(r.amplitude_over_d) << ",\n"
      << "  \"tau_r\": " << json_number(r.tau_r) << ",\n"
      << "  \"theory_tau_r\": " << json_number(r.theory_tau_r) << ",\n"
      << "  \"theory_tau_r_printed\": " << json_number(r.theory_tau_r_printed) << ",\n"
      << "  \"theory_tau_r_launch\": " << json_number(r.theory_tau_r_launch) << ",\n"
      << "  \"v_peak\": " << json_number(r.v_peak) << ",\n"
      << "  \"launch_velocity\": " << json_number(r.launch_velocity) << ",\n"
      << "  \"e0\": " << json_number(r.e0) << ",\n"
      << "  \"e_max\": " << json_number(r.e_max) << ",\n"
      << "  \"collisions_pp\": " << r.collisions_pp << ",\n"
      << "  \"collisions_pw\": " << r.collisions_pw << ",\n"
      << "  \"steps_taken\": " << r.steps_taken << ",\n"
      << "  \"steps_plain\": " << r.steps_plain << ",\n"
      << "  \"wall_time_s\": " << json_number(r.wall_time_s) << "\n"
      << "}\n";
}

std::string format_summary(const RunRecord& r) {
  std::string s;
  if (r.engine == "bsr")
    s += fmt::format("continuum (BSR), N = {}, eps = {}, A/d = {}, f = {} Hz, t_c = {:g} s\n",
                     r.n_particles, r.restitution, r.amplitude_over_d, r.frequency, r.contact_time);
  else
    s += fmt::format("N = {}, eps = {}, A/d = {}, f = {} Hz, t_c = {:g} s, dt = t_c/{:g}\n",
                     r.n_particles, r.restitution, r.amplitude_over_d, r.frequency, r.contact_time,
                     r.contact_time / r.dt);
  if (r.status == "at_rest")
    s += fmt::format("rest time tau_r      = {:.6g} s\n", r.tau_r);
  else
    s += fmt::format("not at rest by t = {:.6g} s (protocol.max_time)\n", r.end_time);
  s += fmt::format("theory (Eq. 5, v_peak, beta = 1) = {:.6g} s   as printed = {:.6g} s\n",
                   r.theory_tau_r, r.theory_tau_r_printed);
  s += fmt::format("theory with the measured launch speed = {:.6g} s\n", r.theory_tau_r_launch);
  s += fmt::format("launch speed = {:.4f} v_peak (v_peak = {:.4g} m/s), E_max = {:.4f} E0\n",
                   r.launch_velocity / r.v_peak, r.v_peak, r.e_max / r.e0);
  if (r.engine == "bsr") {
    s += fmt::format("relaxed column height = {:.4f} N d\n",
                     r.relaxed_height / (r.n_particles * r.diameter));
    if (!std::isnan(r.energy_budget_residual))
      s += fmt::format("energy budget (Eq. 17): max |E(t) - E(0) - W(t)| = {:.3g} E0\n",
                       r.energy_budget_residual);
    if (r.mass_lost > 0)
      s += fmt::format("mass lost through the grid's top = {:.3g} of the total\n", r.mass_lost);
    s += fmt::format(
        "CVODE: {} steps, {} rhs evaluations, {} Jacobians, {} error test failures, "
        "wall time {:.3g} s\n",
        r.cvode_steps, r.cvode_rhs_evals, r.cvode_jac_evals, r.cvode_error_test_fails,
        r.wall_time_s);
    return s;
  }
  s += fmt::format("collisions: {} particle-particle, {} particle-base\n", r.collisions_pp,
                   r.collisions_pw);
  s += fmt::format("steps: {} taken, {} plain ({:.1f}x fewer), wall time {:.3g} s\n", r.steps_taken,
                   r.steps_plain,
                   r.steps_taken > 0 ? double(r.steps_plain) / double(r.steps_taken) : 0.0,
                   r.wall_time_s);
  return s;
}

}  // namespace tapdecay::app
