// The vehicle plant (vehicle_plant.hpp) as the loops drive it: an aero::Plant with the flap's hard
// stops as events, its exogenous inputs (speed, road) as functions of time, the signals a run
// reports, looked up by name, and the figures of a run (extremes, energy, time off the ground).
//
// Hard stops (when enabled), at the angles α_min < α_max:
//   contact (α reaches a stop while free, falling event of α_max − α or α − α_min):
//     α := the stop angle; rebound α' := −e·α' (e = restitution).
//     |rebound| > 10⁻⁶ rad/s and pointing into the free range → bounce;
//     otherwise, if τ_net presses into the stop → pinned (α' = α'' = 0);
//     otherwise free, 10⁻⁹ rad inside the stop (so the next contact is a genuine sign change).
//   release (rising event of τ_net at the lower stop, of −τ_net at the upper one):
//     free, 10⁻⁹ rad inside the stop.
// Every integration starts with the flap free (the trim angle lies strictly between the stops).
//
// Signals (stem, unit), in this order: torque (the command) N_m, alpha rad, downforce N,
// normal_force N, traction (additional, ΔF_f) N, electrical_power W — a loop's own signals follow
// these six — then motor_current A and motor_voltage V (dc motor), tire_deflection m (deflecting
// tyre), speed m_per_s (braking), road_height m (a road profile other than flat).
#pragma once

#include "aero/core/lti_problem.hpp"
#include "aero/core/plant.hpp"
#include "aero/core/range_monitor.hpp"
#include "aero/models/vehicle_plant.hpp"

#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace aero::models {

/// The flap's hard stops (the driver's actuator.* keys).
struct HardStopParameters {
  bool enabled{false};                              ///< Stops as events (seed: off).
  double angle_min_rad{0.0};                        ///< Lower stop α_min [rad] (report: 0, flap flat).
  double angle_max_rad{std::numbers::pi / 2.0};     ///< Upper stop α_max [rad] (report: π/2, flap vertical).
  double restitution{0.0};                          ///< e, coefficient of restitution [-] (0: stays on the stop).
};

/// The vehicle plant's signals from absolute (x, u, y) (see the header comment).
class VehicleSignalMap final : public SignalMap {
 public:
  explicit VehicleSignalMap(const VehiclePlantParameters& p);
  [[nodiscard]] std::vector<SignalInfo> signals() const override { return signals_; }
  [[nodiscard]] std::size_t n_leading_signals() const override { return 6; }
  void evaluate(VectorConstRef x, VectorConstRef u, VectorConstRef y, VectorRef out) const override;

 private:
  int alpha_{0};
  bool dc_{false}, deflecting_{false}, braking_{false}, road_{false};
  std::vector<SignalInfo> signals_;
};

/// The vehicle plant: parameters, layout and derived constants (fixed at construction) and the
/// flap's contact mode and work buffers (changed while it runs).
class VehiclePlant final : public Plant {
 public:
  VehiclePlant(const VehiclePlantParameters& p, const HardStopParameters& stops);

  [[nodiscard]] std::unique_ptr<Plant> clone() const override { return std::make_unique<VehiclePlant>(*this); }
  [[nodiscard]] int n_states() const override { return layout_.n_states; }
  [[nodiscard]] int n_inputs() const override { return vehicle::kNumInputs; }
  [[nodiscard]] int n_outputs() const override { return vehicle::kNumOutputs; }
  [[nodiscard]] std::vector<std::string> state_names() const override { return layout_.state_names; }
  void f(VectorConstRef x, VectorConstRef u, VectorRef xdot) override;
  void g(VectorConstRef x, VectorConstRef u, VectorRef y) override;
  /// ΔF_f (the output the loops feed back) without the aerodynamics; any other output by g.
  void output(int i, VectorConstRef x, VectorConstRef u, VectorRef y) override;
  [[nodiscard]] bool has_jacobians() const override { return true; }
  void jacobian(VectorConstRef x, VectorConstRef u, MatrixRef fx, MatrixRef fu) override;
  void output_jacobian(VectorConstRef x, VectorConstRef u, MatrixRef gx, MatrixRef gu) override;

  [[nodiscard]] std::vector<EventInfo> events() const override;
  [[nodiscard]] double event_value(std::size_t i, VectorConstRef x, const PlantInputSource& u) override;
  EventResponse event_action(std::size_t i, VectorRef x, const PlantInputSource& u) override;
  void reset_modes(VectorConstRef x0) override;

