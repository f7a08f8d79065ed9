// The default law's multi-column scenes, compiled once (box3d.hpp declares them extern).
#include "tapdecay/dem/box3d_impl.hpp"

namespace tapdecay::dem {

template class BoxScene<ContactLaw<LinearSpringDashpot, NoFriction>>;
template class BoxScene<ContactLaw<LinearSpringDashpot, LinearHistoryCoulomb>>;

}  // namespace tapdecay::dem
