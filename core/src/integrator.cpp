#include "aero/core/integrator.hpp"
#include "source_helpers.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace aero {

namespace {
// Lock-free, so storing to it from a signal handler is async-signal-safe.
std::atomic<int> g_interrupt_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
}  // namespace

void request_interrupt(int signal_number) noexcept { g_interrupt_signal.store(signal_number, std::memory_order_relaxed); }
int interrupt_requested() noexcept { return g_interrupt_signal.load(std::memory_order_relaxed); }
void clear_interrupt() noexcept { g_interrupt_signal.store(0, std::memory_order_relaxed); }

Interrupted::Interrupted(double t)
    : std::runtime_error(fmt::format("at t = {:.9g} s", t)), t_(t) {}

IntegrationError::IntegrationError(const std::string& solver, IntegrationFailure failure)
    : std::runtime_error(fmt::format("{} failed at t = {:.9g} s (step size h = {:.3g} s): {}: {}", solver,
                                     failure.t, failure.h, failure.flag, failure.message)),
      failure_(std::move(failure)) {}

void record_output(IntegratorResult& result, const IntegratorOptions& options, double t, VectorConstRef x) {
  result.t.push_back(t);
  result.x.push_back(x);
  if (options.output_observer) options.output_observer(t, x);
}

void reserve_outputs(IntegratorResult& result, const IntegratorOptions& options, Eigen::Index n_states) {
  // One more than the grid: a run that stops at an event records the event time as well.
  const std::size_t samples = options.output_times.size() + 1;
  result.t.reserve(samples);
  result.x.reserve(samples, n_states);
}

const IntegratorResult& IntegratorResult::require_success() const {
  if (!ok()) throw IntegrationError(solver, failure);
  return *this;
}

std::string IntegratorResult::brief_report() const {
  const std::string state = ok() ? "ok" : fmt::format("FAILED at t={:.6g} s ({})", failure.t, failure.flag);
  return fmt::format(
      "{}: {}, {} steps, {} rhs evals, {} Jacobian evals, {} error-test fails, {} nonlinear fails, {:.3f} ms",
      solver, state, stats.steps, stats.rhs_evals, stats.jacobian_evals, stats.error_test_failures,
      stats.nonlinear_failures, stats.wall_time_s * 1e3);
}

namespace {

/// Throws std::invalid_argument with the formatted message when `condition` fails. The message is
/// formatted only then: integrate() checks every output time, and formatting thousands of messages
/// nobody reads cost as much as the integration itself (issue 11).
template <class... Args>
void require_formatted(bool condition, fmt::format_string<Args...> message, Args&&... args) {
  if (!condition) throw std::invalid_argument(fmt::format(message, std::forward<Args>(args)...));
}

}  // namespace

std::string unsupported_reason(const std::string& name, const IntegratorCapabilities& capabilities,
                               const OdeProblem& problem) {
  if (!capabilities.events && !problem.events.empty()) {
    return fmt::format("{} does not support events, but the problem has {} (first: '{}'); choose a back end that "
                       "does (activeaero solvers)",
                       name, problem.events.size(), problem.events.front().name);
  }
  if (!capabilities.solves_nonlinear && !problem.linear) {
    return fmt::format("{} solves only linear time-invariant problems; this problem is nonlinear", name);
  }
  return {};
}

