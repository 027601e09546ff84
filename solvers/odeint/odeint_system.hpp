// The problem as the Boost.Odeint adapters see it: f, its Jacobian and the event functions in
// scaled variables, with every evaluation counted and every non-finite value caught.
//
// Per-state absolute tolerances. odeint's error checkers take one scalar absolute tolerance, while
// IntegratorOptions allows one per state. The adapters therefore integrate scaled variables
// z_i = x_i / s_i with s_i = atol_i and a scalar absolute tolerance of 1: odeint's test
// |err_z,i| ≤ 1 + rtol·|z_i| is then exactly |err_x,i| ≤ atol_i + rtol·|x_i|. With a scalar atol
// no scaling is done (s = 1, absolute tolerance atol). In z the system is
//   z' = S⁻¹ f(t, S z),   ∂z'/∂z = S⁻¹ J S,   S = diag(s).
//
// Non-finite values. A right-hand side, Jacobian or step result with NaN/Inf throws NonFiniteValue,
// which only the step loop (odeint_driver.hpp) catches: it rejects the trial step and retries
// with a smaller one, as CVODE does for a recoverable right-hand-side error.
//
// Private to solvers/odeint/.
#pragma once

#include "aero/core/integrator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace aero::solvers::odeint_detail {

/// Thrown by OdeintSystem when f, J or a trial state is not finite; caught by the step loop.
struct NonFiniteValue {
  std::string what;  ///< e.g. "the right-hand side returned a non-finite derivative at t = …"
};

/// Thrown by OdeintSystem when an event function is not finite; the step loop reports a failure.
struct NonFiniteEventFunction {
  double t;
  std::string what;
};

class OdeintSystem {
 public:
  OdeintSystem(const OdeProblem& problem, const IntegratorOptions& options)
      : problem_(problem), n_(problem.n_states), rtol_(options.rtol), t_end_(options.output_times.back()) {
    x_.resize(n_);
    xdot_.resize(n_);
    if (options.atol_per_state.size() != 0) {
      scaled_ = true;
      scale_ = options.atol_per_state;
      atol_ = 1.0;
    } else {
      scale_ = Vector::Ones(n_);
      atol_ = options.atol;
    }
  }

  [[nodiscard]] Eigen::Index size() const { return n_; }
  [[nodiscard]] const OdeProblem& problem() const { return problem_; }
  /// Absolute tolerance in z (1 when scaled, options.atol otherwise) and the relative tolerance.
  [[nodiscard]] double atol() const { return atol_; }
  [[nodiscard]] double rtol() const { return rtol_; }

  /// z' = S⁻¹ f(t, S z). `z` and `zdot` point at n contiguous doubles.
  ///
  /// t is clamped to t_end: steps are shortened to end on t_end, but some steppers form their
  /// stage times by accumulation (Bulirsch–Stoer's modified midpoint adds h/n repeatedly), which
  /// can land a few ulps past it; f must not be evaluated beyond the requested interval.
  void rhs(const double* z, double* zdot, double t_stage) {
    const double t = std::min(t_stage, t_end_);
    const Eigen::Map<const Vector> zm(z, n_);
    Eigen::Map<Vector> zdot_m(zdot, n_);
    ++rhs_evals_;
    if (scaled_) {
      x_ = zm.cwiseProduct(scale_);
      problem_.rhs(t, x_, xdot_);
      zdot_m = xdot_.cwiseQuotient(scale_);
    } else {
      problem_.rhs(t, zm, zdot_m);
    }
    if (!zdot_m.allFinite()) {
      throw NonFiniteValue{fmt::format("the right-hand side returned a non-finite derivative at t = {:.17g} s", t)};
    }
  }

