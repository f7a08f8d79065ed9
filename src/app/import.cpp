#include "tapdecay/app/import.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <variant>

#include <fmt/format.h>

#include "tapdecay/app/checkpoint.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/protocol.hpp"
#include "tapdecay/dem/engine.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::app {
namespace {

// The largest difference between E(t) from the frames and the source's own energies.
struct EnergyCheck {
  std::int64_t frames = 0;      // frames compared
  double max_difference = 0.0;  // J
  std::size_t worst = 0;        // its frame
};

std::string frame_name(const ImportedRun& run, std::size_t k) {
  return fmt::format("{} frame {} (t = {:.17g} s)", run.source, k, run.frames[k].time);
}

// The imported frames as a tap engine (core::TapEngine): each step of the protocol is the next
// frame, loaded into the case's scene, whose E(t), contacts and sample come from the DEM engine
// itself (DemEngine::load_state, fill_sample). Every frame's sample goes to `sink`, so the frames
// are the run's samples; the protocol takes tau_r, E_max and the launch from them.
template <class Scene>
class FrameEngine {
 public:
  FrameEngine(Scene& scene, const dem::Protocol& p, const ImportedRun& run, core::SampleSink& sink)
      : scene_(scene), dem_(scene, p), run_(run), sink_(sink) {}

  double total_mass() const { return dem_.total_mass(); }
  double gravity() const { return dem_.gravity(); }
  double diameter() const { return dem_.diameter(); }
  double time() const { return dem_.time(); }
  bool rest_state_moves() const { return dem_.rest_state_moves(); }

  // Frame 0 is the relaxed bed: one "chunk", so that the protocol checks its kinetic energy
  // against protocol.relax_kinetic_tol (relax_converged).
  void relax_begin() { load(0); }
  bool relax_chunk() {
    const bool first = !relaxed_;
    relaxed_ = true;
    return first;
  }
  double relax_kinetic() const { return dem_.relax_kinetic(); }
  void relax_end(core::TapResult& r) { dem_.relax_end(r); }

  void tap_begin(const dem::Waveform& tap, core::TapResult& r) {
    dem_.tap_begin(tap, r);
    load(0);  // frame 0's own velocities (a prescribed launch's v0 is in the frames, if at all)
    emit();
  }
  bool advance(core::Advance& a) {
    if (k_ + 1 >= run_.frames.size()) return false;
    load(k_ + 1);
    emit();
    a = {dem_.time(), dem_.time(), false};
    return true;
  }
  void finish_jump(const core::Advance&) {}
  void end_of_step() {}
  core::EngineState state() const { return dem_.state(); }
  void fill_sample(core::Sample& s) const { dem_.fill_sample(s); }
  void finish(core::TapResult& r) const { dem_.finish(r); }

  // The frames after the one the protocol stopped at (the bed at rest): samples too.
  void emit_remaining() {
    while (k_ + 1 < run_.frames.size()) {
      load(k_ + 1);
      emit();
    }
  }
  const EnergyCheck& check() const { return check_; }

 private:
  void load(std::size_t k) {
    k_ = k;
    const ImportedFrame& f = run_.frames[k];
    if constexpr (requires(Scene & s) { s.set_state_by_id(typename Scene::State{}); }) {
      typename Scene::State st;
      st.x = f.x, st.y = f.y, st.z = f.z, st.vx = f.vx, st.vy = f.vy, st.vz = f.vz;
      st.wx = f.wx, st.wy = f.wy, st.wz = f.wz;
      scene_.set_state_by_id(st);  // no contact history: a frame carries none
    } else {
      scene_.z() = f.z;
      scene_.v() = f.vz;
    }
    dem_.load_state(f.time);
  }
  void emit() {
    core::Sample s;
    s.time = dem_.time();
    dem_.fill_sample(s);
    const auto& e = run_.frames[k_].energy;
    const auto& e_rest = run_.frames[0].energy;
    if (e && e_rest) {
      const double diff = std::abs(s.energy - (e->total() - e_rest->total()));
      ++check_.frames;
      if (!(diff <= check_.max_difference)) check_.max_difference = diff, check_.worst = k_;
    }
    sink_.sample(s);
  }

