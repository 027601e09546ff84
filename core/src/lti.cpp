#include "aero/core/lti.hpp"
#include "source_helpers.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>

namespace aero {

namespace {

using Index = Eigen::Index;

void require_finite(const Polynomial& p, const char* what) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!std::isfinite(p[i])) {
      throw std::invalid_argument(fmt::format("{}: coefficient {} is not finite ({})", what, i, p[i]));
    }
  }
}

// Parlett–Reinsch balancing by powers of two (the diagonal similarity of LAPACK's dgebal, without
// the permutation step). MATLAB's eig balances by default; doing the same makes eigenvalues of
// badly scaled matrices (companion matrices, plants mixing 1/J = 75 with k/m = 213) as accurate
// as MATLAB's and keeps the backward error ε·‖balanced A‖ rather than ε·‖A‖.
Matrix balanced(Matrix a) {
  const Index n = a.rows();
  constexpr double kRadix = 2.0;
  constexpr double kRadixSquared = kRadix * kRadix;
  bool done = false;
  for (int sweep = 0; sweep < 100 && !done; ++sweep) {
    done = true;
    for (Index i = 0; i < n; ++i) {
      double column = 0.0;
      double row = 0.0;
      for (Index j = 0; j < n; ++j) {
        if (j == i) continue;
        column += std::abs(a(j, i));
        row += std::abs(a(i, j));
      }
      if (column == 0.0 || row == 0.0) continue;
      const double sum = column + row;
      double factor = 1.0;
      double g = row / kRadix;
      while (column < g) {
        factor *= kRadix;
        column *= kRadixSquared;
      }
      g = row * kRadix;
      while (column > g) {
        factor /= kRadix;
        column /= kRadixSquared;
      }
      if ((column + row) / factor < 0.95 * sum) {
        done = false;
        a.row(i) /= factor;
        a.col(i) *= factor;
      }
    }
  }
  return a;
}

/// Eigenvalues of an already balanced square matrix.
ComplexVector eigenvalues_of(const Matrix& balanced_matrix) {
  if (balanced_matrix.rows() == 0) return {};
  const Eigen::EigenSolver<Matrix> solver(balanced_matrix, /*computeEigenvectors=*/false);
  if (solver.info() != Eigen::Success) {
    throw std::runtime_error(
        fmt::format("eigenvalue computation of a {0}×{0} matrix did not converge", balanced_matrix.rows()));
  }
  const auto& values = solver.eigenvalues();
  return {values.data(), values.data() + values.size()};
}

void require_finite(const Matrix& m, const char* name) {
  if (!m.allFinite()) throw std::invalid_argument(fmt::format("{} has non-finite entries", name));
}

}  // namespace

Complex polyval(const Polynomial& p, Complex s) {
  Complex value{0.0, 0.0};
  for (const double c : p) value = value * s + c;
  return value;
}

ComplexVector roots(const Polynomial& p) {
  require_finite(p, "roots");
  Polynomial c = strip_leading_zeros(p);
  // Trailing zeros are factors of s: roots at the origin, appended last as MATLAB does.
  std::size_t n_at_origin = 0;
  while (!c.empty() && c.back() == 0.0) {
    c.pop_back();
    ++n_at_origin;
  }
  ComplexVector r;
  if (c.size() >= 2) {
    // Companion matrix: first row −c(2:end)/c(1), ones on the subdiagonal (MATLAB's roots).
    const auto n = static_cast<Index>(c.size() - 1);
    Matrix companion = Matrix::Zero(n, n);
    for (Index j = 0; j < n; ++j) companion(0, j) = -c[static_cast<std::size_t>(j + 1)] / c[0];
    for (Index i = 1; i < n; ++i) companion(i, i - 1) = 1.0;
    r = eigenvalues_of(balanced(companion));
  }
  r.insert(r.end(), n_at_origin, Complex{0.0, 0.0});
  return r;
}

Polynomial poly_from_roots(const ComplexVector& r) {
  // Multiply out ∏(s − r_j) in complex arithmetic, then keep the real part: for roots in
  // conjugate pairs the imaginary parts are round-off.
  std::vector<Complex> c(r.size() + 1, Complex{0.0, 0.0});
  c[0] = 1.0;
  for (std::size_t j = 0; j < r.size(); ++j) {
    for (std::size_t k = j + 1; k >= 1; --k) c[k] -= r[j] * c[k - 1];
  }
  Polynomial out(c.size());
  std::transform(c.begin(), c.end(), out.begin(), [](Complex z) { return z.real(); });
  return out;
}

