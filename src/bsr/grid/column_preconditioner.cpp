// Block-Jacobi over columns with the lateral coupling lumped
// (include/tapdecay/bsr/grid/column_preconditioner.hpp).
#include "tapdecay/bsr/grid/column_preconditioner.hpp"

#include <sundials/sundials_band.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

static_assert(std::is_same_v<sunindextype, long>, "the pivots are stored as long");

namespace tapdecay::bsr::grid {

ColumnPreconditioner::ColumnPreconditioner(std::size_t columns, std::size_t length, long band,
                                           double weight_scale)
    : columns_(columns),
      length_(length),
      band_(std::min(band, static_cast<long>(length) - 1)),
      weight_scale_(weight_scale) {
  if (columns == 0 || length == 0 || band < 0 || !(weight_scale > 0.0))
    throw std::invalid_argument("ColumnPreconditioner: empty columns or a negative band");
  const std::size_t n = columns * length, w = static_cast<std::size_t>(2 * band_ + 1);
  jac_.assign(n * w, 0.0);
  lu_.assign(n * static_cast<std::size_t>(3 * band_ + 1), 0.0);
  lu_cols_.resize(length);
  pivots_.assign(n, 0);
  perturbed_.resize(n);
  response_.resize(n);
  base_.resize(n);
}

ColumnPreconditioner::~ColumnPreconditioner() = default;

int ColumnPreconditioner::setup(const PreconditionerSetup& s, const Rhs& f, bool& jcur) {
  const std::size_t n = columns_ * length_, L = length_;
  const long b = band_, w = 2 * b + 1;
  if (!(s.jok && have_jacobian_)) {
    // CVODE's band difference quotients (cvLsBandDQJac), with every column's unknown j
    // perturbed at once: row i of column c receives the sum over the columns c' (the lumping).
    const double uround = std::numeric_limits<double>::epsilon(), srur = std::sqrt(uround);
    double fnorm = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v = s.fy[i] * s.ewt[i] * weight_scale_;
      fnorm += v * v;
    }
    fnorm = std::sqrt(fnorm / static_cast<double>(n));
    const double min_inc =
        fnorm != 0.0 ? 1000.0 * std::abs(s.h) * uround * static_cast<double>(L) * fnorm : 1.0;
    auto increment = [&](std::size_t k) {
      return std::max(srur * std::abs(s.y[k]), min_inc / (s.ewt[k] * weight_scale_));
    };
    // f(y) itself, not CVODE's fy: the integrated right-hand side may carry terms the blocks leave
    // out (the relaxation's damping, engine.hpp), which fy - f(y + dy) would turn into garbage.
    ++rhs_evals_;
    if (const int rc = f(s.y, base_); rc != 0) return rc > 0 ? 1 : -1;
    std::copy(s.y.begin(), s.y.end(), perturbed_.begin());
    for (long group = 0; group < std::min<long>(w, static_cast<long>(L)); ++group) {
      for (std::size_t c = 0; c < columns_; ++c)
        for (std::size_t j = static_cast<std::size_t>(group); j < L;
             j += static_cast<std::size_t>(w))
          perturbed_[c * L + j] += increment(c * L + j);
      ++rhs_evals_;
      if (const int rc = f(perturbed_, response_); rc != 0) return rc > 0 ? 1 : -1;
      for (std::size_t c = 0; c < columns_; ++c)
        for (std::size_t j = static_cast<std::size_t>(group); j < L;
             j += static_cast<std::size_t>(w)) {
          const std::size_t k = c * L + j;
          perturbed_[k] = s.y[k];
          const double inv = 1.0 / increment(k);
          const long lo = std::max(0L, static_cast<long>(j) - b);
          const long hi = std::min(static_cast<long>(L) - 1, static_cast<long>(j) + b);
          for (long i = lo; i <= hi; ++i) {
            const std::size_t row = c * L + static_cast<std::size_t>(i);
            jac_[(c * L + j) * static_cast<std::size_t>(w) +
                 static_cast<std::size_t>(i - static_cast<long>(j) + b)] =
                (response_[row] - base_[row]) * inv;
          }
        }
    }
    have_jacobian_ = true;
    ++jacobians_;
    jcur = true;
  } else {
    jcur = false;
  }
  // P_c = I - gamma J_c in SUNDIALS' band storage (smu = 2 b: room for the LU's fill-in).
  const long smu = 2 * b;
  std::fill(lu_.begin(), lu_.end(), 0.0);
  for (std::size_t c = 0; c < columns_; ++c) {
    for (std::size_t j = 0; j < L; ++j) {
      double* col = lu_column(c, j);
      lu_cols_[j] = col;
      const long lo = std::max(0L, static_cast<long>(j) - b);
      const long hi = std::min(static_cast<long>(L) - 1, static_cast<long>(j) + b);
      for (long i = lo; i <= hi; ++i)
        col[i - static_cast<long>(j) + smu] =
            -s.gamma * jac_[(c * L + j) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(i - static_cast<long>(j) + b)];
      col[smu] += 1.0;
    }
    if (SUNDlsMat_bandGBTRF(lu_cols_.data(), static_cast<sunindextype>(L), b, b, smu,
                            pivots_.data() + c * L) != 0)
      return 1;  // singular: CVODE retries with a smaller step
  }
  return 0;
}

int ColumnPreconditioner::solve(std::span<const double> r, std::span<double> z) const {
  const std::size_t L = length_;
  std::copy(r.begin(), r.end(), z.begin());
  std::vector<double*> cols(L);
  for (std::size_t c = 0; c < columns_; ++c) {
    for (std::size_t j = 0; j < L; ++j) cols[j] = const_cast<double*>(lu_.data() + lu_offset(c, j));
    SUNDlsMat_bandGBTRS(cols.data(), static_cast<sunindextype>(L), 2 * band_, band_,
                        const_cast<sunindextype*>(pivots_.data() + c * L), z.data() + c * L);
  }
  return 0;
}

}  // namespace tapdecay::bsr::grid
