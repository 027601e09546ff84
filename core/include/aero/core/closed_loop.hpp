// A single-loop feedback system around any plant, as one initial-value problem.
//
//   r(t) ──F──►(+)── e ──► C(s) ── v ──► u = u_trim + v·e_c ──► plant ──┬── y = g_m(x, u) − y_trim
//              (−)▲                                                      │
//                 └──────────────────────── H ◄─────────────────────────┘
//   e = F·r − H·y,  controller  x_c' = A_c x_c + B_c e + B_r r,  v = C_c x_c + D_c e + D_r r,
// (optionally v := k(r, s)·v + ff(t, r): an input gain, and a feed-forward of known signals),
// with plant and controller states in one vector z = [x; x_c], so any integrator solves the loop.
// An optional limit clamps the applied input, u_c = clamp(u_trim,c + v, min, max), with a choice
// of anti-windup for the controller's states, and events at the saturation boundaries.
// The plant's measured output must not depend directly on the controlled input (no algebraic
// loop): this is checked when the loop is built. The exact Jacobian of the loop is assembled from
// the plant's exact Jacobians when it has them:
//   ∂z'/∂z = [[f_x + f_u·e_c·D_c·(−H·g_x), f_u·e_c·C_c], [B_c·(−H·g_x), A_c]].
// A linear plant (Plant::is_linear) gives a linear loop whose LinearStructure (input r) is set for
// exact back ends. The plant's own events (hard stops) are the loop's too, after the limit events;
// its signals are reported with the loop's controller_output and error after its leading ones.
//
// Sampled data (LoopSpec::sample_time_s = T > 0): the controller runs as discrete-time code at
// t_k = k·T, c2d of (A_c, [B_c, B_r], C_c, [D_c, D_r]) by ZOH or Tustin (discretize.hpp):
//   v[k] = C_d x_c[k] + D_d·[e(t_k); r(t_k)],  x_c[k+1] = Φ x_c[k] + Γ·[e(t_k); r(t_k)],
// and v is held (zero-order hold) until t_{k+1}. z = [x; x_c; v_held]: the discrete state and the
// held output are states with zero derivative between samples, updated by the problem's
// SampledUpdate, at which every back end stops and restarts (Integrator::integrate). A scheduled
// controller is interpolated at the sample's speed and discretised there. The limit clamps v_held
// (it changes only at samples, so no limit events); anti-windup modes are not supported sampled.
//
// The loop is a class with explicit state (ClosedLoopSystem in closed_loop.cpp: the clamp modes,
// the plant with its modes, the work buffers are members); the problem owns it, so copies of the
// problem are independent and can run on several threads.
#pragma once

#include "aero/core/controllers.hpp"
#include "aero/core/discretize.hpp"
#include "aero/core/enum_names.hpp"
#include "aero/core/linearize.hpp"
#include "aero/core/lti.hpp"
#include "aero/core/ode_problem.hpp"
#include "aero/core/plant.hpp"

#include <functional>
#include <memory>
#include <optional>
#include <vector>
#include <string>
#include <utility>

