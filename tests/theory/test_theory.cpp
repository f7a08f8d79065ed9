// Tests of the closed-form theory (Windows-Yule et al. 2017, Eq. 5-15, 21-26). Reference values
// are computed independently of this code: by hand (arithmetic in the comments) or with mpmath at
// 30 digits (python3 -c "from mpmath import mp, ...; mp.dps = 30; ..."), the expression given next
// to each number.
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "tapdecay/theory/theory.hpp"

namespace th = tapdecay::theory;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The paper's standard half-sine tap: f = 30 Hz, A = 0.01 m (A/d = 2 for d = 5 mm), so v_peak =
// 2 pi f A; g = 9.81 m/s^2.
const th::Tap kTap{2.0 * std::numbers::pi * 30.0 * 0.01, 9.81};

// Relative comparison.
void expect_rel(double actual, double expected, double rel) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected)) << "expected " << expected;
}

// Brute-force geometric sum sum_{i=1}^{n} eps^i in long double (independent of the closed form).
long double brute_sum(double eps, int n) {
  long double sum = 0.0L, term = 1.0L;
  for (int i = 1; i <= n; ++i) {
    term *= static_cast<long double>(eps);
    sum += term;
  }
  return sum;
}

}  // namespace

TEST(Variant, ParseAndName) {
  EXPECT_EQ(th::parse_variant("self_consistent"), th::Variant::self_consistent);
  EXPECT_EQ(th::parse_variant("printed"), th::Variant::printed);
  EXPECT_EQ(th::to_string(th::Variant::self_consistent), "self_consistent");
  EXPECT_EQ(th::to_string(th::Variant::printed), "printed");
  EXPECT_EQ(th::parse_variant(th::to_string(th::Variant::printed)), th::Variant::printed);
  try {
    th::parse_variant("Printed");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("self_consistent"), std::string::npos) << what;
    EXPECT_NE(what.find("printed"), std::string::npos) << what;
  }
  EXPECT_THROW(th::parse_variant(""), std::invalid_argument);
}

TEST(Theory, PeakVelocityAndGamma) {
  // v_peak = 2 pi * 30 * 0.01 = 0.6 pi = 1.884955592153876 m/s.
  expect_rel(th::peak_velocity(kTap), 1.8849555921538759, 1e-15);
  // Eq. 7: 4 pi f A / g = 1.2 pi / 9.81 = 0.3842926793382010 s.
  expect_rel(th::gamma(kTap, th::Variant::self_consistent), 0.38429267933820101, 1e-15);
  expect_rel(th::gamma(kTap), 0.38429267933820101, 1e-15);  // default is self-consistent
  // Eq. 21 as printed: 2 pi f A / g = 0.6 pi / 9.81 = 0.1921463396691005 s, half of Eq. 7.
  expect_rel(th::gamma(kTap, th::Variant::printed), 0.19214633966910050, 1e-15);
  // 2 v0 / g: 2 * 4.905 / 9.81 = 1 s.
  EXPECT_DOUBLE_EQ(th::gamma_launch(4.905, 9.81), 1.0);
  EXPECT_DOUBLE_EQ(th::gamma_launch(th::peak_velocity(kTap), kTap.gravity), th::gamma(kTap));
}

