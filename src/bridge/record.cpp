// Coarse-grained time series of DEM runs: case keys, recorder, /coarse_grain, `tapdecay cg`.
#include "tapdecay/bridge/record.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <stdexcept>
#include <utility>

#include "tapdecay/bridge/continuum.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/version.hpp"

namespace tapdecay::bridge {

std::vector<std::string> grid_method_names() {
  return {"direct", "fft"};
}

namespace {

// The settings without the checks that only a run needs (`tapdecay cg` ignores enabled).
CgSettings read_settings(const core::Case& c) {
  CgSettings s;
  const double d = c.real("particles.diameter");
  s.enabled = c.boolean("coarse_grain.enabled");
  s.kernel = parse_kernel_shape(c.string("coarse_grain.kernel"));
  s.boundary = parse_boundary(c.string("coarse_grain.boundary"));
  s.width = c.real("coarse_grain.width_over_d") * d;
  s.spacing = c.real("coarse_grain.spacing_over_d") * d;
  s.interval = c.real("coarse_grain.interval");
  s.time_width = c.real("coarse_grain.time_width");
  s.grid = c.boolean("coarse_grain.grid");
  s.grid_spacing = c.real("coarse_grain.grid_spacing_over_d") * d;
  s.method = c.string("coarse_grain.method") == "fft" ? GridMethod::fft : GridMethod::direct;
  const std::string& type = c.string("scene.type");
  if (type != "column1d") {
    s.dim = type == "slot2d" ? 2 : 3;
    // As dem::dem_parameters builds the box: the slot is one diameter deep.
    s.width_x = c.real("scene.width_x_over_d") * d;
    s.width_y = type == "slot2d" ? d : c.real("scene.width_y_over_d") * d;
    s.sides = c.string("scene.lateral_boundary") == "periodic" ? Sides::periodic : Sides::walls;
  }
  return s;
}

// What a full grid cannot do with these settings (empty: it can).
std::vector<std::string> grid_problems(const CgSettings& s) {
  std::vector<std::string> p;
  if (!s.grid) return p;
  if (s.dim == 1) {
    p.push_back(
        "coarse_grain.grid = true: full grids are for scene.type = \"slot2d\" or \"box3d\"; "
        "the column's profiles are its grid");
    return p;
  }
  // The lateral images (one reflection or one period per side) cover the kernel only when its
  // support fits in the box; wider kernels would need images of images.
  const double c = Kernel(s.kernel, s.dim, s.width).cutoff();
  const double narrow = s.dim == 3 ? std::min(s.width_x, s.width_y) : s.width_x;
  if (c > narrow)
    p.push_back("coarse_grain.width_over_d: the kernel's support radius " + std::to_string(c) +
                " m exceeds the box width " + std::to_string(narrow) +
                " m; a full grid needs it inside the box (allowed: w <= " +
                std::to_string(s.width * narrow / c) +
                " m, the narrowest lateral width over the cutoff's c/w: 3 for the Gaussian, "
                "3.3-3.5 for Lucy)");
  if (s.grid_spacing > s.width_x)
    p.push_back("coarse_grain.grid_spacing_over_d must not exceed scene.width_x_over_d");
  return p;
}

// Snapshot selection shared by the recorder and `tapdecay cg`: the first sample at or after each
// multiple of the interval (every sample when it is 0).
bool take_snapshot(double t, double interval, double& next) {
  if (!(interval > 0.0)) return true;
  if (t < next - 1e-9 * interval) return false;
  while (next <= t + 1e-9 * interval) next += interval;
  return true;
}

// Refuse grids whose fields would not fit in memory (a bed thrown high with fine cells).
constexpr double kMaxValuesPerField = 2.5e7;

}  // namespace

CgSettings cg_settings(const core::Case& c) {
  CgSettings s = read_settings(c);
  if (!s.enabled) return s;
  std::vector<std::string> problems;
  if (c.string("scene.engine") != "dem")
    problems.push_back(
        "coarse_grain.enabled = true: coarse-graining applies to DEM runs (scene.engine = "
        "\"dem\")");
  if (!(c.real("output.sample_interval") > 0.0))
    problems.push_back("coarse_grain.enabled = true needs samples: set output.sample_interval > 0");
  if (s.interval > 0.0 && s.interval < c.real("output.sample_interval"))
    problems.push_back(
        "coarse_grain.interval must be 0 (every sample) or >= "
        "output.sample_interval: snapshots are taken from the samples");
  for (std::string& p : grid_problems(s)) problems.push_back(std::move(p));
  if (!problems.empty()) throw InputError(problems);
  return s;
}

double base_position(const core::Waveform& tap, double t) {
  return t > tap.end_time() ? tap.position(tap.end_time() + 1.0) : tap.position(t);
}

double CgSettings::lateral_area() const {
  return dim == 1 ? 1.0 : dim == 2 ? width_x : width_x * width_y;
}

Particles snapshot_particles(const CgSeries& s, std::size_t t) {
  const int d = s.settings.dim;
  const std::size_t n = s.z[t].size();
  if (d > 1 && (s.x.size() <= t || s.x[t].size() != n || s.vx[t].size() != n ||
                (d == 3 && (s.y.size() <= t || s.y[t].size() != n || s.vy[t].size() != n))))
    throw InputError({"coarse-graining: a " + std::to_string(d) +
                      "D snapshot needs the lateral positions and velocities of every particle"});
  Particles p;
  p.dim = d;
  p.m.assign(n, s.mass);
  p.x.resize(n * d);
  p.v.resize(n * d);
  for (std::size_t i = 0; i < n; ++i) {
    if (d > 1) p.x[i * d] = s.x[t][i], p.v[i * d] = s.vx[t][i];
    if (d == 3) p.x[i * d + 1] = s.y[t][i], p.v[i * d + 1] = s.vy[t][i];
    p.x[i * d + d - 1] = s.z[t][i];
    p.v[i * d + d - 1] = s.v[t][i];
  }
  return p;
}

namespace {

// The lateral images of a full grid (docs/bridge.md). On an axis [0, L]: walls reflect, with
// images at 2kL - x and 2kL + x (the orbit of x under the reflections at 0 and L); periodic sides
// repeat, images at x + kL. Only images within the kernel's reach c of [0, L] are kept. Images
// carry the particle's mass and velocity (an even, resp. periodic, extension of the fields, as
// mirror_base is at the base), so that over the box the kernel mass of a particle and its images
// is exactly 1, and on the node set (cell centres tiling [0, L], itself invariant under the
// reflections) the node sum over the box equals the node sum of the particle alone over the
// unbounded lattice: mass and momentum are conserved up to the kernel's quadrature error.
std::vector<double> axis_images(double x, double len, double c, Sides sides) {
  std::vector<double> out;
  const long reach = static_cast<long>(std::ceil(c / len)) + 1;
  for (long k = -reach; k <= reach; ++k) {
    // One image per element of the group (a particle on a wall has two coinciding ones).
    const bool walls = sides == Sides::walls;
    const double shift = static_cast<double>(walls ? 2 * k : k) * len;
    for (int r = 0; r < (walls ? 2 : 1); ++r) {
      const double img = shift + (r == 0 ? x : -x);
      if (img > -c && img < len + c) out.push_back(img);
    }
  }
  return out;
}

Particles with_lateral_images(const Particles& p, const CgSettings& s, double c) {
  const int d = p.dim;
  Particles out;
  out.dim = d;
  const std::array<double, 2> len{s.width_x, s.width_y};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::vector<double> ix = axis_images(p.x[i * d], len[0], c, s.sides);
    const std::vector<double> iy =
        d == 3 ? axis_images(p.x[i * d + 1], len[1], c, s.sides) : std::vector<double>{0.0};
    for (double xi : ix)
      for (double yi : iy) {
        out.x.push_back(xi);
        if (d == 3) out.x.push_back(yi);
        out.x.push_back(p.x[i * d + d - 1]);
        out.v.insert(out.v.end(), p.v.begin() + static_cast<long>(i * d),
                     p.v.begin() + static_cast<long>((i + 1) * d));
        out.m.push_back(p.m[i]);
      }
  }
  return out;
}

}  // namespace

