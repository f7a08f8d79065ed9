// Deterministic parallel work of the multi-column scenes (box3d.hpp): work is cut into fixed chunks
// whatever the thread count, and per-chunk results are combined in chunk order, so that the result
// does not depend on how chunks are shared out.
#pragma once

#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "tapdecay/dem/contact.hpp"

namespace tapdecay::dem::box3d_detail {

constexpr std::size_t kChunk = 512;

inline std::size_t chunks(std::size_t n) {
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

inline void merge(ContactSweep& s, const ChunkSweep& c) {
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

// Force and torque summed on one particle.
struct Load {
  double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
};

}  // namespace tapdecay::dem::box3d_detail
