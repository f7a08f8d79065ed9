// The BSR kernels and their registry (docs/bsr.md). The registry is the AnyKernel list below: the
// name table, the factories and the parameter listings are generated from it (src/bsr/kernels.cpp).
// Adding a kernel: write include/tapdecay/bsr/kernels/<name>.hpp (see kernel.hpp for the
// interface), include it here and append its type to AnyKernel.
#pragma once

#include <string_view>
#include <variant>
#include <vector>

#include "tapdecay/bsr/kernel.hpp"
#include "tapdecay/bsr/kernels/density_aware.hpp"
#include "tapdecay/bsr/kernels/pure_bsr.hpp"
#include "tapdecay/bsr/kernels/smooth.hpp"
#include "tapdecay/bsr/kernels/wall.hpp"

namespace tapdecay::bsr {

// The registry: one entry per kernel; the first is the default.
using AnyKernel = std::variant<PureBsr, DensityAware, Smooth>;

// Names in registry order.
std::vector<std::string_view> kernel_names();
// The kernel called `name` with its parameters from the material, then the overrides applied.
// Throws InputError for an unknown name (listing the allowed ones), an unknown parameter (listing
// the kernel's parameters) or an invalid value.
AnyKernel make_kernel(std::string_view name, const Material& material,
                      const KernelOverrides& overrides = {});
// The parameters of kernel `name` with their defaults for `material` (for docs and case schemas).
std::vector<ParameterInfo> kernel_parameters(std::string_view name, const Material& material);
std::string_view kernel_summary(std::string_view name);

// The base kernel from the material (wall k and zeta, eps_w), with overrides.
WallKernel make_wall_kernel(const Material& material, const KernelOverrides& overrides = {});
std::vector<ParameterInfo> wall_parameters(const Material& material);

// Parses "name = value, name = value" (whitespace free; an empty text gives no overrides) as
// written in the case keys bsr.kernel_parameters and bsr.wall_parameters. Names are checked by
// make_kernel / make_wall_kernel; a malformed entry, a repeated name or a value that is not a
// finite number throws InputError naming `key`.
KernelOverrides parse_overrides(std::string_view text, std::string_view key);

inline std::string_view kernel_name(const AnyKernel& k) {
  return std::visit([](const auto& x) { return std::decay_t<decltype(x)>::name; }, k);
}
inline Capabilities capabilities(const AnyKernel& k) {
  return std::visit([](const auto& x) { return x.capabilities(); }, k);
}

}  // namespace tapdecay::bsr
