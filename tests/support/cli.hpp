// What the tests that run the `tapdecay` binary as a subprocess share (tests/app, tests/bridge): a
// fresh temporary folder per test, the binary run with its output captured, a small column case.
// Register such a test with `tapdecay_test(... CLI)` (tests/CMakeLists.txt), which defines
// TAPDECAY_CLI as the binary's path.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#ifndef TAPDECAY_CLI
#error "TAPDECAY_CLI must give the path of the tapdecay binary (tapdecay_test(... CLI))"
#endif

namespace tapdecay::test {

namespace fs = std::filesystem;

// A file's bytes ("" if it cannot be read).
inline std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline ::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << part << "' not found in:\n" << text;
}

struct CliResult {
  int code = -1;   // the exit code; -1 if killed by a signal
  int signal = 0;  // the signal that ended it, if any
  std::string out, err;
  double seconds = 0.0;  // wall time
};

struct CliOptions {
  std::string setup;  // a shell command run first in the same shell, e.g. "ulimit -f 60"
  std::string tag;    // keeps the capture files of runs at once apart
  int timeout_s = 0;  // > 0: killed by timeout(1) after this many seconds
};

// Runs `tapdecay ARGS` (a shell command line) with stdout and stderr captured in files in
// `scratch`, stdin empty.
inline CliResult run_cli(const std::string& args, const fs::path& scratch,
                         const CliOptions& o = {}) {
  const fs::path out = scratch / ("stdout" + o.tag + ".txt");
  const fs::path err = scratch / ("stderr" + o.tag + ".txt");
  const std::string timeout = o.timeout_s > 0 ? "timeout " + std::to_string(o.timeout_s) + " " : "";
  const std::string cmd = (o.setup.empty() ? "" : o.setup + "; ") + timeout + "'" + TAPDECAY_CLI +
                          "' " + args + " >'" + out.string() + "' 2>'" + err.string() +
                          "' </dev/null";
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // sh reports a child killed by a signal as exit code 128 + signal.
  if (status != -1 && WIFEXITED(status)) {
    r.code = WEXITSTATUS(status);
    if (r.code > 128) r.signal = r.code - 128, r.code = -1;
  }
  r.out = slurp(out);
  r.err = slurp(err);
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(err, ec);
  return r;
}

// A small, cheap column (N = 3, eps = 0.5, A/d = 0.3, at rest well before max_time = 2 s) writing
// to `out_dir`, with `output_extra` appended inside [output] (e.g. "trajectories = true\n") and
// then `extra` (further tables).
inline std::string small_column_case(const fs::path& out_dir, double sample_interval = 1e-2,
                                     const std::string& output_extra = "") {
  std::ostringstream s;
  s << "[scene]\nn_particles = 3\n[contact]\nrestitution = 0.5\n[tap]\namplitude_over_d = 0.3\n"
       "[protocol]\nmax_time = 2.0\n[output]\ndirectory = \""
    << out_dir.string() << "\"\nsample_interval = " << sample_interval << "\n"
    << output_extra;
  return s.str();
}

// A fresh temporary folder per test (dir_), removed afterwards; run() runs the binary there.
class CliTest : public ::testing::Test {
 protected:
  explicit CliTest(std::string prefix = "tapdecay_cli_test_") : prefix_(std::move(prefix)) {}
  void SetUp() override {
    std::random_device rd;
    dir_ =
        fs::temp_directory_path() / (prefix_ + std::to_string(rd()) + "_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  CliResult run(const std::string& args, const CliOptions& o = {}) const {
    return run_cli(args, dir_, o);
  }
  // The small column case (small_column_case) as dir_/NAME, writing to out_dir().
  fs::path write_case(const std::string& name, const std::string& extra = "",
                      double sample_interval = 1e-2, const std::string& output_extra = "") const {
    const fs::path file = dir_ / name;
    std::ofstream(file) << small_column_case(out_dir(), sample_interval, output_extra) << extra;
    return file;
  }
  fs::path out_dir() const { return dir_ / "out"; }
  std::string out_set() const { return " --set 'output.directory=\"" + out_dir().string() + "\"'"; }
  // A path in single quotes for the shell (built by appending: GCC 12 warns falsely on
  // "'" + string + "'").
  static std::string q(const fs::path& p) {
    std::string s(1, '\'');
    s += p.string();
    s += '\'';
    return s;
  }

  std::string prefix_;
  fs::path dir_;
};

}  // namespace tapdecay::test
