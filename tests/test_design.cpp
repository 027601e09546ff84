// Issue 15: the designed controller, scheduling and the specification study, on the high-fidelity
// car (configs/high-fidelity.toml).
#include "aero/app/config.hpp"
#include "aero/app/design.hpp"
#include "aero/app/reports.hpp"
#include "aero/app/scenario.hpp"
#include "aero/app/spec_study.hpp"
#include "aero/core/closed_loop.hpp"

#include <CLI/CLI.hpp>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

using namespace aero::app;

namespace {

const std::string kHighFidelity = std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml";

Config with_fragment(Config c, const std::string& fragment) {
  apply_toml(c, fragment, "controller.toml");
  validate_config(c);
  return c;
}

}  // namespace

TEST_CASE("controller_at interpolates the schedule linearly and holds it beyond the end points", "[design]") {
  aero::ControllerSchedule s;
  s.points = {10.0, 20.0};
  for (const double a : {-1.0, -3.0}) {
    aero::ControllerRealization c;
    c.feedback.A = aero::Matrix::Constant(1, 1, a);
    c.feedback.B = aero::Matrix::Constant(1, 1, 2.0 * a);
    c.feedback.C = aero::Matrix::Constant(1, 1, 1.0);
    c.feedback.D = aero::Matrix::Constant(1, 1, 0.5 * a);
    s.controllers.push_back(c);
  }
  CHECK(aero::controller_at(s, 15.0).feedback.A(0, 0) == Approx(-2.0));
  CHECK(aero::controller_at(s, 12.5).feedback.B(0, 0) == Approx(-3.0));  // 0.75·(−2) + 0.25·(−6)
  CHECK(aero::controller_at(s, 17.5).feedback.D(0, 0) == Approx(-1.25));
  CHECK(aero::controller_at(s, 5.0).feedback.A(0, 0) == -1.0);
  CHECK(aero::controller_at(s, 25.0).feedback.A(0, 0) == -3.0);
}

TEST_CASE("a schedule of one design at every speed runs the loop as that design alone does", "[design]") {
  Config base = load_config(kHighFidelity, {"road.profile=flat", "vehicle.speed_profile=constant",
                                            "scenario.demand_step_N=5", "scenario.t_end_s=1.5"});
  const ControllerDesign d = design_controller(base, DesignTuning{});
  ControllerDesign low = d, high = d;
  low.speed_m_per_s = 30.0;
  high.speed_m_per_s = 50.0;
  const ScenarioResult one = run_scenario(with_fragment(base, controller_toml({d}, "test")), PlantSelection::kNonlinear);
  const ScenarioResult scheduled =
      run_scenario(with_fragment(base, controller_toml({low, high}, "test")), PlantSelection::kNonlinear);
  const auto& y1 = one.runs.front().signal("traction");
  const auto& y2 = scheduled.runs.front().signal("traction");
  REQUIRE(y1.size() == y2.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < y1.size(); ++i) worst = std::max(worst, std::abs(y1[i] - y2[i]));
  CHECK(worst < 1e-6 * 5.0);  // (1 − w)·M + w·M = M to rounding; the integrator's tolerance is 1e-8
}

