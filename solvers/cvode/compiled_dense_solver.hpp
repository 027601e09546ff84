// A dense direct SUNLinearSolver at compile-time size, through SUNDIALS 6.4's custom
// linear-solver interface (SUNLinSolNewEmpty + ops: gettype, getid, setup, solve, free).
//
// CVODE's Newton iteration solves M δ = b with M = I − γJ, which its linear-solver interface
// (CVLS) assembles in the SUNDenseMatrix it is given. SUNLinSol_Dense factors M by Debian's
// compiled-without-specialisation SUNDlsMat_denseGETRF/GETRS, which for the loop's 8 to 11 states
// spend most of their time in loop and pointer overhead (20 % of a cvode-bdf run on the seed loop
// after the vector kernels, serial_kernels.hpp). Here M is factored as P·M = L·U by Eigen's
// PartialPivLU on an Eigen::Matrix<double, N, N> (the same algorithm: LU with partial pivoting,
// fully unrolled at size N) and solved by its triangular solves. An exactly zero pivot is
// reported as SUNLinSol_Dense reports it (SUNLS_LUFACT_FAIL, recoverable: CVODE retries with a
// smaller step). Sizes 1…kMaxCompiledDenseSize; larger problems keep SUNLinSol_Dense.
//
// Private to solvers/cvode/.
#pragma once

#include <Eigen/Dense>
#include <sundials/sundials_linearsolver.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <nvector/nvector_serial.h>

#include <memory>
#include <utility>

namespace aero::solvers::sundials {

inline constexpr int kMaxCompiledDenseSize = 12;

namespace compiled_dense {

/// One factorisation of a column-major n×n matrix, and solves with it.
class Factorization {
 public:
  virtual ~Factorization() = default;
  /// P·M = L·U of the n×n column-major M; false for an exactly singular U.
  virtual bool factor(const sunrealtype* m) = 0;
  /// x = M⁻¹ b (x may be b).
  virtual void solve(const sunrealtype* b, sunrealtype* x) const = 0;
};

template <int N>
class FixedFactorization final : public Factorization {
 public:
  bool factor(const sunrealtype* m) override {
    lu_.compute(Eigen::Map<const Eigen::Matrix<double, N, N>>(m));
    return (lu_.matrixLU().diagonal().array() != 0.0).all();
  }
  void solve(const sunrealtype* b, sunrealtype* x) const override {
    if constexpr (N > kEigenPanelWidth) {
      substitute(b, x);
    } else {
      const Eigen::Matrix<double, N, 1> rhs = Eigen::Map<const Eigen::Matrix<double, N, 1>>(b);
      Eigen::Map<Eigen::Matrix<double, N, 1>> out(x);
      out = lu_.solve(rhs);
    }
  }

 private:
  /// Above this size Eigen 3.4's triangular solves, even at fixed size, run its blocked
  /// run-time-size kernel (panels of 8 rows, the rest by a matrix–vector product): 1 640
  /// instructions per solve at N = 11, the high-fidelity loop (callgrind), against 224 at N = 8.
  static constexpr int kEigenPanelWidth = 8;

  /// x = U⁻¹ L⁻¹ P b by column-oriented forward and back substitution at size N (x may be b):
  /// the operations of Eigen's triangular solves within one panel, unrolled; beyond one panel
  /// they round differently from Eigen's blocked ones (by a few ulps of x).
  void substitute(const sunrealtype* b, sunrealtype* x) const {
    const auto& row_of = lu_.permutationP().indices();  // (P b)[row_of[i]] = b[i]
    double y[N];
    for (int i = 0; i < N; ++i) y[row_of[i]] = b[i];
    const Eigen::Matrix<double, N, N>& m = lu_.matrixLU();
    for (int i = 0; i < N; ++i) {  // L y = P b, L unit lower triangular
      const double yi = y[i];
      for (int j = i + 1; j < N; ++j) y[j] -= m(j, i) * yi;
    }
    for (int i = N - 1; i >= 0; --i) {  // U x = y
      y[i] /= m(i, i);
      const double yi = y[i];
      for (int j = 0; j < i; ++j) y[j] -= m(j, i) * yi;
    }
    for (int i = 0; i < N; ++i) x[i] = y[i];
  }

  Eigen::PartialPivLU<Eigen::Matrix<double, N, N>> lu_;
};

/// The factorisation for size n (1…kMaxCompiledDenseSize), or null.
inline std::unique_ptr<Factorization> make_factorization(sunindextype n) {
  std::unique_ptr<Factorization> f;
  [&]<int... I>(std::integer_sequence<int, I...>) {
    static_cast<void>(((n == I + 1 ? (f = std::make_unique<FixedFactorization<I + 1>>(), true) : false) || ...));
  }(std::make_integer_sequence<int, kMaxCompiledDenseSize>{});
  return f;
}

inline Factorization& content(SUNLinearSolver s) { return *static_cast<Factorization*>(s->content); }

inline SUNLinearSolver_Type type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
inline SUNLinearSolver_ID id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
inline int initialize(SUNLinearSolver) { return SUNLS_SUCCESS; }
inline int setup(SUNLinearSolver s, SUNMatrix a) {
  return content(s).factor(SUNDenseMatrix_Data(a)) ? SUNLS_SUCCESS : SUNLS_LUFACT_FAIL;
}
inline int solve(SUNLinearSolver s, SUNMatrix /*a*/, N_Vector x, N_Vector b, sunrealtype /*tol*/) {
  content(s).solve(NV_DATA_S(b), NV_DATA_S(x));
  return SUNLS_SUCCESS;
}
inline sunindextype last_flag(SUNLinearSolver) { return 0; }
inline int release(SUNLinearSolver s) {
  if (s == nullptr) return SUNLS_SUCCESS;
  delete static_cast<Factorization*>(s->content);
  s->content = nullptr;
  SUNLinSolFreeEmpty(s);
  return SUNLS_SUCCESS;
}

}  // namespace compiled_dense

/// The compiled dense solver for n×n systems, or null when n is outside 1…kMaxCompiledDenseSize
/// (or out of memory).
inline SUNLinearSolver new_compiled_dense_solver(sunindextype n, SUNContext context) {
  std::unique_ptr<compiled_dense::Factorization> f = compiled_dense::make_factorization(n);
  if (!f) return nullptr;
  SUNLinearSolver s = SUNLinSolNewEmpty(context);
  if (s == nullptr) return nullptr;
  s->ops->gettype = &compiled_dense::type;
  s->ops->getid = &compiled_dense::id;
  s->ops->initialize = &compiled_dense::initialize;
  s->ops->setup = &compiled_dense::setup;
  s->ops->solve = &compiled_dense::solve;
  s->ops->lastflag = &compiled_dense::last_flag;
  s->ops->free = &compiled_dense::release;
  s->content = f.release();
  return s;
}

}  // namespace aero::solvers::sundials
