// What only the SUNDIALS CVODE back ends promise, beyond the contract every back end shares
// (test_conformance.cpp, which runs for cvode-bdf and cvode-adams too) and the registry
// (test_registry.cpp): for `cvode-bdf`, relative accuracy on exponential decay and the damped
// oscillator with and without the analytic Jacobian, the accounting of difference-quotient
// Jacobians, the saving of loose per-state tolerances, a stiff linear system at 1e6 and Robertson's
// chemical kinetics (published reference values), CVODE's own failure flags (CV_TOO_MUCH_WORK,
// RHSFUNC for NaN from the first call), recovery from a transient NaN; for `cvode-adams`, what its
// high order buys on a non-stiff problem and what its stability costs on a stiff one; CVODE's
// events (root precision, statistics across CVodeReInit restarts). The closed forms are in
// tests/support/closed_form.hpp.
#include "aero/solvers/registry.hpp"
#include "support/closed_form.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using aero::IntegrationStatus;
using aero::IntegratorOptions;
using aero::IntegratorResult;
using aero::Matrix;
using aero::MatrixRef;
using aero::OdeProblem;
using aero::Vector;
using aero::VectorConstRef;
using aero::VectorRef;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using aero::test::decay;
using aero::test::general_form;
using aero::test::kLambda;
using aero::test::kOmega;
using aero::test::linspace;
using aero::test::max_error;
using aero::test::oscillator;
using aero::test::vec;

constexpr double kZeta = 0.1;  // ζ of the damped oscillator [-]

/// x' = −λx as a general problem (no LinearStructure), with or without its analytic Jacobian.
OdeProblem decay_problem(bool with_jacobian) { return general_form(decay(), with_jacobian); }
/// The damped oscillator (ζ = 0.1) likewise.
OdeProblem oscillator_problem(bool with_jacobian) { return general_form(oscillator(kZeta), with_jacobian); }
Vector oscillator_exact(double t) { return aero::test::oscillator_exact(kZeta, t); }
Vector oscillator_x0() { return oscillator_exact(0.0); }

// ---- Stiff linear system x' = A x with eigenvalues −1 and −1e6 (support/closed_form.hpp). -------
constexpr double kFastEigenvalue = -1.0e6;

const auto cvode = aero::solvers::make_integrator("cvode-bdf");
const auto adams = aero::solvers::make_integrator("cvode-adams");

}  // namespace

TEST_CASE("cvode-bdf: exponential decay matches exp(-lambda t) at every output time", "[cvode]") {
  const bool with_jacobian = GENERATE(true, false);
  CAPTURE(with_jacobian);
  IntegratorOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-14;
  options.output_times = linspace(0.0, 5.0, 21);
  Vector x0(1);
  x0 << 3.0;
  const IntegratorResult r = cvode->integrate(decay_problem(with_jacobian), 0.0, x0, options);
  REQUIRE(r.ok());
  REQUIRE(r.solver == "cvode-bdf");
  REQUIRE(r.t.size() == options.output_times.size());
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    CAPTURE(r.t[i]);
    CHECK(r.t[i] == options.output_times[i]);
    // CVODE bounds the local error by rtol·|x| + atol per step; over the ~450 steps of this
    // contracting system the global error stays within ~100–1000 × rtol: 1e-7 relative (measured
    // 1.4e-8, identical with and without the Jacobian).
    CHECK_THAT(r.x[i][0], WithinRel(3.0 * std::exp(-kLambda * r.t[i]), 1e-7));
  }
}

TEST_CASE("cvode-bdf: damped oscillator matches its closed form", "[cvode]") {
  const bool with_jacobian = GENERATE(true, false);
  CAPTURE(with_jacobian);
  IntegratorOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  options.output_times = linspace(0.0, 5.0, 51);  // five periods
  const IntegratorResult r = cvode->integrate(oscillator_problem(with_jacobian), 0.0, oscillator_x0(), options);
  REQUIRE(r.ok());
  REQUIRE(r.t.size() == options.output_times.size());
  // States are O(1) in x and O(ω) ≈ 6 in v. Global error over five periods at rtol = 1e-10 grows to
  // ~100 × rtol·|v| (measured 1.0e-8 / 1.3e-8 with / without the Jacobian); 1e-7 absolute leaves
  // margin without hiding a wrong method or Jacobian (either would cost several decades).
  CHECK(max_error(r, oscillator_exact) < 1e-7);
}

