// The initial-value problem every integrator solves: x' = f(t, x), x(t0) = x0.
//
// A problem knows nothing of the physics behind it: models build one by binding their parameters
// and input signals into `rhs` (and, where they can, an exact `jacobian`). Integrators receive
// only this struct, so no solver ever includes a model header.
//
// A problem with state that changes while it runs (hybrid modes, anti-windup modes, work buffers)
// is built from an `OdeSystem` (ode_system.hpp) with `make_problem`: the problem then owns the
// system, and copying the problem clones it, so a copy shares no mutable state with the
// original. Integrating one problem object from two threads at once is a data race; integrate a
// copy on each thread.
#pragma once

#include "aero/core/types.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace aero {

class OdeSystem;

/// xdot = f(t, x). Must write every entry of `xdot`; must not allocate in steady state.
using RhsFunction = std::function<void(double t, VectorConstRef x, VectorRef xdot)>;
/// J = ∂f/∂x evaluated at (t, x). `J` arrives sized n×n and zeroed — every back end clears it
/// before each call (the conformance suite checks it) — so a Jacobian may write only its non-zero
/// entries.
using JacobianFunction = std::function<void(double t, VectorConstRef x, MatrixRef J)>;

/// What the integrator does after an event's action has run.
enum class EventResponse {
  kContinue,  ///< Restart the integration at the event time from the (possibly changed) state.
  kStop,      ///< End the integration at the event time (the result ends there).
};

/// A zero-crossing event: the integrator locates t* where g(t*, x(t*)) = 0 (to within
/// `event_time_tolerance_s` of the problem), stops there, calls `action`, and restarts cleanly.
/// Models use events for hybrid behaviour (hard stops, saturation): the action may change the state
/// (a reset map) and any mode the right-hand side reads from shared state it captured.
struct Event {
  std::string name;                                       ///< For logs, e.g. "flap_upper_stop".
  std::function<double(double t, VectorConstRef x)> g;    ///< Event function; an event is a sign change.
  int direction{0};                                       ///< +1: only rising (− to +), −1: only falling, 0: both.
  std::function<EventResponse(double t, VectorRef x)> action;  ///< Optional; empty = record and continue.
};

/// One located event.
struct EventRecord {
  double t{0.0};         ///< Event time [s].
  std::string name;      ///< Event::name.
  int direction{0};      ///< +1 rising, −1 falling.
};

/// The structure of a linear time-invariant problem x' = A x + B u(t), for back ends that solve
/// it exactly. `input` must be piecewise constant between consecutive output times: exact back
/// ends evaluate it at the left end of each output interval (zero-order hold).
struct LinearStructure {
  Matrix A;  ///< n×n
  Matrix B;  ///< n×m
  std::function<void(double t, VectorRef u)> input;  ///< u(t), written into a vector of size m.
};

/// A sampled-data part of a problem (a controller running as discrete-time code): at every
/// sample instant t_k = k·period_s the common driver (Integrator::integrate) stops the back end
/// exactly there, calls `update(t_k, x)`, which may change x (the discrete state and the output it
/// holds until the next sample), and restarts the back end from the updated state. Between samples
/// the right-hand side must give those states zero derivative, so every back end integrates the
/// continuous part exactly as it would any other problem. An output time at a sample instant
/// reports the state after the update. period_s = 0: no sampling.
struct SampledUpdate {
  double period_s{0.0};                                 ///< T [s]; > 0 when sampled.
  std::function<void(double t, VectorRef x)> update;  ///< The discrete update at t_k.
};

struct OdeProblem {
  int n_states{0};                       ///< Dimension of x.
  RhsFunction rhs;                       ///< Right-hand side f(t, x). Required.
  JacobianFunction jacobian;             ///< Optional exact ∂f/∂x; empty means "none". J arrives zeroed (above).
  std::vector<std::string> state_names;  ///< Optional, one per state, with units, e.g. "alpha_rad".
  std::vector<Event> events;             ///< Optional zero-crossing events (back ends that support them).
  double event_time_tolerance_s{1e-10};  ///< How precisely event times are located [s].
  /// Optional: called by Integrator::integrate with (t0, x0) before the back end starts, so a
  /// hybrid model can set its discrete mode from the initial state (and a problem integrated
  /// twice starts from the same mode both times).
  std::function<void(double t0, VectorConstRef x0)> initialize;
  /// Set when the problem is LTI (make_lti_problem, linear closed loops); null otherwise.
  std::shared_ptr<const LinearStructure> linear;
  /// Optional sampled-data updates (SampledUpdate); period 0 = a purely continuous problem.
  SampledUpdate sampled;

  [[nodiscard]] bool has_jacobian() const { return static_cast<bool>(jacobian); }

  /// The system behind this problem (make_problem), or null for one built from plain functions.
  [[nodiscard]] OdeSystem* system() const { return system_.get(); }

  OdeProblem();
  ~OdeProblem();
  /// Clones the owned system (if any) and binds the copy's functions to the clone.
  OdeProblem(const OdeProblem& other);
  OdeProblem& operator=(const OdeProblem& other);
  OdeProblem(OdeProblem&& other) noexcept;
  OdeProblem& operator=(OdeProblem&& other) noexcept;

 private:
  friend OdeProblem make_problem(std::unique_ptr<OdeSystem> system);
  /// Points rhs, jacobian, events and initialize at system_.
  void bind_to_system();
  std::unique_ptr<OdeSystem> system_;
};

}  // namespace aero
