#include "tapdecay/dem/box3d.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace tapdecay::dem {
namespace {

// Work is cut into fixed chunks whatever the thread count, and per-chunk sums are combined in chunk
// order: the result does not depend on how chunks are shared out.
constexpr std::size_t kChunk = 512;

std::size_t chunks(std::size_t n) {
  return (n + kChunk - 1) / kChunk;
}

template <class F>
void for_chunks(int threads, std::size_t n, F&& f) {
  const std::int64_t nc = static_cast<std::int64_t>(chunks(n));
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
  for (std::int64_t c = 0; c < nc; ++c) {
    const std::size_t b = static_cast<std::size_t>(c) * kChunk;
    f(static_cast<std::size_t>(c), b, std::min(n, b + kChunk));
  }
}

// The same inside an enclosing parallel region (an orphaned worksharing loop; its end is a
// barrier).
template <class F>
void team_chunks(std::size_t n, F&& f) {
  const std::int64_t nc = static_cast<std::int64_t>(chunks(n));
#pragma omp for schedule(static)
  for (std::int64_t c = 0; c < nc; ++c) {
    const std::size_t b = static_cast<std::size_t>(c) * kChunk;
    f(static_cast<std::size_t>(c), b, std::min(n, b + kChunk));
  }
}

// What a chunk of contacts found; combined in chunk order.
struct ChunkSweep {
  double elastic = 0.0, max_overlap = 0.0;
  int active = 0, new_pair = 0, new_wall = 0, max_index = -1;
  bool base = false;
  void overlap(double delta, int index) {
    if (delta > max_overlap) {
      max_overlap = delta;
      max_index = index;
    }
  }
};

void merge(ContactSweep& s, const ChunkSweep& c) {
  s.elastic_energy += c.elastic;
  s.active += c.active;
  s.new_pair += c.new_pair;
  s.new_wall += c.new_wall;
  s.base_contact = s.base_contact || c.base;
  if (c.max_overlap > s.max_overlap) {
    s.max_overlap = c.max_overlap;
    s.max_overlap_index = c.max_index;
  }
}

// splitmix64: a small seeded generator with the same sequence on every platform.
struct SplitMix {
  std::uint64_t s;
  double uniform() {  // [0, 1)
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
};

// Tangential part of Eq. 2 for one contact: f_t = -k_t xi - zeta_t v_t, xi the elastic tangential
// displacement, kept in the tangent plane (rotated with the contact, its length kept) and truncated
// where |f_t| would exceed mu |f_n| (static yield, Sec. II A). xi is updated in place; returns the
// force on the body the normal n points to, and the spring's energy.
struct Tangential {
  double fx, fy, fz, energy;
};
inline Tangential tangential_force(const NormalContact& ct, double mu, double fn, double nx,
                                   double ny, double nz, double vx, double vy, double vz,
                                   bool was_touching, double dt, double& xix, double& xiy,
                                   double& xiz) {
  if (mu == 0.0) {  // no friction: no tangential force and no spring
    xix = xiy = xiz = 0.0;
    return {0.0, 0.0, 0.0, 0.0};
  }
  const double vn = vx * nx + vy * ny + vz * nz;
  const double vtx = vx - vn * nx, vty = vy - vn * ny, vtz = vz - vn * nz;
  if (!was_touching) {
    xix = xiy = xiz = 0.0;
  } else {
    const double old2 = xix * xix + xiy * xiy + xiz * xiz;
    const double xn = xix * nx + xiy * ny + xiz * nz;
    xix -= xn * nx, xiy -= xn * ny, xiz -= xn * nz;
    const double new2 = xix * xix + xiy * xiy + xiz * xiz;
    if (new2 > 0.0) {
      const double scale = std::sqrt(old2 / new2);
      xix *= scale, xiy *= scale, xiz *= scale;
    }
  }
  xix += vtx * dt, xiy += vty * dt, xiz += vtz * dt;
  double fx = -ct.stiffness * xix - ct.damping * vtx;
  double fy = -ct.stiffness * xiy - ct.damping * vty;
  double fz = -ct.stiffness * xiz - ct.damping * vtz;
  const double f2 = fx * fx + fy * fy + fz * fz, cap = mu * std::abs(fn);
  if (f2 > cap * cap) {
    const double scale = cap / std::sqrt(f2);
    fx *= scale, fy *= scale, fz *= scale;
    xix = -(fx + ct.damping * vtx) / ct.stiffness;
    xiy = -(fy + ct.damping * vty) / ct.stiffness;
    xiz = -(fz + ct.damping * vtz) / ct.stiffness;
  }
  return {fx, fy, fz, 0.5 * ct.stiffness * (xix * xix + xiy * xiy + xiz * xiz)};
}

// k_t = 2/7 k_n, zeta_t = zeta_n (Sec. II A, after Eq. 4).
NormalContact tangential_of(const NormalContact& n) {
  return {2.0 / 7.0 * n.stiffness, n.damping};
}

}  // namespace

template <bool F>
Box3D<F>::Box3D(const BoxSpec& spec)
    : spec_(spec),
      diameter_(spec.diameter),
      radius_(0.5 * spec.diameter),
      mass_(spec.mass),
      g_(spec.gravity),
      inertia_over_m_(0.4 * 0.25 * spec.diameter * spec.diameter),
      pair_t_(tangential_of(spec.law.pair)),
      base_t_(tangential_of(spec.law.wall)),
      side_t_(tangential_of(spec.side)) {
  const std::size_t n = static_cast<std::size_t>(spec.n_particles);
  for (auto* a : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_, &x0_, &y0_, &z0_})
    a->assign(n, 0.0);
  if constexpr (F)
    for (auto* a : {&wx_, &wy_, &wz_, &alx_, &aly_, &alz_}) a->assign(n, 0.0);
  id_.resize(n);
  for (std::size_t i = 0; i < n; ++i) id_[i] = static_cast<std::int32_t>(i);
  wall_touch_.assign(n * kWalls, 0);
  if constexpr (F) wall_xi_.assign(n * kWalls * 3, 0.0);
  place_touching();
}

