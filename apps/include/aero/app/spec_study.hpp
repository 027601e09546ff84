// `activeaero study spec`: the report's specification, made precise in issue 15, checked on the
// configured (nonlinear) plant and controller over the envelope.
//
// Points: at each constant speed (flat road) demand steps of 1 N and of given fractions of the
// traction capacity at that speed (models::traction_capacity); under the braking profile from the
// given speed (60 m/s, the issue's), demands that stay deliverable as the car slows, each run to the time
// its demand exceeds half of what the flap can deliver, as the constant-speed steps are bounded
// (models::demand_speed_range of twice the demand; at least kMinBrakingHorizon_s).
// Each point passes when, on the nonlinear plant,
//   rise time (10-90 %) ≤ 0.4 s, settling (2 %) ≤ 1 s, steady-state error in [0, +10 %] of the
//   demand (never less traction than asked for), no hard-stop contact, |i| within the motor's
//   current limit, and the loop linearised where the step starts and where it ends (constant speed:
//   the steady state delivering the demand; braking: the speed and flap angle the window ends at)
//   has gain margin ≥ 6 dB and phase margin ≥ 40°.
#pragma once

#include "aero/app/config.hpp"
#include "aero/app/config_options.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace aero::app {

/// The limits (issue 15; the report's 0.4 s rise and 1 s settling).
struct Specification {
  double rise_time_max_s{0.4};
  double settling_time_max_s{1.0};
  double steady_error_min_pct{0.0};
  double steady_error_max_pct{10.0};
  double gain_margin_min_dB{6.0};
  double phase_margin_min_deg{40.0};
};

/// Braking runs shorter than this [s] are not judged (a step cannot settle in less).
inline constexpr double kMinBrakingHorizon_s = 1.5;

struct SpecPoint {
  bool braking{false};
  double speed_m_per_s{0.0};  ///< Constant speed, or the speed braking starts from.
  double demand_N{0.0};
  double capacity_N{0.0};     ///< Largest additional traction at this speed (at the start when braking).
  double t_end_s{0.0};        ///< Simulated span (braking: until the demand stops being deliverable).
};

struct SpecOutcome {
  SpecPoint point;
  double rise_time_s{0.0};
  double settling_time_s{0.0};
  double steady_error_pct{0.0};
  double peak_current_A{0.0};
  bool stop_contact{false};
  /// The margins judged: the worse of those at the trim (where the step starts) and at the
  /// operating point it settles at (braking: where its window ends).
  double gain_margin_dB{0.0};
  double phase_margin_deg{0.0};
  double gain_margin_trim_dB{0.0};   ///< Of the loop linearised at the trim.
  double phase_margin_trim_deg{0.0};
  /// The operating point: the flap angle of the steady state delivering the demand
  /// (steady_point_for_demand; braking: the flap angle at the end of the window, at the speed
  /// reached), the plant linearised there and the controller as it runs there (its input gain
  /// k(r, v) folded into the loop gain).
  double operating_alpha_rad{0.0};
  double gain_margin_op_dB{0.0};
  double phase_margin_op_deg{0.0};
  std::vector<std::string> failures;  ///< The metrics that miss the spec ("rise", "settling", ...); empty = pass.
  std::string error;                  ///< The run's failure, if it failed.
  [[nodiscard]] bool pass() const { return failures.empty() && error.empty(); }
};

struct SpecStudyOptions {
  std::vector<double> speeds_m_per_s{20, 25, 30, 35, 40, 45, 50, 55, 60};
  std::vector<double> fractions{0.25, 0.5};       ///< Of the capacity, besides the 1 N step.
  std::vector<double> braking_demands_N{1.0, 5.0};
  double braking_from_m_per_s{60.0};  ///< The issue's braking profile starts from 60 m/s.
  double t_end_s{3.0};
  int jobs{0};
};

/// The points for `config` (capacities from its plant and actuator).
[[nodiscard]] std::vector<SpecPoint> spec_points(const Config& config, const SpecStudyOptions& options);
/// One point, judged against `spec`; a failed run is an outcome with `error`, never an exception.
[[nodiscard]] SpecOutcome run_spec_point(const Config& config, const SpecPoint& point, const Specification& spec);

class SpecStudyCommand : public ConfiguredCommand {
 public:
  void add_to(CLI::App& study);
  int run() const;

 private:
  SpecStudyOptions options_;
  std::string out_dir_{"out/spec"};
};

}  // namespace aero::app
