// Work against precision of the continuum (BSR) solver (bench/README.md, docs/performance.md "Work
// against precision"): the Lagrangian mass-coordinate column integrated by CVODE, for a fixed scene
// (eps = 0.9, A/d = 1, f = 30 Hz, t_c = 1e-5 s, steel d = 5 mm; N = 5 and 20; kernels pure_bsr and
// density_aware), over a matrix of CVODE relative tolerances x nodes per particle x methods. Every
// run goes through bsr::run_bsr (relaxation, tap, E(t), tau_r) and records its wall and CPU time,
// CVODE's counters of the tap (BsrResult::tap_stats), tau_r and the series E(t)/E0. The errors
// against the references are computed by bench/plot_bsr_work_precision.py from the JSON written
// here.
//
// Three groups of runs:
//   sens    sensitivity: `--members` runs of one setting (`--sens kernel:nodes,...` x `--n` x
//           `--sens-methods` x `--sens-rtol`) with the tap amplitude changed by k * 1e-9 relative
//           (k = 0 .. members-1), as the DEM's ensembles (docs/cases.md): the spread of tau_r over
//           them says whether tau_r is chaotic;
//   ref     references: each of `--ref-methods` at `--ref-rtol` for every (kernel, N, nodes) of the
//           matrix;
//   matrix  every (kernel, N, method, nodes, rtol); bdf_gmres at `--gmres-nodes` only. The method
//           verlet (the engine's fixed-step velocity-Verlet, collisional kernel) has no tolerance:
//           its chains run over `--dt-over-tc` instead, and the "rtol" field is then dt/t_c.
// Each run is a child process (fork) killed after `--run-timeout` seconds of wall time (status
// "timeout"): a run_bsr call cannot be interrupted otherwise, and some settings crawl (docs/
// performance.md). Runs of one (group, kernel, N, method, nodes) form a chain, loosest tolerance
// first; when a run of a chain costs more than `--run-budget` CPU seconds, or fails, the tighter
// ones are skipped (status "skipped"); nothing new starts after `--deadline` seconds. Chains run on
// `--jobs` threads. The JSON is rewritten after every run.
//
//   build/bench/tapdecay_bsr_work_precision --out build/bench/bsr_work_precision.json
//   /usr/bin/python3 bench/plot_bsr_work_precision.py build/bench/bsr_work_precision.json
//       -o bench/results           (one command line)
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/core/tap.hpp"

#include "bench_clock.hpp"

namespace {

using namespace tapdecay;
using bench_clock::clock_type;

constexpr double kDiameter = 0.005, kDensity = 7850.0;

using bench_clock::machine_busy_seconds;
using bench_clock::own_cpu_seconds;
using bench_clock::seconds_since;
using bench_clock::thread_cpu_seconds;

std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      o += ' ';
    } else {
      o += c;
    }
  }
  return o + "\"";
}