namespace {

// The heights the fields must cover over all snapshots: from the lowest base position (the
// lowest kernel reach without the mirror) to the highest kernel reach.
std::pair<double, double> covered_heights(const CgSeries& s, double c) {
  const bool mirror = s.settings.boundary == Boundary::mirror_base;
  const double h = s.settings.spacing;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t t = 0; t < s.time.size(); ++t) {
    lo = std::min(lo, s.base[t]);
    for (double z : s.z[t]) {
      if (!mirror) lo = std::min(lo, z - c);
      hi = std::max(hi, z + c);
    }
    if (s.z[t].empty()) hi = std::max(hi, s.base[t] + h);
  }
  return {lo, hi};
}

// Edges at multiples of h from z = 0 covering [lo, hi]: the cells of a continuum grid on [0, H].
std::vector<double> profile_edges(double lo, double hi, double h, std::size_t snapshots) {
  const long i0 = static_cast<long>(std::floor(lo / h)), i1 = static_cast<long>(std::ceil(hi / h));
  const double cells = static_cast<double>(i1 - i0);
  if (cells * static_cast<double>(snapshots) > kMaxValuesPerField)
    throw InputError({"coarse-graining: " + std::to_string(static_cast<long>(cells)) + " cells x " +
                      std::to_string(snapshots) +
                      " snapshots is too large; raise coarse_grain.spacing_over_d or "
                      "coarse_grain.interval"});
  std::vector<double> edges;
  for (long i = i0; i <= i1; ++i) edges.push_back(static_cast<double>(i) * h);
  return edges;
}