TEST_CASE("cvode-bdf: analytic Jacobian is used and difference quotients cost extra rhs calls", "[cvode]") {
  IntegratorOptions options;
  options.rtol = 1e-8;
  options.atol = 1e-10;
  options.output_times = linspace(0.0, 5.0, 11);

  SECTION("decay: same steps, so the quotient run's extra f calls show directly") {
    Vector x0(1);
    x0 << 1.0;
    const IntegratorResult analytic = cvode->integrate(decay_problem(true), 0.0, x0, options);
    const IntegratorResult quotient = cvode->integrate(decay_problem(false), 0.0, x0, options);
    REQUIRE(analytic.ok());
    REQUIRE(quotient.ok());
    CHECK(analytic.stats.jacobian_evals > 0);
    CHECK(quotient.stats.jacobian_evals > 0);  // CVODE counts difference-quotient Jacobians too
    CHECK(quotient.stats.rhs_evals > analytic.stats.rhs_evals);
  }
  SECTION("oscillator: every difference-quotient Jacobian costs n = 2 f calls") {
    // (On this oscillatory problem the two runs take different step sequences, so their totals
    // are not comparable; the per-Jacobian accounting is.) CVODE calls f once per Newton
    // iteration plus a few times at start-up; a difference-quotient Jacobian adds n calls.
    const IntegratorResult analytic = cvode->integrate(oscillator_problem(true), 0.0, oscillator_x0(), options);
    const IntegratorResult quotient = cvode->integrate(oscillator_problem(false), 0.0, oscillator_x0(), options);
    REQUIRE(analytic.ok());
    REQUIRE(quotient.ok());
    CHECK(analytic.stats.jacobian_evals > 0);
    CHECK(quotient.stats.jacobian_evals > 0);
    CHECK(quotient.stats.rhs_evals - quotient.stats.nonlinear_iterations >= 2 * quotient.stats.jacobian_evals);
    CHECK(analytic.stats.rhs_evals - analytic.stats.nonlinear_iterations < 2 * analytic.stats.jacobian_evals);
    // Statistics are consistent with what a BDF/Newton run must do.
    for (const IntegratorResult* r : {&analytic, &quotient}) {
      CHECK(r->stats.steps > 0);
      CHECK(r->stats.nonlinear_iterations >= r->stats.steps);  // at least one Newton iteration per step
      CHECK(r->stats.rhs_evals >= r->stats.nonlinear_iterations);
      CHECK(r->stats.linear_setups > 0);
      CHECK(r->stats.last_step_s > 0.0);
      CHECK(r->stats.wall_time_s >= 0.0);
    }
    // Both Jacobians are exact for this linear system (the quotient up to rounding), so both runs
    // meet the same accuracy bound (rtol = 1e-8 over five periods, measured ~4e-7).
    CHECK(max_error(analytic, oscillator_exact) < 1e-5);
    CHECK(max_error(quotient, oscillator_exact) < 1e-5);
  }
}

TEST_CASE("cvode-bdf: loose per-state absolute tolerances cut the step count by more than 3", "[cvode]") {
  // The per-state contract (bounds, the vector used instead of the scalar) is in the conformance
  // suite; this is CVODE's measured saving.
  IntegratorOptions options;
  options.rtol = 1e-12;  // negligible next to atol for O(1) states, so atol decides the step size
  options.atol = 1e-10;  // the scalar default; must be ignored when atol_per_state is given
  options.output_times = linspace(0.0, 5.0, 11);
  IntegratorOptions tight = options;
  tight.atol_per_state = vec({1e-11, kOmega * 1e-11});  // velocity is ω ≈ 6 times larger than position
  IntegratorOptions loose = options;
  loose.atol_per_state = vec({1e-4, 1e-4});
  const IntegratorResult r_tight = cvode->integrate(oscillator(kZeta), 0.0, oscillator_x0(), tight);
  const IntegratorResult r_loose = cvode->integrate(oscillator(kZeta), 0.0, oscillator_x0(), loose);
  REQUIRE(r_tight.ok());
  REQUIRE(r_loose.ok());
  // Far fewer steps (measured 146 vs 1669) prove the vector was used (with the scalar 1e-10 both
  // runs would take the same steps).
  CHECK(r_loose.stats.steps * 3 < r_tight.stats.steps);
}