Polynomial poly_multiply(const Polynomial& a, const Polynomial& b) {
  if (a.empty() || b.empty()) return {};
  Polynomial out(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) out[i + j] += a[i] * b[j];
  }
  return out;
}

Polynomial poly_add(const Polynomial& a, const Polynomial& b) {
  Polynomial out(std::max(a.size(), b.size()), 0.0);
  // Align at the constant term (the last entry).
  std::copy(a.begin(), a.end(), out.end() - static_cast<std::ptrdiff_t>(a.size()));
  const std::size_t offset = out.size() - b.size();
  for (std::size_t i = 0; i < b.size(); ++i) out[offset + i] += b[i];
  return out;
}

std::vector<Mode> damp(const ComplexVector& poles) {
  std::vector<Mode> modes;
  modes.reserve(poles.size());
  for (const Complex& p : poles) {
    const double omega_n = std::abs(p);
    // MATLAB's damp computes ζ = −cos(∠p), which is −Re(p)/|p| and −1 at the origin (∠0 = 0).
    const double zeta = omega_n == 0.0 ? -1.0 : -p.real() / omega_n;
    const double tau = p.real() == 0.0 ? kInf : 1.0 / std::abs(p.real());
    modes.push_back(Mode{p, omega_n, zeta, tau});
  }
  // Ascending ωn; within a conjugate pair (equal ωn) the positive imaginary part first, as MATLAB
  // lists them.
  std::stable_sort(modes.begin(), modes.end(), [](const Mode& a, const Mode& b) {
    if (a.natural_frequency_rad_per_s != b.natural_frequency_rad_per_s) {
      return a.natural_frequency_rad_per_s < b.natural_frequency_rad_per_s;
    }
    return a.pole.imag() > b.pole.imag();
  });
  return modes;
}

// ---------------------------------------------------------------------------------------------
// TransferFunction

Complex TransferFunction::evaluate(Complex s) const { return polyval(num, s) / polyval(den, s); }

ComplexVector TransferFunction::poles() const { return roots(den); }

ComplexVector TransferFunction::zeros() const { return roots(num); }

double TransferFunction::dc_gain() const {
  if (strip_leading_zeros(den).empty()) throw std::invalid_argument("dc_gain: the denominator is zero");
  const double n0 = num.empty() ? 0.0 : num.back();
  const double d0 = den.back();
  if (d0 != 0.0) return n0 / d0;
  // Pole at the origin. Without pole–zero cancellation the gain is infinite with the sign of
  // num(0), or undefined (NaN) when num(0) = 0 too.
  if (n0 != 0.0) return std::copysign(kInf, n0);
  return std::numeric_limits<double>::quiet_NaN();
}

TransferFunction TransferFunction::normalized() const {
  // Only exact leading zeros are removed: a small but nonzero coefficient may be physical (units
  // with large scale differences), so deciding it is round-off belongs to whoever computed it.
  Polynomial d = strip_leading_zeros(den);
  if (d.empty()) throw std::invalid_argument("TransferFunction: the denominator is zero");
  Polynomial n = strip_leading_zeros(num);
  if (n.empty()) n = {0.0};
  const double lead = d.front();
  for (double& c : n) c /= lead;
  for (double& c : d) c /= lead;
  return {std::move(n), std::move(d)};
}

int TransferFunction::relative_degree() const {
  // The zero numerator counts as degree 0.
  const TransferFunction tf = normalized();
  return static_cast<int>(tf.den.size()) - static_cast<int>(tf.num.size());
}

TransferFunction series(const TransferFunction& a, const TransferFunction& b) {
  return {poly_multiply(a.num, b.num), poly_multiply(a.den, b.den)};
}

TransferFunction feedback(const TransferFunction& g, const TransferFunction& h) {
  // g/(1 + g·h) = (ng·dh) / (dg·dh + ng·nh)
  return {poly_multiply(g.num, h.den), poly_add(poly_multiply(g.den, h.den), poly_multiply(g.num, h.num))};
}

// ---------------------------------------------------------------------------------------------
// StateSpace

