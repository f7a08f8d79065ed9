// `tapdecay export lammps`: one case as a LAMMPS deck (docs/lammps.md has the mapping table and
// what differs). The bed is built by this engine's own scene code and written as the data file;
// the deck holds the contact constants this engine computes (Eq. 3, 4 per contact type), the base
// as a moving granular wall, the relaxation and the tap of core/protocol.hpp, and the dump and
// thermo output that app/import_lammps.hpp reads.
#include "tapdecay/app/export_lammps.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "tapdecay/app/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/dem/contact.hpp"
#include "tapdecay/io/files.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::app {
namespace {

// Every real number of the deck and the data file, to the last bit.
std::string num(double x) {
  return fmt::format("{:.17g}", x);
}

// What LAMMPS cannot express as this engine does (docs/lammps.md, "Refused").
std::vector<std::string> refusals(const core::Case& c) {
  std::vector<std::string> why;
  if (c.string("scene.engine") != "dem")
    why.push_back("scene.engine = \"" + c.string("scene.engine") +
                  "\": LAMMPS runs particles; only scene.engine = \"dem\" can be exported");
  if (c.string("contact.law") != "linear_spring_dashpot")
    why.push_back("contact.law = \"" + c.string("contact.law") +
                  "\": only \"linear_spring_dashpot\" maps onto LAMMPS (pair_style granular "
                  "hooke, damping velocity)");
  const std::string& w = c.string("tap.waveform");
  if (w != "half_sine" && w != "raised_cosine" && w != "launch_velocity")
    why.push_back("tap.waveform = \"" + w +
                  "\": LAMMPS is given half_sine, raised_cosine or launch_velocity only");
  if (!(c.real("output.sample_interval") > 0.0))
    why.push_back(
        "output.sample_interval = 0: the LAMMPS dump that `tapdecay import lammps` reads needs "
        "a sample interval > 0 s");
  return why;
}

// One contact type: Eq. 3, 4 from this engine (its own reduced mass), the tangential constants of
// LinearHistoryCoulomb (k_t = 2/7 k_n, zeta_t = zeta_n, i.e. LAMMPS' x_gamma_t = 1).
LammpsContact contact_of(const NormalContact& n, double mu, bool friction_scene) {
  LammpsContact l;
  l.k_n = n.stiffness;
  l.zeta_n = n.damping;
  const NormalContact t = dem::LinearHistoryCoulomb::constants(n);
  l.k_t = t.stiffness;
  l.x_gamma_t = n.damping > 0.0 ? t.damping / n.damping : 1.0;
  l.mu = mu;
  l.history = friction_scene && mu > 0.0;
  return l;
}

// The granular model's words for one contact type (pair_coeff and the wall fixes).
std::string granular_model(const LammpsContact& l, bool clip) {
  std::string s = "hooke " + num(l.k_n) + " " + num(l.zeta_n);
  s += l.history
           ? " tangential linear_history " + num(l.k_t) + " " + num(l.x_gamma_t) + " " + num(l.mu)
           : std::string(" tangential linear_nohistory 0.0 0.0");
  s += " damping velocity rolling none";
  if (clip) s += " limit_damping";
  return s;
}

// The bed as the engine places it before its relaxation (dem/engine.hpp, relax_begin), by id.
struct Bed {
  std::vector<double> x, y, z;
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  bool periodic = false, side_walls = false;
};

Bed placed_bed(const PreparedRun& run) {
  dem::AnyScene scene = *run.scene;
  const dem::DemParameters& p = run.dem;
  Bed b;
  std::visit(
      [&](auto& s) {
        if (p.protocol.start_at_equilibrium)
          s.place_at_equilibrium();
        else
          s.place_touching();
        if constexpr (requires { s.state_by_id(); }) {
          const auto st = s.state_by_id();
          b.x = st.x, b.y = st.y, b.z = st.z;
        } else {
          b.z = s.z();
          b.x.assign(b.z.size(), 0.0), b.y.assign(b.z.size(), 0.0);
        }
      },
      scene);
  if (p.scene_type == "column1d") {
    b.xlo = b.ylo = -p.diameter, b.xhi = b.yhi = p.diameter;
  } else {
    b.xhi = p.box.width_x, b.yhi = p.box.width_y;
    b.periodic = p.box.periodic;
    b.side_walls = !p.box.periodic;
  }
  return b;
}

std::string data_text(const Bed& b, const dem::DemParameters& p, const std::string& name) {
  const double zlo = -p.diameter;
  const double zhi = std::max(*std::max_element(b.z.begin(), b.z.end()) + p.diameter, zlo + 1.0);
  std::string s = fmt::format(
      "LAMMPS data file: {} as tapdecay places it before its relaxation (tapdecay export "
      "lammps)\n\n{} atoms\n1 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\n"
      "Atoms # sphere\n\n",
      name, b.z.size(), num(b.xlo), num(b.xhi), num(b.ylo), num(b.yhi), num(zlo), num(zhi));
  for (std::size_t i = 0; i < b.z.size(); ++i)
    s += fmt::format("{} 1 {} {} {} {} {}\n", i + 1, num(p.diameter), num(p.density), num(b.x[i]),
                     num(b.y[i]), num(b.z[i]));
  return s;
}

// The protocol's numbers the deck needs (core/protocol.hpp, dem::Protocol).
struct Timing {
  double dt, t_end, v_peak, e0, kinetic_limit, settle_from;
  std::int64_t relax_steps, sample_every, window, tap_chunks, tap_chunk, extra;
  std::int64_t moving_steps;  // steps n with n dt <= t_end: the base moves (DemEngine::base_at)
};

Timing timing_of(const PreparedRun& run, int n) {
  const dem::DemParameters& p = run.dem;
  const dem::Protocol& pr = p.protocol;
  Timing t{};
  t.dt = p.dt;
  t.t_end = run.tap->end_time();
  t.v_peak = run.tap->peak_velocity();
  t.e0 = 0.5 * n * p.mass * t.v_peak * t.v_peak;
  t.kinetic_limit = pr.settle_kinetic_fraction * pr.rest_threshold * t.e0;
  t.settle_from = t.t_end + pr.settle_window;
  // Chunks of 1000 steps, at least one (DemEngine::relax_chunk).
  const double relax = std::max(1.0, std::ceil(std::ceil(pr.relax_max_time / p.dt) / 1000.0));
  t.relax_steps = static_cast<std::int64_t>(std::min(relax, 1e15)) * 1000;
  t.sample_every = std::max<std::int64_t>(1, std::llround(pr.sample_interval / p.dt));
  const double frame = static_cast<double>(t.sample_every) * p.dt;
  t.window =
      std::max<std::int64_t>(2, static_cast<std::int64_t>(std::ceil(pr.settle_window / frame)));
  auto moving = static_cast<std::int64_t>(std::floor(t.t_end / p.dt));
  while (static_cast<double>(moving + 1) * p.dt <= t.t_end) ++moving;
  while (moving > 0 && static_cast<double>(moving) * p.dt > t.t_end) --moving;
  // protocol.max_time in steps (DemEngine::tap_begin), the tap's share first; one LAMMPS run is at
  // most 1e9 steps (its limit is 2^31 - 1): the rest in equal chunks.
  const double steps = std::max(1.0, std::ceil(std::min(pr.max_time / p.dt, 0x1p62)));
  t.moving_steps = std::min(moving, static_cast<std::int64_t>(steps) - 1);
  const double total = steps - static_cast<double>(t.moving_steps);
  t.tap_chunks = static_cast<std::int64_t>(std::ceil(total / 1e9));
  t.tap_chunk = static_cast<std::int64_t>(std::ceil(total / static_cast<double>(t.tap_chunks)));
  t.extra = 2 * t.window * t.sample_every;
  return t;
}

// Units, the bed, pair contacts, neighbour list, gravity and velocity-Verlet.
std::string deck_setup(const PreparedRun& run, const Bed& b, const LammpsContact& pair) {
  const dem::DemParameters& p = run.dem;
  const char* lateral = b.periodic ? "p p" : "f f";
  return fmt::format(
      "units si\natom_style sphere\natom_modify map array\ndimension 3\nboundary {} m\n"
      "newton on\ncomm_modify vel yes\nread_data {}\n\n"
      "# Pair contacts: Eq. 3, 4 from (eps, t_c) and m_ij = m/2; linear dashpot (damping "
      "velocity:\n# force k_n delta - zeta_n v_n, zeta_n in kg/s), not LAMMPS' default "
      "viscoelastic damping.\npair_style granular\npair_coeff 1 1 {}\n"
      "neighbor {} bin\nneigh_modify delay 0 every 1 check yes\n"
      "fix gravity all gravity {} vector 0 0 -1\nfix integrate all nve/sphere\ntimestep {}\n\n",
      lateral, kLammpsData, granular_model(pair, p.law.clip_attractive),
      num(run.c.real("neighbour.skin_over_d") * p.diameter), num(p.gravity), num(p.dt));
}

// z_b(t) of the waveform as an equal-style variable (0 during the relaxation: tap_on = 0).
std::string base_position(const PreparedRun& run) {
  const std::string& w = run.dem.waveform;
  const double a = run.dem.amplitude, omega = 2.0 * std::numbers::pi * run.dem.frequency;
  const std::string in_tap = "v_tap_on*(v_t<=" + num(run.tap->end_time()) + ")";
  if (w == "half_sine") return in_tap + "*" + num(a) + "*sin(" + num(omega) + "*v_t)";
  if (w == "raised_cosine")
    return in_tap + "*" + num(0.5 * a) + "*(1.0-cos(" + num(omega) + "*v_t))";
  return "0.0";  // launch_velocity: the base stays still
}

bool base_moves(const PreparedRun& run) {
  return run.tap->end_time() > 0.0;
}

// The base: a plane region moved by z_b(t) while the tap lasts (a static one for a launch); the
// side walls.
std::string deck_walls(const PreparedRun& run, const Bed& b, const LammpsContact& base,
                       const LammpsContact& side) {
  const bool clip = run.dem.law.clip_attractive;
  std::string s = fmt::format(
      "# The tapped base: a granular wall (m_ij = m: Eq. 3, 4 with eps_w) on a plane region that\n"
      "# z_b(t) moves (tap_on = 0: at rest during the relaxation).\n"
      "variable tap_on equal 0\nvariable t equal step*{}\nvariable z_b equal {}\n"
      "region base plane 0 0 0 0 0 1 side in{} units box\n"
      "fix base all wall/gran/region granular {} region base\n",
      num(run.dem.dt), base_position(run), base_moves(run) ? " move NULL NULL v_z_b" : "",
      granular_model(base, clip));
  if (b.side_walls)
    s += fmt::format(
        "# Side walls (walls.restitution, walls.friction; m_ij = m).\n"
        "fix side_x all wall/gran granular {} xplane 0.0 {}\n"
        "fix side_y all wall/gran granular {} yplane 0.0 {}\n",
        granular_model(side, clip), num(b.xhi), granular_model(side, clip), num(b.yhi));
  return s + "\n";
}

// Relaxation under gravity until the kinetic energy is below relax_kinetic_tol M g d, checked
// every 1000 steps, then t = 0 (core/protocol.hpp).
std::string deck_relaxation(const PreparedRun& run, int n, const Timing& t) {
  const dem::DemParameters& p = run.dem;
  const double tol = p.protocol.relax_kinetic_tol * n * p.mass * p.gravity * p.diameter;
  const bool drag = p.scene_type != "column1d" && p.box.relax_damping > 0.0;
  std::string s =
      "# Relaxation (translational and rotational kinetic energy, absolute).\n"
      "compute ke all ke\ncompute erot all erotate/sphere\nvariable kinetic equal c_ke+c_erot\n";
  if (drag)
    s += "# packing.relax_damping as a translational drag gamma = m c (no rotational drag in "
         "fix viscous).\nfix drag all viscous " +
         num(p.mass * p.box.relax_damping) + "\n";
  s += fmt::format(
      "fix relaxed all halt 1000 v_kinetic <= {} error continue\nthermo 1000\n"
      "thermo_style custom step time v_kinetic\nrun {}\nunfix relaxed\n{}"
      "variable relax_steps equal $(step)\nvariable relax_kinetic equal $(v_kinetic:%.17g)\n"
      "reset_timestep 0\n\n",
      num(tol), t.relax_steps, drag ? "unfix drag\n" : "");
  return s;
}

// The tap: the rest state as the dump's first frame, then frames and thermo lines every
// sample_every steps; the base moves for moving_steps steps, then rests (a static region: LAMMPS
// evaluates a moving region's variable every step, six times the cost of the step); the run ends
// at protocol.max_time or once the bed has settled.
std::string deck_tap(const PreparedRun& run, const Timing& t, const LammpsContact& base) {
  const char* cols = "id radius mass x y z vx vy vz omegax omegay omegaz";
  std::string s = fmt::format(
      "# The tap. {} holds the rest state (t = 0) first, then a frame every {} steps from t = 0.\n"
      "print \"dt {}\" file {} screen no\nprint \"tap_step 0\" append {} screen no\n"
      "print \"relax_steps ${{relax_steps}}\" append {} screen no\n"
      "print \"relax_kinetic ${{relax_kinetic}}\" append {} screen no\n"
      "print \"sample_every {}\" append {} screen no\n"
      "write_dump all custom {} {} modify sort id format float %.17g\n"
      "variable tap_on equal 1\n",
      kLammpsDump, t.sample_every, num(t.dt), kLammpsInfo, kLammpsInfo, kLammpsInfo, kLammpsInfo,
      t.sample_every, kLammpsInfo, kLammpsDump, cols);
  if (run.tap->initial_bed_velocity() != 0.0)
    s += "velocity all set 0.0 0.0 " + num(run.tap->initial_bed_velocity()) +
         " units box\nset group all omega 0.0 0.0 0.0\n";
  s += fmt::format(
      "dump frames all custom {0} {1} {2}\ndump_modify frames sort id format float %.17g "
      "append yes\n"
      "fix thermo_out all print {0} \"$(step) $(v_t:%.17g) $(c_ke:%.17g) $(c_erot:%.17g)\" "
      "file {3} screen no title \"# step time_s ke_J erot_J\"\n"
      "# Settled (to end the run; the importer applies the rest rule): after the tap, the kinetic "
      "energy\n# below settle_kinetic_fraction x rest_threshold x E0 at each of the frames of "
      "protocol.settle_window.\n"
      "variable quiet equal v_kinetic<={6}\n"
      "fix quiet_window all ave/time {0} 1 {0} v_quiet ave window {4}\n"
      "variable settled equal (v_t>={5})*(f_quiet_window>=0.999999)\nthermo {0}\n",
      t.sample_every, kLammpsDump, cols, kLammpsThermo, t.window, num(t.settle_from),
      num(t.kinetic_limit));
  if (base_moves(run))
    s += fmt::format(
        "run {}\nunfix base\nregion base_rest plane 0 0 0 0 0 1 side in units box\n"
        "fix base_rest all wall/gran/region granular {} region base_rest\n",
        t.moving_steps, granular_model(base, run.dem.law.clip_attractive));
  s += fmt::format(
      "fix rest all halt {0} v_settled > 0.5 error continue\n"
      "variable chunk loop {1}\nlabel tap_loop\nrun {2}\n"
      "if \"${{settled}} > 0.5\" then \"jump SELF tap_done\"\nnext chunk\njump SELF tap_loop\n"
      "label tap_done\nunfix rest\n"
      "# Past the settling, so that the importer sees a whole settle window.\n"
      "if \"${{settled}} > 0.5\" then \"run {3}\"\n",
      t.sample_every, t.tap_chunks, t.tap_chunk, t.extra);
  return s;
}

std::string readme_text(const LammpsExport& e, const std::string& name) {
  return fmt::format(
      "tapdecay {} export of the case {} to LAMMPS (docs/lammps.md).\n\n"
      "Run:    cd THIS_FOLDER && lmp -in {}\nImport: tapdecay import lammps THIS_FOLDER -o "
      "RUN.h5\n\n"
      "{}  the LAMMPS input deck (SI units): contacts, base, side walls, relaxation, tap, output\n"
      "{}  the bed ({} spheres: id type diameter density x y z) as tapdecay places it\n"
      "{}  the resolved case, as a run file's `case` attribute stores it\n"
      "Written by LAMMPS:\n"
      "{}  the rest state (t = 0), then a frame every {} steps: id radius mass x y z vx vy vz "
      "omegax omegay omegaz\n"
      "{}  # step time_s ke_J erot_J, one line per frame\n"
      "{}  dt, the step at which the tap starts, the relaxation's steps and kinetic energy\n",
      kVersion, name, kLammpsDeck, kLammpsDeck, kLammpsData, e.n_particles, kLammpsCase,
      kLammpsDump, e.sample_every, kLammpsThermo, kLammpsInfo);
}

}  // namespace

