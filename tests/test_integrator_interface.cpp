// Tests of the Integrator interface itself (aero::core only): the input validation that the public
// integrate() performs before any back end runs, the result helpers (brief_report,
// require_success) and IntegrationError. A tiny fixed-step forward-Euler back end stands in for a
// real solver; it is exact enough to check against its own closed form, (1 − λh)^k.
#include "aero/core/integrator.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using aero::IntegrationFailure;
using aero::IntegrationStatus;
using aero::IntegratorOptions;
using aero::IntegratorResult;
using aero::OdeProblem;
using aero::Vector;
using aero::VectorConstRef;
using aero::VectorRef;
using Catch::Contains;

/// Forward Euler with fixed step h: x_{k+1} = x_k + h f(t_k, x_k); the last step into each output
/// time is shortened so outputs land exactly. Counts its calls, so tests can see whether the
/// validation stopped a bad request before the back end ran.
class FakeEuler final : public aero::Integrator {
 public:
  /// `solves_nonlinear` = false makes it a stand-in for an LTI-only back end.
  explicit FakeEuler(double h, bool solves_nonlinear = true)
      : Integrator("fake-euler", {.order = 1, .solves_nonlinear = solves_nonlinear}), h_(h) {}
  [[nodiscard]] std::string description() const override { return "test double: fixed-step forward Euler"; }
  [[nodiscard]] int calls() const { return calls_; }

 private:
  IntegratorResult do_integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                const IntegratorOptions& options) const override {
    ++calls_;
    IntegratorResult r;
    Vector x = x0;
    Vector xdot(x.size());
    double t = t0;
    for (const double t_out : options.output_times) {
      while (t < t_out) {
        const double h = std::min(h_, t_out - t);
        problem.rhs(t, x, xdot);
        ++r.stats.rhs_evals;
        x += h * xdot;
        t = (h == t_out - t) ? t_out : t + h;
        ++r.stats.steps;
        r.stats.last_step_s = h;
      }
      r.t.push_back(t);
      r.x.push_back(x);
    }
    return r;
  }

  double h_;
  mutable int calls_{0};
};

constexpr double kLambda = 1.0;  // [1/s]

OdeProblem decay_problem(int n = 2) {
  OdeProblem p;
  p.n_states = n;
  p.rhs = [](double, VectorConstRef x, VectorRef xdot) { xdot = -kLambda * x; };
  return p;
}

IntegratorOptions good_options() {
  IntegratorOptions o;
  o.output_times = {0.5, 1.0};
  return o;
}

Vector ones(int n = 2) { return Vector::Ones(n); }

}  // namespace

TEST_CASE("integrate() passes valid input to the back end and stamps the result", "[integrator]") {
  const FakeEuler euler(0.125);
  const IntegratorResult r = euler.integrate(decay_problem(), 0.0, ones(), good_options());
  REQUIRE(euler.calls() == 1);
  REQUIRE(r.ok());
  CHECK(r.solver == "fake-euler");  // set by integrate(), not by the back end
  CHECK(r.stats.wall_time_s >= 0.0);
  REQUIRE(r.t.size() == 2);
  CHECK(r.t[0] == 0.5);
  CHECK(r.t[1] == 1.0);
  // Euler on x' = −λx with h = 1/8 (exact in binary): x_k = (1 − λh)^k x0, k = 4 and 8. The
  // arithmetic is exact up to rounding of 8 multiply-adds: 1e-14 relative.
  CHECK_THAT(r.x[0][0], Catch::Matchers::WithinRel(std::pow(1.0 - kLambda * 0.125, 4), 1e-14));
  CHECK_THAT(r.x[1][1], Catch::Matchers::WithinRel(std::pow(1.0 - kLambda * 0.125, 8), 1e-14));
  CHECK(r.stats.steps == 8);
}

