// The step loop shared by every Boost.Odeint back end: step-size bookkeeping, exact output times,
// event location and restarts, failures, statistics. odeint itself only takes single steps here
// (through an adapter, below); everything the Integrator interface promises is enforced in this file.
//
// Adapter (ExplicitAdapter<Method> in explicit_steppers.cpp, Rosenbrock4Adapter in rosenbrock4.cpp;
// constructed per run as Adapter(OdeintSystem&, const IntegratorOptions&) by OdeintIntegrator,
// odeint_backend.hpp) — holds the current point (t, z):
//   using State = …;                               std::vector<double> or ublas::vector<double>
//   bool adaptive() const;                         error-controlled (else fixed step)
//   bool dense() const;                            true: outputs and event roots inside an accepted
//                                                  step come from the stepper's interpolant, and steps
//                                                  run over output times; false: steps are shortened
//                                                  to land on every output time
//   int order() const;                             for the initial step estimate
//   void start(double t, const State& z);          (re)start at (t, z): after t0 and after each event
//   bool attempt(double dt, double t_new, double& dt_next);
//                                                  one trial step of size dt from (t, z), landing at
//                                                  t_new (= t + dt up to rounding); true if accepted.
//                                                  dt_next: the stepper's proposal for the next step.
//                                                  May throw NonFiniteValue (then it was rejected).
//   const State& z_new() const;                    after an accepted attempt
//   const State& z() const;                        the current state (after start or advance)
//   void state_at(double t, State& out);           after an accepted attempt, t in (t_old, t_new]:
//                                                  the interpolant (dense) or a re-step of size
//                                                  t − t_old from the step's start (not dense)
//   void advance();                                make the accepted point current
//
// Step sizes. The trial step is min(proposal, max_step), shortened to land exactly on the next
// output time (or, for dense adapters, on the end time) when it would reach or pass it; a step up
// to 1 ppm longer than the proposal (but never longer than max_step) is taken instead of leaving a
// sliver of an interval. After a
// step shortened this way the proposal from before the shortening is kept (the shortened step says
// nothing about the step the solution allows). Rejected trial steps shrink by at least 10 %.
// Every attempt (accepted or rejected) counts against max_steps per output interval and segment
// between event restarts (ODEINT_STEP_LIMIT). A step that can no longer advance t (h < 16·ε·|t|) ends the run with
// ODEINT_STEP_UNDERFLOW, or NONFINITE_STATE when the last rejections were caused by NaN/Inf (a
// right-hand side that is undefined ahead of t). f is never evaluated outside [t0, t_end].
//
// Events. After every accepted step from t_a to t_b each event function is evaluated at t_b. An
// event fires when g was strictly negative at t_a and is ≥ 0 at t_b (rising), or strictly positive
// and ≤ 0 (falling), and Event::direction admits that crossing. A zero at t_a takes the sign g has
// just after it (at t_a + min(tolerance, h/2)), as CVODE's rootfinder does after a restart; leaving
// a zero never fires. Each firing root is located by the Illinois method on the step's
// dense output or re-steps, until its bracket [t_lo, t_hi] is narrower than
// OdeProblem::event_time_tolerance_s (or than the spacing of doubles there); t* = t_hi, the end at
// which g has crossed, so the restart does not find the same root again. The earliest root wins;
// events whose roots lie within the tolerance of it are simultaneous. Outputs before t* are
// produced from the step (interpolated or re-stepped), the actions run (event_support.hpp), and
// the stepper restarts at (t*, x_new) with the step-size proposal it had. More than max_steps
// events within one output interval end the run with TOO_MANY_EVENTS.
//
// Private to solvers/odeint/.
#pragma once

#include "aero/core/integrator.hpp"
#include "event_support.hpp"
#include "odeint_system.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace aero::solvers::odeint_detail {

/// Whether State is a fixed-size std::array (its size is then the problem's, checked by the back end).
template <class State>
struct IsFixedState : std::false_type {};
template <std::size_t N>
struct IsFixedState<std::array<double, N>> : std::true_type {};

