// Traction capacity: the largest additional traction the flap can hold at steady state at a given
// speed, the largest reduction, and what sets each edge of that envelope.
//
// At steady state (α' = 0, every transient decayed) at speed v the plant's equations
// (vehicle_plant.hpp) give, for either tyre model:
//   F_N(α, v)  = F_L(α, v) + m·g              (deflecting tyre: max(0, ·), the lift-off clip)
//   ΔF_N       = F_N − F_N0,  F_N0 = F_L(α₀, v_ref) + m·g   (the plant's static normal force)
//   ΔF_f(α, v) = traction_delta_N(ΔF_N, F_N) = μ₀·ΔF_N·(1 + p_D2·F_N/F_N0)   (the plant's output)
//   τ_h(α, v)  = τ_aero(α, v)  (holding torque: the damping c·α' carries nothing at rest)
//   dc motor:  i = τ_h/(η·N·K_t),  V = R·i   (the current loop settles at i = i_ref)
// The flap can hold α when
//   α_min ≤ α ≤ α_max   (the hard stops; with the stops off the same angles bound the model's
//                        valid range, physical_ranges in vehicle_system.hpp)
//   |τ_h| ≤ τ_lim       (actuator.torque_limit_N_m; 0 = no limit)
//   |i| ≤ I_max and |V| ≤ V_sup   (dc motor: motor.current_limit_A, motor.supply_voltage_V)
// The holdable range [α_lo, α_hi] is the interval of holdable angles that contains the trim angle
// α₀ (the flap reaches it from trim through holdable angles only). Each end is set by a stop (or
// the model's range) or by the motor (torque, current or voltage: |τ_h(α_lo,hi)| equals the
// holdable torque, found by TOMS 748 root finding). Then
//   capacity  = max ΔF_f over [α_lo, α_hi],   reduction = min ΔF_f over [α_lo, α_hi],
// found on a grid of at most 0.05° spacing and refined by Brent's method (Boost.Math) around the
// best grid point. An extremum inside the range is a lift extremum of the aero curve (the flat
// plate's lift maximum at 45°): ΔF_f rises with F_L wherever μ(F_N)·F_N rises with F_N, i.e.
// 1 + p_D2·(2·F_N/F_N0 − 1) > 0; where it does not, the edge is the friction law's maximum.
//
// Two references for ΔF_f:
//   traction_envelope(p, limits, v): the trim at the plant's nominal speed p.base.speed_m_per_s,
//     the reference the closed loop regulates ΔF_f against while the car brakes (v ≠ v_ref);
//   traction_capacity(p, limits, v): the car trimmed at v itself (v_ref = v), the largest
//     additional traction the flap can produce at that speed.
#pragma once

#include "aero/models/vehicle_plant.hpp"
#include "aero/models/vehicle_system.hpp"

#include <string>
#include <vector>

