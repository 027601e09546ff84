#include "aero/core/lqr.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <vector>

// SLICOT 5.0 (Fortran 77, gfortran calling convention: every argument by reference, the lengths of
// the CHARACTER arguments appended; LOGICAL is a 4-byte int).
extern "C" void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo, const char* jobl,
                        const char* sort, const int* n, const int* m, const int* p, const double* a, const int* lda,
                        const double* b, const int* ldb, const double* q, const int* ldq, const double* r,
                        const int* ldr, const double* l, const int* ldl, double* rcond, double* x, const int* ldx,
                        double* alfar, double* alfai, double* beta, double* s, const int* lds, double* t,
                        const int* ldt, double* u, const int* ldu, const double* tol, int* iwork, double* dwork,
                        const int* ldwork, int* bwork, int* info, std::size_t, std::size_t, std::size_t,
                        std::size_t, std::size_t, std::size_t);

namespace aero {
namespace {

void require_size(const Matrix& m, Eigen::Index rows, Eigen::Index cols, const char* what) {
  if (m.rows() != rows || m.cols() != cols) {
    throw std::invalid_argument(fmt::format("care: {} is {}x{}, expected {}x{}", what, m.rows(), m.cols(), rows, cols));
  }
  if (!m.allFinite()) throw std::invalid_argument(fmt::format("care: {} has a non-finite entry", what));
}

void require_symmetric(const Matrix& m, const char* what) {
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    throw std::invalid_argument(fmt::format("care: {} is not symmetric", what));
  }
}

/// SB02OD's INFO > 0, in words (its documentation).
std::string slicot_reason(int info) {
  switch (info) {
    case 1: return "the extended matrix pencil is singular";
    case 2: return "the QZ algorithm failed";
    case 3: return "reordering the generalised eigenvalues failed";
    case 4: return "the eigenvalues changed after reordering (ill-conditioned)";
    case 5: return "the stable subspace has the wrong dimension: a Hamiltonian eigenvalue lies on the imaginary "
                   "axis, e.g. (A, B) is not stabilisable or (Q, A) has an unobservable mode on it";
    case 6: return "the stable subspace's basis is singular: no stabilising solution";
    default: return fmt::format("INFO = {}", info);
  }
}

int to_int(Eigen::Index i) { return static_cast<int>(i); }

}  // namespace

RiccatiSolution care(const Matrix& a, const Matrix& b, const Matrix& q, const Matrix& r, const Matrix& n_cross) {
  const Eigen::Index n = a.rows();
  const Eigen::Index m = b.cols();
  if (n == 0 || m == 0) throw std::invalid_argument("care: A and B must not be empty");
  require_size(a, n, n, "A");
  require_size(b, n, m, "B");
  require_size(q, n, n, "Q");
  require_size(r, m, m, "R");
  require_symmetric(q, "Q");
  require_symmetric(r, "R");
  const bool cross = n_cross.size() > 0;
  if (cross) require_size(n_cross, n, m, "N");
  const Eigen::LLT<Matrix> r_factor(r);
  if (r_factor.info() != Eigen::Success) throw std::invalid_argument("care: R is not positive definite");

  const int ni = to_int(n), mi = to_int(m), p = to_int(n);
  const int nm2 = 2 * ni + mi;
  const int n2 = 2 * ni;
  const Matrix l = cross ? n_cross : Matrix(Matrix::Zero(n, m));
  Matrix x(n, n), s(nm2, nm2), t(nm2, 2 * n), u(2 * n, 2 * n);
  std::vector<double> alfar(2 * n), alfai(2 * n), beta(2 * n);
  const int ldwork = std::max({7 * (2 * ni + 1) + 16, 16 * ni, 2 * ni + mi, 3 * mi}) * 4;
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  std::vector<int> iwork(static_cast<std::size_t>(std::max({1, mi, 2 * ni})));
  std::vector<int> bwork(2 * n);
  const double tol = 0.0;  // SLICOT's default: ε for the singularity test
  double rcond = 0.0;
  int info = 0;
  sb02od_("C", "B", "N", "U", cross ? "N" : "Z", "S", &ni, &mi, &p, a.data(), &ni, b.data(), &ni, q.data(), &ni,
          r.data(), &mi, l.data(), &ni, &rcond, x.data(), &ni, alfar.data(), alfai.data(), beta.data(), s.data(),
          &nm2, t.data(), &nm2, u.data(), &n2, &tol, iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, 1, 1,
          1, 1, 1, 1);
  if (info < 0) throw std::logic_error(fmt::format("care: SB02OD rejected argument {}", -info));
  if (info > 0) throw std::runtime_error("care: no stabilising solution (SLICOT SB02OD: " + slicot_reason(info) + ")");

  RiccatiSolution out;
  out.X = 0.5 * (x + x.transpose());
  out.K = r_factor.solve(b.transpose() * out.X + l.transpose());
  out.rcond = rcond;
  const Eigen::EigenSolver<Matrix> eig(a - b * out.K, false);
  for (Eigen::Index i = 0; i < n; ++i) out.closed_loop_poles.push_back(eig.eigenvalues()[i]);
  return out;
}

RiccatiSolution lqr(const Matrix& a, const Matrix& b, const Matrix& q, const Matrix& r, const Matrix& n) {
  return care(a, b, q, r, n);
}

Matrix lqe(const Matrix& a, const Matrix& c, const Matrix& w, const Matrix& v) {
  // The dual problem: the regulator of (Aᵀ, Cᵀ) has gain Lᵀ.
  return care(a.transpose(), c.transpose(), w, v).K.transpose();
}

}  // namespace aero
