// Throughput of the box3d scene on a settled bed that is then tapped, for comparison with LAMMPS
// (bench/box3d_vs_lammps.py runs both on the same state), frictionless or with friction.
//
//   tapdecay_box3d_throughput --n 10000 --width 20 --settle-steps 75000 --settled-steps 2000
//       --tapped-steps 16668 --threads 1,2 --friction 0.5 --data bed.data --json out.json
// --load FILE starts from a bed settled before (a data file written by --data) instead;
// --threads none only settles (and writes --data); --perturb EPS moves every sphere by up to
// EPS d along x before the timed runs (a second run from a nearby state: the spread that chaos
// alone gives, against which the comparison with LAMMPS is judged); the timed runs start from the
// bed at rest unless --at-rest 0.
//
// The bed: N spheres (d = 5 mm, steel) deposited in a periodic box of L x L (in d), t_c = 1e-4,
// dt = t_c/50, eps = 0.9; settled frictionless under gravity with a drag of 20/s for
// --settle-steps. Then, from that state and for every thread count, with the particles' and the
// base's friction mu = --friction (0: frictionless, no rotation; else Eq. 2, k_t = 2/7 k_n,
// zeta_t = zeta_n, Coulomb limit mu |f_n|, rotation): --settled-steps with the base at rest,
// then --tapped-steps with the base in a raised-cosine tap z_b = A (1 - cos 2 pi f t)/2 for
// t <= 1/f (f = 30 Hz, A/d = 2) from t = 0: LAMMPS' wall/gran wiggle moves the wall as
// a (1 - cos omega t), the same motion with a = A/2 (its sine-free form, fix_wall_gran.cpp).
// Prints particle-steps per second, the speed-up, and the bed's mean state after each phase
// (mean height, translational and rotational kinetic energy; identical for every thread count).
// Writes the settled state as a LAMMPS data file (atom_style sphere).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/app/keys.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/run.hpp"

#include "bench_clock.hpp"

using namespace tapdecay;

namespace {

// Per-core throughput is quoted against the CPU seconds of the whole process (all threads).
using bench_clock::process_cpu_seconds;

// The bed's mean state: what both codes must agree on within chaos.
struct MeanState {
  double mean_z = 0, mean_vz = 0;
  double ke = 0;    // translational kinetic energy, J
  double erot = 0;  // rotational kinetic energy (I = 2/5 m r^2), J
};

template <class Box>
MeanState mean_state(const Box& box) {
  const auto s = box.state_by_id();
  const std::size_t n = s.z.size();
  const double m = box.mass(), inertia = 0.1 * m * box.diameter() * box.diameter();
  MeanState r;
  for (std::size_t i = 0; i < n; ++i) {
    r.mean_z += s.z[i], r.mean_vz += s.vz[i];
    r.ke += 0.5 * m * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]);
    r.erot += 0.5 * inertia * (s.wx[i] * s.wx[i] + s.wy[i] * s.wy[i] + s.wz[i] * s.wz[i]);
  }
  r.mean_z /= static_cast<double>(n), r.mean_vz /= static_cast<double>(n);
  return r;
}

std::string json_of(const MeanState& m) {
  std::ostringstream o;
  o.precision(17);
  o << "{\"mean_z\": " << m.mean_z << ", \"mean_vz\": " << m.mean_vz << ", \"ke\": " << m.ke
    << ", \"erot\": " << m.erot << "}";
  return o.str();
}

struct Timed {
  double ws = 0, wt = 0, cpu = 0;
  int contacts = 0;
  long long builds = 0;
  MeanState after_settled, after_tapped;
};

