// Run time against error of the DEM itself (bench/README.md): how the velocity-Verlet step dt/t_c
// changes (a) the restitution and duration of single contacts and (b) the rest time tau_r of tapped
// columns, and what each step size costs in wall time.
//
// (a) One collision without gravity, on dem::Column1D directly: one particle falling at v onto the
//     base, or two particles approaching at relative speed v. e_eff = -(outgoing normal relative
//     velocity)/(incoming). The first overlapping step falls at a phase phi in (0, 1) of a step;
//     the result depends on phi, so every value is taken over `--phases` phases (mean, median, min,
//     max). The contact duration comes from the zero crossings of the overlap, interpolated
//     linearly between steps, in units of t_c.
// (b) tau_r of a tapped column (A/d = 2, f = 30 Hz, t_c = 1e-5 s) for N = 1 (one run, it is
//     deterministic) and N = 5, 20 (ensembles of `--members` runs with
//     tap.amplitude_relative_shift = k * 1e-9, because tau_r of a column of several particles is
//     chaotic), through core::Case and dem::run_dem, so the engine's stability check applies.
// (c) The wall time (and thread CPU time) of every run.
//
// Sample runs:
//   build/bench/tapdecay_dt_study --out build/bench/dt_study.json       (about 10 s on 2 cores)
//   build/bench/tapdecay_dt_study --quick                               (a only)
//   build/bench/tapdecay_dt_study collide --kind pair --eps 0.9 --dt-over-tc 0.02 --phase 0.5
//     one collision, printed with 10 digits (what bench/lammps/compare.py compares with LAMMPS)
// Then: /usr/bin/python3 bench/plot_dt_study.py build/bench/dt_study.json -o bench/results
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tapdecay/app/keys.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/column1d.hpp"
#include "tapdecay/dem/run.hpp"

#include "bench_clock.hpp"

namespace {

using namespace tapdecay;
using bench_clock::clock_type;

constexpr double kDiameter = 0.005, kDensity = 7850.0, kTc = 1e-5;

using bench_clock::machine_busy_seconds;
using bench_clock::process_cpu_seconds;
using bench_clock::seconds_since;
using bench_clock::thread_cpu_seconds;

// ---------------------------------------------------------------------------------------------
// (a) single collisions

struct Collision {
  double restitution = 0.0;  // -(v_rel out)/(v_rel in)
  double duration_tc = 0.0;  // interpolated zero crossings of the overlap, in units of t_c
  double steps_in_contact = 0.0;
  double max_overlap = 0.0;  // m
};

// wall = true: one particle at speed v onto the base at z = 0; false: two particles closing at v.
// The first overlapping step is step K = 4 with the exact onset at (K - 1 + phase) dt.
Collision collide(bool wall, double eps, double dt_over_tc, double v, double phase) {
  const double m = sphere_mass(kDiameter, kDensity), r = 0.5 * kDiameter, dt = dt_over_tc * kTc;
  dem::LinearSpringDashpot law{NormalContact::from_restitution(reduced_mass(m, m), eps, kTc),
                               NormalContact::from_restitution(wall_reduced_mass(m), eps, kTc),
                               false};
  const int n = wall ? 1 : 2;
  dem::Column1D col(n, kDiameter, m, 0.0, law);
  if (!(dt < col.stability_limit()))
    throw std::runtime_error("dt/t_c = " + std::to_string(dt_over_tc) +
                             " is above the stability limit " +
                             std::to_string(col.stability_limit() / kTc) + " t_c");
  const double gap = v * dt * (3.0 + phase);  // surfaces meet at t = (3 + phase) dt
  auto& z = col.z();
  auto& u = col.v();
  if (wall) {
    z[0] = r + gap;
    u[0] = -v;
  } else {
    z[0] = 0.02;  // far above the base
    z[1] = z[0] + kDiameter + gap;
    u[0] = 0.5 * v;
    u[1] = -0.5 * v;
  }
  auto overlap = [&] { return wall ? r - z[0] : kDiameter - (z[1] - z[0]); };
  auto v_rel = [&] { return wall ? u[0] : u[1] - u[0]; };
  const double v_in = v_rel();
  const dem::BaseState base{};
  col.compute_forces(base);
  const double h = 0.5 * dt;
  double s2 = 0, sz = 0, sv = 0;
  double prev = overlap(), t_on = -1.0, t_off = -1.0;
  Collision c;
  const std::int64_t max_steps = static_cast<std::int64_t>(20.0 / dt_over_tc) + 100;
  for (std::int64_t k = 1; k <= max_steps; ++k) {
    col.kick_drift(h, dt);
    const dem::ContactSweep s = col.compute_forces(base);
    col.kick(h, s2, sz, sv);
    const double now = overlap();
    const double t = static_cast<double>(k) * dt;
    if (s.active > 0) {
      c.steps_in_contact += 1;
      c.max_overlap = std::max(c.max_overlap, now);
    }
    if (t_on < 0 && prev <= 0.0 && now > 0.0) t_on = t - dt * now / (now - prev);
    if (t_on >= 0 && t_off < 0 && prev > 0.0 && now <= 0.0) {
      t_off = t - dt * now / (now - prev);
    }
    prev = now;
    if (t_off >= 0 && s.active == 0 && t > t_off + 3 * dt) break;
  }
  if (t_off < 0) throw std::runtime_error("the contact did not end");
  c.restitution = -v_rel() / v_in;
  c.duration_tc = (t_off - t_on) / kTc;
  return c;
}

struct Stats {
  double mean = 0, median = 0, min = 0, max = 0;
};

Stats stats(std::vector<double> x) {
  Stats s;
  std::sort(x.begin(), x.end());
  s.min = x.front();
  s.max = x.back();
  const std::size_t n = x.size();
  s.median = n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
  s.mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n);
  return s;
}