  [[nodiscard]] std::vector<SignalInfo> signals() const override { return map_->signals(); }
  [[nodiscard]] std::size_t n_leading_signals() const override { return map_->n_leading_signals(); }
  void evaluate_signals(VectorConstRef x, VectorConstRef u, VectorRef out) override;
  /// The seed loop's fixed-size kernel (models/src/vehicle_static_loop.cpp) when every extension
  /// and the hard stops are off and the loop drives the torque command from ΔF_f; else null.
  [[nodiscard]] std::unique_ptr<LoopKernel> static_loop(const LoopSpec& spec) const override;

  [[nodiscard]] const VehicleLayout& layout() const { return layout_; }
  [[nodiscard]] FlapMode mode() const { return mode_; }
  /// The signal map, shared (immutable) with linearisations of this plant.
  [[nodiscard]] std::shared_ptr<const SignalMap> signal_map() const { return map_; }

 private:
  [[nodiscard]] double net_torque(VectorConstRef x, const PlantInputSource& u);
  EventResponse contact(bool upper, VectorRef x, const PlantInputSource& u);

  VehiclePlantParameters p_;
  VehicleLayout layout_;
  HardStopParameters stops_;
  std::shared_ptr<const VehicleSignalMap> map_;
  FlapMode mode_{FlapMode::kFree};
  Vector u_, y_;  ///< Work buffers.
};

/// The exogenous inputs at t, absolute: writes speed and road into u = [τ_cmd, v, r, ṙ] and
/// leaves τ_cmd as it finds it. Stateless.
[[nodiscard]] InputFunction vehicle_exogenous_inputs(const VehiclePlantParameters& p);
/// True when speed or road vary with time (braking, or a road profile other than flat).
[[nodiscard]] bool has_time_varying_inputs(const VehiclePlantParameters& p);

/// When the exogenous inputs start to disturb the car [s]: braking begins (t_b), the bump begins
/// (the time the car reaches s_b), or 0 for the sine road; +inf when speed and road are constant
/// (or the bump is never reached).
[[nodiscard]] double disturbance_onset_s(const VehiclePlantParameters& p);

/// True when every extension is off, so that the plant is the seed plant (its closed forms and
/// the report's published trim apply).
[[nodiscard]] bool is_seed_equivalent(const VehiclePlantParameters& p);

/// Where the vehicle model is valid, as rules for the physical-range monitors (core/range_monitor.hpp):
///   alpha ∈ [α_min, α_max] when the hard stops are off (the flap would pass through the body or
///     the deck; with the stops on, the contact law keeps it there) — diverges;
///   normal_force ≥ 0 on the rigid tyre (a wheel fixed to the road would pull the car down; the
///     deflecting tyre models lift-off itself) — diverges;
///   speed ≥ 0 — diverges;
///   |motor_current| ≤ I_max and |motor_voltage| ≤ V_sup (the drive's limits: the current loop
///     clamps its reference and the supply clamps the voltage, but the current itself can overshoot)
///     — warnings: the model stays valid, the real drive would trip.
/// Rules for signals a configuration does not have are dropped by the monitor.
[[nodiscard]] std::vector<RangeRule> physical_ranges(const VehiclePlantParameters& p, const HardStopParameters& stops);

/// Figures of one run, from its signals on the output grid.
struct RunSummary {
  double min_normal_force_N{0.0};
  double unloaded_time_s{0.0};        ///< Time with the wheel off the ground (F_N ≤ 0), trapezoid on the grid.
  double peak_alpha_rad{0.0};
  double min_alpha_rad{0.0};
  double peak_abs_current_A{0.0};     ///< 0 for the ideal motor (no motor_current signal).
  double electrical_energy_J{0.0};    ///< ∫ P dt of electrical_power (ideal motor: ∫ τ·α' dt, the mechanical work).
  std::vector<RangeWarning> warnings; ///< The physical-range monitors' findings on the grid, in time order of discovery.
  bool diverged{false};               ///< A warning that leaves the model's validity (status "diverged").
};
/// `values[i]` is signals[i] on the grid `t_s`; `ranges` as physical_ranges gives them. Throws
/// std::invalid_argument when a needed signal is absent.
[[nodiscard]] RunSummary summarize_run(const std::vector<double>& t_s, const std::vector<SignalInfo>& signals,
                                       const std::vector<std::vector<double>>& values,
                                       const std::vector<RangeRule>& ranges);

}  // namespace aero::models