void StateSpace::check_dimensions() const {
  auto fail = [](const std::string& message) { throw std::invalid_argument("StateSpace: " + message); };
  if (A.rows() != A.cols()) fail(fmt::format("A is {}×{}; it must be square", A.rows(), A.cols()));
  const Index n = A.rows();
  if (B.rows() != n) fail(fmt::format("B has {} rows but A is {}×{}", B.rows(), n, n));
  if (C.cols() != n) fail(fmt::format("C has {} columns but A is {}×{}", C.cols(), n, n));
  if (D.rows() != C.rows() || D.cols() != B.cols()) {
    fail(fmt::format("D is {}×{} but must be {}×{} (C has {} rows, B has {} columns)", D.rows(), D.cols(), C.rows(),
                     B.cols(), C.rows(), B.cols()));
  }
  auto check_names = [&](const std::vector<std::string>& names, const char* what, Index expected, const char* of) {
    if (!names.empty() && static_cast<Index>(names.size()) != expected) {
      fail(fmt::format("{} has {} entries but the system has {} {}", what, names.size(), expected, of));
    }
  };
  check_names(state_names, "state_names", n, "states");
  check_names(input_names, "input_names", B.cols(), "inputs");
  check_names(output_names, "output_names", C.rows(), "outputs");
}

ComplexVector StateSpace::poles() const {
  if (A.rows() != A.cols()) {
    throw std::invalid_argument(fmt::format("StateSpace: A is {}×{}; it must be square", A.rows(), A.cols()));
  }
  require_finite(A, "StateSpace: A");
  return eigenvalues_of(balanced(A));
}

TransferFunction StateSpace::to_transfer_function(int output, int input) const {
  check_dimensions();
  if (output < 0 || output >= n_outputs()) {
    throw std::out_of_range(fmt::format("to_transfer_function: output index {} is out of range: the system has {} outputs",
                                        output, n_outputs()));
  }
  if (input < 0 || input >= n_inputs()) {
    throw std::out_of_range(fmt::format("to_transfer_function: input index {} is out of range: the system has {} inputs",
                                        input, n_inputs()));
  }
  require_finite(A, "StateSpace: A");
  require_finite(B, "StateSpace: B");
  require_finite(C, "StateSpace: C");
  require_finite(D, "StateSpace: D");

  const Index n = A.rows();
  const double d = D(output, input);
  const Matrix a_balanced = balanced(A);
  // den = det(sI − A), monic, from the eigenvalues (MATLAB's poly(A)).
  const Polynomial den = poly_from_roots(eigenvalues_of(a_balanced));
  if (n == 0) return {{d}, {1.0}};

  // det(sI − A + t·b·c) = det(sI − A)·(1 + t·c(sI − A)⁻¹b) for rank-one b·c, so
  //   c·adj(sI − A)·b = (poly(A − t·b·c) − poly(A)) / t   exactly, for any t ≠ 0.
  // MATLAB's ss2tf takes t = 1. We take t = ‖A‖/‖b·c‖ so the two characteristic polynomials
  // differ by a term of the same size as poly(A) itself: for small ‖b·c‖ that avoids cancelling
  // almost all digits, for large ‖b·c‖ it keeps the eigenvalue error of A − t·b·c at ε·‖A‖.
  const Matrix bc = B.col(input) * C.row(output);
  const double norm_bc = bc.norm();
  Polynomial num_strict(static_cast<std::size_t>(n) + 1, 0.0);
  if (norm_bc > 0.0) {
    const double norm_a = A.norm();
    const double t = (norm_a > 0.0 ? norm_a : 1.0) / norm_bc;
    const Matrix m_balanced = balanced(A - t * bc);
    const ComplexVector roots_m = eigenvalues_of(m_balanced);
    const Polynomial p = poly_from_roots(roots_m);
    for (std::size_t k = 0; k < p.size(); ++k) num_strict[k] = (p[k] - den[k]) / t;

    // Round-off gives the structurally zero leading coefficients of a strictly proper numerator
    // small nonzero values; strip them so the degree (and the zero count) is right. Eigenvalues
    // from a backward-stable solver are exact for M + E with ‖E‖ ≈ ε·‖M‖ (M balanced), and to
    // first order that moves coefficient k of det(sI − M) by about C(n, k)·ε·R^k,
    // R = max(‖A_bal‖, ‖M_bal‖). Dividing by t gives the noise level of num_k. A genuine num_k is
    // at most of order C(n, k)·R^k/t (that is ‖c‖‖b‖‖A‖^(k−1)), so a coefficient below 1000·ε of
    // its natural size carries no information; the factor 1000 covers the solver's backward-error
    // constant and the rounding in multiplying out the roots.
    //
    // The bound C(n, k)·R^k treats every root as if it were as large as the largest one, which
    // for a stiff system (one pole at 6000 rad/s, the others near 10) overestimates the noise by
    // many orders of magnitude and would strip a genuine numerator. Multiplying out the roots
    // perturbed by ε·R instead moves coefficient k by about ε·R·e_{k−1}(|λ|) ≤ ε·e_k-sized terms,
    // where e_k(|λ|) is the k-th elementary symmetric function of the root magnitudes (the
    // coefficients of ∏(s + |λ_i|)); we use ε·R·e_{k−1} + ε·e_k, for both A and M.
    const double r_scale = std::max(a_balanced.norm(), m_balanced.norm());
    ComplexVector abs_a, abs_m;
    for (const Complex& z : eigenvalues_of(a_balanced)) abs_a.emplace_back(-std::abs(z), 0.0);
    for (const Complex& z : roots_m) abs_m.emplace_back(-std::abs(z), 0.0);
    const Polynomial e_a = poly_from_roots(abs_a);
    const Polynomial e_m = poly_from_roots(abs_m);
    constexpr double kNoiseFactor = 1000.0;
    std::size_t first = 0;
    while (first < num_strict.size()) {
      const std::size_t k = first;
      const double e_k = e_a[k] + e_m[k];
      const double e_km1 = k > 0 ? e_a[k - 1] + e_m[k - 1] : 0.0;
      const double noise = kNoiseFactor * kEps * (r_scale * e_km1 + e_k) / t;
      if (std::abs(num_strict[first]) > noise) break;
      ++first;
    }
    num_strict.erase(num_strict.begin(), num_strict.begin() + static_cast<std::ptrdiff_t>(first));
  } else {
    num_strict.clear();
  }

  Polynomial num;
  if (d != 0.0) {
    // num = c·adj(sI − A)·b + d·det(sI − A); the leading coefficient is d exactly.
    Polynomial d_den = den;
    for (double& c : d_den) c *= d;
    num = poly_add(d_den, num_strict);
  } else {
    num = num_strict.empty() ? Polynomial{0.0} : num_strict;
  }
  return {std::move(num), den};
}

