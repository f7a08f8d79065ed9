#include "tapdecay/app/run.hpp"

#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "tapdecay/app/checkpoint.hpp"
#include "tapdecay/app/limits.hpp"
#include "tapdecay/bridge/record.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/io/files.hpp"
#include "tapdecay/io/hdf5.hpp"
#include "tapdecay/io/table.hpp"
#include "tapdecay/theory/theory.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::app {
namespace {

// A with the ensemble member's relative shift (the tap.* keys).
double case_amplitude(const core::Case& c) {
  return c.real("tap.amplitude_over_d") * c.real("particles.diameter") *
         (1.0 + c.real("tap.amplitude_relative_shift"));
}

// What a run's /series, /trajectories and /profiles hold (docs/output.md).
struct SeriesLayout {
  int n = 0;                  // particles
  bool contacts = true;       // DEM: the number of active contacts
  bool trajectories = false;  // DEM: every particle's state at each sample
  bool multi_column = false;  // slot2d, box3d: temperatures, collision rates, packing
};

// Streams the samples of a run, of any engine, into chunked datasets of /series while it runs;
// per-particle rows and continuum profiles are gathered and written at the end.
class SeriesWriter final : public core::SampleSink {
 public:
  SeriesWriter(io::File& f, const SeriesLayout& layout, core::SampleSink* forward)
      : file_(f),
        series_(f.create_group("series")),
        time_(series_, "time"),
        energy_(series_, "energy"),
        kinetic_(series_, "kinetic"),
        grav_(series_, "gravitational"),
        elastic_(series_, "elastic"),
        zcm_(series_, "z_cm"),
        vcm_(series_, "v_cm"),
        layout_(layout),
        forward_(forward) {
    if (layout.contacts)
      contacts_ = std::make_unique<io::Appender<std::int32_t>>(series_, "contacts");
    if (layout.trajectories) traj_ = std::make_unique<io::Group>(f.create_group("trajectories"));
    if (layout.multi_column) multi_ = std::make_unique<MultiColumn>(series_);
  }
  void sample(const core::Sample& s) override {
    time_.push(s.time);
    energy_.push(s.energy);
    kinetic_.push(s.kinetic);
    grav_.push(s.gravitational);
    elastic_.push(s.elastic);
    zcm_.push(s.z_cm);
    vcm_.push(s.v_cm);
    if (contacts_) contacts_->push(s.contacts);
    if (traj_ && s.z) {
      for (auto [rows, from] :
           {std::pair{&z_, s.z}, {&v_, s.v}, {&x_, s.x}, {&y_, s.y}, {&vx_, s.vx}, {&vy_, s.vy}})
        if (from) rows->insert(rows->end(), from->begin(), from->end());
    }
    if (s.profile) {
      profile_time_.push_back(s.time);
      grid_position_.push_back(s.grid_position);
      profile_cols_ = s.profile->size();
      profiles_.insert(profiles_.end(), s.profile->begin(), s.profile->end());
    }
    if (multi_) multi_->sample(s, layout_.n);
    if (forward_) forward_->sample(s);
  }
  void progress(double t, double e, double thr) override {
    if (forward_) forward_->progress(t, e, thr);
  }
  // cell_width: the Eulerian cell (m), 0 for Lagrangian nodes of node_mass (kg) each.
  void finish(double cell_width = 0.0, double node_mass = 0.0) {
    time_.flush(), energy_.flush(), kinetic_.flush(), grav_.flush(), elastic_.flush();
    zcm_.flush(), vcm_.flush();
    if (contacts_) contacts_->flush();
    if (multi_) multi_->finish(series_);
    if (traj_) {
      const auto n = static_cast<std::size_t>(layout_.n);
      const std::size_t rows = z_.size() / n;
      // slot2d and box3d: the lateral coordinates too, so that `tapdecay cg` can make full grids.
      for (auto [name, data] :
           {std::pair{"z", &z_}, {"v", &v_}, {"x", &x_}, {"y", &y_}, {"vx", &vx_}, {"vy", &vy_}})
        if (!data->empty() || std::string_view(name) == "z" || std::string_view(name) == "v")
          traj_->write_matrix(name, rows, n, *data);
    }
    if (!profile_time_.empty()) write_profiles(cell_width, node_mass);
  }

