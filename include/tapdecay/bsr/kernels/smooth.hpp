// smooth: a Gaussian-weighted variant of pure_bsr (docs/bsr.md, "smooth").
//
// With g(s) = exp(-s^2/(2 sigma^2)), cut-off s_c = a sigma (a = 3) and g_c = g(s_c), for |s| < s_c:
//   phi(s)     = A [g(s) - g_c + (s^2 - s_c^2) g_c/(2 sigma^2)]   (phi = phi' = 0 at s_c, phi >= 0)
//   Theta(s,w) = A (s/sigma^2) (g(s) - g_c) - Z (g(s) - g_c) w
// and 0 beyond. A and Z make the long-wave limit equal to pure_bsr's for the same k_n, zeta_n, d,
// m: the pressure moment integral s f ds = k d^3/(3 m^2) and the viscous moment integral s^2 c ds =
// 2 zeta d^3/(3 m^2), so p and mu (and the long-wave sound speed) are pure_bsr's:
//   A = k d^3/(6 m^2 sigma I(a)),  Z = zeta d^3/(3 m^2 sigma^3 I(a)),
//   I(a) = sqrt(pi/2) erf(a/sqrt 2) - a e^{-a^2/2} (1 + a^2/3)  (= integral_0^a t^2 (g - g_c) dt).
#pragma once

#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"

namespace tapdecay::bsr {

class Smooth {
 public:
  static constexpr std::string_view name = "smooth";
  static constexpr std::string_view summary =
      "Gaussian (width d/3, cut at 3 sigma) spring-dashpot with pure_bsr's long-wave p and mu";
  static constexpr KernelKind kind = KernelKind::pair;
  static constexpr bool needs_smoothed_density = false;
  static constexpr bool translation_invariant = true;

  struct Parameters {
    double stiffness = 0.0;  // k_n of a particle pair, N/m
    double damping = 0.0;    // zeta_n of a particle pair, kg/s
    double range = 0.0;      // d of the pure_bsr kernel whose moments are matched, m
    double mass = 0.0;       // m, kg
    double width = 0.0;      // sigma, m
    double cutoff = 3.0;     // a: the kernel vanishes for |s| >= a sigma

    static Parameters from_material(const Material& m) {
      const NormalContact c = pair_contact(m);
      return {c.stiffness, c.damping, m.diameter, m.mass, m.diameter / 3.0, 3.0};
    }
    static constexpr std::array<ParameterField<Parameters>, 6> fields() {
      return {{{"stiffness", &Parameters::stiffness, "N/m", "k_n; default: pair value"},
               {"damping", &Parameters::damping, "kg/s", "zeta_n; default: pair value"},
               {"range", &Parameters::range, "m",
                "d of the pure_bsr kernel whose long-wave moments are matched; default: d"},
               {"mass", &Parameters::mass, "kg", "m; default: m"},
               {"width", &Parameters::width, "m", "sigma of the Gaussian; default: d/3"},
               {"cutoff", &Parameters::cutoff, "", "a: support a sigma; default: 3"}}};
    }
    std::vector<std::string> problems() const {
      std::vector<std::string> p;
      check_positive(p, "stiffness", stiffness);
      check_positive(p, "damping", damping, true);
      check_positive(p, "range", range);
      check_positive(p, "mass", mass);
      check_positive(p, "width", width);
      check_positive(p, "cutoff", cutoff);
      return p;
    }
  };

  // I(a) = integral_0^a t^2 (exp(-t^2/2) - exp(-a^2/2)) dt.
  static double moment_integral(double a) {
    const double gc = std::exp(-0.5 * a * a);
    return std::sqrt(0.5 * std::numbers::pi) * std::erf(a / std::numbers::sqrt2) -
           a * gc * (1.0 + a * a / 3.0);
  }

  explicit Smooth(const Parameters& p) : p_(p) {
    require_valid(name, p.problems());
    const double d3 = p.range * p.range * p.range;
    const double m2 = p.mass * p.mass;
    const double i = moment_integral(p.cutoff);
    inv_2s2_ = 0.5 / (p.width * p.width);
    cut_ = p.cutoff * p.width;
    gc_ = std::exp(-0.5 * p.cutoff * p.cutoff);
    amplitude_ = p.stiffness * d3 / (6.0 * m2 * p.width * i);
    friction_ = p.damping * d3 / (3.0 * m2 * p.width * p.width * p.width * i);
    m2_ = m2;
  }
  const Parameters& parameters() const { return p_; }
  Capabilities capabilities() const {
    return {kind, cut_, needs_smoothed_density, translation_invariant, p_.damping > 0.0};
  }
  double amplitude() const { return amplitude_; }  // A, J/kg^2
  double friction() const { return friction_; }    // Z, (kg/s)/kg^2

  double theta_conservative(double s, double = 0.0, double = 0.0) const {
    if (std::abs(s) >= cut_) return 0.0;
    return 2.0 * amplitude_ * inv_2s2_ * s * (std::exp(-inv_2s2_ * s * s) - gc_);
  }
  double theta_viscous(double s, double w, double = 0.0, double = 0.0) const {
    if (std::abs(s) >= cut_) return 0.0;
    return -friction_ * (std::exp(-inv_2s2_ * s * s) - gc_) * w;
  }
  double theta(double s, double w, double = 0.0, double = 0.0) const {
    if (std::abs(s) >= cut_) return 0.0;
    const double g = std::exp(-inv_2s2_ * s * s) - gc_;
    return (2.0 * amplitude_ * inv_2s2_ * s - friction_ * w) * g;
  }
  double pair_potential(double s) const {
    if (std::abs(s) >= cut_) return 0.0;
    return amplitude_ *
           (std::exp(-inv_2s2_ * s * s) - gc_ + (s * s - cut_ * cut_) * gc_ * inv_2s2_);
  }

  // The matched moments (the same closed forms as pure_bsr's).
  double conservative_moment() const {
    return p_.stiffness * p_.range * p_.range * p_.range / (3.0 * m2_);
  }
  double viscous_moment() const {
    return 2.0 * p_.damping * p_.range * p_.range * p_.range / (3.0 * m2_);
  }
  double long_wave_pressure(double rho) const { return 0.5 * conservative_moment() * rho * rho; }
  double long_wave_viscosity(double rho) const { return 0.5 * viscous_moment() * rho * rho; }

 private:
  Parameters p_;
  double inv_2s2_ = 0.0, cut_ = 0.0, gc_ = 0.0, amplitude_ = 0.0, friction_ = 0.0, m2_ = 1.0;
};

static_assert(PairKernel<Smooth>);

}  // namespace tapdecay::bsr
