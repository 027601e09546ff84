// The driver's configuration: every tunable of a run, its TOML key, unit, default and source.
//
// Layers, later ones win: the embedded default (the report's parameters) < `-c FILE.toml` <
// `--set section.key=value` (repeatable). Every key is validated where it enters, and the message
// names the key, the value and (for a file) the line. The whole configuration is then checked for
// consistency (e.g. output step ≤ end time).
#pragma once

#include "aero/core/closed_loop.hpp"
#include "aero/core/controllers.hpp"
#include "aero/core/discretize.hpp"
#include "aero/core/parameter.hpp"
#include "aero/models/seed_plant.hpp"
#include "aero/models/vehicle_plant.hpp"

#include <nlohmann/json.hpp>

#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace aero::app {

/// controller.type = "state-space": the matrices as written (`activeaero design` writes them).
/// Units: the state is the controller's own (a designed observer's states carry the plant's
/// units); e in N of traction, v in N·m of torque, so C·(sI − A)⁻¹·B + D is in N·m per N.
struct StateSpaceControllerConfig {
  NumberMatrix a;   ///< A, n×n [1/s].
  NumberMatrix b;   ///< B, n×1 (input e [N]).
  NumberMatrix c;   ///< C, 1×n (output v [N·m]).
  double d{0.0};    ///< D [N·m/N].
  NumberMatrix br;  ///< B_r, n×1 or empty (input r [N]): the reference path of a 2-DOF design.
  double dr{0.0};   ///< D_r [N·m/N].
  /// controller.type = "scheduled": the design speeds v_1 < … < v_k [m/s] (one row); a, b, br then
  /// hold the k points' matrices stacked (point i's A is rows (i−1)·n+1 … i·n) and c one row per
  /// point; d and dr are shared.
  NumberMatrix schedule_speeds;
  /// Input-gain compensation (core InputGainTable, scheduled on the demand): the controller's
  /// output is multiplied by k(r), piecewise linear through these points (one row each); empty = none.
  NumberMatrix input_gain_demand;  ///< Demand points r [N], increasing.
  NumberMatrix input_gain;         ///< k at each point [-], > 0.
};

struct ControllerConfig {
  /// Controller in the loop (kControllerTypeNames: "none" = open loop, "pid", "pid-pd", "notch",
  /// "double-notch"). Default: the report's final design (seed_model.md), double notch.
  ControllerType type{ControllerType::kDoubleNotch};
  double gain{2.80315e-3};            ///< K [N·m per N] (seed_model.md: reproduces 0.400 s rise, 0.602 s settling).
  std::optional<double> prefilter;    ///< F [-]; empty = "auto", F = 1/T(0) of the linear loop.
  double feedback_gain{1.0};          ///< H [-] (unity feedback, as in the report).
  /// pid and the first stage of pid-pd: k_p 80, k_i 6400 1/s, k_d 1 s, N 1000 rad/s, i.e. the report's
  /// K·k_d(s² + 2ζωs + ω²)/s with zeros at ω = 80 rad/s, ζ = 0.5 (chosen here to reproduce the report's
  /// finding: stable only for K below ≈ 7e-6 N·m/N, with rise times of seconds).
  PidGains pid{80.0, 6400.0, 1.0, 1000.0};
  /// Second stage of pid-pd: zero at −k_p/k_d = −20 rad/s, filter 1000 rad/s (reproduces the report's
  /// finding: stable above a minimum gain, rise times of milliseconds).
  PdGains pd{20.0, 1.0, 1000.0};
  /// Anti-windup while the torque limit is active (kAntiWindupNames: "none", "clamp" = conditional
  /// integration, "back-calculation" = Hanus conditioning, k_aw = 1/D_c). Default: none, as the report.
  AntiWindup anti_windup{AntiWindup::kNone};
  NotchStage notch1{0.06, 52.0, 52.0};  ///< Aero notch (seed_model.md: ζ₁ 0.06, ω₁ 52 rad/s, p₁ 52 rad/s).
  NotchStage notch2{0.05, 14.0, 6.4};   ///< Suspension notch (seed_model.md: ζ₂ 0.05, ω₂ 14 rad/s, p₂ 6.4 rad/s).
  StateSpaceControllerConfig state_space;  ///< controller.type = "state-space" (default: empty, none given).
  /// Sample time T of the controller as discrete-time code [s]; 0 = continuous (the report's
  /// analogue design).
  double sample_time_s{0.0};
  /// c2d of the controller when sampled (kDiscretizationNames: "zoh", "tustin"). Default: zoh,
  /// MATLAB's c2d default.
  Discretization discretization{Discretization::kZoh};
  /// Tustin prewarp frequency ω_p [rad/s]; 0 = none (MATLAB's c2d default: no prewarp).
  double prewarp_rad_per_s{0.0};
  /// Speed feed-forward (models/speed_feedforward.hpp): the time constant τ [s] of the filter
  /// H(s) = (1 + 2τs)/(1 + τs)² on the measured speed; 0 = none (the report's loop has none).
  double speed_feedforward_filter_s{0.0};
  /// The loop aims at (1 + demand_margin)·demand [-]: a margin for the report's rule "never less
  /// traction than asked for" against what is left of a transient; 0 = none (the report's loop).
  double demand_margin{0.0};
};

struct ActuatorConfig {
  bool hard_stops{false};                          ///< Flap hard stops as events (seed: off).
  double angle_min_rad{0.0};                       ///< Lower stop [rad] (report: 0, flap flat).
  double angle_max_rad{std::numbers::pi / 2.0};    ///< Upper stop [rad] (report: π/2, flap vertical).
  double restitution{0.0};                         ///< Coefficient of restitution at a stop [-] (0: stays on the stop).
  /// Motor torque limit |τ| ≤ this [N·m]; 0 = unlimited (seed baseline: an ideal torque source).
  double torque_limit_N_m{0.0};
};

