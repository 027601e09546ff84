// The linearisation-error study: points, the thread pool, the envelope and the self-checks.
// Outputs are in linearization_study_output.cpp, the plots in linearization_study_plots.cpp.
#include "aero/app/linearization_study.hpp"
#include "source_helpers.hpp"

#include "aero/app/parallel.hpp"

#include "aero/app/interrupt.hpp"
#include "aero/app/scenario.hpp"
#include "aero/app/study.hpp"
#include "aero/core/frequency_response.hpp"
#include "aero/core/integrator.hpp"
#include "aero/core/ode_system.hpp"
#include "aero/models/seed_plant.hpp"
#include "aero/models/vehicle_system.hpp"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace aero::app {
namespace {

constexpr std::pair<PointStatus, const char*> kStatusNames[] = {
    {PointStatus::kOk, "ok"},
    {PointStatus::kLinearUnstable, "linear-unstable"},
    {PointStatus::kNonlinearDiverged, "nonlinear-diverged"},
    {PointStatus::kTrimFailed, "trim-failed"},
    {PointStatus::kSolverFailed, "solver-failed"},
};

/// A pole counts as unstable when Re λ > √ε·ρ (ρ the spectral radius of the loop's state matrix):
/// eigenvalues of a matrix of norm ρ are only known to about ε·ρ·cond, so an undamped mode
/// (the seed's open-loop flap at ±49.7j) lands at ±1e-14 either side of the axis; √ε·ρ lies far
/// above that noise and far below any damping a design relies on (the report's closest closed-loop
/// pole has Re λ = −1.3e-3 1/s, ρ ≈ 10³ 1/s, so the bound is 1.5e-5 1/s).
const double kUnstablePoleRelative = std::sqrt(std::numeric_limits<double>::epsilon());


/// Set-ups shared between points that differ only in what make_setup does not read: the
/// closed-loop demand (only r(t), rebuilt per point), the horizon, the output grid, the solver,
/// and — without a torque limit, which is the only thing it is checked against — the open-loop
/// torque step. Thread-safe; a set-up is made outside the lock (two threads may both make the same
/// one; they are identical, and the first stored is kept).
class SetupCache {
 public:
  std::shared_ptr<const ScenarioSetup> get(const Config& config) {
    nlohmann::json key = to_json(config);
    key["scenario"].erase("demand_step_N");
    key["scenario"].erase("t_end_s");
    key["scenario"].erase("output_step_s");
    if (!(config.actuator.torque_limit_N_m > 0.0)) key["scenario"].erase("torque_step_N_m");
    key.erase("solver");
    const std::string text = key.dump();
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      const auto it = setups_.find(text);
      if (it != setups_.end()) return it->second;
    }
    auto made = std::make_shared<const ScenarioSetup>(make_setup(config));
    const std::lock_guard<std::mutex> lock(mutex_);
    return setups_.emplace(text, std::move(made)).first->second;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const ScenarioSetup>> setups_;
};

/// Largest real part of the eigenvalues of ∂f/∂x of `problem` at (t0, x0) [1/s], and ρ = max |λ|.
std::pair<double, double> max_pole_real(const OdeProblem& problem, double t0, VectorConstRef x0) {
  const Matrix J = state_jacobian(problem, t0, x0);
  if (!J.allFinite()) return {kNaN, kNaN};
  const Eigen::EigenSolver<Matrix> eig(J, false);
  return {eig.eigenvalues().real().maxCoeff(), eig.eigenvalues().cwiseAbs().maxCoeff()};
}

/// max_i |a_i − b_i| / max_i |b_i| of two coefficient vectors aligned at their constant terms.
double coefficient_difference(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = std::max(a.size(), b.size());
  double diff = 0.0;
  double scale = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ai = i < a.size() ? a[a.size() - 1 - i] : 0.0;
    const double bi = i < b.size() ? b[b.size() - 1 - i] : 0.0;
    diff = std::max(diff, std::abs(ai - bi));
    scale = std::max(scale, std::abs(bi));
  }
  return scale > 0.0 ? diff / scale : diff;
}