// Nodes at cell centres: laterally round(L/h) cells tile the footprint exactly (a node set that
// the side walls' reflections and the period map onto itself); along z the centres of the cells
// [k hg, (k + 1) hg] covering [lo, hi], so that a base at z = 0 is a cell face.
UniformGrid full_grid(const CgSettings& st, double lo, double hi, std::size_t snapshots) {
  const int d = st.dim;
  UniformGrid g;
  g.dim = d;
  const double hg = st.grid_spacing;
  const std::array<double, 2> len{st.width_x, st.width_y};
  for (int a = 0; a + 1 < d; ++a) {
    const auto n = static_cast<std::size_t>(std::max(1.0, std::round(len[a] / hg)));
    g.count[a] = n;
    g.spacing[a] = len[a] / static_cast<double>(n);
    g.origin[a] = 0.5 * g.spacing[a];
  }
  const long k0 = static_cast<long>(std::floor(lo / hg)),
             k1 = static_cast<long>(std::ceil(hi / hg));
  g.count[d - 1] = static_cast<std::size_t>(std::max(1L, k1 - k0));
  g.spacing[d - 1] = hg;
  g.origin[d - 1] = (static_cast<double>(k0) + 0.5) * hg;
  // The largest field is the kinetic stress, D x D values per node.
  const double values = static_cast<double>(g.size() * static_cast<std::size_t>(d * d));
  if (values * static_cast<double>(snapshots) > kMaxValuesPerField)
    throw InputError({"coarse-graining: a full grid of " + std::to_string(g.size()) + " nodes x " +
                      std::to_string(snapshots) + " snapshots (x " + std::to_string(d * d) +
                      " stress components) is too large; raise "
                      "coarse_grain.grid_spacing_over_d or coarse_grain.interval"});
  return g;
}

}  // namespace

void coarse_grain_series(CgSeries& s) {
  const CgSettings& st = s.settings;
  const int d = st.dim;
  const Kernel k(st.kernel, d, st.width);
  const double c = k.cutoff();
  const bool mirror = st.boundary == Boundary::mirror_base;
  s.fields.clear();
  s.edges.clear();
  s.grid_fields.clear();
  if (s.time.empty()) return;
  if (const auto p = grid_problems(st); !p.empty()) throw InputError(p);
  const auto [lo, hi] = covered_heights(s, c);
  s.edges = profile_edges(lo, hi, st.spacing, s.time.size());
  if (st.grid) s.grid = full_grid(st, lo, hi, s.time.size());
  std::vector<Fields> raw, raw_grid;
  raw.reserve(s.time.size());
  double source_mass = 0.0;
  for (std::size_t t = 0; t < s.time.size(); ++t) {
    const Particles p = snapshot_particles(s, t);
    CgOptions o;
    o.boundary = st.boundary;
    o.base = s.base[t];
    o.lateral_area = st.lateral_area();
    // The profiles integrate the kernel over the whole lateral plane (its marginal), so each
    // particle's mass is counted once whatever the sides are: no lateral images here.
    raw.push_back(profile_cells(p, k, s.edges, o));
    if (st.grid) {
      const Particles pi = with_lateral_images(p, st, c);
      double m = 0.0;
      for (double x : pi.m) m += x;
      source_mass = std::max(source_mass, m * (mirror ? 2.0 : 1.0));
      CgOptions og = o;
      og.lateral_area = 1.0;
      raw_grid.push_back(st.method == GridMethod::fft ? grid_fields_fft(pi, k, s.grid, og)
                                                      : grid_fields(pi, k, s.grid, og));
    }
  }
  s.fields = time_smooth(raw, s.time, st.time_width);
  if (st.grid) {
    s.grid_fields = time_smooth(raw_grid, s.time, st.time_width);
    s.grid_fft_error_bound =
        st.method == GridMethod::fft ? fft_error_bound(k, s.grid) * source_mass : 0.0;
  }
}

