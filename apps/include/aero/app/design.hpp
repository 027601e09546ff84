// `activeaero design`: a controller for the configured plant, from its linearisation, written as
// a config fragment (DIR/controller.toml) that the other commands read as a second -c.
//
// Method lqi (core/lq_design.hpp): LQ servo with integral action on the traction error and a
// Kalman-filter observer, two degrees of freedom (the observer is told the demand). Its weights
// are set in engineering terms, normalised by the plant's DC gain G0 = |ΔF_f/τ̃ (0)| [N per N·m]
// so that they mean the same at every speed:
//   ρ = 1 per (N·m)²,  q_i = ρ·(ω_i/G0)²   (ω_i: the integral action's bandwidth on a static plant)
//   q_y = ρ·(w_y/G0)²                      (w_y: weight on the traction deviation itself)
//   σ_y² = 1 N²·s,  σ_u² = β²·σ_y²/G0²     (β: input disturbance against measurement noise; large
//                                           β = fast observer, the full-state loop recovered)
#pragma once

#include "aero/app/config.hpp"
#include "aero/app/config_options.hpp"
#include "aero/core/lq_design.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace aero::app {

/// Defaults: the best uniform tuning of a random search (≈ 1 300 designs, each judged by `study
/// spec` on configs/high-fidelity.toml scheduled at 20…60 m/s, margins at the trim and at the
/// operating point; README, "Designing a controller"): 10 of the 15 constant-speed points at
/// 20…60 m/s pass with these at every speed; configs/high-fidelity-design.args sets seven of them
/// per speed on a 5 m/s grid (and 57.5 m/s) and passes the whole envelope (README).
struct DesignTuning {
  double integral_bandwidth_rad_per_s{29.1};  ///< ω_i [rad/s].
  double output_weight{2.7};                  ///< w_y [-].
  double rate_weight_N_m_s_per_rad{0.782};    ///< w_a: the flap rate α' weighted as torque, Q_x = w_a² on α' [N·m·s/rad].
  double body_rate_weight_N_m_s_per_m{1.89};  ///< w_b: the body's vertical velocity weighted as torque [N·m·s/m].
  double recovery{0.0601};                    ///< β [-].
  double state_noise{1e-9};                   ///< σ_x² relative (LqiWeights::state_noise) [-].
  /// LqiWeights::regulator_decay_per_s [1/s]: the search's largest lever — the flap and body modes
  /// pushed left of −13.5 1/s settle the large steps within 1 s.
  double regulator_decay_per_s{13.5};
  /// LqiWeights::observer_decay_per_s [1/s]: without it the Kalman filter keeps poles near the
  /// flap and body modes (−0.9 ± 7.8j, −0.5 ± 13.2j 1/s at 40 m/s) and the nonlinear car rings
  /// at them for seconds.
  double observer_decay_per_s{1.14};
  bool two_degrees_of_freedom{true};
  /// Reference shaping: notches at the plant's modes with ζ below this in [1, 100] rad/s
  /// (mode_notch_filter; the body mode, ζ 0.02 at 13.2 rad/s on the high-fidelity car); 0 = none.
  double notch_max_damping{0.05};
  /// Input-gain compensation on the flap angle (input_gain_table); false = none.
  bool gain_compensation{true};
  /// controller.speed_feedforward_filter_s [s] written with the controller: the speed
  /// feed-forward that carries the car through braking (3 ms: the torque's peak at braking onset
  /// stays below 10 A; README, "Braking"); 0 = none.
  double speed_feedforward_filter_s{0.003};
  /// controller.demand_margin [-] written with the controller: the body-mode ring a step leaves
  /// reaches 0.16 % of a 20 N demand when a braking run's window ends; 0.5 % keeps the traction
  /// above the demand there (the spec's "never less than asked for"); 0 = none.
  double demand_margin{0.005};
};

/// The input-gain table that undoes the fall of the plant's DC gain toward the lift maximum,
/// scheduled on the demand: for trim angles α from α₀ up in 0.02 rad steps (until the flap cannot
/// be trimmed, or G0 has fallen below G0(α₀)/3), the demand r(α) = traction(α) − traction(α₀) of
/// that steady state (vehicle_trim at the configured speed) and k = G0(α₀)/G0(α), G0 the DC gain
/// of the plant linearised there. k(0) = 1.
struct GainTable {
  std::vector<double> demand_N;
  std::vector<double> gain;
};
[[nodiscard]] GainTable input_gain_table(const Config& config);