/// Closed loop: the worst margins of L = H·C(s)·G(s) linearised at this point's trim.
void set_margins(const ScenarioSetup& setup, StudyPoint& p) {
  if (!setup.closed_loop || !setup.controller) return;
  const TransferFunction plant =
      setup.linearization.system.to_transfer_function(models::vehicle::kTractionDelta, models::vehicle::kTorqueCommand);
  TransferFunction loop = series(*setup.controller, plant);
  for (double& c : loop.num) c *= setup.feedback_gain;
  const LoopMargins m = loop_margins(loop);
  p.linear_gain_margin = m.gain_margin;
  p.linear_phase_margin_deg = m.phase_margin_deg;
  p.linear_delay_margin_s = m.delay_margin_s;
}

/// Seed plant: the numerical linearisation's G(s) against the closed form (models/seed_plant.hpp).
double closed_form_difference(const Config& config, const ScenarioSetup& setup) {
  if (!models::is_seed_equivalent(config.plant)) return kNaN;
  const TransferFunction numerical =
      setup.linearization.system.to_transfer_function(models::vehicle::kTractionDelta, models::vehicle::kTorqueCommand)
          .normalized();
  const TransferFunction exact = models::seed_closed_form(config.plant.base).plant.normalized();
  return std::max(coefficient_difference(numerical.num, exact.num), coefficient_difference(numerical.den, exact.den));
}

/// The physical-range warnings of `scenario` at the state where its integration stopped (a
/// non-finite state is one warning); empty when the state is unknown.
std::vector<RangeWarning> warnings_at(const Config& config, const ScenarioProblem& scenario,
                                      const IntegrationFailure& failure) {
  if (failure.x.size() != scenario.x0.size()) return {};
  if (!failure.x.allFinite()) {
    return {{"state", "", "non-finite", failure.t, kNaN, kNaN, true,
             fmt::format("the state is not finite at t = {:.6g} s", failure.t)}};
  }
  Vector values(static_cast<Eigen::Index>(scenario.signals.size()));
  scenario.evaluate_signals(failure.t, failure.x, values);
  RangeMonitor monitor(scenario_ranges(config), scenario.signals);
  monitor.observe(failure.t, values);
  return monitor.warnings();
}

/// One plant's run, or why it failed.
struct SideRun {
  std::optional<ScenarioResult> result;
  std::string failure;
  std::vector<RangeWarning> warnings;  ///< The monitors' findings (of the run, or where it stopped).
};

SideRun run_side(const Config& config, const ScenarioSetup& setup, PlantSelection plant) {
  SideRun side;
  try {
    side.result = run_scenario(config, setup, plant);
    side.warnings = side.result->summaries.front().warnings;
  } catch (const Interrupted&) {
    throw;
  } catch (const IntegrationError& e) {
    side.failure = e.what();
    const std::vector<ScenarioProblem> problems = build_scenario(config, setup, plant);
    side.warnings = warnings_at(config, problems.front(), e.failure());
  } catch (const std::exception& e) {
    side.failure = e.what();
  }
  return side;
}

void set_failed_metrics(StudyPoint& p) {
  p.max_abs_error_N = p.rms_error_N = p.relative_error_pct = p.rms_relative_error_pct = kNaN;
  p.steady_state_difference_N = p.steady_state_difference_pct = kNaN;
}

