// Tests of linearisation, the Newton solver and trim against closed forms: a nonlinear pendulum
// θ'' = −(g/l) sin θ + u/(m l²) with hand-derived Jacobians and trim torque, and root-finding
// problems with known solutions (Moré, Garbow & Hillstrom 1981 test set).
#include "aero/core/linearize.hpp"
#include "aero/core/trim.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace {

using aero::ControlSystem;
using aero::Linearization;
using aero::Matrix;
using aero::NewtonOptions;
using aero::NewtonResult;
using aero::Vector;
using aero::VectorConstRef;
using aero::VectorRef;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

// Pendulum: point mass m on a massless rod of length l, torque u at the pivot.
constexpr double kGravity = 9.81;  // g [m/s²]
constexpr double kLength = 0.5;    // l [m]
constexpr double kPendulumMass = 2.0;      // m [kg]
constexpr double kInertia = kPendulumMass * kLength * kLength;  // m l² [kg·m²]

// Central differences with the default step are accurate to about ε^(2/3)·scale ≈ 4e-11·scale;
// 1e-8 leaves margin for the third derivatives (≤ g/l ≈ 20 here).
constexpr double kDifferenceTolerance = 1e-8;

// States (θ, θ'), input u [N·m], outputs y0 = l sin θ (horizontal bob position [m]) and
// y1 = u·θ' (power delivered by the motor [W]).
ControlSystem pendulum() {
  ControlSystem system;
  system.n_states = 2;
  system.n_inputs = 1;
  system.n_outputs = 2;
  system.f = [](VectorConstRef x, VectorConstRef u, VectorRef xdot) {
    xdot(0) = x(1);
    xdot(1) = -(kGravity / kLength) * std::sin(x(0)) + u(0) / kInertia;
  };
  system.g = [](VectorConstRef x, VectorConstRef u, VectorRef y) {
    y(0) = kLength * std::sin(x(0));
    y(1) = u(0) * x(1);
  };
  system.state_names = {"theta [rad]", "theta_dot [rad/s]"};
  system.input_names = {"torque [N·m]"};
  system.output_names = {"bob_x [m]", "power [W]"};
  return system;
}

/// Hand-derived Jacobians of the pendulum at (θ, θ', u):
///   A = [0 1; −(g/l) cos θ 0],  B = [0; 1/(m l²)],  C = [l cos θ 0; 0 u],  D = [0; θ'].
void check_pendulum_jacobians(const Linearization& lin, double theta, double theta_dot, double torque) {
  const Matrix& a = lin.system.A;
  const Matrix& b = lin.system.B;
  const Matrix& c = lin.system.C;
  const Matrix& d = lin.system.D;
  REQUIRE(a.rows() == 2);
  REQUIRE(a.cols() == 2);
  REQUIRE(b.rows() == 2);
  REQUIRE(b.cols() == 1);
  REQUIRE(c.rows() == 2);
  REQUIRE(c.cols() == 2);
  REQUIRE(d.rows() == 2);
  REQUIRE(d.cols() == 1);
  const double tol = kDifferenceTolerance;
  CHECK_THAT(a(0, 0), WithinAbs(0.0, tol));
  CHECK_THAT(a(0, 1), WithinAbs(1.0, tol));
  CHECK_THAT(a(1, 0), WithinAbs(-(kGravity / kLength) * std::cos(theta), tol * kGravity / kLength));
  CHECK_THAT(a(1, 1), WithinAbs(0.0, tol));
  CHECK_THAT(b(0, 0), WithinAbs(0.0, tol));
  CHECK_THAT(b(1, 0), WithinRel(1.0 / kInertia, tol));
  CHECK_THAT(c(0, 0), WithinAbs(kLength * std::cos(theta), tol));
  CHECK_THAT(c(0, 1), WithinAbs(0.0, tol));
  CHECK_THAT(c(1, 0), WithinAbs(0.0, tol));
  CHECK_THAT(c(1, 1), WithinAbs(torque, tol * (1.0 + std::abs(torque))));
  CHECK_THAT(d(0, 0), WithinAbs(0.0, tol));
  CHECK_THAT(d(1, 0), WithinAbs(theta_dot, tol * (1.0 + std::abs(theta_dot))));
}

}  // namespace

