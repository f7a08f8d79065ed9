// Block-Jacobi over columns for BDF + GMRES (cvode.hpp's bdf_gmres with a UserPreconditioner):
// the state is n_col columns of L contiguous unknowns (the 2D/3D Eulerian grid's cells in z
// order, 1 + D unknowns each; the 1D grid is one column), and each block is that column's banded
// vertical Jacobian with the lateral coupling *lumped*, not dropped:
//
//   P_c = I - gamma J_c,   (J_c)_ij = sum_c' d f_(c, i) / d y_(c', j)   (|i - j| <= band),
//
// from difference quotients in which vertical unknown j is perturbed in every column at once
// (2 band + 2 right-hand sides per Jacobian, as CVODE's band Jacobian of the 1D grid: its
// increments, max(sqrt(uround) |y_j|, min_inc / w_j), min_inc = 1000 |h| uround L ||f||_w, the
// weights w taken per 1D component, weight_scale). A laterally uniform residual has a laterally
// uniform solution, on which I - gamma J acts as P_c: the block is then exact and GMRES converges
// in one iteration; lateral structure is what it leaves to GMRES (docs/bsr.md, "The 2D/3D
// Eulerian solver"). Each block is factored by SUNDIALS' banded LU (sundials_band.h).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "tapdecay/bsr/cvode.hpp"

namespace tapdecay::bsr::grid {

class ColumnPreconditioner {
 public:
  // f(y, ydot): the right-hand side at the set-up's time (0 on success). weight_scale: CVODE's
  // error weights times it are the 1D grid's (the box scales its tolerances, box_model.hpp).
  using Rhs = std::function<int(std::span<const double>, std::span<double>)>;
  ColumnPreconditioner(std::size_t columns, std::size_t length, long band, double weight_scale);
  ~ColumnPreconditioner();
  ColumnPreconditioner(const ColumnPreconditioner&) = delete;
  ColumnPreconditioner& operator=(const ColumnPreconditioner&) = delete;

  int setup(const PreconditionerSetup& s, const Rhs& f, bool& jcur);
  int solve(std::span<const double> r, std::span<double> z) const;
  long rhs_evals() const { return rhs_evals_; }
  long jacobians() const { return jacobians_; }
  long band() const { return band_; }

 private:
  std::size_t columns_, length_;
  long band_;
  double weight_scale_;
  // Per column: the saved Jacobian (band storage, L x (2 band + 1)) and the LU of P (SUNDIALS'
  // band storage with the fill-in, smu = 2 band).
  std::vector<double> jac_;
  std::vector<double*> lu_cols_;
  std::vector<double> lu_;
  std::vector<long> pivots_;
  std::vector<double> perturbed_, response_, base_;
  bool have_jacobian_ = false;
  long rhs_evals_ = 0, jacobians_ = 0;
  double* lu_column(std::size_t c, std::size_t j) { return lu_.data() + lu_offset(c, j); }
  std::size_t lu_offset(std::size_t c, std::size_t j) const {
    return (c * length_ + j) * static_cast<std::size_t>(3 * band_ + 1);
  }
};

// A UserPreconditioner for cvode.hpp around a shared ColumnPreconditioner, f from rhs_at(t).
template <class RhsAt>
UserPreconditioner make_user_preconditioner(std::shared_ptr<ColumnPreconditioner> p, RhsAt rhs_at) {
  UserPreconditioner u;
  u.setup = [p, rhs_at](const PreconditionerSetup& s, bool& jcur) {
    return p->setup(s, rhs_at(s.t), jcur);
  };
  u.solve = [p](std::span<const double> r, std::span<double> z) { return p->solve(r, z); };
  return u;
}

}  // namespace tapdecay::bsr::grid
