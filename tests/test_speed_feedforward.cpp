// The speed feed-forward (models/speed_feedforward.hpp) against independent references: the
// plant's own steady state for a demand (steady_point_for_demand's root finding on the whole
// plant), the filter H(s) integrated as an ODE, and the nonlinear car itself driven by the
// feed-forward alone through braking, whose downforce error is the filter's closed-form transient.
#include "aero/app/config.hpp"
#include "aero/app/scenario.hpp"
#include "aero/models/speed_feedforward.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

using namespace aero::models;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// configs/high-fidelity.toml braking from 60 m/s on a flat road.
aero::app::Config braking_car() {
  aero::app::Config c = aero::app::load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml", {});
  c.plant.base.speed_m_per_s = 60.0;
  c.plant.road.profile = RoadProfile::kFlat;
  c.plant.vehicle.speed_profile = SpeedProfile::kBraking;
  return c;
}

/// max over u > 0 of |⅔(3u² − u³) + (6u − 6u² + u³)/6|·e^{−u}: the filter's error on a ramp of unit
/// slope change, per τ (a fine scan).
double peak_filter_shape() {
  double peak = 0.0;
  for (int i = 1; i < 200'000; ++i) {
    const double u = i * 1e-4;
    peak = std::max(peak, std::abs(std::exp(-u) * (2.0 / 3.0 * (3.0 * u * u - u * u * u) + (6.0 * u - 6.0 * u * u + u * u * u) / 6.0)));
  }
  return peak;
}

}  // namespace

TEST_CASE("speed feed-forward: the downforce and angle a demand needs are the plant's own steady state",
          "[feedforward]") {
  const aero::app::Config c = braking_car();
  const TractionLimits limits = aero::app::traction_limits(c.actuator);
  const SpeedFeedforward ff(c.plant, limits, 0.003);
  for (const double demand : {1.0, 5.0, 20.0, -10.0}) {
    CAPTURE(demand);
    // Second method: TOMS 748 on the whole plant's steady traction (deflecting tyre, p_D2 = −0.1).
    const SteadyFlapPoint s = steady_point_for_demand(c.plant, limits, 60.0, demand);
    CHECK_THAT(ff.downforce_for(demand), WithinRel(s.downforce_N, 1e-10));
    CHECK_THAT(ff.angle_for(demand, 60.0), WithinAbs(s.alpha_rad, 1e-9));
    // At a lower speed the angle restores the same downforce (a larger angle for the same F_L).
    const double alpha = ff.angle_for(demand, 52.0);
    const double restored_N = vehicle_aero_loads<double, double>(c.plant, alpha, 52.0).downforce_N;
    CHECK_THAT(restored_N, WithinRel(ff.downforce_for(demand), 1e-12));
    CHECK(alpha > s.alpha_rad);
  }
  // The stall model's lift has the trim's value at 10.3° too, below its attached-flow peak: the
  // angle is sought on the rising stretch through the trim, whatever the starting guess.
  const double trim_downforce_N = vehicle_reference_downforce_N(c.plant);
  const double pre_stall_N = vehicle_aero_loads<double, double>(c.plant, 0.179060192117872, 60.0).downforce_N;
  CHECK_THAT(pre_stall_N, WithinRel(trim_downforce_N, 1e-12));
  CHECK_THAT(ff.angle_for(0.0, 60.0, 0.2), WithinAbs(c.plant.base.trim_angle_rad, 1e-12));
  // Below v₀/√1.54 = 48.3 m/s not even the lift maximum restores the trim's downforce: held there.
  CHECK_THAT(ff.angle_for(1.0, 40.0), WithinAbs(traction_envelope(c.plant, limits, 60.0).increase.alpha_rad, 1e-15));
  CHECK(ff(0.5, 5.0) == 0.0);  // constant speed before braking: nothing to add
  CHECK_THROWS_AS(SpeedFeedforward(c.plant, limits, 0.0), std::invalid_argument);
  CHECK_FALSE(speed_feedforward(aero::app::Config{}.plant, limits, 0.003));  // constant speed: no function
}