std::string num(double x) {
  if (!std::isfinite(x)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.12g", x);
  return b;
}

struct Scene {
  double eps = 0.9, amplitude_over_d = 1.0, frequency = 30.0, contact_time = 1e-5;
  double atol = 1e-12, max_time = 20.0;
  // Every CVODE step is kept (run_bsr samples the first step at or after each multiple of
  // sample_interval; 1e-7 s is below every step that matters) and E(t) is resampled onto
  // k * series_dt for the output.
  double sample_interval = 1e-7, series_dt = 2.5e-4;
  bsr::KernelOverrides kernel_overrides;  // --kernel-override name=value (diagnostics)
  // The grid (--discretisation): the same matrix on the Eulerian grid is one option away.
  bsr::Discretisation discretisation = bsr::Discretisation::lagrangian;
  bool contact_events = false;  // --contact-events: CVODE root events at the contact kinks
};

struct Task {
  std::string group, kernel, method;
  int n = 0, nodes = 0, member = 0;
  double rtol = 0;
  // results
  std::string status = "pending", message;
  double wall_s = 0, cpu_s = 0, tau_r = NAN, height = NAN;
  long steps = 0, rhs = 0;
  std::string result_json;  // the fields after the configuration, from the child
};

std::string config_json(const Task& t) {
  std::ostringstream o;
  o << "{\"group\": " << quote(t.group) << ", \"kernel\": " << quote(t.kernel)
    << ", \"method\": " << quote(t.method) << ", \"n\": " << t.n << ", \"nodes\": " << t.nodes
    << ", \"rtol\": " << num(t.rtol) << ", \"member\": " << t.member
    << ", \"perturbation\": " << num(1e-9 * t.member);
  return o.str();
}

std::string task_json(const Task& t) {
  std::ostringstream o;
  o << config_json(t) << ", \"status\": " << quote(t.status)
    << ", \"message\": " << quote(t.message) << ", \"wall_s\": " << num(t.wall_s)
    << ", \"cpu_s\": " << num(t.cpu_s) << t.result_json << "}";
  return o.str();
}

// In the child: the run, then one summary line and the result fields (JSON fragment) on `fd`.
void child_run(const Task& t, const Scene& sc, int fd) {
  const bsr::Material mat{sphere_mass(kDiameter, kDensity), kDiameter, sc.eps, sc.eps,
                          sc.contact_time};
  bsr::BsrSettings s;
  s.kernel = t.kernel;
  s.n_particles = t.n;
  s.nodes_per_particle = t.nodes;
  s.cvode.method = bsr::parse_method(t.method);
  s.cvode.rtol = t.rtol;
  s.cvode.atol = sc.atol;
  s.cvode.max_steps = 10'000'000;  // as the CLI (app/run.cpp)
  if (s.cvode.method == bsr::Method::verlet) {
    s.verlet_step = t.rtol * sc.contact_time;  // the chain's precision axis is dt/t_c
    s.cvode.rtol = 1e-6;                       // the relaxation's (CVODE bdf_band)
  }
  s.max_time = sc.max_time;
  s.sample_interval = sc.sample_interval;
  s.kernel_overrides = sc.kernel_overrides;
  s.discretisation = sc.discretisation;
  s.contact_events = sc.contact_events;
  const core::HalfSine tap(sc.frequency, sc.amplitude_over_d * kDiameter * (1.0 + 1e-9 * t.member));
  std::string status, message;
  bsr::BsrResult r;
  const double c0 = thread_cpu_seconds();
  try {
    r = bsr::run_bsr(s, mat, tap);
    status = r.at_rest ? "ok" : "not_at_rest";
  } catch (const std::exception& e) {
    status = "error";
    message = e.what();
  }
  const double cpu = thread_cpu_seconds() - c0;
  std::ostringstream o;
  const bsr::CvodeStats& st = r.tap_stats;
  o << status << ' ' << num(cpu) << ' ' << num(r.tau_r) << ' ' << st.steps << ' ' << st.rhs_evals
    << ' ' << num(r.relaxed_height / (t.n * kDiameter)) << '\n'
    << quote(message) << '\n';
  if (status != "error") {
    o << ", \"tau_r\": " << num(r.tau_r) << ", \"at_rest\": " << (r.at_rest ? "true" : "false")
      << ", \"e0\": " << num(r.e0) << ", \"e_max\": " << num(r.e_max)
      << ", \"launch_velocity\": " << num(r.launch_velocity)
      << ", \"relaxed_height_over_nd\": " << num(r.relaxed_height / (t.n * kDiameter))
      << ", \"final_time\": " << num(r.final_time) << ", \"relax_steps\": " << r.relax_stats.steps
      << ", \"tap_stats\": {\"steps\": " << st.steps << ", \"rhs_evals\": " << st.rhs_evals
      << ", \"jac_evals\": " << st.jac_evals << ", \"nonlinear_iters\": " << st.nonlinear_iters
      << ", \"linear_iters\": " << st.linear_iters
      << ", \"error_test_fails\": " << st.error_test_fails << "}";
    // E(t)/E0 on the common grid k * series_dt, linear between consecutive CVODE steps (every
    // step is a sample, see run_settings): in a free flight E is constant over a step of up to a
    // millisecond, so interpolating sparser samples would mis-time every drop of E.
    o << ", \"samples\": " << r.series.size() << ", \"series_dt\": " << num(sc.series_dt)
      << ", \"e_over_e0\": [";
    std::size_t j = 0;
    for (std::size_t k = 0;; ++k) {
      const double tk = static_cast<double>(k) * sc.series_dt;
      if (r.series.empty() || tk > r.series.back().time) break;
      while (j + 1 < r.series.size() && r.series[j + 1].time < tk) ++j;
      double e = r.series[j].energy;
      if (j + 1 < r.series.size() && tk > r.series[j].time) {
        const auto& a = r.series[j];
        const auto& b = r.series[j + 1];
        e = a.energy + (b.energy - a.energy) * (tk - a.time) / (b.time - a.time);
      }
      o << (k ? "," : "") << num(e / r.e0);
    }
    o << "]";
  }
  const std::string out = o.str();
  for (std::size_t off = 0; off < out.size();) {
    const ssize_t w = ::write(fd, out.data() + off, out.size() - off);
    if (w <= 0) break;
    off += static_cast<std::size_t>(w);
  }
}

// Runs t in a child process, killed after `timeout` seconds of wall time.
void run_isolated(Task& t, const Scene& sc, double timeout) {
  int p[2];
  if (pipe(p) != 0) throw std::runtime_error("pipe failed");
  std::fflush(stdout);
  const auto t0 = clock_type::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(p[0]);
    child_run(t, sc, p[1]);
    close(p[1]);
    _exit(0);
  }
  close(p[1]);
  std::string buf;
  bool timed_out = false;
  char chunk[65536];
  for (;;) {
    const double left = timeout - seconds_since(t0);
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd pf{p[0], POLLIN, 0};
    const int rc = poll(&pf, 1, static_cast<int>(std::min(left, 1.0) * 1000) + 1);
    if (rc < 0 && errno == EINTR) continue;
    if (rc <= 0) continue;
    const ssize_t n = read(p[0], chunk, sizeof chunk);
    if (n <= 0) break;  // EOF: the child is done
    buf.append(chunk, static_cast<std::size_t>(n));
  }
  if (timed_out) kill(pid, SIGKILL);
  close(p[0]);
  int wstatus = 0;
  rusage ru{};
  wait4(pid, &wstatus, 0, &ru);
  t.wall_s = seconds_since(t0);
  t.cpu_s =
      static_cast<double>(ru.ru_utime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_utime.tv_usec) +
      static_cast<double>(ru.ru_stime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_stime.tv_usec);
  if (timed_out) {
    t.status = "timeout";
    t.message = "killed after " + num(timeout) + " s of wall time (" + num(t.cpu_s) + " CPU-s)";
    return;
  }
  std::istringstream in(buf);
  std::string status, cpu, tau, height;
  if (!(in >> status >> cpu >> tau >> t.steps >> t.rhs >> height)) {
    t.status = "crashed";
    t.message = "child exited with status " + std::to_string(wstatus) + " and no result";
    return;
  }
  t.status = status;
  t.tau_r = tau == "null" ? NAN : std::stod(tau);
  t.height = height == "null" ? NAN : std::stod(height);
  std::string line;
  std::getline(in, line);  // end of the summary line
  std::getline(in, line);  // the quoted message
  t.message = line.size() >= 2 ? line.substr(1, line.size() - 2) : "";
  std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  t.result_json = rest;
}

