// SUNDIALS CVODE back ends: variable-order BDF (orders 1–5, `cvode-bdf`) for stiff x' = f(t, x) and
// variable-order Adams–Moulton (orders 1–12, `cvode-adams`) for non-stiff ones.
//
// Each step solves the implicit system G(x_n) = x_n − γ f(t_n, x_n) − a_n = 0 by Newton's method
// (CVODE's default SUNNonlinSol_Newton), whose linear systems (I − γ J) δ = −G are solved by dense
// LU with partial pivoting: Eigen's at compile-time size for up to 12 states
// (compiled_dense_solver.hpp), SUNLinSol_Dense beyond. The vector arithmetic runs on compiled
// serial kernels (serial_kernels.hpp). J = ∂f/∂x is the problem's analytic Jacobian when it has one, CVODE's
// difference-quotient approximation otherwise. CVODE is told to stop exactly at the last output
// time (CVodeSetStopTime), so f is never evaluated past the end of the requested interval.
//
// Events: the event functions g_i are CVODE root functions (CVodeRootInit, CVodeSetRootDirection).
// On CV_ROOT_RETURN the actions run at (t*, x(t*)) (event_support.hpp), and unless one asked to
// stop, CVODE is restarted there with CVodeReInit. CVodeReInit zeroes CVODE's counters, so the
// statistics of each segment between restarts are added up here. CVODE's step budget restarts
// with each segment, so events are budgeted separately: more than max_steps events within one
// output interval end the run with TOO_MANY_EVENTS (a chattering reset map would otherwise loop
// for ever at one instant).
//
// C/C++ boundary: CVODE calls the static functions below through C frames, which exceptions must
// not cross. A user exception is caught in the callback, stored, reported to CVODE as an
// unrecoverable error (−1), and rethrown once CVode has returned.
//
// Non-finite values: a right-hand side (or Jacobian) that produces NaN/Inf is reported as a
// recoverable error (+1), CVODE's documented answer to "illegal y": it retries with a smaller step,
// which rescues a trial step that overshot into a region where the model is undefined. Once CVODE
// has warned that t + h == t (its steps can no longer advance t), a smaller step cannot help, so
// a non-finite value becomes unrecoverable and the run ends at once with CV_RHSFUNC_FAIL (or
// CV_LSETUP_FAIL) instead of burning the whole step budget without progress. A non-finite event
// function is unrecoverable at once (CV_RTFUNC_FAIL): the rootfinder cannot bracket a NaN.
#include "aero/solvers/cvode.hpp"

