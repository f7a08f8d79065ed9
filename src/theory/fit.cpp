#include "tapdecay/theory/fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

namespace tapdecay::theory {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("fit: " + what);
}

// Checks x, y, sigma and returns the weights 1/sigma (all 1 when sigma is empty).
std::vector<double> weights_from(const std::vector<double>& x, const std::vector<double>& y,
                                 const std::vector<double>& sigma, const std::string& where) {
  if (x.size() != y.size()) {
    invalid(where + ": x and y differ in size (" + std::to_string(x.size()) + " vs " +
            std::to_string(y.size()) + ")");
  }
  if (!sigma.empty() && sigma.size() != y.size()) {
    invalid(where + ": sigma must be empty or as long as y (" + std::to_string(sigma.size()) +
            " vs " + std::to_string(y.size()) + ")");
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      invalid(where + ": non-finite data at index " + std::to_string(i));
    }
  }
  std::vector<double> w(y.size(), 1.0);
  for (std::size_t i = 0; i < sigma.size(); ++i) {
    if (!(std::isfinite(sigma[i]) && sigma[i] > 0.0)) {
      invalid(where + ": sigma[" + std::to_string(i) + "] = " + std::to_string(sigma[i]) +
              " must be finite and > 0");
    }
    w[i] = 1.0 / sigma[i];
  }
  return w;
}

// Central-difference Jacobian of r at p with the relative step h_j = eps^(1/3) |p_j| (1 for
// p_j == 0); one-sided where one side is not finite. False if a column cannot be formed.
bool numerical_jacobian(const ResidualFunction& residuals, const Eigen::VectorXd& p,
                        const Eigen::VectorXd& r0, Eigen::MatrixXd& jac) {
  const double rel = std::cbrt(std::numeric_limits<double>::epsilon());
  jac.resize(r0.size(), p.size());
  Eigen::VectorXd q = p;
  for (Eigen::Index j = 0; j < p.size(); ++j) {
    const double h = rel * (p[j] != 0.0 ? std::abs(p[j]) : 1.0);
    const double plus = p[j] + h;  // the steps actually taken, exactly representable
    const double minus = p[j] - h;
    q[j] = plus;
    const Eigen::VectorXd rp = residuals(q);
    q[j] = minus;
    const Eigen::VectorXd rm = residuals(q);
    q[j] = p[j];
    const bool ok_p = rp.size() == r0.size() && rp.allFinite();
    const bool ok_m = rm.size() == r0.size() && rm.allFinite();
    if (ok_p && ok_m) {
      jac.col(j) = (rp - rm) / (plus - minus);
    } else if (ok_p) {
      jac.col(j) = (rp - r0) / (plus - p[j]);
    } else if (ok_m) {
      jac.col(j) = (r0 - rm) / (p[j] - minus);
    } else {
      return false;
    }
  }
  return jac.allFinite();
}

// Fills covariance and standard errors from the Jacobian at the solution.
void set_covariance(const Eigen::MatrixXd& jac, const FitOptions& options, FitResult& res) {
  const Eigen::Index np = jac.cols();
  // (J^T W J)^-1 = V S^-2 V^T from the SVD of the weighted Jacobian (better conditioned than
  // inverting the normal matrix).
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jac, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double cutoff = s.size() > 0 ? s[0] * static_cast<double>(std::max(jac.rows(), np)) *
                                           std::numeric_limits<double>::epsilon()
                                     : 0.0;
  if (s.size() == 0 || !(s[np - 1] > cutoff)) {
    res.covariance = Eigen::MatrixXd::Constant(np, np, kNaN);
    res.std_errors = Eigen::VectorXd::Constant(np, kNaN);
    res.message += "; covariance singular (parameters not identifiable)";
    return;
  }
  const Eigen::MatrixXd& v = svd.matrixV();
  res.covariance = v * s.array().square().inverse().matrix().asDiagonal() * v.transpose();
  // scale_covariance_by_chi2: sigma are relative weights and the error scale is estimated from the
  // scatter, cov * chi2/dof, as scipy.optimize.curve_fit does with absolute_sigma=False.
  if (options.scale_covariance_by_chi2) res.covariance *= res.reduced_chi2;
  res.std_errors = res.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
}

