// A dynamical system that owns what it changes while it runs (Drake's System and Context in one
// object, Pinocchio's Model and Data side by side): parameters are const members, hybrid modes
// and work buffers are ordinary members, and `clone()` gives an independent copy.
//
// Integrators never see this class: `make_problem` turns a system into an `OdeProblem` whose
// functions call the system the problem owns. Copying that problem clones the system and binds
// the copy's functions to the clone, so a copied problem shares no mutable state with the
// original and copies can be integrated on several threads at once.
#pragma once

#include "aero/core/ode_problem.hpp"
#include "aero/core/types.hpp"

#include <memory>
#include <string>
#include <vector>

namespace aero {

/// A signal a system reports at every output time (a CSV column stem and its unit).
struct SignalInfo {
  std::string stem;  ///< e.g. "traction"
  std::string unit;  ///< e.g. "N"
};

/// The index of `stem` in `signals`; throws std::invalid_argument when it is absent.
[[nodiscard]] Eigen::Index signal_index(const std::vector<SignalInfo>& signals, const std::string& stem);

/// The static description of one event of a system.
struct EventInfo {
  std::string name;     ///< For logs, e.g. "flap_upper_stop".
  int direction{0};     ///< +1 rising only, −1 falling only, 0 both.
  bool has_action{true};  ///< False: the event is recorded and the integration continues.
};

class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  /// An independent copy: same parameters, same current modes, its own buffers.
  [[nodiscard]] virtual std::unique_ptr<OdeSystem> clone() const = 0;

  [[nodiscard]] virtual int n_states() const = 0;
  [[nodiscard]] virtual std::vector<std::string> state_names() const { return {}; }
  /// xdot = f(t, x). Allocation-free after construction.
  virtual void rhs(double t, VectorConstRef x, VectorRef xdot) = 0;
  [[nodiscard]] virtual bool has_jacobian() const { return false; }
  /// J = ∂f/∂x at (t, x); J arrives sized n×n. Called only when has_jacobian().
  virtual void jacobian(double t, VectorConstRef x, MatrixRef J);
  /// Optional: rhs and jacobian as functions bound to this object that skip the virtual calls
  /// (a system that evaluates through a fixed-size kernel, static_loop.hpp); make_problem uses
  /// them when given, and asks again for every copy. Empty (the default): rhs() and jacobian().
  [[nodiscard]] virtual RhsFunction direct_rhs() { return nullptr; }
  [[nodiscard]] virtual JacobianFunction direct_jacobian() { return nullptr; }

  [[nodiscard]] virtual std::vector<EventInfo> events() const { return {}; }
  /// g_i(t, x): event i happens where it changes sign.
  [[nodiscard]] virtual double event_value(std::size_t i, double t, VectorConstRef x);
  /// The action of event i at its located time: may change x (a reset map) and the modes.
  virtual EventResponse event_action(std::size_t i, double t, VectorRef x);
  /// Sets the modes from the initial state (every integration starts from the modes x0 implies).
  virtual void initialize(double /*t0*/, VectorConstRef /*x0*/) {}
  /// The sample period T [s] of a sampled-data part (SampledUpdate), 0 = none.
  [[nodiscard]] virtual double sample_period_s() const { return 0.0; }
  /// The discrete update at a sample instant t_k (called only when sample_period_s() > 0).
  virtual void sample_update(double /*t*/, VectorRef /*x*/) {}
  /// The LTI structure for exact back ends, or null.
  [[nodiscard]] virtual std::shared_ptr<const LinearStructure> linear_structure() const { return nullptr; }

  /// Signals reported at every output time, in order (none by default).
  [[nodiscard]] virtual std::vector<SignalInfo> signals() const { return {}; }
  /// Writes signals().size() values at (t, x).
  virtual void evaluate_signals(double t, VectorConstRef x, VectorRef out);
};

/// The problem of `system`: it owns the system; rhs, jacobian, events and initialize call it.
[[nodiscard]] OdeProblem make_problem(std::unique_ptr<OdeSystem> system);

}  // namespace aero
