// The open-loop scenario end to end: the nonlinear response checked against an independent
// integrator (Boost.Odeint's Runge–Kutta–Fehlberg 7(8)), the linear one against the exact
// matrix-exponential solution, and the linear/nonlinear gap shrinking quadratically with the step.
// GCC 12 at -O3 reports -Wmaybe-uninitialized inside Boost.Odeint's stepper copy constructors
// (members that are resized before use); a false positive in a system header, inlined here.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "aero/app/scenario.hpp"
#include "aero/models/seed_plant.hpp"

#include <boost/numeric/odeint.hpp>
#include <catch2/catch.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include <array>
#include <cmath>

using namespace aero;
using namespace aero::app;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

Config scenario(double torque_step, double t_end = 1.0, double dt = 1e-3) {
  Config c;
  c.controller.type = aero::ControllerType::kNone;
  c.scenario.torque_step_N_m = torque_step;
  c.scenario.t_end_s = t_end;
  c.scenario.output_step_s = dt;
  c.solver.rtol = 1e-10;
  c.solver.atol = 1e-12;
  return c;
}

}  // namespace

TEST_CASE("output grid is exact multiples of the step and ends at t_end", "[open-loop]") {
  const auto t = output_grid(3.0, 1e-3);
  REQUIRE(t.size() == 3001);
  CHECK(t.front() == 0.0);
  CHECK(t[1234] == 1234 * 1e-3);
  CHECK(t.back() == 3.0);
  const auto u = output_grid(1.0, 0.3);  // 0, 0.3, 0.6, 0.9, then t_end
  REQUIRE(u.size() == 5);
  CHECK(u.back() == 1.0);
}

TEST_CASE("nonlinear open-loop response agrees with an independent integrator", "[open-loop]") {
  const Config c = scenario(5.0, 1.0, 1e-3);
  const ScenarioResult r = run_scenario(c, PlantSelection::kNonlinear);
  REQUIRE(r.run("nonlinear"));
  const auto& traction = r.run("nonlinear")->signal("traction");

  // Second method: Boost.Odeint RKF78 with dense error control on the same right-hand side,
  // observed at the same times.
  using State = std::array<double, 4>;
  const models::SeedPlantParameters p = c.plant.base;  // the seed equations, independent of the vehicle plant
  const double torque = r.setup.trim.torque_N_m + c.scenario.torque_step_N_m;
  auto rhs = [&](const State& x, State& dxdt, double) {
    VectorN<4> xs(x[0], x[1], x[2], x[3]), f;
    models::seed_rhs<double>(p, xs, torque, f);
    for (int i = 0; i < 4; ++i) dxdt[i] = f[i];
  };
  const auto& x_trim = r.setup.trim.x;
  State x{x_trim[0], x_trim[1], x_trim[2], x_trim[3]};
  namespace odeint = boost::numeric::odeint;
  auto stepper = odeint::make_controlled(1e-12, 1e-12, odeint::runge_kutta_fehlberg78<State>());
  double max_error = 0.0;
  double max_traction = 0.0;
  for (std::size_t k = 1; k < r.t_s.size(); ++k) {
    odeint::integrate_adaptive(stepper, rhs, x, r.t_s[k - 1], r.t_s[k], 1e-4);
    VectorN<4> y;
    models::seed_outputs<double>(p, VectorN<4>(x[0], x[1], x[2], x[3]), y);
    max_error = std::max(max_error, std::abs(y[models::seed::kTractionDelta] - traction[k]));
    max_traction = std::max(max_traction, std::abs(y[models::seed::kTractionDelta]));
  }
  // Both integrators run at 1e-10…1e-12 tolerances; agreement to 1e-6 of the response scale
  // leaves room for the global error growth of two different methods over 50 flap periods.
  CHECK(max_traction > 10.0);
  CHECK(max_error < 1e-6 * max_traction);
}