template <bool F>
void Box3D<F>::place_at_equilibrium() {
  if (!single_column(spec_)) {
    place_touching();
    return;
  }
  // Column1D::place_at_equilibrium: the contact below particle i carries the weight above it.
  const std::size_t n = x_.size();
  const double weight = mass_ * g_;
  std::vector<double> z(n);
  z[0] = radius_ - static_cast<double>(n) * weight / spec_.law.wall.stiffness;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double carried = static_cast<double>(n - 1 - i) * weight;
    z[i + 1] = z[i] + diameter_ - carried / spec_.law.pair.stiffness;
  }
  State s;
  s.x.assign(n, 0.5 * spec_.width_x);
  s.y.assign(n, 0.5 * spec_.width_y);
  s.z = z;
  set_state_by_id(s);
}

template <bool F>
void Box3D<F>::place_touching() {
  const std::size_t n = x_.size();
  State s;
  s.x.resize(n), s.y.resize(n), s.z.resize(n);
  if (single_column(spec_)) {
    for (std::size_t i = 0; i < n; ++i) {
      s.x[i] = 0.5 * spec_.width_x, s.y[i] = 0.5 * spec_.width_y;
      s.z[i] = radius_ + static_cast<double>(i) * diameter_;
    }
    set_state_by_id(s);
    return;
  }
  // Random deposition: a lattice of spacing (1 + gap) d filled layer by layer from the base, each
  // sphere displaced at random by less than half the gap (no overlap, none with the walls), at
  // rest; the relaxation lets the bed fall and settle into a random packing.
  const double gap = spec_.lattice_gap * diameter_, step = diameter_ + gap, jit = 0.45 * gap;
  struct Axis {
    int n;
    double first, spacing, jitter;
  };
  auto axis = [&](double width) {
    if (spec_.periodic) {
      const int k = std::max(1, static_cast<int>(std::floor(width / step)));
      return Axis{k, 0.5 * width / k, width / k, jit};
    }
    const double room = width - diameter_ - gap;  // the lattice keeps gap/2 from each wall
    if (room < 0.0) return Axis{1, 0.5 * width, 0.0, std::max(0.0, 0.45 * (width - diameter_))};
    const int k = static_cast<int>(std::floor(room / step)) + 1;
    const double span = (k - 1) * step;
    return Axis{k, 0.5 * (width - span), step, jit};
  };
  const Axis ax = axis(spec_.width_x), ay = axis(spec_.width_y);
  SplitMix rng{spec_.seed * 0x2545F4914F6CDD1DULL + 1};
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t per_layer = static_cast<std::size_t>(ax.n) * ay.n;
    const int ix = static_cast<int>(q % ax.n), iy = static_cast<int>((q / ax.n) % ay.n);
    const double iz = static_cast<double>(q / per_layer);
    s.x[q] = ax.first + ix * ax.spacing + ax.jitter * (2.0 * rng.uniform() - 1.0);
    s.y[q] = ay.first + iy * ay.spacing + ay.jitter * (2.0 * rng.uniform() - 1.0);
    s.z[q] = radius_ + 0.5 * gap + iz * step + jit * (2.0 * rng.uniform() - 1.0);
  }
  set_state_by_id(s);
}

template <bool F>
void Box3D<F>::set_velocities(double v_z) {
  std::fill(vx_.begin(), vx_.end(), 0.0);
  std::fill(vy_.begin(), vy_.end(), 0.0);
  std::fill(vz_.begin(), vz_.end(), v_z);
  if constexpr (F)
    for (auto* a : {&wx_, &wy_, &wz_}) std::fill(a->begin(), a->end(), 0.0);
}

template <bool F>
typename Box3D<F>::State Box3D<F>::state_by_id() const {
  const std::size_t n = x_.size();
  State s;
  for (auto* a : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz}) a->assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = id_[i];
    s.x[k] = x_[i], s.y[k] = y_[i], s.z[k] = z_[i];
    s.vx[k] = vx_[i], s.vy[k] = vy_[i], s.vz[k] = vz_[i];
    if constexpr (F) s.wx[k] = wx_[i], s.wy[k] = wy_[i], s.wz[k] = wz_[i];
  }
  return s;
}