std::string json(const Stats& s) {
  char b[256];
  std::snprintf(b, sizeof b, "{\"mean\": %.15g, \"median\": %.15g, \"min\": %.15g, \"max\": %.15g}",
                s.mean, s.median, s.min, s.max);
  return b;
}

// ---------------------------------------------------------------------------------------------
// (b) rest times of tapped columns

struct TauRun {
  double tau_r = NAN, wall_s = 0, cpu_s = 0;
  std::int64_t steps_taken = 0, steps_plain = 0;
  bool at_rest = false;
};

const char* kBaseCase = R"(
[scene]
type = "column1d"
[contact]
contact_time = 1e-5
[tap]
frequency = 30.0
amplitude_over_d = 2.0
[output]
write_file = false
sample_interval = 0.0
)";

TauRun tau_run(int n, double eps, double dt_over_tc, double shift) {
  core::Case c = core::Case::from_string(kBaseCase, "dt_study");
  c = c.with("scene.n_particles", static_cast<std::int64_t>(n))
          .with("contact.restitution", eps)
          .with("integrator.dt_over_tc", dt_over_tc)
          .with("tap.amplitude_relative_shift", shift);
  const dem::DemParameters p = dem::dem_parameters(c);  // checks dt against the stability limit
  const auto t0 = clock_type::now();
  const double c0 = thread_cpu_seconds();
  const dem::TapResult r = dem::run_dem(p);
  TauRun out;
  out.cpu_s = thread_cpu_seconds() - c0;
  out.wall_s = seconds_since(t0);
  out.tau_r = r.tau_r;
  out.at_rest = r.at_rest;
  out.steps_taken = r.steps_taken;
  out.steps_plain = r.steps_plain;
  return out;
}

// ---------------------------------------------------------------------------------------------

struct Options {
  std::string out;
  int phases = 4096;
  int members = 5;
  int jobs = 0;
  bool quick = false;
  std::vector<double> dt_over_tc{1.0 / 10, 1.0 / 20, 1.0 / 50, 1.0 / 100, 1.0 / 200, 1.0 / 400};
  std::vector<double> eps{0.9, 0.98};
  std::vector<int> n{1, 5, 20};
  double v = 1.0;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "error: %s\nusage: tapdecay_dt_study [--out FILE.json] [--phases P] [--members M] "
               "[--jobs J] [--quick]\n"
               "       tapdecay_dt_study collide --kind pair|wall --eps E --dt-over-tc X "
               "[--phase PHI] [--v V]\n",
               why);
  std::exit(2);
}

