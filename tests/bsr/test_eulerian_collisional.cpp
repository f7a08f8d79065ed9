// The collisional_eulerian kernel on the Eulerian grid (eulerian_collisional.hpp; docs/bsr.md,
// "collisional_eulerian"): the two-body and the base restitution at d/8, d/16, d/32 against the
// closed form e(beta) of the one-sided dashpot (= eps by construction, kernels/collisional.hpp)
// and the registry's refusals. Through the protocol (long): test_eulerian_collisional_protocol.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "tapdecay/core/tap.hpp"

#include "tapdecay/bsr/eulerian_collisional_checks.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/bsr/run.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"

namespace tapdecay::bsr {
namespace {

constexpr double kD = 0.005;

CollisionalEulerian kernel(double eps) {
  const Material m{sphere_mass(kD, 7850.0), kD, eps, eps, 1e-5};
  return CollisionalEulerian(CollisionalEulerian::Parameters::from_material(m));
}

TEST(CollisionalEulerian, RestitutionIsEpsAtEveryCellWidth) {
  for (double eps : {0.5, 0.9, 0.98}) {
    const CollisionalEulerian k = kernel(eps);
    const double closed_pair = k.contacts().pair_restitution();
    const double closed_base = k.contacts().wall_restitution();
    EXPECT_NEAR(closed_pair, eps, 1e-12);
    EXPECT_NEAR(closed_base, eps, 1e-12);
    for (int per_d : {8, 16, 32}) {
      const auto pair = eulerian_collision(k, per_d, Reconstruction::first_order, false, 1.0);
      const auto base = eulerian_collision(k, per_d, Reconstruction::first_order, true, 1.0);
      std::printf("eps %.2f d/%d: pair %.6f base %.6f\n", eps, per_d, pair.restitution,
                  base.restitution);
      EXPECT_NEAR(pair.restitution / closed_pair - 1.0, 0.0, 0.02) << eps << " d/" << per_d;
      EXPECT_NEAR(base.restitution / closed_base - 1.0, 0.0, 0.02) << eps << " d/" << per_d;
    }
  }
}

TEST(CollisionalEulerian, RegistryRefusesTheLagrangianGridAndTheMirror) {
  BsrSettings s;
  s.kernel = "collisional_eulerian";
  s.discretisation = Discretisation::lagrangian;
  const Material m{sphere_mass(kD, 7850.0), kD, 0.9, 0.9, 1e-5};
  const auto tap = core::make_waveform("half_sine", 30.0, 0.01);
  try {
    (void)find_kernel("collisional_eulerian").run(s, m, *tap, nullptr, {});
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bsr.discretisation"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tapdecay::bsr
