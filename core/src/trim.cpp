#include "aero/core/trim.hpp"

#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace aero {

namespace {

using Index = Eigen::Index;

/// ε^(1/3): the central-difference step that balances truncation O(h²) against round-off O(ε/h).
constexpr double kDifferenceStep = 6.0554544523933395e-06;
/// Halvings of the Newton step before the line search gives up (step scaled by 2⁻³⁰ ≈ 1e-9).
constexpr int kMaxHalvings = 30;
/// A Newton step no line search can use and smaller than this relative to ‖z‖∞ is round-off: the
/// residual's floor (ε times the largest terms of a stiff right-hand side, e.g. 1e-10 against a
/// tolerance of 1e-10 for a motor-current equation with a 6283 1/s pole) has been reached.
constexpr double kRoundoffStep = 1e-12;

double inf_norm(const Vector& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }

std::string iterations_text(int count) { return fmt::format("{} iteration{}", count, count == 1 ? "" : "s"); }

}  // namespace

NewtonResult solve_nonlinear(const std::function<void(VectorConstRef z, VectorRef r)>& residual, VectorConstRef z0,
                             const NewtonOptions& options) {
  if (!residual) throw std::invalid_argument("solve_nonlinear: no residual function");
  for (Index i = 0; i < z0.size(); ++i) {
    if (!std::isfinite(z0(i))) {
      throw std::invalid_argument(fmt::format("solve_nonlinear: starting point z0[{}] is not finite ({})", i, z0(i)));
    }
  }
  if (!(options.residual_tolerance >= 0.0) || !(options.step_tolerance >= 0.0) || options.max_iterations < 0) {
    throw std::invalid_argument(fmt::format(
        "solve_nonlinear: tolerances must be non-negative (residual {}, step {}) and max_iterations >= 0 ({})",
        options.residual_tolerance, options.step_tolerance, options.max_iterations));
  }

  const Index n = z0.size();
  NewtonResult result;
  result.z = z0;
  Vector& z = result.z;
  Vector r(n);
  residual(z, r);
  auto finish = [&](bool converged, std::string message) {
    result.residual = inf_norm(r);
    result.converged = converged;
    result.message = std::move(message);
    return result;
  };
  if (n == 0) return finish(true, "converged: no unknowns");
  if (!r.allFinite()) return finish(false, "residual is not finite at the starting point");

  Matrix jacobian(n, n);
  Vector r_plus(n);
  Vector r_minus(n);
  Vector z_trial(n);
  Vector r_trial(n);
  for (int iteration = 0;; ++iteration) {
    result.iterations = iteration;
    const double r_inf = inf_norm(r);
    if (r_inf <= options.residual_tolerance) {
      return finish(true, fmt::format("converged: |r| = {:.3g} after {}", r_inf, iterations_text(iteration)));
    }
    if (iteration == options.max_iterations) {
      return finish(false, fmt::format("no convergence after {} (|r| = {:.3g})", iterations_text(iteration), r_inf));
    }

    // Central-difference Jacobian, column j = (r(z + h e_j) − r(z − h e_j)) / (2h).
    for (Index j = 0; j < n; ++j) {
      const double z_j = z(j);
      const double h = kDifferenceStep * std::max(1.0, std::abs(z_j));
      const double z_plus = z_j + h;
      const double z_minus = z_j - h;
      z(j) = z_plus;
      residual(z, r_plus);
      z(j) = z_minus;
      residual(z, r_minus);
      z(j) = z_j;
      jacobian.col(j) = (r_plus - r_minus) / (z_plus - z_minus);
    }
    if (!jacobian.allFinite()) {
      return finish(false, fmt::format("non-finite Jacobian at iteration {} (|r| = {:.3g})", iteration, r_inf));
    }
    // Full-pivot LU: rank decided against n·ε times the largest pivot, so a Jacobian singular to
    // working precision is reported instead of producing a meaningless huge step.
    const Eigen::FullPivLU<Matrix> lu(jacobian);
    if (!lu.isInvertible()) {
      return finish(false, fmt::format("singular Jacobian at iteration {} (rank {} of {}, |r| = {:.3g})", iteration,
                                       lu.rank(), n, r_inf));
    }
    const Vector step = lu.solve(-r);
    if (!step.allFinite()) {
      return finish(false, fmt::format("singular Jacobian at iteration {} (non-finite Newton step, |r| = {:.3g})",
                                       iteration, r_inf));
    }
    // A full Newton step this small cannot change z in working precision: r is at round-off.
    const double step_inf = step.lpNorm<Eigen::Infinity>();
    if (step_inf <= options.step_tolerance * std::max(1.0, z.lpNorm<Eigen::Infinity>())) {
      return finish(true, fmt::format("converged: Newton step {:.3g} below the step tolerance after {} (|r| = {:.3g})",
                                      step_inf, iterations_text(iteration), r_inf));
    }

    // Backtracking: halve the step until ‖r‖₂ decreases (non-finite trial residuals count as no
    // decrease, so the search also backs away from the edge of the model's domain).
    const double r_two = r.norm();
    double lambda = 1.0;
    bool accepted = false;
    for (int halving = 0; halving <= kMaxHalvings; ++halving, lambda *= 0.5) {
      z_trial = z + lambda * step;
      residual(z_trial, r_trial);
      if (r_trial.allFinite() && r_trial.norm() < r_two) {
        accepted = true;
        break;
      }
    }
    if (!accepted && step_inf <= kRoundoffStep * std::max(1.0, z.lpNorm<Eigen::Infinity>())) {
      return finish(true, fmt::format("converged: the residual is at its round-off floor (|r| = {:.3g}, Newton step "
                                      "{:.3g}) after {}",
                                      r_inf, step_inf, iterations_text(iteration)));
    }
    if (!accepted) {
      return finish(false, fmt::format("line search failed at iteration {}: |r|2 did not decrease in {} halvings of "
                                       "the Newton step (|r| = {:.3g}, |step| = {:.3g}, |z| = {:.3g})",
                                       iteration, kMaxHalvings, r_inf, step_inf, z.lpNorm<Eigen::Infinity>()));
    }
    z = z_trial;
    r = r_trial;
  }
}

