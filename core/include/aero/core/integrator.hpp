// The one interface behind which every time integrator sits.
//
// Callers fill an `IntegratorOptions`, call the public non-virtual `integrate()`, and get back an
// `IntegratorResult` (trajectory at the requested output times, status, statistics). `integrate()`
// validates the problem and the options (dimensions, finiteness, time order, tolerances) before it
// calls the back end's private `do_integrate()` hook, so every back end sees only clean input.
// Back ends never know which model they integrate.
#pragma once

#include "aero/core/ode_problem.hpp"
#include "aero/core/trajectory.hpp"
#include "aero/core/types.hpp"

#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace aero {

struct IntegratorOptions {
  double rtol{1e-8};                 ///< Relative tolerance [-]; > 0.
  double atol{1e-10};                ///< Scalar absolute tolerance [state units]; > 0.
  Vector atol_per_state;             ///< Per-state absolute tolerance; empty = use `atol`.
  double initial_step{0.0};          ///< First step size [s]; 0 = back end chooses.
  double max_step{std::numeric_limits<double>::infinity()};  ///< Largest step [s]; > 0.
  long max_steps{500'000};           ///< Step budget per output interval; > 0.
  /// Step budget of the whole run (every output interval and every segment between events,
  /// accepted and rejected attempts for odeint, accepted steps for CVODE); ≥ 0, 0 = none. A run
  /// that spends it fails with flag STEP_BUDGET, so that a run that cannot make progress fails in
  /// bounded time instead of spending max_steps in every one of its output intervals.
  long max_total_steps{0};
  /// Step-size floor [s]; ≥ 0, 0 = none (CVODE's hmin). An adaptive back end that needs a smaller
  /// step fails (CVODE: CV_ERR_FAILURE or CV_CONV_FAILURE at hmin; odeint: ODEINT_STEP_FLOOR).
  double min_step{0.0};
  /// Step of fixed-step back ends [s]; ≥ 0. 0 = one step per output interval (the output
  /// spacing). A fixed-step back end steps by min(fixed_step, max_step) and shortens the last step
  /// of each output interval to land on the output time exactly. Adaptive back ends ignore it.
  double fixed_step{0.0};
  std::vector<double> output_times;  ///< Strictly increasing times [s], the first ≥ t0; the last is the end time.
  /// Called by every back end with each output sample (t, x) as it is recorded (record_output),
  /// on the integrating thread; empty = none. It may throw to stop the run at that sample (the
  /// exception leaves integrate() unchanged): the driver's --strict range monitors do. It must not
  /// change anything the integration reads, so a run observed is the run unobserved.
  std::function<void(double t, VectorConstRef x)> output_observer;
};

/// Counters a back end reports; a counter the back end does not have stays 0.
struct IntegratorStats {
  long steps{0};                 ///< Accepted internal steps.
  long rhs_evals{0};             ///< Calls of f (including those for finite-difference Jacobians).
  long jacobian_evals{0};        ///< Jacobian evaluations (analytic or difference quotient).
  long error_test_failures{0};   ///< Steps rejected by the local error test.
  long nonlinear_iterations{0};  ///< Newton (or fixed-point) iterations.
  long nonlinear_failures{0};    ///< Nonlinear-solver convergence failures.
  long linear_setups{0};         ///< Linear-solver (Jacobian factorisation) set-ups.
  long events{0};                ///< Events located (and restarts made).
  double last_step_s{0.0};       ///< Last step size taken [s].
  double wall_time_s{0.0};       ///< Wall time spent inside the back end [s].
};

/// Where an integration stopped and why, for a failed run.
struct IntegrationFailure {
  double t{0.0};        ///< Time reached [s].
  double h{0.0};        ///< Step size being attempted [s].
  std::string flag;     ///< Back-end return code name, e.g. "CV_TOO_MUCH_WORK".
  std::string message;  ///< Back-end message, as the back end worded it.
  Vector x;             ///< State where it stopped, when the back end knows it (else empty).
};

/// A process-wide request to stop, for SIGINT/SIGTERM: the driver's signal handler calls
/// request_interrupt() (async-signal-safe: one lock-free atomic store), and every back end polls
/// interrupt_requested() once per output interval and then throws Interrupted. Polling reads a
/// flag only; it changes no step, so results are those of an uninterrupted run.
void request_interrupt(int signal_number) noexcept;
/// The signal number given to request_interrupt(), 0 when no stop was requested.
[[nodiscard]] int interrupt_requested() noexcept;
/// Forgets a request (tests that interrupt and then run again in the same process).
void clear_interrupt() noexcept;

/// Thrown by a back end that saw interrupt_requested() at an output time; `t()` is the last time
/// reached [s]. Not an IntegrationError: a study records solver failures and goes on, but it
/// stops for an interrupt.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(double t);
  [[nodiscard]] double t() const { return t_; }

 private:
  double t_;
};

/// Thrown by `IntegratorResult::require_success()`; what() names the solver, t, h and the flag.
class IntegrationError : public std::runtime_error {
 public:
  IntegrationError(const std::string& solver, IntegrationFailure failure);
  [[nodiscard]] const IntegrationFailure& failure() const { return failure_; }

 private:
  IntegrationFailure failure_;
};

enum class IntegrationStatus { kSuccess, kFailure };