TEST_CASE("cvode-bdf: stiff linear system (eigenvalues -1 and -1e6) in few steps", "[cvode][stiff]") {
  const OdeProblem p = aero::test::stiff(kFastEigenvalue);
  const Vector x0 = vec({2.0, 0.0});  // c = (1, 1): both modes excited
  IntegratorOptions options;
  options.rtol = 1e-8;
  options.atol = 1e-12;
  options.output_times = {1e-7, 1e-6, 1e-5, 1e-3, 0.1, 1.0, 5.0, 10.0};
  const IntegratorResult r = cvode->integrate(p, 0.0, x0, options);
  REQUIRE(r.ok());
  // An explicit method would need ~|λ_max|·T/2 = 5e6 steps for stability alone; BDF needs a few hundred.
  CHECK(r.stats.steps < 2000);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    CAPTURE(r.t[i]);
    const Vector exact = aero::test::stiff_exact(kFastEigenvalue, r.t[i], x0);
    // rtol = 1e-8 on O(1) states through the fast transient: 1e-6 absolute (measured 1e-8).
    CHECK_THAT(r.x[i][0], WithinAbs(exact[0], 1e-6));
    CHECK_THAT(r.x[i][1], WithinAbs(exact[1], 1e-6));
  }
}

TEST_CASE("cvode-bdf: Robertson chemical kinetics at t = 40", "[cvode][stiff]") {
  // y1' = −0.04 y1 + 1e4 y2 y3, y2' = 0.04 y1 − 1e4 y2 y3 − 3e7 y2², y3' = 3e7 y2², y(0) = (1, 0, 0).
  OdeProblem p;
  p.n_states = 3;
  p.rhs = [](double, VectorConstRef y, VectorRef ydot) {
    ydot[0] = -0.04 * y[0] + 1.0e4 * y[1] * y[2];
    ydot[2] = 3.0e7 * y[1] * y[1];
    ydot[1] = -ydot[0] - ydot[2];
  };
  p.jacobian = [](double, VectorConstRef y, MatrixRef J) {
    J << -0.04, 1.0e4 * y[2], 1.0e4 * y[1],                                //
        0.04, -1.0e4 * y[2] - 6.0e7 * y[1], -1.0e4 * y[1],                 //
        0.0, 6.0e7 * y[1], 0.0;
  };
  Vector y0(3);
  y0 << 1.0, 0.0, 0.0;
  IntegratorOptions options;
  options.rtol = 1e-8;
  options.atol_per_state = Vector(3);
  options.atol_per_state << 1e-12, 1e-16, 1e-10;  // y2 is O(1e-5): its floor must be far below that
  options.output_times = {0.4, 4.0, 40.0};
  const IntegratorResult r = cvode->integrate(p, 0.0, y0, options);
  REQUIRE(r.ok());
  CHECK(r.stats.steps < 2000);
  const Vector& y = r.x.back();
  // Reference: y(40) = (0.7158, 9.185e-6, 0.2842), the 4-significant-digit values published with
  // the SUNDIALS example cvRoberts_dns (examples/cvode/serial/cvRoberts_dns.out, SUNDIALS 6.4:
  // 7.158017e-01 9.185037e-06 2.841892e-01, computed there at rtol = 1e-4, hence only ~4 digits).
  // Tolerance: half a unit in the 4th digit (5e-5, 5e-10) plus the same again for the reference's
  // own error, i.e. 1e-4 and 1e-9. (Measured here: 0.7158271, 9.185535e-6, 0.2841637.)
  CHECK_THAT(y[0], WithinAbs(0.7158, 1e-4));
  CHECK_THAT(y[1], WithinAbs(9.185e-6, 1e-9));
  CHECK_THAT(y[2], WithinAbs(0.2842, 1e-4));
  // Mass conservation y1 + y2 + y3 = 1 holds for the exact solution, and BDF with Newton keeps
  // linear invariants exactly (predictor, f and every Newton correction sum to zero) up to
  // rounding over ~500 steps: 1e-12 (measured 9e-16).
  CHECK_THAT(y.sum(), WithinAbs(1.0, 1e-12));
}