 private:
  // /profiles: the continuum state at each sample (docs/output.md).
  void write_profiles(double cell_width, double node_mass) {
    io::Group p = file_.create_group("profiles");
    p.write("time", profile_time_);
    const std::size_t cols = profile_cols_, rows = profile_time_.size();
    if (cell_width > 0.0) {
      std::vector<double> centres(cols);
      for (std::size_t k = 0; k < cols; ++k)
        centres[k] = (static_cast<double>(k) + 0.5) * cell_width;
      p.write("cell_centre", centres);  // in the grid, which moves (docs/bsr.md)
      p.write("grid_position", grid_position_);
      p.write_matrix("rho", rows, cols, profiles_);
    } else {
      p.write("node_mass", std::vector<double>(cols, node_mass));
      p.write_matrix("z", rows, cols, profiles_);
    }
  }

  io::File& file_;
  io::Group series_;
  io::Appender<double> time_, energy_, kinetic_, grav_, elastic_, zcm_, vcm_;
  std::unique_ptr<io::Appender<std::int32_t>> contacts_;
  std::unique_ptr<io::Group> traj_;
  std::vector<double> z_, v_, x_, y_, vx_, vy_;
  std::vector<double> profile_time_, grid_position_, profiles_;
  std::size_t profile_cols_ = 0;
  SeriesLayout layout_;
  core::SampleSink* forward_;

