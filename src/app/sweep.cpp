#include "tapdecay/app/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <numeric>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "tapdecay/core/error.hpp"
#include "tapdecay/io/hdf5.hpp"
#include "tapdecay/theory/fit.hpp"
#include "tapdecay/theory/theory.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::app {
namespace {

constexpr std::string_view kNKey = "scene.n_particles";
// A relative floor on the uncertainty of a mean tau_r in the fits: the discretisation error of
// tau_r (docs/performance.md) and a guard against zero spread (N = 1 is not chaotic).
constexpr double kRelativeFloor = 1e-3;

double as_number(const core::Value& v) {
  if (std::holds_alternative<double>(v)) return std::get<double>(v);
  if (std::holds_alternative<std::int64_t>(v))
    return static_cast<double>(std::get<std::int64_t>(v));
  if (std::holds_alternative<bool>(v)) return std::get<bool>(v) ? 1.0 : 0.0;
  return std::nan("");
}

std::string short_name(const std::string& key) {
  if (key == "contact.restitution") return "eps";
  if (key == "tap.amplitude_over_d") return "A/d";
  if (key == "contact.wall_restitution") return "eps_w";
  if (key == "contact.contact_time") return "t_c";
  return key.substr(key.rfind('.') + 1);
}

std::string value_text(const core::Value& v) {
  if (std::holds_alternative<std::string>(v)) return std::get<std::string>(v);
  if (std::holds_alternative<double>(v)) return fmt::format("{:g}", std::get<double>(v));
  return core::format_value(v);
}

std::string csv_number(double x) {
  return std::isfinite(x) ? fmt::format("{:.10g}", x) : "nan";
}

}  // namespace

std::filesystem::path sweep_folder(const core::Case& c) {
  return std::filesystem::path(c.string("output.directory")) / run_name(c);
}

std::vector<SweepPointRow> aggregate_points(const std::vector<std::string>& keys,
                                            const std::vector<SweepRunRow>& runs) {
  std::map<std::size_t, std::vector<const SweepRunRow*>> by_point;
  for (const auto& r : runs) by_point[r.point].push_back(&r);
  // Data sets: points sharing every swept value except N.
  std::map<std::vector<std::string>, std::size_t> set_of;
  std::vector<SweepPointRow> points;
  for (const auto& [p, rows] : by_point) {
    SweepPointRow pt;
    pt.point = p;
    pt.swept = rows.front()->swept;
    std::vector<std::string> set_key;
    for (std::size_t k = 0; k < keys.size(); ++k)
      if (keys[k] != kNKey) set_key.push_back(core::format_value(pt.swept[k]));
    pt.set = set_of.emplace(set_key, set_of.size()).first->second;
    const RunRecord *any = nullptr, *first = nullptr;
    std::vector<double> taus, launches, emax;
    for (const auto* r : rows) {
      ++pt.n_members;
      if (r->record.status == "failed") continue;
      any = &r->record;
      if (!first) first = any;
      if (r->record.status == "at_rest") {
        ++pt.n_at_rest;
        taus.push_back(r->record.tau_r);
      }
      launches.push_back(r->record.launch_velocity);
      emax.push_back(r->record.e_max / r->record.e0);
    }
    auto mean = [](const std::vector<double>& v) {
      return v.empty() ? std::nan("") : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
    };
    auto stdev = [&](const std::vector<double>& v) {
      if (v.size() < 2) return v.empty() ? std::nan("") : 0.0;
      const double m = mean(v);
      double s = 0.0;
      for (double x : v) s += (x - m) * (x - m);
      return std::sqrt(s / double(v.size() - 1));
    };
    pt.tau_r_mean = mean(taus);
    pt.tau_r_std = stdev(taus);
    pt.tau_r_sem = taus.empty() ? std::nan("") : pt.tau_r_std / std::sqrt(double(taus.size()));
    pt.launch_velocity_mean = mean(launches);
    pt.launch_velocity_std = stdev(launches);
    pt.e_max_over_e0_mean = mean(emax);
    if (any) {
      pt.n_particles = any->n_particles;
      pt.restitution = any->restitution;
      pt.amplitude_over_d = any->amplitude_over_d;
      pt.frequency = any->frequency;
      pt.diameter = any->diameter;
      pt.gravity = any->gravity;
      pt.threshold = any->threshold;
      pt.v_peak = any->v_peak;
      // Theory at the unperturbed amplitude A = (A/d) d (Eq. 5, 7, 12, 15), fed the peak speed of
      // the runs' waveform (their v_peak, theory::tap_of), scaled from the first member's
      // amplitude to A: v_peak is proportional to A for every waveform (exactly v_peak when the
      // first member is unperturbed, as in every sweep).
      const double a0 = pt.amplitude_over_d * pt.diameter;
      const theory::Tap tap{first->v_peak * (a0 / first->amplitude), pt.gravity};
      if (pt.restitution < 1.0) {
        const auto th =
            theory::rest_time_predictions(static_cast<int>(pt.n_particles), pt.restitution, tap,
                                          pt.threshold, pt.launch_velocity_mean);
        pt.theory_alpha = th.self_consistent.alpha;
        pt.theory_gamma = th.self_consistent.gamma;
        pt.theory_tau_r = th.self_consistent.tau_r;
        pt.theory_tau_r_printed = th.printed.tau_r;
        if (std::isfinite(th.launch.tau_r)) {
          pt.theory_alpha_launch = th.launch.alpha;
          pt.theory_gamma_launch = th.launch.gamma;
          pt.theory_tau_r_launch = th.launch.tau_r;
        }
      }
    } else {
      // Every member failed: place the point by its swept values where they name these columns.
      pt.n_particles = pt.restitution = pt.amplitude_over_d = std::nan("");
      for (std::size_t k = 0; k < keys.size(); ++k) {
        if (keys[k] == kNKey) pt.n_particles = as_number(pt.swept[k]);
        if (keys[k] == "contact.restitution") pt.restitution = as_number(pt.swept[k]);
        if (keys[k] == "tap.amplitude_over_d") pt.amplitude_over_d = as_number(pt.swept[k]);
      }
    }
    points.push_back(pt);
  }
  return points;
}

