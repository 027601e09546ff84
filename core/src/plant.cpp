#include "aero/core/plant.hpp"

#include "aero/core/static_loop.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace aero {

void Plant::jacobian(VectorConstRef, VectorConstRef, MatrixRef, MatrixRef) {
  throw std::logic_error("Plant::jacobian called on a plant without exact Jacobians");
}

void Plant::output_jacobian(VectorConstRef, VectorConstRef, MatrixRef, MatrixRef) {
  throw std::logic_error("Plant::output_jacobian called on a plant without exact Jacobians");
}

double Plant::event_value(std::size_t i, VectorConstRef, const PlantInputSource&) {
  throw std::logic_error(fmt::format("Plant::event_value: the plant has no event #{}", i));
}

EventResponse Plant::event_action(std::size_t, VectorRef, const PlantInputSource&) { return EventResponse::kContinue; }

void Plant::evaluate_signals(VectorConstRef, VectorConstRef, VectorRef out) {
  if (out.size() != 0) throw std::logic_error("Plant::evaluate_signals: the plant reports no signals");
}

std::unique_ptr<LoopKernel> Plant::static_loop(const LoopSpec&) const { return nullptr; }

namespace {

/// A ControlSystem as a Plant: no modes, no events, no signals.
class ControlSystemPlant final : public Plant {
 public:
  ControlSystemPlant(ControlSystem system, bool linear) : system_(std::move(system)), linear_(linear) {}
  [[nodiscard]] std::unique_ptr<Plant> clone() const override { return std::make_unique<ControlSystemPlant>(*this); }
  [[nodiscard]] int n_states() const override { return system_.n_states; }
  [[nodiscard]] int n_inputs() const override { return system_.n_inputs; }
  [[nodiscard]] int n_outputs() const override { return system_.n_outputs; }
  [[nodiscard]] std::vector<std::string> state_names() const override { return system_.state_names; }
  void f(VectorConstRef x, VectorConstRef u, VectorRef xdot) override { system_.f(x, u, xdot); }
  void g(VectorConstRef x, VectorConstRef u, VectorRef y) override { system_.g(x, u, y); }
  [[nodiscard]] bool has_jacobians() const override {
    return static_cast<bool>(system_.jacobian) && static_cast<bool>(system_.output_jacobian);
  }
  void jacobian(VectorConstRef x, VectorConstRef u, MatrixRef fx, MatrixRef fu) override {
    system_.jacobian(x, u, fx, fu);
  }
  void output_jacobian(VectorConstRef x, VectorConstRef u, MatrixRef gx, MatrixRef gu) override {
    system_.output_jacobian(x, u, gx, gu);
  }
  [[nodiscard]] bool is_linear() const override { return linear_; }

 private:
  ControlSystem system_;
  bool linear_;
};

/// x̃' = A x̃ + B ũ, ỹ = C x̃ + D ũ, with the signals of a model at the absolute values.
class LinearizedPlant final : public Plant {
 public:
  LinearizedPlant(const StateSpace& system, Vector x0, Vector u0, Vector y0, std::shared_ptr<const SignalMap> map)
      : ss_(system), x0_(std::move(x0)), u0_(std::move(u0)), y0_(std::move(y0)), map_(std::move(map)) {
    ss_.check_dimensions();
    if (x0_.size() != ss_.n_states() || u0_.size() != ss_.n_inputs() || y0_.size() != ss_.n_outputs()) {
      throw std::invalid_argument("linearized plant: the operating point does not match the state space");
    }
    x_abs_ = x0_;
    u_abs_ = u0_;
    y_ = Vector::Zero(ss_.n_outputs());
  }
  [[nodiscard]] std::unique_ptr<Plant> clone() const override { return std::make_unique<LinearizedPlant>(*this); }
  [[nodiscard]] int n_states() const override { return ss_.n_states(); }
  [[nodiscard]] int n_inputs() const override { return ss_.n_inputs(); }
  [[nodiscard]] int n_outputs() const override { return ss_.n_outputs(); }
  [[nodiscard]] std::vector<std::string> state_names() const override { return ss_.state_names; }
  void f(VectorConstRef x, VectorConstRef u, VectorRef xdot) override {
    xdot.noalias() = ss_.A * x;
    xdot.noalias() += ss_.B * u;
  }
  void g(VectorConstRef x, VectorConstRef u, VectorRef y) override {
    y.noalias() = ss_.C * x;
    y.noalias() += ss_.D * u;
  }
  [[nodiscard]] bool has_jacobians() const override { return true; }
  void jacobian(VectorConstRef, VectorConstRef, MatrixRef fx, MatrixRef fu) override {
    fx = ss_.A;
    fu = ss_.B;
  }
  void output_jacobian(VectorConstRef, VectorConstRef, MatrixRef gx, MatrixRef gu) override {
    gx = ss_.C;
    gu = ss_.D;
  }
  [[nodiscard]] bool is_linear() const override { return true; }
  [[nodiscard]] std::vector<SignalInfo> signals() const override { return map_ ? map_->signals() : std::vector<SignalInfo>{}; }
  [[nodiscard]] std::size_t n_leading_signals() const override { return map_ ? map_->n_leading_signals() : 0; }
  void evaluate_signals(VectorConstRef x, VectorConstRef u, VectorRef out) override {
    if (!map_) return Plant::evaluate_signals(x, u, out);
    g(x, u, y_);
    y_ = y0_ + y_;
    x_abs_ = x0_ + x;
    u_abs_ = u0_ + u;
    map_->evaluate(x_abs_, u_abs_, y_, out);
  }

 private:
  StateSpace ss_;
  Vector x0_, u0_, y0_;
  std::shared_ptr<const SignalMap> map_;  ///< Immutable, so copies may share it.
  Vector x_abs_, u_abs_, y_;              ///< Work buffers.
};

}  // namespace

std::unique_ptr<Plant> make_plant(ControlSystem system, bool linear) {
  if (system.n_states <= 0 || !system.f || !system.g) {
    throw std::invalid_argument("make_plant: the system needs states, f and g");
  }
  return std::make_unique<ControlSystemPlant>(std::move(system), linear);
}

std::unique_ptr<Plant> make_linearized_plant(const StateSpace& system, Vector x0, Vector u0, Vector y0,
                                             std::shared_ptr<const SignalMap> map) {
  return std::make_unique<LinearizedPlant>(system, std::move(x0), std::move(u0), std::move(y0), std::move(map));
}

}  // namespace aero