template <bool F>
void Box3D<F>::set_state_by_id(const State& s) {
  const std::size_t n = x_.size();
  auto get = [&](const std::vector<double>& a, std::size_t k) { return a.empty() ? 0.0 : a[k]; };
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = id_[i];
    x_[i] = get(s.x, k), y_[i] = get(s.y, k), z_[i] = get(s.z, k);
    vx_[i] = get(s.vx, k), vy_[i] = get(s.vy, k), vz_[i] = get(s.vz, k);
    if constexpr (F) wx_[i] = get(s.wx, k), wy_[i] = get(s.wy, k), wz_[i] = get(s.wz, k);
  }
  // A new state: no contact history.
  std::fill(wall_touch_.begin(), wall_touch_.end(), 0);
  std::fill(wall_xi_.begin(), wall_xi_.end(), 0.0);
  pi_.clear(), pj_.clear(), touch_.clear();
  xix_.clear(), xiy_.clear(), xiz_.clear();
  need_build_ = true;
  compute_forces({});
}

template <bool F>
void Box3D<F>::kick_drift(double half_dt, double dt) {
  dt_ = dt;
  const std::size_t n = x_.size();
  partial_.assign(chunks(n), 0.0);
  const double half_skin2 = 0.25 * spec_.skin * spec_.skin;
  for_chunks(spec_.threads, n, [&](std::size_t c, std::size_t b, std::size_t e) {
    double worst = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      vx_[i] += half_dt * ax_[i], vy_[i] += half_dt * ay_[i], vz_[i] += half_dt * az_[i];
      x_[i] += dt * vx_[i], y_[i] += dt * vy_[i], z_[i] += dt * vz_[i];
      if constexpr (F)
        wx_[i] += half_dt * alx_[i], wy_[i] += half_dt * aly_[i], wz_[i] += half_dt * alz_[i];
      const double dx = x_[i] - x0_[i], dy = y_[i] - y0_[i], dz = z_[i] - z0_[i];
      worst = std::max(worst, dx * dx + dy * dy + dz * dz);
    }
    partial_[c] = worst;
  });
  for (double w : partial_)
    if (w > half_skin2) need_build_ = true;
}

template <bool F>
void Box3D<F>::kick(double half_dt, double& sum_v2, double& sum_z, double& sum_v) {
  const std::size_t n = x_.size();
  partial_.assign(3 * chunks(n), 0.0);
  const double io = inertia_over_m_;
  for_chunks(spec_.threads, n, [&](std::size_t c, std::size_t b, std::size_t e) {
    double s2 = 0.0, sz = 0.0, sv = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      vx_[i] += half_dt * ax_[i], vy_[i] += half_dt * ay_[i], vz_[i] += half_dt * az_[i];
      s2 += vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i];
      if constexpr (F) {
        wx_[i] += half_dt * alx_[i], wy_[i] += half_dt * aly_[i], wz_[i] += half_dt * alz_[i];
        s2 += io * (wx_[i] * wx_[i] + wy_[i] * wy_[i] + wz_[i] * wz_[i]);
      }
      sz += z_[i];
      sv += vz_[i];
    }
    partial_[3 * c] = s2, partial_[3 * c + 1] = sz, partial_[3 * c + 2] = sv;
  });
  sum_v2 = sum_z = sum_v = 0.0;
  for (std::size_t c = 0; c < partial_.size(); c += 3)
    sum_v2 += partial_[c], sum_z += partial_[c + 1], sum_v += partial_[c + 2];
}

template <bool F>
void Box3D<F>::sums(double& sum_v2, double& sum_z, double& sum_v) const {
  const std::size_t n = x_.size();
  std::vector<double> p(3 * chunks(n), 0.0);
  const double io = inertia_over_m_;
  for_chunks(spec_.threads, n, [&](std::size_t c, std::size_t b, std::size_t e) {
    double s2 = 0.0, sz = 0.0, sv = 0.0;
    for (std::size_t i = b; i < e; ++i) {
      s2 += vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i];
      if constexpr (F) s2 += io * (wx_[i] * wx_[i] + wy_[i] * wy_[i] + wz_[i] * wz_[i]);
      sz += z_[i];
      sv += vz_[i];
    }
    p[3 * c] = s2, p[3 * c + 1] = sz, p[3 * c + 2] = sv;
  });
  sum_v2 = sum_z = sum_v = 0.0;
  for (std::size_t c = 0; c < p.size(); c += 3)
    sum_v2 += p[c], sum_z += p[c + 1], sum_v += p[c + 2];
}

template <bool F>
int Box3D<F>::cell_of(double x, double y, double z) const {
  auto clampi = [](double u, int n) {
    return std::clamp(static_cast<int>(std::floor(u)), 0, n - 1);
  };
  const int cx = clampi(x / cwx_, ncx_), cy = clampi(y / cwy_, ncy_);
  const int cz = clampi((z - zlo_) / cwz_, ncz_);
  return (cz * ncy_ + cy) * ncx_ + cx;
}

