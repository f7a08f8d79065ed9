// An ensemble of DEM runs to rest that differ only by a tiny change of the tap's amplitude
// (member k: relative shift k 1e-9): the chaotic column's tau_r is a distribution, and tests of
// one engine against another compare ensembles, not single runs.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tapdecay/core/case.hpp"
#include "tapdecay/dem/run.hpp"

namespace tapdecay::test_support {

// The case setting that makes member k of an ensemble.
inline std::string member_shift(int k) {
  char shift[64];
  std::snprintf(shift, sizeof shift, "tap.amplitude_relative_shift=%.3e", k * 1e-9);
  return shift;
}

struct RestTimeStats {
  double mean = 0, sd = 0, sem = 0;  // s: the members' mean, standard deviation, standard error
};

// Runs `members` members of the case given by `sets` to rest (each must reach it) and returns
// the statistics of their tau_r.
inline RestTimeStats rest_time_ensemble(const std::vector<std::string>& sets, int members) {
  std::vector<double> t;
  for (int k = 0; k < members; ++k) {
    auto s = sets;
    s.push_back(member_shift(k));
    const dem::TapResult r =
        dem::run_dem(dem::dem_parameters(core::Case::from_string("", "test", s)));
    EXPECT_TRUE(r.at_rest);
    t.push_back(r.tau_r);
  }
  RestTimeStats st;
  for (double x : t) st.mean += x / members;
  for (double x : t) st.sd += members > 1 ? (x - st.mean) * (x - st.mean) / (members - 1) : 0.0;
  st.sd = std::sqrt(st.sd);
  st.sem = st.sd / std::sqrt(static_cast<double>(members));
  return st;
}

}  // namespace tapdecay::test_support