SweepFits fit_points(const std::vector<std::string>& keys,
                     const std::vector<SweepPointRow>& points) {
  SweepFits fits;
  if (std::find(keys.begin(), keys.end(), kNKey) == keys.end()) return fits;
  std::map<std::size_t, std::vector<const SweepPointRow*>> sets;
  for (const auto& p : points) sets[p.set].push_back(&p);
  std::vector<theory::RestTimeSet> joint;
  std::vector<std::size_t> joint_rows;
  for (const auto& [set, rows] : sets) {
    SweepFitRow f;
    f.set = set;
    std::string label;
    for (std::size_t k = 0; k < keys.size(); ++k)
      if (keys[k] != kNKey) {
        if (!label.empty()) label += ", ";
        label += short_name(keys[k]);
        label += '=';
        label += value_text(rows.front()->swept[k]);
      }
    if (label.empty())
      label = fmt::format("eps={:g}, A/d={:g}", rows.front()->restitution,
                          rows.front()->amplitude_over_d);
    f.label = label;
    f.restitution = rows.front()->restitution;
    f.amplitude_over_d = rows.front()->amplitude_over_d;
    theory::RestTimeSet data;
    for (const auto* p : rows) {
      if (!std::isfinite(p->tau_r_mean)) continue;
      data.n.push_back(p->n_particles);
      data.tau.push_back(p->tau_r_mean);
      const double sem = std::isfinite(p->tau_r_sem) ? p->tau_r_sem : 0.0;
      data.sigma.push_back(std::hypot(sem, kRelativeFloor * p->tau_r_mean));
    }
    f.n_points = static_cast<int>(data.n.size());
    f.alpha = f.beta = f.gamma = f.alpha_err = f.beta_err = f.gamma_err = f.reduced_chi2 =
        std::nan("");
    f.gamma_theory = rows.front()->theory_gamma;
    f.gamma_launch = rows.front()->theory_gamma_launch;
    // With the launch speed measured per point, gamma_launch varies slightly with N; the set uses
    // the mean over its points.
    {
      double sum = 0;
      int cnt = 0;
      for (const auto* p : rows)
        if (std::isfinite(p->theory_gamma_launch) && p->theory_gamma_launch > 0) {
          sum += p->theory_gamma_launch;
          ++cnt;
        }
      f.gamma_launch = cnt ? sum / cnt : std::nan("");
    }
    f.beta_gamma_theory = f.beta_gamma_theory_err = f.beta_gamma_launch = f.beta_gamma_launch_err =
        std::nan("");
    auto fixed_gamma_fit = [&](double gamma, double& beta, double& beta_err) {
      if (!(std::isfinite(gamma) && data.n.size() >= 3)) return;
      try {
        const auto r = theory::fit_rest_time_fixed_gamma(data.n, data.tau, data.sigma, gamma);
        if (r.converged) {
          beta = r.params[1];
          beta_err = r.std_errors[1];
        }
      } catch (const std::exception&) {
      }
    };
    fixed_gamma_fit(f.gamma_theory, f.beta_gamma_theory, f.beta_gamma_theory_err);
    fixed_gamma_fit(f.gamma_launch, f.beta_gamma_launch, f.beta_gamma_launch_err);
    if (data.n.size() >= 4) {
      try {
        const auto r = theory::fit_rest_time(data.n, data.tau, data.sigma);
        f.alpha = r.params[0], f.beta = r.params[1], f.gamma = r.params[2];
        f.alpha_err = r.std_errors[0], f.beta_err = r.std_errors[1], f.gamma_err = r.std_errors[2];
        f.reduced_chi2 = r.reduced_chi2;
        f.converged = r.converged;
        joint.push_back(data);
        joint_rows.push_back(fits.sets.size());
      } catch (const std::exception&) {
        f.converged = false;
      }
    }
    fits.sets.push_back(f);
  }
  auto mean_of_column = [&](double SweepFitRow::*col, double& mean, double& sem) {
    std::vector<double> v;
    for (const auto& f : fits.sets)
      if (std::isfinite(f.*col)) v.push_back(f.*col);
    mean = sem = std::nan("");
    if (v.empty()) return;
    const auto m = theory::mean_of(v);
    mean = m.mean;
    sem = m.sem;
  };
  mean_of_column(&SweepFitRow::beta_gamma_theory, fits.beta_gamma_theory_mean,
                 fits.beta_gamma_theory_sem);
  mean_of_column(&SweepFitRow::beta_gamma_launch, fits.beta_gamma_launch_mean,
                 fits.beta_gamma_launch_sem);
  std::vector<double> betas;
  for (const auto& f : fits.sets)
    if (f.converged && std::isfinite(f.beta)) betas.push_back(f.beta);
  fits.beta_mean = fits.beta_sem = fits.beta_joint = fits.beta_joint_err = std::nan("");
  if (!betas.empty()) {
    const auto m = theory::mean_of(betas);
    fits.beta_mean = m.mean;
    fits.beta_sem = m.sem;
    fits.valid = true;
  }
  if (joint.size() >= 1) {
    try {
      const auto j = theory::fit_rest_time_shared_beta(joint);
      fits.beta_joint = j.beta;
      fits.beta_joint_err = j.beta_err;
    } catch (const std::exception&) {
    }
  }
  return fits;
}