/// The design at the configured operating point: the plant's SISO linearisation, the weights
/// and the controller.
struct ControllerDesign {
  double speed_m_per_s{0.0};
  double dc_gain_N_per_N_m{0.0};  ///< G0.
  StateSpace plant;               ///< τ̃ → ΔF_f at the trim point.
  DesignTuning tuning;            ///< The knobs this point was designed with.
  LqiWeights weights;
  LqiDesign design;   ///< design.controller includes the reference filter.
};

/// The plant τ̃ → ΔF_f linearised at the configured trim point and speed.
[[nodiscard]] StateSpace traction_plant(const Config& config);

/// `scaling`: the observer's state coordinates (design_lqi); empty = the plant's balancing.
/// `filter`: the reference filter to add (reference_filter), or none.
/// Throws ConfigError when the plant has no authority at the trim point (G0 ≈ 0) and
/// std::runtime_error (care's) when the Riccati equations have no stabilising solution.
[[nodiscard]] ControllerDesign design_controller(const Config& config, const DesignTuning& tuning,
                                                 const Vector& scaling = Vector(),
                                                 const std::optional<StateSpace>& filter = std::nullopt);

/// The reference filter for `tuning` from the plant at the configured speed, or none (shaping off,
/// or no mode to notch). A schedule uses this one filter at every point, so that the points share
/// their states.
[[nodiscard]] std::optional<StateSpace> reference_filter(const StateSpace& plant, const DesignTuning& tuning);

/// input_gain_table at each design's speed, cut to the shortest (every row on the same trim angles,
/// so the rows make one rectangular controller.input_gain matrix: one row per schedule speed).
[[nodiscard]] std::vector<GainTable> gain_tables(const std::vector<ControllerDesign>& designs, const Config& config);

/// The [controller] fragment for `design`, with a header naming how it was made: type
/// "state-space" for one design, "scheduled" on the designs' speeds for several (which must share
/// their state coordinates). `shared` gives the settings every point shares (the speed
/// feed-forward's filter, the demand margin).
[[nodiscard]] std::string controller_toml(const std::vector<ControllerDesign>& designs, const std::string& provenance,
                                          const std::vector<GainTable>& gain_tables = {},
                                          const DesignTuning& shared = DesignTuning{});

/// One numeric knob of DesignTuning as the command line names it.
struct TuningKnob {
  const char* option;            ///< e.g. "--regulator-decay".
  const char* json_name;         ///< Its name in design.json, with its unit.
  double DesignTuning::*field;
  const char* help;
  bool zero_allowed;             ///< ≥ 0 (true) or > 0.
};
/// Every numeric knob, in the order `design --help` lists them.
[[nodiscard]] const std::vector<TuningKnob>& tuning_knobs();

/// The `design` subcommand. Each numeric knob takes one value for every design speed, or one
/// value per speed of --speeds (e.g. --regulator-decay 13.5,13.5,13.5,8,4).
class DesignCommand : public ConfiguredCommand {
 public:
  void add_to(CLI::App& app);
  int run() const;

 private:
  /// The tuning of design point i of n (ConfigError when a knob has neither 1 nor n values).
  [[nodiscard]] DesignTuning tuning_at(std::size_t i, std::size_t n) const;
  /// One design at the configured speed, or one per --speeds entry sharing coordinates and filter.
  [[nodiscard]] std::vector<ControllerDesign> designs(const Config& config) const;
  /// The command line that reproduces the design (written into controller.toml's header).
  [[nodiscard]] std::string provenance() const;

  DesignTuning tuning_;                          ///< Defaults and the flags (shared by every point).
  std::vector<std::vector<double>> knob_values_;  ///< Per tuning_knobs() entry: given values (empty = default).
  std::string method_{"lqi"};
  std::vector<double> speeds_;  ///< Empty: one design at the configured speed; else a schedule.
  std::string out_dir_{"out/design"};
  bool json_{false};
};

}  // namespace aero::app