TEST_CASE("linearised open-loop response equals the matrix-exponential solution", "[open-loop]") {
  const Config c = scenario(2.0, 2.0, 1e-2);
  const ScenarioResult r = run_scenario(c, PlantSelection::kLinear);
  REQUIRE(r.run("linear"));
  const auto& traction = r.run("linear")->signal("traction");
  const StateSpace& ss = r.setup.linearization.system;
  // x̃(t) = ∫₀ᵗ e^{Aσ} dσ B·u for a constant u: top-right block of exp([[A, B], [0, 0]]·t).
  Matrix M = Matrix::Zero(5, 5);
  M.topLeftCorner(4, 4) = ss.A;
  M.topRightCorner(4, 1) = ss.B.col(0);  // the torque input (the others are speed and road)
  double max_error = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < r.t_s.size(); k += 10) {
    const Matrix E = (M * r.t_s[k]).exp();
    const Vector x = E.topRightCorner(4, 1) * c.scenario.torque_step_N_m;
    const double y = (ss.C.row(models::seed::kTractionDelta) * x)(0);
    max_error = std::max(max_error, std::abs(y - traction[k]));
    scale = std::max(scale, std::abs(y));
  }
  CHECK(scale > 10.0);
  CHECK(max_error < 1e-7 * scale);  // CVODE at rtol 1e-10 over ~16 periods of the 7.9 Hz mode
}

TEST_CASE("small steps: nonlinear response converges to the linear one quadratically", "[open-loop]") {
  // The linearisation error of a smooth plant is O(|τ̃|²): halving the step must divide the
  // linear/nonlinear gap by ≈ 4 (exactly 4 in the limit).
  std::vector<double> gaps;
  for (double step : {0.4, 0.2, 0.1, 0.05}) {
    const ScenarioResult r = run_scenario(scenario(step, 1.0, 2e-3), PlantSelection::kBoth);
    REQUIRE(r.traction_deviation);
    gaps.push_back(r.traction_deviation->max_abs);
  }
  for (std::size_t i = 1; i < gaps.size(); ++i) {
    INFO("gap " << gaps[i - 1] << " -> " << gaps[i]);
    CHECK_THAT(gaps[i - 1] / gaps[i], WithinAbs(4.0, 0.25));
  }
}

TEST_CASE("the same input gives bit-identical results", "[open-loop]") {
  const Config c = scenario(1.0, 0.5, 1e-3);
  const ScenarioResult a = run_scenario(c, PlantSelection::kBoth);
  const ScenarioResult b = run_scenario(c, PlantSelection::kBoth);
  REQUIRE(a.runs.size() == 2);
  for (std::size_t i = 0; i < a.runs.size(); ++i) CHECK(a.runs[i].values == b.runs[i].values);
}

TEST_CASE("a solver that runs out of steps reports t, h and the flag", "[open-loop]") {
  Config c = scenario(1.0, 3.0, 1.0);
  c.solver.max_steps = 3;
  CHECK_THROWS_WITH(run_scenario(c, PlantSelection::kNonlinear),
                    Catch::Contains("t =") && Catch::Contains("h =") && Catch::Contains("CV_TOO_MUCH_WORK"));
}

TEST_CASE("an open-loop command beyond the motor's torque limit is refused, not applied", "[open-loop][issue-14]") {
  // configs/high-fidelity.toml states |tau| <= 75 N*m; its trim needs tau0 = 6.8035 N*m (activeaero trim), so a step of
  // 70 N*m would command 76.80 N*m. Before the fix the step was applied in full with no warning.
  Config c = load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml",
                         {"controller.type=\"none\"", "scenario.torque_step_N_m=70"});
  REQUIRE(c.actuator.torque_limit_N_m == 75.0);
  try {
    (void)make_setup(c);
    FAIL("a command above the torque limit was accepted");
  } catch (const ConfigError& e) {
    const std::string message = e.what();
    CHECK(message.find("scenario.torque_step_N_m = 70") != std::string::npos);
    CHECK(message.find("actuator.torque_limit_N_m = 75") != std::string::npos);
  }
  // A step that keeps tau0 + step within the limit runs, and the torque it reports stays within it.
  c.scenario.torque_step_N_m = 60.0;
  c.scenario.t_end_s = 0.2;
  const ScenarioResult r = run_scenario(c, PlantSelection::kBoth);
  for (const PlantRun& run : r.runs) {
    for (double tau : run.signal("torque")) CHECK(std::abs(tau) <= c.actuator.torque_limit_N_m);
  }
}

