// The collisional kernel's restitution against eps at 1, 2, 4, 8 (and more) nodes per particle
// (docs/bsr.md, "collisional: measured"): two bodies meeting at a relative speed v_0, and one body
// on the fixed base, without gravity, integrated by CVODE (bdf_band, rtol 1e-10) until the contact
// has opened (bsr/restitution.hpp); the restitution is the ratio of the bodies' centre-of-mass
// velocities after and before. The reference is the closed form of a rigid pair
// (kernels/collisional.hpp), which equals eps by construction of the damping. Also printed: the
// contact time and the fraction of the kinetic energy left in the bodies' internal vibration.
//
//   build/bench/tapdecay_bsr_restitution [--rigidity R] [--nodes 1,2,4,8] > bench/results/...
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tapdecay/bsr/restitution.hpp"
#include "tapdecay/core/physics.hpp"

namespace {

using namespace tapdecay;
using namespace tapdecay::bsr;

std::vector<int> parse_list(const char* s) {
  std::vector<int> out;
  for (const char* p = s; *p;) {
    out.push_back(std::atoi(p));
    while (*p && *p != ',') ++p;
    if (*p == ',') ++p;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  double rigidity = 30.0, tc = 1e-5;
  std::vector<int> nodes{1, 2, 4, 8};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--rigidity")) rigidity = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--nodes")) nodes = parse_list(argv[i + 1]);
    if (!std::strcmp(argv[i], "--contact-time")) tc = std::atof(argv[i + 1]);
  }
  const double d = 0.005, m = sphere_mass(d, 7850.0), v0 = 1.0;
  std::printf(
      "# collisional kernel, steel d = 5 mm, t_c = %g s, rigidity R = %g, v_0 = %g m/s\n"
      "# eps nodes | pair: e e/eps-1 contact_time/t_c vibration | base: e e/eps-1 "
      "contact_time/t_c vibration\n",
      tc, rigidity, v0);
  for (double eps : {0.5, 0.9, 0.98, 1.0}) {
    auto p = Collisional::Parameters::from_material({m, d, eps, eps, tc});
    p.rigidity = rigidity;
    const Collisional k(p);
    for (int n : nodes) {
      const MeasuredCollision a = measure_collision(k, static_cast<std::size_t>(n), true, {v0});
      const MeasuredCollision b = measure_collision(k, static_cast<std::size_t>(n), false, {v0});
      std::printf("%5.2f %3d | %.6f %+.2e %.4f %.2e | %.6f %+.2e %.4f %.2e\n", eps, n,
                  a.restitution, a.restitution / eps - 1.0, a.contact_time / tc, a.vibration,
                  b.restitution, b.restitution / eps - 1.0, b.contact_time / tc, b.vibration);
    }
  }
  return 0;
}
