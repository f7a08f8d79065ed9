// The collisional_eulerian kernel on the Eulerian grid (docs/bsr.md, "collisional_eulerian:
// measured"): the two-body and the base restitution against eps at d/8, d/16, d/32 against the
// closed form (= eps), for first-order and MUSCL fluxes.
//
//   build/bench/tapdecay_bsr_eulerian_collisional > bench/results/bsr_eulerian_collisional.txt
#include <cstdio>
#include <initializer_list>

#include "tapdecay/bsr/eulerian_collisional_checks.hpp"
#include "tapdecay/core/physics.hpp"

namespace {

using namespace tapdecay;
using namespace tapdecay::bsr;

CollisionalEulerian kernel(double eps) {
  const double d = 0.005;
  const Material m{sphere_mass(d, 7850.0), d, eps, eps, 1e-5};
  return CollisionalEulerian(CollisionalEulerian::Parameters::from_material(m));
}

const char* name(Reconstruction r) {
  return r == Reconstruction::muscl ? "muscl" : "first_order";
}

}  // namespace

int main() {
  std::printf("# restitution: steel d = 5 mm, t_c = 1e-5 s, v0 = 1 m/s, no gravity, rtol 1e-10\n");
  std::printf(
      "| eps | cells per d | fluxes | pair e | pair e/eps - 1 | base e | base e/eps - 1 |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (double eps : {0.5, 0.9, 0.98, 1.0})
    for (Reconstruction r : {Reconstruction::first_order, Reconstruction::muscl})
      for (int per_d : {8, 16, 32}) {
        const CollisionalEulerian k = kernel(eps);
        const auto p = eulerian_collision(k, per_d, r, false, 1.0);
        const auto b = eulerian_collision(k, per_d, r, true, 1.0);
        std::printf("| %.2f | %d | %s | %.6f | %+.2e | %.6f | %+.2e |\n", eps, per_d, name(r),
                    p.restitution, p.restitution / k.contacts().pair_restitution() - 1.0,
                    b.restitution, b.restitution / k.contacts().wall_restitution() - 1.0);
        std::fflush(stdout);
      }
  return 0;
}
