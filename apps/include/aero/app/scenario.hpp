// A configured scenario as initial-value problems, one per plant, and their simulation.
//
// Open loop (`controller.type = "none"`): a torque step of `scenario.torque_step_N_m` on top of
// the trim torque τ₀ at t = 0. Closed loop (any other controller): a traction demand step of
// `scenario.demand_step_N` at t = 0, e = F·r − H·ΔF_f, τ = τ₀ + C(s)·e, with the controller's
// states integrated together with the plant's. The "nonlinear" plant is the full model; the
// "linear" plant is its linearisation about the trim point, closed in exactly the same loop, so
// the two responses differ only by the linearisation.
#pragma once

#include "aero/app/config.hpp"
#include "aero/core/integrator.hpp"
#include "aero/core/linearize.hpp"
#include "aero/core/lti.hpp"
#include "aero/core/range_monitor.hpp"
#include "aero/core/step_metrics.hpp"
#include "aero/models/seed_plant.hpp"
#include "aero/models/traction_capacity.hpp"
#include "aero/models/vehicle_system.hpp"

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace aero::app {

enum class PlantSelection { kNonlinear, kLinear, kBoth };
[[nodiscard]] PlantSelection parse_plant_selection(const std::string& name);  ///< "nonlinear" | "linear" | "both"

using aero::SignalInfo;
using models::RunSummary;

/// The scenario for one plant, ready for any integrator. The problem owns its plant and loop
/// (with their modes and buffers): a copy of a ScenarioProblem is independent of the original, so
/// copies can be integrated on several threads at once.
struct ScenarioProblem {
  std::string plant;                  ///< "nonlinear" or "linear".
  OdeProblem problem;                 ///< Plant (+ controller) states; `linear` set for the linear plant.
  Vector x0;                          ///< Initial state (trim; controller at rest).
  double t0{0.0};                     ///< Start time [s].
  std::vector<double> output_times;   ///< The output grid.
  std::vector<SignalInfo> signals;    ///< What `evaluate_signals` writes, in order.
  /// Output signals at (t, x): torque_N_m, alpha_rad, downforce_N, normal_force_N, traction_N
  /// (additional traction ΔF_f), electrical_power_W; in closed loop controller_output_N_m and
  /// error_N; with the extensions on, motor_current_A, motor_voltage_V, tire_deflection_m,
  /// speed_m_per_s, road_height_m (models/vehicle_system.hpp). Not thread-safe on one object.
  void evaluate_signals(double t, VectorConstRef x, VectorRef values) const;
};

/// Everything a scenario needs beyond the problems: trim, linearisation, loop.
struct ScenarioSetup {
  models::VehicleTrim trim;                    ///< Operating point (u = [τ₀, v₀, 0, 0]).
  models::VehicleLayout layout;                ///< State layout of the plant.
  Linearization linearization;                 ///< About the trim point, all four inputs.
  bool closed_loop{false};
  std::optional<TransferFunction> controller;  ///< C(s) in closed loop (on the error e).
  /// controller.type = "state-space": the configured matrices (K applied), which the loop runs
  /// instead of a canonical realisation of C(s), with the 2-DOF reference path if given.
  std::optional<ControllerRealization> realization;
  /// controller.type = "scheduled": the schedule the loop interpolates on the measured speed
  /// (`realization` and `controller` are then the schedule at the nominal speed).
  std::optional<ControllerSchedule> schedule;
  /// controller.input_gain: the controller's output times k(r) (the linear analysis at the trim,
  /// r = 0, where the design makes k = 1, does not see it).
  std::optional<InputGainTable> input_gain;
  double prefilter{1.0};                       ///< F, after resolving "auto".
  double feedback_gain{1.0};                   ///< H.
  std::function<double(double t)> demand_N;    ///< r(t) (closed loop) — zero in open loop.
};

/// The hard stops of the configured actuator.
[[nodiscard]] models::HardStopParameters hard_stops(const ActuatorConfig& actuator);
/// The actuator's limits on the flap at steady state (stops and torque limit), for the traction capacity.
[[nodiscard]] models::TractionLimits traction_limits(const ActuatorConfig& actuator);

/// Trim, linearise, build the loop. Throws ConfigError / std::runtime_error with a clear message.
/// With the speed feed-forward on (controller.speed_feedforward_filter_s > 0) a scheduled
/// controller is held at vehicle.speed_m_per_s, the speed the demand is set at
/// (with_schedule_held): the feed-forward carries the car through the speed change, and
/// re-scheduling the feedback under it would move the controller's equilibrium faster than its
/// observer follows (README, "Braking").
[[nodiscard]] ScenarioSetup make_setup(const Config& config);

/// A matrix as the rows of a TOML array of arrays (NumberMatrix), as controller.ss_* take them.
[[nodiscard]] NumberMatrix rows_of(const Matrix& m);

/// The configuration with a scheduled controller replaced by the state-space controller the
/// schedule gives at `speed_m_per_s` (controller.gain folded in) and the input-gain table by its
/// row there; any other controller unchanged.
[[nodiscard]] Config with_schedule_held(const Config& config, double speed_m_per_s);

/// r(t) of a demand step of `demand_N` at t = 0 (ScenarioSetup::demand_N).
[[nodiscard]] std::function<double(double t)> demand_step(double demand_N);
/// The loop's reference for a demand step: (1 + controller.demand_margin)·demand_N from t = 0.
[[nodiscard]] std::function<double(double t)> loop_reference(const Config& config, double demand_N);

/// The problems of the selected plants, in the order nonlinear, linear.
[[nodiscard]] std::vector<ScenarioProblem> build_scenario(const Config& config, const ScenarioSetup& setup,
                                                          PlantSelection plants);

/// Output times t_k = k·output_step for k = 0 … ⌊t_end/output_step⌋, with t_end appended when the
/// grid does not land on it; times are computed as k·h (no accumulated round-off).
[[nodiscard]] std::vector<double> output_grid(double t_end_s, double output_step_s);

/// Options of the configured solver as an IntegratorOptions on the given grid, for a problem with
/// these state names (solver.atol_per_state is resolved against them: resolve_atol_per_state).
[[nodiscard]] IntegratorOptions integrator_options(const SolverConfig& solver, std::vector<double> output_times,
                                                   const std::vector<std::string>& state_names);

/// The step budget of a run when `solver.max_total_steps = 0`:
///   B = max(10⁵, 20·(N + ⌈(t_end − t0)·ρ⌉)) + (fixed step h > 0 ? ⌈(t_end − t0)/h⌉ + N : 0),
/// N the number of output intervals (plus ⌈(t_end − t0)/T⌉ sample intervals of a problem sampled
/// every T: each is a restart), ρ the spectral radius of ∂f/∂x at the initial state [1/s].
/// An explicit method resolves the fastest mode with O(1) steps per 1/ρ; an implicit one needs
/// far fewer; 20× that plus 20 steps per output interval is generous for any run that makes
/// progress (the default and high-fidelity runs take < 2 % of it), and bounds the time of one that
/// cannot. A fixed-step back end gets exactly the steps its step asks for on top.
[[nodiscard]] long derived_step_budget(const IntegratorOptions& options, double t0, double spectral_radius_per_s,
                                       double sample_period_s = 0.0);

/// Sets the run bounds of `options` (max_total_steps: solver.max_total_steps or derived_step_budget;
/// min_step = solver.min_step_relative·(t_end − t0)) for `problem` started at (t0, x0).
void bound_run(IntegratorOptions& options, const SolverConfig& solver, const OdeProblem& problem, double t0,
               VectorConstRef x0);

/// One plant's simulated response.
struct PlantRun {
  std::string plant;
  IntegratorResult integration;           ///< States and statistics.
  std::vector<SignalInfo> signals;
  std::vector<std::vector<double>> values;  ///< values[signal][sample]
  [[nodiscard]] const std::vector<double>& signal(const std::string& stem) const;  ///< Throws if absent.
};

/// Integrates a scenario problem with `integrator` and evaluates its signals. Throws
/// IntegrationError (with t, h and the back end's flag) if the integration fails; with `ranges`
/// (scenario_ranges), its message also names the first physical-range violation before the failure.
[[nodiscard]] PlantRun simulate(const ScenarioProblem& scenario, const Integrator& integrator,
                                const IntegratorOptions& options, const std::vector<RangeRule>& ranges = {});

/// Linear-vs-nonlinear deviation of one signal over the grid.
struct Deviation {
  double max_abs{0.0};            ///< max |nonlinear − linear|.
  double rms{0.0};                ///< RMS of the difference.
  double max_abs_relative{0.0};   ///< max_abs / max |linear| (0 if the latter is 0).
};
[[nodiscard]] Deviation deviation(const std::vector<double>& nonlinear, const std::vector<double>& linear);

/// A whole run of the configured scenario on the configured back end.
struct ScenarioResult {
  ScenarioSetup setup;
  std::vector<double> t_s;
  std::vector<PlantRun> runs;                  ///< nonlinear first, then linear (those selected).
  std::optional<Deviation> traction_deviation; ///< When both plants ran.
  std::vector<StepInfo> stepinfo;              ///< Closed loop: stepinfo of ΔF_f for each run.
  /// Closed loop: the y_final used for each run's stepinfo — the loop's equilibrium under the
  /// constant demand (Newton on the closed-loop right-hand side, started from the last state), so
  /// the metrics do not depend on t_end; the last sample if no equilibrium is found.
  std::vector<double> final_value;
  std::vector<std::string> final_value_source;  ///< "equilibrium" or "last sample".
  std::vector<RunSummary> summaries;            ///< One per run.
  /// With a road profile or braking: when the disturbance starts [s] (models::disturbance_onset_s)
  /// and, for each run, MATLAB lsiminfo of ΔF_f from then on (y_init = ΔF_f at the onset,
  /// y_final = final_value in closed loop, the last sample in open loop).
  std::optional<double> disturbance_onset_s;
  std::vector<LsimInfo> disturbance_lsiminfo;
  [[nodiscard]] const PlantRun* run(const std::string& plant) const;  ///< nullptr when not run.
};

/// A --strict run (scenario.strict = true) stopped at its first physical-range violation.
class RangeViolationError : public std::runtime_error {
 public:
  RangeViolationError(const std::string& plant, RangeWarning warning);
  [[nodiscard]] const RangeWarning& warning() const { return warning_; }

 private:
  RangeWarning warning_;
};

/// The physical-range rules of the configured plant (models::physical_ranges).
[[nodiscard]] std::vector<RangeRule> scenario_ranges(const Config& config);

/// An IntegratorOptions::output_observer that evaluates the scenario's signals at each output
/// sample and throws RangeViolationError at the first violation of `ranges` (--strict). The
/// returned observer refers to `scenario`, which must outlive it.
[[nodiscard]] std::function<void(double, VectorConstRef)> strict_observer(const ScenarioProblem& scenario,
                                                                          const std::vector<RangeRule>& ranges);

/// Throws ConfigError, std::invalid_argument, IntegrationError (t, h, flag), or with
/// scenario.strict RangeViolationError, on failure. Without strict, the physical-range warnings
/// are in each RunSummary.
[[nodiscard]] ScenarioResult run_scenario(const Config& config, PlantSelection plants,
                                          const StepInfoOptions& metrics = {});
/// The same with a set-up already made for `config` (make_setup), e.g. shared by many runs.
[[nodiscard]] ScenarioResult run_scenario(const Config& config, ScenarioSetup setup, PlantSelection plants,
                                          const StepInfoOptions& metrics = {});

}  // namespace aero::app
