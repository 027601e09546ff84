// How far can you trust the linear model? A sweep over any numeric configuration keys (amplitude,
// operating point, speed, parameters). At every grid point the plant is trimmed and re-linearised
// at THAT point's operating point (make_setup), the configured loop (or open-loop step) runs on the
// nonlinear plant and on that linearisation, and the point records:
//   * the error e(t) = y_nonlinear(t) − y_linear(t) of the additional traction ΔF_f [N]:
//     max |e|, RMS e, and the relative error 100·max|e|/|r| [%] (closed loop, r the demand) or
//     100·max|e|/max|y_linear| (open loop); the steady-state difference y_final,nl − y_final,lin;
//   * both stepinfo sets (closed loop) and their differences;
//   * the stability of the loop linearised there: max Re λ of the linear loop's state matrix at
//     trim (closed loop: plant + controller; open loop: the plant);
//   * whether the nonlinear run diverged (point_diverged);
//   * for the seed plant, the difference between the numerical and the closed-form linearisation.
// Status: ok | linear-unstable | nonlinear-diverged | trim-failed | solver-failed, with a message.
// A failing point is recorded and the study goes on.
//
// The validity envelope: along each swept axis, from the base point, the first value at which the
// study metric (default relative_error_pct) exceeds the threshold, the nonlinear run diverges, a
// point fails, or the linearised loop becomes unstable, refined by bisection between the last
// good and the first bad value until the bracket is within kEnvelopeRelativeTolerance of the
// value. The walk along axis k starts at the base configuration's value of key k (evaluated when
// it is not a grid value; the nearest end of the sweep when it lies outside), with the other swept
// keys at their grid values nearest the base; it visits the axis's values in increasing order.
//
// Small-amplitude self-check: along the amplitude axis (scenario.demand_step_N in closed loop,
// scenario.torque_step_N_m in open loop) the least-squares slope of log max|e| against
// log |amplitude| over the (up to) kSmallAmplitudePoints smallest non-zero amplitudes; a smooth
// plant gives 2 (the error of a linearisation is second order), the relative error 1.
#pragma once

#include "aero/app/config.hpp"
#include "aero/core/range_monitor.hpp"
#include "aero/app/sweep_spec.hpp"
#include "aero/core/step_metrics.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace aero::app {

/// Bisection of an envelope bound stops when |hi − lo| ≤ this · max(|lo|, |hi|) (0.1 %).
inline constexpr double kEnvelopeRelativeTolerance = 1e-3;
/// Points the small-amplitude exponent is fitted over (the smallest non-zero amplitudes).
inline constexpr std::size_t kSmallAmplitudePoints = 4;

enum class PointStatus { kOk, kLinearUnstable, kNonlinearDiverged, kTrimFailed, kSolverFailed };
[[nodiscard]] std::string to_string(PointStatus status);  ///< "ok", "linear-unstable", …
[[nodiscard]] PointStatus parse_point_status(const std::string& name);

/// The metrics `--metric` may name (all in %); relative_error_pct is the default.
[[nodiscard]] const std::vector<std::string>& study_metric_names();

/// One evaluated point of the study (a grid point or a bisection point).
inline constexpr double kNaNMargin = std::numeric_limits<double>::quiet_NaN();

