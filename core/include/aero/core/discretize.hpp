// Continuous-to-discrete conversion of a linear controller (MATLAB's and python-control's c2d),
// for controllers that run as sampled-data code at t_k = k·T.
//
//   continuous   x' = A x + B u,          y = C x + D u
//   discrete     x[k+1] = Φ x[k] + Γ u[k], y[k] = C_d x[k] + D_d u[k]
//
// * ZOH (the input held over each sample interval, exact for a piecewise-constant input):
//     expm([[A, B], [0, 0]]·T) = [[Φ, Γ], [0, I]],  C_d = C,  D_d = D  (Van Loan; zoh_discretize).
// * Tustin (bilinear, s ← (2/T')·(z − 1)/(z + 1)), with T' = T without prewarping, or
//   T' = 2·tan(ω_p·T/2)/ω_p with prewarping at ω_p (then 2/T' = ω_p/tan(ω_p·T/2), so the discrete
//   frequency response equals the continuous one at ω_p exactly):
//     M = (I − A·T'/2)⁻¹,  Φ = M·(I + A·T'/2),  Γ = M·B·T',  C_d = C·M,  D_d = D + C·M·B·T'/2
//   (the generalised bilinear transform with α = ½, as scipy's cont2discrete 'bilinear').
// The 2-DOF reference path of a controller is a second input column: B = [B_c, B_r], D = [D_c, D_r].
#pragma once

#include "aero/core/enum_names.hpp"
#include "aero/core/lti.hpp"
#include "aero/core/types.hpp"

#include <string>

namespace aero {

/// controller.discretization: how a continuous controller becomes discrete-time code.
enum class Discretization { kZoh, kTustin };
/// The names of controller.discretization ("zoh", "tustin").
inline constexpr EnumTable<Discretization, 2> kDiscretizationNames{
    {{"zoh", Discretization::kZoh}, {"tustin", Discretization::kTustin}}};
[[nodiscard]] inline std::string to_string(Discretization method) {
  return std::string(name_of(kDiscretizationNames, method));
}

/// x[k+1] = Φ x[k] + Γ u[k],  y[k] = C x[k] + D u[k], sampled every `sample_time_s`.
struct DiscreteStateSpace {
  Matrix Phi;    ///< Φ, n×n.
  Matrix Gamma;  ///< Γ, n×m.
  Matrix C;      ///< C_d, p×n.
  Matrix D;      ///< D_d, p×m.
  double sample_time_s{0.0};  ///< T [s].
};

/// The discrete equivalent of `sys` at sample time `sample_time_s` > 0 [s]. `prewarp_rad_per_s`
/// ≥ 0 (0 = none) applies to Tustin only and must lie below the Nyquist frequency π/T. Throws
/// std::invalid_argument for a non-positive or non-finite T, a bad prewarp frequency, a prewarp
/// with ZOH, or I − A·T'/2 singular (A has an eigenvalue at 2/T').
[[nodiscard]] DiscreteStateSpace c2d(const StateSpace& sys, double sample_time_s, Discretization method,
                                     double prewarp_rad_per_s = 0.0);

/// H(e^{jωT}) = C_d (e^{jωT} I − Φ)⁻¹ Γ + D_d from input `input` to output `output`, at ω [rad/s].
[[nodiscard]] Complex discrete_frequency_response(const DiscreteStateSpace& sys, double omega_rad_per_s,
                                                  int output = 0, int input = 0);

/// The state-transition matrix of a sampled-data loop at the sample instants: the SISO plant
/// `plant` (continuous, input v held by a zero-order hold, output y, no feedthrough D) discretised
/// by ZOH at the controller's T, and the discrete controller (input 0: e = −H·y) in feedback:
///   [x_p; x_c][k+1] = [[Φ_p − Γ_p·D_d·H·C_p, Γ_p·C_d], [−Γ·H·C_p, Φ]]·[x_p; x_c][k].
/// The loop is asymptotically stable iff every eigenvalue lies inside the unit circle.
[[nodiscard]] Matrix sampled_loop_matrix(const StateSpace& plant, const DiscreteStateSpace& controller,
                                         double feedback_gain);

/// The largest |eigenvalue| of `transition` (the spectral radius; < 1: stable).
[[nodiscard]] double largest_eigenvalue_modulus(const Matrix& transition);

}  // namespace aero
