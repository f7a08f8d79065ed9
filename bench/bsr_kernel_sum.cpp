// The 2D/3D kernel sum (include/tapdecay/bsr/grid/kernel_sum.hpp): FFT against the direct sums in
// one run (docs/bsr.md, "2D/3D kernel sums by FFT").
//
// pure_bsr (steel, d = 5 mm, eps = 0.9) on n^3 cells, periodic in x and y, a mirror base and vacuum
// above (the box3d scene), a random dense state (every cell filled, so the material window is the
// whole grid), cells of d/4 (reach 3 cells) and d/8 (reach 7). Per size: the wall time of one force
// evaluation (this thread's CPU time, the minimum over repeats) by FFT (FFTW_ESTIMATE and
// FFTW_MEASURE plans, planning excluded and timed apart), by the direct stencil and pair by pair,
// the largest relative difference FFT - direct, and the FFT time per cell and per log2 of the box
// (flat for n log n). Then the material window: one conservative convolution on a tall box whose
// lower quarter holds the material, with the FFT box sized to the material and to the whole grid.
//
//   build/bench/tapdecay_bsr_kernel_sum [max_n]   > bench/results/bsr_kernel_sum.txt
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <vector>

#include "tapdecay/bsr/grid/density_sum.hpp"
#include "tapdecay/bsr/grid/kernel_sum.hpp"
#include "tapdecay/bsr/kernels/pure_bsr.hpp"
#include "tapdecay/core/physics.hpp"

using namespace tapdecay;
using namespace tapdecay::bsr;
using namespace tapdecay::bsr::grid;

