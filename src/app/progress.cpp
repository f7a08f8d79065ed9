#include "tapdecay/app/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace tapdecay::app {

ProgressPrinter::ProgressPrinter(std::FILE* out, double line_interval_s)
    : out_(out),
      tty_(isatty(fileno(out)) != 0),
      line_interval_s_(line_interval_s),
      last_line_(std::chrono::steady_clock::now()) {}

ProgressPrinter::~ProgressPrinter() {
  done();
}

void ProgressPrinter::progress(double t, double energy_over_e0, double threshold) {
  const double frac = energy_over_e0 > 0
                          ? std::clamp(std::log(energy_over_e0) / std::log(threshold), 0.0, 1.0)
                          : 1.0;
  if (tty_) {
    constexpr int width = 30;
    const int filled = static_cast<int>(frac * width);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '-');
    std::fprintf(out_, "\r[%s] t = %9.3f s  E/E0 = %8.2e (rest at %.0e)", bar.c_str(), t,
                 energy_over_e0, threshold);
    std::fflush(out_);
    drawn_ = true;
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_line_).count() < line_interval_s_) return;
  last_line_ = now;
  std::fprintf(out_, "progress: t = %.3f s, E/E0 = %.3e (rest at %.0e), %3.0f %% of the decay\n", t,
               energy_over_e0, threshold, 100.0 * frac);
  std::fflush(out_);
}

void ProgressPrinter::done() {
  if (drawn_) {
    std::fprintf(out_, "\r%*s\r", 80, "");
    std::fflush(out_);
    drawn_ = false;
  }
}

}  // namespace tapdecay::app