namespace {

std::string_view sides_name(Sides s) {
  return s == Sides::walls ? "walls" : s == Sides::periodic ? "periodic" : "none";
}

// The five fields of a series of snapshots as arrays [nt, points..., (D, (D))]: density and
// temperature [nt, points...], vectors with a trailing D, tensors with D, D. In 1D the trailing
// axes are left out (the layout of the column's /coarse_grain, unchanged).
void write_fields(io::Location& g, const std::vector<Fields>& fields,
                  const std::vector<std::size_t>& points, int dim) {
  std::vector<std::size_t> scalar{fields.size()};
  scalar.insert(scalar.end(), points.begin(), points.end());
  std::vector<std::size_t> vector = scalar, tensor = scalar;
  if (dim > 1) {
    vector.push_back(static_cast<std::size_t>(dim));
    tensor.push_back(static_cast<std::size_t>(dim));
    tensor.push_back(static_cast<std::size_t>(dim));
  }
  auto write = [&](const char* name, const std::vector<std::size_t>& shape, auto get) {
    std::vector<double> m;
    for (const Fields& f : fields) {
      const std::vector<double>& v = get(f);
      m.insert(m.end(), v.begin(), v.end());
    }
    g.write_array(name, shape, m);
  };
  write("density", scalar, [](const Fields& f) -> const std::vector<double>& { return f.density; });
  write("momentum", vector,
        [](const Fields& f) -> const std::vector<double>& { return f.momentum; });
  write("velocity", vector,
        [](const Fields& f) -> const std::vector<double>& { return f.velocity; });
  write("kinetic_stress", tensor,
        [](const Fields& f) -> const std::vector<double>& { return f.kinetic_stress; });
  write("granular_temperature", scalar,
        [](const Fields& f) -> const std::vector<double>& { return f.granular_temperature; });
}

// Integrals of the fields with point (cell) volumes dv(t, i) for snapshot t: mass, momentum
// ([nt] in 1D, else [nt, D]) and the energy split, the conservation checks of docs/bridge.md.
template <class Volume>
void write_integrals(io::Location& g, const std::vector<Fields>& fields, Volume dv, int dim) {
  std::vector<double> mass, momentum, flow, thermal;
  for (std::size_t t = 0; t < fields.size(); ++t) {
    const Fields& f = fields[t];
    double m = 0, ef = 0, et = 0;
    std::vector<double> p(static_cast<std::size_t>(dim), 0.0);
    for (std::size_t i = 0; i < f.points; ++i) {
      const double v = dv(t, i);
      m += f.density[i] * v;
      for (int a = 0; a < dim; ++a) {
        const std::size_t ia = i * dim + a;
        p[a] += f.momentum[ia] * v;
        ef += 0.5 * f.density[i] * f.velocity[ia] * f.velocity[ia] * v;
        et += 0.5 * f.kinetic_stress[ia * dim + a] * v;
      }
    }
    mass.push_back(m), flow.push_back(ef), thermal.push_back(et);
    momentum.insert(momentum.end(), p.begin(), p.end());
  }
  g.write("total_mass", mass);
  if (dim == 1)
    g.write("total_momentum", momentum);
  else
    g.write_matrix("total_momentum", fields.size(), static_cast<std::size_t>(dim), momentum);
  g.write("kinetic_energy_flow", flow);
  g.write("kinetic_energy_thermal", thermal);
}

// The full grid: node coordinates per axis, fields [nt, nx, (ny,) nz, ...], and the node sums
// (each node a cell of volume prod h_a).
void write_full_grid(io::Group& g, const CgSeries& s) {
  const CgSettings& st = s.settings;
  const int d = st.dim;
  io::Group gg = g.create_group("grid");
  const UniformGrid& grid = s.grid;
  gg.attr("method", std::string(st.method == GridMethod::fft ? "fft" : "direct"));
  gg.attr("fft_error_bound", s.grid_fft_error_bound);
  gg.attr("density_floor", s.grid_fields.empty() ? 0.0 : s.grid_fields[0].density_floor);
  const char* axis_names[3] = {"x", d == 3 ? "y" : "z", "z"};
  std::vector<std::size_t> points;
  double cell = 1.0;
  for (int a = 0; a < d; ++a) {
    std::vector<double> nodes(grid.count[a]);
    for (std::size_t i = 0; i < nodes.size(); ++i)
      nodes[i] = grid.origin[a] + static_cast<double>(i) * grid.spacing[a];
    gg.write(axis_names[a], nodes);
    gg.attr(std::string("spacing_") + axis_names[a], grid.spacing[a]);
    points.push_back(grid.count[a]);
    cell *= grid.spacing[a];
  }
  write_fields(gg, s.grid_fields, points, d);
  // With the mirror, the lowest node at or above the base z_b stands for the column from z_b to
  // its upper cell face, z_k + h/2 - z_b high (docs/bridge.md): a base that is no cell face
  // (during the tap) then costs no first-order quadrature error; at rest at z = 0 it is h.
  const std::size_t nz = grid.count[d - 1];
  const double hz = grid.spacing[d - 1], z0 = grid.origin[d - 1];
  std::vector<double> bottom(s.time.size(), 1.0);  // per snapshot: lowest node's height / h
  std::vector<std::size_t> lowest(s.time.size(), 0);
  if (st.boundary == Boundary::mirror_base)
    for (std::size_t t = 0; t < s.time.size(); ++t) {
      const double above = std::ceil((s.base[t] - z0) / hz);
      lowest[t] = static_cast<std::size_t>(std::clamp(above, 0.0, static_cast<double>(nz - 1)));
      const double zk = z0 + static_cast<double>(lowest[t]) * hz;
      bottom[t] = (zk + 0.5 * hz - s.base[t]) / hz;
    }
  gg.write("base_cell_height", [&] {
    std::vector<double> h(bottom);
    for (double& x : h) x *= hz;
    return h;
  }());
  write_integrals(
      gg, s.grid_fields,
      [&](std::size_t t, std::size_t i) { return i % nz == lowest[t] ? cell * bottom[t] : cell; },
      d);
}

}  // namespace