template <class T>
std::vector<T> parse_list(const std::string& s, T (*conv)(const std::string&)) {
  std::vector<T> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) v.push_back(conv(item));
  return v;
}
double to_d(const std::string& s) {
  return std::stod(s);
}
int to_i(const std::string& s) {
  return std::stoi(s);
}
std::string to_s(const std::string& s) {
  return s;
}

struct Options {
  std::string out;
  std::vector<std::string> kernels{"pure_bsr", "density_aware"};
  std::vector<std::string> methods{"bdf_band", "adams"};
  std::vector<int> n{5, 20};
  std::vector<int> nodes{1, 2, 4, 8};
  std::map<std::string, std::vector<int>> nodes_for;  // per-kernel node lists (--nodes-for)
  std::vector<double> rtol{1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9};
  std::vector<double> dt_over_tc{0.1, 0.05, 0.02, 0.01};  // verlet's chains, loosest first
  int gmres_nodes = 2;
  double ref_rtol = 1e-10;
  std::vector<std::string> ref_methods{"bdf_band", "adams"};
  int members = 5;
  std::vector<std::string> sens{"pure_bsr:1", "pure_bsr:2", "density_aware:2"};
  std::vector<std::string> sens_methods{"adams"};
  std::vector<double> sens_rtol{1e-8};
  bool do_sens = true, do_ref = true, do_matrix = true;
  double run_budget = 30.0, run_timeout = 120.0, deadline = 270.0;
  int jobs = 0;
  Scene scene;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(
      stderr,
      "error: %s\nusage: tapdecay_bsr_work_precision [--out FILE.json] [--kernels a,b] "
      "[--methods bdf_band,adams] [--n 5,20] [--nodes 1,2,4,8] [--nodes-for KERNEL:1,2 ...] "
      "[--rtol 1e-4,...] [--dt-over-tc 0.1,...] [--gmres-nodes K|0] [--ref-rtol R] [--ref-methods "
      "list] [--members M] "
      "[--sens kernel:nodes,...] [--sens-methods list] [--sens-rtol list] [--no-sens] "
      "[--no-ref] [--no-matrix] [--run-budget CPU_S] [--run-timeout S] [--deadline S] "
      "[--jobs J] [--atol A] [--series-dt S] [--sample-interval S] [--max-time S] [--eps E] "
      "[--amplitude-over-d A] [--contact-time T] [--kernel-override NAME=VALUE ...] "
      "[--discretisation lagrangian|eulerian] [--contact-events]\n",
      why);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) try {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--out")
      o.out = next();
    else if (a == "--kernels")
      o.kernels = parse_list(next(), to_s);
    else if (a == "--methods")
      o.methods = parse_list(next(), to_s);
    else if (a == "--n")
      o.n = parse_list(next(), to_i);
    else if (a == "--nodes")
      o.nodes = parse_list(next(), to_i);
    else if (a == "--nodes-for") {
      const std::string v = next();
      const auto c = v.find(':');
      if (c == std::string::npos) usage("--nodes-for wants KERNEL:LIST");
      o.nodes_for[v.substr(0, c)] = parse_list(v.substr(c + 1), to_i);
    } else if (a == "--rtol")
      o.rtol = parse_list(next(), to_d);
    else if (a == "--contact-events")
      o.scene.contact_events = true;
    else if (a == "--dt-over-tc")
      o.dt_over_tc = parse_list(next(), to_d);
    else if (a == "--gmres-nodes")
      o.gmres_nodes = std::stoi(next());
    else if (a == "--ref-rtol")
      o.ref_rtol = std::stod(next());
    else if (a == "--ref-methods")
      o.ref_methods = parse_list(next(), to_s);
    else if (a == "--members")
      o.members = std::stoi(next());
    else if (a == "--sens")
      o.sens = parse_list(next(), to_s);
    else if (a == "--sens-methods")
      o.sens_methods = parse_list(next(), to_s);
    else if (a == "--sens-rtol")
      o.sens_rtol = parse_list(next(), to_d);
    else if (a == "--no-sens")
      o.do_sens = false;
    else if (a == "--no-ref")
      o.do_ref = false;
    else if (a == "--no-matrix")
      o.do_matrix = false;
    else if (a == "--run-budget")
      o.run_budget = std::stod(next());
    else if (a == "--run-timeout")
      o.run_timeout = std::stod(next());
    else if (a == "--deadline")
      o.deadline = std::stod(next());
    else if (a == "--jobs")
      o.jobs = std::stoi(next());
    else if (a == "--atol")
      o.scene.atol = std::stod(next());
    else if (a == "--series-dt")
      o.scene.series_dt = std::stod(next());
    else if (a == "--discretisation")
      o.scene.discretisation = bsr::parse_discretisation(next());
    else if (a == "--sample-interval")
      o.scene.sample_interval = std::stod(next());
    else if (a == "--max-time")
      o.scene.max_time = std::stod(next());
    else if (a == "--eps")
      o.scene.eps = std::stod(next());
    else if (a == "--amplitude-over-d")
      o.scene.amplitude_over_d = std::stod(next());
    else if (a == "--contact-time")
      o.scene.contact_time = std::stod(next());
    else if (a == "--kernel-override") {
      const std::string v = next();
      const auto e = v.find('=');
      if (e == std::string::npos) usage("--kernel-override wants NAME=VALUE");
      o.scene.kernel_overrides[v.substr(0, e)] = std::stod(v.substr(e + 1));
    } else
      usage(("unknown option " + a).c_str());
  }
  for (const auto& m : o.methods) bsr::parse_method(m);  // throws for an unknown name
  for (const auto& m : o.sens_methods) bsr::parse_method(m);
  for (const auto& m : o.ref_methods) bsr::parse_method(m);
  std::vector<double> rtol = o.rtol;
  std::sort(rtol.begin(), rtol.end(), std::greater<>());  // loosest first
  auto nodes_of = [&](const std::string& k) {
    const auto it = o.nodes_for.find(k);
    return it == o.nodes_for.end() ? o.nodes : it->second;
  };

  // Chains of tasks, each run in order on one thread.
  std::vector<std::vector<Task>> chains;
  auto task = [](std::string g, std::string k, std::string m, int n, int nodes, double tol,
                 int member) {
    Task t;
    t.group = std::move(g);
    t.kernel = std::move(k);
    t.method = std::move(m);
    t.n = n;
    t.nodes = nodes;
    t.rtol = tol;
    t.member = member;
    return t;
  };
  for (int n : o.n) {
    if (o.do_sens)
      for (const auto& kn : o.sens) {
        const auto c = kn.find(':');
        if (c == std::string::npos) usage("--sens wants kernel:nodes items");
        const std::string k = kn.substr(0, c);
        const int nodes = std::stoi(kn.substr(c + 1));
        for (const auto& m : o.sens_methods)
          for (double tol : o.sens_rtol)
            for (int mem = 0; mem < o.members; ++mem)
              chains.push_back({task("sens", k, m, n, nodes, tol, mem)});
      }
    for (const auto& k : o.kernels) {
      if (o.do_ref)
        for (const auto& m : o.ref_methods)
          for (int nodes : nodes_of(k))
            chains.push_back({task("ref", k, m, n, nodes, o.ref_rtol, 0)});
      if (o.do_matrix) {
        std::vector<std::string> methods = o.methods;
        if (o.gmres_nodes > 0) methods.push_back("bdf_gmres");
        for (const auto& m : methods)
          for (int nodes : nodes_of(k)) {
            if (m == "bdf_gmres" && nodes != o.gmres_nodes) continue;
            std::vector<Task> c;
            for (double tol : m == "verlet" ? o.dt_over_tc : rtol)
              c.push_back(task("matrix", k, m, n, nodes, tol, 0));
            chains.push_back(std::move(c));
          }
      }
    }
  }
  // Most expensive first (many nodes, large N, references), so that the threads finish together.
  auto cost = [](const std::vector<Task>& c) {
    return static_cast<double>(c.front().n * c.front().nodes) * static_cast<double>(c.size()) *
           (c.front().group == "ref" ? 6.0 : 1.0);
  };
  std::stable_sort(chains.begin(), chains.end(),
                   [&](const auto& a, const auto& b) { return cost(a) > cost(b); });

  const int jobs =
      o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::size_t ntasks = 0;
  for (const auto& c : chains) ntasks += c.size();
  std::printf(
      "BSR work-precision: eps = %g, A/d = %g, f = %g Hz, t_c = %g s, atol = %g; %zu runs in %zu "
      "chains on %d threads (run budget %g CPU-s, run timeout %g s, deadline %g s)\n",
      o.scene.eps, o.scene.amplitude_over_d, o.scene.frequency, o.scene.contact_time, o.scene.atol,
      ntasks, chains.size(), jobs, o.run_budget, o.run_timeout, o.deadline);
  std::printf("%-6s %-13s %3s %5s %-9s %7s %3s %-11s %12s %9s %9s %8s %8s %8s\n", "group", "kernel",
              "N", "nodes", "method", "rtol", "mem", "status", "tau_r [s]", "steps", "rhs",
              "cpu [s]", "wall [s]", "H/(N d)");
  std::fflush(stdout);

  const auto start = clock_type::now();
  const double busy0 = machine_busy_seconds(), cpu0 = own_cpu_seconds();
  std::mutex lock_all;
  // The JSON file, rewritten after every finished run (so that a session cut short still leaves
  // the runs done so far; unfinished ones are "pending" or "running"). Called under lock_all.
  auto write = [&](double total, double others) {
    if (o.out.empty()) return;
    std::ofstream f(o.out + ".tmp");
    f << "{\n  \"scene\": {\"eps\": " << num(o.scene.eps)
      << ", \"amplitude_over_d\": " << num(o.scene.amplitude_over_d)
      << ", \"frequency\": " << num(o.scene.frequency)
      << ", \"contact_time\": " << num(o.scene.contact_time) << ", \"diameter\": " << kDiameter
      << ", \"density\": " << kDensity << ", \"atol\": " << num(o.scene.atol)
      << ", \"sample_interval\": " << num(o.scene.sample_interval)
      << ", \"series_dt\": " << num(o.scene.series_dt)
      << ", \"max_time\": " << num(o.scene.max_time) << ", \"rest_threshold\": 1e-05"
      << ", \"discretisation\": " << quote(bsr::to_string(o.scene.discretisation))
      << ", \"kernel_overrides\": {" <<
        [&] {
          std::string l;
          for (const auto& [k, v] : o.scene.kernel_overrides)
            l += (l.empty() ? "" : ", ") + quote(k) + ": " + num(v);
          return l;
        }()
      << "}},\n"
      << "  \"ref_rtol\": " << num(o.ref_rtol) << ", \"ref_methods\": " <<
        [&] {
          std::string l = "[";
          for (std::size_t k = 0; k < o.ref_methods.size(); ++k)
            l += (k ? ", " : "") + quote(o.ref_methods[k]);
          return l + "]";
        }()
      << ", \"members\": " << o.members << ", \"run_budget_cpu_s\": " << num(o.run_budget)
      << ", \"run_timeout_s\": " << num(o.run_timeout) << ", \"deadline_s\": " << num(o.deadline)
      << ",\n  \"wall_s\": " << num(total) << ", \"threads\": " << jobs
      << ", \"other_cores_busy\": " << num(others) << ",\n  \"runs\": [\n";
    bool first = true;
    for (const auto& c : chains)
      for (const Task& t : c) {
        f << (first ? "    " : ",\n    ") << task_json(t);
        first = false;
      }
    f << "\n  ]\n}\n";
    f.close();
    if (!f) throw std::runtime_error("cannot write " + o.out);
    std::rename((o.out + ".tmp").c_str(), o.out.c_str());
  };

  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < chains.size(); i = next++) {
      std::string skip;
      for (Task& t : chains[i]) {
        if (skip.empty() && seconds_since(start) > o.deadline) skip = "deadline reached";
        if (!skip.empty()) {
          const std::lock_guard<std::mutex> lock(lock_all);
          t.status = "skipped";
          t.message = skip;
          continue;
        }
        Task local = t;  // run on a copy: write() reads the shared tasks under the lock
        {
          const std::lock_guard<std::mutex> lock(lock_all);
          t.status = "running";
        }
        run_isolated(local, o.scene, o.run_timeout);
        if (local.cpu_s > o.run_budget)
          skip = "a looser run of this chain took " + num(local.cpu_s) + " CPU-s";
        else if (local.status == "timeout" || local.status == "crashed")
          skip = "a looser run of this chain ended with " + local.status;
        const std::lock_guard<std::mutex> lock(lock_all);
        t = std::move(local);
        std::printf(
            "%-6s %-13s %3d %5d %-9s %7.0e %3d %-11s %12.7g %9ld %9ld %8.3f %8.3f %8.4f%s%s\n",
            t.group.c_str(), t.kernel.c_str(), t.n, t.nodes, t.method.c_str(), t.rtol, t.member,
            t.status.c_str(), t.tau_r, t.steps, t.rhs, t.cpu_s, t.wall_s, t.height,
            t.message.empty() ? "" : "  ", t.message.c_str());
        std::fflush(stdout);
        write(seconds_since(start), NAN);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  const double total = seconds_since(start);
  const double others =
      std::max(0.0, (machine_busy_seconds() - busy0) - (own_cpu_seconds() - cpu0)) / total;
  std::printf("wall time %.1f s on %d threads; other processes kept %.2f cores busy\n", total, jobs,
              others);
  write(total, others);
  if (!o.out.empty()) std::printf("wrote %s\n", o.out.c_str());
  return 0;
} catch (const tapdecay::InputError& e) {
  for (const auto& p : e.problems()) std::fprintf(stderr, "error: %s\n", p.c_str());
  return 2;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
