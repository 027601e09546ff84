// Linear controllers as transfer functions C(s) = τ̃(s)/e(s) (MATLAB coefficient order).
//
//   pid           C = K·(k_p + k_i/s + k_d·N·s/(s + N))
//                   = K·[(k_p + k_d N) s² + (k_p N + k_i) s + k_i N] / (s² + N s)
//                 (parallel PID; the derivative is filtered by a first-order lag of bandwidth N,
//                  since a pure derivative is improper)
//   pid-pd        C = pid · (k_p2 + k_d2·N2·s/(s + N2)) = pid · [(k_p2 + k_d2 N2) s + k_p2 N2]/(s + N2)
//   notch         C = K·(s² + 2ζωs + ω²)/(s + p)²
//   double-notch  C = K·(s² + 2ζ₁ω₁s + ω₁²)(s² + 2ζ₂ω₂s + ω₂²) / ((s + p₁)²(s + p₂)²)
//   state-space   x_c' = A x_c + B e + B_r r,  v = K·(C x_c + D e + D_r r)  (e.g. from `activeaero design`;
//                 C(s) = K·(C(sI − A)⁻¹B + D) on the error, B_r/D_r the optional reference path)
//   scheduled     state-space controllers at several speeds, interpolated on the measured speed
// K carries the units of the loop (N·m of torque per N of traction error); the other parameters
// are dimensionless, or in s, 1/s or rad/s as their names say.
#pragma once

#include "aero/core/enum_names.hpp"
#include "aero/core/lti.hpp"

namespace aero {

/// controller.type: which C(s) closes the loop (kNone: open loop).
enum class ControllerType { kNone, kPid, kPidPd, kNotch, kDoubleNotch, kStateSpace, kScheduled };
/// The names of controller.type ("none", "pid", "pid-pd", "notch", "double-notch", "state-space",
/// "scheduled").
inline constexpr EnumTable<ControllerType, 7> kControllerTypeNames{{{"none", ControllerType::kNone},
                                                                    {"pid", ControllerType::kPid},
                                                                    {"pid-pd", ControllerType::kPidPd},
                                                                    {"notch", ControllerType::kNotch},
                                                                    {"double-notch", ControllerType::kDoubleNotch},
                                                                    {"state-space", ControllerType::kStateSpace},
                                                                    {"scheduled", ControllerType::kScheduled}}};
[[nodiscard]] inline std::string to_string(ControllerType type) {
  return std::string(name_of(kControllerTypeNames, type));
}

struct PidGains {
  double kp{1.0};                    ///< Proportional weight [-].
  double ki_per_s{0.0};              ///< Integral weight [1/s].
  double kd_s{0.0};                  ///< Derivative weight [s].
  double filter_rad_per_s{1000.0};   ///< Derivative filter bandwidth N [rad/s].
};

struct PdGains {
  double kp{1.0};                    ///< Proportional weight [-].
  double kd_s{0.0};                  ///< Derivative weight [s].
  double filter_rad_per_s{1000.0};   ///< Derivative filter bandwidth N [rad/s].
};

struct NotchStage {
  double damping{0.1};               ///< ζ of the complex zeros [-].
  double frequency_rad_per_s{10.0};  ///< ω of the complex zeros [rad/s].
  double pole_rad_per_s{10.0};       ///< p, the repeated real pole at −p [rad/s].
};

/// A controller given as matrices: the feedback path on e (SISO, proper) and the optional
/// reference path (B_r, D_r) of a two-degree-of-freedom design.
struct ControllerRealization {
  StateSpace feedback;            ///< A, B, C, D from e to v.
  Vector reference_input;         ///< B_r (n entries), or empty: none.
  double reference_feedthrough{0.0};  ///< D_r.
  /// C_r(s) = v/r through the reference path (zero for a one-degree-of-freedom controller).
  [[nodiscard]] TransferFunction reference_transfer_function() const;
  [[nodiscard]] bool two_degrees_of_freedom() const {
    return reference_input.size() > 0 || reference_feedthrough != 0.0;
  }
};

/// K·(A, B, C, D; B_r, D_r): checks the shapes (A n×n, B n×1, C 1×n, B_r empty or n×1) and that
/// every entry is finite; throws std::invalid_argument naming the matrix.
[[nodiscard]] ControllerRealization state_space_controller(double gain, const Matrix& a, const Matrix& b,
                                                           const Matrix& c, double d, const Matrix& br, double dr);

/// Each throws std::invalid_argument for non-finite values or a non-positive filter bandwidth,
/// frequency or pole.
[[nodiscard]] TransferFunction pid_controller(double gain, const PidGains& pid);
[[nodiscard]] TransferFunction pid_pd_controller(double gain, const PidGains& pid, const PdGains& pd);
[[nodiscard]] TransferFunction notch_controller(double gain, const NotchStage& stage);
[[nodiscard]] TransferFunction double_notch_controller(double gain, const NotchStage& first, const NotchStage& second);

}  // namespace aero