// ---- linearize -----------------------------------------------------------------------------------

TEST_CASE("linearize the pendulum hanging down (theta = 0)", "[linearize]") {
  const ControlSystem system = pendulum();
  const Linearization lin = aero::linearize(system, Vector::Zero(2), Vector::Zero(1));
  check_pendulum_jacobians(lin, 0.0, 0.0, 0.0);
  // Exact equilibrium: f(0, 0) = (0, −(g/l) sin 0) = 0.
  CHECK(lin.equilibrium_residual == 0.0);
  CHECK(lin.xdot_at_point == Vector::Zero(2));
  // Names come from the ControlSystem.
  CHECK(lin.system.state_names == system.state_names);
  CHECK(lin.system.input_names == system.input_names);
  CHECK(lin.system.output_names == system.output_names);
  CHECK_NOTHROW(lin.system.check_dimensions());
  // Small oscillations at ω = √(g/l): poles ±j√(g/l).
  for (const aero::Complex& p : lin.system.poles()) {
    CHECK_THAT(p.real(), WithinAbs(0.0, 1e-6));
    CHECK_THAT(std::abs(p.imag()), WithinRel(std::sqrt(kGravity / kLength), 1e-8));
  }
}

TEST_CASE("linearize the inverted pendulum (theta = pi)", "[linearize]") {
  const Linearization lin = aero::linearize(pendulum(), Vector{{std::numbers::pi, 0.0}}, Vector::Zero(1));
  // A(1,0) = −(g/l) cos π = +g/l: unstable.
  check_pendulum_jacobians(lin, std::numbers::pi, 0.0, 0.0);
  CHECK(lin.system.A(1, 0) > 0.0);
  // Equilibrium up to sin(π) in floating point: (g/l)·1.2246e-16.
  CHECK_THAT(lin.equilibrium_residual, WithinAbs(0.0, 1e-14));
  // Real poles ±√(g/l).
  for (const aero::Complex& p : lin.system.poles()) CHECK_THAT(std::abs(p.real()), WithinRel(std::sqrt(kGravity / kLength), 1e-8));
}

TEST_CASE("linearize away from equilibrium reports the residual and the output Jacobians", "[linearize]") {
  const double theta = 0.3;
  const double theta_dot = 0.7;
  const double torque = 1.5;
  const Linearization lin = aero::linearize(pendulum(), Vector{{theta, theta_dot}}, Vector{{torque}});
  check_pendulum_jacobians(lin, theta, theta_dot, torque);
  // f = (θ', −(g/l) sin θ + u/(m l²)) by hand.
  const double accel = -(kGravity / kLength) * std::sin(theta) + torque / kInertia;
  CHECK(lin.xdot_at_point(0) == theta_dot);
  CHECK_THAT(lin.xdot_at_point(1), WithinRel(accel, 1e-15));
  CHECK_THAT(lin.equilibrium_residual, WithinRel(std::max(std::abs(theta_dot), std::abs(accel)), 1e-15));
  CHECK(lin.equilibrium_residual > 0.1);
}

