// Speed feed-forward for the traction loop: the motor torque that keeps the flap's downforce where
// a demand needs it while the car's speed changes (braking), added to the feedback controller's
// output (core LoopSpec::feedforward).
//
// Why: braking from 60 m/s at 6.867 m/s² takes the downforce down at 2·F_L·|v̇|/v ≈ 49 N/s. A loop
// that learns of it from the traction error reacts on the flap's mechanical time scale (≈ 85 ms),
// while the ±2 % band of a 1 N demand tolerates 0.65 ms of uncorrected loss. The downforce alone
// carries the speed into the traction (F_L is the only force on the car that moves with v), so a
// flap that keeps F_L(α, v) = F_L* at every instant leaves body, tyre and traction untouched.
//
// The steady downforce a demand r needs (against the trim at the nominal speed v₀, as the loop
// measures ΔF_f): at rest F_N = F_L + m·g, so r = μ₀·ΔF_N·(1 + p_D2·(F_N0 + ΔF_N)/F_N0) with
// ΔF_N = F_L* − F_L(α₀, v₀), a quadratic in ΔF_N whose root continuous with r/μ₀ is taken:
//   ΔF_N = 2r / (b + √(b² + 4·a·r)),  a = μ₀·p_D2/F_N0,  b = μ₀·(1 + p_D2).
// The angle α*(r, v) solves F_L(α, v) = F_L* on the stretch of the lift curve through the trim
// angle where F_L rises — up to the traction envelope's increase angle, down to the reduction's
// or to where the lift stops falling (the stall model's attached-flow peak lies below a
// post-stall trim) — held at its ends beyond them, by a bracketed Newton iteration with the exact
// slope (AutoDiff through the aero model).
//
// The speed the feed-forward follows is the measured speed through the filter
//   H(s) = (1 + 4τs + 6τ²s²)/(1 + τs)⁴   (τ = filter_time_s): unit DC gain, 1 − H = O(s³), so on a
// ramp it has no steady lag and its transient error integrates to zero (no net impulse of
// downforce error reaches the lightly damped body mode), and its response to a kink of v(t) is
// C² (the flap's angular acceleration, so the torque, stays continuous). For the scenario's
// piecewise-linear v(t) (slope changes Δs_k at t_k: −a_b at braking start, +a_b at its end) the
// filtered speed is, in closed form (φ(t) = t³·e^{−t/τ}, t'_k = t − t_k > 0),
//   v_f = v − Σ_k Δs_k·(⅔·φ'(t'_k)/τ + φ''(t'_k)/6).
// The flap's reference is α_r(t) = α*(r, v_f(t)); its derivatives α̇_r, α̈_r, α⃛_r come from
// five-point central differences in t (α_r is smooth on the scale δ = min(10⁻⁴ s, τ/20)), and the
// feed-forward is the torque that moves the flap along it (the flap's equation, vehicle_plant.hpp),
// led through the dc motor's current loop (first order, pole −ω_c, when unsaturated), less the
// torque that holds it at v₀ (so it is zero while the speed is constant):
//   τ_r  = J_eff·α̈_r + c·α̇_r + τ_aero(α_r, v(t)),   τ̇_r = J_eff·α⃛_r + c·α̈_r + ∂τ_aero/∂α·α̇_r + ∂τ_aero/∂v·v̇
//   τ_ff(t, r) = τ_r + τ̇_r/ω_c − τ_aero(α*(r, v₀), v₀)   [N·m]   (ideal motor: no τ̇_r/ω_c term).
// What it leaves to the feedback: the filter's transient at each kink (a downforce error pulse of
// zero area and first moment 4τ³·|Δs|·∂F_L/∂v), the motor's saturations, and the voltage
// clamp's.
#pragma once

#include "aero/models/traction_capacity.hpp"
#include "aero/models/vehicle_plant.hpp"

#include <array>
#include <cstddef>
#include <functional>
#include <limits>

namespace aero::models {

/// The shortest filter time [s]: α_r''' comes from differences on a step of τ/20, whose rounding
/// error grows as ε·α/(τ/20)³ — at 10⁻⁴ s about 1 rad/s³, 10⁻⁴ N·m through J_eff/ω_c.
inline constexpr double kMinSpeedFeedforwardFilter_s = 1e-4;

class SpeedFeedforward {
 public:
  /// Throws std::invalid_argument for a filter time below kMinSpeedFeedforwardFilter_s or not
  /// finite, and as
  /// traction_envelope does for the car at its nominal speed.
  SpeedFeedforward(const VehiclePlantParameters& p, const TractionLimits& limits, double filter_time_s);

  /// τ_ff(t, r) [N·m]: zero while the speed is constant.
  [[nodiscard]] double operator()(double t_s, double demand_N) const;

  /// F_L* [N]: the steady downforce that delivers `demand_N` against the trim at v₀.
  [[nodiscard]] double downforce_for(double demand_N) const;
  /// α*(r, v) [rad]: the angle where F_L(α, v) = downforce_for(r), held at the ends of the
  /// rising stretch [α_lo, α_hi] of the lift curve through the trim; Newton from `guess_rad` when it lies
  /// inside (else from the middle), to 2 ulp.
  [[nodiscard]] double angle_for(double demand_N, double speed_m_per_s,
                                 double guess_rad = std::numeric_limits<double>::quiet_NaN()) const;
  /// v_f(t) [m/s]: the measured speed through H(s).
  [[nodiscard]] double filtered_speed(double t_s) const;
  /// α_r(t) = α*(r, v_f(t)) [rad].
  [[nodiscard]] double reference_angle(double t_s, double demand_N,
                                       double guess_rad = std::numeric_limits<double>::quiet_NaN()) const;

 private:
  /// One kink of v(t): the slope changes by `change_m_per_s2` at `time_s`.
  struct Kink {
    double time_s{0.0};
    double change_m_per_s2{0.0};
  };
  /// v̇ of the piecewise-linear v(t) at t [m/s²] (the slope after a kink at t itself).
  [[nodiscard]] double speed_rate(double t_s) const;
  [[nodiscard]] double downforce_N(double alpha_rad, double speed_m_per_s) const;
  [[nodiscard]] double hinge_torque_N_m(double alpha_rad, double speed_m_per_s) const;

  VehiclePlantParameters p_;
  double filter_time_s_{0.0};
  double inertia_kg_m2_{0.0};        ///< J_eff
  double reference_downforce_N_{0.0}; ///< F_L(α₀, v₀)
  double static_normal_force_N_{0.0}; ///< F_N0
  double current_loop_rad_per_s_{0.0};  ///< ω_c (dc motor), 0 for the ideal one
  double alpha_lo_rad_{0.0}, alpha_hi_rad_{0.0};
  std::array<Kink, 2> kinks_{};  ///< Braking start and end (fixed size: nothing allocates per call).
  std::size_t n_kinks_{0};        ///< 0 when the speed is constant.
};

/// The feed-forward as the loop takes it, or an empty function when the speed is constant (then
/// it would be zero: the loop keeps its faster paths).
[[nodiscard]] std::function<double(double t, double r)> speed_feedforward(const VehiclePlantParameters& p,
                                                                          const TractionLimits& limits,
                                                                          double filter_time_s);

}  // namespace aero::models
