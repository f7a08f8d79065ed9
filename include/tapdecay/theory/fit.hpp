// Weighted nonlinear least squares (Levenberg-Marquardt, Eigen only) and the rest-time fits of
// Windows-Yule et al., PRE 96, 042902 (2017): Eq. 5, tau_r = alpha / N^beta + gamma, fitted per
// data set or with one beta shared by several sets, and the mean of beta over data sets (Sec. IV
// A).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace tapdecay::theory {

struct FitOptions {
  int max_iterations = 200;  // accepted + rejected LM steps
  double tolerance = 1e-12;  // relative tolerance on chi2 reduction, step size and gradient
  // true: covariance = (J^T W J)^-1 * chi2 / dof, as scipy.optimize.curve_fit with
  // absolute_sigma=False (sigma are relative weights); false: sigma are absolute errors.
  bool scale_covariance_by_chi2 = true;
};

struct FitResult {
  Eigen::VectorXd params;      // best-fit parameters
  Eigen::VectorXd std_errors;  // sqrt(diag(covariance)); NaN where the covariance is singular
  Eigen::MatrixXd covariance;
  double chi2 = 0;          // sum of squared weighted residuals ((y - model) / sigma)^2
  int dof = 0;              // number of points - number of parameters
  double reduced_chi2 = 0;  // chi2 / dof
  int iterations = 0;
  bool converged = false;
  std::string message;
};

using Model = std::function<double(double x, const Eigen::VectorXd& p)>;
// Weighted residuals r(p) (length fixed by the caller); chi2 = |r|^2.
using ResidualFunction = std::function<Eigen::VectorXd(const Eigen::VectorXd& p)>;

// Minimise sum_i ((y_i - model(x_i, p)) / sigma_i)^2 from p0 (sigma empty: all 1, unweighted).
// Throws std::invalid_argument on size mismatch, dof < 1, non-positive or non-finite sigma and
// non-finite data.
FitResult least_squares(const Model& model, const std::vector<double>& x,
                        const std::vector<double>& y, const std::vector<double>& sigma,
                        Eigen::VectorXd p0, const FitOptions& options = {});

// The Levenberg-Marquardt core used by every fit here: minimise |r(p)|^2 over p, r of length
// n_residuals. Jacobian by central differences with a relative step; covariance (J^T J)^-1 (times
// chi2 / dof when options.scale_covariance_by_chi2).
FitResult least_squares_residuals(const ResidualFunction& residuals, int n_residuals,
                                  Eigen::VectorXd p0, const FitOptions& options = {});

// Eq. 5 as a function: alpha / n^beta + gamma.
double rest_time_model(double n, double alpha, double beta, double gamma);

// Fit Eq. 5, tau = alpha / N^beta + gamma, params (alpha, beta, gamma). sigma empty = unweighted.
// The start is found from the data: for beta on a grid, alpha and gamma follow from a weighted
// linear fit; the best grid point seeds the LM iteration. Needs N > 0 and at least 4 points.
FitResult fit_rest_time(const std::vector<double>& n, const std::vector<double>& tau,
                        const std::vector<double>& sigma, const FitOptions& options = {});

// Eq. 5 with gamma held at a given value (e.g. the theory's, Eq. 7), params (alpha, beta), started
// at alpha = max(tau_0 - gamma, 1e-3), beta = 1. sigma empty = unweighted. Needs at least 3 points.
FitResult fit_rest_time_fixed_gamma(const std::vector<double>& n, const std::vector<double>& tau,
                                    const std::vector<double>& sigma, double gamma,
                                    const FitOptions& options = {});

// One data set for the joint fit (sigma empty = unweighted).
struct RestTimeSet {
  std::vector<double> n, tau, sigma;
};

struct JointFitResult {
  double beta = 0, beta_err = 0;
  std::vector<double> alpha, alpha_err, gamma, gamma_err;  // one per set, in input order
  double chi2 = 0, reduced_chi2 = 0;
  int dof = 0;
  bool converged = false;
  int iterations = 0;
  std::string message;
};

// Fit Eq. 5 to several sets at once with a shared beta and per-set alpha_s, gamma_s
// (parameter vector (beta, alpha_1, gamma_1, alpha_2, gamma_2, ...) in the LM core).
JointFitResult fit_rest_time_shared_beta(const std::vector<RestTimeSet>& sets,
                                         const FitOptions& options = {});

struct MeanWithError {
  double mean = 0;
  double sem = 0;  // sample standard deviation / sqrt(count); NaN for count == 1
  int count = 0;
};

// Mean and standard error of the mean (e.g. the paper's average of beta over all data sets, Sec.
// IV A, quoted as 0.84 +- 0.01; the paper does not say whether +- is the SEM or the spread).
// Throws std::invalid_argument for an empty or non-finite input.
MeanWithError mean_of(const std::vector<double>& values);

}  // namespace tapdecay::theory