TEST(Theory, RestCollisions) {
  // Self-consistent: ln(1e-5) / (2 ln 0.98) = -11.512925464970229 / -0.040405414635038932
  //   = 284.93521397962373 (mpmath: log(mpf('1e-5'))/(2*log(mpf('0.98')))).
  expect_rel(th::rest_collisions(0.98, 1e-5, th::Variant::self_consistent), 284.93521397962373,
             1e-14);
  // Printed Eq. 12: ln(1e-5) / ln 0.98 = 569.87042795924746 (twice the above).
  expect_rel(th::rest_collisions(0.98, 1e-5, th::Variant::printed), 569.87042795924746, 1e-14);
  // With a launch energy ratio 4: ln(1e-5 / 4) / (2 ln 0.98) = -12.899219826090119 /
  //   -0.040405414635038932 = 319.24483... ; the printed variant ignores the ratio.
  expect_rel(th::rest_collisions(0.98, 1e-5, th::Variant::self_consistent, 4.0),
             std::log(1e-5 / 4.0) / (2.0 * std::log(0.98)), 1e-14);
  EXPECT_NEAR(th::rest_collisions(0.98, 1e-5, th::Variant::self_consistent, 4.0), 319.2448, 1e-4);
  EXPECT_DOUBLE_EQ(th::rest_collisions(0.98, 1e-5, th::Variant::printed, 4.0),
                   th::rest_collisions(0.98, 1e-5, th::Variant::printed));
  // Energy of the launch already below the threshold: no collision needed.
  EXPECT_EQ(th::rest_collisions(0.98, 1e-5, th::Variant::self_consistent, 1e-6), 0.0);
  // Elastic limit.
  EXPECT_EQ(th::rest_collisions(1.0, 1e-5), kInf);
  EXPECT_EQ(th::rest_collisions(1.0, 1e-5, th::Variant::printed), kInf);
  // Invalid inputs.
  EXPECT_THROW(th::rest_collisions(0.0, 1e-5), std::invalid_argument);
  EXPECT_THROW(th::rest_collisions(-0.5, 1e-5), std::invalid_argument);
  EXPECT_THROW(th::rest_collisions(1.01, 1e-5), std::invalid_argument);
  EXPECT_THROW(th::rest_collisions(kNaN, 1e-5), std::invalid_argument);
  EXPECT_THROW(th::rest_collisions(0.9, 0.0), std::invalid_argument);
  EXPECT_THROW(th::rest_collisions(0.9, 1.0), std::invalid_argument);
  EXPECT_THROW(th::rest_collisions(0.9, 1e-5, th::Variant::self_consistent, 0.0),
               std::invalid_argument);
}

TEST(Theory, AlphaClosedFormMatchesBruteForceSum) {
  const double v0 = th::peak_velocity(kTap);
  const double pre = 2.0 * v0 / kTap.gravity;  // 4 pi f A / g
  for (const double eps : {0.1, 0.5, 0.88, 0.9, 0.98, 0.99}) {
    for (const int n : {1, 2, 7, 37, 285, 1000}) {
      const double expected = pre * static_cast<double>(brute_sum(eps, n));
      expect_rel(th::alpha(eps, v0, kTap.gravity, n), expected, 1e-13);
    }
  }
  // The paper's value: eps = 0.98, n_r = 284.935..., alpha = (1.2 pi / 9.81) 0.98 (1 - 0.98^n_r) /
  // 0.02 where 0.98^n_r = sqrt(1e-5) = 0.0031622776601683793, so
  //   alpha = 0.38429267933820101 * 49 * 0.99683772233983162 = 18.770794519984815 s.
  expect_rel(th::alpha(0.98, v0, kTap.gravity, 284.93521397962373), 18.770794519984815, 1e-13);
}