// Alpha and gamma of Eq. 5 at fixed beta by weighted linear least squares (the start of the LM
// fits).
struct LinearStart {
  double alpha = kNaN, gamma = kNaN, chi2 = std::numeric_limits<double>::infinity();
  bool ok = false;
};

LinearStart linear_alpha_gamma(const std::vector<double>& n, const std::vector<double>& tau,
                               const std::vector<double>& w, double beta) {
  // Minimise sum w_i^2 (tau_i - a u_i - c)^2 with u_i = n_i^-beta: 2x2 normal equations.
  double s = 0, su = 0, suu = 0, st = 0, sut = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double wi = w[i] * w[i];
    const double u = std::pow(n[i], -beta);
    s += wi;
    su += wi * u;
    suu += wi * u * u;
    st += wi * tau[i];
    sut += wi * u * tau[i];
  }
  LinearStart out;
  const double det = s * suu - su * su;
  if (!(det > 1e-14 * s * suu) || !std::isfinite(det)) return out;
  out.alpha = (s * sut - su * st) / det;
  out.gamma = (suu * st - su * sut) / det;
  out.chi2 = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double d = (tau[i] - out.alpha * std::pow(n[i], -beta) - out.gamma) * w[i];
    out.chi2 += d * d;
  }
  out.ok = std::isfinite(out.chi2);
  return out;
}

// The beta grid scanned for the start: geometric from 0.05 to 5.
std::vector<double> beta_grid() {
  std::vector<double> g;
  constexpr int kPoints = 80;
  for (int k = 0; k < kPoints; ++k) {
    g.push_back(0.05 * std::pow(100.0, static_cast<double>(k) / (kPoints - 1)));
  }
  return g;
}

void check_rest_time_set(const std::vector<double>& n, const std::string& where) {
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!(n[i] > 0.0)) invalid(where + ": N must be > 0 (N[" + std::to_string(i) + "])");
  }
  const auto [lo, hi] = std::minmax_element(n.begin(), n.end());
  if (n.empty() || *lo == *hi) invalid(where + ": needs at least two distinct N");
}

}  // namespace

namespace {

void check_lm_arguments(Eigen::Index np, const Eigen::VectorXd& p0, int n_residuals,
                        const FitOptions& options) {
  if (np < 1) invalid("no parameters");
  if (!p0.allFinite()) invalid("non-finite start parameters");
  if (n_residuals - np < 1) {
    invalid("dof = " + std::to_string(n_residuals - np) + " < 1 (" + std::to_string(n_residuals) +
            " points, " + std::to_string(np) + " parameters)");
  }
  if (options.max_iterations < 1) invalid("max_iterations must be >= 1");
  if (!(options.tolerance > 0.0 && options.tolerance < 1.0)) invalid("tolerance must be in (0, 1)");
}

void set_undefined_covariance(Eigen::Index np, FitResult& res) {
  res.covariance = Eigen::MatrixXd::Constant(np, np, kNaN);
  res.std_errors = Eigen::VectorXd::Constant(np, kNaN);
}

// Classic Levenberg-Marquardt with Marquardt's diagonal scaling D (column norms of J, kept at
// their running maximum as in MINPACK): each step solves
//   min |J delta + r|^2 + lambda |D delta|^2
// by QR of the stacked system [J; sqrt(lambda) D]. lambda shrinks by 10 after a step that lowers
// chi2 and grows by 10 after one that does not.
class LevenbergMarquardt {
 public:
  LevenbergMarquardt(const ResidualFunction& residuals, int n_residuals, Eigen::VectorXd p0,
                     const FitOptions& options)
      : residuals_(residuals),
        n_residuals_(n_residuals),
        options_(options),
        tol_(options.tolerance),
        np_(p0.size()),
        p_(std::move(p0)),
        scale_(Eigen::VectorXd::Zero(np_)) {
    res_.dof = n_residuals - static_cast<int>(np_);
  }

