// The rest-time theory of Windows-Yule, Blackmore and Rosato, PRE 96, 042902 (2017), Sec. III and
// IV, with every formula named after the paper's equation.
//
// The paper writes its formulas for a half-sine tap in (f, A), but they use the tap only through
// the base's peak speed v_peak (= 2 pi f A for the half-sine): E0 = M v_peak^2 / 2, the launch
// speed of the bed, gamma and the prefactor of alpha. The theory is therefore fed v_peak from the
// waveform object (tap_of); how each waveform maps onto it is in docs/model.md.
//
// Two readings of the printed paper are offered (docs/model.md):
//  - Variant::self_consistent (the default everywhere): gamma = 2 v_peak / g (Eq. 7, 4 pi f A / g)
//    and n_r = ln(E_r/E0) / (2 ln eps), the count that follows from Eq. 11 (E_k = E0 eps^(2k)).
//  - Variant::printed: the formulas exactly as printed, gamma = v_peak / g (last term of Eq. 21,
//    2 pi f A / g) and n_r = (ln E_r - ln E0) / ln eps (Eq. 12, no factor 2).
// Both variants use the prefactor 2 v_peak / g (4 pi f A / g) of alpha (Eq. 15 and 21 agree).
//
// Units are SI throughout: Hz, m, m/s, m/s^2, s. Invalid arguments throw std::invalid_argument
// naming the argument and its allowed range.
#pragma once

#include <limits>
#include <string_view>

namespace tapdecay::core {
class Waveform;
}