TEST(Theory, AlphaNearAndAtTheElasticLimit) {
  // eps = 1: the sum has n_r terms of 1.
  EXPECT_DOUBLE_EQ(th::alpha(1.0, 4.905, 9.81, 10.0), 10.0);  // 2 * 4.905 / 9.81 = 1
  EXPECT_DOUBLE_EQ(th::alpha(1.0, 4.905, 9.81, 2.5), 2.5);
  // eps = 1 - 1e-12, n = 10: sum_{i=1}^{10} (1 - d)^i = 10 - 55 d + 165 d^2 - ... with d = 1e-12
  //   = 9.999999999945000000000165 (mpmath nsum). The naive (1 - eps^n)/(1 - eps) loses ~5 digits.
  expect_rel(th::alpha(1.0 - 1e-12, 4.905, 9.81, 10.0), 9.999999999945, 1e-14);
  // eps = 0.999999, n = 1000: brute-force sum (mpmath: 999.499666624924998582...).
  expect_rel(th::alpha(0.999999, 4.905, 9.81, 1000.0),
             static_cast<double>(brute_sum(0.999999, 1000)), 1e-13);
  expect_rel(th::alpha(0.999999, 4.905, 9.81, 1000.0), 999.49966662492500, 1e-13);
  // Non-integer n_r = 2.5 at eps = 0.999999: eps (1 - eps^2.5) / (1 - eps) = 2.4999956250021875
  // (mpmath); cancellation in 1 - eps^2.5 = 2.5e-6 would cost the naive form ~5 digits.
  expect_rel(th::alpha(0.999999, 4.905, 9.81, 2.5), 2.4999956250021875, 1e-12);
  // Infinite n_r: eps / (1 - eps) = 0.9 / 0.1 = 9.
  EXPECT_NEAR(th::alpha(0.9, 4.905, 9.81, kInf), 9.0, 1e-14);
  EXPECT_EQ(th::alpha(1.0, 4.905, 9.81, kInf), kInf);
  // Perfectly inelastic and zero collisions.
  EXPECT_EQ(th::alpha(0.0, 4.905, 9.81, 10.0), 0.0);
  EXPECT_EQ(th::alpha(0.5, 4.905, 9.81, 0.0), 0.0);
  // Invalid inputs.
  EXPECT_THROW(th::alpha(1.5, 1.0, 9.81, 1.0), std::invalid_argument);
  EXPECT_THROW(th::alpha(0.5, -1.0, 9.81, 1.0), std::invalid_argument);
  EXPECT_THROW(th::alpha(0.5, 1.0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(th::alpha(0.5, 1.0, 9.81, -1.0), std::invalid_argument);
  EXPECT_THROW(th::alpha(0.5, 1.0, 9.81, kNaN), std::invalid_argument);
}

TEST(Theory, RestTime1dSelfConsistent) {
  // eps = 0.98, threshold 1e-5: n_r = 284.93521397962373, alpha = 18.770794519984815 s (above),
  // gamma = 0.38429267933820101 s; tau(N = 5) = 18.770794519984815 / 5 + 0.38429267933820101
  //   = 4.1384515833351639 s; tau(N = 1) = 19.155087199323016 s.
  const th::Prediction p = th::rest_time_1d(5, 0.98, kTap, 1e-5);
  expect_rel(p.n_r, 284.93521397962373, 1e-14);
  expect_rel(p.alpha, 18.770794519984815, 1e-13);
  expect_rel(p.gamma, 0.38429267933820101, 1e-15);
  EXPECT_EQ(p.beta, 1.0);
  expect_rel(p.launch_velocity, 1.8849555921538759, 1e-15);
  expect_rel(p.tau_r, 4.1384515833351639, 1e-13);
  expect_rel(th::rest_time_1d(1, 0.98, kTap, 1e-5).tau_r, 19.155087199323016, 1e-13);
  // beta = 0.84: tau = alpha / 5^0.84 + gamma, 5^0.84 = exp(0.84 ln 5) = 3.8665...
  const th::Prediction q =
      th::rest_time_1d(5, 0.98, kTap, 1e-5, th::Variant::self_consistent, kNaN, 0.84);
  expect_rel(q.tau_r, 18.770794519984815 / std::pow(5.0, 0.84) + 0.38429267933820101, 1e-13);
  // tau_r^1 = sum_{i=0}^{n_r} Delta t_i (Eq. 13): for an integer count the brute-force sum of the
  // flights, including Delta t_0 = gamma, equals alpha + gamma at N = 1.
  const double v0 = th::peak_velocity(kTap);
  const double flights =
      2.0 * v0 / kTap.gravity * (1.0 + static_cast<double>(brute_sum(0.98, 285)));
  EXPECT_NEAR(th::alpha(0.98, v0, kTap.gravity, 285.0) + th::gamma(kTap), flights, 1e-12);
}

TEST(Theory, RestTime1dPrinted) {
  // Printed: n_r = 569.87042795924746 (Eq. 12), 0.98^n_r = 1e-5, so
  //   alpha = 0.38429267933820101 * 49 * (1 - 1e-5) = 18.830152984158974 s,
  //   gamma = 0.19214633966910050 s, tau(5) = 18.830152984158974 / 5 + 0.1921463396691005
  //   = 3.9581769365008952 s.
  const th::Prediction p = th::rest_time_1d(5, 0.98, kTap, 1e-5, th::Variant::printed);
  expect_rel(p.n_r, 569.87042795924746, 1e-14);
  expect_rel(p.alpha, 18.830152984158974, 1e-13);
  expect_rel(p.gamma, 0.19214633966910050, 1e-15);
  expect_rel(p.tau_r, 3.9581769365008952, 1e-13);
}

TEST(Theory, LaunchVelocityVariant) {
  // v0 = (1 + eps) v_peak, eps = 0.98: v0 = 1.98 * 1.8849555921538759 = 3.7322120724646743 m/s.
  //   gamma = 2 v0 / g = 1.98 * 0.38429267933820101 = 0.76089950508963800 s (1.98 x, almost double)
  //   ratio (v0/v_peak)^2 = 3.9204; n_r = ln(1e-5 / 3.9204) / (2 ln 0.98) = 318.74735776661379
  //   alpha = (2 v0 / g) 0.98 (1 - 0.98^n_r) / 0.02 = 37.224528981805227 s (mpmath)
  //   tau(N = 3) = 37.224528981805227 / 3 + 0.76089950508963800 = 13.169075832358047 s.
  const double v_peak = th::peak_velocity(kTap);
  const double v0 = 1.98 * v_peak;
  const th::Prediction p = th::rest_time_1d(3, 0.98, kTap, 1e-5, th::Variant::self_consistent, v0);
  expect_rel(p.launch_velocity, 3.7322120724646743, 1e-15);
  expect_rel(p.gamma, 0.76089950508963800, 1e-14);
  expect_rel(p.gamma, 1.98 * th::gamma(kTap), 1e-15);
  expect_rel(p.n_r, 318.74735776661379, 1e-13);
  expect_rel(p.alpha, 37.224528981805227, 1e-13);
  expect_rel(p.tau_r, 13.169075832358047, 1e-13);
  // v0 = v_peak reproduces the default (NaN) exactly.
  const th::Prediction a =
      th::rest_time_1d(4, 0.95, kTap, 1e-5, th::Variant::self_consistent, v_peak);
  const th::Prediction b = th::rest_time_1d(4, 0.95, kTap, 1e-5);
  EXPECT_DOUBLE_EQ(a.tau_r, b.tau_r);
  EXPECT_DOUBLE_EQ(a.n_r, b.n_r);
  // Printed variant: gamma = v0 / g, n_r from Eq. 12 (independent of v0), alpha scales with v0.
  const th::Prediction pp = th::rest_time_1d(3, 0.98, kTap, 1e-5, th::Variant::printed, v0);
  expect_rel(pp.gamma, 1.98 * 0.19214633966910050, 1e-14);
  expect_rel(pp.n_r, 569.87042795924746, 1e-14);
  expect_rel(pp.alpha, 1.98 * 18.830152984158974, 1e-13);
  EXPECT_THROW(th::rest_time_1d(3, 0.98, kTap, 1e-5, th::Variant::self_consistent, -1.0),
               std::invalid_argument);
  EXPECT_THROW(th::rest_time_1d(3, 0.98, kTap, 1e-5, th::Variant::self_consistent, kInf),
               std::invalid_argument);
}

TEST(Theory, PhysicalLimits) {
  // eps -> 0: tau_r -> gamma (Sec. III, end); eps -> 1: tau_r -> infinity.
  const th::Prediction inelastic = th::rest_time_1d(3, 1e-9, kTap, 1e-5);
  EXPECT_NEAR(inelastic.tau_r, th::gamma(kTap), 1e-9);
  EXPECT_EQ(th::rest_time_1d(3, 1.0, kTap, 1e-5).tau_r, kInf);
  // tau_r grows with eps and falls with N.
  EXPECT_LT(th::rest_time_1d(3, 0.9, kTap).tau_r, th::rest_time_1d(3, 0.95, kTap).tau_r);
  EXPECT_GT(th::rest_time_1d(3, 0.9, kTap).tau_r, th::rest_time_1d(4, 0.9, kTap).tau_r);
}

TEST(Theory, DimensionalReducesTo1d) {
  // L1 = L2 = d and D = 1: Eq. 21 is Eq. 5 (rest_time_1d is a separate code path).
  for (const th::Variant v : {th::Variant::self_consistent, th::Variant::printed}) {
    for (const double eps : {0.88, 0.95, 0.99}) {
      for (const int n : {1, 2, 7, 20}) {
        for (const double beta : {1.0, 0.84}) {
          for (const double v0 : {kNaN, 2.5}) {
            const th::Prediction a = th::rest_time_1d(n, eps, kTap, 1e-5, v, v0, beta);
            const th::Prediction b =
                th::rest_time_dimensional(n, 0.005, 0.005, 0.005, 1, eps, kTap, 1e-5, v, v0, beta);
            EXPECT_DOUBLE_EQ(a.tau_r, b.tau_r);
            EXPECT_DOUBLE_EQ(a.alpha, b.alpha);
            EXPECT_DOUBLE_EQ(a.gamma, b.gamma);
            EXPECT_DOUBLE_EQ(a.n_r, b.n_r);
          }
        }
      }
    }
  }
}

TEST(Theory, DimensionalHandValues) {
  // N = 1000 in a 50 mm x 50 mm box of d = 5 mm spheres: N_L = 1000 * 25e-6 / 25e-4 = 10.
  EXPECT_DOUBLE_EQ(th::column_height(1000, 0.05, 0.05, 0.005), 10.0);
  // Self-consistent, D = 3, eps = 0.98: eps^3 = 0.941192,
  //   n_r = ln(1e-5) / (6 ln 0.98) = 94.978404659874577,
  //   (eps^3)^n_r = sqrt(1e-5), alpha = 0.38429267933820101 * 0.941192 * (1 -
  //   0.0031622776601683793)
  //     / 0.058808 = 6.1309587324831370 s,
  //   tau = 6.1309587324831370 / 10 + 0.38429267933820101 = 0.99738855258651471 s.
  const th::Prediction p = th::rest_time_dimensional(1000, 0.05, 0.05, 0.005, 3, 0.98, kTap, 1e-5);
  expect_rel(p.n_r, 94.978404659874577, 1e-14);
  expect_rel(p.alpha, 6.1309587324831370, 1e-13);
  expect_rel(p.gamma, 0.38429267933820101, 1e-15);
  expect_rel(p.tau_r, 0.99738855258651471, 1e-13);
  // Printed Eq. 21: n_r = 569.87042795924746 (1D Eq. 12), eps^(3 n_r) = 1e-15,
  //   alpha = 0.38429267933820101 * 0.941192 * (1 - 1e-15) / 0.058808 = 6.1504080303985805 s,
  //   tau = 0.61504080303985805 + 0.19214633966910050 = 0.80718714270895855 s.
  const th::Prediction q =
      th::rest_time_dimensional(1000, 0.05, 0.05, 0.005, 3, 0.98, kTap, 1e-5, th::Variant::printed);
  expect_rel(q.n_r, 569.87042795924746, 1e-14);
  expect_rel(q.alpha, 6.1504080303985805, 1e-13);
  expect_rel(q.gamma, 0.19214633966910050, 1e-15);
  expect_rel(q.tau_r, 0.80718714270895855, 1e-13);
  // Rectangular base: N_L = 600 * 25e-6 / (0.05 * 0.03) = 10, same prediction as above.
  expect_rel(th::rest_time_dimensional(600, 0.05, 0.03, 0.005, 3, 0.98, kTap, 1e-5).tau_r,
             0.99738855258651471, 1e-13);
  // Invalid geometry.
  EXPECT_THROW(th::rest_time_dimensional(10, 0.05, 0.05, 0.005, 4, 0.98, kTap),
               std::invalid_argument);
  EXPECT_THROW(th::rest_time_dimensional(10, 0.05, 0.05, 0.005, 0, 0.98, kTap),
               std::invalid_argument);
  EXPECT_THROW(th::rest_time_dimensional(0, 0.05, 0.05, 0.005, 3, 0.98, kTap),
               std::invalid_argument);
  EXPECT_THROW(th::rest_time_dimensional(10, -0.05, 0.05, 0.005, 3, 0.98, kTap),
               std::invalid_argument);
  EXPECT_THROW(th::rest_time_dimensional(10, 0.05, 0.05, 0.0, 3, 0.98, kTap),
               std::invalid_argument);
  EXPECT_THROW(th::rest_time_1d(10, 0.98, th::Tap{0.0, 9.81}), std::invalid_argument);
  EXPECT_THROW(th::rest_time_1d(10, 0.98, th::Tap{kNaN, 9.81}), std::invalid_argument);
  EXPECT_THROW(th::rest_time_1d(10, 0.98, th::Tap{1.0, -9.81}), std::invalid_argument);
  EXPECT_THROW(th::rest_time_1d(10, 0.98, th::Tap{1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(th::rest_time_1d(10, 0.98, kTap, 2.0), std::invalid_argument);
  EXPECT_THROW(th::rest_time_1d(10, 0.98, kTap, 1e-5, th::Variant::printed, kNaN, kInf),
               std::invalid_argument);
}

TEST(Theory, Friction) {
  EXPECT_EQ(th::friction_factor(0.0), 1.0);
  EXPECT_EQ(th::friction_factor(0.7, 1.0 / 3.0, 0.0), 1.0);
  // mu = 0.5: x = 0.5^(1/3) / 20 = 0.79370052598409974 / 20 = 0.039685026299204987,
  //   f = (1 - x) / (1 + x) = 0.96031497370079501 / 1.0396850262992050 = 0.92365952130624557.
  expect_rel(th::friction_factor(0.5), 0.92365952130624557, 1e-15);
  // mu = 1, k1 = 2, k2 = 0.5: (1 - 0.5) / (1 + 0.5) = 1/3.
  EXPECT_DOUBLE_EQ(th::friction_factor(1.0, 2.0, 0.5), 1.0 / 3.0);
  expect_rel(th::restitution_with_friction(0.99, 0.5), 0.99 * 0.92365952130624557, 1e-15);
  EXPECT_DOUBLE_EQ(th::restitution_with_friction(0.9, 1.0, 2.0, 0.5), 0.3);
  EXPECT_THROW(th::friction_factor(-0.1), std::invalid_argument);
  EXPECT_THROW(th::friction_factor(0.1, 0.0, 0.05), std::invalid_argument);
  EXPECT_THROW(th::friction_factor(0.1, 1.0 / 3.0, -0.05), std::invalid_argument);
  EXPECT_THROW(th::restitution_with_friction(1.1, 0.1), std::invalid_argument);
}

TEST(Theory, SideWalls) {
  // Eq. 26: d = 5 mm, L = 50 mm, <eta> = 0.3: 0.005 / (3 * 1.4142135623730950 * 0.05 * 0.3)
  //   = 0.005 / 0.063639610306789277 = 0.078567420131838614.
  expect_rel(th::wall_collision_ratio(0.005, 0.05, 0.3), 0.078567420131838614, 1e-15);
  // Eq. 22 with eps_pp = 0.99, eps_pw = 0.9: (0.99 + 0.078567420131838614 * 0.9) /
  //   1.078567420131838614 = 0.98344401872346455.
  expect_rel(th::restitution_with_walls(0.99, 0.9, 0.078567420131838614), 0.98344401872346455,
             1e-15);
  // r = 1: the plain average.
  EXPECT_DOUBLE_EQ(th::restitution_with_walls(0.99, 0.9, 1.0), 0.945);
  // Limits: no wall collisions -> eps_pp; wall collisions dominate -> eps_pw.
  EXPECT_DOUBLE_EQ(th::restitution_with_walls(0.99, 0.9, 0.0), 0.99);
  EXPECT_DOUBLE_EQ(th::restitution_with_walls(0.99, 0.9, kInf), 0.9);
  EXPECT_DOUBLE_EQ(th::restitution_with_walls(0.99, 0.9, 1e300), 0.9);
  // L/d -> infinity: r -> 0 and eps~ -> eps_pp (Sec. IV C 2).
  EXPECT_NEAR(th::restitution_with_walls(0.99, 0.5, th::wall_collision_ratio(0.005, 1e9, 0.3)),
              0.99, 1e-9);
  EXPECT_THROW(th::wall_collision_ratio(0.005, 0.05, 0.0), std::invalid_argument);
  EXPECT_THROW(th::wall_collision_ratio(0.0, 0.05, 0.3), std::invalid_argument);
  EXPECT_THROW(th::restitution_with_walls(0.99, 0.9, -1.0), std::invalid_argument);
  EXPECT_THROW(th::restitution_with_walls(0.99, 1.2, 1.0), std::invalid_argument);
}
