// Progress of long runs: a bar on a terminal, a line every few seconds otherwise (logs, CI).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "tapdecay/core/protocol.hpp"

namespace tapdecay::app {

class ProgressPrinter final : public core::SampleSink {
 public:
  explicit ProgressPrinter(std::FILE* out = stderr, double line_interval_s = 10.0);
  ~ProgressPrinter() override;
  // The bar shows log(E/E0) / log(threshold): how far the energy has decayed on a log scale.
  void progress(double t, double energy_over_e0, double threshold) override;
  void done();

 private:
  std::FILE* out_;
  bool tty_;
  bool drawn_ = false;
  double line_interval_s_;
  std::chrono::steady_clock::time_point last_line_;
};

}  // namespace tapdecay::app
