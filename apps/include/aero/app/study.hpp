// Which integrator should I trust, and which should I use? Two studies of the integration back
// ends on the configured scenario (open or closed loop, nonlinear and linear plant):
//
// * Work-precision: every applicable back end at every tolerance (rtol = atol = tol), scored by the
//   largest error of the `traction` signal (ΔF_f [N]) over the output grid against a reference
//   solution, and by its wall time (median of `repeats` in-process runs), steps, f and Jacobian
//   evaluations and rejected steps. The reference is `exact-lti` where it applies (the linear
//   plant in a loop without limits), otherwise `cvode-bdf` at rtol = atol = 1e-12. An independent
//   check run is compared with it — `odeint-rkf78` at 1e-12 against the CVODE reference (a
//   different method and error control: their difference estimates the reference's own error, and
//   errors below it are the reference's, not the back end's), or `cvode-bdf` at 1e-12 against
//   exact-lti (which shows how far even the tightest CVODE run is from exact).
// * Cross-check (`simulate --solver all`): every applicable back end at the configured tolerances,
//   and per output signal the largest discrepancy from the reference above.
//
// Applicable, as the back ends' capability records say (unsupported_reason): back ends that do not
// solve nonlinear problems (exact-lti) only to problems with a LinearStructure; back ends without
// event support not to problems with events (a torque limit adds events). The others are listed as
// skipped, with the reason.
//
// Fixed-step back ends (odeint-rk4) take a step instead of a tolerance. A tolerance tol maps to the
// step whose local error on the fastest mode of the problem equals tol: RK4's one-step error on
// x' = λx is |e^z − R(z)| ≈ |z|⁵/120 (z = hλ), so h = (120·tol)^(1/5) / ρ, with ρ the spectral
// radius of the Jacobian at the initial state (the loop at rest at trim). That is what an adaptive
// method asked for rtol = tol aims at per step, so the points are comparable.
#pragma once

#include "aero/app/config.hpp"
#include "aero/app/scenario.hpp"
#include "aero/core/integrator.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace aero::app {

/// The fixed step [s] standing for tolerance `tol` on a problem whose fastest mode is
/// `spectral_radius_per_s` [1/s]: h = (120·tol)^(1/5) / ρ (see above). Throws std::invalid_argument
/// for tol outside (0, 1) or ρ < 0; ρ = 0 (no dynamics) gives +inf (one step per output interval).
[[nodiscard]] double fixed_step_for_tolerance(double tolerance, double spectral_radius_per_s);

/// Spectral radius max|λ(∂f/∂x)| [1/s] of `problem` at (t0, x0); the exact Jacobian when the problem
/// has one, central differences otherwise.
[[nodiscard]] double spectral_radius(const OdeProblem& problem, double t0, VectorConstRef x0);

/// ∂f/∂x of `problem` at (t0, x0): the exact Jacobian when the problem has one, central
/// differences h_j = ε^(1/3)·max(1, |x_j|) otherwise (exact to rounding for a linear problem).
[[nodiscard]] Matrix state_jacobian(const OdeProblem& problem, double t0, VectorConstRef x0);

/// A back end left out of a study, and why.
struct SkippedBackend {
  std::string solver;
  std::string reason;
};

/// One back end at one tolerance.
struct WorkPrecisionPoint {
  std::string solver;
  double tolerance{0.0};     ///< rtol = atol [-]; for fixed-step back ends the nominal tolerance mapped to fixed_step_s.
  double fixed_step_s{0.0};  ///< The step used by a fixed-step back end [s]; 0 for adaptive ones.
  bool ok{true};             ///< false: the run failed; `failure` says where and why.
  std::string failure;       ///< The IntegrationError message (t, h, flag) when !ok.
  double error_N{0.0};       ///< max |traction − reference| over the output grid [N].
  double wall_time_s{0.0};   ///< Median over the repeats of the time spent in the back end [s].
  long steps{0};             ///< Accepted steps (exact-lti: output intervals).
  long rhs_evals{0};
  long jacobian_evals{0};
  long rejected_steps{0};    ///< Error-test failures.
};