  Scene& scene_;
  dem::DemEngine<Scene> dem_;
  const ImportedRun& run_;
  core::SampleSink& sink_;
  std::size_t k_ = 0;
  bool relaxed_ = false;
  EnergyCheck check_;
};

bool finite(const std::vector<double>& a) {
  return std::all_of(a.begin(), a.end(), [](double x) { return std::isfinite(x); });
}

// The per-particle sizes of the run against its case.
void check_particles(const ImportedRun& run, const PreparedRun& p, double tol) {
  const auto n = static_cast<std::size_t>(p.dem.n_particles);
  if (run.radius.size() != n || run.mass.size() != n)
    throw InputError({fmt::format("{}: {} particles, the case has scene.n_particles = {}",
                                  run.source, run.radius.size(), n)});
  const double r = 0.5 * p.dem.diameter, m = p.dem.mass;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(std::abs(run.radius[i] - r) <= tol * r))
      throw InputError({fmt::format(
          "{}: particle {} has radius {:.17g} m; the case's particles.diameter / 2 = {:.17g} m "
          "(this engine's beds are monodisperse; allowed relative difference {:g})",
          run.source, i, run.radius[i], r, tol)});
    if (!(std::abs(run.mass[i] - m) <= tol * m))
      throw InputError({fmt::format(
          "{}: particle {} has mass {:.17g} kg; the case's sphere of particles.diameter and "
          "particles.density has {:.17g} kg (allowed relative difference {:g})",
          run.source, i, run.mass[i], m, tol)});
  }
}

// One frame's arrays: sizes, finite values, and no motion the case's scene cannot hold.
void check_frame(const ImportedRun& run, const PreparedRun& p, std::size_t k, double v_max) {
  const ImportedFrame& f = run.frames[k];
  const auto n = static_cast<std::size_t>(p.dem.n_particles);
  const bool column = p.dem.scene_type == "column1d";
  const bool rotation = !column && (p.dem.box.friction > 0.0 || p.dem.box.base_friction > 0.0 ||
                                    p.dem.box.side_friction > 0.0);
  const std::pair<const char*, const std::vector<double>*> arrays[] = {
      {"x", &f.x},   {"y", &f.y},   {"z", &f.z},   {"vx", &f.vx}, {"vy", &f.vy},
      {"vz", &f.vz}, {"wx", &f.wx}, {"wy", &f.wy}, {"wz", &f.wz}};
  for (const auto& [name, a] : arrays) {
    // z and vz always; x and y in a slot or box; the rest may be left out (zero).
    const bool needed = *name == 'z' || std::string_view(name) == "vz" ||
                        (!column && (*name == 'x' || *name == 'y'));
    if (a->empty() && !needed) continue;
    if (a->size() != n)
      throw InputError({fmt::format("{}: {} has {} values, the case has scene.n_particles = {}",
                                    frame_name(run, k), name, a->size(), n)});
    if (!finite(*a))
      throw InputError(
          {fmt::format("{}: {} holds a value that is not finite", frame_name(run, k), name)});
  }
  // Motion the scene has no degree of freedom for: its energy would be missing from E(t).
  auto worst = [&](const std::vector<double>& a, double scale) {
    double w = 0.0;
    for (double x : a) w = std::max(w, std::abs(x) * scale);
    return w;
  };
  const double r = 0.5 * p.dem.diameter;
  double lateral = column ? std::max(worst(f.vx, 1.0), worst(f.vy, 1.0)) : 0.0;
  double spin = rotation ? 0.0 : std::max({worst(f.wx, r), worst(f.wy, r), worst(f.wz, r)});
  if (lateral > v_max || spin > v_max)
    throw InputError({fmt::format(
        "{}: {} of {:.3g} m/s, which scene.type = \"{}\"{} cannot hold (allowed {:.3g} m/s)",
        frame_name(run, k), lateral > v_max ? "a lateral velocity" : "a rotation r |omega|",
        std::max(lateral, spin), p.dem.scene_type, column ? "" : " without friction", v_max)});
}

void check_frames(const ImportedRun& run, const PreparedRun& p, const ImportOptions& o) {
  if (run.frames.size() < 2)
    throw InputError({fmt::format(
        "{}: {} frame(s); an imported run needs the rest state at t = 0 and at least one more",
        run.source, run.frames.size())});
  if (run.frames[0].time != 0.0)
    throw InputError(
        {fmt::format("{}: frame 0 is at t = {:.17g} s; it must be the rest state "
                     "at the tap's start, t = 0",
                     run.source, run.frames[0].time)});
  const double v_max = o.motion_tolerance * p.tap->peak_velocity();
  for (std::size_t k = 0; k < run.frames.size(); ++k) {
    if (k > 0 && !(run.frames[k].time > run.frames[k - 1].time))
      throw InputError({fmt::format("{}: the time does not increase (frame {} is at {:.17g} s)",
                                    frame_name(run, k), k - 1, run.frames[k - 1].time)});
    check_frame(run, p, k, v_max);
  }
}

