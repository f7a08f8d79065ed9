// Throughput of the box3d scene on a settled bed that is then tapped, for comparison with LAMMPS
// (bench/box3d_vs_lammps.py runs both on the same state).
//
//   tapdecay_box3d_throughput --n 10000 --width 20 --settle-steps 75000 --settled-steps 2000
//       --tapped-steps 16668 --threads 1,2 --data bed.data --json out.json   (one line)
// --load FILE starts from a bed settled before (a data file written by --data) instead.
//
// The bed: N spheres (d = 5 mm, steel) deposited in a periodic box of L x L (in d), t_c = 1e-4,
// dt = t_c/50, eps = 0.9, frictionless; settled under gravity with a drag of 20/s for
// --settle-steps. Then, from that state and for every thread count: --settled-steps with the base
// at rest, then --tapped-steps with the base in a raised-cosine tap z_b = A (1 - cos 2 pi f t)/2
// for t <= 1/f (f = 30 Hz, A/d = 2) from t = 0: LAMMPS' wall/gran wiggle moves the wall as
// a (1 - cos omega t), the same motion with a = A/2 (its sine-free form, fix_wall_gran.cpp).
// Prints particle-steps per second, the speed-up, and a checksum of the final state (identical
// for every thread count). Writes the settled state as a LAMMPS data file (atom_style sphere).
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

using namespace tapdecay;

// CPU seconds of the whole process (all threads): on a shared machine the wall time also counts
// the time other processes held the cores; per-core throughput is quoted against this.
static double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