namespace aero {

/// What the controller's states do while the actuator saturates.
enum class AntiWindup {
  kNone,             ///< Nothing: the controller integrates the full error (winds up).
  kClamp,            ///< Conditional integration: x_c' = 0 while the actuator is saturated.
  kBackCalculation,  ///< x_c' = A_c x_c + B_c·(e + k_aw·(u_sat − u)), k_aw = 1/D_c (Hanus conditioning:
                     ///< the controller tracks the applied input; needs a biproper controller, D_c ≠ 0).
};
/// The names of controller.anti_windup ("none", "clamp", "back-calculation").
inline constexpr EnumTable<AntiWindup, 3> kAntiWindupNames{{{"none", AntiWindup::kNone},
                                                            {"clamp", AntiWindup::kClamp},
                                                            {"back-calculation", AntiWindup::kBackCalculation}}};
[[nodiscard]] inline std::string to_string(AntiWindup mode) { return std::string(name_of(kAntiWindupNames, mode)); }

/// Gain scheduling: the controller's matrices (A_c, B_c, C_c, D_c, B_r, D_r) interpolated
/// linearly in one plant input — the measured speed, say — between design points, and held
/// beyond the first and the last. Interpolating matrices is meaningful only when every point's
/// controller is written in the same state coordinates (`activeaero design --speeds` designs them
/// so). The loop's matrices then change with the scheduling variable at every evaluation.
struct ControllerSchedule {
  int input{0};                                  ///< The plant input that schedules.
  double offset{0.0};                            ///< Its value is u[input] + offset (a linear plant's inputs are deviations).
  std::vector<double> points;                    ///< Strictly increasing values of the variable.
  std::vector<ControllerRealization> controllers;  ///< One per point, all of one size.
};

/// The controller as c2d sees it: (A_c, [B_c, B_r], C_c, [D_c, D_r]), inputs e then r.
[[nodiscard]] StateSpace two_input_controller(const ControllerRealization& controller);

/// Input-gain compensation scheduled on the demand: the controller's output is multiplied by
/// k(r) > 0, piecewise linear in the reference r and held beyond the table's ends — the inverse of
/// the plant's DC gain at the operating point the demand asks for (G0 falls as the flap moves
/// toward its lift maximum), so the loop keeps the linear design's gain at every demand. k(0) = 1
/// keeps the linearised loop at the trim, and every margin, unchanged. (Scheduled on r, not on the
/// measured flap angle: k(α)·v would add a torque k'(α)·v·δα, a negative stiffness on the flap.)
struct InputGainTable {
  /// k(r) at one value of the schedule's variable.
  struct Row {
    std::vector<double> points;  ///< Strictly increasing values of r (units of the reference).
    std::vector<double> gains;   ///< k at each point, > 0.
    [[nodiscard]] double at(double r) const;
  };
  std::vector<Row> rows;  ///< One row, or one per schedule point.
  /// Empty (one row, whatever the schedule's variable), or the values of the controller
  /// schedule's variable (LoopSpec::schedule, e.g. the measured speed) at which the rows hold,
  /// strictly increasing: k(r, s) is linear in s between the bracketing rows (each linear in r),
  /// held beyond the end rows. The demand a flap angle delivers grows with v², so a table built at
  /// one speed over-compensates at a higher one.
  std::vector<double> schedule_points;
  [[nodiscard]] double at(double r, double schedule_value = 0.0) const;
  /// The table at one value of the schedule's variable, as a single row on the union of the rows'
  /// points (k(r, s) is piecewise linear in r between them, so the row reproduces it exactly).
  [[nodiscard]] InputGainTable held_at(double schedule_value) const;
};

/// The scheduled controller at one value of its variable (as the loop interpolates it).
[[nodiscard]] ControllerRealization controller_at(const ControllerSchedule& schedule, double value);

struct LoopSpec {
  /// The plant (cloned into the loop, so one prototype can serve many loops); exact Jacobians
  /// used when it has them, its events (hard stops) and signals passed through.
  std::shared_ptr<const Plant> plant;
  Vector x_trim;                   ///< Plant state at the operating point.
  Vector u_trim;                   ///< Plant inputs at the operating point.
  int control_input{0};            ///< Plant input driven by the controller.
  int measured_output{0};          ///< Plant output fed back.
  double output_trim{0.0};         ///< y_m at the operating point; the loop regulates y_m − y_trim.
  StateSpace controller;           ///< SISO and proper (use to_state_space of a TransferFunction).
  /// Optional two-degree-of-freedom terms: the reference also enters the controller directly,
  /// x_c' = A_c x_c + B_c e + B_r r,  v = C_c x_c + D_c e + D_r r (e.g. an observer that is told
  /// the demand). Empty B_r and D_r = 0: the one-degree-of-freedom loop, C(s) acting on e alone.
  /// The loop gain H·C·G, and so every margin, is the same either way.
  Vector controller_reference_input;
  double controller_reference_feedthrough{0.0};
  /// Optional: a scheduled controller instead of `controller` (and its 2-DOF terms), which are
  /// then ignored. Not with back-calculation anti-windup (k_aw = 1/D_c would vary).
  std::optional<ControllerSchedule> schedule;
  /// Optional input-gain compensation of the controller's output, scheduled on r.
  std::optional<InputGainTable> input_gain;
  /// Optional feed-forward ff(t, r) added to the controller's output after the input gain and
  /// before the limit [units of the controlled input, a deviation from u_trim]: a function of
  /// time and the reference only (e.g. of the exogenous inputs' known course, as a model-based
  /// speed feed-forward is), so it adds nothing to the loop's Jacobian. Sampled, it is evaluated
  /// at the sample instants and held with the controller's output, extrapolated to the middle of
  /// the hold from its last two samples, ff(t_k) + ½·(ff(t_k) − ff(t_k − T)) (a zero-order hold
  /// delays a ramp by T/2). Must be stateless.
  std::function<double(double t, double r)> feedforward;
  double prefilter{1.0};           ///< F.
  double feedback_gain{1.0};       ///< H.
  std::function<double(double t)> reference;  ///< r(t).
  /// Optional exogenous inputs: writes the plant inputs other than `control_input` at time t
  /// (e.g. speed and road); empty = they stay at u_trim. For a linear plant, deviations. Must be
  /// stateless (copies of the loop call it from several threads).
  std::function<void(double t, VectorRef u)> exogenous;
  /// Optional limits [min, max] on the controlled plant input (absolute, e.g. motor torque [N·m]).
  std::optional<std::pair<double, double>> input_limits;
  AntiWindup anti_windup{AntiWindup::kNone};
  /// Sampled-data controller: sample time T [s] (0 = continuous), its discretisation and the
  /// Tustin prewarp frequency [rad/s] (0 = none).
  double sample_time_s{0.0};
  Discretization discretization{Discretization::kZoh};
  double prewarp_rad_per_s{0.0};
  /// Add events at the saturation boundaries, so that the integrator restarts at each kink and
  /// the entries and exits are logged (needs a back end that supports events).
  bool limit_events{true};
};

/// Loop signals at (t, z): reference r, error e, controller output v (before and after the
/// limit), measured deviation y.
struct LoopSignals {
  double reference;
  double error;
  double controller_output;  ///< v before the limit.
  double applied_output;     ///< v after the limit (= controller_output when not saturated).
  double measured;
  bool saturated;
};

struct ClosedLoop {
  /// z' = F(t, z). The problem owns the loop (ClosedLoopSystem): copies are independent.
  OdeProblem problem;
  Vector z0;            ///< [x_trim; 0] ([x_trim; 0; 0] sampled: the held output last).
  int n_plant{0};
  int n_controller{0};  ///< The controller's states (sampled: its discrete states and v_held).
  using Signals = LoopSignals;
  /// The loop signals at (t, z), from the loop the problem owns.
  [[nodiscard]] LoopSignals signals(double t, VectorConstRef z) const;
};

/// Throws std::invalid_argument for inconsistent sizes, a non-SISO or improper controller, a
/// missing reference, or a direct feedthrough from the controlled input to the measured output;
/// sampled, for a bad sample time or prewarp frequency and for anti-windup other than none.
[[nodiscard]] ClosedLoop make_closed_loop(const LoopSpec& spec);

/// T(s) = F·C·G/(1 + H·C·G) of a SISO plant G and controller C, normalised.
[[nodiscard]] TransferFunction closed_loop_transfer_function(const TransferFunction& controller,
                                                             const TransferFunction& plant, double prefilter,
                                                             double feedback_gain);

/// The same with a two-degree-of-freedom controller: v = C(s)·e + C_r(s)·r, so
/// T(s) = G·(F·C + C_r)/(1 + H·C·G); C_r = 0 gives the one above.
[[nodiscard]] TransferFunction closed_loop_transfer_function(const TransferFunction& controller,
                                                             const TransferFunction& reference_path,
                                                             const TransferFunction& plant, double prefilter,
                                                             double feedback_gain);

/// The steady state a closed-loop run is heading for, for its step metrics.
struct FinalValue {
  double value{0.0};
  bool from_equilibrium{false};  ///< True: the loop's equilibrium; false: the last sample.
};
/// y_final of a run whose last state is z_end at t_end: the loop's equilibrium under the (by then
/// constant) reference, found by Newton on the right-hand side from z_end, when it is locally
/// stable and its output lies within 25 % of the response's peak |y| of the last sample (a
/// runaway has far-away equilibria that mean nothing for the response); else the last sample.
/// `output(z)` is the response at state z, `samples` the response on the grid.
[[nodiscard]] FinalValue final_value(const OdeProblem& problem, double t_end, VectorConstRef z_end,
                                     const std::function<double(VectorConstRef z)>& output,
                                     const std::vector<double>& samples);

/// T(0) of the linear loop F·C·G/(1 + H·C·G) without the prefilter (F = 1), from the polynomials,
/// so integrators in C (C(0) = ∞) are handled: T(0) = 1/H then.
[[nodiscard]] double closed_loop_dc_gain(const TransferFunction& controller, const TransferFunction& plant,
                                         double feedback_gain);

}  // namespace aero