int collide_main(int argc, char** argv) {
  std::string kind = "pair";
  double eps = 0.9, x = 0.02, phase = 0.5, v = 1.0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--kind")
      kind = next();
    else if (a == "--eps")
      eps = std::stod(next());
    else if (a == "--dt-over-tc")
      x = std::stod(next());
    else if (a == "--phase")
      phase = std::stod(next());
    else if (a == "--v")
      v = std::stod(next());
    else
      usage(("unknown option " + a).c_str());
  }
  if (kind != "pair" && kind != "wall") usage("--kind must be pair or wall");
  const Collision c = collide(kind == "wall", eps, x, v, phase);
  const double m = sphere_mass(kDiameter, kDensity);
  const NormalContact nc =
      NormalContact::from_restitution(kind == "wall" ? m : reduced_mass(m, m), eps, kTc);
  std::printf("kind %s eps %.10g dt_over_tc %.10g phase %.6g v %.10g\n", kind.c_str(), eps, x,
              phase, v);
  std::printf("mass %.12e k_n %.12e zeta_n %.12e\n", m, nc.stiffness, nc.damping);
  std::printf("restitution %.10f\nduration_over_tc %.10f\nsteps_in_contact %.0f\n", c.restitution,
              c.duration_tc, c.steps_in_contact);
  return 0;
}

}  // namespace

