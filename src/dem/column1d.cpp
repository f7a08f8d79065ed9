#include "tapdecay/dem/column1d.hpp"

namespace tapdecay::dem {

// The default law's column, compiled once (column1d.hpp declares it extern).
template class ColumnScene<ContactLaw<LinearSpringDashpot, NoFriction>>;

}  // namespace tapdecay::dem
