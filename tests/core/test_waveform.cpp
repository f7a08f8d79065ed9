// The waveform registry: the built-ins by name, and a waveform defined here, outside src/,
// registered and built by name (the recipe of a new waveform: a class plus one registration).
#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "tapdecay/core/tap.hpp"

namespace core = tapdecay::core;

namespace {

// A triangular velocity pulse: v_b rises linearly from 0 to v_peak = 2 A / T at T/2 and falls
// back to 0 at T = 1/f, so the base rises by A (the area under v) and rests there.
class TriangularPulse final : public core::Waveform {
 public:
  TriangularPulse(double frequency, double amplitude)
      : period_(1.0 / frequency), amplitude_(amplitude) {}
  double velocity(double t) const override {
    if (t < 0.0 || t > period_) return 0.0;
    const double v_peak = peak_velocity();
    return t < 0.5 * period_ ? 2.0 * v_peak * t / period_ : 2.0 * v_peak * (1.0 - t / period_);
  }
  double position(double t) const override {
    if (t <= 0.0) return 0.0;
    if (t >= period_) return amplitude_;
    const double v_peak = peak_velocity(), h = 0.5 * period_;
    if (t < h) return v_peak * t * t / period_;
    const double s = period_ - t;
    return amplitude_ - v_peak * s * s / period_;
  }
  double acceleration(double t) const override {
    if (t < 0.0 || t > period_) return 0.0;
    return (t < 0.5 * period_ ? 2.0 : -2.0) * peak_velocity() / period_;
  }
  double end_time() const override { return period_; }
  double peak_velocity() const override { return 2.0 * amplitude_ / period_; }
  double max_position() const override { return amplitude_; }

 private:
  double period_, amplitude_;
};

TEST(WaveformRegistry, BuiltInsInOrder) {
  const auto names = core::waveform_names();
  ASSERT_GE(names.size(), 3u);
  EXPECT_EQ(names[0], "half_sine");
  EXPECT_EQ(names[1], "raised_cosine");
  EXPECT_EQ(names[2], "launch_velocity");
  EXPECT_NE(core::waveform_doc("raised_cosine").find("pi f A"), std::string::npos);
  // 30 Hz, A = 0.01 m: 2 pi f A = 0.6 pi, pi f A = 0.3 pi; end times 1/(2f), 1/f, 0.
  const double pi = 3.14159265358979323846;
  EXPECT_NEAR(core::make_waveform("half_sine", 30, 0.01)->peak_velocity(), 0.6 * pi, 1e-15);
  EXPECT_NEAR(core::make_waveform("raised_cosine", 30, 0.01)->peak_velocity(), 0.3 * pi, 1e-15);
  EXPECT_NEAR(core::make_waveform("launch_velocity", 30, 0.01)->initial_bed_velocity(), 0.6 * pi,
              1e-15);
  EXPECT_NEAR(core::make_waveform("half_sine", 30, 0.01)->end_time(), 1.0 / 60.0, 1e-17);
  EXPECT_NEAR(core::make_waveform("raised_cosine", 30, 0.01)->end_time(), 1.0 / 30.0, 1e-17);
}

TEST(WaveformRegistry, UnknownNameListsTheChoices) {
  try {
    (void)core::make_waveform("square", 30, 0.01);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'square'"), std::string::npos) << what;
    EXPECT_NE(what.find("half_sine, raised_cosine, launch_velocity"), std::string::npos) << what;
  }
  EXPECT_THROW((void)core::waveform_doc("square"), std::invalid_argument);
}

TEST(WaveformRegistry, ATestDefinedWaveformIsMadeByName) {
  core::register_waveform(
      "triangular_pulse",
      [](double f, double a) { return std::make_unique<TriangularPulse>(f, a); },
      "triangular velocity pulse of duration 1/f, v_peak = 2 A f");
  const auto names = core::waveform_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "triangular_pulse"), names.end());
  EXPECT_EQ(names.back(), "triangular_pulse");  // after the built-ins
  const auto w = core::make_waveform("triangular_pulse", 25.0, 0.004);
  // T = 1/25 = 0.04 s; v_peak = 2 * 0.004 / 0.04 = 0.2 m/s at t = 0.02 s; half of it at T/4.
  EXPECT_NEAR(w->peak_velocity(), 0.2, 1e-15);
  EXPECT_NEAR(w->end_time(), 0.04, 1e-17);
  EXPECT_NEAR(w->velocity(0.02), 0.2, 1e-15);
  EXPECT_NEAR(w->velocity(0.01), 0.1, 1e-15);
  EXPECT_NEAR(w->position(0.04), 0.004, 1e-17);
  EXPECT_NEAR(w->position(0.02), 0.002, 1e-17);  // half the area at half time
  // Names are unique; empty names and factories are refused.
  EXPECT_THROW(core::register_waveform(
                   "triangular_pulse",
                   [](double f, double a) { return std::make_unique<TriangularPulse>(f, a); }, ""),
               std::invalid_argument);
  EXPECT_THROW(core::register_waveform("half_sine", nullptr, ""), std::invalid_argument);
  EXPECT_THROW(core::register_waveform("", nullptr, ""), std::invalid_argument);
}

}  // namespace