template <bool F>
void Box3D<F>::cell_grid() {
  const double cut = diameter_ + spec_.skin;
  ncx_ = std::max(1, static_cast<int>(std::floor(spec_.width_x / cut)));
  ncy_ = std::max(1, static_cast<int>(std::floor(spec_.width_y / cut)));
  cwx_ = spec_.width_x / ncx_, cwy_ = spec_.width_y / ncy_;
  const auto [lo, hi] = std::minmax_element(z_.begin(), z_.end());
  zlo_ = *lo;
  cwz_ = cut;
  ncz_ = std::max(1, static_cast<int>(std::floor((*hi - *lo) / cut)) + 1);
}

template <bool F>
void Box3D<F>::sort_by_cell() {
  // Counting sort of the particles by cell (stable), so that neighbours sit close in memory.
  const std::size_t n = x_.size();
  const std::size_t ncell = static_cast<std::size_t>(ncx_) * ncy_ * ncz_;
  std::vector<std::int32_t> cell(n), start(ncell + 1, 0), perm(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = cell_of(x_[i], y_[i], z_[i]);
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  for (std::size_t i = 0; i < n; ++i) perm[start[cell[i]]++] = static_cast<std::int32_t>(i);
  auto permute = [&](auto& a, std::size_t stride) {
    auto old = a;
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t s = 0; s < stride; ++s) a[k * stride + s] = old[perm[k] * stride + s];
  };
  for (auto* a : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_}) permute(*a, 1);
  if constexpr (F) {
    for (auto* a : {&wx_, &wy_, &wz_, &alx_, &aly_, &alz_}) permute(*a, 1);
    permute(wall_xi_, 3 * kWalls);
  }
  permute(id_, 1);
  permute(wall_touch_, kWalls);
}

template <bool F>
void Box3D<F>::build_list() {
  const std::size_t n = x_.size();
  const double d2 = diameter_ * diameter_;
  // The contacts open at the last evaluation, keyed by the ids of the pair (lower id first), with
  // their tangential springs oriented from the lower id's side.
  struct Open {
    std::uint64_t key;
    double xi[3];
    bool operator<(const Open& o) const { return key < o.key; }
  };
  std::vector<Open> open;
  for (std::size_t k = 0; k < pi_.size(); ++k) {
    if (!touch_[k]) continue;
    const std::uint64_t a = id_[pi_[k]], b = id_[pj_[k]];
    Open o{a < b ? (a << 32 | b) : (b << 32 | a), {0.0, 0.0, 0.0}};
    if constexpr (F) {
      const double sign = a < b ? 1.0 : -1.0;
      o.xi[0] = sign * xix_[k], o.xi[1] = sign * xiy_[k], o.xi[2] = sign * xiz_[k];
    }
    open.push_back(o);
  }
  std::sort(open.begin(), open.end());

  if (spec_.periodic)
    for (std::size_t i = 0; i < n; ++i) {
      x_[i] -= spec_.width_x * std::floor(x_[i] / spec_.width_x);
      y_[i] -= spec_.width_y * std::floor(y_[i] / spec_.width_y);
      if (x_[i] >= spec_.width_x) x_[i] = 0.0;  // round-off of the floor above
      if (y_[i] >= spec_.width_y) y_[i] = 0.0;
    }
  cell_grid();
  if (spec_.sort_every > 0 && builds_ % spec_.sort_every == 0) sort_by_cell();
  ++builds_;

  const std::size_t ncell = static_cast<std::size_t>(ncx_) * ncy_ * ncz_;
  cell_start_.assign(ncell + 1, 0);
  cell_list_.resize(n);
  std::vector<std::int32_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = cell_of(x_[i], y_[i], z_[i]);
    ++cell_start_[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  {
    std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_list_[fill[cell[i]]++] = static_cast<std::int32_t>(i);
  }

  const double cut = diameter_ + spec_.skin, cut2 = cut * cut;
  const double lx = spec_.width_x, ly = spec_.width_y, hx = 0.5 * lx, hy = 0.5 * ly;
  const bool per = spec_.periodic;
  // The distinct neighbour cells along one axis (periodic: wrapped; a short periodic axis of one
  // or two cells lists each cell once).
  auto around = [&](int c, int nc, bool wrap, int out[3]) {
    int m = 0;
    for (int dc = -1; dc <= 1; ++dc) {
      int q = c + dc;
      if (wrap) q = (q + nc) % nc;
      if (q < 0 || q >= nc) continue;
      bool seen = false;
      for (int u = 0; u < m; ++u) seen = seen || out[u] == q;
      if (!seen) out[m++] = q;
    }
    return m;
  };
  // Visits the candidates j > i of particle i in a fixed order (cells, then cell order).
  auto visit = [&](std::size_t i, auto&& take) {
    const int c = cell[i];
    int xs[3], ys[3], zs[3];
    const int mx = around(c % ncx_, ncx_, per, xs), my = around((c / ncx_) % ncy_, ncy_, per, ys);
    const int mz = around(c / (ncx_ * ncy_), ncz_, false, zs);
    for (int a = 0; a < mz; ++a)
      for (int bq = 0; bq < my; ++bq)
        for (int cq = 0; cq < mx; ++cq) {
          const int cc = (zs[a] * ncy_ + ys[bq]) * ncx_ + xs[cq];
          for (std::int32_t q = cell_start_[cc]; q < cell_start_[cc + 1]; ++q) {
            const std::size_t j = cell_list_[q];
            if (j <= i) continue;
            double ddx = x_[i] - x_[j], ddy = y_[i] - y_[j];
            const double ddz = z_[i] - z_[j];
            if (per) {
              ddx -= ddx > hx ? lx : (ddx < -hx ? -lx : 0.0);
              ddy -= ddy > hy ? ly : (ddy < -hy ? -ly : 0.0);
            }
            if (ddx * ddx + ddy * ddy + ddz * ddz < cut2) take(j);
          }
        }
  };
  own_.assign(n + 1, 0);
  for_chunks(spec_.threads, n, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      std::int32_t count = 0;
      visit(i, [&](std::size_t) { ++count; });
      own_[i + 1] = count;
    }
  });
  for (std::size_t i = 0; i < n; ++i) own_[i + 1] += own_[i];
  const std::size_t np = static_cast<std::size_t>(own_[n]);
  pi_.resize(np), pj_.resize(np);
  for_chunks(spec_.threads, n, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      std::size_t k = own_[i];
      visit(i, [&](std::size_t j) {
        pi_[k] = static_cast<std::int32_t>(i);
        pj_[k] = static_cast<std::int32_t>(j);
        ++k;
      });
    }
  });
  // Contact history carried over from the previous list.
  touch_.assign(np, 0);
  pf_.assign(3 * np, 0.0);
  if constexpr (F) {
    for (auto* a : {&xix_, &xiy_, &xiz_}) a->assign(np, 0.0);
    pt_.assign(3 * np, 0.0);
  }
  if (!open.empty())
    for_chunks(spec_.threads, np, [&](std::size_t, std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        const std::size_t i = pi_[k], j = pj_[k];
        double ddx = x_[i] - x_[j], ddy = y_[i] - y_[j];
        const double ddz = z_[i] - z_[j];
        if (per) {
          ddx -= ddx > hx ? lx : (ddx < -hx ? -lx : 0.0);
          ddy -= ddy > hy ? ly : (ddy < -hy ? -ly : 0.0);
        }
        if (ddx * ddx + ddy * ddy + ddz * ddz >= d2) continue;
        const std::uint64_t a = id_[i], bb = id_[j];
        const std::uint64_t key = a < bb ? (a << 32 | bb) : (bb << 32 | a);
        auto it = std::lower_bound(open.begin(), open.end(), Open{key, {0, 0, 0}});
        if (it == open.end() || it->key != key) continue;
        touch_[k] = 1;
        if constexpr (F) {
          const double sign = a < bb ? 1.0 : -1.0;
          xix_[k] = sign * it->xi[0], xiy_[k] = sign * it->xi[1], xiz_[k] = sign * it->xi[2];
        }
      }
    });
  // Incoming pairs of each particle, in list order.
  in_begin_.assign(n + 1, 0);
  for (std::size_t k = 0; k < np; ++k) ++in_begin_[pj_[k] + 1];
  for (std::size_t i = 0; i < n; ++i) in_begin_[i + 1] += in_begin_[i];
  in_.resize(np);
  {
    std::vector<std::int32_t> fill(in_begin_.begin(), in_begin_.end() - 1);
    for (std::size_t k = 0; k < np; ++k) in_[fill[pj_[k]]++] = static_cast<std::int32_t>(k);
  }
  x0_ = x_, y0_ = y_, z0_ = z_;
  need_build_ = false;
}

