// A plant as the loops see it: an input–output system
//   x' = f_m(x, u),  y = g(x, u)
// in its current discrete mode m, with events g_i(x, u) = 0 that switch the mode and may reset the
// state (hard stops), and the signals a run reports, looked up by name.
//
// Like OdeSystem, a plant owns what it changes while it runs (its mode, its work buffers) and
// `clone()` gives an independent copy. Models implement this interface (models/); the loops in
// core (open_loop.hpp, closed_loop.hpp) drive any plant through it, so they know no physics.
#pragma once

#include "aero/core/linearize.hpp"
#include "aero/core/ode_system.hpp"
#include "aero/core/types.hpp"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace aero {

struct LoopSpec;
class LoopKernel;

/// Writes the plant input vector at the state the caller is looking at (a loop computes it from
/// its whole state, including the controller's). Passed to event functions and actions, which may
/// need u at a state they have just changed.
class PlantInputSource {
 public:
  virtual ~PlantInputSource() = default;
  virtual void input(VectorRef u) const = 0;
};

/// A PlantInputSource from a callable `void(VectorRef u)`, without allocation.
template <class F>
class PlantInputFrom final : public PlantInputSource {
 public:
  explicit PlantInputFrom(F f) : f_(std::move(f)) {}
  void input(VectorRef u) const override { f_(u); }

 private:
  F f_;
};

class Plant {
 public:
  virtual ~Plant() = default;
  [[nodiscard]] virtual std::unique_ptr<Plant> clone() const = 0;

  [[nodiscard]] virtual int n_states() const = 0;
  [[nodiscard]] virtual int n_inputs() const = 0;
  [[nodiscard]] virtual int n_outputs() const = 0;
  [[nodiscard]] virtual std::vector<std::string> state_names() const = 0;

  /// xdot = f(x, u) in the current mode. Allocation-free.
  virtual void f(VectorConstRef x, VectorConstRef u, VectorRef xdot) = 0;
  /// y = g(x, u). Allocation-free.
  virtual void g(VectorConstRef x, VectorConstRef u, VectorRef y) = 0;
  /// Writes y[i] = g_i(x, u), the one output a loop feeds back, into the work vector y
  /// (n_outputs entries; the others may be left as they are or overwritten). The default
  /// evaluates all of g; a plant whose outputs are costly computes only output i — with the
  /// operations g uses for it, so that both give the same number. Allocation-free.
  virtual void output(int i, VectorConstRef x, VectorConstRef u, VectorRef y) {
    static_cast<void>(i);
    g(x, u, y);
  }
  /// True when jacobian() and output_jacobian() are exact.
  [[nodiscard]] virtual bool has_jacobians() const = 0;
  /// fx = ∂f/∂x (n×n), fu = ∂f/∂u (n×m) in the current mode; both arrive sized.
  virtual void jacobian(VectorConstRef x, VectorConstRef u, MatrixRef fx, MatrixRef fu);
  /// gx = ∂g/∂x (p×n), gu = ∂g/∂u (p×m); both arrive sized.
  virtual void output_jacobian(VectorConstRef x, VectorConstRef u, MatrixRef gx, MatrixRef gu);
  /// True when f and g are linear in (x, u) (a loop around it is then LTI in its reference).
  [[nodiscard]] virtual bool is_linear() const { return false; }

  /// The plant's own events (hard stops, …); none by default.
  [[nodiscard]] virtual std::vector<EventInfo> events() const { return {}; }
  [[nodiscard]] virtual double event_value(std::size_t i, VectorConstRef x, const PlantInputSource& u);
  /// May change x (a reset map) and the mode; `u` gives the input at x as changed so far.
  virtual EventResponse event_action(std::size_t i, VectorRef x, const PlantInputSource& u);
  /// Puts the plant into the mode an integration from x0 starts in.
  virtual void reset_modes(VectorConstRef /*x0*/) {}

  /// Signals a run reports (none by default). A loop puts its own signals after the first
  /// n_leading_signals() of them.
  [[nodiscard]] virtual std::vector<SignalInfo> signals() const { return {}; }
  [[nodiscard]] virtual std::size_t n_leading_signals() const { return signals().size(); }
  /// Writes signals().size() values at (x, u). Allocation-free.
  virtual void evaluate_signals(VectorConstRef x, VectorConstRef u, VectorRef out);

  /// A fixed-size evaluation of the closed loop `spec` around this plant in its current mode
  /// (core/static_loop.hpp), or null (the default) when the plant has none for that loop.
  /// make_closed_loop asks only for loops without input limits and exogenous inputs, and the
  /// kernel must give the loop's derivatives as the general loop computes them.
  [[nodiscard]] virtual std::unique_ptr<LoopKernel> static_loop(const LoopSpec& spec) const;
};

/// Owns a plant and copies it by clone(), so that a system holding one can keep the compiler's
/// copy constructor (every other member copied as it is).
class PlantHandle {
 public:
  explicit PlantHandle(std::unique_ptr<Plant> plant) : plant_(std::move(plant)) {}
  PlantHandle(const PlantHandle& other) : plant_(other.plant_->clone()) {}
  PlantHandle& operator=(const PlantHandle& other) {
    if (this != &other) plant_ = other.plant_->clone();
    return *this;
  }
  PlantHandle(PlantHandle&&) noexcept = default;
  PlantHandle& operator=(PlantHandle&&) noexcept = default;
  ~PlantHandle() = default;
  Plant* operator->() const { return plant_.get(); }
  Plant& operator*() const { return *plant_; }

 private:
  std::unique_ptr<Plant> plant_;
};

/// A stateless plant from a ControlSystem (exact Jacobians when it has them; no events, no
/// signals). `linear` marks a linear one (to_control_system of a StateSpace).
[[nodiscard]] std::unique_ptr<Plant> make_plant(ControlSystem system, bool linear = false);

/// How the signals of a plant are computed from its absolute state, input and output: a model
/// provides one so that a linearisation of it reports the same signals.
class SignalMap {
 public:
  virtual ~SignalMap() = default;
  [[nodiscard]] virtual std::vector<SignalInfo> signals() const = 0;
  [[nodiscard]] virtual std::size_t n_leading_signals() const = 0;
  /// Writes the signals at absolute (x, u, y). Allocation-free.
  virtual void evaluate(VectorConstRef x, VectorConstRef u, VectorConstRef y, VectorRef out) const = 0;
};

/// The linearisation x̃' = A x̃ + B ũ, ỹ = C x̃ + D ũ of a plant about (x0, u0, y0), in deviation
/// variables, reporting the signals of `map` at the absolute values x0 + x̃, u0 + ũ, y0 + ỹ.
[[nodiscard]] std::unique_ptr<Plant> make_linearized_plant(const StateSpace& system, Vector x0, Vector u0, Vector y0,
                                                           std::shared_ptr<const SignalMap> map);

}  // namespace aero