LammpsExport export_lammps(const core::Case& case_) {
  const core::Case c = case_.without_sweep();
  if (auto why = refusals(c); !why.empty()) throw InputError(why);
  const PreparedRun run = prepare(c);
  const dem::DemParameters& p = run.dem;
  const bool column = p.scene_type == "column1d";
  const bool friction =
      !column && (p.box.friction > 0.0 || p.box.base_friction > 0.0 || p.box.side_friction > 0.0);
  LammpsExport e;
  e.n_particles = p.n_particles;
  e.pair = contact_of(p.law.pair, column ? 0.0 : p.box.friction, friction);
  e.base = contact_of(p.law.wall, column ? 0.0 : p.box.base_friction, friction);
  e.side =
      contact_of(column ? p.law.wall : p.box.side, column ? 0.0 : p.box.side_friction, friction);
  const Bed bed = placed_bed(run);
  const Timing t = timing_of(run, p.n_particles);
  e.sample_every = t.sample_every;
  const std::string name = run_name(c);
  e.case_text = c.to_toml();
  e.data = data_text(bed, p, name);
  e.deck = fmt::format(
               "# tapdecay {} export of {} (docs/lammps.md). Run: lmp -in {} in this folder.\n"
               "# scene {}, N = {}, dt = {} s, tap {} (v_peak {} m/s, E0 = {} J).\n",
               kVersion, name, kLammpsDeck, p.scene_type, p.n_particles, num(p.dt), p.waveform,
               num(t.v_peak), num(t.e0)) +
           deck_setup(run, bed, e.pair) + deck_walls(run, bed, e.base, e.side) +
           deck_relaxation(run, p.n_particles, t) + deck_tap(run, t, e.base);
  e.readme = readme_text(e, name);
  return e;
}

void write_lammps_export(const LammpsExport& e, const std::filesystem::path& outdir) {
  io::write_text_atomically(outdir / kLammpsData, e.data);
  io::write_text_atomically(outdir / kLammpsCase, e.case_text);
  io::write_text_atomically(outdir / kLammpsReadme, e.readme);
  io::write_text_atomically(outdir / kLammpsDeck, e.deck);
}

}  // namespace tapdecay::app
