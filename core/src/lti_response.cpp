#include "aero/core/lti_response.hpp"
#include "source_helpers.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace aero {

namespace {


// The matrices must fit together; checked here rather than through StateSpace::check_dimensions so
// that the message names the function the caller used.
void check_system(const StateSpace& sys, const char* who) {
  const auto n = sys.A.rows();
  require(sys.A.cols() == n, fmt::format("{}: A is {}×{}; it must be square", who, sys.A.rows(), sys.A.cols()));
  require(sys.B.rows() == n, fmt::format("{}: B has {} rows; A has {}", who, sys.B.rows(), n));
  require(sys.C.cols() == n, fmt::format("{}: C has {} columns; A has {} rows", who, sys.C.cols(), n));
  require(sys.D.rows() == sys.C.rows() && sys.D.cols() == sys.B.cols(),
          fmt::format("{}: D is {}×{}; C and B imply {}×{}", who, sys.D.rows(), sys.D.cols(), sys.C.rows(),
                      sys.B.cols()));
  require(sys.A.allFinite() && sys.B.allFinite() && sys.C.allFinite() && sys.D.allFinite(),
          fmt::format("{}: the system matrices contain NaN or Inf", who));
}

void check_channel(const StateSpace& sys, int output, int input, const char* who) {
  require(output >= 0 && output < sys.n_outputs(),
          fmt::format("{}: output index {} is out of range; the system has {} output(s)", who, output,
                      sys.n_outputs()));
  require(input >= 0 && input < sys.n_inputs(),
          fmt::format("{}: input index {} is out of range; the system has {} input(s)", who, input, sys.n_inputs()));
}

// One SISO channel of a (balanced) realisation, with the step amplitude folded into b and d.
struct Channel {
  Matrix A;
  Vector b;
  Eigen::RowVectorXd c;
  double d{0.0};
  [[nodiscard]] Eigen::Index n() const { return A.rows(); }
};

Channel make_channel(const StateSpace& sys, int output, int input, double amplitude) {
  const StateSpace bal = balanced_realization(sys);
  Channel ch;
  ch.A = bal.A;
  ch.b = bal.B.col(input) * amplitude;
  ch.c = bal.C.row(output);
  ch.d = bal.D(output, input) * amplitude;
  return ch;
}

// expm([[A, b], [0, 0]]·dt) = [[Φ, γ], [0, 1]].
void zoh_single(const Channel& ch, double dt, Matrix& phi, Vector& gamma) {
  const Eigen::Index n = ch.n();
  Matrix m = Matrix::Zero(n + 1, n + 1);
  m.topLeftCorner(n, n) = ch.A * dt;
  m.topRightCorner(n, 1) = ch.b * dt;
  const Matrix e = m.exp();
  phi = e.topLeftCorner(n, n);
  gamma = e.topRightCorner(n, 1);
}

// Two spacings are "the same" when they differ by no more than the rounding of the time values
// that produced them: reusing Φ then changes no sample by more than that rounding already does.
bool same_spacing(double dt, double dt_cached, double t) {
  return std::abs(dt - dt_cached) <= 8.0 * kEps * std::abs(t);
}

void check_times(const std::vector<double>& times, bool nonnegative, const char* who) {
  for (std::size_t k = 0; k < times.size(); ++k) {
    require(std::isfinite(times[k]), fmt::format("{}: times[{}] = {} is not finite", who, k, times[k]));
    if (nonnegative) {
      require(times[k] >= 0.0,
              fmt::format("{}: times[{}] = {} is negative; the step is applied at t = 0", who, k, times[k]));
    }
    if (k > 0) {
      require(times[k] >= times[k - 1], fmt::format("{}: times must be non-decreasing, but times[{}] = {} < times[{}] = {}",
                                                    who, k, times[k], k - 1, times[k - 1]));
    }
  }
}

// Solve AᵀW + WA + Q = 0 (A Hurwitz, Q symmetric) by the complex Schur form A = U T Uᴴ:
// with X = UᴴWU and Q̃ = UᴴQU, Tᴴ X + X T = −Q̃, and column j of X solves the lower-triangular system
// (Tᴴ + T_jj I) X_j = −Q̃_j − Σ_{k<j} X_k T_kj (Bartels–Stewart).
Matrix observability_gramian(const Eigen::ComplexSchur<Matrix>& schur, const Matrix& q) {
  const Eigen::MatrixXcd& u = schur.matrixU();
  const Eigen::MatrixXcd& t = schur.matrixT();
  const Eigen::Index n = t.rows();
  const Eigen::MatrixXcd q_tilde = u.adjoint() * q.cast<Complex>() * u;
  Eigen::MatrixXcd x = Eigen::MatrixXcd::Zero(n, n);
  const Eigen::MatrixXcd t_adj = t.adjoint();
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXcd rhs = -q_tilde.col(j);
    for (Eigen::Index k = 0; k < j; ++k) rhs -= x.col(k) * t(k, j);
    Eigen::MatrixXcd l = t_adj;
    l.diagonal().array() += t(j, j);
    x.col(j) = l.triangularView<Eigen::Lower>().solve(rhs);
  }
  Matrix w = (u * x * u.adjoint()).real();
  return 0.5 * (w + w.transpose());
}

