// Coarse-graining cost, direct sum against the FFT path (docs/bridge.md), on full 3D grids:
// N random particles in a unit box, Lucy kernel of width w, grid spacing h = w/2, one field set
// (rho, j, sigma, T). Prints wall time of each path and the largest density difference.
//
// Sample run:
//   build/bench/tapdecay_cg_fft            # N = 1e3 .. 1e5, w = 0.05
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "tapdecay/bridge/coarse_grain.hpp"

using namespace tapdecay::bridge;

int main() {
  const double w = 0.05, h = w / 2;
  const Kernel k(KernelShape::lucy, 3, w);
  UniformGrid g;
  g.dim = 3;
  for (int a = 0; a < 3; ++a)
    g.origin[a] = 0.0, g.spacing[a] = h, g.count[a] = static_cast<std::size_t>(1.0 / h) + 1;
  std::printf("3D Lucy, w = %g, grid %zu^3 nodes (h = w/2)\n", w, g.count[0]);
  std::printf("%8s %12s %12s %16s\n", "N", "direct [s]", "fft [s]", "max|drho|/max rho");
  for (int n : {1000, 10000, 100000}) {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> nv(0.0, 1.0);
    Particles p;
    p.dim = 3;
    for (int i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) p.x.push_back(u(rng)), p.v.push_back(nv(rng));
      p.m.push_back(1.0);
    }
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    const Fields d = grid_fields(p, k, g);
    const auto t1 = clock::now();
    const Fields f = grid_fields_fft(p, k, g);
    const auto t2 = clock::now();
    double err = 0, peak = 0;
    for (std::size_t i = 0; i < g.size(); ++i)
      err = std::max(err, std::abs(f.density[i] - d.density[i])),
      peak = std::max(peak, d.density[i]);
    std::printf("%8d %12.3f %12.3f %16.3e\n", n, std::chrono::duration<double>(t1 - t0).count(),
                std::chrono::duration<double>(t2 - t1).count(), err / peak);
  }
  return 0;
}
