// The contact-law seam: a normal law defined outside the library (hertz_law.hpp) composed with the
// existing tangential sub-models runs in the 1D column and in the multi-column scene, and behaves
// as the closed form of an elastic Hertz impact says (restitution 1; duration from energy
// conservation, t_c = 2 J delta_max / v, delta_max = (5 m_ij v^2 / (4 k_h))^(2/5)); the registry
// names the laws and picks one by name.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "hertz_law.hpp"
#include "tapdecay/core/case.hpp"
#include "tapdecay/core/error.hpp"
#include "tapdecay/core/physics.hpp"
#include "tapdecay/dem/box3d_impl.hpp"
#include "tapdecay/dem/column1d.hpp"
#include "tapdecay/dem/contact_laws.hpp"
#include "tapdecay/dem/engine.hpp"
#include "tapdecay/dem/run.hpp"
#include "tapdecay/dem/scene.hpp"

namespace tapdecay::dem {
namespace {

using testing::ElasticHertz;

constexpr double kD = 0.005, kM = 0.0005, kTc = 1e-4, kDt = kTc / 400;

using HertzColumn = ColumnScene<ContactLaw<ElasticHertz, NoFriction>>;
using HertzBox = BoxScene<ContactLaw<ElasticHertz, NoFriction>>;
using HertzBoxFriction = BoxScene<ContactLaw<ElasticHertz, LinearHistoryCoulomb>>;
static_assert(Scene<HertzColumn> && Scene<HertzBox> && Scene<HertzBoxFriction>);

// The closed form, computed apart from the law: J by quadrature (midpoint rule in u, x = 1 - u^2,
// which removes the end singularity), delta_max from energy conservation.
double hertz_duration(double k_h, double m_ij, double v) {
  double j = 0.0;
  const int n = 200000;
  for (int q = 0; q < n; ++q) {
    const double u = (q + 0.5) / n, x = 1.0 - u * u;
    j += 2.0 * u / std::sqrt(1.0 - std::pow(x, 2.5)) / n;
  }
  const double delta_max = std::pow(1.25 * m_ij * v * v / k_h, 0.4);
  return 2.0 * j * delta_max / v;
}

NormalConstants hertz(double m) {
  return {ElasticHertz::constants(reduced_mass(m, m), 1.0, kTc),
          ElasticHertz::constants(wall_reduced_mass(m), 1.0, kTc), false};
}

struct Collision {
  double restitution, duration;
};

// Steps a scene until the contact it is in has opened again; duration = steps in contact x dt.
template <class S>
Collision collide(S& s, const BaseState& base, double v_in, auto&& v_out) {
  double s2, sz, sv;
  int steps = 0;
  bool touched = false;
  for (int k = 0; k < 1000000; ++k) {
    const ContactSweep c = verlet_step(s, base, kDt, s2, sz, sv);
    if (c.active) {
      touched = true;
      ++steps;
    } else if (touched) {
      break;
    }
  }
  return {v_out(s) / v_in, steps * kDt};
}

TEST(ContactLaw, ElasticHertzBallOnTheBaseOfTheColumn) {
  const double k_h = hertz(kM).wall.stiffness;
  for (double v : {0.5, 1.0, 2.0}) {
    HertzColumn c(1, kD, kM, 0.0, hertz(kM));
    c.z()[0] = 0.5 * kD + 1.3 * kDt * v;
    c.v()[0] = -v;
    c.compute_forces({});
    const Collision r = collide(c, {}, v, [](auto& s) { return s.v()[0]; });
    EXPECT_NEAR(r.restitution, 1.0, 1e-4) << "v " << v;
    EXPECT_NEAR(r.duration, hertz_duration(k_h, kM, v), 1.01 * kDt) << "v " << v;
  }
  // The law's constants give t_c at 1 m/s; a faster impact is shorter, as v^(-1/5).
  EXPECT_NEAR(hertz_duration(k_h, kM, 1.0), kTc, 1e-6 * kTc);
  EXPECT_NEAR(hertz_duration(k_h, kM, 2.0) / kTc, std::pow(2.0, -0.2), 1e-6);
}

TEST(ContactLaw, ElasticHertzPairInTheColumnUsesThePairsReducedMass) {
  const double k_h = hertz(kM).pair.stiffness;
  HertzColumn c(2, kD, kM, 0.0, hertz(kM));
  c.z()[0] = 1.0;
  c.z()[1] = 1.0 + kD + 1.3 * kDt;
  c.v()[0] = 0.5;
  c.v()[1] = -0.5;
  const BaseState base{-10.0, 0.0};
  c.compute_forces(base);
  const Collision r = collide(c, base, 1.0, [](auto& s) { return s.v()[1] - s.v()[0]; });
  EXPECT_NEAR(r.restitution, 1.0, 1e-4);
  EXPECT_NEAR(r.duration, hertz_duration(k_h, 0.5 * kM, 1.0), 1.01 * kDt);
  EXPECT_NEAR(r.duration, kTc, 1.01 * kDt);
}

BoxSpec hertz_box(double mu) {
  BoxSpec s;
  s.n_particles = 1;
  s.diameter = kD;
  s.mass = kM;
  s.gravity = 0.0;
  s.law = hertz(kM);
  s.side = s.law.wall;
  s.width_x = s.width_y = 10 * kD;
  s.skin = 0.1 * kD;
  s.friction = s.base_friction = s.side_friction = mu;
  return s;
}

template <class Box>
void box_impact(double mu) {
  const double v = 1.0, k_h = hertz(kM).wall.stiffness;
  Box box(hertz_box(mu));
  typename Box::State st;
  // Oblique: the tangential sub-model (if any) acts; the normal motion is the Hertz impact.
  st.x = {5 * kD}, st.y = {5 * kD}, st.z = {0.5 * kD + 1.3 * kDt * v};
  st.vx = {0.3}, st.vy = {0.0}, st.vz = {-v};
  box.set_state_by_id(st);
  const Collision r = collide(box, {}, v, [](auto& s) { return s.state_by_id().vz[0]; });
  EXPECT_NEAR(r.restitution, 1.0, 1e-4) << "mu " << mu;
  EXPECT_NEAR(r.duration, hertz_duration(k_h, kM, v), 1.01 * kDt) << "mu " << mu;
  const double vx = box.state_by_id().vx[0];
  if (mu == 0.0)
    EXPECT_EQ(vx, 0.3);
  else
    EXPECT_LT(vx, 0.3);  // friction took some of the sliding speed
}

TEST(ContactLaw, ElasticHertzInTheMultiColumnSceneWithEitherTangentialModel) {
  box_impact<HertzBox>(0.0);
  box_impact<HertzBoxFriction>(0.0);
  box_impact<HertzBoxFriction>(0.5);
}

TEST(ContactLaw, TheRegistryNamesTheLawsAndPicksOneByName) {
  EXPECT_EQ(contact_law_names(), std::vector<std::string>{"linear_spring_dashpot"});
  using Laws = LawList<LinearSpringDashpot, ElasticHertz>;
  EXPECT_EQ(contact_law_names(Laws{}),
            (std::vector<std::string>{"linear_spring_dashpot", "elastic_hertz"}));
  auto scene_of = [](std::string_view law) {
    return with_contact_law(Laws{}, law, [&]<class N>() {
      return std::variant<HertzColumn, Column1D>(
          ColumnScene<ContactLaw<N, NoFriction>>(1, kD, kM, 0.0, hertz(kM)));
    });
  };
  EXPECT_EQ(scene_of("elastic_hertz").index(), 0u);
  EXPECT_EQ(scene_of("linear_spring_dashpot").index(), 1u);
  EXPECT_THROW(scene_of("hooke"), InputError);
  // The default law's scenes, as the case loader has always built them.
  static_assert(std::is_same_v<SceneVariant, std::variant<Column1D, Box3D<false>, Box3D<true>>>);
}

TEST(ContactLaw, TheCaseLoaderRejectsAnUnknownLaw) {
  DemParameters p = dem_parameters(core::Case::from_string("", "law", {}));
  EXPECT_EQ(p.contact_law, "linear_spring_dashpot");
  EXPECT_TRUE(std::holds_alternative<Column1D>(make_scene(p)));
  p.contact_law = "hooke";
  EXPECT_THROW(make_scene(p), InputError);
}

}  // namespace
}  // namespace tapdecay::dem