template <bool F>
ContactSweep Box3D<F>::compute_forces(const BaseState& base) {
  if (need_build_) build_list();
  const std::size_t n = x_.size();
  const double d = diameter_, d2 = d * d, r = radius_, dt = dt_;
  const bool clip = spec_.law.clip_attractive, per = spec_.periodic;
  const double lx = spec_.width_x, ly = spec_.width_y, hx = 0.5 * lx, hy = 0.5 * ly;
  const NormalContact cp = spec_.law.pair;
  const double mu = spec_.friction;

  // 1. Pair forces (Eq. 1, 3, 4; Eq. 2 with friction), each into its own slot.
  std::vector<ChunkSweep> pc(chunks(n));
  // Raw pointers: the compiler cannot otherwise keep them in registers across the stores below.
  const double *const X = x_.data(), *const Y = y_.data(), *const Z = z_.data();
  const double *const VX = vx_.data(), *const VY = vy_.data(), *const VZ = vz_.data();
  const std::int32_t *const PI = pi_.data(), *const PJ = pj_.data();
  std::uint8_t* const TOUCH = touch_.data();
  double* const PF = pf_.data();
  // Pairs by their first particle (its own pairs are contiguous): its sum is kept at once, the
  // force stored for the second particle's gather.
  own_sum_.assign(3 * n, 0.0);
  if constexpr (F) own_torque_.assign(3 * n, 0.0);
  double* const OWN = own_sum_.data();
  double* const OWNT = F ? own_torque_.data() : nullptr;
  const std::int32_t* const OWNB = own_.data();
  auto pairs = [&](std::size_t c, std::size_t b, std::size_t e) {
    ChunkSweep acc;
    for (std::size_t ip = b; ip < e; ++ip) {
      double ox = 0.0, oy = 0.0, oz = 0.0, qx = 0.0, qy = 0.0, qz = 0.0;
      for (std::size_t k = OWNB[ip]; k < static_cast<std::size_t>(OWNB[ip + 1]); ++k) {
        const std::size_t i = PI[k], j = PJ[k];
        double dx = X[i] - X[j], dy = Y[i] - Y[j];
        const double dz = Z[i] - Z[j];
        if (per) {
          dx -= dx > hx ? lx : (dx < -hx ? -lx : 0.0);
          dy -= dy > hy ? ly : (dy < -hy ? -ly : 0.0);
        }
        const double rr = dx * dx + dy * dy + dz * dz;
        if (rr >= d2) {
          // An open pair holds zero force (and no history: dropped when the contact opens).
          if (TOUCH[k]) {
            TOUCH[k] = 0;
            PF[3 * k] = PF[3 * k + 1] = PF[3 * k + 2] = 0.0;
            if constexpr (F)
              xix_[k] = xiy_[k] = xiz_[k] = pt_[3 * k] = pt_[3 * k + 1] = pt_[3 * k + 2] = 0.0;
          }
          continue;
        }
        const double dist = std::sqrt(rr), inv = 1.0 / dist, delta = d - dist;
        const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // from j to i
        double vx = VX[i] - VX[j], vy = VY[i] - VY[j], vz = VZ[i] - VZ[j];
        const double vn = vx * nx + vy * ny + vz * nz;
        double fn = cp.stiffness * delta - cp.damping * vn;
        if (clip && fn < 0.0) fn = 0.0;
        double fx = fn * nx, fy = fn * ny, fz = fn * nz;
        acc.elastic += 0.5 * cp.stiffness * delta * delta;
        if constexpr (F) {
          // Velocity of i's contact point relative to j's: v_i - v_j - r (w_i + w_j) x n.
          const double sx = wx_[i] + wx_[j], sy = wy_[i] + wy_[j], sz = wz_[i] + wz_[j];
          vx -= r * (sy * nz - sz * ny), vy -= r * (sz * nx - sx * nz),
              vz -= r * (sx * ny - sy * nx);
          const Tangential t = tangential_force(pair_t_, mu, fn, nx, ny, nz, vx, vy, vz, TOUCH[k],
                                                dt, xix_[k], xiy_[k], xiz_[k]);
          fx += t.fx, fy += t.fy, fz += t.fz;
          acc.elastic += t.energy;
          // Torque on both spheres: (-r n) x f_t.
          pt_[3 * k] = -r * (ny * t.fz - nz * t.fy);
          pt_[3 * k + 1] = -r * (nz * t.fx - nx * t.fz);
          pt_[3 * k + 2] = -r * (nx * t.fy - ny * t.fx);
          qx += pt_[3 * k], qy += pt_[3 * k + 1], qz += pt_[3 * k + 2];
        }
        PF[3 * k] = fx, PF[3 * k + 1] = fy, PF[3 * k + 2] = fz;
        ox += fx, oy += fy, oz += fz;
        ++acc.active;
        acc.new_pair += TOUCH[k] == 0;
        TOUCH[k] = 1;
        acc.overlap(delta, static_cast<int>(k));
      }
      OWN[3 * ip] = ox, OWN[3 * ip + 1] = oy, OWN[3 * ip + 2] = oz;
      if constexpr (F)
        OWNT[3 * ip] = qx, OWNT[3 * ip + 1] = qy, OWNT[3 * ip + 2] = qz;
      else
        (void)qx, (void)qy, (void)qz, (void)OWNT;
    }
    pc[c] = acc;
  };

  // 2. Per particle: gather the pairs in fixed order, add the walls, gravity and the drag.
  const double inv_m = 1.0 / mass_, inv_i = 1.0 / (inertia_over_m_ * mass_);
  const double drag = relaxing_ ? spec_.relax_damping : 0.0;
  std::vector<ChunkSweep> wc(chunks(n));
  const double* const pf = pf_.data();
  const double* const pt = F ? pt_.data() : nullptr;
  const std::int32_t* const in_begin = in_begin_.data();
  const std::int32_t* const in = in_.data();
  auto particles = [&](std::size_t c, std::size_t b, std::size_t e) {
    ChunkSweep acc;
    for (std::size_t i = b; i < e; ++i) {
      double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
      fx = OWN[3 * i], fy = OWN[3 * i + 1], fz = OWN[3 * i + 2];
      if constexpr (F) tx = OWNT[3 * i], ty = OWNT[3 * i + 1], tz = OWNT[3 * i + 2];
      for (std::int32_t q = in_begin[i]; q < in_begin[i + 1]; ++q) {
        const std::int32_t k = in[q];
        fx -= pf[3 * k], fy -= pf[3 * k + 1], fz -= pf[3 * k + 2];
        if constexpr (F) tx += pt[3 * k], ty += pt[3 * k + 1], tz += pt[3 * k + 2];
      }
      // Walls: base (n = +z, moving with the tap) and, unless periodic, the four side walls.
      // Most particles touch none: the overlap is tested first, the contact worked out only then.
      auto wall = [&](int w, double delta, double nx, double ny, double nz, double vwz,
                      const NormalContact& cn, const NormalContact& ct, double wmu) {
        std::uint8_t& touching = wall_touch_[i * kWalls + w];
        if (!(delta > 0.0)) {
          if (touching) {
            touching = 0;
            if constexpr (F) {
              double* xi = &wall_xi_[(i * kWalls + w) * 3];
              xi[0] = xi[1] = xi[2] = 0.0;
            }
          }
          return;
        }
        double vx = vx_[i], vy = vy_[i], vz = vz_[i] - vwz;
        const double vn = vx * nx + vy * ny + vz * nz;
        double fn = cn.stiffness * delta - cn.damping * vn;
        if (clip && fn < 0.0) fn = 0.0;
        fx += fn * nx, fy += fn * ny, fz += fn * nz;
        acc.elastic += 0.5 * cn.stiffness * delta * delta;
        if constexpr (F) {
          // Contact point velocity v - r w x n (the wall does not rotate).
          vx -= r * (wy_[i] * nz - wz_[i] * ny);
          vy -= r * (wz_[i] * nx - wx_[i] * nz);
          vz -= r * (wx_[i] * ny - wy_[i] * nx);
          double* xi = &wall_xi_[(i * kWalls + w) * 3];
          const Tangential t = tangential_force(ct, wmu, fn, nx, ny, nz, vx, vy, vz, touching, dt,
                                                xi[0], xi[1], xi[2]);
          fx += t.fx, fy += t.fy, fz += t.fz;
          acc.elastic += t.energy;
          tx += -r * (ny * t.fz - nz * t.fy);
          ty += -r * (nz * t.fx - nx * t.fz);
          tz += -r * (nx * t.fy - ny * t.fx);
        } else {
          (void)ct, (void)wmu;
        }
        ++acc.active;
        acc.new_wall += touching == 0;
        touching = 1;
        if (w == 0) acc.base = true;
        acc.overlap(delta, -2 - static_cast<int>(i * kWalls + w));
      };
      wall(0, r - (z_[i] - base.position), 0, 0, 1, base.velocity, spec_.law.wall, base_t_,
           spec_.base_friction);
      if (!per) {
        const NormalContact& cs = spec_.side;
        const double ms = spec_.side_friction;
        wall(1, r - x_[i], 1, 0, 0, 0, cs, side_t_, ms);
        wall(2, r - (lx - x_[i]), -1, 0, 0, 0, cs, side_t_, ms);
        wall(3, r - y_[i], 0, 1, 0, 0, cs, side_t_, ms);
        wall(4, r - (ly - y_[i]), 0, -1, 0, 0, cs, side_t_, ms);
      }
      ax_[i] = fx * inv_m - drag * vx_[i];
      ay_[i] = fy * inv_m - drag * vy_[i];
      az_[i] = fz * inv_m - g_ - drag * vz_[i];
      if constexpr (F) {
        alx_[i] = tx * inv_i - drag * wx_[i];
        aly_[i] = ty * inv_i - drag * wy_[i];
        alz_[i] = tz * inv_i - drag * wz_[i];
      }
    }
    wc[c] = acc;
  };
  // One parallel region for both loops; the barrier between them completes every pair force.
#pragma omp parallel num_threads(spec_.threads) if (spec_.threads > 1)
  {
    team_chunks(n, pairs);
    team_chunks(n, particles);
  }
  ContactSweep s;
  for (const auto& a : pc) merge(s, a);
  for (const auto& a : wc) merge(s, a);
  return s;
}

