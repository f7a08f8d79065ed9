#include "tapdecay/bsr/eulerian_impl.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "tapdecay/bsr/kernels.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr {

Reconstruction parse_reconstruction(std::string_view name) {
  if (name == "first_order") return Reconstruction::first_order;
  if (name == "muscl") return Reconstruction::muscl;
  throw std::invalid_argument("unknown reconstruction '" + std::string(name) +
                              "' (expected first_order or muscl)");
}

std::vector<std::string> reconstruction_names() {
  return {"first_order", "muscl"};
}

std::string to_string(Reconstruction r) {
  switch (r) {
    case Reconstruction::first_order:
      return "first_order";
    case Reconstruction::muscl:
      return "muscl";
  }
  return "unknown";
}

template class EulerianColumn<PureBsr>;
template class EulerianColumn<DensityAware>;
template class EulerianColumn<Smooth>;

}  // namespace tapdecay::bsr