TEST_CASE("linearize rejects bad sizes, non-finite points and missing functions", "[linearize]") {
  const ControlSystem system = pendulum();
  const Vector x0 = Vector::Zero(2);
  const Vector u0 = Vector::Zero(1);
  CHECK_THROWS_WITH((void)aero::linearize(system, Vector::Zero(3), u0),
                    Contains("x0 has 3 entries but the system has 2 states"));
  CHECK_THROWS_WITH((void)aero::linearize(system, x0, Vector::Zero(2)),
                    Contains("u0 has 2 entries but the system has 1 inputs"));
  CHECK_THROWS_WITH((void)aero::linearize(system, Vector{{0.0, std::numeric_limits<double>::quiet_NaN()}}, u0),
                    Contains("x0[1] (theta_dot [rad/s]) is not finite"));
  CHECK_THROWS_AS((void)aero::linearize(system, x0, Vector{{std::numeric_limits<double>::infinity()}}),
                  std::invalid_argument);

  ControlSystem no_f = system;
  no_f.f = nullptr;
  CHECK_THROWS_WITH((void)aero::linearize(no_f, x0, u0), Contains("no dynamics function f"));
  ControlSystem no_g = system;
  no_g.g = nullptr;
  CHECK_THROWS_WITH((void)aero::linearize(no_g, x0, u0), Contains("no output function g"));
  ControlSystem bad_names = system;
  bad_names.state_names = {"theta"};
  CHECK_THROWS_AS((void)aero::linearize(bad_names, x0, u0), std::invalid_argument);
  aero::LinearizeOptions bad_step;
  bad_step.relative_step = 0.0;
  CHECK_THROWS_AS((void)aero::linearize(system, x0, u0, bad_step), std::invalid_argument);

  // No outputs: g is not needed and C, D are empty.
  ControlSystem no_outputs = no_g;
  no_outputs.n_outputs = 0;
  no_outputs.output_names.clear();
  const Linearization lin = aero::linearize(no_outputs, x0, u0);
  CHECK(lin.system.C.rows() == 0);
  CHECK(lin.system.D.rows() == 0);
  CHECK(lin.system.D.cols() == 1);
}

// ---- solve_nonlinear -----------------------------------------------------------------------------

TEST_CASE("solve_nonlinear: circle meets diagonal at (sqrt 2, sqrt 2)", "[newton]") {
  // x² + y² = 4 and x = y: x = y = √2 (closed form), the root in the positive quadrant.
  const auto residual = [](VectorConstRef z, VectorRef r) {
    r(0) = z(0) * z(0) + z(1) * z(1) - 4.0;
    r(1) = z(0) - z(1);
  };
  const NewtonResult result = aero::solve_nonlinear(residual, Vector{{1.0, 0.5}});
  INFO(result.message);
  REQUIRE(result.converged);
  CHECK_THAT(result.z(0), WithinRel(std::numbers::sqrt2, 1e-12));
  CHECK_THAT(result.z(1), WithinRel(std::numbers::sqrt2, 1e-12));
  CHECK(result.residual <= 1e-10);
  CHECK(result.iterations >= 1);
  CHECK(result.iterations <= 10);  // quadratic convergence from a nearby start
  CHECK_THAT(result.message, Contains("converged"));

  SECTION("an iteration budget too small is reported, not thrown") {
    NewtonOptions options;
    options.max_iterations = 1;
    const NewtonResult short_run = aero::solve_nonlinear(residual, Vector{{1.0, 0.5}}, options);
    CHECK_FALSE(short_run.converged);
    CHECK(short_run.iterations == 1);
    CHECK_THAT(short_run.message, Contains("no convergence after 1 iteration"));
    CHECK(short_run.residual > 1e-10);
  }
}

TEST_CASE("solve_nonlinear: a residual whose round-off floor lies above the tolerance converges there", "[newton]") {
  // r = ((1e4·z + 1e7) − (1e7 + 1e4)) + 5e-10: a stiff equation evaluated through terms of 1e7 N,
  // whose round-off (ulp(1e7) = 1.86e-9) puts every value at k·1.86e-9 + 5e-10, so |r| ≥ 5e-10
  // stays above the 1e-10 tolerance — as in a closed loop whose 6283 1/s motor pole multiplies
  // the rounding. There no step decreases |r|, and the Newton step, ≈ 5e-10/1e4 = 5e-14, is
  // round-off: z = 1 to within |r|/1e4 is the answer, not a failure.
  const auto stiff = [](VectorConstRef z, VectorRef r) { r(0) = ((1e4 * z(0) + 1e7) - (1e7 + 1e4)) + 5e-10; };
  const NewtonResult result = aero::solve_nonlinear(stiff, Vector{{1.5}});
  INFO(result.message);
  CHECK(result.converged);
  CHECK_THAT(result.message, Contains("round-off floor"));
  CHECK(result.residual > 1e-10);
  CHECK_THAT(result.z(0), WithinAbs(1.0, 1e-12));
  // The same floor on an equation of unit stiffness: the step there (5e-10) is no round-off of z.
  const auto soft = [](VectorConstRef z, VectorRef r) { r(0) = ((z(0) + 1e7) - (1e7 + 1.0)) + 5e-10; };
  const NewtonResult failed = aero::solve_nonlinear(soft, Vector{{1.5}});
  CHECK_FALSE(failed.converged);
  CHECK_THAT(failed.message, Contains("line search failed"));
}

