#include "tapdecay/app/sweep.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>

#include "tapdecay/app/checkpoint.hpp"
#include "tapdecay/app/limits.hpp"
#include "tapdecay/app/shard.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/io/files.hpp"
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

namespace {

double mean(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}
// The sample standard deviation (0 for one value, NaN for none).
double stdev(const std::vector<double>& v) {
  if (v.size() < 2) return v.empty() ? std::nan("") : 0.0;
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

// The ensemble statistics of a point from its members' records; returns the first record of a
// member that did not fail (null if every member failed).
const RunRecord* add_member_statistics(SweepPointRow& pt,
                                       const std::vector<const SweepRunRow*>& rows) {
  const RunRecord* first = nullptr;
  std::vector<double> taus, launches, emax;
  for (const auto* r : rows) {
    ++pt.n_members;
    if (r->record.status == "failed") continue;
    if (!first) first = &r->record;
    if (r->record.status == "at_rest") {
      ++pt.n_at_rest;
      taus.push_back(r->record.tau_r);
    }
    launches.push_back(r->record.launch_velocity);
    emax.push_back(r->record.e_max / r->record.e0);
  }
  pt.tau_r_mean = mean(taus);
  pt.tau_r_std = stdev(taus);
  pt.tau_r_sem = taus.empty() ? std::nan("") : pt.tau_r_std / std::sqrt(double(taus.size()));
  pt.launch_velocity_mean = mean(launches);
  pt.launch_velocity_std = stdev(launches);
  pt.e_max_over_e0_mean = mean(emax);
  return first;
}

// The point's parameters from a member's record (`any`: the last member that did not fail), and
// the theory at the unperturbed amplitude A = (A/d) d (Eq. 5, 7, 12, 15), fed the peak speed of the
// runs' waveform (their v_peak, theory::tap_of), scaled from the first member's amplitude to A:
// v_peak is proportional to A for every waveform (exactly v_peak when the first member is
// unperturbed, as in every sweep).
void add_parameters_and_theory(SweepPointRow& pt, const RunRecord& any, const RunRecord& first) {
  pt.n_particles = static_cast<double>(any.n_particles);
  pt.restitution = any.restitution;
  pt.amplitude_over_d = any.amplitude_over_d;
  pt.frequency = any.frequency;
  pt.diameter = any.diameter;
  pt.gravity = any.gravity;
  pt.threshold = any.threshold;
  pt.v_peak = any.v_peak;
  const double a0 = pt.amplitude_over_d * pt.diameter;
  const theory::Tap tap{first.v_peak * (a0 / first.amplitude), pt.gravity};
  if (!(pt.restitution < 1.0)) return;
  const auto th = theory::rest_time_predictions(static_cast<int>(pt.n_particles), pt.restitution,
                                                tap, pt.threshold, pt.launch_velocity_mean);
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

// Every member failed: the point is placed by its swept values where they name these columns.
void place_by_swept_values(SweepPointRow& pt, const std::vector<std::string>& keys) {
  pt.n_particles = pt.restitution = pt.amplitude_over_d = std::nan("");
  for (std::size_t k = 0; k < keys.size(); ++k) {
    if (keys[k] == kNKey) pt.n_particles = as_number(pt.swept[k]);
    if (keys[k] == "contact.restitution") pt.restitution = as_number(pt.swept[k]);
    if (keys[k] == "tap.amplitude_over_d") pt.amplitude_over_d = as_number(pt.swept[k]);
  }
}

}  // namespace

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
    const RunRecord* first = add_member_statistics(pt, rows);
    const RunRecord* any = nullptr;
    for (const auto* r : rows)
      if (r->record.status != "failed") any = &r->record;
    if (any)
      add_parameters_and_theory(pt, *any, *first);
    else
      place_by_swept_values(pt, keys);
    points.push_back(pt);
  }
  return points;
}

