// `tapdecay import lammps` (docs/lammps.md): the files the exported deck makes LAMMPS write, read
// into an ImportedRun; write_imported_run() (app/import.hpp) computes E(t), tau_r and the run file
// with this engine's own scene, energy and protocol code.
#include "tapdecay/app/import_lammps.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tapdecay/app/export_lammps.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::app {
namespace {

// A line reader that knows where it is, for messages naming the file and line.
struct Lines {
  std::istream& in;
  std::string name;
  std::int64_t number = 0;
  std::string line;

  bool next() {
    if (!std::getline(in, line)) return false;
    ++number;
    return true;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError({name + " line " + std::to_string(number) + ": " + what});
  }
  void expect(const std::string& item) {
    if (!next()) fail("ends before '" + item + "'");
    if (line.rfind(item, 0) != 0) fail("expected '" + item + "', found '" + line + "'");
  }
  std::int64_t integer() {
    if (!next()) fail("ends before a number");
    std::istringstream s(line);
    std::int64_t v = 0;
    if (!(s >> v)) fail("expected an integer, found '" + line + "'");
    return v;
  }
};

// The columns of "ITEM: ATOMS ..." the importer needs, by position.
struct Columns {
  int id = -1, radius = -1, mass = -1, x = -1, y = -1, z = -1, vx = -1, vy = -1, vz = -1;
  int wx = -1, wy = -1, wz = -1;
  int count = 0;
};

Columns columns_of(const Lines& l) {
  std::istringstream s(l.line.substr(std::string("ITEM: ATOMS").size()));
  std::map<std::string, int> at;
  std::string word;
  int k = 0;
  while (s >> word) at[word] = k++;
  Columns c;
  c.count = k;
  auto need = [&](const char* name, int& slot, bool required) {
    const auto it = at.find(name);
    if (it != at.end())
      slot = it->second;
    else if (required)
      l.fail(std::string("the dump has no column '") + name +
             "' (needed: id radius mass x y z vx vy vz)");
  };
  for (auto [name, slot] : {std::pair{"id", &c.id},
                            {"radius", &c.radius},
                            {"mass", &c.mass},
                            {"x", &c.x},
                            {"y", &c.y},
                            {"z", &c.z},
                            {"vx", &c.vx},
                            {"vy", &c.vy},
                            {"vz", &c.vz}})
    need(name, *slot, true);
  for (auto [name, slot] : {std::pair{"omegax", &c.wx}, {"omegay", &c.wy}, {"omegaz", &c.wz}})
    need(name, *slot, false);
  return c;
}

LammpsFrame read_frame(Lines& l) {
  LammpsFrame f;
  f.step = l.integer();
  l.expect("ITEM: NUMBER OF ATOMS");
  const std::int64_t n = l.integer();
  if (n < 1 || n > 100000000) l.fail("atom count " + std::to_string(n) + " out of [1, 1e8]");
  l.expect("ITEM: BOX BOUNDS");
  for (int k = 0; k < 3; ++k)
    if (!l.next()) l.fail("ends inside the box bounds");
  l.expect("ITEM: ATOMS");
  const Columns c = columns_of(l);
  const auto un = static_cast<std::size_t>(n);
  for (auto* v : {&f.radius, &f.mass, &f.x, &f.y, &f.z, &f.vx, &f.vy, &f.vz, &f.wx, &f.wy, &f.wz})
    v->assign(un, 0.0);
  std::vector<bool> seen(un, false);
  std::vector<double> row(static_cast<std::size_t>(c.count));
  for (std::size_t r = 0; r < un; ++r) {
    if (!l.next())
      l.fail("ends after " + std::to_string(r) + " of " + std::to_string(n) + " atoms");
    std::istringstream s(l.line);
    for (auto& v : row)
      if (!(s >> v)) l.fail("expected " + std::to_string(c.count) + " numbers");
    const double id = row[static_cast<std::size_t>(c.id)];
    if (!(id >= 1 && id <= static_cast<double>(n)) || id != std::floor(id) ||
        seen[static_cast<std::size_t>(id) - 1])
      l.fail("atom id " + std::to_string(id) + ": expected each of 1.." + std::to_string(n) +
             " once");
    const auto i = static_cast<std::size_t>(id) - 1;
    seen[i] = true;
    auto get = [&](int col) { return col < 0 ? 0.0 : row[static_cast<std::size_t>(col)]; };
    f.radius[i] = get(c.radius), f.mass[i] = get(c.mass);
    f.x[i] = get(c.x), f.y[i] = get(c.y), f.z[i] = get(c.z);
    f.vx[i] = get(c.vx), f.vy[i] = get(c.vy), f.vz[i] = get(c.vz);
    f.wx[i] = get(c.wx), f.wy[i] = get(c.wy), f.wz[i] = get(c.wz);
  }
  return f;
}

std::ifstream open(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in)
    throw InputError({file.string() +
                      ": cannot be read (run the exported deck there first: lmp -in " +
                      std::string(kLammpsDeck) + ")"});
  return in;
}