bool stable_eigenvalues(const Eigen::VectorXcd& lambda) {
  double max_abs = 1.0;
  for (const Complex& l : lambda) max_abs = std::max(max_abs, std::abs(l));
  for (const Complex& l : lambda) {
    if (!(l.real() < -1e-12 * max_abs)) return false;
  }
  return true;
}

// Everything the tail bound needs, computed once per channel. Two rigorous bounds on
// sup_{t≥T} |e(t)|, and the smaller is used:
//  * energy:  2·√(z(T)ᵀW₀z(T) · z(T)ᵀW₁z(T)), valid for any A, but loose by ≈ √(ω/2σ) for a lightly
//    damped mode λ = −σ ± jω (it spreads the mode's amplitude over its whole decay);
//  * modal:   Σ_j |r_j|·e^{Re λ_j T}, with e(t) = Σ_j r_j e^{λ_j t} from A = VΛV⁻¹; tight for separated
//    modes, used only when V is well conditioned (cond V < 1e8), i.e. not for (near-)defective A.
class TailBound {
 public:
  explicit TailBound(const Channel& ch) : a_(ch.A) {
    const Eigen::ComplexSchur<Matrix> schur(ch.A);
    eigenvalues_ = schur.matrixT().diagonal();
    stable_ = stable_eigenvalues(eigenvalues_);
    if (!stable_) return;
    z0_ = ch.A.partialPivLu().solve(ch.b);
    const Eigen::RowVectorXd ca = ch.c * ch.A;
    w0_ = observability_gramian(schur, ch.c.transpose() * ch.c);
    w1_ = observability_gramian(schur, ca.transpose() * ca);
    w0_norm_ = w0_.norm();
    w1_norm_ = w1_.norm();

    const Eigen::EigenSolver<Matrix> eig(ch.A);
    if (eig.info() == Eigen::Success) {
      const Eigen::MatrixXcd v = eig.eigenvectors();
      const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(v);
      const auto& sv = svd.singularValues();
      if (sv(sv.size() - 1) > 1e-8 * sv(0)) {
        const Eigen::VectorXcd w = v.partialPivLu().solve(z0_.cast<Complex>());
        const Eigen::RowVectorXcd cv = ch.c.cast<Complex>() * v;
        modal_rate_ = eig.eigenvalues().real();
        modal_residue_.resize(w.size());
        for (Eigen::Index j = 0; j < w.size(); ++j) modal_residue_[j] = std::abs(cv[j] * w[j]);
        has_modal_ = true;
      }
    }
  }

  [[nodiscard]] bool stable() const { return stable_; }
  [[nodiscard]] const Eigen::VectorXcd& eigenvalues() const { return eigenvalues_; }