namespace tapdecay::theory {

// Which reading of the paper's formulas to use (see the top of this file).
enum class Variant { self_consistent, printed };

// "self_consistent" or "printed"; anything else throws std::invalid_argument listing both.
Variant parse_variant(std::string_view name);
std::string_view to_string(Variant variant);

// What the theory needs of a tap (Sec. III): the peak speed of the base and gravity.
struct Tap {
  double peak_velocity;   // v_peak [m/s] (2 pi f A for the paper's half-sine tap)
  double gravity = 9.81;  // g [m/s^2]
};

// The theory's tap for a waveform: v_peak = waveform.peak_velocity(), the speed that defines E0 in
// both engines. The one place that maps a waveform onto the theory (docs/model.md).
Tap tap_of(const core::Waveform& waveform, double gravity);

// Peak velocity of the base, v_peak (2 pi f A for the half-sine, Sec. III, below Eq. 6), checked
// to be finite and > 0 (and gravity too).
double peak_velocity(const Tap& tap);

// Free-flight time of the bed launched at v_peak: self-consistent Eq. 7, 2 v_peak / g (4 pi f A /
// g); printed: the last term of Eq. 21, v_peak / g (2 pi f A / g).
double gamma(const Tap& tap, Variant variant = Variant::self_consistent);

// Free-flight time of a body launched upwards at launch_velocity v0: 2 v0 / g (Delta t_0, Eq. 9).
double gamma_launch(double launch_velocity, double gravity = 9.81);

// Number of collisions n_r until the energy has decayed to threshold * E0 (Eq. 11-12).
//  self-consistent (from Eq. 11, E_k = E_launch eps^(2k)):
//      n_r = ln(threshold / launch_energy_ratio) / (2 ln eps),
//    with launch_energy_ratio = E_launch / E0 = (v0 / v_peak)^2 (1 when the bed leaves at v_peak);
//    clamped at 0 when the launch energy is already below the threshold.
//  printed (Eq. 12): n_r = (ln E_r - ln E0) / ln eps = ln(threshold) / ln eps; the ratio is
//  ignored.
// eps in (0, 1]; eps == 1 gives +infinity. threshold in (0, 1); launch_energy_ratio > 0.
double rest_collisions(double eps, double threshold, Variant variant = Variant::self_consistent,
                       double launch_energy_ratio = 1.0);

// alpha = (2 v0 / g) sum_{i=1}^{n_r} eps^i = (2 v0 / g) eps (1 - eps^n_r) / (1 - eps) (Eq. 15;
// v0 = v_peak gives the printed 4 pi f A / g prefactor). n_r may be real (the closed form is used)
// or +infinity; eps == 1 gives the limit (2 v0 / g) n_r. Evaluated with expm1 so that it stays
// accurate for eps -> 1 and small n_r (1 - eps^n_r suffers no cancellation).
// eps in [0, 1], v0 >= 0, g > 0, n_r >= 0.
double alpha(double eps, double launch_velocity, double gravity, double n_r);

// A predicted rest time with the coefficients that built it (Eq. 5 / Eq. 18).
struct Prediction {
  double alpha;            // [s]
  double beta;             // [-]
  double gamma;            // [s]
  double n_r;              // collisions to rest [-]
  double tau_r;            // predicted rest time [s]
  double launch_velocity;  // v0 used in gamma and alpha [m/s]
};

// Rest time of a 1D column of n_particles (Eq. 5 with Eq. 7, 12, 15):
//   tau_r = alpha / N^beta + gamma.
// launch_velocity: NaN (the default) means v0 = v_peak as the paper assumes; a finite value
// replaces v_peak in gamma and alpha, and (self-consistent only) enters n_r via launch_energy_ratio
// = (v0 / v_peak)^2, since the threshold is relative to E0 = m v_peak^2 / 2. Printed: gamma = v0 /
// g
// (= 2 pi f A / g for v0 = v_peak) and n_r from Eq. 12.
// beta defaults to the paper's theoretical 1; pass the fitted 0.84 to compare with Fig. 4.
Prediction rest_time_1d(int n_particles, double eps, const Tap& tap, double threshold = 1e-5,
                        Variant variant = Variant::self_consistent,
                        double launch_velocity = std::numeric_limits<double>::quiet_NaN(),
                        double beta = 1.0);

// The rest time of a column three ways (Eq. 5 with beta = 1): as the paper means it (v0 = v_peak,
// self-consistent), as printed, and with a measured launch speed v0 (self-consistent); launch is
// all NaN when launch_velocity is not finite and > 0.
struct RestTimePredictions {
  Prediction self_consistent, printed, launch;
};
RestTimePredictions rest_time_predictions(
    int n_particles, double eps, const Tap& tap, double threshold,
    double launch_velocity = std::numeric_limits<double>::quiet_NaN());

// Height of the notional columns, N_L = N d^2 / (L1 L2) (Eq. 18 and Fig. 6).
double column_height(int n_particles, double L1, double L2, double d);

// Rest time of a D-dimensional bed of extent L1 x L2 (Eq. 21, with Eq. 18 for beta != 1):
//   tau_r = alpha_D / N_L^beta + gamma,  N_L = N d^2 / (L1 L2),
// where alpha_D is alpha with eps replaced by eps^D.
//  self-consistent: eps -> eps^D everywhere, n_r included: n_r counts collisions of restitution
//    eps^D, n_r = ln(threshold / ratio) / (2 D ln eps), so alpha_D = (2 v0/g) eps^D (1 - eps^(D
//    n_r)) / (1 - eps^D) with this n_r; gamma = 2 v0 / g (4 pi f A / g).
//  printed: Eq. 21 literally, eps^D (1 - eps^(D n_r)) / (1 - eps^D) with n_r the 1D count of Eq. 12
//    computed with eps (not eps^D), prefactor 4 pi f A / g and gamma = 2 pi f A / g.
// For L1 = L2 = d and D = 1 both reduce to rest_time_1d.
Prediction rest_time_dimensional(int n_particles, double L1, double L2, double d, int dimension,
                                 double eps, const Tap& tap, double threshold = 1e-5,
                                 Variant variant = Variant::self_consistent,
                                 double launch_velocity = std::numeric_limits<double>::quiet_NaN(),
                                 double beta = 1.0);

// Friction factor f(mu) = (1 - k2 mu^k1) / (1 + k2 mu^k1) (Sec. IV C 1; fitted k1 ~ 1/3, k2 ~
// 1/20). mu >= 0, k1 > 0, k2 >= 0.
double friction_factor(double mu, double k1 = 1.0 / 3.0, double k2 = 1.0 / 20.0);

// Effective restitution with friction, eps~ = eps f(mu) (Sec. IV C 1).
double restitution_with_friction(double eps, double mu, double k1 = 1.0 / 3.0,
                                 double k2 = 1.0 / 20.0);

// Ratio of particle-wall to particle-particle collision rates, Z_pw / Z_pp = d / (3 sqrt(2) L
// <eta>) (Eq. 26), <eta> the mean packing fraction (a fit parameter in the paper).
double wall_collision_ratio(double d, double L, double packing_fraction_mean);

// Effective restitution with dissipative side walls, eps~ = (eps_pp + r eps_pw) / (1 + r) (Eq. 22),
// r = Z_pw / Z_pp >= 0 (+infinity gives eps_pw).
double restitution_with_walls(double eps_pp, double eps_pw, double ratio);

}  // namespace tapdecay::theory