/// The error metrics of two finished runs.
void compare_runs(const Config& config, const ScenarioResult& nl, const ScenarioResult& li, StudyPoint& p) {
  const std::vector<double>& y_nl = nl.runs.front().signal("traction");
  const std::vector<double>& y_li = li.runs.front().signal("traction");
  const Deviation d = deviation(y_nl, y_li);
  p.max_abs_error_N = d.max_abs;
  p.rms_error_N = d.rms;
  double scale = 0.0;
  if (nl.setup.closed_loop) {
    scale = std::abs(config.scenario.demand_step_N);
    p.steady_state_difference_N = nl.final_value.front() - li.final_value.front();
    p.nonlinear = nl.stepinfo.front();
    p.linear = li.stepinfo.front();
  } else {
    for (const double y : y_li) scale = std::max(scale, std::abs(y));
    p.steady_state_difference_N = y_nl.back() - y_li.back();
  }
  p.relative_error_pct = scale > 0.0 ? 100.0 * d.max_abs / scale : kNaN;
  p.rms_relative_error_pct = scale > 0.0 ? 100.0 * d.rms / scale : kNaN;
  p.steady_state_difference_pct = scale > 0.0 ? 100.0 * std::abs(p.steady_state_difference_N) / scale : kNaN;
}

/// Status from what was seen, in order of cause: the linearisation itself unstable, then the
/// nonlinear run running away, then a solver failure.
void classify(const SideRun& nl, const SideRun& li, StudyPoint& p) {
  std::vector<std::string> notes;
  const bool unstable = std::isfinite(p.linear_max_pole_real_per_s) && p.status == PointStatus::kLinearUnstable;
  const std::string diverged = point_diverged(nl.warnings, nl.failure);
  if (unstable) notes.push_back(p.message);
  if (!diverged.empty()) notes.push_back(diverged);
  if (diverged.empty() && !nl.failure.empty()) notes.push_back("nonlinear run: " + nl.failure);
  if (!li.failure.empty()) notes.push_back("linear run: " + li.failure);
  if (unstable) {
    p.status = PointStatus::kLinearUnstable;
  } else if (!diverged.empty()) {
    p.status = PointStatus::kNonlinearDiverged;
  } else if (!nl.failure.empty() || !li.failure.empty()) {
    p.status = PointStatus::kSolverFailed;
  } else {
    p.status = PointStatus::kOk;
  }
  p.message.clear();
  for (const std::string& n : notes) p.message += (p.message.empty() ? "" : "; ") + n;
}

StudyPoint evaluate_with(const Config& config, std::size_t index, const std::vector<double>& values,
                         SetupCache* cache) {
  StudyPoint p;
  p.index = index;
  p.values = values;
  p.nonlinear_peak_alpha_rad = p.nonlinear_min_alpha_rad = kNaN;
  ScenarioSetup setup;
  try {
    setup = cache ? *cache->get(config) : make_setup(config);
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& e) {
    set_failed_metrics(p);
    p.linear_max_pole_real_per_s = p.closed_form_difference = kNaN;
    p.status = PointStatus::kTrimFailed;
    p.message = e.what();
    return p;
  }
  if (setup.closed_loop) setup.demand_N = loop_reference(config, config.scenario.demand_step_N);
  p.closed_form_difference = closed_form_difference(config, setup);
  set_margins(setup, p);
  {
    const std::vector<ScenarioProblem> linear = build_scenario(config, setup, PlantSelection::kLinear);
    const auto [real, radius] = max_pole_real(linear.front().problem, linear.front().t0, linear.front().x0);
    p.linear_max_pole_real_per_s = real;
    if (real > kUnstablePoleRelative * radius) {
      p.status = PointStatus::kLinearUnstable;
      p.message = fmt::format("the loop linearised here is unstable: max Re(pole) = {:.4g} 1/s", real);
    }
  }
  const SideRun nl = run_side(config, setup, PlantSelection::kNonlinear);
  const SideRun li = run_side(config, setup, PlantSelection::kLinear);
  if (nl.result) {
    p.nonlinear_peak_alpha_rad = nl.result->summaries.front().peak_alpha_rad;
    p.nonlinear_min_alpha_rad = nl.result->summaries.front().min_alpha_rad;
  }
  if (nl.result && li.result) {
    compare_runs(config, *nl.result, *li.result, p);
  } else {
    set_failed_metrics(p);
  }
  classify(nl, li, p);
  return p;
}

}  // namespace