namespace {

constexpr double kD = 0.005;

PureBsr kernel() {
  const Material m{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
  return PureBsr(PureBsr::Parameters::from_material(m));
}

struct State {
  std::vector<double> rho;
  std::array<std::vector<double>, 3> u;
  explicit State(const CellGrid& g) {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> uni(0.5, 1.5);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double rho_c = sphere_mass(kD, 7850.0) / (kD * kD * kD);
    rho.resize(g.size());
    for (double& r : rho) r = rho_c * uni(rng);
    for (int a = 0; a < 3; ++a) {
      u[a].resize(g.size());
      for (double& v : u[a]) v = normal(rng);
    }
  }
  CellState view() const { return {rho, {u[0], u[1], u[2]}}; }
};

// This thread's CPU time, s: on the shared sandbox the wall time is mostly other jobs' (a 75 s
// wall-clock run used 5 s of CPU), and every path here runs on one thread.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The minimum CPU time of f over repeats (at least one, until 0.3 s are spent).
template <class F>
double best_time(F&& f) {
  double best = 1e300, spent = 0.0;
  for (int r = 0; r < 20 && (r == 0 || spent < 0.3); ++r) {
    const double t0 = cpu_seconds();
    f();
    const double t = cpu_seconds() - t0;
    best = std::min(best, t), spent += t;
  }
  return best;
}

double relative_difference(const VectorField& a, const VectorField& b) {
  double diff = 0.0, peak = 0.0;
  for (int c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < b[c].size(); ++i) {
      diff = std::max(diff, std::abs(a[c][i] - b[c][i]));
      peak = std::max(peak, std::abs(b[c][i]));
    }
  return diff / peak;
}

CellGrid box(std::array<std::size_t, 3> n, double h) {
  return box_grid(n, {h, h, h},
                  {{{Side::periodic, Side::periodic},
                    {Side::periodic, Side::periodic},
                    {Side::mirror, Side::vacuum}}});
}

void size_sweep(std::size_t max_n) {
  std::printf(
      "# forces of pure_bsr (spring + normal dashpot): 4 forward + 9 inverse FFTs per call\n");
  std::printf("%6s %4s %8s %5s %11s %11s %11s %11s %11s %11s %10s %9s %12s\n", "n", "K", "cells",
              "box_z", "plan_est_s", "plan_meas_s", "fft_est_s", "fft_meas_s", "direct_s",
              "pairwise_s", "direct/fft", "rel_diff", "fft_ns/c/lg");
  for (double cells_per_d : {4.0, 8.0}) {
    for (std::size_t n : {8, 12, 16, 24, 32, 48, 64, 96, 128}) {
      if (n > max_n || (cells_per_d > 4.0 && n > 64)) continue;
      const double h = kD / cells_per_d;
      if (static_cast<double>(n) * h < 2.0 * kD) continue;  // periodic box below the support
      const CellGrid g = box({n, n, n}, h);
      const State st(g);
      const double p0 = cpu_seconds();
      PairKernelSum<PureBsr> est(kernel(), g, PlanRigour::estimate);
      VectorField fe, fm, fd, fp;
      est.forces(Method::fft, st.view(), fe);  // plans the box
      const double plan_est = cpu_seconds() - p0;
      const long k = est.convolution().reach()[0];
      const double stencil = std::pow(2.0 * static_cast<double>(k) + 1.0, 3);
      // FFTW_MEASURE plans (tens of seconds at 128^3) and the direct sums only up to 64^3 or where
      // they take seconds, not minutes.
      double plan_meas = std::nan(""), t_meas = std::nan(""), t_dir = std::nan("");
      if (n <= 64) {
        const double p1 = cpu_seconds();
        PairKernelSum<PureBsr> meas(kernel(), g, PlanRigour::measure);
        meas.forces(Method::fft, st.view(), fm);
        plan_meas = cpu_seconds() - p1;
        t_meas = best_time([&] { meas.forces(Method::fft, st.view(), fm); });
      }
      const double t_est = best_time([&] { est.forces(Method::fft, st.view(), fe); });
      if (n <= 64 || static_cast<double>(g.size()) * stencil < 2e9)
        t_dir = best_time([&] { est.forces(Method::direct, st.view(), fd); });
      // Pair by pair only where it takes seconds, not minutes.
      const bool pairwise = static_cast<double>(g.size()) * stencil < 3e8;
      const double t_pair =
          pairwise ? best_time([&] { est.forces_pointwise(st.view(), fp); }) : std::nan("");
      double diff = std::nan("");
      if (!std::isnan(t_dir)) diff = relative_difference(fe, fd);
      if (!std::isnan(t_dir) && !std::isnan(t_meas))
        diff = std::max(diff, relative_difference(fm, fd));
      const std::array<long, 3> b = est.convolution().stats().box;
      const double box_cells = static_cast<double>(b[0] * b[1] * b[2]);
      std::printf(
          "%6zu %4ld %8zu %5ld %11.4f %11.4f %11.5f %11.5f %11.5f %11.5f %10.1f %9.1e %12.2f\n", n,
          k, g.size(), b[2], plan_est, plan_meas, t_est, t_meas, t_dir, t_pair, t_dir / t_est, diff,
          1e9 * t_est / (box_cells * std::log2(box_cells)));
      std::fflush(stdout);
    }
  }
}

// One conservative convolution (G_z * m) on a 32 x 32 x 128 box with material in z < 32.
void material_window() {
  const CellGrid g = box({32, 32, 128}, kD / 4);
  const RadialPairKernel<PureBsr> k(kernel());
  GridConvolution conv(g, k.radius(), {[&k](const Vec& s) { return k.conservative(s, 2); }});
  State st(g);
  for (std::size_t c = 0; c < g.size(); ++c)
    if (g.index(c)[2] >= 32) st.rho[c] = 0.0;
  const std::vector<SourceField> src{{st.rho, {1, 1, 1}}};
  const std::vector<std::vector<Term>> terms{{{0, 0}}};
  std::vector<std::vector<double>> out(1), out_whole(1);
  const Window w = conv.material_window(st.rho), all = conv.whole();
  conv.apply(Method::fft, src, terms, out, w);
  const std::array<long, 3> bw = conv.stats().box;
  conv.apply(Method::fft, src, terms, out_whole, all);
  const std::array<long, 3> ba = conv.stats().box;
  const double t_w = best_time([&] { conv.apply(Method::fft, src, terms, out, w); });
  const double t_a = best_time([&] { conv.apply(Method::fft, src, terms, out_whole, all); });
  double diff = 0.0, peak = 0.0;
  for (std::size_t c = 0; c < g.size(); ++c)
    if (st.rho[c] != 0.0)
      diff = std::max(diff, std::abs(out[0][c] - out_whole[0][c])),
      peak = std::max(peak, std::abs(out_whole[0][c]));
  std::printf("\n# material window: 32 x 32 x 128 cells (d/4), material in the lowest 32 layers\n");
  std::printf("%-22s %14s %10s\n", "fft box", "box", "time_s");
  std::printf("%-22s %4ld x%3ld x%4ld %10.5f\n", "sized to the material", bw[0], bw[1], bw[2], t_w);
  std::printf("%-22s %4ld x%3ld x%4ld %10.5f\n", "whole grid", ba[0], ba[1], ba[2], t_a);
  std::printf("speed-up %.2f, largest relative difference on the material %.1e\n", t_a / t_w,
              diff / peak);
}

// density_aware (3D units: rho_c = 0.8 m/d^3, K = k_n/d, mu = zeta_n/d) at d/4: rho_bar, then the
// pressure and Morris viscosity, FFT against the direct stencil.
void density_sweep(std::size_t max_n) {
  const Material mat{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
  const NormalContact c = pair_contact(mat);
  DensityAware::Parameters p = DensityAware::Parameters::from_material(mat);
  p.close_packing_density = 0.8 * mat.mass / (kD * kD * kD);
  p.modulus = c.stiffness / kD;
  p.viscosity = c.damping / kD;
  std::printf("\n# forces of density_aware (3D), d/4 cells: 11 forward, 15 inverse FFTs\n");
  std::printf("%6s %4s %8s %11s %11s %10s %9s\n", "n", "K", "cells", "fft_est_s", "direct_s",
              "direct/fft", "rel_diff");
  for (std::size_t n : {8, 16, 32, 64}) {
    if (n > max_n) continue;
    const CellGrid g = box({n, n, n}, kD / 4);
    const State st(g);
    DensityAwareSum sum{DensityAware(p), g};
    VectorField fe, fd;
    sum.forces(Method::fft, st.view(), fe);
    const double t_fft = best_time([&] { sum.forces(Method::fft, st.view(), fe); });
    const double t_dir = best_time([&] { sum.forces(Method::direct, st.view(), fd); });
    std::printf("%6zu %4ld %8zu %11.5f %11.5f %10.1f %9.1e\n", n, sum.convolution().reach()[0],
                g.size(), t_fft, t_dir, t_dir / t_fft, relative_difference(fe, fd));
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t max_n = argc > 1 ? static_cast<std::size_t>(std::atol(argv[1])) : 128;
  size_sweep(max_n);
  density_sweep(max_n);
  material_window();
  return 0;
}