void write_coarse_grain(io::Location& where, const CgSeries& s) {
  io::Group g = where.create_group("coarse_grain");
  const CgSettings& st = s.settings;
  const int d = st.dim;
  const Kernel k(st.kernel, d, st.width);
  g.attr("kernel", std::string(kernel_shape_name(st.kernel)));
  g.attr("boundary", std::string(boundary_name(st.boundary)));
  g.attr("dimension", std::int64_t{d});
  g.attr("width", st.width);
  g.attr("cutoff", k.cutoff());
  g.attr("spacing", st.spacing);
  g.attr("interval", st.interval);
  g.attr("time_width", st.time_width);
  g.attr("particle_mass", s.mass);
  g.attr("n_particles",
         static_cast<std::int64_t>(s.z.empty() ? 0 : static_cast<std::int64_t>(s.z[0].size())));
  g.attr("density_floor", s.fields.empty() ? 0.0 : s.fields[0].density_floor);
  g.attr("lateral_area", st.lateral_area());
  if (d > 1) {
    g.attr("width_x", st.width_x);
    g.attr("width_y", st.width_y);
    g.attr("sides", std::string(sides_name(st.sides)));
  }
  g.write("time", s.time);
  g.write("base", s.base);
  g.write("z_edges", s.edges);
  std::vector<double> centres, dv;
  for (std::size_t i = 0; i + 1 < s.edges.size(); ++i) {
    centres.push_back(0.5 * (s.edges[i] + s.edges[i + 1]));
    dv.push_back((s.edges[i + 1] - s.edges[i]) * st.lateral_area());
  }
  g.write("z", centres);
  write_fields(g, s.fields, {centres.size()}, d);
  write_integrals(
      g, s.fields, [&](std::size_t, std::size_t i) { return dv[i]; }, d);
  if (st.grid) write_full_grid(g, s);
}