// The tap protocol over the frames: every frame's sample into `log`, the protocol's result.
core::TapResult follow_frames(const ImportedRun& run, const PreparedRun& p, SampleLog& log,
                              EnergyCheck& check) {
  RecordingSink recorder(nullptr);
  dem::Protocol proto = p.dem.protocol;
  proto.trajectories = true;
  core::ProtocolSettings settings = proto.common();
  settings.sample_interval = 0.0;  // the frames are the samples (FrameEngine emits them)
  dem::AnyScene scene = *p.scene;
  const core::TapResult r = std::visit(
      [&](auto& s) {
        FrameEngine engine(s, proto, run, recorder);
        const core::TapResult res = core::run_protocol(engine, *p.tap, settings, nullptr);
        engine.emit_remaining();
        check = engine.check();
        return res;
      },
      scene);
  log = recorder.log();
  return r;
}

// /imported: the radii, the masses and the frames' arrays that /trajectories does not hold (the
// angular velocities; in column1d the lateral state), frames x particles.
void write_imported_group(io::File& f, const ImportedRun& run, const PreparedRun& p) {
  io::Group g = f.create_group("imported");
  g.write("radius", run.radius);
  g.write("mass", run.mass);
  const auto n = static_cast<std::size_t>(p.dem.n_particles);
  std::vector<std::pair<const char*, std::vector<double> ImportedFrame::*>> extra = {
      {"wx", &ImportedFrame::wx}, {"wy", &ImportedFrame::wy}, {"wz", &ImportedFrame::wz}};
  if (p.dem.scene_type == "column1d")
    extra.insert(extra.begin(), {{"x", &ImportedFrame::x},
                                 {"y", &ImportedFrame::y},
                                 {"vx", &ImportedFrame::vx},
                                 {"vy", &ImportedFrame::vy}});
  for (const auto& [name, member] : extra) {
    const bool any = std::any_of(run.frames.begin(), run.frames.end(),
                                 [&](const ImportedFrame& fr) { return !(fr.*member).empty(); });
    if (!any) continue;
    std::vector<double> rows;
    rows.reserve(run.frames.size() * n);
    for (const ImportedFrame& fr : run.frames) {
      const std::vector<double>& a = fr.*member;
      if (a.empty())
        rows.insert(rows.end(), n, 0.0);
      else
        rows.insert(rows.end(), a.begin(), a.end());
    }
    g.write_matrix(name, run.frames.size(), n, rows);
  }
}

}  // namespace

RunRecord write_imported_run(const ImportedRun& run, const std::filesystem::path& file,
                             const ImportOptions& o) {
  // The stored case says what the file holds: the trajectories.
  // Named after the run file, as `tapdecay cg` reads its case back.
  const core::Case c =
      core::Case::from_string(run.case_text, file.string(), {"output.trajectories=true"})
          .without_sweep();
  if (c.string("scene.engine") != "dem")
    throw InputError({"scene.engine = \"" + c.string("scene.engine") +
                      "\": an imported run is of particles; its case must be a DEM case "
                      "(scene.engine = \"dem\")"});
  const PreparedRun p = prepare(c);
  check_particles(run, p, o.size_tolerance);
  check_frames(run, p, o);
  SampleLog log;
  EnergyCheck check;
  const core::TapResult result = follow_frames(run, p, log, check);
  if (check.frames > 0 && !(check.max_difference <= o.energy_tolerance * result.e0))
    throw InputError({fmt::format(
        "{}: E(t) from the frames differs from the source's energies by {:.3g} E0 (allowed "
        "{:g} E0): the case's particles.density, scene.gravity or the source's axes or units do "
        "not match the run",
        frame_name(run, check.worst), check.max_difference / result.e0, o.energy_tolerance)});
  return write_external_run(
      p, file,
      [&](core::SampleSink& sink) {
        log.replay(sink);
        return result;
      },
      [&](io::File& f, const RunRecord&) {
        f.attr("imported_from", run.source);
        std::string files;
        for (const auto& name : run.files) files += (files.empty() ? "" : "\n") + name;
        f.attr("imported_files", files);
        f.attr("energy_check_frames", check.frames);
        f.attr("energy_check_max_difference",
               check.frames > 0 ? check.max_difference : std::nan(""));
        f.attr("energy_check_tolerance", o.energy_tolerance * result.e0);
        write_imported_group(f, run, p);
      });
}

}  // namespace tapdecay::app
