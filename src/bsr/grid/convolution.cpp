// Convolutions of cell fields by FFT or direct sum (include/tapdecay/bsr/grid/convolution.hpp).
#include "tapdecay/bsr/grid/convolution.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <new>
#include <stdexcept>

#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr::grid {

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

long fft_size(long n) {
  for (long m = std::max(n, 1L);; ++m) {
    long r = m;
    for (long p : {2L, 3L, 5L})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

namespace {

struct Sample {
  std::array<long, 3> q{0, 0, 0};  // offset x_i - x_j in cells
  double value = 0.0;
};

// Which cell (and which reflections) each position of a box along one axis stands for.
struct AxisMap {
  std::vector<long> cell;       // -1: nothing there (vacuum or zero padding)
  std::vector<char> reflected;  // 1: a mirror image
};

// Positions p in [0, len) of a box starting at extended index start; positions at or beyond need
// are zero padding.
AxisMap axis_map(const CellGrid& g, int a, long start, long len, long need) {
  AxisMap m;
  m.cell.assign(static_cast<std::size_t>(len), -1);
  m.reflected.assign(static_cast<std::size_t>(len), 0);
  if (a >= g.dim) {
    m.cell[0] = 0;
    return m;
  }
  const long n = static_cast<long>(g.cells[a]);
  for (long p = 0; p < std::min(len, need); ++p) {
    long e = start + p;
    char refl = 0;
    if (g.periodic(a)) {
      e = ((e % n) + n) % n;
    } else if (e < 0 || e >= n) {
      if (g.sides[a][e < 0 ? 0 : 1] != Side::mirror) continue;
      e = e < 0 ? -1 - e : 2 * n - 1 - e;
      if (e < 0 || e >= n) continue;
      refl = 1;
    }
    m.cell[static_cast<std::size_t>(p)] = e;
    m.reflected[static_cast<std::size_t>(p)] = refl;
  }
  return m;
}

// Writes a source into a box (row-major, lengths len) through the axis maps.
void fill_box(const CellGrid& g, const std::array<AxisMap, 3>& maps, const std::array<long, 3>& len,
              const SourceField& src, double* out) {
  std::size_t f = 0;
  for (long p0 = 0; p0 < len[0]; ++p0) {
    const long c0 = maps[0].cell[static_cast<std::size_t>(p0)];
    const double s0 = maps[0].reflected[static_cast<std::size_t>(p0)] ? src.parity[0] : 1.0;
    for (long p1 = 0; p1 < len[1]; ++p1) {
      const long c1 = maps[1].cell[static_cast<std::size_t>(p1)];
      const double s1 = s0 * (maps[1].reflected[static_cast<std::size_t>(p1)] ? src.parity[1] : 1);
      if (c0 < 0 || c1 < 0) {
        std::fill(out + f, out + f + len[2], 0.0);
        f += static_cast<std::size_t>(len[2]);
        continue;
      }
      const std::size_t row =
          (static_cast<std::size_t>(c0) * g.cells[1] + static_cast<std::size_t>(c1)) * g.cells[2];
      for (long p2 = 0; p2 < len[2]; ++p2, ++f) {
        const long c2 = maps[2].cell[static_cast<std::size_t>(p2)];
        if (c2 < 0) {
          out[f] = 0.0;
          continue;
        }
        const double s = s1 * (maps[2].reflected[static_cast<std::size_t>(p2)] ? src.parity[2] : 1);
        out[f] = s * src.values[row + static_cast<std::size_t>(c2)];
      }
    }
  }
}

// The FFT box of one size: buffers, the two plans and the kernels' spectra.
struct FftBox {
  std::array<long, 3> len{1, 1, 1};
  std::size_t total = 0, ctotal = 0;
  double* real = nullptr;
  fftw_complex* acc = nullptr;
  std::vector<fftw_complex*> kernel_spectra, source_spectra;
  fftw_plan fwd = nullptr, bwd = nullptr;

  FftBox(int dim, const std::array<long, 3>& l, PlanRigour rigour) : len(l) {
    total = static_cast<std::size_t>(len[0] * len[1] * len[2]);
    const long last = len[dim - 1];
    ctotal = total / static_cast<std::size_t>(last) * static_cast<std::size_t>(last / 2 + 1);
    real = fftw_alloc_real(total);
    acc = fftw_alloc_complex(ctotal);
    if (!real || !acc) {
      release();
      throw std::bad_alloc();
    }
    int dims[3];
    for (int a = 0; a < dim; ++a) dims[a] = static_cast<int>(len[a]);
    const unsigned flags = rigour == PlanRigour::measure ? FFTW_MEASURE : FFTW_ESTIMATE;
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    fwd = fftw_plan_dft_r2c(dim, dims, real, acc, flags);
    bwd = fftw_plan_dft_c2r(dim, dims, acc, real, flags);
    if (!fwd || !bwd) {
      release_plans();
      release();
      throw std::runtime_error("kernel sum FFT: FFTW could not plan the box");
    }
  }
  ~FftBox() {
    {
      std::lock_guard<std::mutex> lock(fftw_planner_mutex());
      release_plans();
    }
    release();
  }
  FftBox(const FftBox&) = delete;
  FftBox& operator=(const FftBox&) = delete;

  fftw_complex* new_spectrum() {
    fftw_complex* s = fftw_alloc_complex(ctotal);
    if (!s) throw std::bad_alloc();
    return s;
  }
  void release_plans() {
    if (fwd) fftw_destroy_plan(fwd);
    if (bwd) fftw_destroy_plan(bwd);
    fwd = bwd = nullptr;
  }
  void release() {
    fftw_free(real);
    fftw_free(acc);
    for (fftw_complex* s : kernel_spectra) fftw_free(s);
    for (fftw_complex* s : source_spectra) fftw_free(s);
    real = nullptr, acc = nullptr;
    kernel_spectra.clear(), source_spectra.clear();
  }
};

}  // namespace

struct GridConvolution::Impl {
  CellGrid g;
  double radius = 0.0;
  std::array<long, 3> reach{0, 0, 0};
  PlanRigour rigour = PlanRigour::estimate;
  std::vector<std::vector<Sample>> samples;  // per kernel, the non-zero ones
  std::map<std::array<long, 3>, std::unique_ptr<FftBox>> boxes;
  std::vector<std::vector<double>> ghost;  // the direct method's source boxes
  std::vector<double> window_acc;
  ConvolutionStats stats;

  FftBox& box(const std::array<long, 3>& len);
  void apply_fft(std::span<const SourceField> sources, std::span<const std::vector<Term>> outputs,
                 std::span<std::vector<double>> results, const Window& w);
  void apply_direct(std::span<const SourceField> sources,
                    std::span<const std::vector<Term>> outputs,
                    std::span<std::vector<double>> results, const Window& w);
};

GridConvolution::GridConvolution(const CellGrid& grid, double radius,
                                 std::vector<PositionKernel> kernels, PlanRigour rigour)
    : impl_(std::make_unique<Impl>()) {
  validate(grid, radius);
  Impl& m = *impl_;
  m.g = grid;
  for (int a = grid.dim; a < 3; ++a) m.g.cells[a] = 1;
  m.radius = radius;
  m.reach = kernel_reach(m.g, radius);
  m.rigour = rigour;
  const std::array<long, 3>& k = m.reach;
  for (const PositionKernel& kernel : kernels) {
    std::vector<Sample> s;
    for (long q0 = -k[0]; q0 <= k[0]; ++q0)
      for (long q1 = -k[1]; q1 <= k[1]; ++q1)
        for (long q2 = -k[2]; q2 <= k[2]; ++q2) {
          const std::array<long, 3> q{q0, q1, q2};
          Vec x{0.0, 0.0, 0.0};
          for (int a = 0; a < m.g.dim; ++a) x[a] = static_cast<double>(q[a]) * m.g.spacing[a];
          const double v = kernel(x);
          if (v != 0.0) s.push_back({q, v});
        }
    m.samples.push_back(std::move(s));
  }
}

GridConvolution::~GridConvolution() = default;

const CellGrid& GridConvolution::grid() const {
  return impl_->g;
}
std::array<long, 3> GridConvolution::reach() const {
  return impl_->reach;
}
std::size_t GridConvolution::stencil_size(std::size_t t) const {
  return impl_->samples.at(t).size();
}
const ConvolutionStats& GridConvolution::stats() const {
  return impl_->stats;
}

Window GridConvolution::whole() const {
  Window w;
  w.hi = impl_->g.cells;
  return w;
}

Window GridConvolution::material_window(std::span<const double> mask, std::size_t margin) const {
  const CellGrid& g = impl_->g;
  if (mask.size() != g.size())
    throw std::invalid_argument("kernel sum: the mask must have one value per cell");
  Window w;
  w.lo = g.cells;
  bool any = false;
  for (std::size_t c = 0; c < g.size(); ++c) {
    if (mask[c] == 0.0) continue;
    any = true;
    const std::array<std::size_t, 3> i = g.index(c);
    for (int a = 0; a < 3; ++a)
      w.lo[a] = std::min(w.lo[a], i[a]), w.hi[a] = std::max(w.hi[a], i[a] + 1);
  }
  if (!any) return Window{};
  for (int a = 0; a < 3; ++a) {
    if (a >= g.dim || g.periodic(a)) {
      w.lo[a] = 0, w.hi[a] = g.cells[a];
      continue;
    }
    w.lo[a] = w.lo[a] > margin ? w.lo[a] - margin : 0;
    w.hi[a] = std::min(g.cells[a], w.hi[a] + margin);
  }
  return w;
}

void GridConvolution::apply(Method method, std::span<const SourceField> sources,
                            std::span<const std::vector<Term>> outputs,
                            std::span<std::vector<double>> results, const Window& window) {
  const CellGrid& g = impl_->g;
  if (results.size() != outputs.size())
    throw std::invalid_argument("kernel sum: one result per output");
  for (const SourceField& s : sources)
    if (s.values.size() != g.size())
      throw std::invalid_argument("kernel sum: a source must have one value per cell");
  for (const std::vector<Term>& o : outputs)
    for (const Term& t : o)
      if (t.kernel >= impl_->samples.size() || t.source >= sources.size())
        throw std::invalid_argument(
            "kernel sum: a term names a kernel or source that is not there");
  for (std::vector<double>& r : results) r.assign(g.size(), 0.0);
  if (window.empty()) return;
  if (method == Method::fft)
    impl_->apply_fft(sources, outputs, results, window);
  else
    impl_->apply_direct(sources, outputs, results, window);
}

FftBox& GridConvolution::Impl::box(const std::array<long, 3>& len) {
  auto it = boxes.find(len);
  if (it != boxes.end()) return *it->second;
  auto b = std::make_unique<FftBox>(g.dim, len, rigour);
  // The kernels wrapped onto the box (offset q at position q mod L), transformed once.
  for (const std::vector<Sample>& kernel : samples) {
    std::fill(b->real, b->real + b->total, 0.0);
    for (const Sample& s : kernel) {
      std::array<long, 3> p{0, 0, 0};
      for (int a = 0; a < 3; ++a) p[a] = ((s.q[a] % len[a]) + len[a]) % len[a];
      b->real[static_cast<std::size_t>((p[0] * len[1] + p[1]) * len[2] + p[2])] += s.value;
    }
    fftw_complex* spec = b->new_spectrum();
    b->kernel_spectra.push_back(spec);
    fftw_execute_dft_r2c(b->fwd, b->real, spec);
    ++stats.transforms;
  }
  ++stats.plans;
  return *boxes.emplace(len, std::move(b)).first->second;
}

void GridConvolution::Impl::apply_fft(std::span<const SourceField> sources,
                                      std::span<const std::vector<Term>> outputs,
                                      std::span<std::vector<double>> results, const Window& w) {
  std::array<long, 3> start{0, 0, 0}, len{1, 1, 1}, need{1, 1, 1};
  for (int a = 0; a < g.dim; ++a) {
    if (g.periodic(a)) {
      len[a] = need[a] = static_cast<long>(g.cells[a]);
      continue;
    }
    start[a] = static_cast<long>(w.lo[a]) - reach[a];
    need[a] = static_cast<long>(w.hi[a] - w.lo[a]) + 2 * reach[a];
    len[a] = fft_size(need[a]);
  }
  FftBox& b = box(len);
  stats.box = len;
  const std::array<AxisMap, 3> maps{axis_map(g, 0, start[0], len[0], need[0]),
                                    axis_map(g, 1, start[1], len[1], need[1]),
                                    axis_map(g, 2, start[2], len[2], need[2])};
  while (b.source_spectra.size() < sources.size()) b.source_spectra.push_back(b.new_spectrum());
  for (std::size_t f = 0; f < sources.size(); ++f) {
    fill_box(g, maps, len, sources[f], b.real);
    fftw_execute_dft_r2c(b.fwd, b.real, b.source_spectra[f]);
    ++stats.transforms;
  }
  const double scale = 1.0 / static_cast<double>(b.total);  // FFTW's transforms are unscaled
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    for (std::size_t i = 0; i < b.ctotal; ++i) b.acc[i][0] = b.acc[i][1] = 0.0;
    for (const Term& t : outputs[o]) {
      const fftw_complex* k = b.kernel_spectra[t.kernel];
      const fftw_complex* s = b.source_spectra[t.source];
      for (std::size_t i = 0; i < b.ctotal; ++i) {
        b.acc[i][0] += (k[i][0] * s[i][0] - k[i][1] * s[i][1]) * scale;
        b.acc[i][1] += (k[i][0] * s[i][1] + k[i][1] * s[i][0]) * scale;
      }
    }
    fftw_execute_dft_c2r(b.bwd, b.acc, b.real);  // c2r destroys acc: rebuilt for each output
    ++stats.transforms;
    std::vector<double>& r = results[o];
    for (std::size_t i0 = w.lo[0]; i0 < w.hi[0]; ++i0)
      for (std::size_t i1 = w.lo[1]; i1 < w.hi[1]; ++i1) {
        const long p0 = static_cast<long>(i0) - start[0], p1 = static_cast<long>(i1) - start[1];
        const double* src = b.real + (p0 * len[1] + p1) * len[2];
        double* dst = r.data() + g.flat(i0, i1, 0);
        for (std::size_t i2 = w.lo[2]; i2 < w.hi[2]; ++i2)
          dst[i2] = src[static_cast<long>(i2) - start[2]];
      }
  }
}

void GridConvolution::Impl::apply_direct(std::span<const SourceField> sources,
                                         std::span<const std::vector<Term>> outputs,
                                         std::span<std::vector<double>> results, const Window& w) {
  // Every axis (periodic ones included) gets a ghost layer of K_a cells, so the stencil never
  // wraps: output cell i reads the source box at i - lo + K - q.
  std::array<long, 3> start{0, 0, 0}, len{1, 1, 1}, win{1, 1, 1};
  for (int a = 0; a < 3; ++a) {
    win[a] = static_cast<long>(w.hi[a] - w.lo[a]);
    start[a] = static_cast<long>(w.lo[a]) - reach[a];
    len[a] = win[a] + 2 * reach[a];
  }
  const std::array<AxisMap, 3> maps{axis_map(g, 0, start[0], len[0], len[0]),
                                    axis_map(g, 1, start[1], len[1], len[1]),
                                    axis_map(g, 2, start[2], len[2], len[2])};
  const std::size_t total = static_cast<std::size_t>(len[0] * len[1] * len[2]);
  ghost.resize(sources.size());
  for (std::size_t f = 0; f < sources.size(); ++f) {
    ghost[f].resize(total);
    fill_box(g, maps, len, sources[f], ghost[f].data());
  }
  window_acc.resize(w.size());
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    std::fill(window_acc.begin(), window_acc.end(), 0.0);
    for (const Term& t : outputs[o])
      for (const Sample& s : samples[t.kernel]) {
        const double v = s.value;
        for (long i0 = 0; i0 < win[0]; ++i0)
          for (long i1 = 0; i1 < win[1]; ++i1) {
            const double* src =
                ghost[t.source].data() +
                ((i0 + reach[0] - s.q[0]) * len[1] + (i1 + reach[1] - s.q[1])) * len[2] +
                (reach[2] - s.q[2]);
            double* dst = window_acc.data() + (i0 * win[1] + i1) * win[2];
            for (long i2 = 0; i2 < win[2]; ++i2) dst[i2] += v * src[i2];
          }
      }
    std::vector<double>& r = results[o];
    for (long i0 = 0; i0 < win[0]; ++i0)
      for (long i1 = 0; i1 < win[1]; ++i1) {
        const double* src = window_acc.data() + (i0 * win[1] + i1) * win[2];
        double* dst = r.data() + g.flat(w.lo[0] + static_cast<std::size_t>(i0),
                                        w.lo[1] + static_cast<std::size_t>(i1), w.lo[2]);
        std::copy(src, src + win[2], dst);
      }
  }
}

}  // namespace tapdecay::bsr::grid