struct StudyPoint {
  std::size_t index{0};               ///< Grid point number (sweep_spec.hpp); bisection points: none.
  std::vector<double> values;         ///< The swept keys' values, one per axis.
  PointStatus status{PointStatus::kOk};
  std::string message;                ///< Why the status is what it is ("" when ok).
  double max_abs_error_N{0.0};
  double rms_error_N{0.0};
  double relative_error_pct{0.0};     ///< NaN when there is nothing to normalise by (zero demand).
  double rms_relative_error_pct{0.0};
  double steady_state_difference_N{0.0};
  double steady_state_difference_pct{0.0};
  double linear_max_pole_real_per_s{0.0};
  double nonlinear_peak_alpha_rad{0.0};
  double nonlinear_min_alpha_rad{0.0};
  /// Seed plant: max over coefficients of |numerical − closed form| / max|closed form| of the
  /// monic G(s) = ΔF_f/τ̃ at this point's trim; NaN when the plant has no closed form.
  double closed_form_difference{0.0};
  std::optional<StepInfo> nonlinear;  ///< Closed loop: stepinfo of ΔF_f on each plant.
  std::optional<StepInfo> linear;
  /// Closed loop: the worst margins (MATLAB margin, core/frequency_response.hpp loop_margins) of
  /// the loop linearised here, L = H·C(s)·G(s) with G = ΔF_f/τ̃ at this point's trim: gain margin
  /// as a ratio (Inf: no phase crossover), phase margin [deg] and delay margin [s] (Inf: no gain
  /// crossover); NaN in open loop or when the point's trim fails.
  double linear_gain_margin{kNaNMargin};
  double linear_phase_margin_deg{kNaNMargin};
  double linear_delay_margin_s{kNaNMargin};

  /// The study metric `name` (study_metric_names()) of this point [%].
  [[nodiscard]] double metric(const std::string& name) const;
};

/// A point is nonlinear-diverged when its nonlinear run left the model's validity, as the
/// physical-range monitors (core/range_monitor.hpp, models::physical_ranges: the rules `simulate`
/// warns and --strict stops by) say: `warnings` are the run's (on the output grid, or at the
/// state where its integration stopped); `failure` the solver's message when it stopped. Returns
/// the message naming the first diverging violation (and the failure that followed), or "" when
/// none diverges: a solver failure inside the valid range is a solver failure, not a divergence.
[[nodiscard]] std::string point_diverged(const std::vector<RangeWarning>& warnings, const std::string& failure);

/// What the study needs beyond the grid.
struct StudySpec {
  std::vector<SweepAxis> axes;
  double threshold_pct{5.0};
  std::string metric{"relative_error_pct"};
  Shard shard;
};

/// One end of the envelope along one axis.
struct EnvelopeBound {
  std::optional<double> value;    ///< The crossing (midpoint of the final bracket); empty: none in the sweep.
  std::string reason;             ///< "error" or "unstable" (empty without a crossing).
  double inside{0.0};             ///< Final bracket: the last value inside the envelope …
  double outside{0.0};            ///< … and the first outside.
  std::string detail;             ///< What happened at `outside` (status and metric).
  int bisection_steps{0};
};

struct EnvelopeAxis {
  std::string key;
  std::string unit;
  double base{0.0};               ///< Where the walk along this axis starts.
  EnvelopeBound lower, upper;
  std::optional<std::string> base_outside;  ///< Set when the base point itself is outside (no bounds).
};

struct Envelope {
  double threshold_pct{5.0};
  std::string metric;
  std::vector<EnvelopeAxis> axes;
};

struct LinearizationStudy {
  StudySpec spec;
  Config base;
  bool closed_loop{false};
  std::vector<StudyPoint> points;  ///< The grid points of this shard, by index.
  std::optional<Envelope> envelope;  ///< Only for the whole grid (not for a shard).
  std::optional<double> small_amplitude_exponent;  ///< Of max|e|; empty when the sweep gives none.
  std::vector<std::size_t> small_amplitude_points; ///< The points it was fitted over.
};

/// Progress and journaling hooks of run_points (both may be empty).
struct StudyCallbacks {
  std::function<void(const StudyPoint&)> finished;   ///< After each point, from its worker thread (must be thread-safe).
  std::function<void(std::size_t done, std::size_t total)> progress;
};

/// Validates the spec and every point's configuration against `base` (a bad point value is a
/// ConfigError before anything runs; a bad threshold or metric std::invalid_argument) and returns
/// the point numbers of this shard, in grid order.
[[nodiscard]] std::vector<std::size_t> study_points(const Config& base, const StudySpec& spec);

/// Evaluates one point (never throws for a failing point: the status says what failed; throws
/// aero::Interrupted when a stop was requested).
[[nodiscard]] StudyPoint evaluate_point(const Config& config, std::size_t index, const std::vector<double>& values);

