#include "tapdecay/bsr/run.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <variant>

#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/bsr/lagrangian.hpp"

namespace tapdecay::bsr {
namespace {

template <class K>
BsrResult run_with(const K& kernel, const BsrSettings& s, const Material& mat,
                   const core::Waveform& tap) {
  const std::size_t n = static_cast<std::size_t>(s.n_particles * s.nodes_per_particle);
  const double total_mass = mat.mass * s.n_particles;
  const double h = mat.diameter / s.nodes_per_particle;  // node spacing at close packing
  LagrangianColumn<K> col(kernel, make_wall_kernel(mat, s.wall_overrides), n, total_mass,
                          s.gravity);
  BsrResult r;

  // Start: close-packed nodes at rest, the lowest half a spacing above the base.
  std::vector<double> y(2 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) y[2 * i] = (static_cast<double>(i) + 0.5) * h;

  CvodeOptions opt = s.cvode;
  opt.upper_band = opt.lower_band = col.band(y);

  // Relaxation under gravity with an extra damping -c u (relaxation only), c about the frequency of
  // the column's slowest wave so that it settles in a few periods.
  const double c_relax =
      s.relax_damping > 0
          ? s.relax_damping
          : std::numbers::pi / (2.0 * s.n_particles * mat.contact_time * std::sqrt(2.0));
  BaseMotion rest_base{};
  {
    Cvode cv(
        2 * n,
        [&](double, std::span<const double> yy, std::span<double> yd) {
          const int rc = col.rhs(rest_base, yy, yd);
          for (std::size_t i = 0; i < n; ++i) yd[2 * i + 1] -= c_relax * yy[2 * i + 1];
          return rc;
        },
        opt);
    cv.initialize(0.0, y);
    const double tol = s.relax_kinetic_tol * total_mass * s.gravity * mat.diameter;
    for (double t = 0.0; t < s.relax_time;) {
      t = cv.advance(std::min(s.relax_time, t + 50 * mat.contact_time), y);
      if (col.energies(rest_base, y).kinetic < tol) break;
    }
    r.relax_stats = cv.stats();
  }
  for (std::size_t i = 0; i < n; ++i) y[2 * i + 1] = 0.0;
  const NodeEnergies rest = col.energies(rest_base, y);
  r.rest_energy = rest.total();
  r.relaxed_height = y[2 * (n - 1)] - y[0] + h;
  for (std::size_t i = 0; i < n; ++i) r.rest_z.push_back(y[2 * i]);

  // The tap.
  r.v_peak = tap.peak_velocity();
  r.e0 = 0.5 * total_mass * r.v_peak * r.v_peak;
  const double threshold = s.rest_threshold * r.e0;
  if (tap.initial_bed_velocity() != 0.0)
    for (std::size_t i = 0; i < n; ++i) y[2 * i + 1] = tap.initial_bed_velocity();
  auto base_at = [&](double t) {
    if (t > tap.end_time()) return BaseMotion{tap.position(tap.end_time() + 1.0), 0.0};
    return BaseMotion{tap.position(t), tap.velocity(t)};
  };
  opt.upper_band = opt.lower_band = col.band(y);
  const double contact = make_wall_kernel(mat, s.wall_overrides).support();
  auto base_contact = [&](BaseMotion b, const std::vector<double>& yy) {
    return yy[0] - b.position < contact;
  };
  double t = 0.0, next_sample = 0.0;
  bool armed = false, on_base = true, launched = false, first = true;
  // Two segments: the tap (the base moves) and after it (the base rests); CVODE restarts at the
  // end of the tap, where the base's velocity jumps.
  const double t_end = tap.end_time();
  std::vector<double> segments;
  if (t_end > 0.0) segments.push_back(t_end);
  segments.push_back(s.max_time);
  for (double seg_end : segments) {
    if (r.at_rest) break;
    Cvode* self = nullptr;
    Cvode cv(
        2 * n,
        [&](double tt, std::span<const double> yy, std::span<double> yd) {
          const int rc = col.rhs(base_at(tt), yy, yd);
          if (rc && self) self->set_rhs_failure_reason(col.last_failure());
          return rc;
        },
        opt);
    self = &cv;
    cv.initialize(t, y);
    while (t < seg_end) {
      if (!first) t = cv.step(seg_end, y);
      const BaseMotion b = base_at(t);
      const NodeEnergies en = col.energies(b, y);
      const double e = en.total() - r.rest_energy;
      first = false;
      double zc = 0, vc = 0;
      for (std::size_t i = 0; i < n; ++i) {
        zc += y[2 * i] / static_cast<double>(n);
        vc += y[2 * i + 1] / static_cast<double>(n);
      }
      const bool contact_now = base_contact(b, y);
      if (on_base && !contact_now && (t <= t_end || !launched)) {
        r.launch_velocity = vc;
        launched = true;
      }
      on_base = contact_now;
      if (e > r.e_max) r.e_max = e;
      if (s.sample_interval > 0 && t >= next_sample) {
        r.series.push_back({t, e, en.kinetic - rest.kinetic, en.gravitational - rest.gravitational,
                            en.interaction - rest.interaction, en.wall - rest.wall, zc, vc});
        while (next_sample <= t) next_sample += s.sample_interval;
      }
      if (e > threshold) armed = true;
      if (armed && e <= threshold) {
        r.at_rest = true;
        r.tau_r = t;
        break;
      }
    }
    const CvodeStats st = cv.stats();
    r.tap_stats.steps += st.steps;
    r.tap_stats.rhs_evals += st.rhs_evals;
    r.tap_stats.jac_evals += st.jac_evals;
    r.tap_stats.nonlinear_iters += st.nonlinear_iters;
    r.tap_stats.linear_iters += st.linear_iters;
    r.tap_stats.error_test_fails += st.error_test_fails;
  }
  r.final_time = t;
  for (std::size_t i = 0; i < n; ++i) {
    r.final_z.push_back(y[2 * i]);
    r.final_u.push_back(y[2 * i + 1]);
  }
  return r;
}

}  // namespace

BsrResult run_bsr(const BsrSettings& s, const Material& material, const core::Waveform& tap) {
  const AnyKernel k = make_kernel(s.kernel, material, s.kernel_overrides);
  return std::visit([&](const auto& kernel) { return run_with(kernel, s, material, tap); }, k);
}

}  // namespace tapdecay::bsr
