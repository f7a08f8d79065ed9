// The interface of a BSR interaction kernel (Eq. 16; docs/bsr.md).
//
// 1D BSR: rho_t + (rho u)_z = 0, u_t + u u_z = -g + F with
//   F(z) = integral over |z - eta| < r of rho(eta) Theta(z, eta, u(z), u(eta)) d eta,
// rho the mass per unit length. With s = z - eta and w = u(z) - u(eta), Theta is a force per unit
// mass at z per unit mass at eta (N/kg^2). On Lagrangian nodes of mass m_j,
//   F_i = sum_j m_j Theta(z_i - z_j, u_i - u_j, rho_bar_i, rho_bar_j).
//
// A kernel is a small evaluator type (the HOOMD-blue evaluator pattern): a Parameters struct that
// defaults from the DEM material (Parameters::from_material) and lists its fields by name (so that
// each one can be overridden from a case file), a constructor from Parameters that validates them,
// compile-time capability flags and the evaluation functions:
//   theta(s, w, rho_bar_z, rho_bar_eta) = theta_conservative(s, rho_bar_z, rho_bar_eta)
//                                         + theta_viscous(s, w, rho_bar_z, rho_bar_eta);
//   pair kernels (kind == pair): pair_potential(s) = phi(s), theta_conservative = -d phi/ds,
//     E_pot = 1/2 sum_{i != j} m_i m_j phi(z_i - z_j);
//   density kernels (kind == density): weight(s) = W(s) (integral 1, support r),
//     rho_bar(z) = integral rho(eta) W(z - eta) d eta, internal_energy(rho_bar) = e per unit mass,
//     E_pot = sum_i m_i e(rho_bar_i); theta_conservative is -(1/m_i) dE_pot/dz_i.
// Every kernel also states its long-wave (local PDE) limit: the pressure p(rho) and the viscosity
// mu(rho) of F ~ (1/rho) d/dz (-p + mu u_z) for slowly varying rho, u (derived in docs/bsr.md).
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/core/physics.hpp"

namespace tapdecay::bsr {

// The DEM material the kernels default from (the same eps, t_c, d, m as the DEM case).
struct Material {
  double mass = 0.0;              // m, kg
  double diameter = 0.0;          // d, m
  double restitution = 0.0;       // eps, particle-particle
  double wall_restitution = 0.0;  // eps_w, particle-base
  double contact_time = 0.0;      // t_c, s
};

// k_n, zeta_n of a particle pair (m_ij = m/2) and of the base (m_ij = m), as in the DEM.
inline NormalContact pair_contact(const Material& m) {
  return NormalContact::from_restitution(reduced_mass(m.mass, m.mass), m.restitution,
                                         m.contact_time);
}
inline NormalContact wall_contact(const Material& m) {
  return NormalContact::from_restitution(wall_reduced_mass(m.mass), m.wall_restitution,
                                         m.contact_time);
}
// rho_c = m/d: close packing in 1D, kg/m.
inline double close_packing_density(const Material& m) {
  return m.mass / m.diameter;
}

enum class KernelKind {
  pair,     // Theta depends on s and w only; potential phi(s) per unit mass^2
  density,  // Theta also depends on the smoothed density rho_bar; internal energy e(rho_bar)
};

// What a kernel needs and is; the solver computes only what is declared.
struct Capabilities {
  KernelKind kind = KernelKind::pair;
  double radius = 0.0;                  // support r: Theta = 0 (and W = 0) for |s| >= r, m
  bool needs_smoothed_density = false;  // rho_bar must be computed and passed
  bool translation_invariant = true;    // depends on z, eta only through s = z - eta
  bool dissipative = false;             // has a non-zero velocity-dependent (viscous) part
};

// One overridable parameter of a kernel: the key in a case file, the member it sets.
template <class P>
struct ParameterField {
  std::string_view name;
  double P::*member;
  std::string_view unit;
  std::string_view doc;
};

// A parameter as listed for documentation and case schemas, with its default for a material.
struct ParameterInfo {
  std::string_view name;
  std::string_view unit;
  std::string_view doc;
  double default_value = 0.0;
};

// Parameter overrides by name ("stiffness" -> 1e7). Keys a kernel does not have are an error.
using KernelOverrides = std::map<std::string, double, std::less<>>;

// Throws InputError (core/error.hpp) with every problem, each prefixed "<kernel>: ".
void require_valid(std::string_view kernel, const std::vector<std::string>& problems);
// Appends a problem unless value is finite and > 0 (>= 0 when allow_zero).
void check_positive(std::vector<std::string>& problems, std::string_view field, double value,
                    bool allow_zero = false);
// Sets the fields named in overrides; throws InputError naming unknown keys and the allowed ones.
void apply_overrides_impl(std::string_view kernel, const KernelOverrides& overrides,
                          const std::vector<std::string_view>& names,
                          const std::function<void(std::size_t, double)>& set);

template <class P, std::size_t N>
void apply_overrides(std::string_view kernel, P& p, const std::array<ParameterField<P>, N>& fields,
                     const KernelOverrides& overrides) {
  std::vector<std::string_view> names;
  for (const auto& f : fields) names.push_back(f.name);
  apply_overrides_impl(kernel, overrides, names,
                       [&](std::size_t i, double v) { p.*(fields[i].member) = v; });
}

// The interface every kernel provides (checked by static_assert next to each kernel).
template <class K>
concept Kernel = requires(const K k, const typename K::Parameters p, double x) {
  { K::name } -> std::convertible_to<std::string_view>;
  { K::summary } -> std::convertible_to<std::string_view>;
  { K::kind } -> std::convertible_to<KernelKind>;
  { K::needs_smoothed_density } -> std::convertible_to<bool>;
  { K::translation_invariant } -> std::convertible_to<bool>;
  { K::Parameters::from_material(Material{}) } -> std::same_as<typename K::Parameters>;
  {K::Parameters::fields()};
  { p.problems() } -> std::same_as<std::vector<std::string>>;
  { k.parameters() } -> std::convertible_to<const typename K::Parameters&>;
  { k.capabilities() } -> std::same_as<Capabilities>;
  { k.theta(x, x, x, x) } -> std::same_as<double>;
  { k.theta_conservative(x, x, x) } -> std::same_as<double>;
  { k.theta_viscous(x, x, x, x) } -> std::same_as<double>;
  { k.long_wave_pressure(x) } -> std::same_as<double>;
  { k.long_wave_viscosity(x) } -> std::same_as<double>;
};

template <class K>
concept PairKernel = Kernel<K> &&(K::kind == KernelKind::pair) && requires(const K k, double s) {
  { k.pair_potential(s) } -> std::same_as<double>;
  { k.conservative_moment() } -> std::same_as<double>;  // integral s f(s) ds
  { k.viscous_moment() } -> std::same_as<double>;       // integral s^2 c(s) ds, Theta_v = -c w
};

template <class K>
concept DensityKernel = Kernel<K> &&(K::kind == KernelKind::density) &&
                        requires(const K k, double x) {
  { k.weight(x) } -> std::same_as<double>;
  { k.weight_derivative(x) } -> std::same_as<double>;
  { k.internal_energy(x) } -> std::same_as<double>;
  { k.pressure(x) } -> std::same_as<double>;
};

}  // namespace tapdecay::bsr