TEST_CASE("integrate() rejects bad input with a message naming the option", "[integrator]") {
  const FakeEuler euler(0.1);
  OdeProblem problem = decay_problem();
  IntegratorOptions options = good_options();
  Vector x0 = ones();
  double t0 = 0.0;
  std::string expected;

  SECTION("negative rtol") {
    options.rtol = -1e-6;
    expected = "rtol";
  }
  SECTION("NaN rtol") {
    options.rtol = std::numeric_limits<double>::quiet_NaN();
    expected = "rtol";
  }
  SECTION("NaN atol") {
    options.atol = std::numeric_limits<double>::quiet_NaN();
    expected = "atol";
  }
  SECTION("zero atol") {
    options.atol = 0.0;
    expected = "atol";
  }
  SECTION("x0 of the wrong size") {
    x0 = ones(3);
    expected = "initial state has 3 entries";
  }
  SECTION("NaN in x0") {
    x0[1] = std::numeric_limits<double>::quiet_NaN();
    expected = "x0[1]";
  }
  SECTION("infinite t0") {
    t0 = std::numeric_limits<double>::infinity();
    expected = "t0";
  }
  SECTION("no output times") {
    options.output_times.clear();
    expected = "output times";
  }
  SECTION("decreasing output times") {
    options.output_times = {0.5, 0.4};
    expected = "output times must increase";
  }
  SECTION("repeated output time") {
    options.output_times = {0.5, 0.5};
    expected = "output times must increase";
  }
  SECTION("first output time before t0") {
    t0 = 1.0;
    options.output_times = {0.5, 2.0};
    expected = "first output time";
  }
  SECTION("non-finite output time") {
    options.output_times = {0.5, std::numeric_limits<double>::infinity()};
    expected = "output time #1";
  }
  SECTION("atol_per_state of the wrong size") {
    options.atol_per_state = Vector::Constant(3, 1e-8);
    expected = "atol_per_state has 3 entries";
  }
  SECTION("non-positive entry in atol_per_state") {
    options.atol_per_state = Vector::Constant(2, 1e-8);
    options.atol_per_state[0] = -1e-8;
    expected = "atol_per_state[0]";
  }
  SECTION("no right-hand side") {
    problem.rhs = nullptr;
    expected = "right-hand side";
  }
  SECTION("no states") {
    problem.n_states = 0;
    expected = "n_states";
  }
  SECTION("negative initial_step") {
    options.initial_step = -0.1;
    expected = "initial_step";
  }
  SECTION("zero max_step") {
    options.max_step = 0.0;
    expected = "max_step";
  }
  SECTION("NaN max_step") {
    options.max_step = std::numeric_limits<double>::quiet_NaN();
    expected = "max_step";
  }
  SECTION("zero max_steps") {
    options.max_steps = 0;
    expected = "max_steps";
  }

  CAPTURE(expected);
  CHECK_THROWS_AS(euler.integrate(problem, t0, x0, options), std::invalid_argument);
  CHECK_THROWS_WITH(euler.integrate(problem, t0, x0, options), Contains(expected) && Contains("fake-euler"));
  CHECK(euler.calls() == 0);  // the back end never saw the bad request
}

TEST_CASE("integrate() accepts the edge cases it promises to accept", "[integrator]") {
  const FakeEuler euler(0.1);
  IntegratorOptions options = good_options();
  SECTION("first output time equal to t0") { options.output_times = {0.0, 1.0}; }
  SECTION("only output time equal to t0") { options.output_times = {0.0}; }
  SECTION("infinite max_step (the default)") { options.max_step = std::numeric_limits<double>::infinity(); }
  SECTION("per-state atol of the right size") { options.atol_per_state = Vector::Constant(2, 1e-9); }
  const IntegratorResult r = euler.integrate(decay_problem(), 0.0, ones(), options);
  CHECK(r.ok());
  CHECK(r.t.size() == options.output_times.size());
  CHECK(euler.calls() == 1);
}

TEST_CASE("brief_report() names the solver and the step count and the failure", "[integrator]") {
  IntegratorResult r;
  r.solver = "fake-euler";
  r.stats.steps = 1234;
  r.stats.rhs_evals = 5678;
  const std::string ok_report = r.brief_report();
  CHECK_THAT(ok_report, Contains("fake-euler") && Contains("1234 steps") && Contains("5678 rhs evals") &&
                            Contains("ok"));
  CHECK(ok_report.find('\n') == std::string::npos);  // one line

  r.status = IntegrationStatus::kFailure;
  r.failure = IntegrationFailure{2.5, 1e-3, "FAKE_FLAG", "something went wrong", {}};
  CHECK_THAT(r.brief_report(), Contains("FAILED") && Contains("FAKE_FLAG") && Contains("1234 steps"));
}

