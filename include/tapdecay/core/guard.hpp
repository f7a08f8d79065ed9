// Guards that stop a run whose numbers cannot be right: the DEM's energy watch (docs/model.md,
// "The energy guard") and the continuum's Eq. 17 budget (docs/bsr.md, "Energy budget (Eq. 17)").
// A guard does not throw: the engine stops advancing, the protocol returns its result with
// `GuardStop` filled in, the app writes the run file with that status and then exits 1
// (src/app/run.cpp), so that the state the run reached is kept for a look.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace tapdecay::core {

// Why a guard stopped a run: the run's status ("unstable", "budget_exceeded") and the
// diagnostic; an empty status: no guard stopped it.
struct GuardStop {
  std::string status;
  std::string message;
  bool stopped() const { return !status.empty(); }
};

// E(t) (relative to the rest state) of a bed that only the base can drive. During the tap it stays
// below tap_limit; once the tap has ended no energy can enter, so E(t) may not rise more than
// rise_tolerance above the lowest value it has had since then (velocity-Verlet's energy error in
// the contacts fluctuates, docs/model.md). Two or three comparisons per look.
class EnergyWatch {
 public:
  void begin(double tap_end, double tap_limit, double rise_tolerance) {
    tap_end_ = tap_end;
    limit_ = tap_limit;
    tolerance_ = rise_tolerance;
    lowest_ = std::numeric_limits<double>::infinity();
  }
  // False once E(t) = e at time t is past its bound (also for a NaN).
  bool ok(double t, double e) {
    if (e < lowest_ && t > tap_end_) {
      lowest_ = e;
      limit_ = e + tolerance_;
    }
    return e <= limit_;
  }
  double limit() const { return limit_; }
  // For checkpoints: everything a later look depends on.
  std::vector<double> state() const { return {tap_end_, limit_, tolerance_, lowest_}; }
  bool set_state(const std::vector<double>& s) {
    if (s.size() != 4) return false;
    tap_end_ = s[0], limit_ = s[1], tolerance_ = s[2], lowest_ = s[3];
    return true;
  }
  bool after_tap() const { return lowest_ < std::numeric_limits<double>::infinity(); }
  double lowest() const { return lowest_; }

 private:
  double tap_end_ = 0.0, limit_ = std::numeric_limits<double>::infinity(), tolerance_ = 0.0;
  double lowest_ = std::numeric_limits<double>::infinity();
};

}  // namespace tapdecay::core