#include "backend.hpp"
#include "event_support.hpp"
#include "sundials_handles.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace aero::solvers {
namespace {

/// Everything the C callbacks need; CVODE hands a pointer to it back as user data.
struct CallbackData {
  const OdeProblem* problem{nullptr};
  Eigen::Index n{0};
  std::exception_ptr user_exception;  ///< Thrown by problem.rhs / problem.jacobian; rethrown after CVode.
  std::string non_finite_note;        ///< Why the last rhs/Jacobian value was rejected, if it was.
  bool stalled{false};                ///< CVODE warned that t + h == t: smaller steps cannot help.
  std::string cvode_message;          ///< Last error message CVODE produced.
  const char* solver_name{""};        ///< "cvode-bdf" or "cvode-adams", for set-up errors.
};

// CVODE's callback convention: 0 = success, > 0 = recoverable (retry with a smaller step),
// < 0 = unrecoverable (stop).
constexpr int kCallbackOk = 0;
constexpr int kCallbackRecoverable = 1;
constexpr int kCallbackFatal = -1;

/// Runs a callback's `body` (returning one of the codes above) so that no exception crosses the C
/// frames: a user exception is stored, to be rethrown once CVode has returned, and reported as fatal.
template <class Body>
int guarded(CallbackData& data, Body&& body) noexcept {
  try {
    return body();
  } catch (...) {
    data.user_exception = std::current_exception();
    return kCallbackFatal;
  }
}

/// A non-finite f or J: recoverable (CVODE retries with a smaller step) unless CVODE has stalled.
int reject_non_finite(CallbackData& data, const char* what, double t) {
  data.non_finite_note = fmt::format("(last rejected evaluation: {} at t = {:.17g} s)", what, t);
  return data.stalled ? kCallbackFatal : kCallbackRecoverable;
}

int rhs_callback(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto& data = *static_cast<CallbackData*>(user_data);
  return guarded(data, [&] {
    // Views onto CVODE's storage; Eigen::Ref binds to a Map without copying or allocating.
    const Eigen::Map<const Vector> x(N_VGetArrayPointer(y), data.n);
    Eigen::Map<Vector> xdot(N_VGetArrayPointer(ydot), data.n);
    data.problem->rhs(t, x, xdot);
    if (!xdot.allFinite()) return reject_non_finite(data, "the right-hand side returned a non-finite derivative", t);
    return kCallbackOk;
  });
}

int jacobian_callback(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix jac, void* user_data,
                      N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
  auto& data = *static_cast<CallbackData*>(user_data);
  return guarded(data, [&] {
    const Eigen::Map<const Vector> x(N_VGetArrayPointer(y), data.n);
    // SUNDenseMatrix stores its n×n entries column-major, as Eigen does by default.
    Eigen::Map<Matrix> J(SUNDenseMatrix_Data(jac), data.n, data.n);
    // OdeProblem promises that J arrives zeroed (a Jacobian may write only its non-zero entries).
    // CVODE 6.4's linear-solver interface is observed to zero the matrix before this call as well
    // (the conformance test still passes with the line below removed); zeroing it here keeps the
    // promise independent of that, for n² stores per Jacobian evaluation.
    J.setZero();
    data.problem->jacobian(t, x, J);
    if (!J.allFinite()) return reject_non_finite(data, "the Jacobian contained a non-finite entry", t);
    return kCallbackOk;
  });
}

int root_callback(sunrealtype t, N_Vector y, sunrealtype* gout, void* user_data) {
  auto& data = *static_cast<CallbackData*>(user_data);
  return guarded(data, [&] {
    const Eigen::Map<const Vector> x(N_VGetArrayPointer(y), data.n);
    const auto& events = data.problem->events;
    for (std::size_t i = 0; i < events.size(); ++i) {
      gout[i] = events[i].g(t, x);
      if (!std::isfinite(gout[i])) {
        data.non_finite_note = fmt::format("(event function '{}' returned {} at t = {:.17g} s)", events[i].name,
                                           gout[i], t);
        return kCallbackFatal;
      }
    }
    return kCallbackOk;
  });
}

/// Keeps CVODE's error text for the failure report instead of letting CVODE print it to stderr.
/// CVODE's only warnings (CV_WARNING) say "t + h = t on the next step": they do not stop the run
/// and are not reported, but they mark it as stalled (see the note on non-finite values above).
void error_handler(int error_code, const char* /*module*/, const char* /*function*/, char* message,
                   void* user_data) noexcept {
  auto& data = *static_cast<CallbackData*>(user_data);
  if (error_code == CV_WARNING) {
    // The only other CVODE warning (root functions identically zero after the first step) is
    // switched off with CVodeSetNoInactiveRootWarn; check the text anyway so it cannot be mistaken.
    if (message != nullptr && std::string_view(message).find("t + h = t") != std::string_view::npos) data.stalled = true;
    return;
  }
  try {
    data.cvode_message = message != nullptr ? message : "";
  } catch (...) {
    data.cvode_message.clear();  // Out of memory while copying a message: keep going without it.
  }
}

/// The one place a CVODE return flag becomes an IntegrationFailure: where (t), with which step
/// (h), why (flag name) and CVODE's own words.
IntegrationFailure to_failure(void* cvode_mem, int flag, const CallbackData& data) {
  IntegrationFailure failure;
  sunrealtype t = 0.0;
  sunrealtype h = 0.0;
  CVodeGetCurrentTime(cvode_mem, &t);
  CVodeGetCurrentStep(cvode_mem, &h);
  if (h == 0.0) CVodeGetLastStep(cvode_mem, &h);  // No step attempted yet: report the last one (or 0).
  failure.t = t;
  failure.h = h;
  failure.flag = sundials::return_flag_name(flag);
  failure.message = data.cvode_message.empty() ? "CVODE reported no message" : data.cvode_message;
  // A rejected non-finite value is the usual root cause of whatever flag follows; the note carries
  // its own time, so it cannot be mistaken for the failure point if it came earlier.
  if (!data.non_finite_note.empty()) failure.message += " " + data.non_finite_note;
  return failure;
}

/// For set-up calls, which cannot fail on input that Integrator::integrate has validated: a
/// failure here is a bug in this wrapper (or out of memory), so it is thrown, not returned.
void check_setup(int flag, const char* function, const CallbackData& data) {
  if (flag == CV_SUCCESS) return;
  throw std::runtime_error(fmt::format("{}: {} failed with {}: {}", data.solver_name, function,
                                       sundials::return_flag_name(flag), data.cvode_message));
}

/// Adds CVODE's counters for the current segment (since CVodeInit or the last CVodeReInit) to `stats`.
void add_segment_stats(void* cvode_mem, IntegratorStats& stats) {
  long value = 0;
  CVodeGetNumSteps(cvode_mem, &value);
  stats.steps += value;
  CVodeGetNumRhsEvals(cvode_mem, &value);
  stats.rhs_evals += value;
  CVodeGetNumLinRhsEvals(cvode_mem, &value);  // f calls made for difference-quotient Jacobians.
  stats.rhs_evals += value;
  CVodeGetNumJacEvals(cvode_mem, &value);
  stats.jacobian_evals += value;
  CVodeGetNumErrTestFails(cvode_mem, &value);
  stats.error_test_failures += value;
  CVodeGetNumNonlinSolvIters(cvode_mem, &value);
  stats.nonlinear_iterations += value;
  CVodeGetNumNonlinSolvConvFails(cvode_mem, &value);
  stats.nonlinear_failures += value;
  CVodeGetNumLinSolvSetups(cvode_mem, &value);
  stats.linear_setups += value;
  sunrealtype h_last = 0.0;
  CVodeGetLastStep(cvode_mem, &h_last);
  if (h_last != 0.0) stats.last_step_s = h_last;  // a segment that took no step keeps the previous value
}

/// Whether t_out is so close to t that CVODE cannot start a step towards it (CVODE refuses
/// |tout − t| < 2·uround·max(|t|, |tout|) with CV_TOO_CLOSE); the state at t then stands for t_out.
bool indistinguishable(double t, double t_out) {
  return std::abs(t_out - t) <= 4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(t), std::abs(t_out));
}