struct IntegratorResult {
  std::string solver;                    ///< Name of the back end that produced this.
  IntegrationStatus status{IntegrationStatus::kSuccess};
  IntegrationFailure failure;            ///< Filled when status == kFailure.
  std::vector<double> t;                 ///< Output times reached [s].
  Trajectory x;                          ///< State at each output time (x[k] at t[k]), in one block.
  IntegratorStats stats;
  std::vector<EventRecord> events;       ///< Events located, in time order.

  [[nodiscard]] bool ok() const { return status == IntegrationStatus::kSuccess; }
  /// Throws IntegrationError when the run failed; returns *this otherwise.
  const IntegratorResult& require_success() const;
  /// One line: solver, status, steps, evaluations, failures, wall time.
  [[nodiscard]] std::string brief_report() const;
};

/// Appends the output sample (t, x) to `result` and shows it to options.output_observer: what
/// every back end does at each output time (and at a stopping event). Allocation-free once
/// reserve_outputs has run.
void record_output(IntegratorResult& result, const IntegratorOptions& options, double t, VectorConstRef x);
/// Reserves room for every output time of `options` (one block for the states, one for the times):
/// what every back end does before it starts, so that recording an output never allocates.
void reserve_outputs(IntegratorResult& result, const IntegratorOptions& options, Eigen::Index n_states);

/// What a back end can do, in one record: the driver, the study, the benchmarks and the tests ask
/// this (Integrator::capabilities(), IntegratorEntry::capabilities) instead of comparing names or
/// probing with exceptions. Each back end states its record once, next to its stepping code.
struct IntegratorCapabilities {
  /// Solves stiff problems without a step size limited by the fastest mode's stability bound
  /// (A-stable or L-stable implicit methods; exact propagation).
  bool stiff{false};
  /// Chooses its step size by a local error test against rtol/atol. false: steps of
  /// IntegratorOptions::fixed_step, or (exact_for_lti) one exact propagation per output interval.
  bool adaptive{false};
  /// Order of accuracy of the propagated solution; for variable-order methods the highest order
  /// they can select (CVODE BDF 5, Adams–Moulton 12, odeint's Bulirsch–Stoer 18); 0 where no
  /// order applies (exact propagation, exact to rounding for any step).
  int order{0};
  /// Evaluates J = ∂f/∂x (the problem's analytic Jacobian, or difference quotients without one).
  bool uses_jacobian{false};
  /// Locates OdeProblem::events and restarts after them; without it integrate() refuses a
  /// problem that has events.
  bool events{false};
  /// Exact (to rounding) for linear time-invariant problems with piecewise-constant inputs, i.e.
  /// for problems that carry a LinearStructure; such a back end has no discretisation error.
  bool exact_for_lti{false};
  /// Integrates any x' = f(t, x). false: only problems with a LinearStructure, which
  /// integrate() requires of it.
  bool solves_nonlinear{true};
};

/// Why a back end called `name` with `capabilities` cannot take `problem` — events it cannot
/// locate, or a nonlinear problem for an LTI-only back end — as the message integrate() throws;
/// empty when it can. Lets a caller skip a back end without trying it.
[[nodiscard]] std::string unsupported_reason(const std::string& name, const IntegratorCapabilities& capabilities,
                                             const OdeProblem& problem);

class Integrator {
 public:
  virtual ~Integrator() = default;

  /// Integrates `problem` from (t0, x0) to the last output time, recording x at each output time.
  /// A sampled problem (OdeProblem::sampled) is integrated in segments between its sample
  /// instants t_k = k·T: the back end stops at each t_k, the update runs, and the back end restarts
  /// there; the result gathers the segments' outputs, events and statistics (max_total_steps then
  /// bounds the accepted steps of all segments together).
  /// Throws std::invalid_argument for bad input (naming what is wrong), including a problem the
  /// back end's capabilities exclude (unsupported_reason); a solver failure is not thrown but
  /// returned with status kFailure and the point where it happened. When an event action returns
  /// kStop, the result ends at the event time (its last entry is the state there).
  [[nodiscard]] IntegratorResult integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                           const IntegratorOptions& options) const;

  /// The name the back end is registered and chosen by (solver.name), e.g. "cvode-bdf".
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const IntegratorCapabilities& capabilities() const { return capabilities_; }
  /// One line: library and version, method, what it does with outputs and events.
  [[nodiscard]] virtual std::string description() const = 0;

 protected:
  Integrator(std::string name, IntegratorCapabilities capabilities)
      : name_(std::move(name)), capabilities_(capabilities) {}

 private:
  /// Back-end hook: input already validated (sizes match, all finite, times increasing, the
  /// problem within the capabilities).
  virtual IntegratorResult do_integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                        const IntegratorOptions& options) const = 0;
  /// do_integrate on each interval between the sample instants of a sampled problem.
  IntegratorResult integrate_sampled(const OdeProblem& problem, double t0, VectorConstRef x0,
                                     const IntegratorOptions& options) const;

  std::string name_;
  IntegratorCapabilities capabilities_;
};

/// A back end as the registry holds it: its name and capabilities, readable without constructing
/// it, and a factory. Solvers register these; the driver, tests and benchmarks iterate the same list.
struct IntegratorEntry {
  std::string name;
  IntegratorCapabilities capabilities;
  std::function<std::unique_ptr<Integrator>()> make;
};

}  // namespace aero
