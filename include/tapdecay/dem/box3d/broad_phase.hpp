// BoxScene (box3d.hpp): the broad phase. Linked cells of width >= d + skin give the candidate pairs
// of a half Verlet list (pairs within d + skin, each once, from its first particle); the contact
// history of the previous list is carried over by the particles' ids.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tapdecay/dem/box3d.hpp"

namespace tapdecay::dem {

template <class Law>
int BoxScene<Law>::cell_of(double x, double y, double z) const {
  auto clampi = [](double u, int n) {
    return std::clamp(static_cast<int>(std::floor(u)), 0, n - 1);
  };
  const int cx = clampi(x / cwx_, ncx_), cy = clampi(y / cwy_, ncy_);
  const int cz = clampi((z - zlo_) / cwz_, ncz_);
  return (cz * ncy_ + cy) * ncx_ + cx;
}

template <class Law>
void BoxScene<Law>::cell_grid() {
  const double cut = diameter_ + spec_.skin;
  ncx_ = std::max(1, static_cast<int>(std::floor(spec_.width_x / cut)));
  ncy_ = std::max(1, static_cast<int>(std::floor(spec_.width_y / cut)));
  cwx_ = spec_.width_x / ncx_, cwy_ = spec_.width_y / ncy_;
  const auto [lo, hi] = std::minmax_element(z_.begin(), z_.end());
  zlo_ = *lo;
  cwz_ = cut;
  ncz_ = std::max(1, static_cast<int>(std::floor((*hi - *lo) / cut)) + 1);
}

template <class Law>
void BoxScene<Law>::sort_by_cell() {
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
  if constexpr (has_friction) {
    for (auto* a : {&wx_, &wy_, &wz_, &alx_, &aly_, &alz_}) permute(*a, 1);
    permute(wall_xi_, 3 * kWalls);
  }
  permute(id_, 1);
  permute(wall_touch_, kWalls);
}

// A contact open at the last evaluation, keyed by the ids of the pair (lower id first), with its
// tangential spring oriented from the lower id's side.
template <class Law>
struct BoxScene<Law>::Open {
  std::uint64_t key;
  double xi[3];
  bool operator<(const Open& o) const { return key < o.key; }
};

template <class Law>
void BoxScene<Law>::build_list() {
  const std::vector<Open> open = open_contacts();
  wrap_periodic();
  cell_grid();
  if (spec_.sort_every > 0 && builds_ % spec_.sort_every == 0) sort_by_cell();
  ++builds_;
  std::vector<std::int32_t> cell(x_.size());
  fill_cells(cell);
  list_pairs(cell);
  restore_history(open);
  list_incoming();
  x0_ = x_, y0_ = y_, z0_ = z_;
  need_build_ = false;
}

template <class Law>
std::vector<typename BoxScene<Law>::Open> BoxScene<Law>::open_contacts() const {
  std::vector<Open> open;
  for (std::size_t k = 0; k < pi_.size(); ++k) {
    if (!touch_[k]) continue;
    const std::uint64_t a = id_[pi_[k]], b = id_[pj_[k]];
    Open o{a < b ? (a << 32 | b) : (b << 32 | a), {0.0, 0.0, 0.0}};
    if constexpr (has_friction) {
      const double sign = a < b ? 1.0 : -1.0;
      const double* xi = &pf_[kSlot * k + kXi];
      o.xi[0] = sign * xi[0], o.xi[1] = sign * xi[1], o.xi[2] = sign * xi[2];
    }
    open.push_back(o);
  }
  std::sort(open.begin(), open.end());
  return open;
}

// Periodic sides: every particle back into [0, L1) x [0, L2).
template <class Law>
void BoxScene<Law>::wrap_periodic() {
  if (!spec_.periodic) return;
  for (std::size_t i = 0; i < x_.size(); ++i) {
    x_[i] -= spec_.width_x * std::floor(x_[i] / spec_.width_x);
    y_[i] -= spec_.width_y * std::floor(y_[i] / spec_.width_y);
    if (x_[i] >= spec_.width_x) x_[i] = 0.0;  // round-off of the floor above
    if (y_[i] >= spec_.width_y) y_[i] = 0.0;
  }
}

// The cell of every particle, and the particles of every cell (cell_start_, cell_list_).
template <class Law>
void BoxScene<Law>::fill_cells(std::vector<std::int32_t>& cell) {
  const std::size_t n = x_.size();
  const std::size_t ncell = static_cast<std::size_t>(ncx_) * ncy_ * ncz_;
  cell_start_.assign(ncell + 1, 0);
  cell_list_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = cell_of(x_[i], y_[i], z_[i]);
    ++cell_start_[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_list_[fill[cell[i]]++] = static_cast<std::int32_t>(i);
}

// The half list: own_, pi_, pj_, each particle's pairs j > i in a fixed order (cells, then cell
// order), counted first and then written, in parallel.
template <class Law>
void BoxScene<Law>::list_pairs(const std::vector<std::int32_t>& cell) {
  const std::size_t n = x_.size();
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
            if (per) box3d_detail::nearest_image(ddx, ddy, lx, ly, hx, hy);
            if (ddx * ddx + ddy * ddy + ddz * ddz < cut2) take(j);
          }
        }
  };
  own_.assign(n + 1, 0);
  box3d_detail::for_chunks(spec_.threads, n, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      std::int32_t count = 0;
      visit(i, [&](std::size_t) { ++count; });
      own_[i + 1] = count;
    }
  });
  for (std::size_t i = 0; i < n; ++i) own_[i + 1] += own_[i];
  const std::size_t np = static_cast<std::size_t>(own_[n]);
  pi_.resize(np), pj_.resize(np);
  box3d_detail::for_chunks(spec_.threads, n, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      std::size_t k = own_[i];
      visit(i, [&](std::size_t j) {
        pi_[k] = static_cast<std::int32_t>(i);
        pj_[k] = static_cast<std::int32_t>(j);
        ++k;
      });
    }
  });
}

