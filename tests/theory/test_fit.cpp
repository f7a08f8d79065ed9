// Tests of the least-squares fits: against closed-form linear least squares, exact synthetic data,
// seeded noisy synthetic data (recovery within 3 standard errors) and a Monte-Carlo check that the
// reported standard errors match the scatter of the estimates.
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "tapdecay/theory/fit.hpp"

namespace th = tapdecay::theory;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> n_range(int lo, int hi) {
  std::vector<double> n;
  for (int i = lo; i <= hi; ++i) n.push_back(static_cast<double>(i));
  return n;
}

// Eq. 5 evaluated here on its own (not through the library).
std::vector<double> eq5(const std::vector<double>& n, double a, double b, double c) {
  std::vector<double> tau;
  for (const double x : n) tau.push_back(a / std::pow(x, b) + c);
  return tau;
}

double sample_std(const std::vector<double>& v) {
  double mean = 0;
  for (const double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0;
  for (const double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

double rms(const std::vector<double>& v) {
  double ss = 0;
  for (const double x : v) ss += x * x;
  return std::sqrt(ss / static_cast<double>(v.size()));
}

}  // namespace

TEST(LeastSquares, StraightLineMatchesClosedForm) {
  // Weighted straight line y = a + b x; closed form (Numerical Recipes 15.2):
  //   S = sum 1/s^2, Sx = sum x/s^2, Sxx = sum x^2/s^2, Sy, Sxy;  D = S Sxx - Sx^2,
  //   a = (Sxx Sy - Sx Sxy) / D, b = (S Sxy - Sx Sy) / D, var a = Sxx / D, var b = S / D,
  //   cov ab = -Sx / D (absolute sigma).
  const std::vector<double> x{0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
  const std::vector<double> y{1.1, 2.9, 5.2, 7.1, 8.8, 11.3};
  const std::vector<double> s{0.1, 0.2, 0.1, 0.3, 0.2, 0.1};
  double S = 0, Sx = 0, Sxx = 0, Sy = 0, Sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double w = 1.0 / (s[i] * s[i]);
    S += w;
    Sx += w * x[i];
    Sxx += w * x[i] * x[i];
    Sy += w * y[i];
    Sxy += w * x[i] * y[i];
  }
  const double D = S * Sxx - Sx * Sx;
  const double a = (Sxx * Sy - Sx * Sxy) / D, b = (S * Sxy - Sx * Sy) / D;
  double chi2 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    chi2 += std::pow((y[i] - a - b * x[i]) / s[i], 2);
  }
  const th::Model line = [](double xi, const Eigen::VectorXd& p) { return p[0] + p[1] * xi; };

  th::FitOptions absolute;
  absolute.scale_covariance_by_chi2 = false;
  const th::FitResult r = th::least_squares(line, x, y, s, Eigen::Vector2d(0.0, 0.0), absolute);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_NEAR(r.params[0], a, 1e-10);
  EXPECT_NEAR(r.params[1], b, 1e-10);
  EXPECT_NEAR(r.chi2, chi2, 1e-9 * chi2);
  EXPECT_EQ(r.dof, 4);
  EXPECT_NEAR(r.reduced_chi2, chi2 / 4.0, 1e-9 * chi2);
  EXPECT_NEAR(r.covariance(0, 0), Sxx / D, 1e-8 * Sxx / D);
  EXPECT_NEAR(r.covariance(1, 1), S / D, 1e-8 * S / D);
  EXPECT_NEAR(r.covariance(0, 1), -Sx / D, 1e-8 * Sx / D);
  EXPECT_NEAR(r.std_errors[1], std::sqrt(S / D), 1e-8 * std::sqrt(S / D));

  // Relative sigma (curve_fit's absolute_sigma=False): the covariance scales by chi2 / dof.
  const th::FitResult rs = th::least_squares(line, x, y, s, Eigen::Vector2d(0.0, 0.0));
  EXPECT_NEAR(rs.covariance(1, 1), S / D * chi2 / 4.0, 1e-8 * S / D * chi2);

  // Unweighted (empty sigma) equals sigma = 1.
  const th::FitResult u = th::least_squares(line, x, y, {}, Eigen::Vector2d(0.0, 0.0));
  const th::FitResult u1 =
      th::least_squares(line, x, y, std::vector<double>(6, 1.0), Eigen::Vector2d(0.0, 0.0));
  EXPECT_NEAR(u.params[1], u1.params[1], 1e-12);
  EXPECT_NEAR(u.std_errors[1], u1.std_errors[1], 1e-12);
}

TEST(LeastSquares, NonlinearExactData) {
  // y = 3 exp(-0.7 x) + 0.2 from a poor start.
  std::vector<double> x, y;
  for (int i = 0; i < 15; ++i) {
    x.push_back(0.3 * i);
    y.push_back(3.0 * std::exp(-0.7 * 0.3 * i) + 0.2);
  }
  const th::Model m = [](double xi, const Eigen::VectorXd& p) {
    return p[0] * std::exp(-p[1] * xi) + p[2];
  };
  const th::FitResult r = th::least_squares(m, x, y, {}, Eigen::Vector3d(1.0, 2.0, 0.0));
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_NEAR(r.params[0], 3.0, 1e-8);
  EXPECT_NEAR(r.params[1], 0.7, 1e-8);
  EXPECT_NEAR(r.params[2], 0.2, 1e-8);
  EXPECT_LT(r.chi2, 1e-16);
}

TEST(LeastSquares, InvalidInputs) {
  const th::Model line = [](double xi, const Eigen::VectorXd& p) { return p[0] + p[1] * xi; };
  const Eigen::Vector2d p0(0.0, 0.0);
  EXPECT_THROW(th::least_squares(line, {1, 2, 3}, {1, 2}, {}, p0), std::invalid_argument);
  EXPECT_THROW(th::least_squares(line, {1, 2, 3}, {1, 2, 3}, {1, 1}, p0), std::invalid_argument);
  EXPECT_THROW(th::least_squares(line, {1, 2}, {1, 2}, {}, p0), std::invalid_argument);  // dof 0
  EXPECT_THROW(th::least_squares(line, {1, 2, 3}, {1, 2, 3}, {1, 0, 1}, p0), std::invalid_argument);
  EXPECT_THROW(th::least_squares(line, {1, 2, 3}, {1, 2, 3}, {1, -1, 1}, p0),
               std::invalid_argument);
  EXPECT_THROW(th::least_squares(line, {1, 2, 3}, {1, 2, 3}, {1, kNaN, 1}, p0),
               std::invalid_argument);
  EXPECT_THROW(th::least_squares(line, {1, 2, 3}, {1, kNaN, 3}, {}, p0), std::invalid_argument);
  EXPECT_THROW(th::least_squares(line, {1, 2, 3}, {1, 2, 3}, {}, Eigen::Vector2d(kNaN, 0.0)),
               std::invalid_argument);
}

TEST(FitRestTime, ExactDataRecovered) {
  // Rest times spanning ~0.05 s to ~200 s, as in the paper's parameter range.
  struct Truth {
    double a, b, c;
  };
  for (const Truth t : {Truth{18.77, 1.0, 0.384}, Truth{20.0, 0.84, 0.4}, Truth{200.0, 1.3, 0.05},
                        Truth{0.5, 0.6, 0.05}, Truth{150.0, 0.5, 3.8}}) {
    const std::vector<double> n = n_range(1, 20);
    const th::FitResult r = th::fit_rest_time(n, eq5(n, t.a, t.b, t.c), {});
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_NEAR(r.params[0], t.a, 1e-8 * t.a);
    EXPECT_NEAR(r.params[1], t.b, 1e-8);
    EXPECT_NEAR(r.params[2], t.c, 1e-8 * std::max(1.0, t.c));
    EXPECT_EQ(r.dof, 17);
  }
}

TEST(FitRestTime, NoisyDataWithinThreeSigmaAndMonteCarloErrors) {
  // Truth near the paper's fitted values; heteroscedastic Gaussian noise of 2 % of tau.
  const double a = 20.0, b = 0.84, c = 0.4;
  const std::vector<double> n = n_range(1, 20);
  const std::vector<double> tau0 = eq5(n, a, b, c);
  std::vector<double> sigma;
  for (const double t : tau0) sigma.push_back(0.02 * t);

  std::mt19937_64 rng(20170420);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr int kRealisations = 200;
  std::vector<double> est_a, est_b, est_c;           // estimates
  std::vector<double> se_a, se_b, se_c;              // reported (chi2-scaled) errors
  std::vector<double> abs_se_a, abs_se_b, abs_se_c;  // reported errors with absolute sigma
  int within3 = 0;
  th::FitOptions absolute;
  absolute.scale_covariance_by_chi2 = false;
  for (int k = 0; k < kRealisations; ++k) {
    std::vector<double> tau = tau0;
    for (std::size_t i = 0; i < tau.size(); ++i) tau[i] += sigma[i] * normal(rng);
    const th::FitResult r = th::fit_rest_time(n, tau, sigma);
    ASSERT_TRUE(r.converged) << r.message;
    est_a.push_back(r.params[0]);
    est_b.push_back(r.params[1]);
    est_c.push_back(r.params[2]);
    se_a.push_back(r.std_errors[0]);
    se_b.push_back(r.std_errors[1]);
    se_c.push_back(r.std_errors[2]);
    if (std::abs(r.params[0] - a) < 3 * r.std_errors[0] &&
        std::abs(r.params[1] - b) < 3 * r.std_errors[1] &&
        std::abs(r.params[2] - c) < 3 * r.std_errors[2]) {
      ++within3;
    }
    if (k == 0) {
      // The first realisation on its own: every parameter within 3 standard errors of the truth.
      EXPECT_LT(std::abs(r.params[0] - a), 3 * r.std_errors[0]);
      EXPECT_LT(std::abs(r.params[1] - b), 3 * r.std_errors[1]);
      EXPECT_LT(std::abs(r.params[2] - c), 3 * r.std_errors[2]);
    }
    const th::FitResult ra = th::fit_rest_time(n, tau, sigma, absolute);
    abs_se_a.push_back(ra.std_errors[0]);
    abs_se_b.push_back(ra.std_errors[1]);
    abs_se_c.push_back(ra.std_errors[2]);
    // Same estimate either way; the option only changes the covariance.
    EXPECT_NEAR(ra.params[1], r.params[1], 1e-9);
  }
  // For Gaussian errors ~99 % of the realisations lie within 3 sigma in all three parameters.
  EXPECT_GE(within3, 190);
  // Reported errors vs the Monte-Carlo scatter (the scatter of 200 samples is known to ~5 %).
  const double sa = sample_std(est_a), sb = sample_std(est_b), sc = sample_std(est_c);
  EXPECT_NEAR(rms(se_a) / sa, 1.0, 0.2);
  EXPECT_NEAR(rms(se_b) / sb, 1.0, 0.2);
  EXPECT_NEAR(rms(se_c) / sc, 1.0, 0.2);
  EXPECT_NEAR(rms(abs_se_a) / sa, 1.0, 0.2);
  EXPECT_NEAR(rms(abs_se_b) / sb, 1.0, 0.2);
  EXPECT_NEAR(rms(abs_se_c) / sc, 1.0, 0.2);
}

TEST(FitRestTime, InvalidInputs) {
  const std::vector<double> n = n_range(1, 6);
  const std::vector<double> tau = eq5(n, 10.0, 1.0, 0.4);
  EXPECT_THROW(th::fit_rest_time(n, {1.0, 2.0}, {}), std::invalid_argument);
  EXPECT_THROW(th::fit_rest_time({1, 2, 3}, {3, 2, 1}, {}), std::invalid_argument);  // dof 0
  EXPECT_THROW(th::fit_rest_time(n, tau, {1, 1, 1}), std::invalid_argument);
  EXPECT_THROW(th::fit_rest_time(n, tau, {1, 1, 1, 0, 1, 1}), std::invalid_argument);
  EXPECT_THROW(th::fit_rest_time({0, 1, 2, 3, 4, 5}, tau, {}), std::invalid_argument);
  EXPECT_THROW(th::fit_rest_time({2, 2, 2, 2, 2, 2}, tau, {}), std::invalid_argument);
}

TEST(FitRestTimeFixedGamma, ExactDataRecoveredAndGammaKept) {
  // tau = 1.7 / N^0.9 + 0.38 with gamma held at 0.38: alpha = 1.7, beta = 0.9 exactly.
  std::vector<double> n, tau;
  for (double x : {1.0, 2.0, 4.0, 7.0, 12.0, 20.0}) {
    n.push_back(x);
    tau.push_back(1.7 / std::pow(x, 0.9) + 0.38);
  }
  const th::FitResult r = th::fit_rest_time_fixed_gamma(n, tau, {}, 0.38);
  ASSERT_TRUE(r.converged) << r.message;
  ASSERT_EQ(r.params.size(), 2);
  EXPECT_NEAR(r.params[0], 1.7, 1e-8);
  EXPECT_NEAR(r.params[1], 0.9, 1e-8);
  EXPECT_EQ(r.dof, 4);
  // A wrong gamma cannot be absorbed: the fit is worse than with the true one.
  EXPECT_GT(th::fit_rest_time_fixed_gamma(n, tau, {}, 0.2).chi2, 1e3 * r.chi2 + 1e-12);
  EXPECT_THROW(th::fit_rest_time_fixed_gamma({1, 2}, {1, 2}, {}, 0.1), std::invalid_argument);
  EXPECT_THROW(th::fit_rest_time_fixed_gamma(n, tau, {}, std::nan("")), std::invalid_argument);
}

TEST(FitRestTimeSharedBeta, ExactAndNoisy) {
  const double beta = 0.84;
  const std::vector<double> alphas{5.0, 20.0, 80.0}, gammas{0.1, 0.4, 1.5};
  const std::vector<double> n = n_range(1, 20);

  std::vector<th::RestTimeSet> exact;
  for (std::size_t s = 0; s < alphas.size(); ++s) {
    exact.push_back({n, eq5(n, alphas[s], beta, gammas[s]), {}});
  }
  const th::JointFitResult e = th::fit_rest_time_shared_beta(exact);
  ASSERT_TRUE(e.converged) << e.message;
  EXPECT_NEAR(e.beta, beta, 1e-8);
  ASSERT_EQ(e.alpha.size(), 3U);
  for (std::size_t s = 0; s < alphas.size(); ++s) {
    EXPECT_NEAR(e.alpha[s], alphas[s], 1e-8 * alphas[s]);
    EXPECT_NEAR(e.gamma[s], gammas[s], 1e-8);
  }
  EXPECT_EQ(e.dof, 60 - 7);

  // Noisy sets (2 % of tau), different lengths per set.
  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<th::RestTimeSet> noisy;
  for (std::size_t s = 0; s < alphas.size(); ++s) {
    const std::vector<double> ns = n_range(1, 12 + 4 * static_cast<int>(s));
    th::RestTimeSet set{ns, eq5(ns, alphas[s], beta, gammas[s]), {}};
    for (std::size_t i = 0; i < ns.size(); ++i) {
      set.sigma.push_back(0.02 * set.tau[i]);
      set.tau[i] += set.sigma[i] * normal(rng);
    }
    noisy.push_back(set);
  }
  const th::JointFitResult r = th::fit_rest_time_shared_beta(noisy);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_GT(r.beta_err, 0.0);
  EXPECT_LT(std::abs(r.beta - beta), 3 * r.beta_err);
  for (std::size_t s = 0; s < alphas.size(); ++s) {
    EXPECT_LT(std::abs(r.alpha[s] - alphas[s]), 3 * r.alpha_err[s]) << "set " << s;
    EXPECT_LT(std::abs(r.gamma[s] - gammas[s]), 3 * r.gamma_err[s]) << "set " << s;
  }
  EXPECT_EQ(r.dof, 12 + 16 + 20 - 7);

  // A single set reproduces fit_rest_time.
  const th::JointFitResult one = th::fit_rest_time_shared_beta({noisy[1]});
  const th::FitResult single = th::fit_rest_time(noisy[1].n, noisy[1].tau, noisy[1].sigma);
  EXPECT_NEAR(one.beta, single.params[1], 1e-8);
  EXPECT_NEAR(one.beta_err, single.std_errors[1], 1e-6 * single.std_errors[1]);
  EXPECT_NEAR(one.alpha[0], single.params[0], 1e-7);

  EXPECT_THROW(th::fit_rest_time_shared_beta({}), std::invalid_argument);
  EXPECT_THROW(th::fit_rest_time_shared_beta({{n, {1.0, 2.0}, {}}}), std::invalid_argument);
  EXPECT_THROW(th::fit_rest_time_shared_beta({{{1, 2}, {2, 1}, {}}}), std::invalid_argument);
}

TEST(MeanOf, MeanAndStandardError) {
  // {1, 2, 3, 4}: mean 2.5, sample variance (2.25 + 0.25 + 0.25 + 2.25) / 3 = 5/3,
  //   SEM = sqrt(5/3) / 2 = 0.64549722436790281.
  const th::MeanWithError m = th::mean_of({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(m.sem, 0.64549722436790281, 1e-15);
  EXPECT_EQ(m.count, 4);
  const th::MeanWithError one = th::mean_of({0.84});
  EXPECT_DOUBLE_EQ(one.mean, 0.84);
  EXPECT_TRUE(std::isnan(one.sem));
  EXPECT_EQ(one.count, 1);
  EXPECT_THROW(th::mean_of({}), std::invalid_argument);
  EXPECT_THROW(th::mean_of({1.0, kNaN}), std::invalid_argument);
}
