// `tapdecay merge`: the shards' folders -> the one-machine sweep's tables (app/shard.hpp).
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "tapdecay/app/shard.hpp"
#include "tapdecay/io/files.hpp"

namespace tapdecay::app {
namespace {
namespace fs = std::filesystem;

// The sweep the folders hold: every manifest's sweep hash must be the first's, and its case must
// read here as it did where the shard ran. folder_of[k]: the folder of manifests[k].
core::Case sweep_case(const std::vector<fs::path>& folders, std::vector<ShardManifest>& manifests,
                      std::vector<std::size_t>& folder_of) {
  for (std::size_t d = 0; d < folders.size(); ++d) {
    if (!fs::is_directory(folders[d]))
      throw InputError({"merge: '" + folders[d].string() + "' is not a folder"});
    for (const auto& m : shard_manifests(folders[d])) {
      manifests.push_back(read_shard_manifest(m));
      folder_of.push_back(d);
    }
  }
  if (manifests.empty())
    throw InputError(
        {"merge: no shard manifest (shard-I-of-N.h5) in the folders given; they are "
         "written by `tapdecay sweep CASE --shard I/N`"});
  const ShardManifest& first = manifests.front();
  const core::Case c = core::Case::from_string(first.case_text, first.case_name + ".toml");
  std::vector<std::string> problems;
  if (sweep_hash(c) != first.sweep_hash)
    problems.push_back(first.file.string() +
                       ": its case reads differently in this version than in " + first.version +
                       ", where it was written");
  for (const auto& m : manifests)
    if (m.sweep_hash != first.sweep_hash)
      problems.push_back(m.file.string() + " is of another sweep (sweep hash " + m.sweep_hash +
                         ") than " + first.file.string() + " (" + first.sweep_hash + ")");
  if (!problems.empty()) throw InputError(problems);
  return c;
}

// A run's content for the duplicate check: every field of its record but the wall time.
std::string record_text(const RunRecord& r) {
  std::string s;
  for (const auto& f : run_record_fields())
    if (f.name != "wall_time_s")
      s += std::string(f.name) + "=" + io::format_field(f, r, "nan") + ";";
  return s;
}

struct Copy {
  fs::path file;  // empty: a failure that left no file
  RunRecord record;
};

// Per folder: the runs its manifests record as failed, with their messages.
using Failures = std::vector<std::map<std::int64_t, std::string>>;

// The copies of run i: a run file of its case in each folder, else the failure a manifest in
// that folder records for it. `foreign` collects files of its name that are of another case.
std::vector<Copy> copies_of(const SweepPlan& plan, std::size_t i, const std::string& hash,
                            const std::vector<fs::path>& folders, const Failures& failed,
                            std::vector<std::string>& foreign) {
  std::vector<Copy> out;
  for (std::size_t d = 0; d < folders.size(); ++d) {
    const fs::path file = folders[d] / plan.rows[i].file;
    if (auto r = reusable_record(file, hash)) {
      out.push_back({file, std::move(*r)});
      continue;
    }
    if (fs::exists(file)) foreign.push_back(file.string());
    const auto f = failed[d].find(static_cast<std::int64_t>(i));
    if (f == failed[d].end()) continue;
    Copy c;  // as run_or_reuse records a run that failed without a file
    c.record.status = "failed";
    c.record.message = f->second;
    c.record.tau_r = std::nan("");
    out.push_back(std::move(c));
  }
  return out;
}

// The output folder's run file is the chosen copy: a hard link where the file system allows it,
// else a copy; either way written as a part file and renamed (docs/output.md).
void bring(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (fs::exists(to, ec) && fs::equivalent(from, to, ec)) return;
  const fs::path part = io::part_path(to);
  fs::create_hard_link(from, part, ec);
  if (ec && !fs::copy_file(from, part, ec))
    io::throw_write_error(to, "cannot copy " + from.string() + ": " + ec.message());
  io::commit_part(part, to);
}

std::string missing_line(const SweepPlan& plan, std::size_t i,
                         const std::vector<ShardManifest>& manifests) {
  std::string s = fmt::format("{} (point {}, member {})", plan.rows[i].file.string(),
                              plan.rows[i].point, plan.rows[i].member);
  for (const auto& m : manifests)
    for (std::size_t k = 0; k < m.runs.size(); ++k)
      if (m.runs[k] == static_cast<std::int64_t>(i) && m.status[k] == "planned")
        s += fmt::format("; shard {}/{} had not finished it ({})", m.shard.index, m.shard.count,
                         m.file.string());
  return s;
}

}  // namespace

SweepResult merge_sweep(const std::vector<fs::path>& folders, const MergeOptions& options) {
  std::vector<ShardManifest> manifests;
  std::vector<std::size_t> folder_of;
  const core::Case c = sweep_case(folders, manifests, folder_of);
  SweepPlan plan = plan_sweep(c);
  Failures failed(folders.size());
  for (std::size_t m = 0; m < manifests.size(); ++m)
    for (std::size_t k = 0; k < manifests[m].runs.size(); ++k)
      if (manifests[m].status[k] == "failed")
        failed[folder_of[m]][manifests[m].runs[k]] = manifests[m].message[k];

  std::vector<std::string> missing, conflicts, foreign;
  std::vector<fs::path> source(plan.rows.size());
  for (std::size_t i = 0; i < plan.rows.size(); ++i) {
    const std::vector<Copy> copies =
        copies_of(plan, i, case_hash(plan.cases[i]), folders, failed, foreign);
    if (copies.empty()) {
      missing.push_back(missing_line(plan, i, manifests));
      continue;
    }
    for (const auto& other : copies)
      if (record_text(other.record) != record_text(copies.front().record))
        conflicts.push_back(fmt::format(
            "{}: two copies of the run differ ({} and {}); remove the wrong one",
            plan.rows[i].file.string(),
            copies.front().file.empty() ? "a failure in a manifest" : copies.front().file.string(),
            other.file.empty() ? "a failure in a manifest" : other.file.string()));
    plan.rows[i].record = copies.front().record;
    plan.rows[i].reused = true;
    source[i] = copies.front().file;
  }
  if (!conflicts.empty()) throw InputError(conflicts);
  if (!missing.empty()) {
    std::string what = fmt::format("merge: {} of {} runs of the sweep are missing", missing.size(),
                                   plan.rows.size());
    for (const auto& m : missing) what += "\n  " + m;
    for (const auto& f : foreign) what += "\n  (" + f + " is of another case)";
    throw MergeIncomplete(what, missing);
  }

  SweepResult res;
  res.folder = options.output.empty() ? folders.front() : options.output;
  res.keys = plan.keys;
  const auto lock = lock_sweep_folder(res.folder, false);
  for (std::size_t i = 0; i < plan.rows.size(); ++i)
    if (!source[i].empty()) bring(source[i], res.folder / plan.rows[i].file);
  res.runs = std::move(plan.rows);
  for (const auto& r : res.runs) ++(r.record.status == "failed" ? res.failed : res.reused);
  finish_sweep(c, res);
  return res;
}

}  // namespace tapdecay::app