std::string to_string(PointStatus status) {
  for (const auto& [s, name] : kStatusNames) {
    if (s == status) return name;
  }
  return "?";
}

PointStatus parse_point_status(const std::string& name) {
  for (const auto& [s, n] : kStatusNames) {
    if (name == n) return s;
  }
  throw std::invalid_argument(fmt::format("unknown point status '{}'", name));
}

const std::vector<std::string>& study_metric_names() {
  static const std::vector<std::string> names = {"relative_error_pct", "rms_relative_error_pct",
                                                 "steady_state_difference_pct", "overshoot_difference_pct",
                                                 "settling_time_difference_pct"};
  return names;
}

double StudyPoint::metric(const std::string& name) const {
  if (name == "relative_error_pct") return relative_error_pct;
  if (name == "rms_relative_error_pct") return rms_relative_error_pct;
  if (name == "steady_state_difference_pct") return steady_state_difference_pct;
  if (!nonlinear || !linear) return kNaN;
  // Overshoot is already in %: the difference in percentage points.
  if (name == "overshoot_difference_pct") return std::abs(nonlinear->Overshoot - linear->Overshoot);
  if (name == "settling_time_difference_pct") {
    return 100.0 * std::abs(nonlinear->SettlingTime - linear->SettlingTime) / std::abs(linear->SettlingTime);
  }
  throw std::invalid_argument(fmt::format("unknown metric '{}'", name));
}

std::string point_diverged(const std::vector<RangeWarning>& warnings, const std::string& failure) {
  const auto first = std::find_if(warnings.begin(), warnings.end(), [](const RangeWarning& w) { return w.diverges; });
  if (first == warnings.end()) return {};
  std::string message = "nonlinear run diverged: " + first->message;
  if (!failure.empty()) message += "; the solver then stopped: " + failure;
  return message;
}

StudyPoint evaluate_point(const Config& config, std::size_t index, const std::vector<double>& values) {
  return evaluate_with(config, index, values, nullptr);
}

std::vector<std::size_t> study_points(const Config& base, const StudySpec& spec) {
  if (spec.axes.empty()) throw std::invalid_argument("study linearization needs at least one --sweep KEY=SPEC");
  for (std::size_t a = 0; a < spec.axes.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      if (spec.axes[a].key == spec.axes[b].key) {
        throw std::invalid_argument(fmt::format("--sweep {}: the key is swept twice", spec.axes[a].key));
      }
    }
  }
  if (!(std::isfinite(spec.threshold_pct) && spec.threshold_pct > 0.0)) {
    throw std::invalid_argument(fmt::format("--threshold {}: must be a finite number > 0 [%]", spec.threshold_pct));
  }
  const auto& metrics = study_metric_names();
  if (std::find(metrics.begin(), metrics.end(), spec.metric) == metrics.end()) {
    throw std::invalid_argument(
        fmt::format("--metric {}: unknown metric; allowed: {}", spec.metric, fmt::join(metrics, ", ")));
  }
  const bool closed_loop = base.controller.type != ControllerType::kNone;
  if (!closed_loop && spec.metric != "relative_error_pct" && spec.metric != "rms_relative_error_pct" &&
      spec.metric != "steady_state_difference_pct") {
    throw std::invalid_argument(fmt::format("--metric {}: a step-response metric needs a closed loop (controller.type "
                                            "= \"none\" runs the open-loop torque step, which has no stepinfo)",
                                            spec.metric));
  }
  const std::size_t n = grid_size(spec.axes);
  std::vector<std::size_t> points;
  for (std::size_t i = 0; i < n; ++i) {
    if (!spec.shard.holds(i)) continue;
    (void)point_config(base, spec.axes, grid_values(spec.axes, i));  // throws for a bad value
    points.push_back(i);
  }
  return points;
}