  FitResult run() {
    if (!evaluate(p_, r_)) {
      res_.params = p_;
      res_.chi2 = res_.reduced_chi2 = kNaN;
      set_undefined_covariance(np_, res_);
      res_.message = "residuals not finite at the start parameters";
      return res_;
    }
    chi2_ = r_.squaredNorm();
    bool need_jacobian = true;
    while (true) {
      if (need_jacobian) {
        if (refresh_jacobian()) break;
        need_jacobian = false;
      }
      if (res_.iterations >= options_.max_iterations) {
        res_.message = "maximum number of iterations (" + std::to_string(options_.max_iterations) +
                       ") reached";
        break;
      }
      ++res_.iterations;
      if (step(need_jacobian)) break;
    }
    res_.params = p_;
    res_.chi2 = r_.squaredNorm();
    res_.reduced_chi2 = res_.chi2 / res_.dof;
    if (jacobian_ok_) {
      set_covariance(jac_, options_, res_);
    } else {
      set_undefined_covariance(np_, res_);
    }
    return res_;
  }

 private:
  bool evaluate(const Eigen::VectorXd& q, Eigen::VectorXd& r) const {
    r = residuals_(q);
    if (r.size() != n_residuals_) {
      invalid("residual function returned " + std::to_string(r.size()) + " values, expected " +
              std::to_string(n_residuals_));
    }
    return r.allFinite();
  }

  // J at p, the scaling D and the stopping tests that need J; true: stop.
  bool refresh_jacobian() {
    jacobian_ok_ = numerical_jacobian(residuals_, p_, r_, jac_);
    if (!jacobian_ok_) {
      res_.message = "Jacobian not finite";
      return true;
    }
    scale_ = scale_.cwiseMax(jac_.colwise().norm().transpose());
    for (Eigen::Index j = 0; j < np_; ++j) {
      if (scale_[j] == 0.0) scale_[j] = 1.0;
    }
    if (chi2_ == 0.0) {
      res_.converged = true;
      res_.message = "exact fit (chi2 = 0)";
      return true;
    }
    // Gradient test: cosine between r and each column of J.
    const Eigen::VectorXd grad = jac_.transpose() * r_;
    const double rnorm = std::sqrt(chi2_);
    double cosine = 0.0;
    for (Eigen::Index j = 0; j < np_; ++j) {
      const double cn = jac_.col(j).norm();
      if (cn > 0.0) cosine = std::max(cosine, std::abs(grad[j]) / (cn * rnorm));
    }
    if (cosine <= tol_) {
      res_.converged = true;
      res_.message = "gradient below tolerance";
      return true;
    }
    return false;
  }

  // One damped step; need_jacobian is set when it is accepted. True: stop.
  bool step(bool& need_jacobian) {
    const Eigen::Index m = jac_.rows();
    Eigen::MatrixXd stacked(m + np_, np_);
    stacked.topRows(m) = jac_;
    stacked.bottomRows(np_) = (std::sqrt(lambda_) * scale_).asDiagonal();
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m + np_);
    rhs.head(m) = -r_;
    const Eigen::VectorXd delta = stacked.colPivHouseholderQr().solve(rhs);

    const double predicted = chi2_ - (r_ + jac_ * delta).squaredNorm();
    const double step_norm = scale_.cwiseProduct(delta).norm();
    const bool step_small = step_norm <= tol_ * (scale_.cwiseProduct(p_).norm() + tol_);

    Eigen::VectorXd p_new = p_ + delta;
    Eigen::VectorXd r_new;
    const bool finite = p_new.allFinite() && evaluate(p_new, r_new);
    const double chi2_new = finite ? r_new.squaredNorm() : std::numeric_limits<double>::infinity();
    if (chi2_new < chi2_)
      return accept(std::move(p_new), std::move(r_new), chi2_new, predicted, step_small,
                    need_jacobian);
    // No decrease. At the minimum (to rounding) the model predicts no reduction either, or the
    // damped step no longer moves p.
    if (predicted <= tol_ * chi2_)
      return stop_converged("predicted chi2 reduction below tolerance");
    if (step_small) return stop_converged("relative step below tolerance");
    lambda_ *= 10.0;
    if (lambda_ > 1e20) {
      res_.message = "chi2 cannot be reduced (damping parameter overflow)";
      return true;
    }
    return false;
  }

