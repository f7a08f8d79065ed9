// Every scene instantiation a case can pick: the 1D column and the multi-column scene without and
// with friction, for every registered normal law (contact_laws.hpp), as one std::variant, so that
// the case loader picks one and no virtual call happens per contact.
#pragma once

#include <variant>

#include "tapdecay/dem/box3d.hpp"
#include "tapdecay/dem/column1d.hpp"
#include "tapdecay/dem/contact_laws.hpp"

namespace tapdecay::dem {

template <NormalModel... N>
auto scene_variant(LawList<N...>) -> std::variant<ColumnScene<ContactLaw<N, NoFriction>>...,
                                                  BoxScene<ContactLaw<N, NoFriction>>...,
                                                  BoxScene<ContactLaw<N, LinearHistoryCoulomb>>...>;

// For the default law alone: std::variant<Column1D, Box3D<false>, Box3D<true>>.
using SceneVariant = decltype(scene_variant(ContactLaws{}));

}  // namespace tapdecay::dem