std::vector<StudyPoint> run_points(const Config& base, const StudySpec& spec, const std::vector<std::size_t>& grid,
                                   std::vector<StudyPoint> done, int jobs, const StudyCallbacks& callbacks) {
  std::map<std::size_t, StudyPoint> finished;
  for (StudyPoint& p : done) finished.emplace(p.index, std::move(p));
  std::vector<std::size_t> todo;
  for (const std::size_t index : grid) {
    if (finished.count(index) == 0) todo.push_back(index);
  }
  std::vector<std::optional<StudyPoint>> results(todo.size());
  SetupCache cache;
  std::mutex report_mutex;
  std::size_t count = finished.size();
  parallel_for(todo.size(), jobs, [] { return interrupt_requested() != 0; }, [&](std::size_t k) {
    const std::size_t index = todo[k];
    try {
      const std::vector<double> values = grid_values(spec.axes, index);
      StudyPoint p = evaluate_with(point_config(base, spec.axes, values), index, values, &cache);
      if (callbacks.finished) callbacks.finished(p);  // journaled (thread-safe) before it counts as done
      const std::lock_guard<std::mutex> lock(report_mutex);
      ++count;
      if (callbacks.progress) callbacks.progress(count, grid.size());
      results[k] = std::move(p);
    } catch (const Interrupted&) {
      // The point in flight is dropped; the caller sees interrupt_requested().
    }
  });
  for (std::optional<StudyPoint>& r : results) {
    if (r) finished.emplace(r->index, std::move(*r));
  }
  std::vector<StudyPoint> points;
  points.reserve(finished.size());
  for (auto& [index, p] : finished) points.push_back(std::move(p));
  return points;
}

// ================================================================================================
// Envelope and exponent

namespace {

/// The grid index nearest the base configuration's value (in log distance on a log axis).
std::size_t base_index(const Config& base, const SweepAxis& axis) {
  const double b = base_value(base, axis);
  if (!std::isfinite(b)) return 0;
  std::size_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < axis.values.size(); ++i) {
    const double v = axis.values[i];
    const double d = axis.log && b > 0.0 ? std::abs(std::log(v / b)) : std::abs(v - b);
    if (d < best_distance) {
      best_distance = d;
      best = i;
    }
  }
  return best;
}

/// Why a point lies outside the envelope: "unstable", "error", or "" (inside).
std::string outside_reason(const StudyPoint& p, const StudySpec& spec) {
  if (p.status == PointStatus::kLinearUnstable) return "unstable";
  if (p.status != PointStatus::kOk) return "error";
  const double m = p.metric(spec.metric);
  return m > spec.threshold_pct ? "error" : "";
}

std::string point_detail(const StudyPoint& p, const StudySpec& spec) {
  if (p.status != PointStatus::kOk) return fmt::format("{}: {}", to_string(p.status), p.message);
  return fmt::format("{} = {:.4g} %", spec.metric, p.metric(spec.metric));
}

/// A point off the grid (bisection, or the base point when its value is not a grid value).
StudyPoint evaluate_off_grid(const LinearizationStudy& study, const std::vector<double>& values) {
  try {
    return evaluate_point(point_config(study.base, study.spec.axes, values), 0, values);
  } catch (const ConfigError& e) {
    StudyPoint p;
    p.values = values;
    p.status = PointStatus::kTrimFailed;
    p.message = e.what();
    return p;
  }
}

/// The points along one axis through the base, sorted by the axis value: the grid points with the
/// other keys at their grid values nearest the base, and the base point itself.
struct AxisLine {
  std::vector<double> values;
  std::vector<const StudyPoint*> points;
  std::size_t base{0};  ///< Position of the base point in the line.
};