TEST_CASE("the designed scheduled LQI meets the specification where the seed double notch does not", "[design]") {
  // A representative point: 40 m/s, the 1 N step, flat road.
  const Config base = load_config(kHighFidelity, {});
  Config at = base;
  std::vector<ControllerDesign> designs;
  const aero::Vector scaling = aero::balancing_scaling(traction_plant(base));
  for (const double v : {30.0, 40.0, 50.0}) {
    at.plant.base.speed_m_per_s = v;
    designs.push_back(design_controller(at, DesignTuning{}, scaling));
  }
  const Config designed = with_fragment(base, controller_toml(designs, "test"));
  SpecStudyOptions options;
  options.speeds_m_per_s = {40.0};
  options.fractions = {};
  options.braking_demands_N = {};
  const std::vector<SpecPoint> points = spec_points(designed, options);
  REQUIRE(points.size() == 1);
  const SpecPoint& point = points[0];
  CHECK(point.demand_N == 1.0);
  CHECK(point.capacity_N == Approx(32.23).epsilon(1e-3));  // the README's capacity table
  const Specification spec;
  const SpecOutcome ok = run_spec_point(designed, point, spec);
  INFO(ok.error);
  CHECK(ok.pass());
  CHECK(ok.rise_time_s <= spec.rise_time_max_s);
  CHECK(ok.settling_time_s <= spec.settling_time_max_s);
  CHECK(ok.gain_margin_dB >= spec.gain_margin_min_dB);
  CHECK(ok.phase_margin_deg >= spec.phase_margin_min_deg);
  // The margins judged are the worse of the trim's and the operating point's; a vanishing demand
  // settles at the trim itself, so its two sets agree (the operating point's loop is re-trimmed
  // and re-linearised, the trim's is not: a check of that path).
  CHECK(ok.gain_margin_dB == std::min(ok.gain_margin_trim_dB, ok.gain_margin_op_dB));
  CHECK(ok.operating_alpha_rad > base.plant.base.trim_angle_rad);
  SpecPoint tiny = point;
  tiny.demand_N = 1e-4;
  const SpecOutcome small = run_spec_point(designed, tiny, spec);
  CHECK(small.gain_margin_op_dB == Approx(small.gain_margin_trim_dB).epsilon(1e-4));
  CHECK(small.phase_margin_op_deg == Approx(small.phase_margin_trim_deg).epsilon(1e-4));
  // The seed's double notch on the same car: no integral action, it settles short of the demand
  // (−0.50 %, `study spec` on configs/high-fidelity.toml).
  const SpecOutcome seed = run_spec_point(base, point, spec);
  CHECK_FALSE(seed.pass());
  CHECK(seed.steady_error_pct < spec.steady_error_min_pct);
}

TEST_CASE("an input gain k(r) = 2 at every demand runs the loop as controller.gain doubled does", "[design]") {
  // Second method: the gain table scales the controller's output exactly as K does.
  const Config base = load_config(kHighFidelity, {"road.profile=flat", "vehicle.speed_profile=constant",
                                                  "scenario.demand_step_N=5", "scenario.t_end_s=1.0"});
  const ControllerDesign d = design_controller(base, DesignTuning{});
  const Config designed = with_fragment(base, controller_toml({d}, "test"));
  Config tabled = designed;
  set_value(tabled, "controller.input_gain_demand_N", aero::NumberMatrix{{0.0, 10.0}});
  set_value(tabled, "controller.input_gain", aero::NumberMatrix{{2.0, 2.0}});
  Config doubled = designed;
  doubled.controller.gain = 2.0;
  const ScenarioResult r1 = run_scenario(tabled, PlantSelection::kNonlinear);
  const ScenarioResult r2 = run_scenario(doubled, PlantSelection::kNonlinear);
  const auto& y1 = r1.runs.front().signal("traction");
  const auto& y2 = r2.runs.front().signal("traction");
  REQUIRE(y1.size() == y2.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < y1.size(); ++i) worst = std::max(worst, std::abs(y1[i] - y2[i]));
  CHECK(worst < 1e-6 * 5.0);
}

TEST_CASE("the input gain table: linear between its points, held beyond, and refused when malformed", "[design]") {
  const aero::InputGainTable t{{{{0.0, 10.0, 20.0}, {1.0, 1.5, 3.0}}}, {}};
  CHECK(t.at(-1.0) == 1.0);
  CHECK(t.at(5.0) == Approx(1.25));
  CHECK(t.at(15.0) == Approx(2.25));
  CHECK(t.at(25.0) == 3.0);
  Config c = load_config(kHighFidelity, {});
  set_value(c, "controller.input_gain_demand_N", aero::NumberMatrix{{0.0, 10.0}});
  set_value(c, "controller.input_gain", aero::NumberMatrix{{1.0}});
  CHECK_THROWS_WITH(make_setup(c), Catch::Contains("must have the same shape"));
  set_value(c, "controller.input_gain", aero::NumberMatrix{{1.0, -1.0}});
  CHECK_THROWS_WITH(make_setup(c), Catch::Contains("controller.input_gain = -1 at a demand of 10 N: must be > 0"));
  Config gains_only = load_config(kHighFidelity, {});  // a table with no demands at all
  set_value(gains_only, "controller.input_gain", aero::NumberMatrix{{1.0, 2.0}});
  CHECK_THROWS_WITH(make_setup(gains_only), Catch::Contains("(0 rows of 0) and controller.input_gain (1 rows of 2)"));
  set_value(c, "controller.input_gain_demand_N", aero::NumberMatrix{{0.0, 10.0}, {0.0, 20.0}});
  set_value(c, "controller.input_gain", aero::NumberMatrix{{1.0, 2.0}, {1.0, 2.0}});
  CHECK_THROWS_WITH(make_setup(c), Catch::Contains("several rows need controller.type = \"scheduled\""));
}