namespace {

std::string set_label(const std::vector<std::string>& keys, const SweepPointRow& p) {
  std::string label;
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (keys[k] != kNKey) {
      if (!label.empty()) label += ", ";
      label += short_name(keys[k]);
      label += '=';
      label += value_text(p.swept[k]);
    }
  if (label.empty()) label = fmt::format("eps={:g}, A/d={:g}", p.restitution, p.amplitude_over_d);
  return label;
}

// The set's points with a mean tau_r, each weighted by its standard error with a relative floor.
theory::RestTimeSet fit_data(const std::vector<const SweepPointRow*>& rows) {
  theory::RestTimeSet data;
  for (const auto* p : rows) {
    if (!std::isfinite(p->tau_r_mean)) continue;
    data.n.push_back(p->n_particles);
    data.tau.push_back(p->tau_r_mean);
    const double sem = std::isfinite(p->tau_r_sem) ? p->tau_r_sem : 0.0;
    data.sigma.push_back(std::hypot(sem, kRelativeFloor * p->tau_r_mean));
  }
  return data;
}

// Eq. 5 with gamma held (alpha, beta free), as the paper's model fixes it.
void fixed_gamma_fit(const theory::RestTimeSet& data, double gamma, double& beta,
                     double& beta_err) {
  beta = beta_err = std::nan("");
  if (!(std::isfinite(gamma) && data.n.size() >= 3)) return;
  try {
    const auto r = theory::fit_rest_time_fixed_gamma(data.n, data.tau, data.sigma, gamma);
    if (r.converged) {
      beta = r.params[1];
      beta_err = r.std_errors[1];
    }
  } catch (const std::exception&) {
  }
}

// One data set's row: its label, the free Eq. 5 fit and the fits with gamma held. Returns whether
// the free fit ran (the set then joins the shared-beta fit).
bool fit_set(const std::vector<std::string>& keys, const std::vector<const SweepPointRow*>& rows,
             const theory::RestTimeSet& data, SweepFitRow& f) {
  f.label = set_label(keys, *rows.front());
  f.restitution = rows.front()->restitution;
  f.amplitude_over_d = rows.front()->amplitude_over_d;
  f.n_points = static_cast<std::int64_t>(data.n.size());
  f.alpha = f.beta = f.gamma = f.alpha_err = f.beta_err = f.gamma_err = f.reduced_chi2 =
      std::nan("");
  f.gamma_theory = rows.front()->theory_gamma;
  // With the launch speed measured per point, gamma_launch varies slightly with N; the set uses
  // the mean over its points.
  std::vector<double> launch;
  for (const auto* p : rows)
    if (std::isfinite(p->theory_gamma_launch) && p->theory_gamma_launch > 0)
      launch.push_back(p->theory_gamma_launch);
  f.gamma_launch = launch.empty() ? std::nan("")
                                  : std::accumulate(launch.begin(), launch.end(), 0.0) /
                                        static_cast<double>(launch.size());
  fixed_gamma_fit(data, f.gamma_theory, f.beta_gamma_theory, f.beta_gamma_theory_err);
  fixed_gamma_fit(data, f.gamma_launch, f.beta_gamma_launch, f.beta_gamma_launch_err);
  if (data.n.size() < 4) return false;
  try {
    const auto r = theory::fit_rest_time(data.n, data.tau, data.sigma);
    f.alpha = r.params[0], f.beta = r.params[1], f.gamma = r.params[2];
    f.alpha_err = r.std_errors[0], f.beta_err = r.std_errors[1], f.gamma_err = r.std_errors[2];
    f.reduced_chi2 = r.reduced_chi2;
    f.converged = r.converged;
    return true;
  } catch (const std::exception&) {
    f.converged = false;
    return false;
  }
}

// The mean of a column over the sets where it is finite, and its standard error.
void mean_of_column(const SweepFits& fits, double SweepFitRow::*col, double& mean, double& sem) {
  std::vector<double> v;
  for (const auto& f : fits.sets)
    if (std::isfinite(f.*col)) v.push_back(f.*col);
  mean = sem = std::nan("");
  if (v.empty()) return;
  const auto m = theory::mean_of(v);
  mean = m.mean;
  sem = m.sem;
}

// Over the sets: the mean beta of the converged fits (the paper's method) and one shared beta.
void combine_sets(SweepFits& fits, const std::vector<theory::RestTimeSet>& joint) {
  mean_of_column(fits, &SweepFitRow::beta_gamma_theory, fits.beta_gamma_theory_mean,
                 fits.beta_gamma_theory_sem);
  mean_of_column(fits, &SweepFitRow::beta_gamma_launch, fits.beta_gamma_launch_mean,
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
  if (joint.empty()) return;
  try {
    const auto j = theory::fit_rest_time_shared_beta(joint);
    fits.beta_joint = j.beta;
    fits.beta_joint_err = j.beta_err;
  } catch (const std::exception&) {
  }
}

}  // namespace

SweepFits fit_points(const std::vector<std::string>& keys,
                     const std::vector<SweepPointRow>& points) {
  SweepFits fits;
  if (std::find(keys.begin(), keys.end(), kNKey) == keys.end()) return fits;
  std::map<std::int64_t, std::vector<const SweepPointRow*>> sets;
  for (const auto& p : points) sets[p.set].push_back(&p);
  std::vector<theory::RestTimeSet> joint;
  for (const auto& [set, rows] : sets) {
    SweepFitRow f;
    f.set = set;
    const theory::RestTimeSet data = fit_data(rows);
    if (fit_set(keys, rows, data, f)) joint.push_back(data);
    fits.sets.push_back(f);
  }
  combine_sets(fits, joint);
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

using io::attrs, io::column, io::csv;
using P = SweepPointRow;
using PF = io::Field<SweepPointRow>;
using FR = SweepFitRow;
using FF = io::Field<SweepFitRow>;
constexpr unsigned table_csv = column | csv;

const std::array kPointFields{
    PF{"n_particles", &P::n_particles, table_csv, "", "N"},
    PF{"restitution", &P::restitution, table_csv, "", "eps"},
    PF{"amplitude_over_d", &P::amplitude_over_d, table_csv, "", "A/d"},
    PF{"n_members", &P::n_members, table_csv, "", "ensemble members"},
    PF{"n_at_rest", &P::n_at_rest, table_csv, "", "members at rest"},
    PF{"tau_r_mean", &P::tau_r_mean, table_csv, "s", "mean tau_r of the members at rest"},
    PF{"tau_r_std", &P::tau_r_std, table_csv, "s", "their standard deviation"},
    PF{"tau_r_sem", &P::tau_r_sem, table_csv, "s", "the standard error of the mean"},
    PF{"launch_velocity_mean", &P::launch_velocity_mean, table_csv, "m/s", "mean launch speed"},
    PF{"v_peak", &P::v_peak, table_csv, "m/s", "peak base speed"},
    PF{"e_max_over_e0_mean", &P::e_max_over_e0_mean, table_csv, "", "mean E_max/E0"},
    PF{"theory_tau_r", &P::theory_tau_r, table_csv, "s", "Eq. 5 at v_peak"},
    PF{"theory_tau_r_printed", &P::theory_tau_r_printed, table_csv, "s", "as printed"},
    PF{"theory_tau_r_launch", &P::theory_tau_r_launch, table_csv, "s",
       "with the mean launch speed"},
    PF{"frequency", &P::frequency, column, "Hz", "f"},
    PF{"diameter", &P::diameter, column, "m", "d"},
    PF{"gravity", &P::gravity, column, "m/s^2", "g"},
    PF{"threshold", &P::threshold, column, "", "E_r/E0"},
    PF{"launch_velocity_std", &P::launch_velocity_std, column, "m/s", "spread of the launch"},
    PF{"theory_alpha", &P::theory_alpha, column, "s", "Eq. 12's alpha at v_peak"},
    PF{"theory_gamma", &P::theory_gamma, column, "s", "Eq. 7's gamma at v_peak"},
    PF{"theory_alpha_launch", &P::theory_alpha_launch, column, "s", "alpha with the launch speed"},
    PF{"theory_gamma_launch", &P::theory_gamma_launch, column, "s", "gamma with the launch speed"},
};

const std::array kFitFields{
    FF{"set", &FR::set, column, "", "data set: the points sharing every swept value but N"},
    FF{"n_points", &FR::n_points, column, "", "points in the fit"},
    FF{"converged", &FR::converged, column, "", "1: the Eq. 5 fit converged"},
    FF{"label", &FR::label, column, "", "the set's swept values"},
    FF{"restitution", &FR::restitution, column, "", "eps"},
    FF{"amplitude_over_d", &FR::amplitude_over_d, column, "", "A/d"},
    FF{"alpha", &FR::alpha, column, "s", "Eq. 5's alpha"},
    FF{"alpha_err", &FR::alpha_err, column, "s", "its standard error"},
    FF{"beta", &FR::beta, column, "", "Eq. 5's beta"},
    FF{"beta_err", &FR::beta_err, column, "", "its standard error"},
    FF{"gamma", &FR::gamma, column, "s", "Eq. 5's gamma"},
    FF{"gamma_err", &FR::gamma_err, column, "s", "its standard error"},
    FF{"reduced_chi2", &FR::reduced_chi2, column, "", "chi^2 per degree of freedom"},
    FF{"gamma_theory", &FR::gamma_theory, column, "s", "gamma held at Eq. 7 (v_peak)"},
    FF{"beta_gamma_theory", &FR::beta_gamma_theory, column, "", "beta with that gamma"},
    FF{"beta_gamma_theory_err", &FR::beta_gamma_theory_err, column, "", "its standard error"},
    FF{"gamma_launch", &FR::gamma_launch, column, "s", "gamma held at 2 v_launch/g"},
    FF{"beta_gamma_launch", &FR::beta_gamma_launch, column, "", "beta with that gamma"},
    FF{"beta_gamma_launch_err", &FR::beta_gamma_launch_err, column, "", "its standard error"},
};

template <class Row>
std::vector<const Row*> pointers(const std::vector<Row>& rows) {
  std::vector<const Row*> out;
  for (const auto& r : rows) out.push_back(&r);
  return out;
}

// /runs: the row's place in the sweep, its swept values, then the run record's table columns.
void write_runs(io::File& f, const SweepResult& res) {
  io::Group runs = f.create_group("runs");
  std::vector<std::int64_t> point, member;
  std::vector<std::string> files;
  std::vector<const RunRecord*> records;
  for (const auto& r : res.runs) {
    point.push_back(static_cast<std::int64_t>(r.point));
    member.push_back(static_cast<std::int64_t>(r.member));
    files.push_back(r.file.string());
    records.push_back(&r.record);
  }
  runs.write("point", point);
  runs.write("member", member);
  runs.write("file", files);
  for (std::size_t k = 0; k < res.keys.size(); ++k) {
    std::vector<double> v;
    for (const auto& r : res.runs) v.push_back(as_number(r.swept[k]));
    runs.write(res.keys[k], v);
  }
  io::write_columns(runs, records, run_record_fields());
}

void write_points(io::File& f, const SweepResult& res) {
  io::Group pts = f.create_group("points");
  std::vector<std::int64_t> point, set;
  for (const auto& p : res.points) point.push_back(p.point), set.push_back(p.set);
  pts.write("point", point);
  pts.write("set", set);
  for (std::size_t k = 0; k < res.keys.size(); ++k)
    if (res.keys[k] != kNKey) {
      std::vector<double> v;
      for (const auto& p : res.points) v.push_back(as_number(p.swept[k]));
      pts.write(res.keys[k], v);
    }
  io::write_columns(pts, pointers(res.points), sweep_point_fields());
}

void write_fits(io::File& f, const SweepFits& fits) {
  io::Group g = f.create_group("fits");
  io::write_columns(g, pointers(fits.sets), sweep_fit_fields());
  for (auto [name, v] : {std::pair{"beta_gamma_theory_mean", fits.beta_gamma_theory_mean},
                         {"beta_gamma_theory_sem", fits.beta_gamma_theory_sem},
                         {"beta_gamma_launch_mean", fits.beta_gamma_launch_mean},
                         {"beta_gamma_launch_sem", fits.beta_gamma_launch_sem},
                         {"beta_mean", fits.beta_mean},
                         {"beta_sem", fits.beta_sem},
                         {"beta_joint", fits.beta_joint},
                         {"beta_joint_err", fits.beta_joint_err},
                         {"paper_beta", 0.84},
                         {"paper_beta_err", 0.01}})
    g.attr(name, v);
  g.attr("n_sets", static_cast<std::int64_t>(fits.sets.size()));
}

// results.csv (one line per point) and runs.csv (one per run), each written atomically.
void write_csv(const std::filesystem::path& folder, const SweepResult& res) {
  std::ostringstream out;
  out << "point,set";
  for (const auto& k : res.keys)
    if (k != kNKey) out << "," << k;
  out << "," << io::csv_header(sweep_point_fields()) << "\n";
  for (const auto& p : res.points) {
    out << p.point << "," << p.set;
    for (std::size_t k = 0; k < res.keys.size(); ++k)
      if (res.keys[k] != kNKey) out << "," << csv_number(as_number(p.swept[k]));
    out << "," << io::csv_line(p, sweep_point_fields()) << "\n";
  }
  io::write_text_atomically(folder / "results.csv", out.str());
  std::ostringstream runs;
  runs << "point,member," << io::csv_header(run_record_fields()) << ",file\n";
  for (const auto& r : res.runs)
    runs << r.point << "," << r.member << "," << io::csv_line(r.record, run_record_fields()) << ","
         << r.file.string() << "\n";
  io::write_text_atomically(folder / "runs.csv", runs.str());
}

void write_results(const std::filesystem::path& folder, const core::Case& c,
                   const SweepResult& res) {
  io::write_atomically(folder / "results.h5", [&](io::File& f) {
    f.attr("case", c.to_toml());
    std::string keys;
    for (const auto& k : res.keys) keys += (keys.empty() ? "" : ",") + k;
    f.attr("swept_keys", keys);
    f.attr("tapdecay_version", std::string(kVersion));
    write_runs(f, res);
    write_points(f, res);
    if (!res.fits.sets.empty()) write_fits(f, res.fits);
  });
  write_csv(folder, res);
}

}  // namespace

std::span<const io::Field<SweepPointRow>> sweep_point_fields() {
  return kPointFields;
}
std::span<const io::Field<SweepFitRow>> sweep_fit_fields() {
  return kFitFields;
}

namespace {

// The point's value of each axis (first axis slowest).
std::vector<core::Value> point_values(const core::SweepSpec& spec, std::size_t p) {
  std::vector<std::size_t> idx(spec.axes.size());
  for (std::size_t k = spec.axes.size(); k-- > 0;) {
    idx[k] = p % spec.axes[k].values.size();
    p /= spec.axes[k].values.size();
  }
  std::vector<core::Value> swept;
  for (std::size_t k = 0; k < spec.axes.size(); ++k) swept.push_back(spec.axes[k].values[idx[k]]);
  return swept;
}

}  // namespace

SweepPlan plan_sweep(const core::Case& c) {
  const core::SweepSpec& spec = c.sweep();
  const std::size_t members = static_cast<std::size_t>(spec.ensemble);
  SweepPlan plan;
  for (const auto& a : spec.axes) plan.keys.push_back(a.key);
  const core::Case base = c.without_sweep();
  for (std::size_t p = 0; p < spec.point_count(); ++p) {
    const std::vector<core::Value> swept = point_values(spec, p);
    core::Case point = base;
    for (std::size_t k = 0; k < spec.axes.size(); ++k)
      point = point.with(spec.axes[k].key, swept[k]);
    for (std::size_t m = 0; m < members; ++m) {
      core::Case run = point;
      if (members > 1)
        run = run.with("tap.amplitude_relative_shift",
                       point.real("tap.amplitude_relative_shift") +
                           static_cast<double>(m) * spec.perturbation);
      // Multi-column scenes: each member is also its own random packing.
      if (members > 1 && run.string("scene.type") != "column1d")
        run = run.with("packing.seed", run.integer("packing.seed") + static_cast<std::int64_t>(m));
      plan.cases.push_back(std::move(run));
      SweepRunRow row;
      row.point = p;
      row.member = m;
      row.swept = swept;
      row.file = std::filesystem::path("runs") / fmt::format("p{:04d}_m{:02d}.h5", p, m);
      plan.rows.push_back(std::move(row));
    }
  }
  return plan;
}

std::string sweep_hash(const core::Case& c) {
  const core::SweepSpec& spec = c.sweep();
  std::string text = "case_hash = " + case_hash(c) + "\n";
  for (const auto& a : spec.axes) {
    text += a.key + " = [";
    for (const auto& v : a.values) text += core::format_value(v) + ", ";
    text += "]\n";
  }
  text += fmt::format("ensemble = {}\nperturbation = {:.17g}\n", spec.ensemble, spec.perturbation);
  return io::fnv1a64_hex(text);
}

std::optional<RunRecord> reusable_record(const std::filesystem::path& file,
                                         const std::string& hash) {
  if (!std::filesystem::exists(file)) return std::nullopt;
  try {
    if (read_case_hash(file) != hash) return std::nullopt;
    RunRecord r = read_run_record(file);
    // A guard stopped it (RunStopped): failed, as when it ran.
    if (!r.message.empty()) r.status = "failed";
    return r;
  } catch (const std::exception&) {
    return std::nullopt;  // an unreadable file: not a run of this case
  }
}

namespace {

// The tasks: every run of the plan, each prepared (validated, its scene built) before anything
// runs, so that a bad value stops the sweep up front.
std::vector<PreparedRun> plan_runs(const core::Case& c, SweepResult& res) {
  SweepPlan plan = plan_sweep(c);
  std::vector<PreparedRun> prepared;
  std::set<std::string> warnings;
  for (const auto& run : plan.cases) {
    prepared.push_back(prepare(run));
    for (const auto& w : prepared.back().warnings) warnings.insert(w);
  }
  res.runs = std::move(plan.rows);
  for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return prepared;
}

// A complete run file of the same case (its case_hash, wherever the folder now lives) is read back
// instead of running the point again (unless forced); a failing run, its file's write included, is
// recorded as failed, with its message, and does not stop the others. A run a guard stopped
// (RunStopped) is failed with its file's record, as it reads back.
void run_or_reuse(SweepRunRow& row, const PreparedRun& run, const std::filesystem::path& file,
                  bool force, double checkpoint_every = 0.0) {
  if (!force) {
    if (auto done = reusable_record(file, case_hash(run.c))) {
      row.record = std::move(*done);
      row.reused = true;
      return;
    }
  }
  try {
    // A point killed while it ran resumes from its checkpoint (app/checkpoint.hpp).
    const auto from =
        force ? std::nullopt
              : matching_checkpoint(checkpoint_path(file), run.c.without_sweep().to_toml());
    RunOptions o{file, nullptr};
    o.checkpoint_every =
        checkpoint_every > 0 ? checkpoint_every : (from ? from->checkpoint_every : 0);
    o.resume = from ? &*from : nullptr;
    row.record = run_case(run, o);
    std::error_code ec;  // a checkpoint of another case is of no use once the point is done
    std::filesystem::remove(checkpoint_path(file), ec);
  } catch (const RunStopped& e) {
    row.record = e.record;
    row.record.status = "failed";
  } catch (const std::exception& e) {
    row.record = RunRecord{};
    row.record.status = "failed";
    row.record.message = e.what();
    row.record.tau_r = std::nan("");
  }
}

void report_run(const SweepResult& res, const SweepRunRow& row, std::size_t k, std::size_t total,
                bool members) {
  std::string where;
  for (std::size_t a = 0; a < res.keys.size(); ++a) {
    if (!where.empty()) where += ' ';
    where += short_name(res.keys[a]);
    where += '=';
    where += value_text(row.swept[a]);
  }
  if (members) where += fmt::format(" m={}", row.member);
  if (row.record.status == "failed")
    std::fprintf(stderr, "[%zu/%zu] %s FAILED: %s\n", k, total, where.c_str(),
                 row.record.message.c_str());
  else
    std::fprintf(stderr, "[%zu/%zu] %s tau_r = %.5g s%s\n", k, total, where.c_str(),
                 row.record.tau_r, row.reused ? " (done before)" : "");
}

// The part files of dead writers among these names (a shard's own run files, checkpoints and
// manifest): the other shards in the folder may be writing from other machines, where their pid
// means nothing here.
void remove_stale_parts_of(const std::filesystem::path& folder,
                           const std::set<std::string>& targets) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
    if (!io::is_part_file(e.path())) continue;
    std::string stem = e.path().filename().string();  // TARGET.<pid>-<n>.part
    stem.resize(stem.size() - std::string_view(".part").size());
    const auto dot = stem.rfind('.');
    const long pid = io::part_writer(e.path());
    if (dot == std::string::npos || !targets.contains(stem.substr(0, dot)) || pid == ::getpid() ||
        io::process_alive(pid))
      continue;
    std::filesystem::remove(e.path(), ec);
  }
}