struct ScenarioConfig {
  double demand_step_N{10.0};    ///< Closed-loop traction demand step at t = 0 [N] (issue default: 10 N, in the linear range).
  double torque_step_N_m{1.0};   ///< Open-loop torque step on top of τ₀ [N·m] (unit step, as the report's plant step response).
  double t_end_s{3.0};           ///< Simulated time [s] (covers the 0.6 s settling of the report's design several times).
  double output_step_s{1e-3};    ///< Output grid [s] (resolves the 7.9 Hz flap mode with ~125 points per period).
  /// Stop a run at its first physical-range violation with an error and no output (`--strict`);
  /// false: run on, report the violations as warnings (default: a result flagged, not refused).
  bool strict{false};
};

struct SolverConfig {
  std::string name{"cvode-bdf"};   ///< Integration back end (see `activeaero solvers`).
  double rtol{1e-8};               ///< Relative tolerance [-].
  double atol{1e-10};              ///< Absolute tolerance of every state not in atol_per_state [state units].
  /// Per-state absolute tolerances by state name, in file order (`[solver.atol_per_state]`,
  /// e.g. alpha_rad = 1e-10) [state units]; resolved against the built problem's state names by
  /// resolve_atol_per_state. Default: empty (the scalar for every state).
  std::vector<std::pair<std::string, double>> atol_per_state;
  long max_steps{500'000};         ///< Step budget per output interval [-].
  /// Step budget of a whole run [-]; 0 = derived from the problem (derived_step_budget).
  long max_total_steps{0};
  /// Step-size floor as a fraction of the run's span t_end − t0 [-] (h_min = this·(t_end − t0));
  /// 0 = none. Off by default: CVODE's hmin also clamps its first step and its restarts after
  /// events, whose estimates lie below 1e-12·t_span on the default runs, so any floor changes
  /// every trajectory; the run's step budget is what bounds the time of a run.
  double min_step_relative{0.0};
  double max_step_s{0.0};          ///< Largest internal step [s]; 0 = unlimited.
  double fixed_step_s{0.0};        ///< Step of fixed-step back ends (odeint-rk4) [s]; 0 = one step per output interval.
};

struct Config {
  /// The plant: the seed parameters (`plant.base`) and every extension, all off by default.
  models::VehiclePlantParameters plant;
  ControllerConfig controller;
  ActuatorConfig actuator;
  ScenarioConfig scenario;
  SolverConfig solver;
};

/// Raised for any invalid configuration; what() is the message shown to the user.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Builds the effective configuration: defaults, then each of `files` in order (a later file
/// overrides what an earlier one set, key by key: `-c configs/high-fidelity.toml -c
/// design/controller.toml`), then each `--set` assignment ("section.key=value"; the value is TOML,
/// or a bare string). The cross-key checks run once, after the last layer. Throws ConfigError.
[[nodiscard]] Config load_config(const std::vector<std::string>& files, const std::vector<std::string>& assignments);
/// The same with at most one file.
[[nodiscard]] Config load_config(const std::optional<std::string>& file, const std::vector<std::string>& assignments);

/// The full configuration as TOML, one commented line per key (unit, doc and source).
[[nodiscard]] std::string to_toml(const Config& config);

/// `text`, a TOML document (as to_toml writes it), applied on top of `config` key by key, as a
/// `-c FILE` layer is; `source` names it in messages ("SOURCE:LINE: KEY = VALUE: ..."). Throws
/// ConfigError. The cross-key checks are validate_config's.
void apply_toml(Config& config, const std::string& text, const std::string& source);

/// Sets one key from a typed value, checked by its descriptor as `--set KEY=VALUE` is (the Python
/// module's path): a number key takes a double or a long, an integer key a long, a flag a bool, a
/// choice a string, controller.prefilter a number or "auto", solver.atol_per_state a NamedNumbers;
/// `solver.atol_per_state.NAME` sets one entry. Throws ConfigError "KEY = VALUE: why" naming the
/// allowed range or choices (or the known keys, for an unknown one). The cross-key checks are
/// validate_config's.
void set_value(Config& config, const std::string& key, const ParameterValue& value);

/// The value of one key; throws ConfigError for an unknown key.
[[nodiscard]] ParameterValue get_value(const Config& config, const std::string& key);

/// The checks across keys that load_config makes after its last layer (stop order, trim angle
/// inside the stops, the plant's cross-field checks, anti-windup needs a limit, output grid).
/// Throws ConfigError.
void validate_config(const Config& config);

/// One descriptor per key, in `config show` order: the plant's (models/vehicle_parameters.hpp)
/// then the driver's (actuator, controller, scenario, solver). Validation, `config show`, the JSON
/// echo, config_keys() and the generated documentation tables all read these.
[[nodiscard]] const std::vector<ParameterDescriptor<Config>>& config_descriptors();

/// The absolute tolerance of each state of a built problem: `solver.atol_per_state[name]` where
/// given, the scalar `solver.atol` otherwise. Throws ConfigError naming an entry that is not a
/// state of the problem and listing the state names.
[[nodiscard]] Vector resolve_atol_per_state(const SolverConfig& solver, const std::vector<std::string>& state_names);

/// One key of the schema, for documentation and JSON echo.
struct KeyInfo {
  std::string key;   ///< "section.name"
  std::string unit;  ///< "m/s", "-", "" for strings
  std::string doc;   ///< What it is and where the default comes from ("doc (source)").
};
[[nodiscard]] std::vector<KeyInfo> config_keys();

/// The configuration as a JSON object, nested by section (for summary.json).
[[nodiscard]] nlohmann::json to_json(const Config& config);

}  // namespace aero::app