TEST_CASE("design_controller applies the decay rates: every regulator and observer pole left of -a", "[design]") {
  const Config base = load_config(kHighFidelity, {});
  DesignTuning t;
  t.regulator_decay_per_s = 10.0;
  t.observer_decay_per_s = 2.0;
  const ControllerDesign d = design_controller(base, t);
  CHECK(d.tuning.regulator_decay_per_s == 10.0);
  for (const auto& p : d.design.regulator.closed_loop_poles) CHECK(p.real() < -10.0);
  for (const auto& p : d.design.observer_poles) CHECK(p.real() < -2.0);
  // Without them the observer keeps a pole near the body mode's, −0.47 ± 13.2j 1/s at 40 m/s.
  DesignTuning no_decay;
  no_decay.regulator_decay_per_s = no_decay.observer_decay_per_s = 0.0;
  const ControllerDesign plain = design_controller(base, no_decay);
  double slowest = -1e300;
  for (const auto& p : plain.design.observer_poles) slowest = std::max(slowest, p.real());
  CHECK(slowest > -1.0);
}

TEST_CASE("the input gain table on (demand, speed): linear in r along each row, linear in v between rows",
          "[design]") {
  // Rows at 20 and 40 m/s; by hand: at r = 5, k = 1.5 on the first row and 1.25 on the second.
  const aero::InputGainTable t{{{{0.0, 10.0}, {1.0, 2.0}}, {{0.0, 20.0}, {1.0, 2.0}}}, {20.0, 40.0}};
  CHECK(t.at(5.0, 20.0) == Approx(1.5));
  CHECK(t.at(5.0, 40.0) == Approx(1.25));
  CHECK(t.at(5.0, 30.0) == Approx(1.375));
  CHECK(t.at(5.0, 10.0) == Approx(1.5));   // held below the first speed
  CHECK(t.at(5.0, 70.0) == Approx(1.25));  // and above the last
  CHECK(t.at(30.0, 30.0) == Approx(2.0));
  // Held at one speed: one row on the union of the rows' points, the same k(r) there.
  const aero::InputGainTable held = t.held_at(30.0);
  REQUIRE(held.rows.size() == 1);
  CHECK(held.schedule_points.empty());
  CHECK(held.rows.front().points == std::vector<double>{0.0, 10.0, 20.0});
  for (const double r : {-1.0, 0.0, 2.5, 5.0, 10.0, 15.0, 20.0, 30.0}) CHECK(held.at(r) == Approx(t.at(r, 30.0)));
}

TEST_CASE("a schedule held at the speed it runs at, and the speed feed-forward at constant speed, change nothing",
          "[design][feedforward]") {
  // At constant speed the held schedule is the schedule at the measured speed, and the speed
  // feed-forward is zero: the traction of the three loops agrees to the integrator's tolerance.
  Config base = load_config(kHighFidelity, {"road.profile=flat", "vehicle.speed_profile=constant",
                                            "vehicle.speed_m_per_s=45", "scenario.demand_step_N=5",
                                            "scenario.t_end_s=1.5"});
  Config at = base;
  std::vector<ControllerDesign> designs;
  const aero::Vector scaling = aero::balancing_scaling(traction_plant(base));
  for (const double v : {40.0, 50.0}) {
    at.plant.base.speed_m_per_s = v;
    designs.push_back(design_controller(at, DesignTuning{}, scaling));
  }
  DesignTuning plain;
  plain.speed_feedforward_filter_s = 0.0;
  const Config scheduled = with_fragment(base, controller_toml(designs, "test", {}, plain));
  const Config held = with_schedule_held(scheduled, 45.0);
  CHECK(held.controller.type == aero::ControllerType::kStateSpace);
  Config fed = scheduled;
  fed.controller.speed_feedforward_filter_s = 0.003;
  const auto traction = [](const Config& c) {
    return run_scenario(c, PlantSelection::kNonlinear).runs.front().signal("traction");
  };
  const std::vector<double> y_scheduled = traction(scheduled);
  for (const Config& c : {held, fed}) {
    const std::vector<double> y = traction(c);
    REQUIRE(y.size() == y_scheduled.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::abs(y[i] - y_scheduled[i]));
    CHECK(worst < 1e-6 * 5.0);
  }
  // The design's 0.5 % margin: the loop's equilibrium lies there.
  CHECK(run_scenario(scheduled, PlantSelection::kNonlinear).final_value.front() == Approx(5.0 * 1.005).epsilon(1e-9));
}