/// Runs the grid points `points` (point_config(base, …) each) that `done` does not already hold,
/// on `jobs` threads, and returns all of them by point number. Results do not depend on `jobs`.
/// Stops early, returning what finished, when interrupt_requested() (the caller checks it).
[[nodiscard]] std::vector<StudyPoint> run_points(const Config& base, const StudySpec& spec,
                                                 const std::vector<std::size_t>& points, std::vector<StudyPoint> done,
                                                 int jobs, const StudyCallbacks& callbacks = {});

/// Completes a study of the whole grid: envelope (bisection, `jobs` threads) and exponent.
void finish_study(LinearizationStudy& study, int jobs);
/// The small-amplitude exponent of a study's points (see above).
void fit_small_amplitude(LinearizationStudy& study);

/// Outputs, as named by the issue: points.csv, points.json, summary.json, envelope.json.
[[nodiscard]] std::string points_csv(const LinearizationStudy& study);
[[nodiscard]] nlohmann::json points_json(const LinearizationStudy& study);
[[nodiscard]] nlohmann::json summary_json(const LinearizationStudy& study);
[[nodiscard]] nlohmann::json envelope_json(const Envelope& envelope);
/// A point as JSON and back (bit-exact: the journal and merge read points back through these).
[[nodiscard]] nlohmann::json point_json(const StudyPoint& point, const std::vector<SweepAxis>& axes);
[[nodiscard]] StudyPoint point_from_json(const nlohmann::json& j, const std::vector<SweepAxis>& axes);
/// The identity of a study's points (sweep + configuration + shard): the journal header.
[[nodiscard]] nlohmann::json study_identity(const Config& base, const StudySpec& spec);

/// The console lines of the envelope ("linear model within 5 % for … ≤ … N").
[[nodiscard]] std::string envelope_text(const Envelope& envelope);
[[nodiscard]] std::string study_text(const LinearizationStudy& study);

/// Writes the study's files into `directory`, all or nothing; returns why a plot is missing ("").
[[nodiscard]] std::string write_study(const LinearizationStudy& study, const std::filesystem::path& directory);
/// Reads shard directories written by write_study and combines them into the unsharded study.
/// Throws std::runtime_error naming the directory that does not fit (different study, missing or
/// duplicated shard).
[[nodiscard]] LinearizationStudy merge_shards(const std::vector<std::filesystem::path>& directories);

/// The plots (gnuplot): 1-D relative error against the swept value; 2-D heat map. Returns "" or
/// why no plot was made. `png` is the staged path; the script is written beside it.
[[nodiscard]] std::string plot_study(const LinearizationStudy& study, const std::filesystem::path& png);
/// The PNG's file name for this study ("relative_error.png", "relative_error_map.png", "" for > 2 axes).
[[nodiscard]] std::string study_plot_name(const LinearizationStudy& study);

/// `activeaero study linearization` options, as parsed by the CLI.
struct LinearizationCommand {
  std::vector<std::string> config_files;  ///< -c, in order (later override earlier).
  std::vector<std::string> assignments;
  std::vector<std::string> sweeps;
  double threshold_pct{5.0};
  std::string metric{"relative_error_pct"};
  int jobs{0};             ///< 0 = std::thread::hardware_concurrency().
  std::string shard;       ///< "" = the whole grid.
  bool resume{false};
  std::string out_dir;
  bool json{false};
};
/// Runs the command: validates, journals, runs, writes, prints. Returns the exit status
/// (130/143 when stopped by SIGINT/SIGTERM, with where it stopped and how to resume on stderr).
/// Throws ConfigError / std::invalid_argument for bad input (before anything is written).
int run_linearization_command(const LinearizationCommand& command);
/// `activeaero study merge DIR… -o OUT [--json]`.
int run_merge_command(const std::vector<std::string>& directories, const std::string& out_dir, bool json);

}  // namespace aero::app