// One timed run on a fresh scene from the settled state: the settled steps, then the tap.
template <class Box>
Timed timed_run(const dem::DemParameters& p, const dem::Box3D<false>::State& settled,
                int settled_steps, int tapped_steps) {
  using clock = std::chrono::steady_clock;
  Box box(p.box);
  // The drag off before the state is set: set_state_by_id() evaluates the first forces.
  box.end_relaxation();
  const auto& s = settled;
  box.set_state_by_id({s.x, s.y, s.z, s.vx, s.vy, s.vz, s.wx, s.wy, s.wz});
  const auto tap = core::make_waveform(p.waveform, p.frequency, p.amplitude);
  const double dt = p.dt, end = tap->end_time();
  double s2, sz, sv;
  Timed r;
  const double c0 = process_cpu_seconds();
  const auto t0 = clock::now();
  for (int k = 0; k < settled_steps; ++k)
    r.contacts = dem::verlet_step(box, {}, dt, s2, sz, sv).active;
  const auto t1 = clock::now();
  const double c1 = process_cpu_seconds();
  r.after_settled = mean_state(box);  // outside the timing
  const double c2 = process_cpu_seconds();
  const auto t2 = clock::now();
  for (int k = 1; k <= tapped_steps; ++k) {
    const double t = k * dt;
    const dem::BaseState b = t > end ? dem::BaseState{tap->position(end + 1.0), 0.0}
                                     : dem::BaseState{tap->position(t), tap->velocity(t)};
    dem::verlet_step(box, b, dt, s2, sz, sv);
  }
  const auto t3 = clock::now();
  r.cpu = (c1 - c0) + (process_cpu_seconds() - c2);
  r.ws = std::chrono::duration<double>(t1 - t0).count();
  r.wt = std::chrono::duration<double>(t3 - t2).count();
  r.builds = static_cast<long long>(box.list_builds());
  r.after_tapped = mean_state(box);
  return r;
}

// A bed written by --data before: positions and velocities (atom_style sphere), by id.
bool load_bed(const std::string& file, int n, dem::Box3D<false>::State& st) {
  std::ifstream in(file);
  std::string line;
  int section = 0, count = 0;
  while (std::getline(in, line)) {
    if (line.rfind("Atoms", 0) == 0)
      section = 1, count = 0;
    else if (line.rfind("Velocities", 0) == 0)
      section = 2, count = 0;
    std::istringstream ls(line);
    int id = 0;
    if (section == 0 || !(ls >> id) || id < 1 || id > n) continue;
    if (section == 1) {
      int type;
      double dd, rho;
      ls >> type >> dd >> rho >> st.x[id - 1] >> st.y[id - 1] >> st.z[id - 1];
    } else {
      ls >> st.vx[id - 1] >> st.vy[id - 1] >> st.vz[id - 1];
    }
    ++count;
  }
  return count == n;
}

void write_bed(const std::string& file, const dem::DemParameters& p,
               const dem::Box3D<false>::State& s) {
  const int n = static_cast<int>(s.z.size());
  std::ofstream f(file);
  f.precision(17);
  double zmax = 0;
  for (double z : s.z) zmax = std::max(zmax, z);
  const double lx = p.box.width_x, ly = p.box.width_y;
  f << "tapdecay box3d settled bed\n\n"
    << n << " atoms\n1 atom types\n\n"
    << "0 " << lx << " xlo xhi\n0 " << ly << " ylo yhi\n"
    << -2.0 * p.diameter << " " << zmax + 200 * p.diameter << " zlo zhi\n\nAtoms # sphere\n\n";
  for (int i = 0; i < n; ++i) {
    double x = s.x[i] - lx * std::floor(s.x[i] / lx);
    double y = s.y[i] - ly * std::floor(s.y[i] / ly);
    if (x >= lx) x = 0.0;
    if (y >= ly) y = 0.0;
    f << i + 1 << " 1 " << p.diameter << " " << p.density << " " << x << " " << y << " " << s.z[i]
      << "\n";
  }
  f << "\nVelocities\n\n";
  for (int i = 0; i < n; ++i)
    f << i + 1 << " " << s.vx[i] << " " << s.vy[i] << " " << s.vz[i] << " 0 0 0\n";
}

}  // namespace