// tap.info: "key value" lines (export_lammps.cpp, deck_tap).
std::map<std::string, double> read_info(const std::filesystem::path& file) {
  std::ifstream in = open(file);
  std::map<std::string, double> info;
  std::string key;
  double value = 0.0;
  while (in >> key >> value) info[key] = value;
  for (const char* k : {"dt", "tap_step"})
    if (!info.count(k)) throw InputError({file.string() + ": no '" + k + "' line"});
  return info;
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in = open(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// tap.thermo's kinetic and rotational energies at each step against the dump's (1/2 m v^2,
// 1/5 m r^2 omega^2): the two files are of one run.
void check_thermo(const std::filesystem::path& file, const std::vector<LammpsFrame>& frames) {
  std::ifstream in(file);
  if (!in) return;  // optional
  std::map<std::int64_t, const LammpsFrame*> by_step;
  for (const auto& f : frames) by_step[f.step] = &f;
  std::string line;
  std::int64_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::int64_t step = 0;
    double t = 0, ke = 0, erot = 0;
    if (!(s >> step >> t >> ke >> erot))
      throw InputError({file.string() + " line " + std::to_string(number) +
                        ": expected 'step time_s ke_J erot_J'"});
    const auto it = by_step.find(step);
    if (it == by_step.end()) continue;
    const LammpsFrame& f = *it->second;
    double k = 0, r = 0;
    for (std::size_t i = 0; i < f.x.size(); ++i) {
      k += 0.5 * f.mass[i] * (f.vx[i] * f.vx[i] + f.vy[i] * f.vy[i] + f.vz[i] * f.vz[i]);
      r += 0.2 * f.mass[i] * f.radius[i] * f.radius[i] *
           (f.wx[i] * f.wx[i] + f.wy[i] * f.wy[i] + f.wz[i] * f.wz[i]);
    }
    const double scale =
        std::max({std::abs(ke) + std::abs(erot), std::abs(k) + std::abs(r), 1e-300});
    if (std::abs(k - ke) + std::abs(r - erot) > 1e-9 * scale)
      throw InputError({file.string() + " line " + std::to_string(number) + ": step " +
                        std::to_string(step) + " has ke " + std::to_string(ke) + " J, erot " +
                        std::to_string(erot) + " J, but the dump's velocities give " +
                        std::to_string(k) + " J, " + std::to_string(r) +
                        " J: the files are not of one run"});
  }
}

}  // namespace

std::vector<LammpsFrame> read_lammps_dump(std::istream& in, const std::string& name) {
  Lines l{in, name, 0, {}};
  std::vector<LammpsFrame> frames;
  while (l.next()) {
    if (l.line.empty()) continue;
    if (l.line.rfind("ITEM: TIMESTEP", 0) != 0)
      l.fail("expected 'ITEM: TIMESTEP', found '" + l.line + "'");
    frames.push_back(read_frame(l));
    if (frames.size() > 1 && frames.back().x.size() != frames.front().x.size())
      l.fail("the atom count changed (a particle left the box?)");
  }
  if (frames.empty()) throw InputError({name + ": no frame"});
  return frames;
}

ImportedRun read_lammps_run(const std::filesystem::path& outdir) {
  const auto info = read_info(outdir / kLammpsInfo);
  const double dt = info.at("dt");
  const auto tap_step = static_cast<std::int64_t>(info.at("tap_step"));
  const std::filesystem::path dump = outdir / kLammpsDump;
  std::ifstream in = open(dump);
  std::vector<LammpsFrame> frames = read_lammps_dump(in, dump.string());
  check_thermo(outdir / kLammpsThermo, frames);

  ImportedRun run;
  run.case_text = read_text(outdir / kLammpsCase);
  run.source = "lammps";
  run.files = {kLammpsCase, kLammpsInfo, kLammpsDump};
  if (std::filesystem::exists(outdir / kLammpsThermo)) run.files.push_back(kLammpsThermo);
  run.radius = frames.front().radius;
  run.mass = frames.front().mass;
  for (const LammpsFrame& f : frames) {
    const double t = static_cast<double>(f.step - tap_step) * dt;
    if (!run.frames.empty() && !(t > run.frames.back().time)) continue;  // the tap's own t = 0
    ImportedFrame g;
    g.time = t;
    g.x = f.x, g.y = f.y, g.z = f.z, g.vx = f.vx, g.vy = f.vy, g.vz = f.vz;
    g.wx = f.wx, g.wy = f.wy, g.wz = f.wz;
    run.frames.push_back(std::move(g));
  }
  return run;
}

RunRecord import_lammps(const std::filesystem::path& outdir, const std::filesystem::path& file) {
  return write_imported_run(read_lammps_run(outdir), file);
}

}  // namespace tapdecay::app
