// tapdecay: the command-line interface.
//   tapdecay run CASE.toml [--set key=value ...]      one run: HDF5 file + summary
//     [--checkpoint-every S]                          checkpoints every S s of wall time
//   tapdecay run --resume CHECKPOINT [CASE.toml]      a killed run continued from its checkpoint
//   tapdecay sweep CASE.toml [--jobs N] [--force]     a sweep: run files + results table + fits
//     [--checkpoint-every S]                          points checkpoint; a rerun resumes them
//     [--shard I/N]                                   only shard I of N: run files + manifest
//   tapdecay merge DIR... [-o OUT]                    the shards' folders -> the sweep's tables
//   tapdecay theory [CASE.toml] [--n LIST] [--json]   the paper's predictions for a case
//   tapdecay fit TABLE.csv [--absolute-sigma]         Eq. 5 fitted to (n, tau, sigma) sets, JSON
//   tapdecay check CASE.toml                          validate and print the resolved case
//   tapdecay schema [--markdown | --output T | --python] every case key; or an output table's
//   fields tapdecay cg RUNFILE [-o OUT] [--set key=value]     coarse-grain a run's stored
//   trajectories
//   tapdecay export lammps CASE.toml OUTDIR [--set ...] the case as a LAMMPS deck (docs/lammps.md)
//   tapdecay import mercury CASE.toml PREFIX [-o RUNFILE]   a MercuryDPM run into a run file
//   tapdecay import lammps OUTDIR [-o RUNFILE]    an exported case's LAMMPS run (docs/lammps.md)
// Exit codes: 0 ok, 1 a run failed, 2 invalid input, 3 a run did not come to rest by max_time.
#include <CLI/CLI.hpp>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include <fmt/format.h>

#include "tapdecay/app/checkpoint.hpp"
#include "tapdecay/app/export_lammps.hpp"
#include "tapdecay/app/import.hpp"
#include "tapdecay/app/import_lammps.hpp"
#include "tapdecay/app/import_mercury.hpp"
#include "tapdecay/app/keys.hpp"
#include "tapdecay/app/limits.hpp"
#include "tapdecay/app/progress.hpp"
#include "tapdecay/app/run.hpp"
#include "tapdecay/app/shard.hpp"
#include "tapdecay/app/sweep.hpp"
#include "tapdecay/bridge/continuum.hpp"
#include "tapdecay/bridge/record.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/tap.hpp"
#include "tapdecay/io/files.hpp"
#include "tapdecay/io/hdf5.hpp"
#include "tapdecay/theory/commands.hpp"
#include "tapdecay/theory/theory.hpp"
#include "tapdecay/version.hpp"