template <bool F>
double Box3D<F>::stability_limit() const {
  // As Column1D::stability_limit (h^2 omega^2 + 2 h gamma <= 4), with Gershgorin bounds over at
  // most 12 pair contacts, the base and two side walls; friction adds tangential springs whose
  // modes have the normal frequency (k_t / m_eff = k_n / m with m_eff = 2/7 m), counted twice.
  double k_row =
      24.0 * spec_.law.pair.stiffness + spec_.law.wall.stiffness + 2.0 * spec_.side.stiffness;
  double c_row = 24.0 * spec_.law.pair.damping + spec_.law.wall.damping + 2.0 * spec_.side.damping;
  if constexpr (F) k_row *= 2.0, c_row *= 2.0;
  const double w2 = k_row / mass_, gamma = c_row / mass_;
  return (std::sqrt(gamma * gamma + 4.0 * w2) - gamma) / w2;
}

template <bool F>
std::string Box3D<F>::describe_contact(int index) const {
  std::ostringstream s;
  static const char* names[kWalls] = {"the base", "the wall x = 0", "the wall x = L1",
                                      "the wall y = 0", "the wall y = L2"};
  if (index >= 0 && static_cast<std::size_t>(index) < pi_.size())
    s << "particles " << id_[pi_[index]] << " and " << id_[pj_[index]];
  else if (index <= -2) {
    const int q = -2 - index;
    s << "particle " << id_[q / kWalls] << " and " << names[q % kWalls];
  } else
    s << "a contact";
  return s.str();
}