TEST_CASE("speed feed-forward: the filtered speed is H(s) = (1 + 4ts + 6t^2s^2)/(1 + ts)^4 applied to v(t)",
          "[feedforward]") {
  // Second method: H's controllable canonical form driven by v(t) − v₀, integrated by classical RK4
  // from braking start (the state is zero before) with steps of 1 µs.
  const aero::app::Config c = braking_car();
  const double tau = 0.003;
  const SpeedFeedforward ff(c.plant, aero::app::traction_limits(c.actuator), tau);
  const double t_b = c.plant.vehicle.braking_start_s;
  const double v0 = c.plant.base.speed_m_per_s;
  const std::array<double, 4> den{1.0 / std::pow(tau, 4), 4.0 / std::pow(tau, 3), 6.0 / (tau * tau), 4.0 / tau};
  const std::array<double, 3> num{1.0 / std::pow(tau, 4), 4.0 / std::pow(tau, 3), 6.0 / (tau * tau)};
  using State = std::array<double, 4>;
  const auto rate = [&](double t, const State& x) {
    const double u = speed_at(c.plant, t) - v0;
    return State{x[1], x[2], x[3], u - den[0] * x[0] - den[1] * x[1] - den[2] * x[2] - den[3] * x[3]};
  };
  State x{0.0, 0.0, 0.0, 0.0};
  const double h = 1e-6;
  int checked = 0;
  for (int k = 0; k <= 60'000; ++k) {
    const double t = t_b + k * h;
    if (k == 1000 || k == 3000 || k == 10'000 || k == 60'000) {
      CAPTURE(t);
      const double filtered = v0 + num[0] * x[0] + num[1] * x[1] + num[2] * x[2];
      CHECK_THAT(ff.filtered_speed(t), WithinAbs(filtered, 1e-9));
      ++checked;
    }
    const auto add = [](const State& a, const State& b, double s) {
      return State{a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2], a[3] + s * b[3]};
    };
    const State k1 = rate(t, x);
    const State k2 = rate(t + h / 2, add(x, k1, h / 2));
    const State k3 = rate(t + h / 2, add(x, k2, h / 2));
    const State k4 = rate(t + h, add(x, k3, h));
    for (int i = 0; i < 4; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  CHECK(checked == 4);
  CHECK(ff.filtered_speed(t_b) == v0);
  // No steady lag on the ramp: 1 − H = O(s³).
  CHECK_THAT(ff.filtered_speed(t_b + 0.2), WithinAbs(speed_at(c.plant, t_b + 0.2), 1e-12));
}

TEST_CASE("speed feed-forward alone holds the trim's downforce on the nonlinear car through braking",
          "[feedforward][high-fidelity]") {
  // The loop with a controller whose output is zero and no demand: the torque is the trim's plus
  // the feed-forward, and the plant's own equations (dc motor, current loop, deflecting tyre) are
  // integrated by CVODE. Braking from 60 m/s at 6.867 m/s² for 1.5 s takes 21 N of traction without
  // it; with it the downforce departs from its trim value only by the filter's transient at braking
  // start, whose peak is ∂F_L/∂v·a_b·τ·max|shape| = (2 F_L/v)·a_b·τ·0.5518 (closed form above), and
  // that pulse has zero area, so the traction hardly moves.
  aero::app::Config c = braking_car();
  c.controller.type = aero::ControllerType::kStateSpace;
  c.controller.state_space.a = {{-1.0}};
  c.controller.state_space.b = {{0.0}};
  c.controller.state_space.c = {{0.0}};
  c.controller.state_space.d = 0.0;
  c.controller.prefilter = 1.0;
  c.controller.anti_windup = aero::AntiWindup::kNone;
  c.scenario.demand_step_N = 0.0;
  c.scenario.t_end_s = 2.5;
  const auto run = [](const aero::app::Config& config) {
    const aero::app::ScenarioResult r = aero::app::run_scenario(config, aero::app::PlantSelection::kNonlinear);
    const std::vector<double>& downforce = r.runs.front().signal("downforce");
    const std::vector<double>& traction = r.runs.front().signal("traction");
    double downforce_error = 0.0, traction_error = 0.0;
    for (std::size_t i = 0; i < downforce.size(); ++i) {
      downforce_error = std::max(downforce_error, std::abs(downforce[i] - downforce.front()));
      traction_error = std::max(traction_error, std::abs(traction[i]));
    }
    return std::pair{downforce_error, traction_error};
  };
  const auto [lost_downforce, lost_traction] = run(c);
  CHECK(lost_traction > 20.0);
  const double tau = 0.003;
  c.controller.speed_feedforward_filter_s = tau;
  const auto [downforce_error, traction_error] = run(c);
  const double trim_downforce = vehicle_reference_downforce_N(c.plant);
  const double predicted = 2.0 * trim_downforce / 60.0 * c.plant.vehicle.deceleration_m_per_s2 * tau * peak_filter_shape();
  CHECK_THAT(downforce_error, WithinRel(predicted, 1e-3));  // 0.0804 N
  CHECK(traction_error < 1e-3);
}

TEST_CASE("speed feed-forward: the configuration refuses a filter it cannot differentiate, or no loop",
          "[feedforward][bad-input]") {
  using Catch::Matchers::Contains;
  const std::string hf = std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml";
  CHECK_THROWS_WITH(aero::app::load_config(hf, {"controller.speed_feedforward_filter_s=1e-6"}),
                    Contains("controller.speed_feedforward_filter_s = 1e-06 s") && Contains("at least 0.0001 s"));
  CHECK_THROWS_WITH(aero::app::load_config(hf, {"controller.speed_feedforward_filter_s=0.003", "controller.type=\"none\""}),
                    Contains("needs a controller"));
  CHECK_THROWS_WITH(aero::app::load_config(hf, {"controller.speed_feedforward_filter_s=-1"}),
                    Contains("controller.speed_feedforward_filter_s"));
  CHECK_NOTHROW(aero::app::load_config(hf, {"controller.speed_feedforward_filter_s=1e-4"}));
}