std::string format_fits(const SweepFits& fits) {
  if (fits.sets.empty()) return {};
  std::string s = "Eq. 5 fitted per data set (tau_r = alpha/N^beta + gamma):\n";
  s += fmt::format("  {:<26} {:>16} {:>16} {:>16} {:>8}\n", "set", "alpha [s]", "beta", "gamma [s]",
                   "chi2/dof");
  for (const auto& f : fits.sets)
    s += fmt::format(
        "  {:<26} {:>8.4g} ± {:<6.2g} {:>8.4f} ± {:<6.2g} {:>8.4g} ± {:<6.2g} {:>8.3g}{}\n",
        f.label, f.alpha, f.alpha_err, f.beta, f.beta_err, f.gamma, f.gamma_err, f.reduced_chi2,
        f.converged ? "" : "  (no fit)");
  s += fmt::format(
      "beta, mean over {} sets: {:.4f} ± {:.4f} (sem); one shared beta: {:.4f} ± {:.4f}\n",
      std::count_if(fits.sets.begin(), fits.sets.end(),
                    [](const SweepFitRow& f) { return f.converged; }),
      fits.beta_mean, fits.beta_sem, fits.beta_joint, fits.beta_joint_err);
  s += fmt::format(
      "beta with gamma held at the theory's 4 pi f A/g (Eq. 7), mean over sets: {:.4f} ± "
      "{:.4f}\n",
      fits.beta_gamma_theory_mean, fits.beta_gamma_theory_sem);
  s += fmt::format(
      "beta with gamma held at 2 v_launch/g (measured launch), mean over sets: {:.4f} ± "
      "{:.4f}\n",
      fits.beta_gamma_launch_mean, fits.beta_gamma_launch_sem);
  s += "paper (Windows-Yule et al. 2017): beta = 0.84 ± 0.01; theory: beta = 1\n";
  return s;
}