TEST_CASE("the design's input gain table undoes the DC gain's fall toward the lift maximum", "[design]") {
  // Independent check of two entries: G0 at the table's trim angles from `linearize`'s transfer
  // function (ss2tf of the same linearisation, DC gain of the polynomials).
  const Config base = load_config(kHighFidelity, {});
  const GainTable t = input_gain_table(base);
  REQUIRE(t.gain.size() >= 5);
  CHECK(t.demand_N.front() == 0.0);
  CHECK(t.gain.front() == 1.0);
  for (std::size_t i = 1; i < t.gain.size(); ++i) {
    CHECK(t.demand_N[i] > t.demand_N[i - 1]);
    CHECK(t.gain[i] > t.gain[i - 1]);  // the flat plate's lift slope falls all the way to 45°
  }
  Config at = base;
  at.plant.base.trim_angle_rad = base.plant.base.trim_angle_rad + 0.06;  // the table's 4th point
  const double g_trim = make_linearization_report(base).transfer_function.dc_gain();
  const double g_at = make_linearization_report(at).transfer_function.dc_gain();
  CHECK(t.gain[3] == Approx(g_trim / g_at).epsilon(1e-6));
}

TEST_CASE("the tuned schedule (configs/high-fidelity-design.args) meets the specification across the envelope",
          "[design][envelope]") {
  // The design `make run` makes, through the command line itself, then the specification judged on
  // the nonlinear car (rise, settling, steady-state error, stops, current, margins at the trim and
  // at the operating point) at a representative set of envelope points: the slowest and fastest
  // speed, one between design speeds of different tuning, each demand size, and both braking runs
  // from 60 m/s (the speed feed-forward and the demand margin the design writes).
  std::ifstream in(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity-design.args");
  std::stringstream knobs;
  knobs << in.rdbuf();
  REQUIRE_FALSE(knobs.str().empty());
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "aero_test_design_envelope";
  std::filesystem::remove_all(dir);
  CLI::App app;
  DesignCommand design;
  design.add_to(app);
  std::string line = "design -c " + kHighFidelity + " " + knobs.str() + " -o " + dir.string();
  line.erase(std::remove(line.begin(), line.end(), '\n'), line.end());
  app.parse(line, false);
  std::cout.setstate(std::ios::failbit);  // its report
  const int code = design.run();
  std::cout.clear();
  REQUIRE(code == 0);
  std::ifstream fragment_file(dir / "controller.toml");
  std::stringstream fragment;
  fragment << fragment_file.rdbuf();
  const Config designed = with_fragment(load_config(kHighFidelity, {}), fragment.str());
  CHECK(designed.controller.type == aero::ControllerType::kScheduled);

  SpecStudyOptions options;  // braking from 60 m/s: 1 N and 5 N
  const Specification spec;
  int checked = 0;
  for (const SpecPoint& p : spec_points(designed, options)) {
    const double fraction = p.demand_N / p.capacity_N;
    const bool wanted = p.braking || (p.speed_m_per_s == 20.0 && fraction == 0.5) || (p.speed_m_per_s == 35.0 && fraction == 0.5) ||
                        (p.speed_m_per_s == 40.0 && p.demand_N == 1.0) ||
                        (p.speed_m_per_s == 50.0 && fraction == 0.25) || (p.speed_m_per_s == 60.0 && fraction == 0.5);
    if (!wanted) continue;
    CAPTURE(p.speed_m_per_s, p.demand_N);
    const SpecOutcome o = run_spec_point(designed, p, spec);
    INFO(o.error);
    std::string failures;
    for (const auto& f : o.failures) failures += f + " ";
    INFO(failures);
    CHECK(o.pass());
    CHECK(o.rise_time_s <= spec.rise_time_max_s);
    CHECK(o.settling_time_s <= spec.settling_time_max_s);
    CHECK(o.steady_error_pct >= 0.0);
    CHECK(o.gain_margin_op_dB >= spec.gain_margin_min_dB);
    CHECK(o.phase_margin_op_deg >= spec.phase_margin_min_deg);
    ++checked;
  }
  CHECK(checked == 7);
  std::filesystem::remove_all(dir);
}