CgRecorder::CgRecorder(const CgSettings& s, double mass, const core::Waveform& tap,
                       core::SampleSink* forward)
    : tap_(tap), forward_(forward) {
  series_.settings = s;
  series_.mass = mass;
}

void CgRecorder::sample(const core::Sample& smp) {
  if (smp.z && smp.v && take_snapshot(smp.time, series_.settings.interval, next_)) {
    series_.time.push_back(smp.time);
    series_.base.push_back(base_position(tap_, smp.time));
    series_.z.push_back(*smp.z);
    series_.v.push_back(*smp.v);
    if (series_.settings.dim > 1) {
      // A multi-column scene hands out its lateral state with the trajectories (engine.hpp).
      if (!smp.x) throw std::logic_error("coarse-graining a slot or box needs x, y in the samples");
      series_.x.push_back(*smp.x);
      series_.vx.push_back(*smp.vx);
      if (series_.settings.dim == 3) {
        series_.y.push_back(*smp.y);
        series_.vy.push_back(*smp.vy);
      }
    }
  }
  if (forward_) forward_->sample(smp);
}

void CgRecorder::progress(double t, double e, double thr) {
  if (forward_) forward_->progress(t, e, thr);
}

void CgRecorder::finish(io::Location& f) {
  coarse_grain_series(series_);
  write_coarse_grain(f, series_);
}