int main(int argc, char** argv) try {
  tapdecay::app::register_case_keys();
  if (argc > 1 && std::string(argv[1]) == "collide") return collide_main(argc, argv);
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--out")
      o.out = next();
    else if (a == "--phases")
      o.phases = std::stoi(next());
    else if (a == "--members")
      o.members = std::stoi(next());
    else if (a == "--jobs")
      o.jobs = std::stoi(next());
    else if (a == "--quick")
      o.quick = true;
    else
      usage(("unknown option " + a).c_str());
  }
  if (o.phases < 1 || o.members < 1) usage("--phases and --members must be >= 1");
  std::ostringstream js;
  js << "{\n  \"contact_time\": " << kTc << ", \"diameter\": " << kDiameter
     << ", \"density\": " << kDensity << ", \"impact_speed\": " << o.v
     << ", \"phases\": " << o.phases << ", \"members\": " << o.members << ",\n";

  // (a)
  std::printf("(a) single collisions, no gravity, v = %g m/s, %d phases of the first overlap\n",
              o.v, o.phases);
  std::printf("%-5s %5s %9s %14s %14s %14s %12s %10s\n", "kind", "eps", "dt/t_c", "e_eff mean",
              "e_eff min", "e_eff max", "t/t_c mean", "wall [s]");
  js << "  \"collisions\": [\n";
  bool first = true;
  for (double eps : o.eps)
    for (int wall = 1; wall >= 0; --wall)
      for (double x : o.dt_over_tc) {
        std::vector<double> e, dur, steps;
        const auto t0 = clock_type::now();
        for (int j = 0; j < o.phases; ++j) {
          const Collision c = collide(wall, eps, x, o.v, (j + 0.5) / o.phases);
          e.push_back(c.restitution);
          dur.push_back(c.duration_tc);
          steps.push_back(c.steps_in_contact);
        }
        const double w = seconds_since(t0) / o.phases;
        const Stats se = stats(e), sd = stats(dur), ss = stats(steps);
        std::printf("%-5s %5.3g %9.5g %14.10f %14.10f %14.10f %12.8f %10.3g\n",
                    wall ? "wall" : "pair", eps, x, se.mean, se.min, se.max, sd.mean, w);
        js << (first ? "" : ",\n") << "    {\"kind\": \"" << (wall ? "wall" : "pair")
           << "\", \"eps\": " << eps << ", \"dt_over_tc\": " << x
           << ", \"restitution\": " << json(se) << ", \"duration_over_tc\": " << json(sd)
           << ", \"steps_in_contact\": " << json(ss) << ", \"wall_s_per_collision\": " << w << "}";
        first = false;
      }
  js << "\n  ],\n";

  // (b), (c)
  js << "  \"tau_r\": [\n";
  if (!o.quick) {
    struct Task {
      int n;
      double eps, x;
      int member;
      TauRun result;
    };
    std::vector<Task> tasks;
    for (double eps : o.eps)
      for (int n : o.n)
        for (double x : o.dt_over_tc) {
          const int members = n == 1 ? 1 : o.members;
          for (int k = 0; k < members; ++k) tasks.push_back({n, eps, x, k, {}});
        }
    // Longest first (small dt, large N), so that the threads finish together.
    std::stable_sort(tasks.begin(), tasks.end(),
                     [](const Task& a, const Task& b) { return a.n / a.x > b.n / b.x; });
    int jobs =
        o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::printf("\n(b) tau_r, A/d = 2, f = 30 Hz, t_c = 1e-5 s: %zu runs on %d threads\n",
                tasks.size(), jobs);
    std::atomic<std::size_t> next{0};
    std::vector<std::string> errors(tasks.size());
    auto worker = [&] {
      for (std::size_t i = next++; i < tasks.size(); i = next++) {
        try {
          tasks[i].result = tau_run(tasks[i].n, tasks[i].eps, tasks[i].x, tasks[i].member * 1e-9);
        } catch (const std::exception& e) {
          errors[i] = e.what();
        }
      }
    };
    const auto t0 = clock_type::now();
    const double busy0 = machine_busy_seconds(), cpu0 = process_cpu_seconds();
    std::vector<std::thread> pool;
    for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    const double total = seconds_since(t0);
    const double others =
        std::max(0.0, (machine_busy_seconds() - busy0) - (process_cpu_seconds() - cpu0)) / total;
    for (std::size_t i = 0; i < tasks.size(); ++i)
      if (!errors[i].empty()) throw std::runtime_error(errors[i]);
    std::printf("%5s %5s %9s %4s %14s %10s %11s %11s %11s %12s\n", "eps", "N", "dt/t_c", "M",
                "tau_r mean[s]", "std [s]", "wall sum[s]", "cpu sum[s]", "steps/run",
                "steps/cpu-s");
    first = true;
    for (double eps : o.eps)
      for (int n : o.n)
        for (double x : o.dt_over_tc) {
          std::vector<double> tau;
          double wall = 0, cpu = 0;
          std::int64_t steps = 0, plain = 0;
          int at_rest = 0;
          for (const Task& t : tasks)
            if (t.n == n && t.eps == eps && t.x == x) {
              tau.push_back(t.result.tau_r);
              wall += t.result.wall_s;
              cpu += t.result.cpu_s;
              steps += t.result.steps_taken;
              plain += t.result.steps_plain;
              at_rest += t.result.at_rest;
            }
          const double m = static_cast<double>(tau.size());
          const double mean = std::accumulate(tau.begin(), tau.end(), 0.0) / m;
          double var = 0;
          for (double t : tau) var += (t - mean) * (t - mean);
          const double sd = tau.size() > 1 ? std::sqrt(var / (m - 1)) : 0.0;
          std::printf("%5.3g %5d %9.5g %4zu %14.8g %10.3g %11.4g %11.4g %11.4g %12.4g\n", eps, n, x,
                      tau.size(), mean, sd, wall, cpu, static_cast<double>(steps) / m,
                      static_cast<double>(steps) / cpu);
          js << (first ? "" : ",\n") << "    {\"eps\": " << eps << ", \"n\": " << n
             << ", \"dt_over_tc\": " << x << ", \"members\": " << tau.size()
             << ", \"at_rest\": " << at_rest << ", \"tau_r\": [";
          for (std::size_t k = 0; k < tau.size(); ++k) {
            char b[32];
            std::snprintf(b, sizeof b, "%.12g", tau[k]);
            js << (k ? ", " : "") << b;
          }
          char b[256];
          std::snprintf(b, sizeof b,
                        "], \"tau_r_mean\": %.12g, \"tau_r_std\": %.6g, \"wall_s\": %.6g, "
                        "\"cpu_s\": %.6g, \"steps_taken\": %lld, \"steps_plain\": %lld}",
                        mean, sd, wall, cpu, static_cast<long long>(steps),
                        static_cast<long long>(plain));
          js << b;
          first = false;
        }
    std::printf("(b) wall time %.1f s on %d threads; other processes kept %.2f cores busy\n", total,
                jobs, others);
    js << "\n  ], \"tau_wall_s\": " << total << ", \"threads\": " << jobs
       << ", \"other_cores_busy\": " << others << "\n}\n";
  } else {
    js << "  ]\n}\n";
  }
  if (!o.out.empty()) {
    std::ofstream f(o.out);
    f << js.str();
    if (!f) throw std::runtime_error("cannot write " + o.out);
    std::printf("wrote %s\n", o.out.c_str());
  }
  return 0;
} catch (const tapdecay::InputError& e) {
  for (const auto& p : e.problems()) std::fprintf(stderr, "error: %s\n", p.c_str());
  return 2;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