TEST_CASE("cvode-bdf: running out of steps returns CV_TOO_MUCH_WORK as a failure status", "[cvode][failure]") {
  IntegratorOptions options;
  options.max_steps = 5;
  options.output_times = {100.0};
  Vector x0(2);
  x0 << 1.0, 0.0;
  const IntegratorResult r = cvode->integrate(oscillator_problem(true), 0.0, x0, options);
  REQUIRE(r.status == IntegrationStatus::kFailure);
  REQUIRE_FALSE(r.ok());
  CHECK(r.failure.flag == "CV_TOO_MUCH_WORK");
  CHECK(r.failure.t > 0.0);
  CHECK(r.failure.t < 100.0);
  CHECK(r.failure.h > 0.0);
  CHECK_THAT(r.failure.message, Catch::Contains("mxstep"));  // CVODE's own wording, captured
  CHECK(r.t.empty());                                        // no output time was reached
  CHECK(r.stats.steps == 5);                                 // statistics are filled on failure too
  CHECK(r.stats.rhs_evals > 0);
  CHECK_THAT(r.brief_report(), Catch::Contains("FAILED") && Catch::Contains("CV_TOO_MUCH_WORK"));

  CHECK_THROWS_AS(r.require_success(), aero::IntegrationError);
  try {
    (void)r.require_success();
  } catch (const aero::IntegrationError& e) {
    CHECK_THAT(e.what(), Catch::Contains("CV_TOO_MUCH_WORK") && Catch::Contains("t =") &&
                             Catch::Contains("cvode-bdf"));
    CHECK(e.failure().flag == "CV_TOO_MUCH_WORK");
  }
}

TEST_CASE("cvode-bdf: outputs reached before a failure are kept", "[cvode][failure]") {
  IntegratorOptions options;
  options.max_steps = 50;  // enough for a short first interval, not for the long second one
  options.output_times = {0.01, 1000.0};
  const IntegratorResult r = cvode->integrate(oscillator_problem(true), 0.0, oscillator_x0(), options);
  REQUIRE_FALSE(r.ok());
  CHECK(r.failure.flag == "CV_TOO_MUCH_WORK");
  REQUIRE(r.t.size() == 1);
  CHECK(r.t[0] == 0.01);
  // Default rtol = 1e-8 over a 0.01 s interval: 1e-7 absolute.
  CHECK(((r.x[0] - oscillator_exact(0.01)).cwiseAbs().maxCoeff()) < 1e-7);
  CHECK(r.failure.t > 0.01);
}

TEST_CASE("cvode-bdf: a NaN right-hand side ends in a failure status and not a hang", "[cvode][failure]") {
  const double nan_after = GENERATE(-1.0, 0.5);  // NaN from the first call, or from t = 0.5 on
  const bool with_jacobian = GENERATE(true, false);
  CAPTURE(nan_after, with_jacobian);
  OdeProblem p = decay_problem(with_jacobian);
  p.rhs = [nan_after](double t, VectorConstRef x, VectorRef xdot) {
    xdot[0] = t > nan_after ? std::numeric_limits<double>::quiet_NaN() : -kLambda * x[0];
  };
  IntegratorOptions options;
  options.output_times = {0.25, 2.0};
  Vector x0(1);
  x0 << 1.0;
  const IntegratorResult r = cvode->integrate(p, 0.0, x0, options);
  REQUIRE_FALSE(r.ok());
  CAPTURE(r.failure.flag, r.failure.message, r.stats.steps);
  CHECK_THAT(r.failure.flag, Catch::Contains("RHSFUNC"));  // CV_FIRST_RHSFUNC_ERR or CV_RHSFUNC_FAIL
  CHECK_THAT(r.failure.message, Catch::Contains("non-finite"));
  // Not a hang, and not the whole default step budget (500 000) spent creeping towards t = 0.5.
  CHECK(r.stats.steps < 10'000);
  if (nan_after > 0.0) {
    REQUIRE(r.t.size() == 1);  // 0.25 was reached before the NaNs began
    CHECK(r.t[0] == 0.25);
    CHECK_THAT(r.failure.t, WithinAbs(0.5, 1e-9));  // it stops where f stops being finite
  } else {
    CHECK(r.t.empty());
    CHECK(r.failure.t == 0.0);
  }
}

TEST_CASE("cvode-bdf: a transient NaN from an overshooting trial step is recovered from", "[cvode]") {
  // x' = −√x, x(0) = 1 ⇒ x(t) = (1 − t/2)², which reaches 0 at t = 2. √x is NaN for x < 0, and
  // near t = 2 CVODE's trial iterates do overshoot below 0; rejecting those as recoverable lets it
  // retry with smaller steps and land on the exact answer.
  int nan_evaluations = 0;
  OdeProblem p;
  p.n_states = 1;
  p.rhs = [&nan_evaluations](double, VectorConstRef x, VectorRef xdot) {
    xdot[0] = -std::sqrt(x[0]);
    if (std::isnan(xdot[0])) ++nan_evaluations;
  };
  IntegratorOptions options;
  options.rtol = 1e-8;
  options.atol = 1e-12;
  options.output_times = linspace(0.0, 2.0, 21);
  Vector x0(1);
  x0 << 1.0;
  const IntegratorResult r = cvode->integrate(p, 0.0, x0, options);
  REQUIRE(r.ok());
  CHECK(nan_evaluations > 0);  // the recovery path really ran (the run is deterministic)
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    CAPTURE(r.t[i]);
    const double exact = (1.0 - r.t[i] / 2.0) * (1.0 - r.t[i] / 2.0);
    // rtol = 1e-8 with atol = 1e-12: 1e-6 relative plus 1e-9 absolute, the latter for the last
    // points where x → 0 and atol governs (measured: 6e-13 at t = 2).
    CHECK_THAT(r.x[i][0], WithinRel(exact, 1e-6) || WithinAbs(exact, 1e-9));
  }
}

