// Error types shared by all modules. Each carries a message meant for the user; the CLI maps them
// to exit codes (see docs/cases.md).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace tapdecay {

// Exit codes of the CLI.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;    // a run failed (blow-up, I/O)
inline constexpr int kExitBadInput = 2;   // invalid case file, key, value or command line
inline constexpr int kExitNotAtRest = 3;  // the run ended at protocol.max_time before tau_r

// Invalid user input: a case file, a --set override, a command-line value. Holds every problem
// found, so that the user can fix them all at once.
class InputError : public std::runtime_error {
 public:
  explicit InputError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

// A simulation that cannot proceed (NaN, excessive overlap): names the particle, the time and the
// cause.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tapdecay
