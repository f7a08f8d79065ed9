// Up-front limits: what a case asks of memory, disk and the number's range, estimated from its keys
// and refused before anything runs or is written (docs/cases.md, "Limits").
#pragma once

#include <cstddef>
#include <string>

#include "tapdecay/core/case.hpp"

namespace tapdecay::app {

// The most runs of one sweep (points x ensemble members): each is prepared up front.
inline constexpr std::size_t kMaxSweepRuns = 100000;
// The most estimated output of one run (estimate_output()); trajectories and profiles are held in
// memory until the run ends.
inline constexpr double kMaxOutputGiB = 8.0;
// The most nodes (Lagrangian) or cells (Eulerian) of a continuum run: CVODE holds a banded
// Jacobian of this many rows.
inline constexpr double kMaxContinuumNodes = 1e7;

// A run's length for the estimate: the tap plus this many times the theory's rest time (Eq. 5, the
// largest of its variants), or protocol.max_time if shorter. An estimate, not a bound: a bed that
// settles far slower than the theory (friction, a chaotic column) runs on to max_time.
inline constexpr double kRunTimeOverRestTime = 100.0;

// The output of one run: samples = run_time / output.sample_interval (+1), each with the /series
// row, the /trajectories rows (N x 2 doubles in column1d, N x 6 in slot2d/box3d) and the
// continuum's /profiles row.
struct OutputEstimate {
  double run_time = 0.0;  // s
  double samples = 0.0;
  double bytes_per_sample = 0.0;
  double bytes() const { return samples * bytes_per_sample; }
};
OutputEstimate estimate_output(const core::Case& c);

// The checks of one run before prepare() builds it: its run name is a safe file name, the derived
// quantities (m, E0, dt, the tap's duration) are finite and positive, the column has no keys it
// cannot honour (friction, periodic sides), estimate_output() is within kMaxOutputGiB and a
// continuum grid within kMaxContinuumNodes.
// Throws InputError naming the keys.
void check_run_limits(const core::Case& c);

// A sweep's size (points x sweep.ensemble <= kMaxSweepRuns, computed without overflow) and the
// run limits of its base case. Throws InputError.
void check_sweep_limits(const core::Case& c);

}  // namespace tapdecay::app