  /// ∂z'/∂z = S⁻¹ J S into `jz` (n×n), from the analytic Jacobian, or by central differences
  /// J_:,j ≈ [f(z + h_j e_j) − f(z − h_j e_j)] / (2 h_j) when the problem has none, with
  /// h_j = ε^(1/3)·max(|z_j|, atol/rtol): ε^(1/3) balances the O(h²) truncation against the
  /// O(ε/h) rounding, and atol/rtol is the magnitude below which the tolerances call a state
  /// negligible, so the step never falls into rounding noise for states near zero.
  void jacobian(const double* z, double t, Matrix& jz) {
    ++jacobian_evals_;
    jz.resize(n_, n_);
    if (problem_.has_jacobian()) {
      const Eigen::Map<const Vector> zm(z, n_);
      x_ = zm.cwiseProduct(scale_);
      jx_.setZero(n_, n_);
      problem_.jacobian(t, x_, jx_);
      jz = scale_.cwiseInverse().asDiagonal() * jx_ * scale_.asDiagonal();
    } else {
      zp_.resize(n_);
      fp_.resize(n_);
      fm_.resize(n_);
      zp_ = Eigen::Map<const Vector>(z, n_);
      const double cbrt_eps = std::cbrt(std::numeric_limits<double>::epsilon());
      const double floor = atol_ / rtol_;
      for (Eigen::Index j = 0; j < n_; ++j) {
        const double zj = zp_[j];
        const double h = cbrt_eps * std::max(std::abs(zj), floor);
        zp_[j] = zj + h;
        const double h_plus = zp_[j] - zj;  // the step actually representable in double
        rhs(zp_.data(), fp_.data(), t);
        zp_[j] = zj - h;
        const double h_minus = zj - zp_[j];
        rhs(zp_.data(), fm_.data(), t);
        zp_[j] = zj;
        jz.col(j) = (fp_ - fm_) / (h_plus + h_minus);
      }
    }
    if (!jz.allFinite()) {
      throw NonFiniteValue{fmt::format("the Jacobian contained a non-finite entry at t = {:.17g} s", t)};
    }
  }

  /// x = S z.
  void to_x(const double* z, Vector& x) const { x = Eigen::Map<const Vector>(z, n_).cwiseProduct(scale_); }
  /// Whether S ≠ I (per-state absolute tolerances); otherwise z is x.
  [[nodiscard]] bool scaled() const { return scaled_; }
  /// z = S⁻¹ x.
  void to_z(VectorConstRef x, double* z) const { Eigen::Map<Vector>(z, n_) = x.cwiseQuotient(scale_); }

  /// g_i(t, S z) for event i.
  double event_function(int i, double t, const double* z) {
    to_x(z, x_);
    const Event& e = problem_.events[static_cast<std::size_t>(i)];
    const double g = e.g(t, x_);
    if (!std::isfinite(g)) {
      throw NonFiniteEventFunction{t, fmt::format("event function '{}' returned {} at t = {:.17g} s", e.name, g, t)};
    }
    return g;
  }

  /// Weighted RMS norm ‖v‖ = √(mean((v_i / (atol + rtol·|z_i|))²)), for the initial step estimate.
  [[nodiscard]] double weighted_norm(const double* v, const double* z) const {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < n_; ++i) {
      const double w = atol_ + rtol_ * std::abs(z[i]);
      sum += (v[i] / w) * (v[i] / w);
    }
    return std::sqrt(sum / static_cast<double>(n_));
  }

  [[nodiscard]] long rhs_evals() const { return rhs_evals_; }
  [[nodiscard]] long jacobian_evals() const { return jacobian_evals_; }

 private:
  const OdeProblem& problem_;
  Eigen::Index n_;
  bool scaled_{false};
  Vector scale_;
  double atol_{1.0};
  double rtol_{1.0};
  double t_end_;
  Vector x_, xdot_;   // workspace for the unscaled state and derivative
  Matrix jx_;         // workspace for the unscaled Jacobian
  Vector zp_, fp_, fm_;  // workspace for difference quotients
  long rhs_evals_{0};
  long jacobian_evals_{0};
};

}  // namespace aero::solvers::odeint_detail