/// One direction along the line: walk from the base, then bisect between the last point inside
/// and the first outside.
EnvelopeBound find_bound(const LinearizationStudy& study, const AxisLine& line, std::size_t axis, int direction) {
  const SweepAxis& a = study.spec.axes[axis];
  EnvelopeBound bound;
  std::size_t inside = line.base;
  std::size_t k = line.base;
  for (;;) {
    if ((direction < 0 && k == 0) || (direction > 0 && k + 1 == line.values.size())) return bound;
    k = direction < 0 ? k - 1 : k + 1;
    const std::string reason = outside_reason(*line.points[k], study.spec);
    if (reason.empty()) {
      inside = k;
      continue;
    }
    bound.reason = reason;
    bound.detail = point_detail(*line.points[k], study.spec);
    break;
  }
  double lo = line.values[inside];
  double hi = line.values[k];
  std::vector<double> values = line.points[line.base]->values;
  const auto converged = [&a](double x, double y) {
    if (a.integer) return std::abs(x - y) <= 1.0;
    return std::abs(x - y) <= kEnvelopeRelativeTolerance * std::max(std::abs(x), std::abs(y));
  };
  while (!converged(lo, hi) && bound.bisection_steps < 60) {
    double mid = a.log && lo > 0.0 && hi > 0.0 ? std::sqrt(lo * hi) : 0.5 * (lo + hi);
    if (a.integer) mid = std::round(mid);
    values[axis] = mid;
    const StudyPoint p = evaluate_off_grid(study, values);
    ++bound.bisection_steps;
    const std::string reason = outside_reason(p, study.spec);
    if (reason.empty()) {
      lo = mid;
    } else {
      hi = mid;
      bound.reason = reason;
      bound.detail = point_detail(p, study.spec);
    }
  }
  bound.inside = lo;
  bound.outside = hi;
  bound.value = a.integer ? lo : 0.5 * (lo + hi);
  return bound;
}

/// The line of `axis` through the base: the base configuration's value of the key when it lies
/// within the swept range (evaluated into `extra` if it is not a grid value), else the nearest end.
AxisLine axis_line(const LinearizationStudy& study, const std::map<std::size_t, const StudyPoint*>& grid,
                   const std::vector<std::size_t>& base, std::size_t axis, std::optional<StudyPoint>& extra) {
  const SweepAxis& a = study.spec.axes[axis];
  std::vector<std::pair<double, const StudyPoint*>> line;
  std::vector<std::size_t> index = base;
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    index[axis] = i;
    line.emplace_back(a.values[i], grid.at(grid_point(study.spec.axes, index)));
  }
  std::stable_sort(line.begin(), line.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  const double b = base_value(study.base, a);
  const bool inside_range = std::isfinite(b) && b > line.front().first && b < line.back().first;
  const bool on_grid = std::any_of(line.begin(), line.end(), [b](const auto& e) { return e.first == b; });
  if (inside_range && !on_grid) {
    std::vector<double> values = line.front().second->values;
    values[axis] = b;
    extra = evaluate_off_grid(study, values);
    line.emplace_back(b, &*extra);
    std::stable_sort(line.begin(), line.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  }
  AxisLine out;
  const double start = inside_range || on_grid ? b : a.values[base[axis]];
  for (const auto& [v, p] : line) {
    if (!out.values.empty() && v == out.values.back()) continue;  // a value listed twice
    if (v == start) out.base = out.values.size();
    out.values.push_back(v);
    out.points.push_back(p);
  }
  return out;
}

}  // namespace

