#include "aero/core/linearize.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {

namespace {

void require_linearize(bool condition, const std::string& message) {
  if (!condition) throw std::invalid_argument("linearize: " + message);
}

std::string label(const std::vector<std::string>& names, const char* vector_name, Eigen::Index i) {
  if (static_cast<std::size_t>(i) < names.size()) return fmt::format("{}[{}] ({})", vector_name, i, names[i]);
  return fmt::format("{}[{}]", vector_name, i);
}

void require_finite(VectorConstRef v, const std::vector<std::string>& names, const char* vector_name) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    require_linearize(std::isfinite(v(i)), fmt::format("{} is not finite ({})", label(names, vector_name, i), v(i)));
  }
}

void require_names(const std::vector<std::string>& names, const char* what, int expected) {
  require_linearize(names.empty() || static_cast<int>(names.size()) == expected,
                    fmt::format("{} has {} entries but the system declares {}", what, names.size(), expected));
}

}  // namespace

Linearization linearize(const ControlSystem& system, VectorConstRef x0, VectorConstRef u0,
                        const LinearizeOptions& options) {
  const int n = system.n_states;
  const int m = system.n_inputs;
  const int p = system.n_outputs;
  require_linearize(n > 0, fmt::format("the system has n_states = {}; need at least 1", n));
  require_linearize(m >= 0 && p >= 0, fmt::format("n_inputs = {} and n_outputs = {} must not be negative", m, p));
  require_linearize(static_cast<bool>(system.f), "the system has no dynamics function f");
  // Outputs are optional: without any, C and D are empty and g is never called.
  require_linearize(p == 0 || static_cast<bool>(system.g),
                    fmt::format("the system declares {} outputs but has no output function g", p));
  require_linearize(x0.size() == n, fmt::format("x0 has {} entries but the system has {} states", x0.size(), n));
  require_linearize(u0.size() == m, fmt::format("u0 has {} entries but the system has {} inputs", u0.size(), m));
  require_names(system.state_names, "state_names", n);
  require_names(system.input_names, "input_names", m);
  require_names(system.output_names, "output_names", p);
  require_finite(x0, system.state_names, "x0");
  require_finite(u0, system.input_names, "u0");
  require_linearize(std::isfinite(options.relative_step) && options.relative_step > 0.0,
                    fmt::format("relative_step = {} must be positive and finite", options.relative_step));

  Vector x = x0;
  Vector u = u0;
  Vector xdot0(n);
  system.f(x, u, xdot0);
  if (!xdot0.allFinite()) {
    throw std::domain_error("linearize: f(x0, u0) is not finite; the operating point is outside the model's domain");
  }

  Matrix a(n, n);
  Matrix b(n, m);
  Matrix c(p, n);
  Matrix d(p, m);
  Vector f_plus(n);
  Vector f_minus(n);
  Vector g_plus(p);
  Vector g_minus(p);

  // One central-difference column: perturb z(i) (an entry of x or u) by ±h, with the step taken
  // as the difference of the two representable perturbed values so rounding of z ± h does not
  // enter the quotient.
  auto difference = [&](Vector& z, Eigen::Index i, Eigen::Ref<Matrix> df, Eigen::Ref<Matrix> dg) {
    const double z_i = z(i);
    const double h = options.relative_step * std::max(1.0, std::abs(z_i));
    const double z_plus = z_i + h;
    const double z_minus = z_i - h;
    z(i) = z_plus;
    system.f(x, u, f_plus);
    if (p > 0) system.g(x, u, g_plus);
    z(i) = z_minus;
    system.f(x, u, f_minus);
    if (p > 0) system.g(x, u, g_minus);
    z(i) = z_i;
    const double width = z_plus - z_minus;
    df.col(i) = (f_plus - f_minus) / width;
    if (p > 0) dg.col(i) = (g_plus - g_minus) / width;
  };
  for (Eigen::Index i = 0; i < n; ++i) difference(x, i, a, c);
  for (Eigen::Index j = 0; j < m; ++j) difference(u, j, b, d);

  auto require_finite_jacobian = [](const Matrix& jac, const char* name) {
    if (!jac.allFinite()) {
      throw std::domain_error(fmt::format(
          "linearize: {} has non-finite entries; the model is not defined within one difference step of the point",
          name));
    }
  };
  require_finite_jacobian(a, "A = ∂f/∂x");
  require_finite_jacobian(b, "B = ∂f/∂u");
  require_finite_jacobian(c, "C = ∂g/∂x");
  require_finite_jacobian(d, "D = ∂g/∂u");

  StateSpace ss{std::move(a),          std::move(b),          std::move(c),          std::move(d),
                system.state_names, system.input_names, system.output_names};
  const double residual = xdot0.lpNorm<Eigen::Infinity>();
  return Linearization{std::move(ss), std::move(xdot0), residual};
}

}  // namespace aero