namespace {

void write_results(const std::filesystem::path& folder, const core::Case& c,
                   const SweepResult& res) {
  const auto file = folder / "results.h5";
  const auto part = folder / "results.h5.part";
  {
    io::File f(part, io::File::Mode::create);
    f.attr("case", c.to_toml());
    std::string keys;
    for (const auto& k : res.keys) keys += (keys.empty() ? "" : ",") + k;
    f.attr("swept_keys", keys);
    f.attr("tapdecay_version", std::string(kVersion));

    io::Group runs = f.create_group("runs");
    auto col = [&](auto get) {
      std::vector<double> v;
      for (const auto& r : res.runs) v.push_back(get(r));
      return v;
    };
    auto icol = [&](auto get) {
      std::vector<std::int64_t> v;
      for (const auto& r : res.runs) v.push_back(static_cast<std::int64_t>(get(r)));
      return v;
    };
    runs.write("point", icol([](const SweepRunRow& r) { return r.point; }));
    runs.write("member", icol([](const SweepRunRow& r) { return r.member; }));
    std::vector<std::string> status, message, files;
    for (const auto& r : res.runs) {
      status.push_back(r.record.status);
      message.push_back(r.record.message);
      files.push_back(r.file.string());
    }
    runs.write("status", status);
    runs.write("message", message);
    runs.write("file", files);
    for (std::size_t k = 0; k < res.keys.size(); ++k)
      runs.write(res.keys[k], col([&](const SweepRunRow& r) { return as_number(r.swept[k]); }));
#define TD_RUN_COLUMN(name) \
  runs.write(#name, col([](const SweepRunRow& r) { return double(r.record.name); }))
    TD_RUN_COLUMN(n_particles);
    TD_RUN_COLUMN(restitution);
    TD_RUN_COLUMN(amplitude_over_d);
    TD_RUN_COLUMN(frequency);
    TD_RUN_COLUMN(diameter);
    TD_RUN_COLUMN(gravity);
    TD_RUN_COLUMN(threshold);
    TD_RUN_COLUMN(v_peak);
    TD_RUN_COLUMN(tau_r);
    TD_RUN_COLUMN(launch_velocity);
    TD_RUN_COLUMN(e0);
    TD_RUN_COLUMN(e_max);
    TD_RUN_COLUMN(wall_time_s);
#undef TD_RUN_COLUMN
    runs.write("collisions_pp", icol([](const SweepRunRow& r) { return r.record.collisions_pp; }));
    runs.write("collisions_pw", icol([](const SweepRunRow& r) { return r.record.collisions_pw; }));
    runs.write("steps_taken", icol([](const SweepRunRow& r) { return r.record.steps_taken; }));
    runs.write("steps_plain", icol([](const SweepRunRow& r) { return r.record.steps_plain; }));
    runs.write("contact_steps", icol([](const SweepRunRow& r) { return r.record.contact_steps; }));

    io::Group pts = f.create_group("points");
    auto pcol = [&](auto get) {
      std::vector<double> v;
      for (const auto& p : res.points) v.push_back(get(p));
      return v;
    };
    auto picol = [&](auto get) {
      std::vector<std::int64_t> v;
      for (const auto& p : res.points) v.push_back(static_cast<std::int64_t>(get(p)));
      return v;
    };
    pts.write("point", picol([](const SweepPointRow& p) { return p.point; }));
    pts.write("set", picol([](const SweepPointRow& p) { return p.set; }));
    pts.write("n_members", picol([](const SweepPointRow& p) { return p.n_members; }));
    pts.write("n_at_rest", picol([](const SweepPointRow& p) { return p.n_at_rest; }));
    for (std::size_t k = 0; k < res.keys.size(); ++k)
      if (res.keys[k] != kNKey)
        pts.write(res.keys[k], pcol([&](const SweepPointRow& p) { return as_number(p.swept[k]); }));
#define TD_POINT_COLUMN(name) pts.write(#name, pcol([](const SweepPointRow& p) { return p.name; }))
    TD_POINT_COLUMN(n_particles);
    TD_POINT_COLUMN(restitution);
    TD_POINT_COLUMN(amplitude_over_d);
    TD_POINT_COLUMN(frequency);
    TD_POINT_COLUMN(diameter);
    TD_POINT_COLUMN(gravity);
    TD_POINT_COLUMN(threshold);
    TD_POINT_COLUMN(v_peak);
    TD_POINT_COLUMN(tau_r_mean);
    TD_POINT_COLUMN(tau_r_std);
    TD_POINT_COLUMN(tau_r_sem);
    TD_POINT_COLUMN(launch_velocity_mean);
    TD_POINT_COLUMN(launch_velocity_std);
    TD_POINT_COLUMN(e_max_over_e0_mean);
    TD_POINT_COLUMN(theory_alpha);
    TD_POINT_COLUMN(theory_gamma);
    TD_POINT_COLUMN(theory_tau_r);
    TD_POINT_COLUMN(theory_tau_r_printed);
    TD_POINT_COLUMN(theory_alpha_launch);
    TD_POINT_COLUMN(theory_gamma_launch);
    TD_POINT_COLUMN(theory_tau_r_launch);
#undef TD_POINT_COLUMN

    if (!res.fits.sets.empty()) {
      io::Group fits = f.create_group("fits");
      const auto& s = res.fits.sets;
      auto fcol = [&](auto get) {
        std::vector<double> v;
        for (const auto& r : s) v.push_back(get(r));
        return v;
      };
      std::vector<std::int64_t> set, npts, conv;
      std::vector<std::string> labels;
      for (const auto& r : s) {
        set.push_back(static_cast<std::int64_t>(r.set));
        npts.push_back(r.n_points);
        conv.push_back(r.converged);
        labels.push_back(r.label);
      }
      fits.write("set", set);
      fits.write("n_points", npts);
      fits.write("converged", conv);
      fits.write("label", labels);
#define TD_FIT_COLUMN(name) fits.write(#name, fcol([](const SweepFitRow& r) { return r.name; }))
      TD_FIT_COLUMN(restitution);
      TD_FIT_COLUMN(amplitude_over_d);
      TD_FIT_COLUMN(alpha);
      TD_FIT_COLUMN(alpha_err);
      TD_FIT_COLUMN(beta);
      TD_FIT_COLUMN(beta_err);
      TD_FIT_COLUMN(gamma);
      TD_FIT_COLUMN(gamma_err);
      TD_FIT_COLUMN(reduced_chi2);
      TD_FIT_COLUMN(gamma_theory);
      TD_FIT_COLUMN(beta_gamma_theory);
      TD_FIT_COLUMN(beta_gamma_theory_err);
      TD_FIT_COLUMN(gamma_launch);
      TD_FIT_COLUMN(beta_gamma_launch);
      TD_FIT_COLUMN(beta_gamma_launch_err);
#undef TD_FIT_COLUMN
      fits.attr("beta_gamma_theory_mean", res.fits.beta_gamma_theory_mean);
      fits.attr("beta_gamma_theory_sem", res.fits.beta_gamma_theory_sem);
      fits.attr("beta_gamma_launch_mean", res.fits.beta_gamma_launch_mean);
      fits.attr("beta_gamma_launch_sem", res.fits.beta_gamma_launch_sem);
      fits.attr("beta_mean", res.fits.beta_mean);
      fits.attr("beta_sem", res.fits.beta_sem);
      fits.attr("beta_joint", res.fits.beta_joint);
      fits.attr("beta_joint_err", res.fits.beta_joint_err);
      fits.attr("paper_beta", 0.84);
      fits.attr("paper_beta_err", 0.01);
      fits.attr("n_sets", static_cast<std::int64_t>(s.size()));
    }
  }
  std::filesystem::rename(part, file);

  std::ofstream csv(folder / "results.csv");
  csv << "point,set";
  for (const auto& k : res.keys)
    if (k != kNKey) csv << "," << k;
  csv << ",n_particles,restitution,amplitude_over_d,n_members,n_at_rest,tau_r_mean,tau_r_std,"
         "tau_r_sem,launch_velocity_mean,v_peak,e_max_over_e0_mean,theory_tau_r,"
         "theory_tau_r_printed,theory_tau_r_launch\n";
  for (const auto& p : res.points) {
    csv << p.point << "," << p.set;
    for (std::size_t k = 0; k < res.keys.size(); ++k)
      if (res.keys[k] != kNKey) csv << "," << csv_number(as_number(p.swept[k]));
    for (double x : {p.n_particles, p.restitution, p.amplitude_over_d}) csv << "," << csv_number(x);
    csv << "," << p.n_members << "," << p.n_at_rest;
    for (double x :
         {p.tau_r_mean, p.tau_r_std, p.tau_r_sem, p.launch_velocity_mean, p.v_peak,
          p.e_max_over_e0_mean, p.theory_tau_r, p.theory_tau_r_printed, p.theory_tau_r_launch})
      csv << "," << csv_number(x);
    csv << "\n";
  }
  std::ofstream rcsv(folder / "runs.csv");
  rcsv << "point,member,status,n_particles,restitution,amplitude_over_d,tau_r,launch_velocity,"
          "v_peak,e_max_over_e0,collisions_pp,collisions_pw,steps_taken,steps_plain,wall_time_s,"
          "file,message\n";
  for (const auto& r : res.runs) {
    const auto& x = r.record;
    rcsv << r.point << "," << r.member << "," << x.status << "," << x.n_particles << ","
         << csv_number(x.restitution) << "," << csv_number(x.amplitude_over_d) << ","
         << csv_number(x.tau_r) << "," << csv_number(x.launch_velocity) << ","
         << csv_number(x.v_peak) << "," << csv_number(x.e0 > 0 ? x.e_max / x.e0 : std::nan(""))
         << "," << x.collisions_pp << "," << x.collisions_pw << "," << x.steps_taken << ","
         << x.steps_plain << "," << csv_number(x.wall_time_s) << "," << r.file.string() << ",\""
         << x.message << "\"\n";
  }
}

}  // namespace

SweepResult run_sweep(const core::Case& c, const SweepOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const core::SweepSpec& spec = c.sweep();
  SweepResult res;
  res.folder = sweep_folder(c);
  for (const auto& a : spec.axes) res.keys.push_back(a.key);
  std::filesystem::create_directories(res.folder / "runs");

  // The tasks: every point of the product (first axis slowest) times every ensemble member. Each
  // run's case is validated before anything runs, so a bad value stops the sweep up front.
  const std::size_t n_points = spec.point_count();
  const std::size_t members = static_cast<std::size_t>(spec.ensemble);
  std::vector<core::Case> cases;
  std::set<std::string> warnings;
  const core::Case base = c.without_sweep();
  for (std::size_t p = 0; p < n_points; ++p) {
    std::vector<core::Value> swept;
    core::Case point = base;
    std::size_t rem = p;
    std::vector<std::size_t> idx(spec.axes.size());
    for (std::size_t k = spec.axes.size(); k-- > 0;) {
      idx[k] = rem % spec.axes[k].values.size();
      rem /= spec.axes[k].values.size();
    }
    for (std::size_t k = 0; k < spec.axes.size(); ++k) {
      swept.push_back(spec.axes[k].values[idx[k]]);
      point = point.with(spec.axes[k].key, swept.back());
    }
    for (std::size_t m = 0; m < members; ++m) {
      core::Case run = point;
      if (members > 1)
        run = run.with("tap.amplitude_relative_shift",
                       point.real("tap.amplitude_relative_shift") +
                           static_cast<double>(m) * spec.perturbation);
      // Multi-column scenes (issue #4): each member is also its own random packing.
      if (members > 1 && run.string("scene.type") != "column1d")
        run = run.with("packing.seed", run.integer("packing.seed") + static_cast<std::int64_t>(m));
      // Validates the combination (e.g. the stability limit) before anything runs.
      for (const auto& w : validate_case(run)) warnings.insert(w);
      SweepRunRow row;
      row.point = p;
      row.member = m;
      row.swept = swept;
      row.file = std::filesystem::path("runs") / fmt::format("p{:04d}_m{:02d}.h5", p, m);
      res.runs.push_back(row);
      cases.push_back(run);
    }
  }

  for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());

