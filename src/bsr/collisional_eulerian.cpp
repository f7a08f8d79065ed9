// The collisional_eulerian kernel's registry entry: its parameters and its runner, on the Eulerian
// grid only (eulerian_collisional.hpp; docs/bsr.md, "collisional_eulerian").
#include <string>
#include <vector>

#include "tapdecay/bsr/eulerian_collisional.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr {

namespace {

void require_eulerian(const BsrSettings& s) {
  std::vector<std::string> problems;
  if (s.discretisation != Discretisation::eulerian)
    problems.emplace_back("bsr.discretisation = " + to_string(s.discretisation) +
                          ": the collisional_eulerian kernel runs on the Eulerian grid only "
                          "(allowed: eulerian; on the Lagrangian grid use bsr.kernel = "
                          "collisional)");
  if (s.base != BaseTreatment::wall_kernel)
    problems.emplace_back(
        "bsr.base = mirror: the collisional_eulerian kernel has its own base contact (allowed: "
        "wall_kernel)");
  if (!s.wall_overrides.empty())
    problems.emplace_back(
        "bsr.wall_parameters: not used by the collisional_eulerian kernel; set its base contact "
        "with bsr.kernel_parameters (wall_stiffness, wall_damping)");
  if (!problems.empty()) throw InputError(std::move(problems));
}

}  // namespace

KernelEntry collisional_eulerian_entry() {
  KernelEntry e;
  e.name = std::string(CollisionalEulerian::name);
  e.summary = std::string(CollisionalEulerian::summary);
  e.parameters = &parameter_info<CollisionalEulerian>;
  e.validate = [](const Material& m, const KernelOverrides& o) {
    (void)make_kernel_of<CollisionalEulerian>(m, o);
  };
  e.run = [](const BsrSettings& s, const Material& m, const core::Waveform& tap,
             core::SampleSink* sink, const core::RunControl& control) {
    require_eulerian(s);
    const auto k = make_kernel_of<CollisionalEulerian>(m, s.kernel_overrides);
    return run_engine(EulerianModel<CollisionalEulerian>(k, s, m, tap), s, m, tap, sink, control);
  };
  return e;
}

}  // namespace tapdecay::bsr
