// The kernel registry (registry.hpp), the built-in kernels from the AnyKernel list (kernels.hpp),
// and the parameter helpers shared by every kernel: validation and overrides by name.
#include "tapdecay/bsr/kernels.hpp"

#include <deque>
#include <optional>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "tapdecay/bsr/collisional.hpp"
#include "tapdecay/bsr/eulerian_collisional.hpp"
#include "tapdecay/bsr/registry.hpp"
#include "tapdecay/core/error.hpp"

namespace tapdecay::bsr {

void require_valid(std::string_view kernel, const std::vector<std::string>& problems) {
  if (problems.empty()) return;
  std::vector<std::string> out;
  for (const auto& p : problems) out.push_back(std::string(kernel) + " kernel: " + p);
  throw InputError(std::move(out));
}

void check_positive(std::vector<std::string>& problems, std::string_view field, double value,
                    bool allow_zero) {
  const bool ok = std::isfinite(value) && (allow_zero ? value >= 0.0 : value > 0.0);
  if (!ok) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.*s = %.17g must be finite and %s",
                  static_cast<int>(field.size()), field.data(), value, allow_zero ? ">= 0" : "> 0");
    problems.emplace_back(buf);
  }
}

KernelOverrides parse_overrides(std::string_view text, std::string_view key) {
  KernelOverrides out;
  auto trim = [](std::string_view v) {
    while (!v.empty() && std::isspace(static_cast<unsigned char>(v.front()))) v.remove_prefix(1);
    while (!v.empty() && std::isspace(static_cast<unsigned char>(v.back()))) v.remove_suffix(1);
    return v;
  };
  auto bad = [&](std::string_view entry, const std::string& why) {
    return InputError({std::string(key) + ": '" + std::string(entry) + "' " + why +
                       " (expected \"name = value, ...\")"});
  };
  while (!trim(text).empty()) {
    const std::size_t comma = text.find(',');
    const std::string_view entry = trim(text.substr(0, comma));
    text = comma == std::string_view::npos ? std::string_view{} : text.substr(comma + 1);
    const std::size_t eq = entry.find('=');
    if (eq == std::string_view::npos) throw bad(entry, "has no '='");
    const std::string name(trim(entry.substr(0, eq)));
    const std::string value(trim(entry.substr(eq + 1)));
    if (name.empty()) throw bad(entry, "has no name");
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !std::isfinite(v))
      throw bad(entry, "does not give a finite number");
    if (!out.emplace(name, v).second) throw bad(entry, "repeats '" + name + "'");
  }
  return out;
}

namespace {

std::string join(const std::vector<std::string_view>& names) {
  std::string s;
  for (auto n : names) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

}  // namespace

void apply_overrides_impl(std::string_view kernel, const KernelOverrides& overrides,
                          const std::vector<std::string_view>& names,
                          const std::function<void(std::size_t, double)>& set) {
  std::vector<std::string> problems;
  for (const auto& [key, value] : overrides) {
    std::size_t i = 0;
    while (i < names.size() && names[i] != key) ++i;
    if (i == names.size()) {
      problems.push_back(std::string(kernel) + " kernel has no parameter '" + key +
                         "'; its parameters: " + join(names));
    } else {
      set(i, value);
    }
  }
  if (!problems.empty()) throw InputError(std::move(problems));
}

namespace {

template <std::size_t... I>
std::deque<KernelEntry> builtin_kernels(std::index_sequence<I...>) {
  return {kernel_entry<std::variant_alternative_t<I, AnyKernel>>()...};
}

// The registry, the built-in kernels first (the first is the default), in AnyKernel's order, then
// the collisional kernel (Lagrangian grid only, so not an AnyKernel: the Eulerian solvers visit
// that list) and collisional_eulerian (Eulerian grid only).
std::deque<KernelEntry>& registry() {
  static std::deque<KernelEntry> entries = [] {
    auto e = builtin_kernels(std::make_index_sequence<std::variant_size_v<AnyKernel>>{});
    e.push_back(collisional_entry());
    e.push_back(collisional_eulerian_entry());  // Eulerian grid only
    return e;
  }();
  return entries;
}

template <std::size_t... I>
AnyKernel make_builtin(std::string_view name, const Material& m, const KernelOverrides& o,
                       std::index_sequence<I...>) {
  std::optional<AnyKernel> k;
  ((std::variant_alternative_t<I, AnyKernel>::name == name
        ? (void)k.emplace(make_kernel_of<std::variant_alternative_t<I, AnyKernel>>(m, o))
        : (void)0),
   ...);
  if (!k)
    throw InputError({"'" + std::string(name) +
                      "' is not a built-in BSR kernel; built-in: " + join(kernel_names())});
  return *k;
}

}  // namespace

void add_kernel(KernelEntry entry) {
  for (auto& e : registry())
    if (e.name == entry.name) {
      e = std::move(entry);
      return;
    }
  registry().push_back(std::move(entry));
}

const KernelEntry& find_kernel(std::string_view name) {
  for (const auto& e : registry())
    if (e.name == name) return e;
  throw InputError(
      {"unknown BSR kernel '" + std::string(name) + "'; allowed: " + join(kernel_names())});
}

std::vector<std::string_view> kernel_names() {
  std::vector<std::string_view> names;
  for (const auto& e : registry()) names.push_back(e.name);
  return names;
}

AnyKernel make_kernel(std::string_view name, const Material& material,
                      const KernelOverrides& overrides) {
  find_kernel(name);  // an unknown name: the registry's message
  return make_builtin(name, material, overrides,
                      std::make_index_sequence<std::variant_size_v<AnyKernel>>{});
}

std::vector<ParameterInfo> kernel_parameters(std::string_view name, const Material& material) {
  return find_kernel(name).parameters(material);
}

std::string_view kernel_summary(std::string_view name) {
  return find_kernel(name).summary;
}

WallKernel make_wall_kernel(const Material& material, const KernelOverrides& overrides) {
  return make_kernel_of<WallKernel>(material, overrides);
}

std::vector<ParameterInfo> wall_parameters(const Material& material) {
  return parameter_info<WallKernel>(material);
}

}  // namespace tapdecay::bsr