// Runs res.runs[i] for each i of `todo` on `jobs` threads.
void run_pool(SweepResult& res, const std::vector<PreparedRun>& prepared,
              const std::vector<std::size_t>& todo, const SweepOptions& options, int jobs,
              bool members) {
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(todo.size())));
  std::atomic<std::size_t> next{0}, finished{0};
  std::mutex print;
  auto worker = [&] {
    for (std::size_t t = next++; t < todo.size(); t = next++) {
      SweepRunRow& row = res.runs[todo[t]];
      run_or_reuse(row, prepared[todo[t]], res.folder / row.file, options.force,
                   options.checkpoint_every);
      const std::size_t k = ++finished;
      if (!options.quiet || row.record.status == "failed") {
        std::lock_guard<std::mutex> lock(print);
        report_run(res, row, k, todo.size(), members);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

}  // namespace

std::unique_ptr<io::FolderLock> lock_sweep_folder(const std::filesystem::path& folder, bool wait,
                                                  const ShardAssignment* shard) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) io::throw_write_error(folder, "cannot create the folder: " + ec.message());
  auto lock = std::make_unique<io::FolderLock>(
      folder, wait,
      [&](long pid) {
        const std::string who = pid > 0 ? "process " + std::to_string(pid) : "another process";
        std::fprintf(stderr, "waiting for %s, which is writing into %s\n", who.c_str(),
                     folder.c_str());
      },
      shard ? io::FolderLock::Mode::shared : io::FolderLock::Mode::exclusive);
  std::filesystem::create_directories(folder / "runs", ec);
  if (ec) io::throw_write_error(folder / "runs", "cannot create the folder: " + ec.message());
  if (!shard) {
    io::remove_stale_parts(folder);
    io::remove_stale_parts(folder / "runs");
    return lock;
  }
  std::set<std::string> mine{shard->manifest.filename().string()};
  for (const auto& f : shard->files) {
    mine.insert(f.filename().string());
    mine.insert(checkpoint_path(f).filename().string());
  }
  remove_stale_parts_of(folder, mine);
  remove_stale_parts_of(folder / "runs", mine);
  return lock;
}