TEST_CASE("require_success() throws IntegrationError for a failed run only", "[integrator]") {
  IntegratorResult r;
  r.solver = "fake-euler";
  CHECK_NOTHROW(r.require_success());
  CHECK(&r.require_success() == &r);  // returns *this

  r.status = IntegrationStatus::kFailure;
  r.failure = IntegrationFailure{2.5, 1e-3, "FAKE_FLAG", "something went wrong", {}};
  CHECK_FALSE(r.ok());
  CHECK_THROWS_AS(r.require_success(), aero::IntegrationError);
  CHECK_THROWS_AS(r.require_success(), std::runtime_error);  // catchable as a runtime_error too
  try {
    (void)r.require_success();
    FAIL("require_success() did not throw");
  } catch (const aero::IntegrationError& e) {
    CHECK_THAT(e.what(), Contains("fake-euler") && Contains("t = 2.5") && Contains("FAKE_FLAG") &&
                             Contains("something went wrong"));
    CHECK(e.failure().t == 2.5);
    CHECK(e.failure().h == 1e-3);
    CHECK(e.failure().flag == "FAKE_FLAG");
    CHECK(e.failure().message == "something went wrong");
  }
}

TEST_CASE("integrate() refuses what the capability record excludes, before the back end runs", "[integrator]") {
  SECTION("events, for a back end without them") {
    const FakeEuler euler(0.1);
    OdeProblem problem = decay_problem();
    problem.events.push_back(aero::Event{"crossing", [](double, VectorConstRef x) { return x[0] - 0.5; }, 0, {}});
    const std::string expected =
        "fake-euler does not support events, but the problem has 1 (first: 'crossing'); choose a back end that does "
        "(activeaero solvers)";
    CHECK(aero::unsupported_reason(euler.name(), euler.capabilities(), problem) == expected);
    CHECK_THROWS_MATCHES(euler.integrate(problem, 0.0, ones(), good_options()), std::invalid_argument,
                         Catch::Matchers::Message(expected));
    CHECK(euler.calls() == 0);
  }
  SECTION("a nonlinear problem, for an LTI-only back end; a LinearStructure makes it acceptable") {
    const FakeEuler lti_only(0.1, /*solves_nonlinear=*/false);
    OdeProblem problem = decay_problem();
    const std::string expected = "fake-euler solves only linear time-invariant problems; this problem is nonlinear";
    CHECK(aero::unsupported_reason(lti_only.name(), lti_only.capabilities(), problem) == expected);
    CHECK_THROWS_MATCHES(lti_only.integrate(problem, 0.0, ones(), good_options()), std::invalid_argument,
                         Catch::Matchers::Message(expected));
    CHECK(lti_only.calls() == 0);
    problem.linear = std::make_shared<aero::LinearStructure>();
    CHECK(aero::unsupported_reason(lti_only.name(), lti_only.capabilities(), problem).empty());
    CHECK(lti_only.integrate(problem, 0.0, ones(), good_options()).ok());
    CHECK(lti_only.calls() == 1);
  }
}

TEST_CASE("Trajectory keeps the samples in one block and reads like a vector of states", "[integrator]") {
  aero::Trajectory x;
  x.reserve(3, 2);
  x.push_back(Vector::Constant(2, 1.0));
  const Vector second = (Vector(2) << 2.0, -3.0).finished();
  x.emplace_back(second);
  x.push_back(Vector::Constant(2, 4.5));
  REQUIRE(x.size() == 3);
  CHECK(x.dimension() == 2);
  CHECK(x[1] == second);
  CHECK(x.front() == Vector::Constant(2, 1.0));
  const Vector& last = x.back();  // converts to a Vector, as the std::vector<Vector> it replaces did
  CHECK(last == Vector::Constant(2, 4.5));
  // Column k of the block is sample k, contiguous in the order recorded.
  CHECK(x.matrix().col(1) == second);
  CHECK(x.matrix().data()[2] == 2.0);
  CHECK(x.matrix().data()[3] == -3.0);
  std::vector<double> firsts;
  for (const Vector& sample : x) firsts.push_back(sample[0]);
  CHECK(firsts == std::vector<double>{1.0, 2.0, 4.5});
  x[0][1] = 7.0;  // a writable view
  CHECK(x.to_vectors()[0][1] == 7.0);
  aero::Trajectory copy = x;
  CHECK(copy == x);
  copy[2][0] = 0.0;
  CHECK(copy != x);
  CHECK_THROWS_WITH(x.push_back(Vector::Zero(3)), Contains("a sample of 3 entries after samples of 2"));
}