TEST_CASE("cvode-adams: high order pays on a non-stiff oscillator, stability limits it on a stiff system",
          "[cvode][adams]") {
  SECTION("non-stiff: same accuracy as BDF in far fewer steps") {
    IntegratorOptions options;
    options.rtol = 1e-10;
    options.atol = 1e-12;
    options.output_times = linspace(0.0, 5.0, 51);
    const IntegratorResult a = adams->integrate(oscillator_problem(true), 0.0, oscillator_x0(), options);
    const IntegratorResult b = cvode->integrate(oscillator_problem(true), 0.0, oscillator_x0(), options);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    CAPTURE(a.stats.steps, b.stats.steps);
    // Adams–Moulton runs at orders up to 12 where BDF stops at 5 (measured 377 vs 1658 steps).
    CHECK(a.stats.steps * 2 < b.stats.steps);
    // Same bound as the BDF test above: ~100 × rtol·|v| over five periods (measured 2.5e-9).
    CHECK(max_error(a, oscillator_exact) < 1e-7);
  }
  SECTION("stiff: the fast eigenvalue pushes it down to its A-stable low orders, at a multiple of BDF's cost") {
    // Eigenvalues −1 and −1e6 over 1 s: BDF steps at the slow scale after the 1e-6 s transient.
    // Adams–Moulton is A-stable only at orders 1 and 2 (backward Euler, trapezoidal rule); with
    // Newton iteration CVODE survives by staying at those orders, so its high order is lost and it
    // needs several times BDF's steps (measured 1186 vs 134) — why cvode-adams is not "stiff".
    IntegratorOptions options;
    options.rtol = 1e-6;
    options.atol = 1e-10;
    options.output_times = {1.0};
    const OdeProblem p = aero::test::stiff(kFastEigenvalue);
    const Vector x0 = vec({1.0, 0.0});
    const IntegratorResult b = cvode->integrate(p, 0.0, x0, options);
    options.max_steps = 50 * b.stats.steps;  // a budget fifty times what BDF needs
    const IntegratorResult a = adams->integrate(p, 0.0, x0, options);
    REQUIRE(b.ok());
    CAPTURE(a.stats.steps, b.stats.steps, a.failure.flag);
    CHECK((!a.ok() || a.stats.steps > 4 * b.stats.steps));
  }
}

TEST_CASE("cvode: roots are located to CVODE's 100·eps·(|t| + |h|), far inside the default tolerance",
          "[cvode][events]") {
  OdeProblem p;
  p.n_states = 1;
  p.rhs = [](double, VectorConstRef, VectorRef xdot) { xdot[0] = 1.0; };
  p.events.push_back(aero::Event{"third", [](double, VectorConstRef x) { return x[0] - 1.0 / 3.0; }, 0, {}});
  IntegratorOptions options;
  options.output_times = {2.0};
  Vector x0(1);
  x0 << 0.0;
  for (const aero::Integrator* integrator : std::initializer_list<const aero::Integrator*>{cvode.get(), adams.get()}) {
    CAPTURE(integrator->name());
    const IntegratorResult r = integrator->integrate(p, 0.0, x0, options);
    REQUIRE(r.ok());
    REQUIRE(r.events.size() == 1);
    // x = t exactly (every BDF and Adams order integrates a linear solution exactly), so the root error is
    // CVODE's root tolerance alone: 100·ε·(|t| + |h|) ≤ 100·2.2e-16·(1/3 + 2) ≈ 5e-14.
    CHECK(std::abs(r.events[0].t - 1.0 / 3.0) <= 5.2e-14);
    CHECK(r.events[0].direction == +1);
  }
}