  // Upper bound on sup_{t ≥ T} |y(t) − y(∞)|.
  [[nodiscard]] double at(double t) const {
    const Vector z = t == 0.0 ? z0_ : Vector((a_ * t).exp() * z0_);
    // zᵀWz carries a rounding error of order n·ε·‖W‖·‖z‖² (W from a backward-stable solve). When a
    // fast mode makes ‖W‖ huge and z has moved onto a slow mode, that error can exceed zᵀWz itself
    // (for 1e5/(s + 1e5)·(s + 0.0095)/(s + 0.01) it cancelled to 0 and certified "settled" after
    // 0.1 ms while a 5 % slow mode was still decaying). Adding the error level keeps the bound an
    // upper bound; the modal bound then takes over.
    const double z2 = z.squaredNorm();
    const double slack = 64.0 * static_cast<double>(z.size()) * kEps * z2;
    const double e0 = std::max(0.0, z.dot(w0_ * z)) + slack * w0_norm_;
    const double e1 = std::max(0.0, z.dot(w1_ * z)) + slack * w1_norm_;
    double bound = std::sqrt(2.0 * std::sqrt(e0 * e1));
    if (has_modal_) {
      double modal = 0.0;
      for (Eigen::Index j = 0; j < modal_residue_.size(); ++j) modal += modal_residue_[j] * std::exp(modal_rate_[j] * t);
      bound = std::min(bound, modal);
    }
    return bound;
  }

  // Smallest T (to 1 %) with at(T) ≤ tolerance.
  [[nodiscard]] double time_for(double tolerance) const {
    if (at(0.0) <= tolerance) return 0.0;
    double max_abs = 0.0;
    for (const Complex& l : eigenvalues_) max_abs = std::max(max_abs, std::abs(l));
    double lo = 0.0;
    double hi = 1.0 / max_abs;
    int doublings = 0;
    while (at(hi) > tolerance) {
      lo = hi;
      hi *= 2.0;
      if (++doublings > 1100) {
        throw std::runtime_error("step_settling_bound: the tail bound does not fall below the tolerance");
      }
    }
    while (hi - lo > 0.01 * hi) {
      const double mid = 0.5 * (lo + hi);
      (at(mid) > tolerance ? lo : hi) = mid;
    }
    return hi;
  }

 private:
  Matrix a_;
  Eigen::VectorXcd eigenvalues_;
  bool stable_{false};
  Vector z0_;
  Matrix w0_;
  Matrix w1_;
  double w0_norm_{0.0};
  double w1_norm_{0.0};
  bool has_modal_{false};
  Vector modal_rate_;     // Re λ_j
  Vector modal_residue_;  // |r_j|
};

}  // namespace

namespace {

// Balanced realisation and its diagonal S (x = S x̃).
StateSpace balance(const StateSpace& sys, Vector& d) {
  check_system(sys, "balanced_realization");
  StateSpace out = sys;
  const Eigen::Index n = sys.A.rows();
  d = Vector::Ones(n);
  if (n == 0) return out;
  // Parlett–Reinsch with radix 2 (EISPACK balanc without permutations): scale row i by 1/f and
  // column i by f until no scaling reduces the row+column norm by 5 %. Powers of two add no rounding.
  Matrix& a = out.A;
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool converged = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0;
      double r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i) continue;
        c += std::abs(a(j, i));
        r += std::abs(a(i, j));
      }
      if (c == 0.0 || r == 0.0) continue;
      const double s = c + r;
      double f = 1.0;
      double g = r / 2.0;
      while (c < g) {
        f *= 2.0;
        c *= 4.0;
      }
      g = r * 2.0;
      while (c >= g) {
        f /= 2.0;
        c /= 4.0;
      }
      if ((c + r) / f < 0.95 * s) {
        converged = false;
        d[i] *= f;
        a.row(i) /= f;
        a.col(i) *= f;
      }
    }
    if (converged) break;
  }
  // x = S x̃: B̃ = S⁻¹B, C̃ = C S.
  out.B = d.cwiseInverse().asDiagonal() * sys.B;
  out.C = sys.C * d.asDiagonal();
  return out;
}

}  // namespace

