#include "tapdecay/theory/theory.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tapdecay/core/tap.hpp"

namespace tapdecay::theory {

namespace {

[[noreturn]] void invalid(std::string_view name, double value, std::string_view allowed) {
  throw std::invalid_argument("theory: " + std::string(name) + " = " + std::to_string(value) +
                              " is out of range (allowed: " + std::string(allowed) + ")");
}

void require_positive(std::string_view name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) invalid(name, value, "finite and > 0");
}

void require_nonnegative(std::string_view name, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) invalid(name, value, "finite and >= 0");
}

void require_unit_interval(std::string_view name, double value) {
  if (!(value >= 0.0 && value <= 1.0)) invalid(name, value, "[0, 1]");
}

void check_tap(const Tap& tap) {
  require_positive("tap.peak_velocity", tap.peak_velocity);
  require_positive("tap.gravity", tap.gravity);
}

// Launch speed actually used: v_peak when the caller passes NaN (the paper's assumption).
double resolve_launch_velocity(const Tap& tap, double launch_velocity) {
  if (std::isnan(launch_velocity)) return peak_velocity(tap);
  require_positive("launch_velocity", launch_velocity);
  return launch_velocity;
}

}  // namespace

Variant parse_variant(std::string_view name) {
  if (name == "self_consistent") return Variant::self_consistent;
  if (name == "printed") return Variant::printed;
  throw std::invalid_argument("theory: unknown variant '" + std::string(name) +
                              "' (allowed: self_consistent, printed)");
}

std::string_view to_string(Variant variant) {
  switch (variant) {
    case Variant::self_consistent:
      return "self_consistent";
    case Variant::printed:
      return "printed";
  }
  throw std::invalid_argument("theory: invalid Variant value");
}

Tap tap_of(const core::Waveform& waveform, double gravity) {
  return {waveform.peak_velocity(), gravity};
}

// v_peak (2 pi f A for the half-sine, Sec. III, text above Eq. 7).
double peak_velocity(const Tap& tap) {
  check_tap(tap);
  return tap.peak_velocity;
}

// Eq. 7 (self-consistent, 2 v_peak / g) or the last term of Eq. 21 (printed, v_peak / g).
double gamma(const Tap& tap, Variant variant) {
  const double v_peak = peak_velocity(tap);
  return variant == Variant::printed ? v_peak / tap.gravity : gamma_launch(v_peak, tap.gravity);
}

// Delta t_0 = 2 v0 / g (Eq. 9 with i = 0, and Eq. 7 for v0 = v_peak).
double gamma_launch(double launch_velocity, double gravity) {
  require_nonnegative("launch_velocity", launch_velocity);
  require_positive("gravity", gravity);
  return 2.0 * launch_velocity / gravity;
}

// Self-consistent: from Eq. 11; printed: Eq. 12.
double rest_collisions(double eps, double threshold, Variant variant, double launch_energy_ratio) {
  if (!(eps > 0.0 && eps <= 1.0)) invalid("eps", eps, "(0, 1]");
  if (!(threshold > 0.0 && threshold < 1.0)) invalid("threshold", threshold, "(0, 1)");
  require_positive("launch_energy_ratio", launch_energy_ratio);
  if (eps == 1.0) return std::numeric_limits<double>::infinity();
  if (variant == Variant::printed) return std::log(threshold) / std::log(eps);
  // Written as ln(E_launch/E_r) / (-2 ln eps) with both factors positive when it is > 0.
  const double n_r = (std::log(threshold) - std::log(launch_energy_ratio)) / (2.0 * std::log(eps));
  return n_r > 0.0 ? n_r : 0.0;
}

// Eq. 15: alpha = (2 v0/g) eps (1 - eps^n_r) / (1 - eps).
double alpha(double eps, double launch_velocity, double gravity, double n_r) {
  require_unit_interval("eps", eps);
  require_nonnegative("launch_velocity", launch_velocity);
  require_positive("gravity", gravity);
  if (!(n_r >= 0.0)) invalid("n_r", n_r, ">= 0 (may be +infinity)");
  const double prefactor = 2.0 * launch_velocity / gravity;
  if (eps == 0.0 || n_r == 0.0) return 0.0;
  if (eps == 1.0) return prefactor * n_r;  // limit of the geometric sum: n_r terms of 1
  // sum_{i=1}^{n} eps^i = eps (1 - eps^n) / (1 - eps) = eps expm1(n ln eps) / expm1(ln eps):
  // expm1 keeps both factors accurate when n ln eps and ln eps are small (eps -> 1); for
  // n = +inf, expm1(-inf) = -1 gives eps / (1 - eps).
  const double log_eps = std::log(eps);
  const double series = eps * std::expm1(n_r * log_eps) / std::expm1(log_eps);
  return prefactor * series;
}

// Eq. 5 with Eq. 7 (gamma), Eq. 11/12 (n_r) and Eq. 15 (alpha).
Prediction rest_time_1d(int n_particles, double eps, const Tap& tap, double threshold,
                        Variant variant, double launch_velocity, double beta) {
  // Written out on its own (not as rest_time_dimensional with D = 1) so that the reduction of Eq.
  // 21 to Eq. 5 is a check between two independent code paths.
  if (n_particles < 1) invalid("n_particles", n_particles, ">= 1");
  if (!std::isfinite(beta)) invalid("beta", beta, "finite");
  const double v_peak = peak_velocity(tap);
  const double v0 = resolve_launch_velocity(tap, launch_velocity);
  Prediction p{};
  p.beta = beta;
  p.launch_velocity = v0;
  if (variant == Variant::printed) {
    p.n_r = rest_collisions(eps, threshold, Variant::printed);  // Eq. 12
    p.gamma = v0 / tap.gravity;                                 // Eq. 21, last term
  } else {
    const double ratio = (v0 / v_peak) * (v0 / v_peak);                        // E_launch / E0
    p.n_r = rest_collisions(eps, threshold, Variant::self_consistent, ratio);  // Eq. 11
    p.gamma = gamma_launch(v0, tap.gravity);                                   // Eq. 7
  }
  p.alpha = alpha(eps, v0, tap.gravity, p.n_r);                                    // Eq. 15
  p.tau_r = p.alpha / std::pow(static_cast<double>(n_particles), beta) + p.gamma;  // Eq. 5
  return p;
}