TEST_CASE("cvode: statistics add up over the restarts at events, and restarts do not move the answer",
          "[cvode][events]") {
  IntegratorOptions options;
  options.rtol = 1e-8;
  options.atol = 1e-10;
  options.output_times = linspace(0.0, 5.0, 51);
  OdeProblem with_events = oscillator_problem(true);
  // Zero crossings of x without an action: CVODE still stops and restarts (CVodeReInit) at each.
  with_events.events.push_back(aero::Event{"x_zero", [](double, VectorConstRef x) { return x[0]; }, 0, {}});
  const IntegratorResult plain = cvode->integrate(oscillator_problem(true), 0.0, oscillator_x0(), options);
  const IntegratorResult evented = cvode->integrate(with_events, 0.0, oscillator_x0(), options);
  REQUIRE(plain.ok());
  REQUIRE(evented.ok());
  CHECK(evented.stats.events == 10);  // two zeros per period, five periods
  CHECK(evented.events.size() == 10);
  CAPTURE(plain.stats.steps, evented.stats.steps);
  // Each restart begins again at order 1 with a small step, so the restarted run takes more steps
  // in total; counters of only the last segment (after the last zero, ≈ 0.2 s of 5 s) would be
  // a small fraction of the plain run's.
  CHECK(evented.stats.steps > plain.stats.steps);
  CHECK(evented.stats.rhs_evals > plain.stats.rhs_evals);
  CHECK(evented.stats.jacobian_evals >= 10);
  // Both runs meet the same rtol-based bound (rtol = 1e-8 over five periods, measured ~4e-7).
  CHECK(max_error(evented, oscillator_exact) < 1e-5);
}

namespace {
/// x' = x², x(0) = 1: x = 1/(1 − t) blows up at t = 1 (closed form), so no back end can reach t = 2;
/// near t = 1 the steps shrink without bound.
OdeProblem blow_up_problem() {
  OdeProblem p;
  p.n_states = 1;
  p.rhs = [](double, VectorConstRef x, VectorRef xdot) { xdot[0] = x[0] * x[0]; };
  p.jacobian = [](double, VectorConstRef x, MatrixRef J) { J(0, 0) = 2.0 * x[0]; };
  return p;
}
}  // namespace

TEST_CASE("run bounds: the whole-run step budget and the step floor end a run that cannot progress",
          "[cvode][odeint][bounds]") {
  const OdeProblem p = blow_up_problem();
  const Vector x0 = Vector::Constant(1, 1.0);
  for (const char* name : {"cvode-bdf", "cvode-adams", "odeint-dopri5", "odeint-rosenbrock4"}) {
    CAPTURE(name);
    const auto solver = aero::solvers::make_integrator(name);
    IntegratorOptions options;
    options.output_times = {0.5, 2.0};
    // The budget counts across output intervals: 200 steps in all, though each interval may take 500 000.
    options.max_total_steps = 200;
    const IntegratorResult budget = solver->integrate(p, 0.0, x0, options);
    REQUIRE(!budget.ok());
    CHECK(budget.failure.flag == "STEP_BUDGET");
    CHECK_THAT(budget.failure.message, Catch::Matchers::Contains("max_total_steps = 200"));
    CHECK(budget.stats.steps <= 200);
    CHECK(budget.failure.t < 1.0);
    // The step floor: h_min = 1e-6 s is reached well before t = 1 − 1e-3.
    IntegratorOptions floor_options;
    floor_options.output_times = {0.5, 2.0};
    floor_options.min_step = 1e-6;
    const IntegratorResult floor = solver->integrate(p, 0.0, x0, floor_options);
    REQUIRE(!floor.ok());
    CHECK(floor.failure.flag != "STEP_BUDGET");
    CHECK(floor.failure.flag != "CV_TOO_MUCH_WORK");
    CHECK(floor.failure.t < 1.0);
    CHECK(floor.stats.steps < 100'000);
  }
  // CVODE reports the state where it stopped.
  IntegratorOptions options;
  options.output_times = {0.5, 2.0};
  options.max_total_steps = 200;
  const IntegratorResult r = cvode->integrate(p, 0.0, x0, options);
  REQUIRE(r.failure.x.size() == 1);
  CHECK(r.failure.x[0] > 1.0);  // x grows monotonically from 1
}