int main(int argc, char** argv) {
  app::register_case_keys();
  int n = 10000, settle_steps = 75000, settled_steps = 2000, tapped_steps = 16668;
  double width = 20.0;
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
  std::vector<int> thread_counts;
  {
    std::stringstream ss(threads_arg);
    for (std::string t; std::getline(ss, t, ',');) thread_counts.push_back(std::stoi(t));
  }
  auto params = [&](int threads) {
    return dem::dem_parameters(core::Case::from_string(
        "", "bench",
        {"scene.type=box3d", "scene.n_particles=" + std::to_string(n),
         "scene.width_x_over_d=" + std::to_string(width),
         "scene.width_y_over_d=" + std::to_string(width), "scene.lateral_boundary=periodic",
         "contact.restitution=0.9", "contact.contact_time=1e-4", "tap.amplitude_over_d=2",
         "tap.frequency=30", "tap.waveform=raised_cosine", "packing.relax_damping=20",
         "parallel.threads=" + std::to_string(threads)}));
  };
  const dem::DemParameters p0 = params(thread_counts.front());
  const double dt = p0.dt;
  using clock = std::chrono::steady_clock;

  // Settle once.
  dem::Box3D<false> bed(p0.box);
  double s2, sz, sv;
  const auto t_settle = clock::now();
  if (!load_file.empty()) {
    // A bed settled before (a data file this program wrote): positions and velocities.
    settle_steps = 0;
    auto st = bed.state_by_id();
    std::ifstream in(load_file);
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
    if (count != n) {
      std::fprintf(stderr, "%s: expected %d atoms\n", load_file.c_str(), n);
      return 2;
    }
    bed.set_state_by_id(st);
    dem::verlet_step(bed, {}, dt, s2, sz, sv);
  }
  for (int k = 0; k < settle_steps; ++k) dem::verlet_step(bed, {}, dt, s2, sz, sv);
  bed.end_relaxation();
  const double settle_s = std::chrono::duration<double>(clock::now() - t_settle).count();
  const auto settled = bed.state_by_id();
  const double ke = 0.5 * p0.mass * s2, mgd = n * p0.mass * p0.gravity * p0.diameter;
  std::printf("settled %d spheres in %d steps (%.1f s wall): kinetic energy %.3e N m g d\n", n,
              settle_steps, settle_s, ke / mgd);

  if (!data_file.empty()) {
    std::ofstream f(data_file);
    f.precision(17);
    double zmax = 0;
    for (double z : settled.z) zmax = std::max(zmax, z);
    const double lx = p0.box.width_x, ly = p0.box.width_y;
    f << "tapdecay box3d settled bed\n\n"
      << n << " atoms\n1 atom types\n\n"
      << "0 " << lx << " xlo xhi\n0 " << ly << " ylo yhi\n"
      << -2.0 * p0.diameter << " " << zmax + 200 * p0.diameter << " zlo zhi\n\nAtoms # sphere\n\n";
    for (int i = 0; i < n; ++i) {
      double x = settled.x[i] - lx * std::floor(settled.x[i] / lx);
      double y = settled.y[i] - ly * std::floor(settled.y[i] / ly);
      if (x >= lx) x = 0.0;
      if (y >= ly) y = 0.0;
      f << i + 1 << " 1 " << p0.diameter << " " << p0.density << " " << x << " " << y << " "
        << settled.z[i] << "\n";
    }
    f << "\nVelocities\n\n";
    for (int i = 0; i < n; ++i)
      f << i + 1 << " " << settled.vx[i] << " " << settled.vy[i] << " " << settled.vz[i]
        << " 0 0 0\n";
    std::printf("wrote %s (k_n %.17g, zeta_n %.17g, base k %.17g, zeta %.17g, dt %.17g)\n",
                data_file.c_str(), p0.law.pair.stiffness, p0.law.pair.damping,
                p0.law.wall.stiffness, p0.law.wall.damping, dt);
  }

  const auto tap = core::make_waveform(p0.waveform, p0.frequency, p0.amplitude);
  std::ostringstream json;
  json << "{\"n\": " << n << ", \"width_over_d\": " << width << ", \"dt\": " << dt
       << ", \"settled_steps\": " << settled_steps << ", \"tapped_steps\": " << tapped_steps
       << ", \"runs\": [";
  double base_rate = 0;
  for (std::size_t r = 0; r < thread_counts.size(); ++r) {
    const int th = thread_counts[r];
    dem::Box3D<false> box(params(th).box);
    box.set_state_by_id(settled);
    box.end_relaxation();
    int contacts = 0;
    const double c0 = cpu_seconds();
    const auto t0 = clock::now();
    for (int k = 0; k < settled_steps; ++k)
      contacts = dem::verlet_step(box, {}, dt, s2, sz, sv).active;
    const auto t1 = clock::now();
    const double end = tap->end_time();
    for (int k = 1; k <= tapped_steps; ++k) {
      const double t = k * dt;
      const dem::BaseState b = t > end ? dem::BaseState{tap->position(end + 1.0), 0.0}
                                       : dem::BaseState{tap->position(t), tap->velocity(t)};
      dem::verlet_step(box, b, dt, s2, sz, sv);
    }
    const auto t2 = clock::now();
    const double cpu = cpu_seconds() - c0;
    const double ws = std::chrono::duration<double>(t1 - t0).count();
    const double wt = std::chrono::duration<double>(t2 - t1).count();
    const double rate_s = n * double(settled_steps) / ws, rate_t = n * double(tapped_steps) / wt;
    const double rate = n * double(settled_steps + tapped_steps) / (ws + wt);
    const double rate_cpu = n * double(settled_steps + tapped_steps) / cpu;
    if (r == 0) base_rate = rate;
    const auto fin = box.state_by_id();
    double zsum = 0, vsum = 0;
    for (int i = 0; i < n; ++i) zsum += fin.z[i], vsum += fin.vz[i];
    std::printf(
        "threads %d: settled %.3e particle-steps/s (%d contacts), tapped %.3e, all %.3e "
        "(%.3e per thread; speed-up %.2f, efficiency %.0f %%), %.3e per CPU-second, %lld list "
        "builds; mean z %.17g m, mean v_z %.17g m/s\n",
        th, rate_s, contacts, rate_t, rate, rate / th, rate / base_rate,
        100.0 * rate / base_rate / th * thread_counts.front(), rate_cpu,
        static_cast<long long>(box.list_builds()), zsum / n, vsum / n);
    json << (r ? ", " : "") << "{\"threads\": " << th << ", \"wall_settled_s\": " << ws
         << ", \"wall_tapped_s\": " << wt << ", \"rate\": " << rate
         << ", \"rate_settled\": " << rate_s << ", \"rate_tapped\": " << rate_t
         << ", \"cpu_s\": " << cpu << ", \"rate_per_cpu_s\": " << rate_cpu
         << ", \"mean_z\": " << zsum / n << ", \"contacts_settled\": " << contacts << "}";
  }
  json << "]}\n";
  if (!json_file.empty()) std::ofstream(json_file) << json.str();
  return 0;
}