TEST_CASE("the linear plant reports absolute speed and road, like the nonlinear one", "[open-loop]") {
  // The linear plant runs in deviations from the trim inputs; its speed signal used to be the
  // deviation (0 m/s at the start of a 40 m/s run). Both plants see the same speed profile v(t).
  Config c = load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml",
                         {"controller.type=\"none\"", "scenario.t_end_s=1.5"});
  const ScenarioResult r = run_scenario(c, PlantSelection::kBoth);
  const auto& v_nl = r.run("nonlinear")->signal("speed");
  const auto& v_li = r.run("linear")->signal("speed");
  const auto& road_nl = r.run("nonlinear")->signal("road_height");
  const auto& road_li = r.run("linear")->signal("road_height");
  REQUIRE(v_nl.size() == v_li.size());
  for (std::size_t k = 0; k < v_nl.size(); ++k) {
    // v(t) of the braking profile in closed form (docs/high_fidelity.md).
    CHECK_THAT(v_li[k], WithinAbs(models::speed_at(c.plant, r.t_s[k]), 1e-12));
    CHECK(v_li[k] == v_nl[k]);
    CHECK(road_li[k] == road_nl[k]);
  }
  CHECK(v_li.front() == c.plant.base.speed_m_per_s);
}

TEST_CASE("the flap-angle monitor fires at the first sample past the stop the contact event locates", "[open-loop][range-monitor]") {
  // A 5 N·m step drives the seed's flap past 90°. The monitor (hard stops off) reports the first
  // output sample beyond π/2; the same run with the stops on locates the contact by root finding
  // (an independent method): it must lie in the output interval that ends at that sample.
  Config free = scenario(5.0, 0.5);
  const ScenarioResult r = run_scenario(free, PlantSelection::kNonlinear);
  const RunSummary& s = r.summaries.front();
  REQUIRE(s.diverged);
  REQUIRE(s.warnings.size() == 1);
  const RangeWarning& w = s.warnings.front();
  CHECK(w.stem == "alpha");
  CHECK(w.condition == "above");
  CHECK(w.limit == free.actuator.angle_max_rad);

  Config stopped = free;
  stopped.actuator.hard_stops = true;
  const ScenarioResult c = run_scenario(stopped, PlantSelection::kNonlinear);
  REQUIRE_FALSE(c.runs.front().integration.events.empty());
  const double contact = c.runs.front().integration.events.front().t;
  CHECK(contact > w.first_time_s - free.scenario.output_step_s);
  CHECK(contact <= w.first_time_s);
  CHECK(c.summaries.front().warnings.empty());  // with the stops on the flap stays in its travel

  // --strict stops the run at that very sample.
  free.scenario.strict = true;
  try {
    (void)run_scenario(free, PlantSelection::kNonlinear);
    FAIL("a strict run past the flap's travel must throw");
  } catch (const RangeViolationError& e) {
    CHECK(e.warning().first_time_s == w.first_time_s);
    CHECK(e.warning().value == w.value);
  }
}

TEST_CASE("the default closed loop and the high-fidelity car stay in the model's range", "[open-loop][range-monitor]") {
  for (const std::string file : {"", "/configs/high-fidelity.toml"}) {
    const Config config = file.empty() ? Config{} : load_config(std::string(AERO_SOURCE_DIR) + file, {});
    const ScenarioResult r = run_scenario(config, PlantSelection::kBoth);
    for (const RunSummary& s : r.summaries) {
      CHECK(s.warnings.empty());
      CHECK_FALSE(s.diverged);
    }
  }
}