namespace aero::models {

/// What the car allows the flap at steady state besides the aerodynamics.
struct TractionLimits {
  HardStopParameters stops;      ///< Angle range [α_min, α_max] (enabled: hard stops; off: the model's valid range).
  double torque_limit_N_m{0.0};  ///< τ_lim, |τ| ≤ τ_lim on the flap axis [N·m]; 0 = unlimited (the driver's actuator.torque_limit_N_m, seed: unlimited).
};

/// What sets one edge of the envelope.
enum class EnvelopeLimit {
  kLiftMaximum,      ///< "lift maximum": the aero curve peaks inside the holdable range.
  kLiftMinimum,      ///< "lift minimum": the aero curve has its minimum inside the range.
  kFrictionMaximum,  ///< "friction maximum": μ(F_N)·F_N peaks in F_N inside the range (p_D2 < 0, large loads).
  kFrictionMinimum,  ///< "friction minimum": μ(F_N)·F_N has its minimum inside the range (p_D2 > 0).
  kStop,             ///< "stop": a hard stop (actuator.hard_stops = true).
  kAngleRange,       ///< "angle range": α_min or α_max with the stops off (the model's valid range).
  kTorque,           ///< "torque": |τ_h| reaches actuator.torque_limit_N_m.
  kCurrent,          ///< "current": the dc motor's |i| reaches motor.current_limit_A.
  kVoltage,          ///< "voltage": the dc motor's stall voltage R·|i| reaches motor.supply_voltage_V.
};
[[nodiscard]] std::string to_string(EnvelopeLimit limit);

/// The steady state at one flap angle.
struct SteadyFlapPoint {
  double alpha_rad{0.0};
  double traction_delta_N{0.0};  ///< ΔF_f [N], against the envelope's reference trim.
  double downforce_N{0.0};       ///< F_L(α, v) [N].
  double hold_torque_N_m{0.0};   ///< τ_h = τ_aero(α, v) [N·m].
  double motor_current_A{0.0};   ///< dc: τ_h/(η·N·K_t) [A]; ideal: 0.
  EnvelopeLimit limit{EnvelopeLimit::kLiftMaximum};  ///< What stops the flap going further this way.
};

/// The steady-state envelope of ΔF_f at one speed.
struct TractionEnvelope {
  double speed_m_per_s{0.0};           ///< v, the flap's speed [m/s].
  double reference_speed_m_per_s{0.0}; ///< v_ref, the speed of the trim ΔF_f is measured from [m/s].
  double holdable_torque_N_m{0.0};     ///< min(τ_lim, η·N·K_t·min(I_max, V_sup/R)) [N·m]; +inf when unlimited.
  EnvelopeLimit motor_limit{EnvelopeLimit::kTorque};  ///< Which of torque, current, voltage sets it (torque when unlimited).
  SteadyFlapPoint trim;                ///< At α₀, speed v (ΔF_f = 0 when v = v_ref; not an edge, its limit unused).
  SteadyFlapPoint lowest;              ///< α_lo, the lower end of the holdable range, and what sets it.
  SteadyFlapPoint highest;             ///< α_hi, the upper end, and what sets it.
  SteadyFlapPoint increase;            ///< The angle of max ΔF_f and what limits it.
  SteadyFlapPoint reduction;           ///< The angle of min ΔF_f and what limits it.
};

/// ΔF_f envelope at speed v against the trim at the nominal speed p.base.speed_m_per_s. Throws
/// std::invalid_argument for a non-positive or non-finite speed, invalid parameters (validate),
/// stops out of order, a trim angle outside them, a negative or non-finite torque limit, or a
/// trim that the motor cannot hold at v (naming the limit and the torque needed).
[[nodiscard]] TractionEnvelope traction_envelope(const VehiclePlantParameters& p, const TractionLimits& limits,
                                                 double speed_m_per_s);

/// The envelope of the car trimmed at v: traction_envelope with the nominal speed set to v, so
/// that increase.traction_delta_N is the largest additional traction the flap can produce at v.
[[nodiscard]] TractionEnvelope traction_capacity(const VehiclePlantParameters& p, const TractionLimits& limits,
                                                 double speed_m_per_s);

/// The steady state that delivers `demand_N` at speed v, the car trimmed at v (ΔF_f against that
/// trim, as traction_capacity measures it): the angle between α₀ and the capacity's (a reduction's,
/// for a negative demand) where ΔF_f = demand, by TOMS 748 (ΔF_f is monotonic there: the edges are
/// the extrema). The operating point a demand step settles at, where the loop is linearised to
/// judge it. Throws as traction_envelope does, and std::invalid_argument for a non-finite demand
/// or one beyond the capacity (or the reduction) at v, naming both.
[[nodiscard]] SteadyFlapPoint steady_point_for_demand(const VehiclePlantParameters& p, const TractionLimits& limits,
                                                      double speed_m_per_s, double demand_N);

/// traction_capacity at each speed, in the order given.
[[nodiscard]] std::vector<TractionEnvelope> traction_capacity_over_speeds(const VehiclePlantParameters& p,
                                                                          const TractionLimits& limits,
                                                                          const std::vector<double>& speeds_m_per_s);

/// How far a demand stays deliverable while the car slows from v_nom = p.base.speed_m_per_s to the
/// braking floor v_f = p.vehicle.floor_speed_m_per_s, with ΔF_f measured against the trim at v_nom
/// (traction_envelope): the lowest speed down to which max ΔF_f(v) ≥ demand holds without a break.
struct DemandSpeedRange {
  double demand_N{0.0};
  double nominal_speed_m_per_s{0.0};       ///< v_nom [m/s].
  double floor_speed_m_per_s{0.0};         ///< v_f [m/s].
  double capacity_at_nominal_N{0.0};       ///< max ΔF_f at v_nom [N].
  bool deliverable_at_nominal{false};      ///< demand ≤ capacity_at_nominal_N.
  /// The speed at which max ΔF_f(v) falls to the demand (TOMS 748 between the first two points of
  /// a scan down from v_nom, at most 0.5 m/s apart, that bracket it) [m/s]; v_f when the demand
  /// stays deliverable down to the floor (v_nom when v_f ≥ v_nom: no braking range); NaN when it
  /// is not deliverable at v_nom.
  double lowest_speed_m_per_s{0.0};
  /// What limits max ΔF_f at lowest_speed_m_per_s (the envelope's increase edge there; at v_nom
  /// when the demand is not deliverable there).
  EnvelopeLimit limit_at_lowest{EnvelopeLimit::kLiftMaximum};
};
/// Throws as traction_envelope does, and std::invalid_argument for a non-finite demand.
[[nodiscard]] DemandSpeedRange demand_speed_range(const VehiclePlantParameters& p, const TractionLimits& limits,
                                                  double demand_N);

}  // namespace aero::models