IntegratorResult Integrator::integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                       const IntegratorOptions& options) const {
  const std::string who = name();
  require_formatted(problem.n_states > 0, "{}: problem has n_states = {}; need at least 1", who, problem.n_states);
  require_formatted(static_cast<bool>(problem.rhs), "{}: problem has no right-hand side", who);
  require_formatted(x0.size() == problem.n_states,
                    "{}: initial state has {} entries; the problem has {} states", who, x0.size(), problem.n_states);
  for (Eigen::Index i = 0; i < x0.size(); ++i) {
    require_formatted(std::isfinite(x0[i]), "{}: initial state x0[{}] = {} is not finite", who, i, x0[i]);
  }
  require_formatted(std::isfinite(t0), "{}: start time t0 = {} is not finite", who, t0);
  require_formatted(std::isfinite(options.rtol) && options.rtol > 0.0,
                    "{}: rtol = {} must be a finite number > 0", who, options.rtol);
  require_formatted(std::isfinite(options.atol) && options.atol > 0.0,
                    "{}: atol = {} must be a finite number > 0", who, options.atol);
  if (options.atol_per_state.size() != 0) {
    require_formatted(options.atol_per_state.size() == problem.n_states,
                      "{}: atol_per_state has {} entries; the problem has {} states", who,
                                  options.atol_per_state.size(), problem.n_states);
    for (Eigen::Index i = 0; i < options.atol_per_state.size(); ++i) {
      const double a = options.atol_per_state[i];
      require_formatted(std::isfinite(a) && a > 0.0, "{}: atol_per_state[{}] = {} must be a finite number > 0", who, i, a);
    }
  }
  require_formatted(options.initial_step >= 0.0 && std::isfinite(options.initial_step),
                    "{}: initial_step = {} must be ≥ 0 (0 = automatic)", who, options.initial_step);
  require_formatted(options.max_step > 0.0, "{}: max_step = {} must be > 0", who, options.max_step);
  require_formatted(options.max_steps > 0, "{}: max_steps = {} must be > 0", who, options.max_steps);
  require_formatted(options.max_total_steps >= 0,
                    "{}: max_total_steps = {} must be ≥ 0 (0 = no run budget)", who, options.max_total_steps);
  require_formatted(std::isfinite(options.min_step) && options.min_step >= 0.0,
                    "{}: min_step = {} must be a finite number ≥ 0 (0 = no floor)", who, options.min_step);
  require_formatted(std::isfinite(options.fixed_step) && options.fixed_step >= 0.0,
                    "{}: fixed_step = {} must be a finite number ≥ 0 (0 = the output spacing)", who,
                                options.fixed_step);
  const std::string unsupported = unsupported_reason(who, capabilities_, problem);
  require(unsupported.empty(), unsupported);
  if (!problem.events.empty()) {
    for (const Event& e : problem.events) {
      require_formatted(static_cast<bool>(e.g), "{}: event '{}' has no event function", who, e.name);
      require_formatted(e.direction >= -1 && e.direction <= 1,
                        "{}: event '{}' has direction {}; use -1, 0 or +1", who, e.name, e.direction);
    }
    require_formatted(std::isfinite(problem.event_time_tolerance_s) && problem.event_time_tolerance_s > 0.0,
                      "{}: event_time_tolerance_s = {} must be > 0", who, problem.event_time_tolerance_s);
  }
  require_formatted(!options.output_times.empty(), "{}: no output times given", who);
  double previous = t0;
  for (std::size_t i = 0; i < options.output_times.size(); ++i) {
    const double ti = options.output_times[i];
    require_formatted(std::isfinite(ti), "{}: output time #{} = {} is not finite", who, i, ti);
    if (i == 0) {
      require_formatted(ti >= t0, "{}: first output time {} s is before the start time {} s", who, ti, t0);
    } else {
      require_formatted(ti > previous, "{}: output times must increase strictly; #{} = {} s follows {} s", who, i,
                                                   ti, previous);
    }
    previous = ti;
  }

  const double period = problem.sampled.period_s;
  require_formatted(std::isfinite(period) && period >= 0.0, "{}: sample period {} s must be finite and ≥ 0", who, period);
  require_formatted(period == 0.0 || static_cast<bool>(problem.sampled.update), "{}: a sampled problem needs an update", who);

  if (problem.initialize) problem.initialize(t0, x0);
  const auto start = std::chrono::steady_clock::now();
  IntegratorResult result =
      period > 0.0 ? integrate_sampled(problem, t0, x0, options) : do_integrate(problem, t0, x0, options);
  result.solver = who;
  result.stats.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

namespace {

/// Adds one segment's counters to the run's.
void accumulate(IntegratorStats& total, const IntegratorStats& segment) {
  total.steps += segment.steps;
  total.rhs_evals += segment.rhs_evals;
  total.jacobian_evals += segment.jacobian_evals;
  total.error_test_failures += segment.error_test_failures;
  total.nonlinear_iterations += segment.nonlinear_iterations;
  total.nonlinear_failures += segment.nonlinear_failures;
  total.linear_setups += segment.linear_setups;
  total.events += segment.events;
  if (segment.last_step_s > 0.0) total.last_step_s = segment.last_step_s;
}

}  // namespace

IntegratorResult Integrator::integrate_sampled(const OdeProblem& problem, double t0, VectorConstRef x0,
                                               const IntegratorOptions& options) const {
  const double period = problem.sampled.period_s;
  const std::vector<double>& outputs = options.output_times;
  // Times within `same` of a sample instant are that instant: output grids built as i·Δt and
  // sample instants k·T differ by rounding where they coincide.
  const double same = 1e-9 * period;
  IntegratorResult result;
  reserve_outputs(result, options, problem.n_states);
  Vector x = x0;
  double t = t0;
  auto k = static_cast<long long>(std::ceil((t0 - same) / period));
  std::size_t next = 0;  // the next output time to record
  // The update at t0 when t0 is a sample instant; outputs at t0 then show the updated state.
  if (std::abs(static_cast<double>(k) * period - t0) <= same) {
    problem.sampled.update(t0, x);
    ++k;
  }
  for (; next < outputs.size() && outputs[next] <= t + same; ++next) record_output(result, options, outputs[next], x);

  IntegratorOptions segment = options;
  segment.output_observer = nullptr;  // the driver records (and shows) the user's outputs itself
  while (next < outputs.size()) {
    const double sample = static_cast<double>(k) * period;
    const bool at_sample = sample <= outputs.back() + same;
    const double end = at_sample ? sample : outputs.back();
    segment.output_times.clear();
    for (std::size_t i = next; i < outputs.size() && outputs[i] < end - same; ++i) segment.output_times.push_back(outputs[i]);
    const std::size_t inside = segment.output_times.size();
    segment.output_times.push_back(end);
    if (options.max_total_steps > 0) {
      segment.max_total_steps = options.max_total_steps - result.stats.steps;
      if (segment.max_total_steps <= 0) {
        result.status = IntegrationStatus::kFailure;
        result.failure = {t, result.stats.last_step_s, "STEP_BUDGET",
                          fmt::format("the run's budget of {} steps is spent", options.max_total_steps), x};
        return result;
      }
    }
    const IntegratorResult part = do_integrate(problem, t, x, segment);
    accumulate(result.stats, part.stats);
    result.events.insert(result.events.end(), part.events.begin(), part.events.end());
    const std::size_t recorded = std::min(part.t.size(), inside);
    for (std::size_t j = 0; j < recorded; ++j) record_output(result, options, part.t[j], part.x[j]);
    next += recorded;
    if (!part.ok()) {
      result.status = part.status;
      result.failure = part.failure;
      return result;
    }
    const bool stopped = part.t.size() < segment.output_times.size() || part.t.back() < end;
    if (stopped) {  // an event stopped the run: the result ends at the event time
      if (part.t.size() > recorded) record_output(result, options, part.t.back(), part.x[part.t.size() - 1]);
      return result;
    }
    x = part.x[part.t.size() - 1];
    t = end;
    if (at_sample) {
      problem.sampled.update(t, x);
      ++k;
    }
    for (; next < outputs.size() && outputs[next] <= t + same; ++next) record_output(result, options, outputs[next], x);
  }
  return result;
}

}  // namespace aero
