// The registry of normal contact laws a case can name. Adding a law: its header (a NormalModel,
// contact.hpp; linear_spring_dashpot.hpp is the model) and one line in ContactLaws below. Every
// scene is then instantiated with it (scenes.hpp), composed with each tangential sub-model, and
// a case selects it by name (DemParameters::contact_law, run.hpp).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "tapdecay/core/error.hpp"
#include "tapdecay/dem/contact.hpp"
#include "tapdecay/dem/linear_spring_dashpot.hpp"

namespace tapdecay::dem {

template <NormalModel... N>
struct LawList {};

// The registered normal laws; the first is the default.
using ContactLaws = LawList<LinearSpringDashpot>;

template <NormalModel... N>
std::vector<std::string> contact_law_names(LawList<N...>) {
  return {std::string(N::name)...};
}
// The names of the registered laws, the default first.
inline std::vector<std::string> contact_law_names() {
  return contact_law_names(ContactLaws{});
}

namespace detail {
template <class All, NormalModel First, NormalModel... Rest, class F>
decltype(auto) with_contact_law(std::string_view name, F& f) {
  if (name == First::name) return f.template operator()<First>();
  if constexpr (sizeof...(Rest) > 0) {
    return with_contact_law<All, Rest...>(name, f);
  } else {
    std::string known;
    for (const auto& n : contact_law_names(All{})) known += (known.empty() ? "" : ", ") + n;
    throw InputError({"unknown contact law \"" + std::string(name) + "\" (known: " + known + ")"});
  }
}
}  // namespace detail

// Calls f.template operator()<N>() for the law N of the list named `name` and returns its result
// (the same type for every law); InputError if no law of the list has that name.
template <NormalModel... N, class F>
decltype(auto) with_contact_law(LawList<N...> all, std::string_view name, F&& f) {
  return detail::with_contact_law<decltype(all), N...>(name, f);
}
template <class F>
decltype(auto) with_contact_law(std::string_view name, F&& f) {
  return with_contact_law(ContactLaws{}, name, f);
}

}  // namespace tapdecay::dem
