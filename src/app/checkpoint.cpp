#include "tapdecay/app/checkpoint.hpp"

#include <cstdio>
#include <utility>

#include "tapdecay/core/error.hpp"
#include "tapdecay/io/files.hpp"
#include "tapdecay/io/hdf5.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::app {
namespace {

constexpr const char* kFormat = "tapdecay checkpoint";
constexpr std::int64_t kFormatVersion = 1;

// The sample's fields in the log's order (SampleLog's columns and arrays).
constexpr double core::Sample::*kRealFields[] = {
    &core::Sample::energy,        &core::Sample::kinetic,       &core::Sample::gravitational,
    &core::Sample::elastic,       &core::Sample::z_cm,          &core::Sample::v_cm,
    &core::Sample::interaction,   &core::Sample::wall,          &core::Sample::temperature_x,
    &core::Sample::temperature_y, &core::Sample::temperature_z, &core::Sample::packing_fraction,
    &core::Sample::grid_position};
constexpr const char* kRealNames[] = {
    "energy",        "kinetic",          "gravitational", "elastic",       "z_cm",
    "v_cm",          "interaction",      "wall",          "temperature_x", "temperature_y",
    "temperature_z", "packing_fraction", "grid_position"};
constexpr const char* kIntegerNames[] = {"contacts", "collisions_pp", "collisions_pw"};
constexpr const std::vector<double>* core::Sample::*kArrayFields[] = {
    &core::Sample::z,
    &core::Sample::v,
    &core::Sample::x,
    &core::Sample::y,
    &core::Sample::vx,
    &core::Sample::vy,
    &core::Sample::packing_profile,
    &core::Sample::profile};
constexpr const char* kArrayNames[] = {"z",      "v", "x", "y", "vx", "vy", "packing_profile",
                                       "profile"};

void write_snapshot(io::Location& g, const core::Snapshot& s) {
  io::Group r = g.create_group("reals"), i = g.create_group("integers");
  for (const auto& [k, v] : s.reals) r.write(k, v);
  for (const auto& [k, v] : s.integers) i.write(k, v);
}

std::vector<std::string> names(const io::Location& g) {
  std::vector<std::string> out;
  std::lock_guard<std::recursive_mutex> lock(io::hdf5_mutex());
  hsize_t n = 0;
  H5G_info_t info;
  if (H5Gget_info(g.id(), &info) < 0) throw std::runtime_error("HDF5: group info");
  n = info.nlinks;
  for (hsize_t k = 0; k < n; ++k) {
    const ssize_t len =
        H5Lget_name_by_idx(g.id(), ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (len < 0) throw std::runtime_error("HDF5: link name");
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(g.id(), ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size(),
                       H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(len));
    out.push_back(std::move(name));
  }
  return out;
}

core::Snapshot read_snapshot(const io::Location& g) {
  core::Snapshot s;
  const io::Group r = g.open_group("reals"), i = g.open_group("integers");
  for (const auto& k : names(r)) s.reals[k] = r.read_reals(k);
  for (const auto& k : names(i)) s.integers[k] = i.read_integers(k);
  return s;
}

}  // namespace

void SampleLog::add(const core::Sample& s) {
  time_.push_back(s.time);
  for (int k = 0; k < kReals; ++k) reals_[k].push_back(s.*kRealFields[k]);
  integers_[0].push_back(s.contacts);
  integers_[1].push_back(s.collisions_pp);
  integers_[2].push_back(s.collisions_pw);
  for (int k = 0; k < kArrays; ++k) {
    const std::vector<double>* a = s.*kArrayFields[k];
    arrays_[k].length.push_back(a ? static_cast<std::int64_t>(a->size()) : -1);
    if (a) arrays_[k].data.insert(arrays_[k].data.end(), a->begin(), a->end());
  }
}

void SampleLog::replay(core::SampleSink& sink) const {
  std::vector<double> buffers[kArrays];
  std::size_t offset[kArrays] = {};
  for (std::size_t n = 0; n < time_.size(); ++n) {
    core::Sample s;
    s.time = time_[n];
    for (int k = 0; k < kReals; ++k) s.*kRealFields[k] = reals_[k][n];
    s.contacts = static_cast<int>(integers_[0][n]);
    s.collisions_pp = integers_[1][n];
    s.collisions_pw = integers_[2][n];
    for (int k = 0; k < kArrays; ++k) {
      const std::int64_t len = arrays_[k].length[n];
      if (len < 0) continue;
      const auto from = arrays_[k].data.begin() + static_cast<std::ptrdiff_t>(offset[k]);
      buffers[k].assign(from, from + len);
      offset[k] += static_cast<std::size_t>(len);
      s.*kArrayFields[k] = &buffers[k];
    }
    sink.sample(s);
  }
}

void SampleLog::save(core::Snapshot& s) const {
  s.put("time", time_);
  for (int k = 0; k < kReals; ++k) s.put(kRealNames[k], reals_[k]);
  for (int k = 0; k < kIntegers; ++k) s.put(kIntegerNames[k], integers_[k]);
  for (int k = 0; k < kArrays; ++k) {
    s.put(std::string(kArrayNames[k]) + ".data", arrays_[k].data);
    s.put(std::string(kArrayNames[k]) + ".length", arrays_[k].length);
  }
}

void SampleLog::restore(const core::Snapshot& s) {
  s.get("time", time_);
  const std::size_t n = time_.size();
  bool ok = true;
  for (int k = 0; k < kReals; ++k)
    s.get(kRealNames[k], reals_[k]), ok = ok && reals_[k].size() == n;
  for (int k = 0; k < kIntegers; ++k)
    s.get(kIntegerNames[k], integers_[k]), ok = ok && integers_[k].size() == n;
  for (int k = 0; k < kArrays; ++k) {
    s.get(std::string(kArrayNames[k]) + ".data", arrays_[k].data);
    s.get(std::string(kArrayNames[k]) + ".length", arrays_[k].length);
    std::int64_t total = 0;
    for (std::int64_t len : arrays_[k].length) total += len > 0 ? len : 0;
    ok = ok && arrays_[k].length.size() == n &&
         total == static_cast<std::int64_t>(arrays_[k].data.size());
  }
  if (!ok) throw InputError({"checkpoint: the sample log is inconsistent"});
}

std::filesystem::path checkpoint_path(const std::filesystem::path& run_file) {
  std::filesystem::path p = run_file;
  p.replace_extension(".checkpoint.h5");
  return p;
}

void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c,
                      const SampleLog* samples) {
  io::write_atomically(file, [&](io::File& f) {
    f.attr("format", std::string(kFormat));
    f.attr("format_version", kFormatVersion);
    f.attr("tapdecay_version", c.version);
    f.attr("case", c.case_text);
    f.attr("case_hash", c.case_hash);
    f.attr("run_file", c.run_file);
    f.attr("checkpoint_every", c.checkpoint_every);
    f.attr("time", c.time);
    f.attr("created_utc", io::utc_now());
    io::Group state = f.create_group("state");
    write_snapshot(state, c.state);
    core::Snapshot log;
    (samples ? *samples : c.samples).save(log);
    io::Group g = f.create_group("samples");
    write_snapshot(g, log);
  });
}