  bool accept(Eigen::VectorXd p_new, Eigen::VectorXd r_new, double chi2_new, double predicted,
              bool step_small, bool& need_jacobian) {
    const double actual = chi2_ - chi2_new;
    p_ = std::move(p_new);
    r_ = std::move(r_new);
    chi2_ = chi2_new;
    lambda_ = std::max(lambda_ / 10.0, 1e-12);
    need_jacobian = true;
    if (actual <= tol_ * (chi2_ + actual) && predicted <= tol_ * (chi2_ + actual)) {
      res_.converged = true;
      res_.message = "relative chi2 reduction below tolerance";
    } else if (step_small) {
      res_.converged = true;
      res_.message = "relative step below tolerance";
    }
    if (!res_.converged) return false;
    jacobian_ok_ = numerical_jacobian(residuals_, p_, r_, jac_);
    if (!jacobian_ok_) {
      res_.converged = false;
      res_.message = "Jacobian not finite at the solution";
    }
    return true;
  }

  bool stop_converged(const char* message) {
    res_.converged = true;
    res_.message = message;
    return true;
  }

  const ResidualFunction& residuals_;
  int n_residuals_;
  const FitOptions& options_;
  double tol_;
  Eigen::Index np_;
  Eigen::VectorXd p_, r_, scale_;
  Eigen::MatrixXd jac_;
  double chi2_ = 0.0, lambda_ = 1e-3;
  bool jacobian_ok_ = false;
  FitResult res_;
};

}  // namespace

FitResult least_squares_residuals(const ResidualFunction& residuals, int n_residuals,
                                  Eigen::VectorXd p0, const FitOptions& options) {
  check_lm_arguments(p0.size(), p0, n_residuals, options);
  return LevenbergMarquardt(residuals, n_residuals, std::move(p0), options).run();
}

FitResult least_squares(const Model& model, const std::vector<double>& x,
                        const std::vector<double>& y, const std::vector<double>& sigma,
                        Eigen::VectorXd p0, const FitOptions& options) {
  const std::vector<double> w = weights_from(x, y, sigma, "least_squares");
  const auto n_points = static_cast<int>(y.size());
  const ResidualFunction residuals = [&](const Eigen::VectorXd& p) {
    Eigen::VectorXd r(n_points);
    for (int i = 0; i < n_points; ++i) {
      const auto k = static_cast<std::size_t>(i);
      r[i] = (y[k] - model(x[k], p)) * w[k];
    }
    return r;
  };
  return least_squares_residuals(residuals, n_points, std::move(p0), options);
}

// Eq. 5.
double rest_time_model(double n, double alpha, double beta, double gamma) {
  return alpha / std::pow(n, beta) + gamma;
}

FitResult fit_rest_time(const std::vector<double>& n, const std::vector<double>& tau,
                        const std::vector<double>& sigma, const FitOptions& options) {
  const std::vector<double> w = weights_from(n, tau, sigma, "fit_rest_time");
  if (n.size() < 4) invalid("fit_rest_time: needs at least 4 points for 3 parameters");
  check_rest_time_set(n, "fit_rest_time");

  LinearStart best;
  double best_beta = 1.0;
  for (const double beta : beta_grid()) {
    const LinearStart s = linear_alpha_gamma(n, tau, w, beta);
    if (s.ok && s.chi2 < best.chi2) {
      best = s;
      best_beta = beta;
    }
  }
  Eigen::VectorXd p0(3);
  if (best.ok) {
    p0 << best.alpha, best_beta, best.gamma;
  } else {  // fallback: two-point guess with beta = 1
    const auto [lo, hi] = std::minmax_element(n.begin(), n.end());
    const double tau_lo = tau[static_cast<std::size_t>(lo - n.begin())];
    const double tau_hi = tau[static_cast<std::size_t>(hi - n.begin())];
    const double a = (tau_lo - tau_hi) / (1.0 / *lo - 1.0 / *hi);
    p0 << a, 1.0, tau_hi - a / *hi;
  }
  const Model model = [](double x, const Eigen::VectorXd& p) {
    return rest_time_model(x, p[0], p[1], p[2]);
  };
  return least_squares(model, n, tau, sigma, p0, options);
}