Matrix StateSpace::dc_gain() const {
  check_dimensions();
  if (A.rows() == 0) return D;
  // Full-pivot LU decides rank with Eigen's default threshold: a pivot below n·ε times the
  // largest one is indistinguishable from a rounding error in A, so A counts as singular (a pole
  // at s = 0 within round-off) and −C·A⁻¹·B would be noise.
  const Eigen::FullPivLU<Matrix> lu(A);
  if (!lu.isInvertible()) {
    throw std::domain_error(
        fmt::format("StateSpace::dc_gain: A is singular (rank {} of {}): the system has a pole at s = 0", lu.rank(),
                    A.rows()));
  }
  return D - C * lu.solve(B);
}

StateSpace to_state_space(const TransferFunction& tf) {
  require_finite(tf.num, "to_state_space: numerator");
  require_finite(tf.den, "to_state_space: denominator");
  const TransferFunction g = tf.normalized();  // monic denominator
  const auto n = static_cast<Index>(g.den.size()) - 1;
  if (g.num.size() > g.den.size()) {
    throw std::invalid_argument(
        fmt::format("to_state_space: the transfer function is improper (numerator degree {} > denominator degree {})",
                    g.num.size() - 1, n));
  }
  // Numerator padded to n + 1 coefficients.
  Polynomial num(g.den.size() - g.num.size(), 0.0);
  num.insert(num.end(), g.num.begin(), g.num.end());

  StateSpace ss;
  ss.A = Matrix::Zero(n, n);
  ss.B = Matrix::Zero(n, 1);
  ss.C = Matrix::Zero(1, n);
  ss.D = Matrix::Constant(1, 1, num[0]);
  // MATLAB's tf2ss: A(1,:) = −den(2:end), ones on the subdiagonal, B = e1,
  // C = num(2:end) − num(1)·den(2:end), D = num(1).
  for (Index j = 0; j < n; ++j) {
    const auto k = static_cast<std::size_t>(j + 1);
    ss.A(0, j) = -g.den[k];
    ss.C(0, j) = num[k] - num[0] * g.den[k];
  }
  for (Index i = 1; i < n; ++i) ss.A(i, i - 1) = 1.0;
  if (n > 0) ss.B(0, 0) = 1.0;
  return ss;
}

}  // namespace aero
