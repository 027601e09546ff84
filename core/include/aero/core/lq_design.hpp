// LQI: a linear-quadratic servo with integral action on the tracking error and a Kalman-filter
// observer, for a SISO plant x' = Ax + Bu, y = Cx (no feedthrough).
//
// Regulator on the augmented state z = [x; x_i], x_i' = r − y:
//   minimise ∫ q_y·y² + xᵀQ_x x + q_i·x_i² + ρ·u² dt  ⇒  u = −K_x x − k_i x_i  (lqr on [[A, 0], [−C, 0]], [B; 0])
// Observer (steady-state Kalman gain L, lqe): process noise W = σ_u²·BBᵀ + σ_x²·I (a disturbance
// entering with the input, plus a small white noise on every state so that W > 0), measurement
// noise V = σ_y². Large σ_u²/σ_y² moves the observer's poles out and recovers the full-state loop's
// robustness at the plant input (loop transfer recovery), at the price of noise gain.
// The controller, in the loop's form x_c' = A_c x_c + B_c e + B_r r, v = C_c x_c (e = r − y):
//   x_c = [x̂; x_i],  A_c = [[A − BK_x − LC, −B k_i], [0, 0]],  B_c = [−L; 1],  C_c = [−K_x, −k_i]
// and B_r = [L; 0] when the observer is told the demand (two degrees of freedom: it sees y = r − e,
// and the demand enters the loop only through the integrator, so the reference response has no
// zeros of the observer); B_r = 0 gives the one-degree-of-freedom controller C(s) on e alone,
// whose observer sees −e. The loop gain C·G, so every margin, is the same for both.
// The design runs on the plant balanced by a diagonal state scaling (SLICOT TB01ID), so x̂ is in
// those scaled coordinates; the controller's input–output behaviour does not depend on them.
#pragma once

#include "aero/core/controllers.hpp"
#include "aero/core/lqr.hpp"
#include "aero/core/lti.hpp"

namespace aero {

struct LqiWeights {
  double output_weight{0.0};       ///< q_y on y² [1/unit(y)²].
  Matrix state_weight;             ///< Q_x on xᵀQ_x x, in the plant's own coordinates (n×n, ≥ 0), or empty.
  double integral_weight{1.0};     ///< q_i on x_i² = (∫(r − y)dt)² [1/(unit(y)²·s²)].
  double input_weight{1.0};        ///< ρ on u² [1/unit(u)²].
  double input_noise{1.0};         ///< σ_u², input-disturbance intensity [unit(u)²·s].
  double state_noise{1e-9};        ///< σ_x², on every state, relative to σ_u²·max|B|² [-].
  double measurement_noise{1.0};   ///< σ_y², measurement-noise intensity [unit(y)²·s].
  bool reference_to_observer{true};  ///< Two degrees of freedom (B_r = [L; 0]).
  /// Prescribed degree of stability (Anderson & Moore, "Optimal Control", §3.5): the Riccati
  /// equations are solved for A + a·I, so every pole of the full-state loop (regulator_decay) or of
  /// the observer error (observer_decay) has real part < −a; 0 = plain LQ [1/s]. A Kalman filter
  /// with little process noise leaves its poles near a lightly damped plant mode; the nominal
  /// linear loop never shows them (the error is unobservable from the reference), a plant that
  /// differs from the model rings at them for as long as they take to decay.
  double regulator_decay_per_s{0.0};
  double observer_decay_per_s{0.0};
};

struct LqiDesign {
  ControllerRealization controller;
  RiccatiSolution regulator;          ///< On the augmented state: K = [K_x, k_i], poles of the full-state loop.
  Matrix observer_gain;               ///< L (n×1).
  ComplexVector observer_poles;       ///< eig(A − LC).
};

/// The controller with a filter F_r(s) (SISO, proper) on the reference path only: it acts as if the
/// demand were r_f = F_r·r, with the error e_f = e + (r_f − r), so the loop gain — and every
/// margin — is unchanged while the reference response is shaped (e.g. notches at lightly damped
/// plant modes so that a demand step does not ring them). With filter states x_f:
///   x_f' = A_f x_f + B_f r,  r_f − r = C_f x_f + (D_f − 1) r,
///   [x_c; x_f]' = [[A, (B + B_r) C_f], [0, A_f]] [x_c; x_f] + [B; 0] e + [B (D_f − 1) + B_r D_f; B_f] r,
///   v = [C, (D + D_r) C_f] [x_c; x_f] + D e + (D (D_f − 1) + D_r D_f) r.
[[nodiscard]] ControllerRealization with_reference_filter(const ControllerRealization& controller,
                                                          const StateSpace& filter);

/// Notches at the plant's lightly damped modes, for with_reference_filter: for each complex pole
/// pair of `plant` with ζ < max_damping and ω in [min_frequency, max_frequency] rad/s,
/// (s² + 2ζω s + ω²)/(s² + 2·0.7·ω s + ω²) (unit DC gain; the plant's own ζ in the numerator, so
/// the pair is cancelled from the reference response), in series; empty when there is none.
[[nodiscard]] StateSpace mode_notch_filter(const StateSpace& plant, double max_damping, double min_frequency_rad_per_s,
                                           double max_frequency_rad_per_s);

/// TB01ID's diagonal scaling D of [A B; C 0] (x = D·x_b balances the plant: A_b = D⁻¹AD).
[[nodiscard]] Vector balancing_scaling(const StateSpace& plant);

/// `scaling`: the state coordinates x = D·x_b the design (and so the controller's observer) works
/// in; empty = the plant's own balancing_scaling. A schedule passes one D to every point so that
/// their controllers share coordinates and can be interpolated.
/// Throws std::invalid_argument for a plant that is not SISO, has feedthrough, or bad weights
/// (q_i, ρ, σ_y² must be > 0; q_y, σ_u² ≥ 0), and std::runtime_error (care's) when a Riccati
/// equation has no stabilising solution (e.g. a plant zero at s = 0: integral action cannot work).
[[nodiscard]] LqiDesign design_lqi(const StateSpace& plant, const LqiWeights& weights, const Vector& scaling = Vector());

}  // namespace aero