  // Slot and box scenes: temperatures, collision counts and rates, packing fraction and its z
  // profile (docs/output.md).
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
    void sample(const core::Sample& s, int n) {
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
    const auto p = theory::rest_time_predictions(static_cast<int>(rec.n_particles), rec.restitution,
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

// The record's fields that come from the case and from the protocol, for either engine.
RunRecord make_record(const core::Case& c, const core::TapResult& r) {
  RunRecord rec;
  rec.engine = c.string("scene.engine");
  rec.status = r.guard.stopped() ? r.guard.status : r.at_rest ? "at_rest" : "not_at_rest";
  rec.message = r.guard.message;
  const double d = c.real("particles.diameter");
  rec.n_particles = c.integer("scene.n_particles");
  rec.restitution = c.real("contact.restitution");
  rec.wall_restitution = c.real("contact.wall_restitution");
  rec.amplitude_over_d = c.real("tap.amplitude_over_d");
  rec.amplitude = case_amplitude(c);
  rec.frequency = c.real("tap.frequency");
  rec.diameter = d;
  rec.mass = sphere_mass(d, c.real("particles.density"));
  rec.gravity = c.real("scene.gravity");
  rec.contact_time = c.real("contact.contact_time");
  rec.dt = std::nan("");
  rec.threshold = c.real("protocol.rest_threshold");
  rec.v_peak = r.v_peak;
  rec.tau_r = r.tau_r;
  rec.e0 = r.e0;
  rec.e_max = r.e_max;
  rec.e_max_over_e0 = r.e0 > 0 ? r.e_max / r.e0 : std::nan("");
  rec.t_e_max = r.t_e_max;
  rec.launch_velocity = r.launch_velocity;
  rec.launch_time = r.launch_time;
  rec.collisions_pp = r.collisions_pp;
  rec.collisions_pw = r.collisions_pw;
  rec.steps_taken = r.steps_taken;
  rec.steps_plain = r.steps_plain;
  rec.end_time = r.final_time;
  rec.contact_steps = r.contact_steps;
  rec.relax_steps = r.relax_steps;
  add_theory(rec);
  return rec;
}

// The /series layout of a prepared run (docs/output.md).
SeriesLayout series_layout(const PreparedRun& run) {
  SeriesLayout layout;
  layout.n = static_cast<int>(run.c.integer("scene.n_particles"));
  layout.contacts = !run.continuum;
  layout.trajectories = !run.continuum && run.dem.protocol.trajectories;
  layout.multi_column = !run.continuum && run.dem.scene_type != "column1d";
  return layout;
}

// A run file: its root attributes, then `body`, written atomically (io::write_atomically).
template <class Body>
void write_run_file(const std::filesystem::path& file, const core::Case& c, Body body) {
  io::write_atomically(file, [&](io::File& f) {
    f.attr("tapdecay_version", std::string(kVersion));
    f.attr("case", c.without_sweep().to_toml());
    f.attr("case_hash", case_hash(c));
    f.attr("created_utc", io::utc_now());
    body(f);
  });
}

void write_outcome(io::File& f, const RunRecord& rec, const std::vector<double>& rest_z,
                   const std::vector<double>& final_z, const std::vector<double>& final_v) {
  f.attr("status", rec.status);
  if (!rec.message.empty()) f.attr("message", rec.message);  // a guard's diagnostic
  io::Group s = f.create_group("summary");
  io::write_attrs(s, rec, run_record_fields(), rec.engine);
  f.create_group("rest_state").write("z", rest_z);
  io::Group fin = f.create_group("final_state");
  fin.write("z", final_z);
  fin.write("v", final_v);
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

// The continuum's own fields of the record.
void add_continuum(RunRecord& rec, const bsr::BsrRun& run) {
  const core::TapResult& r = run.result;
  rec.steps_plain = 0;
  rec.cvode_steps = r.steps_taken;
  rec.relaxed_height = r.relaxed_height;
  rec.energy_budget_residual = r.energy_budget_residual;
  rec.mass_lost = r.mass_lost;
  rec.cvode_rhs_evals = r.cvode_rhs_evals;
  rec.cvode_jac_evals = r.cvode_jac_evals;
  rec.cvode_nonlinear_iters = r.cvode_nonlinear_iters;
  rec.cvode_linear_iters = r.cvode_linear_iters;
  rec.cvode_error_test_fails = r.cvode_error_test_fails;
}

InputError named(const char* key, const InputError& e) {
  std::vector<std::string> p;
  for (const auto& x : e.problems()) p.push_back(std::string(key) + ": " + x);
  return InputError(std::move(p));
}

// Runs the prepared case's engine, its samples to `sink`; the writer (if any) is finished.
core::TapResult run_engine(const PreparedRun& run, core::SampleSink* sink, SeriesWriter* writer,
                           RunRecord& rec, const core::RunControl& control = {}) {
  if (run.continuum) {
    const bsr::BsrRun br =
        bsr::find_kernel(run.bsr.kernel).run(run.bsr, run.material, *run.tap, sink, control);
    rec = make_record(run.c, br.result);
    add_continuum(rec, br);
    if (writer)
      writer->finish(
          run.bsr.discretisation == bsr::Discretisation::eulerian ? br.cell_width : 0.0,
          run.material.mass * run.bsr.n_particles / static_cast<double>(br.result.final_z.size()));
    return br.result;
  }
  dem::AnyScene scene = *run.scene;
  const core::TapResult r = dem::run_dem(run.dem, scene, *run.tap, sink, control);
  rec = make_record(run.c, r);
  rec.dt = run.dem.dt;
  if (writer) writer->finish();
  return r;
}

}  // namespace

PreparedRun prepare(const core::Case& case_) {
  check_run_limits(case_);  // limits.hpp: names, finite derived values, the output's size
  PreparedRun run;
  run.c = case_;
  const core::Case& c = run.c;
  // bridge: throws InputError if [coarse_grain] cannot work with the case.
  run.cg = bridge::cg_settings(c);
  run.continuum = c.string("scene.engine") == "bsr";
  run.tap =
      core::make_waveform(c.string("tap.waveform"), c.real("tap.frequency"), case_amplitude(c));
  if (run.continuum) {
    if (c.string("scene.type") != "column1d")
      throw InputError(
          {"scene.engine = \"bsr\": the continuum engine solves the 1D column only "
           "(scene.type = \"column1d\"), not scene.type = \"" +
           c.string("scene.type") + "\""});
    // Throws InputError for an invalid kernel, parameter or override.
    run.bsr = bsr::case_settings(c);
    run.material = bsr::case_material(c);
    try {
      bsr::find_kernel(run.bsr.kernel).validate(run.material, run.bsr.kernel_overrides);
    } catch (const InputError& e) {
      throw named("bsr.kernel_parameters", e);
    }
    try {
      bsr::make_wall_kernel(run.material, run.bsr.wall_overrides);
    } catch (const InputError& e) {
      throw named("bsr.wall_parameters", e);
    }
    return run;
  }
  std::optional<dem::AnyScene> scene;
  run.dem = dem::dem_parameters(c, &scene);
  run.scene = std::make_shared<const dem::AnyScene>(std::move(*scene));
  run.warnings = run.dem.warnings;
  if (run.cg.enabled && !c.boolean("output.write_file"))
    run.warnings.push_back(
        "coarse_grain.enabled = true with output.write_file = false: no run file, so the "
        "coarse-grained fields are not computed");
  return run;
}

std::vector<std::string> validate_case(const core::Case& c) {
  return prepare(c).warnings;
}

RunRecord run_case(const core::Case& c, const RunOptions& options) {
  return run_case(prepare(c), options);
}

namespace {

// Between the run file's writer and the progress sink: closed while a resumed run replays the
// samples of its checkpoint, so that they are not reported again.
class Gate final : public core::SampleSink {
 public:
  explicit Gate(core::SampleSink* next) : next_(next) {}
  void sample(const core::Sample& s) override {
    if (open && next_) next_->sample(s);
  }
  void progress(double t, double e, double thr) override {
    if (open && next_) next_->progress(t, e, thr);
  }
  bool open = true;

 private:
  core::SampleSink* next_;
};

bool checkpointing(const RunOptions& o) {
  return o.checkpoint_every > 0.0 || o.checkpoint_every_steps > 0;
}

std::filesystem::path checkpoint_file(const RunOptions& o) {
  return o.checkpoint.empty() ? checkpoint_path(o.file) : o.checkpoint;
}

// Checkpoints and resume of a run (app/checkpoint.hpp): in front of `sink`, a recorder keeps every
// sample for the checkpoints; a resumed run first replays its checkpoint's samples through it
// (the gate closed), then continues the engine from the stored state.
class RunCheckpoints {
 public:
  RunCheckpoints(const PreparedRun& run, const RunOptions& o, core::SampleSink* sink, Gate& gate)
      : recorder_(sink) {
    const std::string text = run.c.without_sweep().to_toml();
    if (o.resume) {
      if (o.resume->case_text != text)
        throw InputError({"--resume: the checkpoint is of another case (case hash " +
                          o.resume->case_hash + ", this case's " + io::fnv1a64_hex(text) + ")"});
      gate.open = false;
      o.resume->samples.replay(recorder_);
      gate.open = true;
      control_.resume = &o.resume->state;
    }
    if (checkpointing(o)) {
      Checkpoint base;
      base.version = kVersion;
      base.case_text = text;
      base.case_hash = io::fnv1a64_hex(text);
      base.run_file = o.file.filename().string();
      base.checkpoint_every = o.checkpoint_every;
      // Protocol steps between clock checks: DEM steps are short, CVODE's long.
      const std::int64_t steps = run.continuum ? 16 : 4096;
      hook_.emplace(checkpoint_file(o), std::move(base), recorder_.log(), o.checkpoint_every, steps,
                    o.checkpoint_every_steps, o.stop_after_checkpoints);
      control_.hook = &*hook_;
    }
  }
  core::SampleSink* sink() { return &recorder_; }
  const core::RunControl& control() const { return control_; }

 private:
  RecordingSink recorder_;
  std::optional<Checkpointer> hook_;
  core::RunControl control_;
};

}  // namespace

RunRecord run_case(const PreparedRun& run, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  RunRecord rec;
  const bool checkpoints = checkpointing(options) || options.resume;
  if (options.file.empty()) {
    if (checkpoints)
      throw InputError(
          {"checkpoints (--checkpoint-every, --resume) need a run file: "
           "output.write_file = false"});
    run_engine(run, options.progress, nullptr, rec);
    rec.wall_time_s = seconds();
    if (!rec.message.empty()) throw RunStopped(rec);
    return rec;
  }
  write_run_file(options.file, run.c, [&](io::File& f) {
    Gate gate(options.progress);
    SeriesWriter writer(f, series_layout(run), &gate);
    // The bridge: /coarse_grain when the case asks. The recorder needs z and v in every sample,
    // so the engine hands them out; /trajectories stays as the case says.
    std::optional<bridge::CgRecorder> cg;
    PreparedRun with_cg;
    const PreparedRun* r = &run;
    if (run.cg.enabled && !run.continuum) {
      with_cg = run;
      with_cg.dem.protocol.trajectories = true;
      r = &with_cg;
      cg.emplace(run.cg, run.dem.mass, *run.tap, &writer);
    }
    core::SampleSink* sink = cg ? static_cast<core::SampleSink*>(&*cg) : &writer;
    std::optional<RunCheckpoints> ckpt;
    if (checkpoints) sink = ckpt.emplace(run, options, sink, gate).sink();
    const core::TapResult result =
        run_engine(*r, sink, &writer, rec, ckpt ? ckpt->control() : core::RunControl{});
    if (cg) cg->finish(f);
    rec.wall_time_s = seconds();
    write_outcome(f, rec, result.rest_z, result.final_z, result.final_v);
  });
  if (checkpoints) {
    // The run is complete: its checkpoint is of no more use.
    std::error_code ec;
    std::filesystem::remove(checkpoint_file(options), ec);
  }
  if (!rec.message.empty()) throw RunStopped(rec);
  return rec;  // wall_time_s as stored in the file
}

RunRecord write_external_run(const PreparedRun& run, const std::filesystem::path& file,
                             const ExternalDrive& drive, const ExternalAnnotate& annotate) {
  if (run.continuum)
    throw InputError(
        {"scene.engine = \"bsr\": an external run is of the DEM (scene.engine = "
         "\"dem\")"});
  const auto start = std::chrono::steady_clock::now();
  RunRecord rec;
  write_run_file(file, run.c, [&](io::File& f) {
    SeriesLayout layout = series_layout(run);
    layout.trajectories = true;
    SeriesWriter writer(f, layout, nullptr);
    // /coarse_grain when the case asks, as in run_case().
    std::optional<bridge::CgRecorder> cg;
    if (run.cg.enabled) cg.emplace(run.cg, run.dem.mass, *run.tap, &writer);
    core::SampleSink& sink = cg ? static_cast<core::SampleSink&>(*cg) : writer;
    const core::TapResult result = drive(sink);
    writer.finish();
    if (cg) cg->finish(f);
    rec = make_record(run.c, result);
    rec.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    write_outcome(f, rec, result.rest_z, result.final_z, result.final_v);
    if (annotate) annotate(f, rec);
  });
  return rec;
}

RunRecord read_run_record(const std::filesystem::path& file) {
  io::File f(file, io::File::Mode::read);
  io::Group s = f.open_group("summary");
  RunRecord r;
  io::read_attrs(s, r, run_record_fields());
  if (f.has_attr("message")) r.message = f.attr_string("message");
  // Files written before end_time was recorded: the DEM's plain steps times dt.
  if (!s.has_attr("end_time")) r.end_time = static_cast<double>(r.steps_plain) * r.dt;
  // Derived, not stored: as make_record has it, so that a reused run's row is a fresh run's.
  r.e_max_over_e0 = r.e0 > 0 ? r.e_max / r.e0 : std::nan("");
  return r;
}

std::string read_case_text(const std::filesystem::path& file) {
  io::File f(file, io::File::Mode::read);
  return f.attr_string("case");
}

std::string case_hash(const core::Case& c) {
  std::string text;
  for (const auto& spec : core::schema()) {
    // The sweep's own keys shape the sweep, not one run of it (Case::without_sweep).
    if (spec.path == "output.directory" || spec.path == "output.name" ||
        spec.path == "output.write_file" || spec.path.starts_with("sweep."))
      continue;
    text += std::string(spec.path) + " = " + core::format_value(c.value(spec.path)) + "\n";
  }
  return io::fnv1a64_hex(text);
}

std::string read_case_hash(const std::filesystem::path& file) {
  std::string text;
  {
    io::File f(file, io::File::Mode::read);
    if (f.has_attr("case_hash")) return f.attr_string("case_hash");
    text = f.attr_string("case");
  }
  // A file of a version before case_hash: its case, read back with today's keys.
  try {
    return case_hash(core::Case::from_string(text, file.string()));
  } catch (const InputError&) {
    return {};  // keys this version does not know: not the same case
  }
}

void write_summary_json(const std::filesystem::path& file, const RunRecord& r) {
  io::write_text_atomically(file, io::json_object(r, run_record_fields()));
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
  else if (!r.message.empty())
    s += fmt::format("stopped at t = {:.6g} s (status {})\n", r.end_time, r.status);
  else
    s += fmt::format("not at rest by t = {:.6g} s (protocol.max_time)\n", r.end_time);
  s += fmt::format("theory (Eq. 5, v_peak, beta = 1) = {:.6g} s   as printed = {:.6g} s\n",
                   r.theory_tau_r, r.theory_tau_r_printed);
  s += fmt::format("theory with the measured launch speed = {:.6g} s\n", r.theory_tau_r_launch);
  s += fmt::format("launch speed = {:.4f} v_peak (v_peak = {:.4g} m/s), E_max = {:.4f} E0\n",
                   r.launch_velocity / r.v_peak, r.v_peak, r.e_max / r.e0);
  if (r.engine == "bsr") {
    s += fmt::format("relaxed column height = {:.4f} N d\n",
                     r.relaxed_height / (static_cast<double>(r.n_particles) * r.diameter));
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