Checkpoint read_checkpoint(const std::filesystem::path& file) {
  const std::string where = "checkpoint " + file.string();
  if (!std::filesystem::is_regular_file(file)) throw InputError({where + ": no such file"});
  Checkpoint c;
  try {
    io::File f(file, io::File::Mode::read);
    if (!f.has_attr("format") || f.attr_string("format") != kFormat ||
        f.attr_integer("format_version") != kFormatVersion)
      throw InputError(
          {where + ": not a tapdecay checkpoint (format " + std::to_string(kFormatVersion) + ")"});
    c.version = f.attr_string("tapdecay_version");
    if (c.version != kVersion)
      throw InputError({where + " was written by tapdecay " + c.version + ", this is tapdecay " +
                        kVersion +
                        ": a checkpoint resumes only in the version that wrote it; "
                        "run the case again"});
    c.case_text = f.attr_string("case");
    c.case_hash = f.attr_string("case_hash");
    if (io::fnv1a64_hex(c.case_text) != c.case_hash)
      throw InputError({where + ": the case text does not match its hash (a damaged file)"});
    c.run_file = f.attr_string("run_file");
    c.checkpoint_every = f.attr_real("checkpoint_every");
    c.time = f.attr_real("time");
    c.state = read_snapshot(f.open_group("state"));
    c.samples.restore(read_snapshot(f.open_group("samples")));
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError({where + ": cannot be read (" + e.what() + ")"});
  }
  return c;
}

std::optional<Checkpoint> matching_checkpoint(const std::filesystem::path& file,
                                              const std::string& case_text) {
  if (!std::filesystem::exists(file)) return std::nullopt;
  try {
    Checkpoint c = read_checkpoint(file);
    if (c.case_text == case_text) return c;
  } catch (const InputError&) {
    // Another version's or a damaged checkpoint: the point runs from the start.
  }
  return std::nullopt;
}

Checkpointer::Checkpointer(std::filesystem::path file, Checkpoint base, const SampleLog& log,
                           double every_s, std::int64_t steps, std::int64_t every_steps,
                           int stop_after)
    : file_(std::move(file)),
      base_(std::move(base)),
      log_(log),
      every_s_(every_s),
      steps_(steps),
      every_steps_(every_steps),
      stop_after_(stop_after),
      last_(std::chrono::steady_clock::now()) {}

bool Checkpointer::due() {
  if (every_steps_ > 0) return true;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < every_s_) return false;
  last_ = now;
  return true;
}

void Checkpointer::write(const core::Snapshot& state) {
  base_.state = state;
  state.get("protocol.time", base_.time);
  write_checkpoint(file_, base_, &log_);
  base_.state = {};
  ++written_;
  last_ = std::chrono::steady_clock::now();
  if (stop_after_ > 0 && written_ >= stop_after_) throw CheckpointStop();
}

}  // namespace tapdecay::app
