// Discrete convolutions of cell fields with position kernels on a CellGrid, by FFT or by direct
// sum (docs/bsr.md, "2D/3D kernel sums by FFT").
//
//   out_o(x_i) = sum over the terms (t, f) of output o of  sum_j K_t(x_i - x_j) S_f(x_j),
//
// j over the grid's cells, their periodic copies and their mirror images (cell_grid.hpp), the
// kernels K_t sampled at the offsets of cell centres within the reach K_a (kernel_reach). Both
// methods compute this same finite sum; they differ by round-off only.
//
// fft: FFTW real-to-complex transforms on a box per axis of
//   periodic axes:     the n cells themselves, no padding (the circular convolution is the
//                      periodic sum);
//   vacuum and mirror: the output window [lo, hi) extended by K_a on both sides, where mirror
//                      images or zeros (vacuum) are written, then zero-padded to a length
//                      L >= hi - lo + 2 K_a with prime factors 2, 3, 5 only (a factor 7 made
//                      the transforms 25 % slower, docs/bsr.md), so that no output sees the
//                      circular wrap.
// Each source is transformed once, each output is one inverse transform of the sum of its terms'
// products (the kernel spectra are computed once per box). Plans and spectra are made once per box
// size and reused; the planner calls are serialised by fftw_planner_mutex() (FFTW's planner is not
// thread-safe). One GridConvolution must not be used by two threads at once.
// direct: the same sum as a stencil over the non-zero kernel samples (the reference, and cheaper
// for small grids).
//
// Work only where needed: a Window restricts the outputs to a box of cells (material_window(): the
// bounding box of the cells where a mask is non-zero, e.g. rho, plus a margin), and the FFT box is
// sized to it; outputs outside the window are 0. Sources must be given on the whole grid; those
// farther than the reach from the window do not enter.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "tapdecay/bsr/grid/cell_grid.hpp"

namespace tapdecay::bsr::grid {

// The one mutex around FFTW's planner for the whole program (sweeps run engines in threads; the
// bridge's coarse-graining plans under it too).
std::mutex& fftw_planner_mutex();

// A real function of the offset s = x - z (m); only its samples at cell-centre offsets within the
// reach are used, so it should vanish for |s| >= radius.
using PositionKernel = std::function<double(const Vec& s)>;

// A field entering the sums: one value per cell of the grid, and its parity under the reflection
// of each axis (the mirror image carries parity[a] * value for each axis a reflected; e.g. -1 for
// the a-component of a momentum, +1 for a density).
struct SourceField {
  std::span<const double> values;
  std::array<int, 3> parity{1, 1, 1};
};

// One term of an output: kernel t convolved with source f.
struct Term {
  std::size_t kernel = 0, source = 0;
};

enum class Method { fft, direct };

// FFTW_ESTIMATE (the default) picks its algorithm by rule: the same plan, hence bit-identical
// results, on every run; FFTW_MEASURE times candidates at planning (and overwrites the buffers
// while doing so), which can pick a different algorithm, and round-off, from run to run.
enum class PlanRigour { estimate, measure };

// Output cells [lo_a, hi_a) per axis; empty: nothing to compute.
struct Window {
  std::array<std::size_t, 3> lo{0, 0, 0}, hi{0, 0, 0};
  bool empty() const { return hi[0] <= lo[0] || hi[1] <= lo[1] || hi[2] <= lo[2]; }
  std::size_t size() const {
    return empty() ? 0 : (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
  }
};

// Counters of what apply() did (for the benches and the tests of the window).
struct ConvolutionStats {
  std::size_t transforms = 0;        // forward + inverse FFTs executed
  std::size_t plans = 0;             // FFT boxes planned (each: two plans and the kernel spectra)
  std::array<long, 3> box{0, 0, 0};  // the last FFT box's lengths
};

class GridConvolution {
 public:
  // Validates the grid for the radius (validate(), InputError); kernels sampled here.
  GridConvolution(const CellGrid& grid, double radius, std::vector<PositionKernel> kernels,
                  PlanRigour rigour = PlanRigour::estimate);
  ~GridConvolution();
  GridConvolution(const GridConvolution&) = delete;
  GridConvolution& operator=(const GridConvolution&) = delete;

  const CellGrid& grid() const;
  std::array<long, 3> reach() const;
  // Non-zero samples of kernel t (the direct method's work per output cell and term).
  std::size_t stencil_size(std::size_t t) const;

  Window whole() const;
  // Bounding box of the cells with mask != 0, grown by margin cells on non-periodic axes (clipped
  // to the grid); periodic axes are always whole. Empty when the mask is all 0.
  Window material_window(std::span<const double> mask, std::size_t margin = 0) const;

  // results[o] (resized to the grid) := the sum of output o's terms in the window, 0 elsewhere.
  void apply(Method method, std::span<const SourceField> sources,
             std::span<const std::vector<Term>> outputs, std::span<std::vector<double>> results,
             const Window& window);

  const ConvolutionStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The smallest m >= n whose prime factors are 2, 3 and 5 (FFTW's fastest sizes; measured: 64 x 64
// x 72 in 20 ms against 64 x 64 x 70 in 27 ms, docs/bsr.md).
long fft_size(long n);

}  // namespace tapdecay::bsr::grid
