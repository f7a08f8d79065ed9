// The collisional kernel's registry entry: its parameters and its runner, on the Lagrangian grid
// only (the particle of a material element is its mass coordinate, which the Lagrangian nodes
// carry; docs/bsr.md, "collisional").
#include "tapdecay/bsr/collisional.hpp"

#include <string>

#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr {

namespace {

void require_lagrangian(const BsrSettings& s) {
  std::vector<std::string> problems;
  if (s.discretisation != Discretisation::lagrangian)
    problems.emplace_back(
        "bsr.discretisation = " + to_string(s.discretisation) +
        ": the collisional kernel runs on the Lagrangian grid only (allowed: lagrangian); its "
        "bodies and contacts are labelled by the mass coordinate, which the Lagrangian nodes "
        "carry (docs/bsr.md)");
  if (s.base != BaseTreatment::wall_kernel)
    problems.emplace_back(
        "bsr.base = mirror: the collisional kernel has its own base contact (allowed: "
        "wall_kernel)");
  if (!s.wall_overrides.empty())
    problems.emplace_back(
        "bsr.wall_parameters: not used by the collisional kernel; set its base contact with "
        "bsr.kernel_parameters (wall_stiffness, wall_damping)");
  if (!problems.empty()) throw InputError(std::move(problems));
}

}  // namespace

KernelEntry collisional_entry() {
  KernelEntry e;
  e.name = std::string(Collisional::name);
  e.summary = std::string(Collisional::summary);
  e.parameters = &parameter_info<Collisional>;
  e.validate = [](const Material& m, const KernelOverrides& o) {
    (void)make_kernel_of<Collisional>(m, o);
  };
  e.run = [](const BsrSettings& s, const Material& m, const core::Waveform& tap,
             core::SampleSink* sink, const core::RunControl& control) {
    require_lagrangian(s);
    const Collisional k = make_kernel_of<Collisional>(m, s.kernel_overrides);
    return run_engine(CollisionalModel(k, s), s, m, tap, sink, control);
  };
  return e;
}

}  // namespace tapdecay::bsr