void fit_small_amplitude(LinearizationStudy& study) {
  study.small_amplitude_exponent.reset();
  study.small_amplitude_points.clear();
  const std::string amplitude_key = study.closed_loop ? "scenario.demand_step_N" : "scenario.torque_step_N_m";
  const auto& axes = study.spec.axes;
  const auto axis = std::find_if(axes.begin(), axes.end(), [&](const SweepAxis& a) { return a.key == amplitude_key; });
  if (axis == axes.end() || !study.spec.shard.whole()) return;
  const auto k = static_cast<std::size_t>(axis - axes.begin());
  std::vector<std::size_t> base(axes.size());
  for (std::size_t j = 0; j < axes.size(); ++j) base[j] = base_index(study.base, axes[j]);
  // The points along the amplitude axis through the base point, smallest |amplitude| first.
  std::vector<std::pair<double, const StudyPoint*>> line;
  for (const StudyPoint& p : study.points) {
    const std::vector<std::size_t> index = grid_index(axes, p.index);
    bool on_line = true;
    for (std::size_t j = 0; j < axes.size(); ++j) on_line = on_line && (j == k || index[j] == base[j]);
    const double amplitude = std::abs(p.values[k]);
    if (on_line && p.status == PointStatus::kOk && amplitude > 0.0 && p.max_abs_error_N > 0.0 &&
        std::isfinite(p.max_abs_error_N)) {
      line.emplace_back(amplitude, &p);
    }
  }
  std::stable_sort(line.begin(), line.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::pair<double, double>> xy;  // (log |a|, log max|e|), distinct amplitudes
  for (const auto& [amplitude, p] : line) {
    if (xy.size() == kSmallAmplitudePoints) break;
    if (!xy.empty() && std::log(amplitude) == xy.back().first) continue;
    xy.emplace_back(std::log(amplitude), std::log(p->max_abs_error_N));
    study.small_amplitude_points.push_back(p->index);
  }
  if (xy.size() < 2) {
    study.small_amplitude_points.clear();
    return;
  }
  double mx = 0.0, my = 0.0;
  for (const auto& [x, y] : xy) mx += x, my += y;
  mx /= static_cast<double>(xy.size());
  my /= static_cast<double>(xy.size());
  double sxy = 0.0, sxx = 0.0;
  for (const auto& [x, y] : xy) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
  study.small_amplitude_exponent = sxy / sxx;
}

void finish_study(LinearizationStudy& study, int jobs) {
  fit_small_amplitude(study);
  const auto& axes = study.spec.axes;
  std::map<std::size_t, const StudyPoint*> grid;
  for (const StudyPoint& p : study.points) grid.emplace(p.index, &p);
  if (grid.size() != grid_size(axes)) {
    throw std::runtime_error(fmt::format("the study holds {} of its {} grid points", grid.size(), grid_size(axes)));
  }
  Envelope envelope;
  envelope.threshold_pct = study.spec.threshold_pct;
  envelope.metric = study.spec.metric;
  std::vector<std::size_t> base(axes.size());
  for (std::size_t j = 0; j < axes.size(); ++j) base[j] = base_index(study.base, axes[j]);
  std::vector<std::optional<StudyPoint>> extra(axes.size());  // off-grid base points (owned here)
  std::vector<AxisLine> lines(axes.size());
  parallel_for(axes.size(), jobs, [] { return interrupt_requested() != 0; },
               [&](std::size_t j) { lines[j] = axis_line(study, grid, base, j, extra[j]); });
  stop_if_interrupted("refining the envelope");
  for (std::size_t j = 0; j < axes.size(); ++j) {
    EnvelopeAxis e{axes[j].key, axes[j].unit, lines[j].values[lines[j].base], {}, {}, {}};
    const StudyPoint& b = *lines[j].points[lines[j].base];
    if (!outside_reason(b, study.spec).empty()) e.base_outside = point_detail(b, study.spec);
    envelope.axes.push_back(std::move(e));
  }
  // Each (axis, direction) bisects on its own; the results do not depend on the thread count.
  parallel_for(2 * axes.size(), jobs, [] { return interrupt_requested() != 0; }, [&](std::size_t task) {
    const std::size_t axis = task / 2;
    if (envelope.axes[axis].base_outside) return;
    EnvelopeBound bound = find_bound(study, lines[axis], axis, task % 2 == 0 ? -1 : +1);
    (task % 2 == 0 ? envelope.axes[axis].lower : envelope.axes[axis].upper) = std::move(bound);
  });
  stop_if_interrupted("refining the envelope");
  study.envelope = std::move(envelope);
}

}  // namespace aero::app
