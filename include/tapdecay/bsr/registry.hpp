// The kernel registry of the continuum engine: every kernel by name, with its parameters and a
// runner that integrates a case with it on either grid. The built-in kernels (kernels.hpp's
// AnyKernel list) are registered on first use; a kernel defined elsewhere (a test, a user's file)
// is one call of register_kernel<K>() (docs/architecture.md, "Adding a BSR kernel").
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/bsr/engine.hpp"
#include "tapdecay/bsr/kernel.hpp"
#include "tapdecay/bsr/settings.hpp"
#include "tapdecay/core/protocol.hpp"

namespace tapdecay::bsr {

// One continuum run: the protocol's result, CVODE's statistics and the Eulerian cell width (m).
struct BsrRun {
  core::TapResult result;
  CvodeStats relax_stats, tap_stats;
  double cell_width = 0.0;
};

struct KernelEntry {
  std::string name, summary;
  std::function<std::vector<ParameterInfo>(const Material&)> parameters;
  // Throws InputError for an invalid parameter or override.
  std::function<void(const Material&, const KernelOverrides&)> validate;
  // control: checkpoints and resume (core/protocol.hpp); {} for a plain run.
  std::function<BsrRun(const BsrSettings&, const Material&, const core::Waveform&,
                       core::SampleSink*, const core::RunControl&)>
      run;
};

// Adds (or replaces) a kernel by its name.
void add_kernel(KernelEntry entry);
// Throws InputError naming the registered kernels if there is none called `name`.
const KernelEntry& find_kernel(std::string_view name);

// The protocol's settings of a continuum run.
inline core::ProtocolSettings protocol_settings(const BsrSettings& s) {
  return {s.rest_threshold,    s.max_time,      s.sample_interval,
          s.relax_kinetic_tol, s.settle_window, s.settle_kinetic_fraction};
}

template <class Model>
BsrRun run_engine(Model model, const BsrSettings& s, const Material& mat, const core::Waveform& tap,
                  core::SampleSink* sink, const core::RunControl& control = {}) {
  BsrEngine<Model> engine(std::move(model), s, mat);
  BsrRun out;
  out.result = core::run_protocol(engine, tap, protocol_settings(s), sink, control);
  out.relax_stats = engine.relax_stats();
  out.tap_stats = engine.tap_stats();
  out.cell_width = engine.cell_width();
  return out;
}

template <class K>
std::vector<ParameterInfo> parameter_info(const Material& m) {
  const auto p = K::Parameters::from_material(m);
  std::vector<ParameterInfo> out;
  for (const auto& f : K::Parameters::fields()) out.push_back({f.name, f.unit, f.doc, p.*f.member});
  return out;
}

// The kernel with its parameters from the material, then the overrides applied and checked.
template <class K>
K make_kernel_of(const Material& m, const KernelOverrides& o) {
  auto p = K::Parameters::from_material(m);
  apply_overrides(K::name, p, K::Parameters::fields(), o);
  return K(p);
}

template <Kernel K>
KernelEntry kernel_entry() {
  KernelEntry e;
  e.name = std::string(K::name);
  e.summary = std::string(K::summary);
  e.parameters = &parameter_info<K>;
  e.validate = [](const Material& m, const KernelOverrides& o) { (void)make_kernel_of<K>(m, o); };
  e.run = [](const BsrSettings& s, const Material& m, const core::Waveform& tap,
             core::SampleSink* sink, const core::RunControl& control) {
    const K k = make_kernel_of<K>(m, s.kernel_overrides);
    if (s.discretisation == Discretisation::eulerian)
      return run_engine(EulerianModel<K>(k, s, m, tap), s, m, tap, sink, control);
    return run_engine(LagrangianModel<K>(k, s, m), s, m, tap, sink, control);
  };
  return e;
}

template <Kernel K>
void register_kernel() {
  add_kernel(kernel_entry<K>());
}

}  // namespace tapdecay::bsr
