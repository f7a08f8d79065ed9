#include "tapdecay/bsr/run.hpp"

#include <string>

#include "tapdecay/bsr/registry.hpp"

namespace tapdecay::bsr {
namespace {

// Keeps what the old in-memory interface returns: the series and the profiles.
class Collector final : public core::SampleSink {
 public:
  explicit Collector(BsrResult& r) : r_(r) {}
  void sample(const core::Sample& x) override {
    r_.series.push_back(
        {x.time, x.energy, x.kinetic, x.gravitational, x.interaction, x.wall, x.z_cm, x.v_cm});
    if (x.profile) {
      r_.profile_time.push_back(x.time);
      r_.profile_base.push_back(x.grid_position);
      r_.profiles.push_back(*x.profile);
    }
  }

 private:
  BsrResult& r_;
};

}  // namespace

BsrResult run_bsr(const BsrSettings& s, const Material& material, const core::Waveform& tap) {
  BsrResult r;
  Collector collect(r);
  const BsrRun run = find_kernel(s.kernel).run(s, material, tap, &collect, {});
  const core::TapResult& t = run.result;
  r.at_rest = t.at_rest;
  r.tau_r = t.tau_r;
  r.e0 = t.e0;
  r.e_max = t.e_max;
  r.v_peak = t.v_peak;
  r.launch_velocity = t.launch_velocity;
  r.relaxed_height = t.relaxed_height;
  r.rest_energy = t.rest_energy;
  r.final_time = t.final_time;
  r.dissipated_work = t.dissipated_work;
  r.energy_budget_residual = t.energy_budget_residual;
  r.mass_lost = t.mass_lost;
  r.final_rest_energy = t.final_rest_energy;
  r.relax_stats = run.relax_stats;
  r.tap_stats = run.tap_stats;
  r.cell_width = run.cell_width;
  r.rest_z = t.rest_z;
  r.final_z = t.final_z;
  r.final_u = t.final_v;
  return r;
}

Discretisation parse_discretisation(std::string_view name) {
  if (name == "lagrangian") return Discretisation::lagrangian;
  if (name == "eulerian") return Discretisation::eulerian;
  throw std::invalid_argument("unknown discretisation '" + std::string(name) +
                              "' (allowed: lagrangian, eulerian)");
}

std::string to_string(Discretisation d) {
  return d == Discretisation::eulerian ? "eulerian" : "lagrangian";
}

}  // namespace tapdecay::bsr