namespace {

// What `tapdecay cg` takes from a run file besides the snapshots.
struct RunFileContext {
  std::string case_text;  // the case with the overrides applied, as TOML
  std::unique_ptr<core::Waveform> tap;
  bsr::Material material;
  double gravity = 0.0;
};

// Refuses a file that is no complete DEM run with trajectories.
void check_run_file(const io::File& f, const std::filesystem::path& run) {
  if (!f.has_attr("case") || !f.has("summary"))
    throw InputError({run.string() + ": not a complete tapdecay run file"});
  io::Group summary = f.open_group("summary");
  if (summary.has_attr("engine") && summary.attr_string("engine") != "dem")
    throw InputError({run.string() + ": a " + summary.attr_string("engine") +
                      " (continuum) run has no particles to coarse-grain"});
  if (!f.has("trajectories"))
    throw InputError({run.string() +
                      ": no /trajectories; rerun the case with output.trajectories = true (or "
                      "with coarse_grain.enabled = true, which stores /coarse_grain directly)"});
}

// The snapshots of /trajectories (n particles per sample) that the interval selects, into s.
void read_snapshots(const io::File& f, const std::filesystem::path& run, const core::Case& c,
                    const core::Waveform& tap, std::size_t n, CgSeries& s) {
  const std::vector<double> time = f.open_group("series").read_reals("time");
  io::Group traj = f.open_group("trajectories");
  const std::vector<double> z = traj.read_reals("z"), v = traj.read_reals("v");
  if (z.size() != time.size() * n || v.size() != z.size())
    throw InputError({run.string() + ": /trajectories do not match /series/time and N"});
  const int dim = s.settings.dim;
  std::vector<double> x, vx, y, vy;
  if (dim > 1) {
    if (!traj.has("x"))
      throw InputError({run.string() + ": a " + c.string("scene.type") +
                        " run file without /trajectories/x (written before the lateral "
                        "trajectories were stored); rerun the case"});
    x = traj.read_reals("x"), vx = traj.read_reals("vx");
    y = traj.read_reals("y"), vy = traj.read_reals("vy");
    for (const auto* a : {&x, &vx, &y, &vy})
      if (a->size() != z.size())
        throw InputError({run.string() + ": /trajectories x, y, vx, vy do not match z"});
  }
  auto row = [&](const std::vector<double>& a, std::size_t t) {
    return std::vector<double>(a.begin() + static_cast<long>(t * n),
                               a.begin() + static_cast<long>((t + 1) * n));
  };
  double next = 0.0;
  for (std::size_t t = 0; t < time.size(); ++t) {
    if (!take_snapshot(time[t], s.settings.interval, next)) continue;
    s.time.push_back(time[t]);
    s.base.push_back(base_position(tap, time[t]));
    s.z.push_back(row(z, t));
    s.v.push_back(row(v, t));
    if (dim > 1) s.x.push_back(row(x, t)), s.vx.push_back(row(vx, t));
    if (dim == 3) s.y.push_back(row(y, t)), s.vy.push_back(row(vy, t));
  }
}

// `tapdecay cg --set` may change only the coarse-graining (coarse_grain.*): every other key
// describes how the stored trajectories were made, and changing it would mislabel them.
void check_cg_overrides(const std::vector<std::string>& overrides) {
  std::vector<std::string> problems;
  for (const auto& o : overrides) {
    std::string key = o.substr(0, o.find('='));
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    if (!key.starts_with("coarse_grain."))
      problems.push_back("--set " + core::format_value(core::Value{o}) +
                         ": `tapdecay cg` may change only coarse_grain.* keys; '" + key +
                         "' describes the stored run (rerun the case to change it)");
  }
  if (!problems.empty()) throw InputError(std::move(problems));
}

// Reads the run file's case (with the overrides), settings and snapshots into s.
RunFileContext read_run_file(const std::filesystem::path& run,
                             const std::vector<std::string>& overrides, bool continuum,
                             CgSeries& s) {
  RunFileContext ctx;
  io::File f(run, io::File::Mode::read);
  check_run_file(f, run);
  const core::Case c = core::Case::from_string(f.attr_string("case"), run.string(), overrides);
  s.settings = read_settings(c);
  io::Group summary = f.open_group("summary");
  s.mass = summary.attr_real("mass");
  const auto n = static_cast<std::size_t>(summary.attr_integer("n_particles"));
  ctx.tap = core::make_waveform(c.string("tap.waveform"), summary.attr_real("frequency"),
                                summary.attr_real("amplitude"));
  ctx.material = case_material(c);
  ctx.gravity = c.real("scene.gravity");
  read_snapshots(f, run, c, *ctx.tap, n, s);
  ctx.case_text = c.to_toml();
  if (continuum && s.settings.dim != 1)
    throw InputError(
        {"--continuum: the continuum engine solves the 1D column only; this run "
         "is a " +
         c.string("scene.type")});
  if (const auto p = grid_problems(s.settings); !p.empty()) throw InputError(p);
  return ctx;
}

// Writes `out` atomically (io::write_atomically).
void write_cg_file(const std::filesystem::path& run, const std::filesystem::path& out,
                   const std::string& case_text, const CgFileResult& result) {
  io::write_atomically(out, [&](io::File& f) {
    f.attr("tapdecay_version", std::string(kVersion));
    f.attr("source", run.string());
    f.attr("case", case_text);
    f.attr("created_utc", io::utc_now());
    write_coarse_grain(f, result.series);
    if (result.continuum) write_continuum(f, *result.continuum);
  });
}

}  // namespace

CgFileResult coarse_grain_run_file(const std::filesystem::path& run,
                                   const std::filesystem::path& out,
                                   const std::vector<std::string>& overrides,
                                   const ContinuumStart* continuum) {
  if (!std::filesystem::exists(run)) throw InputError({run.string() + ": no such file"});
  if (std::filesystem::exists(out) && std::filesystem::equivalent(run, out))
    throw InputError({"the output file must differ from the run file " + run.string()});
  check_cg_overrides(overrides);
  CgFileResult result;
  CgSeries& s = result.series;
  RunFileContext ctx;
  try {
    ctx = read_run_file(run, overrides, continuum != nullptr, s);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    // Not HDF5, truncated, or missing a dataset: bad input, not a failed computation.
    throw InputError({run.string() + ": not a readable tapdecay run file (" + e.what() + ")"});
  }
  coarse_grain_series(s);
  if (continuum)
    result.continuum = std::make_shared<ContinuumComparison>(
        continue_with_bsr(s, ctx.material, ctx.gravity, *ctx.tap, *continuum));
  write_cg_file(run, out, ctx.case_text, result);
  return result;
}

}  // namespace tapdecay::bridge
