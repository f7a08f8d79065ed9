// BoxScene (box3d.hpp): the bed before the relaxation. A single column stacks as Column1D does; a
// wider footprint gets a seeded random deposition.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tapdecay/dem/box3d.hpp"

namespace tapdecay::dem {
namespace box3d_detail {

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

}  // namespace box3d_detail

template <class Law>
void BoxScene<Law>::place_at_equilibrium() {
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

template <class Law>
void BoxScene<Law>::place_touching() {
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
  box3d_detail::SplitMix rng{spec_.seed * 0x2545F4914F6CDD1DULL + 1};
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

}  // namespace tapdecay::dem