// Contact history carried over from the previous list: the pairs still overlapping that were open.
template <class Law>
void BoxScene<Law>::restore_history(const std::vector<Open>& open) {
  const std::size_t np = pi_.size();
  const double d2 = diameter_ * diameter_;
  const double lx = spec_.width_x, ly = spec_.width_y, hx = 0.5 * lx, hy = 0.5 * ly;
  const bool per = spec_.periodic;
  touch_.assign(np, 0);
  pf_.assign(kSlot * np, 0.0);
  if (open.empty()) return;
  box3d_detail::for_chunks(spec_.threads, np, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      const std::size_t i = pi_[k], j = pj_[k];
      double ddx = x_[i] - x_[j], ddy = y_[i] - y_[j];
      const double ddz = z_[i] - z_[j];
      if (per) box3d_detail::nearest_image(ddx, ddy, lx, ly, hx, hy);
      if (ddx * ddx + ddy * ddy + ddz * ddz >= d2) continue;
      const std::uint64_t a = id_[i], bb = id_[j];
      const std::uint64_t key = a < bb ? (a << 32 | bb) : (bb << 32 | a);
      auto it = std::lower_bound(open.begin(), open.end(), Open{key, {0, 0, 0}});
      if (it == open.end() || it->key != key) continue;
      touch_[k] = 1;
      if constexpr (has_friction) {
        const double sign = a < bb ? 1.0 : -1.0;
        double* xi = &pf_[kSlot * k + kXi];
        xi[0] = sign * it->xi[0], xi[1] = sign * it->xi[1], xi[2] = sign * it->xi[2];
      }
    }
  });
}

// Incoming pairs of each particle (those it is second in), in list order.
template <class Law>
void BoxScene<Law>::list_incoming() {
  const std::size_t n = x_.size(), np = pi_.size();
  in_begin_.assign(n + 1, 0);
  for (std::size_t k = 0; k < np; ++k) ++in_begin_[pj_[k] + 1];
  for (std::size_t i = 0; i < n; ++i) in_begin_[i + 1] += in_begin_[i];
  in_.resize(np);
  std::vector<std::int32_t> fill(in_begin_.begin(), in_begin_.end() - 1);
  for (std::size_t k = 0; k < np; ++k) in_[fill[pj_[k]]++] = static_cast<std::int32_t>(k);
}

}  // namespace tapdecay::dem