StateSpace balanced_realization(const StateSpace& sys) {
  Vector scaling;
  return balance(sys, scaling);
}

bool is_asymptotically_stable(const StateSpace& sys) {
  const StateSpace bal = balanced_realization(sys);
  if (bal.A.rows() == 0) return true;
  const Eigen::ComplexSchur<Matrix> schur(bal.A, /*computeU=*/false);
  return stable_eigenvalues(schur.matrixT().diagonal());
}

ZohDiscretization zoh_discretize(const StateSpace& sys, double dt_s) {
  check_system(sys, "zoh_discretize");
  return zoh_discretize(sys.A, sys.B, dt_s);
}

ZohDiscretization zoh_discretize(const Matrix& A, const Matrix& B, double dt_s) {
  require(A.rows() == A.cols() && B.rows() == A.rows(),
          fmt::format("zoh_discretize: A is {}×{} and B {}×{}; A must be square with as many rows as B", A.rows(),
                      A.cols(), B.rows(), B.cols()));
  require(A.allFinite() && B.allFinite(), "zoh_discretize: A or B contains NaN or Inf");
  require(std::isfinite(dt_s) && dt_s >= 0.0,
          fmt::format("zoh_discretize: step length dt = {} s must be finite and ≥ 0", dt_s));
  // Van Loan: expm([[A, B], [0, 0]]·Δt) = [[Φ, Γ], [0, I]].
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  Matrix aug = Matrix::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = A * dt_s;
  aug.topRightCorner(n, m) = B * dt_s;
  const Matrix e = aug.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, m)};
}

Matrix lsim_zoh(const StateSpace& sys, const std::vector<double>& times, const Matrix& inputs, const Vector& x0) {
  check_system(sys, "lsim_zoh");
  check_times(times, /*nonnegative=*/false, "lsim_zoh");
  const auto n_times = static_cast<Eigen::Index>(times.size());
  require(inputs.rows() == n_times && inputs.cols() == sys.B.cols(),
          fmt::format("lsim_zoh: inputs is {}×{}; expected {}×{} (one row per time, one column per input)",
                      inputs.rows(), inputs.cols(), n_times, sys.B.cols()));
  require(inputs.allFinite(), "lsim_zoh: inputs contain NaN or Inf");
  require(x0.size() == 0 || x0.size() == sys.A.rows(),
          fmt::format("lsim_zoh: x0 has {} entries; the system has {} states", x0.size(), sys.A.rows()));
  require(x0.allFinite(), "lsim_zoh: x0 contains NaN or Inf");

  // Work in balanced coordinates x = S x̃, so x̃0 = S⁻¹x0.
  Vector scaling;
  const StateSpace w = balance(sys, scaling);
  const Eigen::Index n = sys.A.rows();
  Vector x = x0.size() == 0 ? Vector(Vector::Zero(n)) : Vector(x0.cwiseQuotient(scaling));

  Matrix y(n_times, sys.C.rows());
  ZohDiscretization zoh;
  double dt_cached = -1.0;
  for (Eigen::Index k = 0; k < n_times; ++k) {
    if (k > 0) {
      const double dt = times[k] - times[k - 1];
      if (dt_cached < 0.0 || !same_spacing(dt, dt_cached, times[k])) {
        zoh = zoh_discretize(w, dt);
        dt_cached = dt;
      }
      x = zoh.Phi * x + zoh.Gamma * inputs.row(k - 1).transpose();
    }
    y.row(k) = (w.C * x + w.D * inputs.row(k).transpose()).transpose();
  }
  return y;
}