IntegratorResult integrate_with_cvode(int lmm, const char* solver_name, const OdeProblem& problem, double t0,
                                      VectorConstRef x0, const IntegratorOptions& options) {
  const Eigen::Index n = problem.n_states;
  const double t_end = options.output_times.back();
  const int n_events = static_cast<int>(problem.events.size());

  IntegratorResult result;
  reserve_outputs(result, options, n);

  CallbackData data;
  data.problem = &problem;
  data.n = n;
  data.solver_name = solver_name;

  // Declaration order is destruction order reversed: the context outlives everything made with it.
  const sundials::Context context;
  const sundials::NVectorPtr y = sundials::make_serial_vector(n, context);
  Eigen::Map<Vector> y_view(N_VGetArrayPointer(y.get()), n);
  y_view = x0;
  sundials::NVectorPtr atol_vector;
  const sundials::MatrixPtr jacobian_matrix = sundials::make_dense_matrix(n, n, context);
  const sundials::LinearSolverPtr linear_solver = sundials::make_dense_linear_solver(y, jacobian_matrix, context);
  const sundials::CvodeMemoryPtr cvode = sundials::make_cvode_memory(lmm, context);
  void* const mem = cvode.get();

  // The handler goes in first so that every later message is captured rather than printed.
  check_setup(CVodeSetErrHandlerFn(mem, &error_handler, &data), "CVodeSetErrHandlerFn", data);
  check_setup(CVodeInit(mem, &rhs_callback, t0, y.get()), "CVodeInit", data);
  check_setup(CVodeSetUserData(mem, &data), "CVodeSetUserData", data);
  if (options.atol_per_state.size() != 0) {
    atol_vector = sundials::make_serial_vector(n, context);
    Eigen::Map<Vector>(N_VGetArrayPointer(atol_vector.get()), n) = options.atol_per_state;
    check_setup(CVodeSVtolerances(mem, options.rtol, atol_vector.get()), "CVodeSVtolerances", data);
  } else {
    check_setup(CVodeSStolerances(mem, options.rtol, options.atol), "CVodeSStolerances", data);
  }
  check_setup(CVodeSetLinearSolver(mem, linear_solver.get(), jacobian_matrix.get()), "CVodeSetLinearSolver", data);
  if (problem.has_jacobian()) {
    check_setup(CVodeSetJacFn(mem, &jacobian_callback), "CVodeSetJacFn", data);
  }  // Otherwise CVLS uses its dense difference-quotient Jacobian.
  check_setup(CVodeSetMaxNumSteps(mem, options.max_steps), "CVodeSetMaxNumSteps", data);
  if (options.min_step > 0.0) check_setup(CVodeSetMinStep(mem, options.min_step), "CVodeSetMinStep", data);
  if (std::isfinite(options.max_step)) {
    check_setup(CVodeSetMaxStep(mem, options.max_step), "CVodeSetMaxStep", data);
  }
  if (options.initial_step > 0.0) {
    check_setup(CVodeSetInitStep(mem, options.initial_step), "CVodeSetInitStep", data);
  }
  // CVODE shortens its last step to land on t_end exactly and never evaluates f beyond it. Set
  // again after every restart (CVODE drops a stop time once it has been reached).
  const auto set_stop_time = [&](double t_now) {
    if (t_end > t_now) check_setup(CVodeSetStopTime(mem, t_end), "CVodeSetStopTime", data);
  };
  set_stop_time(t0);
  std::vector<int> roots_found(static_cast<std::size_t>(n_events), 0);
  if (n_events > 0) {
    std::vector<int> directions;
    for (const Event& e : problem.events) directions.push_back(e.direction);
    check_setup(CVodeRootInit(mem, n_events, &root_callback), "CVodeRootInit", data);
    check_setup(CVodeSetRootDirection(mem, directions.data()), "CVodeSetRootDirection", data);
    check_setup(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn", data);
  }

  IntegratorStats totals;  // counters of the segments before the current one
  double t_now = t0;
  bool finished = false;
  for (std::size_t k = 0; k < options.output_times.size() && !finished; ++k) {
    const double t_out = options.output_times[k];
    if (t_out == t0) {  // Only the first output time can equal t0 (validated): x(t0) = x0 exactly.
      record_output(result, options, t_out, x0);
      continue;
    }
    if (interrupt_requested() != 0) throw Interrupted(t_now);  // SIGINT/SIGTERM, polled once per output interval
    long events_this_interval = 0;
    while (true) {
      // The run's budget (max_total_steps): CVODE's own limit is per CVode call, so each call gets
      // what is left of the run's budget when that is less than max_steps.
      bool budget_limited = false;
      if (options.max_total_steps > 0) {
        long segment_steps = 0;
        CVodeGetNumSteps(mem, &segment_steps);
        const long left = options.max_total_steps - totals.steps - segment_steps;
        budget_limited = left < options.max_steps;
        check_setup(CVodeSetMaxNumSteps(mem, std::max(1L, budget_limited ? left : options.max_steps)),
                    "CVodeSetMaxNumSteps", data);
      }
      sunrealtype t_reached = t_now;
      const int flag = CVode(mem, t_out, y.get(), &t_reached, CV_NORMAL);
      if (data.user_exception) std::rethrow_exception(data.user_exception);
      if (flag < 0) {
        result.status = IntegrationStatus::kFailure;
        result.failure = to_failure(mem, flag, data);
        if (flag == CV_TOO_MUCH_WORK && budget_limited) {
          result.failure.flag = "STEP_BUDGET";
          result.failure.message = fmt::format("the run's step budget max_total_steps = {} is spent ({})",
                                               options.max_total_steps, result.failure.message);
        }
        // The state where it stopped, from CVODE's interpolant at the current time.
        sunrealtype t_cur = t_now;
        CVodeGetCurrentTime(mem, &t_cur);
        if (CVodeGetDky(mem, t_cur, 0, y.get()) == CV_SUCCESS) result.failure.x = y_view;
        finished = true;
        break;
      }
      t_now = t_reached;
      if (flag != CV_ROOT_RETURN) {
        // CV_SUCCESS (interpolated at t_out) or CV_TSTOP_RETURN (landed on t_end): either way CVODE
        // sets t_reached = t_out exactly. Record what CVODE reports, so the tests can hold it to that.
        record_output(result, options, t_reached, y_view);
        break;
      }
      // An event at t* = t_reached, with y = x(t*) from CVODE's interpolant.
      check_setup(CVodeGetRootInfo(mem, roots_found.data()), "CVodeGetRootInfo", data);
      std::vector<detail::FoundEvent> found;
      for (int i = 0; i < n_events; ++i) {
        if (roots_found[static_cast<std::size_t>(i)] != 0) found.push_back({i, roots_found[static_cast<std::size_t>(i)]});
      }
      const bool stop = detail::apply_event_actions(problem, found, t_reached, y_view, result);
      const bool at_output = indistinguishable(t_reached, t_out);
      if (stop) {
        record_output(result, options, at_output ? t_out : t_reached, y_view);
        finished = true;
        break;
      }
      if (++events_this_interval > options.max_steps) {
        result.status = IntegrationStatus::kFailure;
        result.failure = IntegrationFailure{
            t_reached, 0.0, "TOO_MANY_EVENTS",
            fmt::format("{} events within one output interval (max_steps = {}) before t = {:.17g} s; the event "
                        "actions do not let the state leave the switching surface",
                        events_this_interval, options.max_steps, t_out),
            Vector(y_view)};
        finished = true;
        break;
      }
      add_segment_stats(mem, totals);
      check_setup(CVodeReInit(mem, t_reached, y.get()), "CVodeReInit", data);
      set_stop_time(t_reached);
      if (at_output) {
        record_output(result, options, t_out, y_view);
        break;
      }
    }
  }

  add_segment_stats(mem, totals);
  totals.events = result.stats.events;
  result.stats = totals;
  return result;
}

/// cvode-bdf and cvode-adams: one step loop, CVODE's linear multistep method chosen at registration.
class CvodeIntegrator final : public detail::Backend {
 public:
  CvodeIntegrator(const detail::BackendInfo& info, int lmm) : Backend(info), lmm_(lmm) {}

 private:
  IntegratorResult do_integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                const IntegratorOptions& options) const override {
    return integrate_with_cvode(lmm_, name().c_str(), problem, t0, x0, options);
  }
  int lmm_;
};

}  // namespace

std::vector<IntegratorEntry> cvode_backends() {
  using detail::register_backend;
  // Adams–Moulton is not stiff (A-stable only at orders 1 and 2), but its Newton iteration uses J.
  return {
      register_backend<CvodeIntegrator>(
          {"cvode-bdf",
           {.stiff = true, .adaptive = true, .order = 5, .uses_jacobian = true, .events = true},
           "SUNDIALS CVODE " SUNDIALS_VERSION ": variable-order BDF (1-5), Newton, dense direct linear solver, "
           "rootfinding for events"},
          CV_BDF),
      register_backend<CvodeIntegrator>({"cvode-adams",
                                         {.adaptive = true, .order = 12, .uses_jacobian = true, .events = true},
                                         "SUNDIALS CVODE " SUNDIALS_VERSION
                                         ": variable-order Adams-Moulton (1-12), Newton, dense direct linear solver, "
                                         "rootfinding for events; non-stiff"},
                                        CV_ADAMS),
  };
}

}  // namespace aero::solvers
