// The bridge's case keys, one line each (docs/cases.md is generated from them). Kernels and grid
// methods are named by coarse_grain.hpp and record.hpp.
#include "tapdecay/bridge/keys.hpp"

#include "tapdecay/bridge/coarse_grain.hpp"
#include "tapdecay/bridge/record.hpp"

namespace tapdecay::bridge {

using namespace core;

std::vector<KeySpec> case_keys() {
  return {
      bool_key("coarse_grain.enabled", false,
               "Store coarse-grained profiles rho, j, V, sigma_k, T(z, t) in the run file (DEM; "
               "laterally averaged in slot2d/box3d; docs/bridge.md)."),
      choice_key("coarse_grain.kernel", "gaussian", kernel_shape_names,
                 "Kernel: Gaussian cut off at 3w (normalised over its support) or Lucy."),
      real_key("coarse_grain.width_over_d", 0.5, 1e-3, 100.0, false, false, "",
               "w/d, the kernel width (the per-axis standard deviation; docs/bridge.md)."),
      real_key("coarse_grain.spacing_over_d", 0.25, 1e-3, 100.0, false, false, "",
               "Cell width of the profiles over d; cells are multiples of it from z = 0."),
      real_key("coarse_grain.interval", 0.0, 0.0, 1e6, false, false, "s",
               "Time between snapshots (the first sample at or after each multiple); 0: every "
               "sample."),
      real_key("coarse_grain.time_width", 0.0, 0.0, 1e6, false, false, "s",
               "tau of the Gaussian time smoothing over the snapshots; 0: none."),
      choice_key("coarse_grain.boundary", "mirror_base", {"mirror_base", "none"},
                 "mirror_base: image particles below the base, fields zero under it (mass and "
                 "momentum integrate to the totals); none: the kernel spills below the base."),
      bool_key("coarse_grain.grid", false,
               "slot2d/box3d: also store full grids of the fields, (x, z) / (x, y, z), with "
               "image particles at the side walls or periodic sides (big: off by default)."),
      real_key("coarse_grain.grid_spacing_over_d", 0.25, 1e-3, 100.0, false, false, "",
               "Node spacing of the full grid over d (laterally rounded so that cells tile the "
               "footprint)."),
      choice_key("coarse_grain.method", "direct", grid_method_names,
                 "Full grid: direct sum over the particles, or deposit and FFT convolution "
                 "(error bound in docs/bridge.md). The profiles are always direct."),
  };
}

}  // namespace tapdecay::bridge