template <bool F>
std::string Box3D<F>::diagnose(double max_overlap) const {
  std::ostringstream s;
  for (std::size_t i = 0; i < x_.size(); ++i)
    if (!std::isfinite(x_[i] + y_[i] + z_[i] + vx_[i] + vy_[i] + vz_[i])) {
      s << "particle " << id_[i] << " has a non-finite state (x = " << x_[i] << ", " << y_[i]
        << ", " << z_[i] << " m)";
      return s.str();
    }
  for (std::size_t k = 0; k < pi_.size(); ++k) {
    const std::size_t i = pi_[k], j = pj_[k];
    double dx = x_[i] - x_[j], dy = y_[i] - y_[j];
    const double dz = z_[i] - z_[j];
    if (spec_.periodic) {
      dx -= spec_.width_x * std::round(dx / spec_.width_x);
      dy -= spec_.width_y * std::round(dy / spec_.width_y);
    }
    const double delta = diameter_ - std::sqrt(dx * dx + dy * dy + dz * dz);
    if (delta > max_overlap) {
      s << "particles " << id_[i] << " and " << id_[j] << " overlap by " << delta / diameter_
        << " d";
      return s.str();
    }
  }
  return {};
}

template <bool F>
const std::vector<double>& Box3D<F>::z() const {
  z_by_id_.resize(z_.size());
  for (std::size_t i = 0; i < z_.size(); ++i) z_by_id_[id_[i]] = z_[i];
  return z_by_id_;
}

