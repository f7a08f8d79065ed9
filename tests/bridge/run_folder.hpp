// The fixture of the bridge's run-file tests (test_cg_run.cpp, test_cg_multi.cpp): a temporary
// folder, a DEM run written into it, and the `tapdecay` binary run as a subprocess.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "support/cli.hpp"
#include "tapdecay/app/run.hpp"

namespace tapdecay::bridge_test {

class RunFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() / ("tapdecay_cg_test_" + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  // Runs the case into dir_/NAME.h5 and returns that path.
  std::filesystem::path run(const core::Case& c, const std::string& name) const {
    app::RunOptions o;
    o.file = dir_ / (name + ".h5");
    app::run_case(c, o);
    return o.file;
  }
  // `tapdecay ARGS`; returns the exit code, stderr into *err.
  int cli(const std::string& args, std::string* err = nullptr) const {
    const test::CliResult r = test::run_cli(args, dir_);
    if (err) *err = r.err;
    return r.code;
  }
  std::filesystem::path dir_;
};

}  // namespace tapdecay::bridge_test
