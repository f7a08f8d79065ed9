// The 1D kernel of a laterally uniform 2D/3D state (tests/bsr/test_grid_eulerian.cpp and
// test_grid_tap.cpp): the 2D/3D pair kernel summed over the lateral cell offsets, pair by pair.
#pragma once

#include <array>

#include "tapdecay/bsr/grid/kernel_sum.hpp"
#include "tapdecay/bsr/kernel.hpp"

namespace tapdecay::bsr::grid {

// The 1D kernel whose equations a laterally uniform 2D/3D state obeys: the z force of the radial
// 2D/3D kernel summed over the lateral cell offsets of the grid, times the lateral cell area,
//   Theta_1(s, w) = h_x (h_y) sum_q Theta_z((q h_lat, s), (0, w)),  phi_1 likewise,
// computed here pair by pair from RadialPairKernel (not by the FFT).
template <class K>
struct LateralSum {
  static constexpr KernelKind kind = KernelKind::pair;
  RadialPairKernel<K> k;
  CellGrid g;
  std::array<long, 3> reach;
  LateralSum(const K& s, const CellGrid& grid)
      : k(s), g(grid), reach(kernel_reach(grid, s.capabilities().radius)) {}
  Capabilities capabilities() const { return {kind, k.radius(), false, true, k.dissipative()}; }
  template <class F>
  double lateral(double s, const F& f) const {
    const int z = g.dim - 1;
    const long ky = g.dim == 3 ? reach[1] : 0;
    double t = 0.0;
    for (long q0 = -reach[0]; q0 <= reach[0]; ++q0)
      for (long q1 = -ky; q1 <= ky; ++q1) {
        Vec v{static_cast<double>(q0) * g.spacing[0], 0.0, 0.0};
        if (g.dim == 3) v[1] = static_cast<double>(q1) * g.spacing[1];
        v[z] = s;
        t += f(v);
      }
    return t * g.cell_volume() / g.spacing[z];
  }
  double theta(double s, double w, double = 0.0, double = 0.0) const {
    const int z = g.dim - 1;
    return lateral(s, [&](const Vec& v) {
      Vec wv{0.0, 0.0, 0.0};
      wv[z] = w;
      return k.theta(v, wv)[z];
    });
  }
  double theta_viscous(double s, double w, double = 0.0, double = 0.0) const {
    return theta(s, w) - theta(s, 0.0);
  }
  double pair_potential(double s) const {
    return lateral(s, [&](const Vec& v) { return k.potential(v); });
  }
};

}  // namespace tapdecay::bsr::grid