TrimResult trim(const ControlSystem& system, const TrimSpec& spec) {
  auto require = [](bool condition, const std::string& message) {
    if (!condition) throw std::invalid_argument("trim: " + message);
  };
  const int n = system.n_states;
  const int m = system.n_inputs;
  require(n > 0, fmt::format("the system has n_states = {}; need at least 1", n));
  require(m >= 0, fmt::format("n_inputs = {} must not be negative", m));
  require(static_cast<bool>(system.f), "the system has no dynamics function f");
  require(spec.x_guess.size() == n,
          fmt::format("x_guess has {} entries but the system has {} states", spec.x_guess.size(), n));
  require(spec.u_guess.size() == m,
          fmt::format("u_guess has {} entries but the system has {} inputs", spec.u_guess.size(), m));
  require(static_cast<int>(spec.state_fixed.size()) == n,
          fmt::format("state_fixed has {} entries but the system has {} states", spec.state_fixed.size(), n));
  require(static_cast<int>(spec.input_fixed.size()) == m,
          fmt::format("input_fixed has {} entries but the system has {} inputs", spec.input_fixed.size(), m));
  for (Index i = 0; i < n; ++i) {
    require(std::isfinite(spec.x_guess(i)), fmt::format("x_guess[{}] is not finite ({})", i, spec.x_guess(i)));
  }
  for (Index j = 0; j < m; ++j) {
    require(std::isfinite(spec.u_guess(j)), fmt::format("u_guess[{}] is not finite ({})", j, spec.u_guess(j)));
  }

  std::vector<Index> free_states;
  std::vector<Index> free_inputs;
  for (Index i = 0; i < n; ++i) {
    if (!spec.state_fixed[static_cast<std::size_t>(i)]) free_states.push_back(i);
  }
  for (Index j = 0; j < m; ++j) {
    if (!spec.input_fixed[static_cast<std::size_t>(j)]) free_inputs.push_back(j);
  }
  const auto n_free = static_cast<int>(free_states.size() + free_inputs.size());
  require(n_free == n, fmt::format("{} entries are free ({} states, {} inputs) but f(x, u) = 0 has {} equations, so "
                                   "exactly {} must be free",
                                   n_free, free_states.size(), free_inputs.size(), n, n));

  // z = (free states, free inputs); fixed entries keep their guesses.
  Vector x = spec.x_guess;
  Vector u = spec.u_guess;
  auto scatter = [&](VectorConstRef z) {
    Index k = 0;
    for (const Index i : free_states) x(i) = z(k++);
    for (const Index j : free_inputs) u(j) = z(k++);
  };
  Vector z0(n);
  {
    Index k = 0;
    for (const Index i : free_states) z0(k++) = x(i);
    for (const Index j : free_inputs) z0(k++) = u(j);
  }
  const NewtonResult newton = solve_nonlinear(
      [&](VectorConstRef z, VectorRef r) {
        scatter(z);
        system.f(x, u, r);
      },
      z0, spec.newton);

  TrimResult result;
  scatter(newton.z);
  result.x = x;
  result.u = u;
  result.residual = newton.residual;
  result.iterations = newton.iterations;
  result.converged = newton.converged;
  result.message = newton.message;
  return result;
}

}  // namespace aero