template <class State>
State make_state(Eigen::Index n) {
  if constexpr (IsFixedState<State>::value) {
    static_cast<void>(n);
    return State{};
  } else {
    return State(static_cast<std::size_t>(n));
  }
}

template <class State>
const double* data_of(const State& s) {
  return &s[0];
}

template <class State>
double* data_of(State& s) {
  return &s[0];
}

/// Initial step after Hairer, Nørsett & Wanner, Solving ODEs I, §II.4 ("starting step size"):
/// h0 = 0.01·‖x0‖/‖f0‖, one explicit Euler step of h0 to estimate ‖f′‖, then
/// h1 = (0.01 / max(‖f0‖, ‖f′‖))^(1/(p+1)); h = min(100·h0, h1), all norms weighted by the
/// tolerances. Bounded by max_step and by the interval to the end time. Costs two f calls.
template <class State>
double initial_step(OdeintSystem& sys, double t0, const State& z0, double t_end, double max_step, int order) {
  const Eigen::Index n = sys.size();
  const double span = std::min(t_end - t0, max_step);
  try {
    State f0 = make_state<State>(n);
    sys.rhs(data_of(z0), data_of(f0), t0);
    const double d0 = sys.weighted_norm(data_of(z0), data_of(z0));
    const double d1 = sys.weighted_norm(data_of(f0), data_of(z0));
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, span);
    State z1 = make_state<State>(n);
    for (Eigen::Index i = 0; i < n; ++i) data_of(z1)[i] = data_of(z0)[i] + h0 * data_of(f0)[i];
    State f1 = make_state<State>(n);
    sys.rhs(data_of(z1), data_of(f1), t0 + h0);
    for (Eigen::Index i = 0; i < n; ++i) data_of(f1)[i] = (data_of(f1)[i] - data_of(f0)[i]) / h0;
    const double d2 = sys.weighted_norm(data_of(f1), data_of(z0));
    const double d12 = std::max(d1, d2);
    const double h1 = d12 <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / d12, 1.0 / (order + 1));
    return std::min({100.0 * h0, h1, span});
  } catch (const NonFiniteValue&) {
    return span * 1e-6;  // f undefined right at the start: start tiny and let the step control work
  }
}

template <class Adapter>
class Driver {
 public:
  using State = typename Adapter::State;

  Driver(Adapter& stepper, OdeintSystem& sys, const IntegratorOptions& options)
      : stepper_(stepper), sys_(sys), options_(options), problem_(sys.problem()),
        n_events_(static_cast<int>(sys.problem().events.size())) {}

  IntegratorResult run(double t0, VectorConstRef x0) {
    reserve_outputs(result_, options_, sys_.size());
    try {
      loop(t0, x0);
    } catch (const NonFiniteEventFunction& e) {
      fail(e.t, last_dt_, "NONFINITE_EVENT_FUNCTION", e.what);
    }
    result_.stats.rhs_evals = sys_.rhs_evals();
    result_.stats.jacobian_evals = sys_.jacobian_evals();
    return std::move(result_);
  }