FitResult fit_rest_time_fixed_gamma(const std::vector<double>& n, const std::vector<double>& tau,
                                    const std::vector<double>& sigma, double gamma,
                                    const FitOptions& options) {
  if (!std::isfinite(gamma)) invalid("fit_rest_time_fixed_gamma: gamma must be finite");
  if (n.size() < 3) invalid("fit_rest_time_fixed_gamma: needs at least 3 points for 2 parameters");
  Eigen::VectorXd p0(2);
  p0 << std::max(tau.front() - gamma, 1e-3), 1.0;
  const Model model = [gamma](double x, const Eigen::VectorXd& p) {
    return rest_time_model(x, p[0], p[1], gamma);
  };
  return least_squares(model, n, tau, sigma, p0, options);
}

JointFitResult fit_rest_time_shared_beta(const std::vector<RestTimeSet>& sets,
                                         const FitOptions& options) {
  if (sets.empty()) invalid("fit_rest_time_shared_beta: no data sets");
  std::vector<std::vector<double>> weights;
  int n_points = 0;
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const std::string where = "fit_rest_time_shared_beta: set " + std::to_string(s);
    weights.push_back(weights_from(sets[s].n, sets[s].tau, sets[s].sigma, where));
    check_rest_time_set(sets[s].n, where);
    n_points += static_cast<int>(sets[s].n.size());
  }
  const auto n_sets = static_cast<Eigen::Index>(sets.size());

  // Start: the beta on the grid with the smallest total chi2 of the per-set linear fits.
  Eigen::VectorXd p0(1 + 2 * n_sets);
  double best_chi2 = std::numeric_limits<double>::infinity();
  for (const double beta : beta_grid()) {
    Eigen::VectorXd p(1 + 2 * n_sets);
    p[0] = beta;
    double total = 0;
    for (Eigen::Index s = 0; s < n_sets; ++s) {
      const auto k = static_cast<std::size_t>(s);
      const LinearStart ls = linear_alpha_gamma(sets[k].n, sets[k].tau, weights[k], beta);
      total += ls.ok ? ls.chi2 : std::numeric_limits<double>::infinity();
      p[1 + 2 * s] = ls.alpha;
      p[2 + 2 * s] = ls.gamma;
    }
    if (total < best_chi2) {
      best_chi2 = total;
      p0 = p;
    }
  }
  if (!std::isfinite(best_chi2)) invalid("fit_rest_time_shared_beta: no usable start found");

  const ResidualFunction residuals = [&](const Eigen::VectorXd& p) {
    Eigen::VectorXd r(n_points);
    Eigen::Index i = 0;
    for (Eigen::Index s = 0; s < n_sets; ++s) {
      const auto k = static_cast<std::size_t>(s);
      for (std::size_t j = 0; j < sets[k].n.size(); ++j) {
        const double model = rest_time_model(sets[k].n[j], p[1 + 2 * s], p[0], p[2 + 2 * s]);
        r[i++] = (sets[k].tau[j] - model) * weights[k][j];
      }
    }
    return r;
  };
  const FitResult fr = least_squares_residuals(residuals, n_points, p0, options);

  JointFitResult out;
  out.beta = fr.params[0];
  out.beta_err = fr.std_errors[0];
  for (Eigen::Index s = 0; s < n_sets; ++s) {
    out.alpha.push_back(fr.params[1 + 2 * s]);
    out.alpha_err.push_back(fr.std_errors[1 + 2 * s]);
    out.gamma.push_back(fr.params[2 + 2 * s]);
    out.gamma_err.push_back(fr.std_errors[2 + 2 * s]);
  }
  out.chi2 = fr.chi2;
  out.reduced_chi2 = fr.reduced_chi2;
  out.dof = fr.dof;
  out.converged = fr.converged;
  out.iterations = fr.iterations;
  out.message = fr.message;
  return out;
}

MeanWithError mean_of(const std::vector<double>& values) {
  if (values.empty()) invalid("mean_of: no values");
  double sum = 0;
  for (const double v : values) {
    if (!std::isfinite(v)) invalid("mean_of: non-finite value");
    sum += v;
  }
  MeanWithError out;
  out.count = static_cast<int>(values.size());
  const double count = static_cast<double>(values.size());
  out.mean = sum / count;
  if (values.size() == 1) {
    out.sem = kNaN;
    return out;
  }
  double ss = 0;
  for (const double v : values) ss += (v - out.mean) * (v - out.mean);
  out.sem = std::sqrt(ss / (count - 1.0)) / std::sqrt(count);
  return out;
}

}  // namespace tapdecay::theory