// Eq. 5 with Eq. 7, 11/12 and 15, three ways.
RestTimePredictions rest_time_predictions(int n_particles, double eps, const Tap& tap,
                                          double threshold, double launch_velocity) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  RestTimePredictions p{};
  p.self_consistent = rest_time_1d(n_particles, eps, tap, threshold);
  p.printed = rest_time_1d(n_particles, eps, tap, threshold, Variant::printed);
  p.launch = std::isfinite(launch_velocity) && launch_velocity > 0.0
                 ? rest_time_1d(n_particles, eps, tap, threshold, Variant::self_consistent,
                                launch_velocity)
                 : Prediction{nan, nan, nan, nan, nan, nan};
  return p;
}

// N_L = N d^2 / (L1 L2) (Eq. 18).
double column_height(int n_particles, double L1, double L2, double d) {
  if (n_particles < 1) invalid("n_particles", n_particles, ">= 1");
  require_positive("L1", L1);
  require_positive("L2", L2);
  require_positive("d", d);
  return static_cast<double>(n_particles) * (d / L1) * (d / L2);
}

// Eq. 21 (with Eq. 18 for a general beta).
Prediction rest_time_dimensional(int n_particles, double L1, double L2, double d, int dimension,
                                 double eps, const Tap& tap, double threshold, Variant variant,
                                 double launch_velocity, double beta) {
  const double n_l = column_height(n_particles, L1, L2, d);
  if (dimension < 1 || dimension > 3) invalid("dimension", dimension, "1, 2 or 3");
  if (!(eps > 0.0 && eps <= 1.0)) invalid("eps", eps, "(0, 1]");
  if (!(threshold > 0.0 && threshold < 1.0)) invalid("threshold", threshold, "(0, 1)");
  if (!std::isfinite(beta)) invalid("beta", beta, "finite");
  const double v_peak = peak_velocity(tap);
  const double v0 = resolve_launch_velocity(tap, launch_velocity);
  const double dim = static_cast<double>(dimension);
  const double eps_d = std::pow(eps, dim);

  Prediction p{};
  p.beta = beta;
  p.launch_velocity = v0;
  if (variant == Variant::printed) {
    // Eq. 21 as printed: exponent D n_r with the 1D n_r of Eq. 12, i.e. (eps^D)^(n_r(eps)).
    p.n_r = rest_collisions(eps, threshold, Variant::printed);
    p.alpha = alpha(eps_d, v0, tap.gravity, p.n_r);
    p.gamma = v0 / tap.gravity;  // 2 pi f A / g for v0 = v_peak
  } else {
    // eps -> eps^D everywhere, n_r included: the number of collisions of restitution eps^D.
    const double ratio = (v0 / v_peak) * (v0 / v_peak);
    // eps^D can underflow to 0 for absurdly small eps: no collision is then needed.
    p.n_r = eps_d > 0.0 ? rest_collisions(eps_d, threshold, Variant::self_consistent, ratio) : 0.0;
    p.alpha = alpha(eps_d, v0, tap.gravity, p.n_r);
    p.gamma = gamma_launch(v0, tap.gravity);
  }
  p.tau_r = p.alpha / std::pow(n_l, beta) + p.gamma;
  return p;
}

// Sec. IV C 1: f(mu) = (1 - k2 mu^k1) / (1 + k2 mu^k1).
double friction_factor(double mu, double k1, double k2) {
  require_nonnegative("mu", mu);
  require_positive("k1", k1);
  require_nonnegative("k2", k2);
  const double x = k2 * std::pow(mu, k1);
  return (1.0 - x) / (1.0 + x);
}

// Sec. IV C 1: eps~ = eps f(mu).
double restitution_with_friction(double eps, double mu, double k1, double k2) {
  require_unit_interval("eps", eps);
  return eps * friction_factor(mu, k1, k2);
}

// Eq. 26: Z_pw / Z_pp = d / (3 sqrt(2) L <eta>).
double wall_collision_ratio(double d, double L, double packing_fraction_mean) {
  require_positive("d", d);
  require_positive("L", L);
  require_positive("packing_fraction_mean", packing_fraction_mean);
  return d / (3.0 * std::numbers::sqrt2 * L * packing_fraction_mean);
}

// Eq. 22: eps~ = (eps_pp + r eps_pw) / (1 + r).
double restitution_with_walls(double eps_pp, double eps_pw, double ratio) {
  require_unit_interval("eps_pp", eps_pp);
  require_unit_interval("eps_pw", eps_pw);
  if (!(ratio >= 0.0)) invalid("ratio", ratio, ">= 0 (may be +infinity)");
  // Same value as Eq. 22, but finite for ratio = +inf (gives eps_pw) and exact at ratio = 0.
  return eps_pw + (eps_pp - eps_pw) / (1.0 + ratio);
}

}  // namespace tapdecay::theory