void finish_sweep(const core::Case& c, SweepResult& res) {
  res.points = aggregate_points(res.keys, res.runs);
  res.fits = fit_points(res.keys, res.points);
  write_results(res.folder, c, res);
}

SweepResult run_sweep(const core::Case& c, const SweepOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const core::SweepSpec& spec = c.sweep();
  SweepResult res;
  res.folder = sweep_folder(c);
  for (const auto& a : spec.axes) res.keys.push_back(a.key);
  check_sweep_limits(c);  // limits.hpp: before the folder or any run exists
  const std::vector<PreparedRun> prepared = plan_runs(c, res);  // bad input: nothing written
  std::optional<ShardAssignment> shard;
  std::vector<std::size_t> todo(res.runs.size());
  std::iota(todo.begin(), todo.end(), std::size_t{0});
  if (options.shard.count > 0) {
    shard = assign_shard(c, prepared, res, options.shard);
    todo = shard->runs;
  }
  const std::unique_ptr<io::FolderLock> folder_lock =
      lock_sweep_folder(res.folder, options.wait, shard ? &*shard : nullptr);
  if (shard) write_shard_manifest(*shard, res);  // planned: a killed shard still names its runs

  int jobs = options.jobs > 0 ? options.jobs : static_cast<int>(spec.jobs);
  if (jobs <= 0) jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  run_pool(res, prepared, todo, options, jobs, spec.ensemble > 1);

  for (std::size_t i : todo) {
    const SweepRunRow& r = res.runs[i];
    if (r.record.status == "failed")
      ++res.failed;
    else if (r.reused)
      ++res.reused;
    else
      ++res.ran;
  }
  if (shard) {
    shard->complete = true;
    write_shard_manifest(*shard, res);
    std::vector<SweepRunRow> mine;
    for (std::size_t i : todo) mine.push_back(std::move(res.runs[i]));
    res.runs = std::move(mine);
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!shard) finish_sweep(c, res);
  return res;
}

}  // namespace tapdecay::app