 private:
  void loop(double t0, VectorConstRef x0) {
    const auto& outs = options_.output_times;
    const Eigen::Index n = sys_.size();
    x_out_.resize(n);
    std::size_t k = 0;
    if (outs[0] == t0) {  // only the first output time may equal t0 (validated)
      record_output(result_, options_, t0, x0);
      k = 1;
    }
    if (k == outs.size()) return;  // zero-length interval: f is never called
    const double t_end = outs.back();

    State z = make_state<State>(n);
    sys_.to_z(x0, data_of(z));
    t_ = t0;
    stepper_.start(t_, z);
    double dt = std::numeric_limits<double>::infinity();  // fixed-step, fixed_step = 0: one step per interval
    if (stepper_.adaptive()) {
      dt = options_.initial_step > 0.0 ? options_.initial_step
                                       : initial_step(sys_, t0, z, t_end, options_.max_step, stepper_.order());
    } else if (options_.fixed_step > 0.0) {
      dt = options_.fixed_step;
    }
    g_.assign(static_cast<std::size_t>(n_events_), 0.0);
    g_new_.assign(static_cast<std::size_t>(n_events_), 0.0);
    for (int i = 0; i < n_events_; ++i) g_[static_cast<std::size_t>(i)] = event_value(i, t_, z);

    long attempts = 0;           // since the last output (the step budget)
    long total_attempts = 0;     // in the whole run (max_total_steps)
    long events_in_interval = 0;
    bool non_finite_last = false;
    std::string non_finite_what;
    State z_event = make_state<State>(n);

    while (k < outs.size()) {
      if (interrupt_requested() != 0) throw Interrupted(t_);  // SIGINT/SIGTERM: a flag read, no step changed
      const double target = stepper_.dense() ? t_end : outs[k];
      const double proposal = std::min(dt, options_.max_step);
      double dt_try = proposal;
      bool lands = false;
      if (target - t_ <= std::min(proposal * (1.0 + 1e-6), options_.max_step)) {
        dt_try = target - t_;
        // Never let t + dt pass the target by rounding: f must not be evaluated beyond it.
        while (t_ + dt_try > target) dt_try = std::nextafter(dt_try, 0.0);
        lands = true;
      }
      const double t_floor = 16.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(t_), std::abs(target));
      if (!lands && !(dt_try > t_floor)) {
        if (non_finite_last) {
          fail_at(t_, dt_try, "NONFINITE_STATE",
               fmt::format("step size fell to {:.3g} s at t = {:.17g} s while rejecting non-finite values; last: {}",
                           dt_try, t_, non_finite_what));
        } else {
          fail_at(t_, dt_try, "ODEINT_STEP_UNDERFLOW",
               fmt::format("step size {:.3g} s can no longer advance t = {:.17g} s (below 16·ε·|t|); the error "
                           "test keeps failing there",
                           dt_try, t_));
        }
        return;
      }
      if (stepper_.adaptive() && !lands && options_.min_step > 0.0 && dt_try < options_.min_step) {
        fail_at(t_, dt_try, "ODEINT_STEP_FLOOR",
             fmt::format("the step size fell to {:.3g} s at t = {:.17g} s, below the floor min_step = {:.3g} s{}", dt_try,
                         t_, options_.min_step, non_finite_last ? "; last rejected: " + non_finite_what : std::string()));
        return;
      }
      if (options_.max_total_steps > 0 && total_attempts >= options_.max_total_steps) {
        fail_at(t_, dt_try, "STEP_BUDGET",
             fmt::format("the run's step budget max_total_steps = {} (accepted and rejected) is spent before the "
                         "output time {:.17g} s",
                         options_.max_total_steps, outs[k]));
        return;
      }
      ++total_attempts;
      if (attempts >= options_.max_steps) {
        fail_at(t_, dt_try, "ODEINT_STEP_LIMIT",
             fmt::format("max_steps = {} steps (accepted and rejected) taken without reaching the output time "
                         "{:.17g} s",
                         options_.max_steps, outs[k]));
        return;
      }
      ++attempts;
      const double t_new = lands ? target : t_ + dt_try;
      double dt_next = dt_try;
      bool accepted = false;
      try {
        accepted = stepper_.attempt(dt_try, t_new, dt_next);
        non_finite_last = false;
      } catch (const NonFiniteValue& e) {
        non_finite_last = true;
        non_finite_what = e.what;
        if (!stepper_.adaptive()) {
          fail_at(t_, dt_try, "NONFINITE_STATE", fmt::format("{} (fixed step {:.3g} s cannot be reduced)", e.what, dt_try));
          return;
        }
        dt_next = 0.25 * dt_try;
      }
      last_dt_ = dt_try;
      if (!accepted) {
        ++result_.stats.error_test_failures;
        dt = (std::isfinite(dt_next) && dt_next > 0.0) ? std::min(dt_next, 0.9 * dt_try) : 0.25 * dt_try;
        continue;
      }
      ++result_.stats.steps;
      result_.stats.last_step_s = dt_try;
      if (!(std::isfinite(dt_next) && dt_next > 0.0)) dt_next = dt_try;
      if (!stepper_.adaptive()) {
        dt_next = options_.fixed_step > 0.0 ? options_.fixed_step : std::numeric_limits<double>::infinity();
      } else if (lands) {
        dt_next = std::max(dt_next, proposal);
      }

      // ---- events in (t, t_new] ----
      if (n_events_ > 0) {
        const State& zb = stepper_.z_new();
        for (int i = 0; i < n_events_; ++i) g_new_[static_cast<std::size_t>(i)] = event_value(i, t_new, zb);
        double t_star = 0.0;
        std::vector<detail::FoundEvent> found = locate_events(t_new, z_event, t_star);
        if (!found.empty()) {
          // Outputs inside the step before the event come from the step itself.
          while (k < outs.size() && outs[k] < t_star && !indistinguishable(outs[k], t_star)) {
            stepper_.state_at(outs[k], z_scratch(n));
            emit(outs[k], scratch_);
            ++k;
            attempts = 0;
            events_in_interval = 0;
          }
          sys_.to_x(data_of(z_event), x_out_);
          const bool stop = detail::apply_event_actions(problem_, found, t_star, x_out_, result_);
          const bool at_output = k < outs.size() && indistinguishable(outs[k], t_star);
          if (at_output) {
            record_output(result_, options_, outs[k], x_out_);
            ++k;
            attempts = 0;
            events_in_interval = 0;
          }
          if (stop) {
            if (!at_output) {
              record_output(result_, options_, t_star, x_out_);
            }
            return;
          }
          if (++events_in_interval > options_.max_steps) {
            fail_at(t_star, dt_try, "TOO_MANY_EVENTS",
                 fmt::format("more than max_steps = {} events within one output interval before t = {:.17g} s; the "
                             "event actions do not let the state leave the switching surface",
                             options_.max_steps, k < outs.size() ? outs[k] : t_end));
            return;
          }
          sys_.to_z(x_out_, data_of(z));
          t_ = t_star;
          stepper_.start(t_, z);
          attempts = 0;  // a new segment gets a fresh step budget, as CVODE's does after CVodeReInit
          for (int i = 0; i < n_events_; ++i) g_[static_cast<std::size_t>(i)] = event_value(i, t_, z);
          dt = dt_next;
          continue;
        }
        g_.swap(g_new_);
      }

      // ---- outputs in (t, t_new] ----
      while (k < outs.size() && outs[k] <= t_new) {
        if (outs[k] == t_new) {
          emit(outs[k], stepper_.z_new());
        } else {
          stepper_.state_at(outs[k], z_scratch(n));
          emit(outs[k], scratch_);
        }
        ++k;
        attempts = 0;
        events_in_interval = 0;
      }
      stepper_.advance();
      t_ = t_new;
      dt = dt_next;
    }
  }

  /// Fired events of the step (t_, t_new] with their common time t* and the state there.
  std::vector<detail::FoundEvent> locate_events(double t_new, State& z_star, double& t_star) {
    std::vector<detail::FoundEvent> fired;
    std::vector<double> roots;
    std::vector<State> states;
    for (int i = 0; i < n_events_; ++i) {
      double a = t_;
      double ga = g_[static_cast<std::size_t>(i)];
      const double gb = g_new_[static_cast<std::size_t>(i)];
      if (ga == 0.0 && gb != 0.0) {
        // g starts the step exactly on zero (typically right after a restart that put the state
        // on the surface): take its sign just after t_, as CVODE does, so that a crossing later in
        // the same step (0 → + → − within one long step) is not missed.
        a = t_ + std::min(problem_.event_time_tolerance_s, 0.5 * (t_new - t_));
        stepper_.state_at(a, z_scratch(sys_.size()));
        ga = event_value(i, a, scratch_);
      }
      int crossing = 0;
      if (ga < 0.0 && gb >= 0.0) crossing = +1;
      if (ga > 0.0 && gb <= 0.0) crossing = -1;
      if (crossing == 0 || !detail::direction_matches(problem_.events[static_cast<std::size_t>(i)].direction, crossing)) {
        continue;
      }
      State z_root = make_state<State>(sys_.size());
      roots.push_back(locate_root(i, crossing, a, ga, t_new, z_root));
      states.push_back(std::move(z_root));
      fired.push_back({i, crossing});
    }
    if (fired.empty()) return fired;
    const auto earliest = static_cast<std::size_t>(std::min_element(roots.begin(), roots.end()) - roots.begin());
    t_star = roots[earliest];
    z_star = states[earliest];
    std::vector<detail::FoundEvent> simultaneous;
    for (std::size_t j = 0; j < fired.size(); ++j) {
      if (roots[j] <= t_star + problem_.event_time_tolerance_s) simultaneous.push_back(fired[j]);
    }
    return simultaneous;
  }

  /// Illinois (modified regula falsi) on G(t) = g_i(t, x(t)) over [a, t_new] (G(a) = ga), where
  /// x(t) is the adapter's state_at. Returns the end of the final bracket on the crossed side, with
  /// its state.
  double locate_root(int i, int crossing, double a, double ga, double t_new, State& z_root) {
    const double tol = problem_.event_time_tolerance_s;
    double b = t_new;
    double gb = g_new_[static_cast<std::size_t>(i)];
    z_root = stepper_.z_new();
    State zc = make_state<State>(sys_.size());
    int kept_side = 0;  // +1: b moved last time, −1: a moved last time (Illinois halving)
    for (int iteration = 0; iteration < 200 && gb != 0.0; ++iteration) {
      const double width = b - a;
      if (width <= tol || width <= 4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(a), std::abs(b))) {
        break;
      }
      double c = b - gb * width / (gb - ga);
      // Every 4th iteration bisect, which bounds the iteration count even where regula falsi creeps;
      // keep c at least tol/2 from both ends so that every evaluation can shrink the bracket below tol.
      if (iteration % 4 == 3 || !(c > a && c < b)) c = a + 0.5 * width;
      c = std::clamp(c, a + 0.5 * std::min(tol, 0.5 * width), b - 0.5 * std::min(tol, 0.5 * width));
      stepper_.state_at(c, zc);
      const double gc = event_value(i, c, zc);
      const bool crossed = crossing > 0 ? gc >= 0.0 : gc <= 0.0;
      if (crossed) {
        b = c;
        gb = gc;
        z_root = zc;
        if (kept_side == +1) ga *= 0.5;
        kept_side = +1;
      } else {
        a = c;
        ga = gc;
        if (kept_side == -1) gb *= 0.5;
        kept_side = -1;
      }
    }
    return b;
  }

  double event_value(int i, double t, const State& z) { return sys_.event_function(i, t, data_of(z)); }

  static bool indistinguishable(double a, double b) {
    return std::abs(a - b) <= 4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(a), std::abs(b));
  }

  State& z_scratch(Eigen::Index n) {
    if (static_cast<Eigen::Index>(scratch_.size()) != n) scratch_ = make_state<State>(n);
    return scratch_;
  }

  void emit(double t, const State& z) {
    if (!sys_.scaled()) {  // S = I: z is x, recorded without the copy through S z (x·1 = x exactly)
      record_output(result_, options_, t, Eigen::Map<const Vector>(data_of(z), sys_.size()));
      return;
    }
    sys_.to_x(data_of(z), x_out_);
    record_output(result_, options_, t, x_out_);
  }

  /// fail() with the state where the run stopped (the stepper's current state), for the report.
  void fail_at(double t, double h, std::string flag, std::string message) {
    fail(t, h, std::move(flag), std::move(message));
    result_.failure.x.resize(sys_.size());
    sys_.to_x(data_of(stepper_.z()), result_.failure.x);
  }

  void fail(double t, double h, std::string flag, std::string message) {
    result_.status = IntegrationStatus::kFailure;
    result_.failure = IntegrationFailure{t, h, std::move(flag), std::move(message), {}};
  }

  Adapter& stepper_;
  OdeintSystem& sys_;
  const IntegratorOptions& options_;
  const OdeProblem& problem_;
  int n_events_;
  IntegratorResult result_;
  double t_{0.0};
  double last_dt_{0.0};
  std::vector<double> g_, g_new_;
  State scratch_;
  Vector x_out_;
};

}  // namespace aero::solvers::odeint_detail