  int jobs = options.jobs > 0 ? options.jobs : static_cast<int>(spec.jobs);
  if (jobs <= 0) jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::min<int>(jobs, static_cast<int>(res.runs.size()));

  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> finished{0};
  std::mutex print;
  auto worker = [&] {
    for (std::size_t i = next++; i < res.runs.size(); i = next++) {
      SweepRunRow& row = res.runs[i];
      const auto file = res.folder / row.file;
      const std::string text = cases[i].to_toml();
      bool done = false;
      if (!options.force && std::filesystem::exists(file)) {
        try {
          if (read_case_text(file) == text) {
            row.record = read_run_record(file);
            row.reused = true;
            done = true;
          }
        } catch (const std::exception&) {
          // An unreadable or foreign file: run the point again.
        }
      }
      if (!done) {
        try {
          row.record = run_case(cases[i], {file, nullptr});
        } catch (const std::exception& e) {
          row.record = RunRecord{};
          row.record.status = "failed";
          row.record.message = e.what();
          row.record.tau_r = std::nan("");
        }
      }
      const std::size_t k = ++finished;
      if (!options.quiet || row.record.status == "failed") {
        std::lock_guard<std::mutex> lock(print);
        std::string where;
        for (std::size_t a = 0; a < res.keys.size(); ++a) {
          if (!where.empty()) where += ' ';
          where += short_name(res.keys[a]);
          where += '=';
          where += value_text(row.swept[a]);
        }
        if (members > 1) where += fmt::format(" m={}", row.member);
        if (row.record.status == "failed")
          std::fprintf(stderr, "[%zu/%zu] %s FAILED: %s\n", k, res.runs.size(), where.c_str(),
                       row.record.message.c_str());
        else
          std::fprintf(stderr, "[%zu/%zu] %s tau_r = %.5g s%s\n", k, res.runs.size(), where.c_str(),
                       row.record.tau_r, row.reused ? " (done before)" : "");
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  for (const auto& r : res.runs) {
    if (r.record.status == "failed")
      ++res.failed;
    else if (r.reused)
      ++res.reused;
    else
      ++res.ran;
  }
  res.points = aggregate_points(res.keys, res.runs);
  res.fits = fit_points(res.keys, res.points);
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_results(res.folder, c, res);
  return res;
}

}  // namespace tapdecay::app
