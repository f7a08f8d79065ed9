// The theory fed by the waveform (theory::tap_of): for every built-in waveform the theory's v_peak
// and rest time against closed forms written out here, independent of src/theory. A half-sine of
// (f, A) peaks at 2 pi f A, a raised cosine z_b = A (1 - cos(2 pi f t))/2 at pi f A (its velocity
// pi f A sin(2 pi f t)), the prescribed launch at 2 pi f A. Then, self-consistently (Eq. 5, 7, 11,
// 15, beta = 1):
//   n_r = ln(threshold) / (2 ln eps),  gamma = 2 v / g,
//   tau_r = (2 v / g) eps (1 - eps^n_r) / (1 - eps) / N + gamma,
// and as printed n_r = ln(threshold) / ln eps, gamma = v / g.
#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "tapdecay/core/tap.hpp"
#include "tapdecay/theory/commands.hpp"
#include "tapdecay/theory/theory.hpp"

namespace th = tapdecay::theory;

namespace {

constexpr double kF = 30.0, kA = 0.01, kG = 9.81, kEps = 0.98, kThr = 1e-5;
constexpr int kN = 10;

struct Case {
  const char* waveform;
  double v_peak;  // closed form, see the top of the file
};

// tau_r of Eq. 5 in long double from the closed form above (printed: n_r without the 2, v/g).
double closed_form_tau(double v, bool printed) {
  const long double eps = kEps, lv = v, g = kG;
  const long double n_r =
      std::log(static_cast<long double>(kThr)) / ((printed ? 1.0L : 2.0L) * std::log(eps));
  const long double alpha = (2.0L * lv / g) * eps * (1.0L - std::pow(eps, n_r)) / (1.0L - eps);
  const long double gamma = (printed ? 1.0L : 2.0L) * lv / g;
  return static_cast<double>(alpha / kN + gamma);
}

class TapOf : public ::testing::TestWithParam<Case> {};

TEST_P(TapOf, PeakVelocityAndRestTimeFollowTheWaveform) {
  const Case c = GetParam();
  const auto w = tapdecay::core::make_waveform(c.waveform, kF, kA);
  const th::Tap tap = th::tap_of(*w, kG);
  EXPECT_NEAR(th::peak_velocity(tap), c.v_peak, 1e-15 * c.v_peak);
  EXPECT_EQ(tap.gravity, kG);
  const auto p = th::rest_time_predictions(kN, kEps, tap, kThr);
  EXPECT_NEAR(p.self_consistent.tau_r, closed_form_tau(c.v_peak, false), 1e-13);
  EXPECT_NEAR(p.printed.tau_r, closed_form_tau(c.v_peak, true), 1e-13);
  EXPECT_NEAR(p.self_consistent.gamma, 2.0 * c.v_peak / kG, 1e-15);
  EXPECT_TRUE(std::isnan(p.launch.tau_r));  // no launch speed given
  // A measured launch at v_peak is the paper's case.
  const auto at_peak = th::rest_time_predictions(kN, kEps, tap, kThr, c.v_peak);
  EXPECT_NEAR(at_peak.launch.tau_r, closed_form_tau(c.v_peak, false), 1e-13);
}

// The bug this guards against: the theory assumed a half-sine and gave the raised cosine the
// half-sine's 2.26137 s (cases/quickstart.toml: N = 10, eps = 0.98, f = 30 Hz, A = 2 d = 0.01 m).
INSTANTIATE_TEST_SUITE_P(BuiltIn, TapOf,
                         ::testing::Values(Case{"half_sine", 2.0 * std::numbers::pi* kF* kA},
                                           Case{"raised_cosine", std::numbers::pi* kF* kA},
                                           Case{"launch_velocity", 2.0 * std::numbers::pi* kF* kA}),
                         [](const auto& param_info) {
                           return std::string(param_info.param.waveform);
                         });

TEST(TapOf, RaisedCosineHalvesTheQuickstartPrediction) {
  const auto hs = th::rest_time_predictions(
      kN, kEps, th::tap_of(*tapdecay::core::make_waveform("half_sine", kF, kA), kG), kThr);
  const auto rc = th::rest_time_predictions(
      kN, kEps, th::tap_of(*tapdecay::core::make_waveform("raised_cosine", kF, kA), kG), kThr);
  // Every term of Eq. 5 is proportional to v_peak (n_r is not): half the speed, half the time.
  EXPECT_NEAR(rc.self_consistent.tau_r, 0.5 * hs.self_consistent.tau_r, 1e-14);
  EXPECT_NEAR(hs.self_consistent.tau_r, 2.26137, 5e-6);  // the number docs/model.md quotes
}

TEST(TheoryJson, CarriesTheWaveformsPeakVelocity) {
  th::TheoryQuery q;
  q.waveform = "raised_cosine";
  q.frequency = kF;
  q.amplitude = kA;
  q.diameter = 0.005;
  q.tap = th::tap_of(*tapdecay::core::make_waveform(q.waveform, kF, kA), kG);
  q.restitution = kEps;
  q.threshold = kThr;
  q.n = {1, kN};
  const std::string json = th::predictions_json(q);
  EXPECT_NE(json.find("\"waveform\": \"raised_cosine\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"v_peak\": 0.94247779607693"), std::string::npos) << json;
  EXPECT_NE(json.find("\"n\": 10, \"tau_r\": "), std::string::npos) << json;
  EXPECT_NE(json.find("\"tau_r_launch\": null"), std::string::npos) << json;     // no launch speed
  EXPECT_NE(json.find("\"collision_ratio\": null"), std::string::npos) << json;  // no <eta>
}

}  // namespace