int main(int argc, char** argv) {
  app::register_case_keys();
  int n = 10000, settle_steps = 75000, settled_steps = 2000, tapped_steps = 16668;
  double width = 20.0, friction = 0.0, perturb = 0.0;
  bool at_rest = true;
  std::string threads_arg = "1,2", data_file, json_file, load_file;
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string a = argv[k], v = argv[k + 1];
    if (a == "--n")
      n = std::stoi(v);
    else if (a == "--width")
      width = std::stod(v);
    else if (a == "--settle-steps")
      settle_steps = std::stoi(v);
    else if (a == "--settled-steps")
      settled_steps = std::stoi(v);
    else if (a == "--tapped-steps")
      tapped_steps = std::stoi(v);
    else if (a == "--threads")
      threads_arg = v;
    else if (a == "--friction")
      friction = std::stod(v);
    else if (a == "--perturb")
      perturb = std::stod(v);
    else if (a == "--at-rest")
      at_rest = v != "0";
    else if (a == "--data")
      data_file = v;
    else if (a == "--json")
      json_file = v;
    else if (a == "--load")
      load_file = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (!(friction >= 0.0) || !(perturb >= 0.0) || settled_steps < 1 || tapped_steps < 1) {
    std::fprintf(stderr, "--friction and --perturb >= 0, --settled-steps, --tapped-steps >= 1\n");
    return 2;
  }
  std::vector<int> thread_counts;
  if (threads_arg != "none") {
    std::stringstream ss(threads_arg);
    for (std::string t; std::getline(ss, t, ',');) thread_counts.push_back(std::stoi(t));
  }
  auto params = [&](int threads, double mu) {
    std::ostringstream m;
    m.precision(17);
    m << "contact.friction=" << mu;
    return dem::dem_parameters(core::Case::from_string(
        "", "bench",
        {"scene.type=box3d", "scene.n_particles=" + std::to_string(n),
         "scene.width_x_over_d=" + std::to_string(width),
         "scene.width_y_over_d=" + std::to_string(width), "scene.lateral_boundary=periodic",
         "contact.restitution=0.9", "contact.contact_time=1e-4", m.str(), "tap.amplitude_over_d=2",
         "tap.frequency=30", "tap.waveform=raised_cosine", "packing.relax_damping=20",
         "parallel.threads=" + std::to_string(threads)}));
  };
  const dem::DemParameters p0 = params(thread_counts.empty() ? 1 : thread_counts.front(), 0.0);
  const double dt = p0.dt;
  using clock = std::chrono::steady_clock;

  // Settle once, frictionless (for both the frictionless and the frictional runs).
  dem::Box3D<false> bed(p0.box);
  double s2, sz, sv;
  const auto t_settle = clock::now();
  if (!load_file.empty()) {
    settle_steps = 0;
    auto st = bed.state_by_id();
    if (!load_bed(load_file, n, st)) {
      std::fprintf(stderr, "%s: expected %d atoms\n", load_file.c_str(), n);
      return 2;
    }
    bed.set_state_by_id(st);  // the timed runs start from exactly this state, as LAMMPS does
  }
  bed.sums(s2, sz, sv);
  for (int k = 0; k < settle_steps; ++k) dem::verlet_step(bed, {}, dt, s2, sz, sv);
  bed.end_relaxation();
  const double settle_s = std::chrono::duration<double>(clock::now() - t_settle).count();
  auto settled = bed.state_by_id();
  const double ke = 0.5 * p0.mass * s2, mgd = n * p0.mass * p0.gravity * p0.diameter;
  std::printf("settled %d spheres in %d steps (%.1f s wall): kinetic energy %.3e N m g d\n", n,
              settle_steps, settle_s, ke / mgd);
  // The timed runs start from the settled positions at rest. LAMMPS' first force evaluation of a
  // run leaves the tangential springs as they are; this engine's (in set_state_by_id) advances a
  // new contact's spring by v_t dt, as in a step. From rest that increment is zero in both.
  // (--at-rest 0 keeps the velocities: single-contact checks start contacts in flight.)
  if (at_rest)
    for (auto* v : {&settled.vx, &settled.vy, &settled.vz}) std::fill(v->begin(), v->end(), 0.0);

  if (!data_file.empty()) {
    write_bed(data_file, p0, settled);
    const NormalContact pt = dem::LinearHistoryCoulomb::constants(p0.law.pair);
    const NormalContact bt = dem::LinearHistoryCoulomb::constants(p0.law.wall);
    std::printf(
        "wrote %s (k_n %.17g, zeta_n %.17g, base k %.17g, zeta %.17g, dt %.17g; tangential k_t "
        "%.17g, zeta_t %.17g, base k_t %.17g, zeta_t %.17g)\n",
        data_file.c_str(), p0.law.pair.stiffness, p0.law.pair.damping, p0.law.wall.stiffness,
        p0.law.wall.damping, dt, pt.stiffness, pt.damping, bt.stiffness, bt.damping);
  }
  if (perturb > 0.0)  // a deterministic pattern of shifts in [-EPS d, EPS d]
    for (int i = 0; i < n; ++i)
      settled.x[i] += perturb * p0.diameter * (2.0 * ((i * 7919) % 1009) / 1008.0 - 1.0);

  std::ostringstream json;
  json << "{\"n\": " << n << ", \"width_over_d\": " << width << ", \"dt\": " << dt
       << ", \"friction\": " << friction << ", \"perturb\": " << perturb
       << ", \"settled_steps\": " << settled_steps << ", \"tapped_steps\": " << tapped_steps
       << ", \"runs\": [";
  double base_rate = 0;
  for (std::size_t r = 0; r < thread_counts.size(); ++r) {
    const int th = thread_counts[r];
    const dem::DemParameters p = params(th, friction);
    const Timed t = friction > 0.0
                        ? timed_run<dem::Box3D<true>>(p, settled, settled_steps, tapped_steps)
                        : timed_run<dem::Box3D<false>>(p, settled, settled_steps, tapped_steps);
    const double rate_s = n * double(settled_steps) / t.ws,
                 rate_t = n * double(tapped_steps) / t.wt;
    const double rate = n * double(settled_steps + tapped_steps) / (t.ws + t.wt);
    const double rate_cpu = n * double(settled_steps + tapped_steps) / t.cpu;
    if (r == 0) base_rate = rate;
    const MeanState& m = t.after_tapped;
    std::printf(
        "threads %d: settled %.3e particle-steps/s (%d contacts), tapped %.3e, all %.3e "
        "(%.3e per thread; speed-up %.2f, efficiency %.0f %%), %.3e per CPU-second, %lld list "
        "builds; mean z %.17g m, mean v_z %.17g m/s; mu %g: kinetic %.17g J, rotational %.17g "
        "J\n",
        th, rate_s, t.contacts, rate_t, rate, rate / th, rate / base_rate,
        100.0 * rate / base_rate / th * thread_counts.front(), rate_cpu, t.builds, m.mean_z,
        m.mean_vz, friction, m.ke, m.erot);
    json << (r ? ", " : "") << "{\"threads\": " << th << ", \"wall_settled_s\": " << t.ws
         << ", \"wall_tapped_s\": " << t.wt << ", \"rate\": " << rate
         << ", \"rate_settled\": " << rate_s << ", \"rate_tapped\": " << rate_t
         << ", \"cpu_s\": " << t.cpu << ", \"rate_per_cpu_s\": " << rate_cpu
         << ", \"mean_z\": " << m.mean_z << ", \"contacts_settled\": " << t.contacts
         << ", \"list_builds\": " << t.builds << ", \"after_settled\": " << json_of(t.after_settled)
         << ", \"after_tapped\": " << json_of(t.after_tapped) << "}";
  }
  json << "]}\n";
  if (!json_file.empty()) std::ofstream(json_file) << json.str();
  return 0;
}