TEST_CASE("solve_nonlinear reports unsolvable and singular problems without throwing", "[newton]") {
  SECTION("rank-deficient linear system: x + y = 1 written twice") {
    const auto residual = [](VectorConstRef z, VectorRef r) {
      r(0) = z(0) + z(1) - 1.0;
      r(1) = 2.0 * z(0) + 2.0 * z(1) - 2.0;
    };
    const NewtonResult result = aero::solve_nonlinear(residual, Vector::Zero(2));
    CHECK_FALSE(result.converged);
    CHECK_THAT(result.message, Contains("singular Jacobian at iteration 0"));
    CHECK(result.residual == 2.0);  // ‖(−1, −2)‖∞ at the start, unchanged
  }
  SECTION("x^2 + 1 = 0 has no real root") {
    // Newton from x = 1 lands on x = 0, the minimum of |r| = 1, where r' = 0.
    const auto residual = [](VectorConstRef z, VectorRef r) { r(0) = z(0) * z(0) + 1.0; };
    const NewtonResult result = aero::solve_nonlinear(residual, Vector{{1.0}});
    CHECK_FALSE(result.converged);
    CHECK_THAT(result.message, Contains("singular Jacobian") || Contains("line search failed"));
    CHECK_THAT(result.residual, WithinAbs(1.0, 1e-12));
  }
  SECTION("x^2 + y^2 = -1, x = y has no real root") {
    const auto residual = [](VectorConstRef z, VectorRef r) {
      r(0) = z(0) * z(0) + z(1) * z(1) + 1.0;
      r(1) = z(0) - z(1);
    };
    const NewtonResult result = aero::solve_nonlinear(residual, Vector{{2.0, 1.0}});
    CHECK_FALSE(result.converged);
    CHECK_FALSE(result.message.empty());
    CHECK(result.residual >= 1.0);  // r(0) ≥ 1 everywhere
  }
  SECTION("a residual that is NaN at the start") {
    const auto residual = [](VectorConstRef z, VectorRef r) { r(0) = std::log(z(0)); };
    const NewtonResult result = aero::solve_nonlinear(residual, Vector{{-1.0}});
    CHECK_FALSE(result.converged);
    CHECK_THAT(result.message, Contains("not finite"));
  }
  SECTION("a non-finite starting point is an argument error") {
    const auto residual = [](VectorConstRef z, VectorRef r) { r = z; };
    CHECK_THROWS_AS((void)aero::solve_nonlinear(residual, Vector{{std::numeric_limits<double>::quiet_NaN()}}),
                    std::invalid_argument);
  }
}

