// The built-in kernels' Lagrangian columns, compiled once.
#include "tapdecay/bsr/lagrangian_impl.hpp"

namespace tapdecay::bsr {

template class LagrangianColumn<PureBsr>;
template class LagrangianColumn<DensityAware>;
template class LagrangianColumn<Smooth>;

}  // namespace tapdecay::bsr