namespace {

using namespace tapdecay;

core::Case load(const std::string& file, const std::vector<std::string>& sets) {
  if (file.empty()) return core::Case::from_string("", "", sets);
  return core::Case::from_file(file, sets);
}

// --checkpoint-every and --resume of `run` (app/checkpoint.hpp, docs/output.md).
struct CheckpointArgs {
  double every = 0.0;  // s of wall time; 0: none (a resumed run keeps its checkpoint's)
  std::string resume;  // a checkpoint file
};

void check_interval(double every) {
  if (!(every >= 0.0 && every <= 1e9))
    throw InputError({"--checkpoint-every = " + std::to_string(every) +
                      ": allowed [0, 1e9] seconds of wall time (0: no checkpoints)"});
}

// The case of a run: the file with its --set, or the resumed checkpoint's, which a case file
// given beside --resume must match.
core::Case run_case_of(const std::string& file, const std::vector<std::string>& sets,
                       const CheckpointArgs& ck, const std::optional<app::Checkpoint>& from) {
  if (!from) {
    if (file.empty()) throw InputError({"run: a case file is required (or --resume CHECKPOINT)"});
    return load(file, sets).without_sweep();
  }
  if (file.empty()) {
    if (!sets.empty())
      throw InputError(
          {"--set with --resume: the checkpoint's case is resumed as it was written "
           "(give the case file too, unchanged, or no --set)"});
    return core::Case::from_string(from->case_text, ck.resume);
  }
  core::Case c = load(file, sets).without_sweep();
  if (c.to_toml() != from->case_text)
    throw InputError({"--resume " + ck.resume + ": the checkpoint is of another case (case hash " +
                      from->case_hash + ") than " + file + " (case hash " +
                      io::fnv1a64_hex(c.to_toml()) + ")"});
  return c;
}

int cmd_run(const std::string& file, const std::vector<std::string>& sets, bool quiet,
            const CheckpointArgs& ck) {
  check_interval(ck.every);
  std::optional<app::Checkpoint> from;
  if (!ck.resume.empty()) from = app::read_checkpoint(ck.resume);
  if (!file.empty() && !load(file, sets).sweep().axes.empty())
    std::fprintf(stderr,
                 "note: %s has a [sweep.vary] section; `tapdecay run` ignores it "
                 "(use `tapdecay sweep`).\n",
                 file.c_str());
  const core::Case one = run_case_of(file, sets, ck, from);
  const app::PreparedRun prepared = app::prepare(one);  // parsed and built once
  for (const auto& w : prepared.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  app::ProgressPrinter progress;
  app::RunOptions opt;
  if (from)
    opt.file = std::filesystem::path(ck.resume).parent_path() / from->run_file;
  else if (one.boolean("output.write_file"))
    opt.file = app::run_file_path(one);
  opt.progress = quiet ? nullptr : &progress;
  opt.checkpoint_every = ck.every > 0 ? ck.every : (from ? from->checkpoint_every : 0.0);
  if (from) {
    opt.resume = &*from;
    opt.checkpoint = ck.resume;
    std::fprintf(stderr, "resuming %s from t = %.6g s (%s)\n", opt.file.c_str(), from->time,
                 ck.resume.c_str());
  }
  app::RunRecord r;
  std::string stopped;  // a guard's diagnostic: the file is written, the exit code is 1
  try {
    r = app::run_case(prepared, opt);
  } catch (const app::RunStopped& e) {
    r = e.record;
    stopped = e.what();
  }
  progress.done();
  if (!opt.file.empty()) {
    auto json = opt.file;
    json.replace_extension(".summary.json");
    app::write_summary_json(json, r);
  }
  std::printf("%s", app::format_summary(r).c_str());
  if (!opt.file.empty()) std::printf("wrote %s\n", opt.file.c_str());
  if (!stopped.empty()) {
    std::fprintf(stderr, "error: %s\n", stopped.c_str());
    return kExitRuntime;
  }
  return r.status == "at_rest" ? kExitOk : kExitNotAtRest;
}

int cmd_sweep(const std::string& file, const std::vector<std::string>& sets, int jobs, bool force,
              bool quiet, bool wait, double checkpoint_every, const std::string& shard) {
  check_interval(checkpoint_every);
  app::SweepOptions so{jobs, quiet, force, wait};
  if (!shard.empty()) so.shard = app::parse_shard(shard);  // before the case: nothing is read
  const core::Case c = load(file, sets);
  if (c.sweep().axes.empty())
    throw InputError({file + ": no [sweep.vary] section; nothing to sweep (see docs/cases.md)"});
  std::fprintf(stderr, "sweep %s%s: %zu points x %lld members -> %s\n", file.c_str(),
               shard.empty() ? "" : (", shard " + shard).c_str(), c.sweep().point_count(),
               static_cast<long long>(c.sweep().ensemble), app::sweep_folder(c).c_str());
  so.checkpoint_every = checkpoint_every;
  const app::SweepResult r = app::run_sweep(c, so);
  if (shard.empty()) std::printf("%s", app::format_fits(r.fits).c_str());
  std::printf("%zu runs: %zu ran, %zu done before, %zu failed; wall time %.1f s\n", r.runs.size(),
              r.ran, r.reused, r.failed, r.wall_time_s);
  if (shard.empty())
    std::printf("wrote %s\n", (r.folder / "results.h5").c_str());
  else
    std::printf("wrote %s (tables: `tapdecay merge` once every shard is done)\n",
                app::shard_manifest_path(r.folder, so.shard).c_str());
  return r.failed ? kExitRuntime : kExitOk;
}

// `tapdecay merge`: the shards' folders into one sweep folder (app/shard.hpp, docs/output.md).
int cmd_merge(const std::vector<std::string>& dirs, const std::string& out, bool quiet) {
  std::vector<std::filesystem::path> folders(dirs.begin(), dirs.end());
  app::MergeOptions mo{out, quiet};
  const app::SweepResult r = app::merge_sweep(folders, mo);
  if (!quiet) std::printf("%s", app::format_fits(r.fits).c_str());
  std::printf("merged %zu runs from %zu folders: %zu failed\n", r.runs.size(), folders.size(),
              r.failed);
  std::printf("wrote %s\n", (r.folder / "results.h5").c_str());
  return r.failed ? kExitRuntime : kExitOk;
}

std::vector<int> parse_n_list(const std::string& text) {
  // "1:20" or "1,2,5,10"
  std::vector<int> out;
  const auto colon = text.find(':');
  try {
    if (colon != std::string::npos) {
      const int a = std::stoi(text.substr(0, colon)), b = std::stoi(text.substr(colon + 1));
      for (int n = a; n <= b; ++n) out.push_back(n);
    } else {
      std::size_t pos = 0;
      while (pos <= text.size()) {
        const auto comma = text.find(',', pos);
        out.push_back(std::stoi(text.substr(pos, comma - pos)));
        if (comma == std::string::npos) break;
        pos = comma + 1;
      }
    }
  } catch (const std::exception&) {
    throw InputError({"--n '" + text + "': expected a list like 1,2,5 or a range like 1:20"});
  }
  for (int n : out)
    if (n < 1) throw InputError({"--n: N must be >= 1, got " + std::to_string(n)});
  return out;
}

// The theory's input for a case: the case's waveform at its unperturbed amplitude (theory::tap_of).
theory::TheoryQuery theory_query(const core::Case& c, const std::string& n_list,
                                 double launch_factor, double packing_fraction) {
  theory::TheoryQuery q;
  q.diameter = c.real("particles.diameter");
  q.waveform = c.string("tap.waveform");
  q.frequency = c.real("tap.frequency");
  q.amplitude = c.real("tap.amplitude_over_d") * q.diameter;
  q.tap = theory::tap_of(*core::make_waveform(q.waveform, q.frequency, q.amplitude),
                         c.real("scene.gravity"));
  q.restitution = c.real("contact.restitution");
  q.threshold = c.real("protocol.rest_threshold");
  const double v_peak = theory::peak_velocity(q.tap);
  q.launch_velocity = launch_factor > 0 ? launch_factor * v_peak : (1.0 + q.restitution) * v_peak;
  q.friction = c.real("contact.friction");
  q.wall_restitution = c.real("walls.restitution");
  q.width = c.real("scene.width_x_over_d") * q.diameter;
  q.packing_fraction = packing_fraction > 0 ? packing_fraction : std::nan("");
  q.n = parse_n_list(n_list);
  return q;
}

int cmd_theory(const std::string& file, const std::vector<std::string>& sets,
               const std::string& n_list, double launch_factor, double packing_fraction, bool json,
               bool eval) {
  if (eval) {
    theory::evaluate_lines(std::cin, std::cout);
    return kExitOk;
  }
  const core::Case c = load(file, sets).without_sweep();
  const theory::TheoryQuery q = theory_query(c, n_list, launch_factor, packing_fraction);
  if (json) {
    std::printf("%s", theory::predictions_json(q).c_str());
    return kExitOk;
  }
  const double eps = q.restitution, thr = q.threshold, v_peak = theory::peak_velocity(q.tap);
  std::printf("eps = %g, A/d = %g (A = %g m), f = %g Hz, g = %g, threshold E_r/E0 = %g\n", eps,
              c.real("tap.amplitude_over_d"), q.amplitude, q.frequency, q.tap.gravity, thr);
  std::printf("v_peak = %.6g m/s; launch speed for the last columns: %.4g v_peak\n", v_peak,
              q.launch_velocity / v_peak);
  if (eps >= 1.0) {
    std::printf("eps = 1: no dissipation, tau_r is infinite\n");
    return kExitOk;
  }
  const auto p1 = theory::rest_time_predictions(1, eps, q.tap, thr, q.launch_velocity);
  std::printf("self-consistent: gamma = %.6g s, n_r = %.6g, alpha = %.6g s (Eq. 7, 11, 15)\n",
              p1.self_consistent.gamma, p1.self_consistent.n_r, p1.self_consistent.alpha);
  std::printf("as printed:      gamma = %.6g s, n_r = %.6g, alpha = %.6g s (Eq. 12, 15, 21)\n",
              p1.printed.gamma, p1.printed.n_r, p1.printed.alpha);
  std::printf("launch-corrected gamma = %.6g s, n_r = %.6g, alpha = %.6g s\n", p1.launch.gamma,
              p1.launch.n_r, p1.launch.alpha);
  std::printf("%6s %16s %16s %16s\n", "N", "tau_r [s]", "printed [s]", "launch [s]");
  for (int n : q.n) {
    const auto p = theory::rest_time_predictions(n, eps, q.tap, thr, q.launch_velocity);
    std::printf("%6d %16.6g %16.6g %16.6g\n", n, p.self_consistent.tau_r, p.printed.tau_r,
                p.launch.tau_r);
  }
  return kExitOk;
}

// Eq. 5 fitted to the sets of a CSV table (theory::fit_rest_time_table), "-" for stdin.
int cmd_fit(const std::string& table, bool absolute_sigma) {
  std::ifstream file;
  if (table != "-") {
    file.open(table);
    if (!file) throw InputError({table + ": cannot be read"});
  }
  try {
    std::printf(
        "%s", theory::fit_rest_time_table(table == "-" ? std::cin : file, absolute_sigma).c_str());
  } catch (const std::invalid_argument& e) {
    throw InputError({table + ": " + e.what()});
  }
  return kExitOk;
}

int cmd_schema(bool markdown, const std::string& output, bool python) {
  if (python) {
    std::printf("%s", app::output_schema_python().c_str());
    return kExitOk;
  }
  if (!output.empty()) {
    std::printf("%s", app::output_schema_markdown(output).c_str());
    return kExitOk;
  }
  std::printf("%s", (markdown ? core::schema_markdown() : core::schema_text()).c_str());
  return kExitOk;
}

// --- bridge (docs/bridge.md): `tapdecay cg`
int cmd_cg(const std::string& run_file, std::string out, const std::vector<std::string>& sets,
           const bridge::ContinuumStart* continuum) {
  if (out.empty()) {
    std::filesystem::path p(run_file);
    p.replace_extension(".cg.h5");
    out = p.string();
  }
  const auto r = bridge::coarse_grain_run_file(run_file, out, sets, continuum);
  const auto& s = r.series;
  const std::size_t cells = s.edges.empty() ? 0 : s.edges.size() - 1;
  std::printf("coarse-grained %zu snapshots on %zu cells of %.4g m (%s kernel, w = %.4g m)\n",
              s.time.size(), cells, s.settings.spacing,
              std::string(bridge::kernel_shape_name(s.settings.kernel)).c_str(), s.settings.width);
  if (r.continuum) {
    const auto& c = *r.continuum;
    std::printf("continuum (%s, Eulerian) from t = %.6g s to %.6g s: %ld CVODE steps\n",
                c.kernel.c_str(), c.start_time, c.time.back(), c.cvode_steps);
    std::printf("%12s %12s %12s %12s %12s %10s\n", "t [s]", "z_cm DEM [m]", "z_cm BSR [m]",
                "E_k DEM [J]", "E_k BSR [J]", "L1(rho)");
    const std::size_t step = std::max<std::size_t>(1, c.time.size() / 10);
    for (std::size_t i = 0; i < c.time.size(); i += step)
      std::printf("%12.6g %12.6g %12.6g %12.4g %12.4g %10.3g\n", c.time[i], c.dem_z_cm[i],
                  c.bsr_z_cm[i], c.dem_kinetic[i], c.bsr_kinetic[i], c.density_l1[i]);
  }
  std::printf("wrote %s\n", out.c_str());
  return kExitOk;
}
// --- end bridge

int cmd_check(const std::string& file, const std::vector<std::string>& sets) {
  const auto c = load(file, sets);
  app::check_sweep_limits(c);
  for (const auto& w : app::validate_case(c.without_sweep()))
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("%s", c.to_toml().c_str());
  return kExitOk;
}

// `tapdecay export lammps`: the deck, data file, case and README into outdir (docs/lammps.md).
int cmd_export_lammps(const std::string& file, const std::vector<std::string>& sets,
                      const std::string& outdir) {
  const app::LammpsExport e = app::export_lammps(load(file, sets));
  app::write_lammps_export(e, outdir);
  std::printf("wrote %s/{%s, %s, %s, %s}: %d particles, a frame every %lld steps\n", outdir.c_str(),
              app::kLammpsDeck, app::kLammpsData, app::kLammpsCase, app::kLammpsReadme,
              e.n_particles, static_cast<long long>(e.sample_every));
  std::printf("run: cd %s && lmp -in %s; then: tapdecay import lammps %s\n", outdir.c_str(),
              app::kLammpsDeck, outdir.c_str());
  return kExitOk;
}

// --- import (docs/import.md)
// What every `import` reader takes: the case, the source's files, the output and the energy check.
struct ImportArgs {
  std::string source;  // the other code's files: a prefix or a folder
  std::string out;     // default: output.directory/NAME.SOURCE.h5
  double energy_tolerance = app::ImportOptions{}.energy_tolerance;
  // MercuryDPM: its time of the tap's start and its height of the base at rest (NaN: not given).
  double tap_start = std::nan(""), base = std::nan("");
};

// The run file of an imported run: written, its summary printed; the exit code as `run`'s.
int finish_import(const app::ImportedRun& run, const core::Case& c, const ImportArgs& a) {
  if (!(a.energy_tolerance > 0.0 && a.energy_tolerance <= 1e3))
    throw InputError(
        {"--energy-tolerance = " + std::to_string(a.energy_tolerance) + ": allowed (0, 1e3] E0"});
  const std::filesystem::path out = a.out.empty()
                                        ? std::filesystem::path(c.string("output.directory")) /
                                              (app::run_name(c) + "." + run.source + ".h5")
                                        : std::filesystem::path(a.out);
  app::ImportOptions o;
  o.energy_tolerance = a.energy_tolerance;
  const app::RunRecord r = app::write_imported_run(run, out, o);
  auto json = out;
  json.replace_extension(".summary.json");
  app::write_summary_json(json, r);
  std::printf("%s", app::format_summary(r).c_str());
  std::printf("wrote %s (imported from %s)\n", out.c_str(), run.source.c_str());
  return r.status == "at_rest" ? kExitOk : kExitNotAtRest;
}

int cmd_import_mercury(const std::string& file, const std::vector<std::string>& sets,
                       const ImportArgs& a) {
  const core::Case c = load(file, sets).without_sweep();
  app::MercuryOptions mo;
  if (!std::isnan(a.tap_start)) mo.tap_start = a.tap_start;
  if (!std::isnan(a.base)) mo.base = a.base;
  return finish_import(app::read_mercury(c, a.source, mo), c, a);
}

// The LAMMPS run of an export folder (docs/lammps.md): its case is the folder's case.toml.
int cmd_import_lammps(const ImportArgs& a) {
  const app::ImportedRun run = app::read_lammps_run(a.source);
  const auto file = std::filesystem::path(a.source) / app::kLammpsCase;
  return finish_import(run, core::Case::from_string(run.case_text, file.string()), a);
}
// --- end import

// Every option's value; CLI11 writes into these while parsing.
struct Options {
  std::string file, n_list = "1:20";
  std::vector<std::string> sets;
  int jobs = 0;
  bool force = false, quiet = false, markdown = false, wait = false;
  CheckpointArgs checkpoint;
  std::string shard, merge_out;
  std::vector<std::string> merge_dirs;
  double launch_factor = 0.0, packing_fraction = 0.0;
  bool theory_json = false, theory_eval = false, absolute_sigma = false;
  std::string fit_table;
  std::string schema_output;
  bool schema_python = false;
  std::string cg_out;
  std::string outdir;  // export lammps
  bridge::ContinuumStart cont;
  std::string cont_rec = "first_order";
  CLI::Option* cont_opt = nullptr;
  ImportArgs import;
};

struct Subcommands {
  CLI::App *run, *sweep, *merge, *theory, *fit, *check, *schema, *cg;
  CLI::App* export_lammps = nullptr;
  CLI::App *import, *import_mercury, *import_lammps;
};

void add_set_option(CLI::App* sub, Options& o) {
  sub->add_option("--set", o.sets, "Override a case key: key=value (repeatable)");
}

// A subcommand of one required case file and its --set overrides.
CLI::App* add_case_subcommand(CLI::App& app, Options& o, const std::string& name,
                              const std::string& description) {
  auto* sub = app.add_subcommand(name, description);
  sub->add_option("case", o.file, "Case file (TOML)")->required()->check(CLI::ExistingFile);
  add_set_option(sub, o);
  return sub;
}

CLI::App* add_run(CLI::App& app, Options& o) {
  auto* run =
      app.add_subcommand("run", "Run one case: relax, tap, measure tau_r; write an HDF5 file");
  run->add_option("case", o.file, "Case file (TOML); optional with --resume")
      ->check(CLI::ExistingFile);
  add_set_option(run, o);
  run->add_flag("-q,--quiet", o.quiet, "No progress bar");
  run->add_option("--checkpoint-every", o.checkpoint.every,
                  "Write a checkpoint (NAME.checkpoint.h5 beside the run file) every S seconds of "
                  "wall time; removed when the run completes");
  run->add_option("--resume", o.checkpoint.resume,
                  "Continue a run from its checkpoint file (the case is the checkpoint's)")
      ->check(CLI::ExistingFile);
  return run;
}

CLI::App* add_sweep(CLI::App& app, Options& o) {
  auto* sweep = add_case_subcommand(app, o, "sweep",
                                    "Run every point of the case's [sweep.vary] in parallel");
  sweep->add_option("-j,--jobs", o.jobs, "Parallel runs (default: sweep.jobs, else all cores)")
      ->check(CLI::NonNegativeNumber);
  sweep->add_flag("--force", o.force, "Rerun points already done");
  sweep->add_flag("-q,--quiet", o.quiet, "No line per finished run");
  sweep->add_flag("--wait", o.wait,
                  "If another sweep is writing into the folder, wait for it (default: refuse)");
  sweep->add_option("--checkpoint-every", o.checkpoint.every,
                    "Each running point checkpoints every S seconds of wall time "
                    "(runs/NAME.checkpoint.h5); a rerun resumes the points that have one");
  sweep->add_option("--shard", o.shard,
                    "I/N: run only shard I of N (a deterministic, cost-balanced share of the "
                    "runs) and write its manifest, not the tables (then `tapdecay merge`)");
  return sweep;
}

CLI::App* add_merge(CLI::App& app, Options& o) {
  auto* merge = app.add_subcommand(
      "merge", "Build a sharded sweep's tables and fits from its shards' folders (docs/output.md)");
  merge->add_option("dirs", o.merge_dirs, "The shards' sweep folders (one shared, or several)")
      ->required();
  merge->add_option("-o,--output", o.merge_out,
                    "The merged sweep folder (default: the first DIR); the run files are linked "
                    "or copied into it");
  merge->add_flag("-q,--quiet", o.quiet, "No fits printed");
  return merge;
}

CLI::App* add_theory(CLI::App& app, Options& o) {
  auto* th = app.add_subcommand(
      "theory",
      "Print the paper's predictions (Eq. 5-15) for a case, v_peak from its tap.waveform; --json "
      "adds Eq. 22, 26 and f(mu) (docs/model.md)");
  th->add_option("case", o.file, "Case file (TOML); defaults if absent")->check(CLI::ExistingFile);
  add_set_option(th, o);
  th->add_option("--n", o.n_list, "Particle numbers: a list 1,2,5 or a range 1:20");
  th->add_option(
        "--launch", o.launch_factor,
        "Launch speed in units of v_peak for the launch-corrected column (default 1 + eps)")
      ->check(CLI::PositiveNumber);
  th->add_flag("--json", o.theory_json,
               "As one JSON object: v_peak, gamma, n_r, alpha (self-consistent, printed, launch), "
               "tau_r per N, f(mu), Eq. 26/22 (docs/model.md)");
  th->add_option("--packing-fraction", o.packing_fraction,
                 "<eta> of Eq. 26 for the --json walls entry (default: left out)")
      ->check(CLI::PositiveNumber);
  th->add_flag("--eval", o.theory_eval,
               "Evaluate formulas line by line from stdin: NAME ARG... -> one number a line "
               "(for postprocess/; names in src/theory/commands.hpp)");
  return th;
}

CLI::App* add_fit(CLI::App& app, Options& o) {
  auto* fit = app.add_subcommand(
      "fit", "Fit Eq. 5, tau = alpha/N^beta + gamma, to the sets of a CSV table; prints JSON");
  fit->add_option("table", o.fit_table, "CSV with columns n, tau[, sigma][, set]; - for stdin")
      ->required();
  fit->add_flag("--absolute-sigma", o.absolute_sigma,
                "sigma are absolute errors (default: relative weights, errors scaled by chi2/dof)");
  return fit;
}

CLI::App* add_schema(CLI::App& app, Options& o) {
  auto* schema =
      app.add_subcommand("schema", "List every case key with its type, default and range");
  schema->add_flag("--markdown", o.markdown, "As a Markdown table (docs/cases.md)");
  schema->add_option("--output", o.schema_output,
                     "Instead: the fields of an output table (run, points, fits) as Markdown "
                     "(docs/output.md)");
  schema->add_flag("--python", o.schema_python,
                   "Instead: the output tables as the Python module postprocess/tdschema.py");
  return schema;
}

// --- bridge (docs/bridge.md)
CLI::App* add_cg(CLI::App& app, Options& o) {
  auto* cg = app.add_subcommand(
      "cg", "Coarse-grain the trajectories of a DEM run file into fields (docs/bridge.md)");
  cg->add_option("runfile", o.file, "Run file (HDF5) with /trajectories")->required();
  cg->add_option("-o,--output", o.cg_out, "Output file (default: RUNFILE with .cg.h5)");
  cg->add_option("--set", o.sets,
                 "Override a case key of the run, e.g. coarse_grain.width_over_d=1 (repeatable)");
  o.cont_opt = cg->add_option("--continuum", o.cont.kernel,
                              "Also start the continuum (this BSR kernel, Eulerian grid on the "
                              "CG cells) from a snapshot and compare it with the DEM");
  cg->add_option("--from", o.cont.start_time, "Continuum start: the first snapshot at or after (s)")
      ->needs(o.cont_opt);
  cg->add_option("--until", o.cont.end_time, "Continuum end: the last snapshot at or before (s)")
      ->needs(o.cont_opt);
  cg->add_option("--reconstruction", o.cont_rec, "first_order or muscl")
      ->check(CLI::IsMember(bsr::reconstruction_names()))
      ->needs(o.cont_opt);
  cg->add_option("--rtol", o.cont.rtol, "CVODE relative tolerance")->needs(o.cont_opt);
  return cg;
}
// --- end bridge

// `tapdecay export lammps CASE OUTDIR` (docs/lammps.md).
CLI::App* add_export(CLI::App& app, Options& o) {
  auto* ex = app.add_subcommand("export", "Write a case for another code to run (docs/lammps.md)");
  ex->require_subcommand(1);
  auto* lammps = add_case_subcommand(*ex, o, "lammps",
                                     "The case as a LAMMPS input deck and data file, with the "
                                     "output `tapdecay import lammps` reads");
  lammps->add_option("outdir", o.outdir, "Folder to write into")->required();
  return lammps;
}

// --- import (docs/import.md): `tapdecay import READER ...`; a reader adds its subcommand here.
CLI::App* add_import_reader(CLI::App* parent, Options& o, const std::string& name,
                            const std::string& description, const std::string& source_help) {
  auto* sub = parent->add_subcommand(name, description);
  sub->add_option("case", o.file, "Case file (TOML): the scene and settings of the source's run")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("source", o.import.source, source_help)->required();
  sub->add_option("-o,--output", o.import.out,
                  "Run file to write (default: output.directory/NAME.SOURCE.h5)");
  add_set_option(sub, o);
  sub->add_option("--energy-tolerance", o.import.energy_tolerance,
                  "Refuse when E(t) from the frames differs from the source's energies by more "
                  "(in E0)");
  return sub;
}

CLI::App* add_import(CLI::App& app, Options& o, Subcommands& sub) {
  auto* import =
      app.add_subcommand("import", "Bring another DEM code's run into a run file (docs/import.md)");
  import->require_subcommand(1);
  sub.import_mercury = add_import_reader(
      import, o, "mercury", "A MercuryDPM run: PREFIX.data (or PREFIX.data.N) and PREFIX.ene",
      "MercuryDPM output prefix: PREFIX.data or PREFIX.data.0, PREFIX.data.1, ..., and PREFIX.ene");
  sub.import_mercury->add_option("--tap-start", o.import.tap_start,
                                 "MercuryDPM time of the tap's start, the rest state (default: "
                                 "the first time step's)");
  sub.import_mercury->add_option("--base", o.import.base,
                                 "MercuryDPM height of the base at rest (default: the domain's "
                                 "zmin, ymin in 2D)");
  sub.import_lammps = import->add_subcommand(
      "lammps", "The LAMMPS run of a `tapdecay export lammps` folder (docs/lammps.md)");
  sub.import_lammps->add_option("outdir", o.import.source, "The export folder LAMMPS ran in")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub.import_lammps->add_option("-o,--output", o.import.out,
                                "Run file to write (default: output.directory/NAME.lammps.h5)");
  return import;
}
// --- end import

// Runs the parsed subcommand; throws what the commands throw.
int dispatch(const Subcommands& sub, Options& o) {
  if (*sub.run) return cmd_run(o.file, o.sets, o.quiet, o.checkpoint);
  if (*sub.sweep)
    return cmd_sweep(o.file, o.sets, o.jobs, o.force, o.quiet, o.wait, o.checkpoint.every, o.shard);
  if (*sub.merge) return cmd_merge(o.merge_dirs, o.merge_out, o.quiet);
  if (*sub.theory)
    return cmd_theory(o.file, o.sets, o.n_list, o.launch_factor, o.packing_fraction, o.theory_json,
                      o.theory_eval);
  if (*sub.fit) return cmd_fit(o.fit_table, o.absolute_sigma);
  if (*sub.check) return cmd_check(o.file, o.sets);
  if (*sub.export_lammps) return cmd_export_lammps(o.file, o.sets, o.outdir);
  if (*sub.schema) return cmd_schema(o.markdown, o.schema_output, o.schema_python);
  if (*sub.cg) {
    if (*o.cont_opt) o.cont.reconstruction = bsr::parse_reconstruction(o.cont_rec);
    return cmd_cg(o.file, o.cg_out, o.sets, *o.cont_opt ? &o.cont : nullptr);
  }
  if (*sub.import_mercury) return cmd_import_mercury(o.file, o.sets, o.import);
  if (*sub.import_lammps) return cmd_import_lammps(o.import);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // A write past the file-size limit (ulimit -f) fails with EFBIG and becomes an error naming the
  // file, instead of killing the process with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  tapdecay::io::hdf5_setup();
  tapdecay::app::register_case_keys();
  CLI::App app{"tapdecay: energy decay in tapped granular media (DEM, theory, sweeps)"};
  app.set_version_flag("--version", std::string(tapdecay::kVersion));
  app.require_subcommand(1);

  Options o;
  Subcommands sub{};
  sub.run = add_run(app, o);
  sub.sweep = add_sweep(app, o);
  sub.merge = add_merge(app, o);
  sub.theory = add_theory(app, o);
  sub.fit = add_fit(app, o);
  sub.check = add_case_subcommand(app, o, "check", "Validate a case and print it fully resolved");
  sub.schema = add_schema(app, o);
  sub.cg = add_cg(app, o);
  sub.export_lammps = add_export(app, o);
  sub.import = add_import(app, o, sub);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : tapdecay::kExitBadInput;
  }
  try {
    return dispatch(sub, o);
  } catch (const tapdecay::InputError& e) {
    for (const auto& p : e.problems()) std::fprintf(stderr, "error: %s\n", p.c_str());
    return tapdecay::kExitBadInput;
  } catch (const tapdecay::SimulationError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return tapdecay::kExitRuntime;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return tapdecay::kExitRuntime;
  }
}