TEST_CASE("solve_nonlinear converges on hard classic problems", "[newton]") {
  SECTION("Rosenbrock: 10(y - x^2) = 0, 1 - x = 0 from (-1.2, 1)") {
    // Moré, Garbow & Hillstrom (1981), problem 1: root (1, 1).
    const auto residual = [](VectorConstRef z, VectorRef r) {
      r(0) = 10.0 * (z(1) - z(0) * z(0));
      r(1) = 1.0 - z(0);
    };
    const NewtonResult result = aero::solve_nonlinear(residual, Vector{{-1.2, 1.0}});
    INFO(result.message);
    REQUIRE(result.converged);
    CHECK_THAT(result.z(0), WithinRel(1.0, 1e-10));
    CHECK_THAT(result.z(1), WithinRel(1.0, 1e-10));
  }
  SECTION("Powell badly scaled: 1e4 x y = 1, exp(-x) + exp(-y) = 1.0001 from (0, 1)") {
    // Moré, Garbow & Hillstrom (1981), problem 3: root (1.098…e-5, 9.106…).
    const auto residual = [](VectorConstRef z, VectorRef r) {
      r(0) = 1e4 * z(0) * z(1) - 1.0;
      r(1) = std::exp(-z(0)) + std::exp(-z(1)) - 1.0001;
    };
    // The backtracking on the unscaled ‖r‖₂ (dominated by the 1e4-scaled first equation) forces
    // short steps along the curve x·y = 1e-4: Newton needs about 53 iterations, past the default 50.
    NewtonOptions options;
    options.max_iterations = 100;
    const NewtonResult result = aero::solve_nonlinear(residual, Vector{{0.0, 1.0}}, options);
    INFO(result.message);
    REQUIRE(result.converged);
    CHECK_THAT(result.z(0), WithinRel(1.098159e-5, 1e-6));
    CHECK_THAT(result.z(1), WithinRel(9.106146, 1e-6));
    CHECK(result.residual <= 1e-10);
  }
}

// ---- trim ----------------------------------------------------------------------------------------

TEST_CASE("trim holds the pendulum at 0.3 rad with u = m g l sin 0.3", "[trim]") {
  // Static balance of the pendulum: θ' = 0 and u/(m l²) = (g/l) sin θ, so u = m g l sin θ.
  const double theta = 0.3;
  const ControlSystem system = pendulum();
  aero::TrimSpec spec;
  spec.x_guess = Vector{{theta, 0.2}};
  spec.u_guess = Vector{{0.0}};
  spec.state_fixed = {true, false};
  spec.input_fixed = {false};
  const aero::TrimResult result = aero::trim(system, spec);
  INFO(result.message);
  REQUIRE(result.converged);
  CHECK(result.x(0) == theta);  // held exactly
  CHECK_THAT(result.x(1), WithinAbs(0.0, 1e-12));
  CHECK_THAT(result.u(0), WithinRel(kPendulumMass * kGravity * kLength * std::sin(theta), 1e-10));
  CHECK(result.residual <= 1e-10);
  CHECK(result.iterations >= 1);

  // Linearised at the trim point it is an equilibrium, with A(1,0) = −(g/l) cos θ.
  const Linearization lin = aero::linearize(system, result.x, result.u);
  CHECK(lin.equilibrium_residual <= 1e-10);
  CHECK_THAT(lin.system.A(1, 0), WithinRel(-(kGravity / kLength) * std::cos(theta), kDifferenceTolerance));
}

TEST_CASE("trim rejects the wrong number of free variables and mismatched sizes", "[trim]") {
  const ControlSystem system = pendulum();
  aero::TrimSpec spec;
  spec.x_guess = Vector{{0.3, 0.0}};
  spec.u_guess = Vector{{0.0}};
  spec.state_fixed = {false, false};
  spec.input_fixed = {false};
  CHECK_THROWS_WITH((void)aero::trim(system, spec), Contains("3 entries are free") && Contains("exactly 2 must be free"));
  spec.state_fixed = {true, true};
  spec.input_fixed = {true};
  CHECK_THROWS_WITH((void)aero::trim(system, spec), Contains("0 entries are free"));
  spec.state_fixed = {true};
  CHECK_THROWS_WITH((void)aero::trim(system, spec), Contains("state_fixed has 1 entries"));
  spec.state_fixed = {true, false};
  spec.input_fixed = {false};
  spec.u_guess = Vector::Zero(2);
  CHECK_THROWS_WITH((void)aero::trim(system, spec), Contains("u_guess has 2 entries"));
  spec.u_guess = Vector{{std::numeric_limits<double>::quiet_NaN()}};
  CHECK_THROWS_AS((void)aero::trim(system, spec), std::invalid_argument);
}