template <bool F>
const std::vector<double>& Box3D<F>::v() const {
  v_by_id_.resize(vz_.size());
  for (std::size_t i = 0; i < vz_.size(); ++i) v_by_id_[id_[i]] = vz_[i];
  return v_by_id_;
}

template <bool F>
const typename Box3D<F>::Lateral& Box3D<F>::lateral() const {
  Lateral& l = lateral_by_id_;
  const std::size_t n = x_.size();
  l.x.resize(n), l.y.resize(n), l.vx.resize(n), l.vy.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(id_[i]);
    l.x[k] = x_[i], l.y[k] = y_[i], l.vx[k] = vx_[i], l.vy[k] = vy_[i];
  }
  return l;
}

template <bool F>
std::array<double, 3> Box3D<F>::wall_spring(int particle_id, int wall) const {
  if constexpr (F) {
    for (std::size_t i = 0; i < id_.size(); ++i)
      if (id_[i] == particle_id) {
        const double* xi = &wall_xi_[(i * kWalls + wall) * 3];
        return {xi[0], xi[1], xi[2]};
      }
  }
  return {0.0, 0.0, 0.0};
}

template <bool F>
int Box3D<F>::pairs_with_history() const {
  int count = 0;
  if constexpr (F)
    for (std::size_t k = 0; k < xix_.size(); ++k)
      count += (xix_[k] != 0.0 || xiy_[k] != 0.0 || xiz_[k] != 0.0);
  return count;
}

template <bool F>
void Box3D<F>::temperatures(double& t_x, double& t_y, double& t_z) const {
  const double n = static_cast<double>(x_.size());
  double m[3] = {0, 0, 0}, q[3] = {0, 0, 0};
  for (std::size_t i = 0; i < x_.size(); ++i) m[0] += vx_[i], m[1] += vy_[i], m[2] += vz_[i];
  for (double& c : m) c /= n;
  for (std::size_t i = 0; i < x_.size(); ++i) {
    const double a = vx_[i] - m[0], b = vy_[i] - m[1], c = vz_[i] - m[2];
    q[0] += a * a, q[1] += b * b, q[2] += c * c;
  }
  t_x = q[0] / n, t_y = q[1] / n, t_z = q[2] / n;
}

template <bool F>
double Box3D<F>::packing_fraction() const {
  double sz = 0.0;
  for (double z : z_) sz += z;
  const double n = static_cast<double>(z_.size()),
               vp = std::numbers::pi * diameter_ * diameter_ * diameter_ / 6.0;
  return n * vp / (spec_.width_x * spec_.width_y * 2.0 * sz / n);
}

template <bool F>
int Box3D<F>::profile_bins() const {
  // Twice the height of N_L = N d^2/(L1 L2) layers, and a few slabs more.
  const double layers =
      static_cast<double>(x_.size()) * diameter_ * diameter_ / (spec_.width_x * spec_.width_y);
  return static_cast<int>(std::ceil(2.0 * layers)) + 4;
}

template <bool F>
void Box3D<F>::packing_profile(std::vector<double>& phi) const {
  const int bins = profile_bins();
  phi.assign(bins, 0.0);
  const double r = radius_, h = diameter_, slab = spec_.width_x * spec_.width_y * h;
  // Volume of the sphere of centre zc between a and b: pi [r^2 (b - a) - ((b - zc)^3 - (a -
  // zc)^3)/3].
  for (double zc : z_) {
    const int lo = std::max(0, static_cast<int>(std::floor((zc - r) / h)));
    const int hi = std::min(bins - 1, static_cast<int>(std::floor((zc + r) / h)));
    for (int k = lo; k <= hi; ++k) {
      const double a = std::max(k * h, zc - r) - zc, b = std::min((k + 1) * h, zc + r) - zc;
      if (b > a)
        phi[k] += std::numbers::pi * (r * r * (b - a) - (b * b * b - a * a * a) / 3.0) / slab;
    }
  }
}

template class Box3D<false>;
template class Box3D<true>;

}  // namespace tapdecay::dem