std::vector<double> step_response(const StateSpace& sys, const std::vector<double>& times, int output, int input,
                                  double amplitude) {
  check_system(sys, "step_response");
  check_channel(sys, output, input, "step_response");
  require(std::isfinite(amplitude), fmt::format("step_response: amplitude {} is not finite", amplitude));
  check_times(times, /*nonnegative=*/true, "step_response");
  const Channel ch = make_channel(sys, output, input, amplitude);
  std::vector<double> y(times.size());
  if (ch.n() == 0) {
    std::fill(y.begin(), y.end(), ch.d);
    return y;
  }
  Vector x = Vector::Zero(ch.n());
  Matrix phi;
  Vector gamma;
  double t_prev = 0.0;
  double dt_cached = -1.0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double dt = times[k] - t_prev;
    if (dt > 0.0) {
      if (dt_cached < 0.0 || !same_spacing(dt, dt_cached, times[k])) {
        zoh_single(ch, dt, phi, gamma);
        dt_cached = dt;
      }
      x = phi * x + gamma;
    }
    y[k] = ch.c.dot(x) + ch.d;
    t_prev = times[k];
  }
  return y;
}

std::vector<double> step_response(const TransferFunction& g, const std::vector<double>& times, double amplitude) {
  return step_response(to_state_space(g), times, 0, 0, amplitude);
}

double step_response_at(const StateSpace& sys, double t, int output, int input, double amplitude) {
  check_system(sys, "step_response_at");
  check_channel(sys, output, input, "step_response_at");
  require(std::isfinite(amplitude), fmt::format("step_response_at: amplitude {} is not finite", amplitude));
  require(std::isfinite(t) && t >= 0.0, fmt::format("step_response_at: t = {} s must be finite and ≥ 0", t));
  const Channel ch = make_channel(sys, output, input, amplitude);
  if (ch.n() == 0 || t == 0.0) return ch.d;
  Matrix phi;
  Vector gamma;
  zoh_single(ch, t, phi, gamma);
  return ch.c.dot(gamma) + ch.d;
}

double step_response_at(const TransferFunction& g, double t, double amplitude) {
  return step_response_at(to_state_space(g), t, 0, 0, amplitude);
}

double step_settling_bound(const StateSpace& sys, double tolerance, int output, int input) {
  check_system(sys, "step_settling_bound");
  check_channel(sys, output, input, "step_settling_bound");
  require(std::isfinite(tolerance) && tolerance > 0.0,
          fmt::format("step_settling_bound: tolerance {} must be finite and > 0", tolerance));
  const Channel ch = make_channel(sys, output, input, 1.0);
  if (ch.n() == 0) return 0.0;
  const TailBound bound(ch);
  if (!bound.stable()) {
    throw std::domain_error("step_settling_bound: the system is not asymptotically stable (an eigenvalue of A has "
                            "Re λ ≥ 0), so its step response does not settle");
  }
  return bound.time_for(tolerance);
}

double step_time_horizon(const StateSpace& sys, int output, int input) {
  check_system(sys, "step_time_horizon");
  check_channel(sys, output, input, "step_time_horizon");
  const Channel ch = make_channel(sys, output, input, 1.0);
  if (ch.n() == 0) return 1.0;
  const TailBound bound(ch);
  if (!bound.stable()) {
    throw std::domain_error("step_time_horizon: the system is not asymptotically stable (an eigenvalue of A has "
                            "Re λ ≥ 0), so its step response has no settling horizon");
  }
  const double y_final = ch.d - ch.c.dot(ch.A.partialPivLu().solve(ch.b));
  double scale = std::max(std::abs(y_final), std::abs(y_final - ch.d));
  // A response that starts and ends at zero (e.g. s/(s+1)²) still has a transient: size it by the
  // bound at t = 0, which dominates sup |y|.
  if (scale == 0.0) scale = bound.at(0.0);
  double horizon = scale > 0.0 ? bound.time_for(1e-3 * scale) : 0.0;
  if (horizon == 0.0) {
    double slowest = std::numeric_limits<double>::infinity();
    for (const Complex& l : bound.eigenvalues()) slowest = std::min(slowest, std::abs(l.real()));
    horizon = 7.0 / slowest;
  }
  return horizon;
}

double step_time_horizon(const TransferFunction& g) { return step_time_horizon(to_state_space(g), 0, 0); }

}  // namespace aero