/// The study for one plant.
struct WorkPrecisionPlant {
  std::string plant;                 ///< "nonlinear" or "linear".
  std::string reference;             ///< e.g. "cvode-bdf (rtol = atol = 1e-12)" or "exact-lti".
  bool reference_exact{false};       ///< The reference is exact (an exact_for_lti back end): error 0 by construction.
  std::string reference_check;       ///< The independent check run (see above).
  /// max |traction_check − traction_reference| [N]; NaN if the check run failed. For a CVODE
  /// reference, the estimate of its own error; for exact-lti, the check run's error.
  double reference_check_difference_N{0.0};
  double spectral_radius_per_s{0.0};  ///< ρ used for the fixed-step mapping.
  std::vector<WorkPrecisionPoint> points;  ///< In registry order, tolerances in the given order.
  std::vector<SkippedBackend> skipped;
};

struct WorkPrecisionStudy {
  std::string signal{"traction"};  ///< The signal errors are measured on.
  std::string unit{"N"};
  std::vector<double> tolerances;
  int repeats{1};
  bool closed_loop{false};
  std::vector<WorkPrecisionPlant> plants;  ///< nonlinear, then linear.
};

/// Runs the work-precision study on both plants of the configured scenario. `tolerances` must be
/// non-empty, each in (0, 1); `repeats` ≥ 1. Throws std::invalid_argument for bad arguments,
/// ConfigError for a bad scenario, IntegrationError if the reference run fails (a back end that
/// fails is recorded as a failed point instead).
[[nodiscard]] WorkPrecisionStudy run_work_precision(const Config& config, const std::vector<double>& tolerances,
                                                    int repeats);

/// `work_precision.csv`: one row per (plant, back end, tolerance), with a header row naming each
/// column and its unit.
[[nodiscard]] std::string work_precision_csv(const WorkPrecisionStudy& study);
/// `work_precision.json`: the study, the references and library versions (no NaN: null instead).
[[nodiscard]] nlohmann::json work_precision_json(const WorkPrecisionStudy& study);
/// A terminal table, one block per plant.
[[nodiscard]] std::string format_work_precision(const WorkPrecisionStudy& study);

/// Writes work_precision.csv, work_precision.json and work_precision.png (log–log error against
/// wall time, one line per back end, one panel per plant; gnuplot, pngcairo) into `directory`,
/// all or nothing (OutputFileSet). Returns an empty string, or why there is no PNG (gnuplot
/// missing or failed: the CSV and JSON are still written). Throws std::runtime_error on an I/O error.
[[nodiscard]] std::string write_work_precision(const WorkPrecisionStudy& study, const std::filesystem::path& directory);

/// Largest discrepancy of one output signal from the reference run.
struct SignalDiscrepancy {
  std::string signal;   ///< Stem, e.g. "traction".
  std::string unit;
  double max_abs{0.0};  ///< max |x − x_reference| over the grid [unit].
  double relative{0.0}; ///< max_abs / max |x_reference| (0 when the reference signal is 0).
  std::string solver;   ///< In CrossCheckPlant::worst: the back end it belongs to.
};

struct CrossCheckRun {
  std::string solver;
  bool ok{true};
  std::string failure;                      ///< IntegrationError message when !ok.
  double fixed_step_s{0.0};                 ///< The step of a fixed-step back end [s].
  IntegratorStats stats;
  std::vector<SignalDiscrepancy> signals;   ///< One per output signal, in the scenario's order.
};

struct CrossCheckPlant {
  std::string plant;
  std::string reference;                    ///< As in WorkPrecisionPlant.
  std::vector<CrossCheckRun> runs;          ///< Every applicable back end, registry order.
  std::vector<SkippedBackend> skipped;
  std::vector<SignalDiscrepancy> worst;     ///< Per signal: the largest over the successful runs.
};

struct CrossCheck {
  double rtol{0.0};  ///< The configured tolerances every back end ran at.
  double atol{0.0};
  std::vector<CrossCheckPlant> plants;      ///< In the order nonlinear, linear (those selected).
};

/// Runs the configured scenario on every applicable back end at the configured tolerances (a
/// fixed-step back end at solver.fixed_step, or, when that is 0, at the step mapped from rtol) and
/// compares each output signal with the reference run. Failed back ends are recorded, not thrown;
/// throws IntegrationError only if the reference run fails.
[[nodiscard]] CrossCheck cross_check(const Config& config, PlantSelection plants);

[[nodiscard]] nlohmann::json cross_check_json(const CrossCheck& check);
/// A terminal table per plant: each back end's largest discrepancy per signal, then the worst.
[[nodiscard]] std::string format_cross_check(const CrossCheck& check);

}  // namespace aero::app
