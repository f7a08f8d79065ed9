// The theory's command-line faces: the line evaluator (tapdecay theory --eval) and the Eq. 5 fit of
// a CSV table (tapdecay fit), against hand values and synthetic data of known parameters.
#include <cmath>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tapdecay/theory/commands.hpp"

namespace th = tapdecay::theory;

namespace {

std::string evaluate(const std::string& requests) {
  std::istringstream in(requests);
  std::ostringstream out;
  th::evaluate_lines(in, out);
  return out.str();
}

TEST(EvaluateLines, AnswersEachLine) {
  // gamma_launch: 2 * 4.905 / 9.81 = 1; Eq. 5: 2 / 4^0.5 + 0.25 = 1.25; Eq. 22 at r = 1: the mean
  // (0.9 + 0.5) / 2 = 0.7; Eq. 26 with d = 3 sqrt(2) L eta: 1; f(0) = 1; Eq. 18: 8 * 1 / (2 * 4) =
  // 1; Eq. 12 with eps = 0.1, threshold 1e-5: ln 1e-5 / ln 0.1 = 5; Eq. 11 the same over 2.
  EXPECT_EQ(evaluate("gamma_launch 4.905 9.81\n"
                     "rest_time_model 4 2 0.5 0.25\n"
                     "restitution_with_walls 0.9 0.5 1\n"
                     "friction_factor 0 0.3333 0.05\n"
                     "column_height 8 2 4 1\n"),
            "1\n1.25\n0.7\n1\n1\n");
  EXPECT_NEAR(std::stod(evaluate("wall_collision_ratio 4.242640687119285 1 1\n")), 1.0, 1e-15);
  EXPECT_NEAR(std::stod(evaluate("rest_collisions_printed 0.1 1e-5\n")), 5.0, 1e-14);
  EXPECT_NEAR(std::stod(evaluate("rest_collisions 0.1 1e-5 1\n")), 2.5, 1e-14);
  // Eq. 15 with n_r = 2: (2 * 4.905 / 9.81) * (0.5 + 0.25) = 0.75.
  EXPECT_NEAR(std::stod(evaluate("alpha 0.5 4.905 9.81 2\n")), 0.75, 1e-15);
  EXPECT_EQ(evaluate("alpha 1.5 1 9.81 2\n"), "nan\n");  // eps out of range
  EXPECT_EQ(evaluate("rest_collisions 1 1e-5 1\n"), "inf\n");
  EXPECT_EQ(evaluate("nonsense 1\n").rfind("error: unknown formula", 0), 0u);
  EXPECT_EQ(evaluate("alpha 1\n").rfind("error: alpha takes 4 arguments", 0), 0u);
  EXPECT_EQ(evaluate("alpha 0.5 x 9.81 2\n").rfind("error: 'x' is not a number", 0), 0u);
}

TEST(FitTable, RecoversEq5PerSet) {
  // Two sets of exact Eq. 5 data: (2, 0.84, 0.4) and (5, 1, 1).
  std::ostringstream csv;
  csv.precision(17);
  csv << "set,n,tau,sigma\n";
  for (int n = 1; n <= 20; n += 3) {
    csv << "7," << n << "," << 2.0 / std::pow(n, 0.84) + 0.4 << ",0.01\n";
    csv << "3," << n << "," << 5.0 / n + 1.0 << ",0.01\n";
  }
  std::istringstream in(csv.str());
  const std::string json = th::fit_rest_time_table(in, false);
  EXPECT_EQ(json.find("{\"set\": 7, \"points\": 7, \"alpha\": "), 1u) << json;
  EXPECT_NE(json.find("{\"set\": 3, \"points\": 7"), std::string::npos) << json;
  auto value = [&](std::size_t from, const std::string& key) {
    const auto at = json.find("\"" + key + "\": ", from);
    return std::stod(json.substr(at + key.size() + 4));
  };
  const auto second = json.find("\"set\": 3");
  EXPECT_NEAR(value(0, "alpha"), 2.0, 1e-6);
  EXPECT_NEAR(value(0, "beta"), 0.84, 1e-6);
  EXPECT_NEAR(value(0, "gamma"), 0.4, 1e-6);
  EXPECT_NEAR(value(second, "alpha"), 5.0, 1e-6);
  EXPECT_NEAR(value(second, "beta"), 1.0, 1e-6);
  EXPECT_NEAR(value(second, "gamma"), 1.0, 1e-6);
  EXPECT_NE(json.find("\"converged\": true"), std::string::npos);
}

TEST(FitTable, ReportsBadSetsAndRejectsBadTables) {
  std::istringstream few("n,tau\n1,2\n2,1.5\n");  // 2 points: no fit, a message
  const std::string json = th::fit_rest_time_table(few, true);
  EXPECT_NE(json.find("\"alpha\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"converged\": false"), std::string::npos) << json;
  std::istringstream no_tau("n,t\n1,2\n");
  EXPECT_THROW(th::fit_rest_time_table(no_tau, false), std::invalid_argument);
  std::istringstream ragged("n,tau\n1,2,3\n");
  EXPECT_THROW(th::fit_rest_time_table(ragged, false), std::invalid_argument);
  std::istringstream text("n,tau\n1,x\n");
  EXPECT_THROW(th::fit_rest_time_table(text, false), std::invalid_argument);
}

}  // namespace
