#include "aero/core/ode_system.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace aero {

Eigen::Index signal_index(const std::vector<SignalInfo>& signals, const std::string& stem) {
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (signals[i].stem == stem) return static_cast<Eigen::Index>(i);
  }
  throw std::invalid_argument(fmt::format("no signal '{}'", stem));
}

void OdeSystem::jacobian(double, VectorConstRef, MatrixRef) {
  throw std::logic_error("OdeSystem::jacobian called on a system without a Jacobian");
}

double OdeSystem::event_value(std::size_t i, double, VectorConstRef) {
  throw std::logic_error(fmt::format("OdeSystem::event_value: the system has no event #{}", i));
}

EventResponse OdeSystem::event_action(std::size_t, double, VectorRef) { return EventResponse::kContinue; }

void OdeSystem::evaluate_signals(double, VectorConstRef, VectorRef out) {
  if (out.size() != 0) throw std::logic_error("OdeSystem::evaluate_signals: the system reports no signals");
}

OdeProblem::OdeProblem() = default;
OdeProblem::~OdeProblem() = default;
OdeProblem::OdeProblem(OdeProblem&& other) noexcept = default;
OdeProblem& OdeProblem::operator=(OdeProblem&& other) noexcept = default;

OdeProblem::OdeProblem(const OdeProblem& other)
    : n_states(other.n_states),
      rhs(other.rhs),
      jacobian(other.jacobian),
      state_names(other.state_names),
      events(other.events),
      event_time_tolerance_s(other.event_time_tolerance_s),
      initialize(other.initialize),
      linear(other.linear),
      sampled(other.sampled) {
  if (other.system_) {
    system_ = other.system_->clone();
    bind_to_system();
  }
}

OdeProblem& OdeProblem::operator=(const OdeProblem& other) {
  if (this != &other) {
    OdeProblem copy(other);
    *this = std::move(copy);
  }
  return *this;
}

void OdeProblem::bind_to_system() {
  OdeSystem* s = system_.get();
  n_states = s->n_states();
  rhs = s->direct_rhs();
  if (!rhs) rhs = [s](double t, VectorConstRef x, VectorRef xdot) { s->rhs(t, x, xdot); };
  jacobian = nullptr;
  if (s->has_jacobian()) {
    jacobian = s->direct_jacobian();
    if (!jacobian) jacobian = [s](double t, VectorConstRef x, MatrixRef J) { s->jacobian(t, x, J); };
  }
  const std::vector<EventInfo> infos = s->events();
  events.clear();
  for (std::size_t i = 0; i < infos.size(); ++i) {
    Event e;
    e.name = infos[i].name;
    e.direction = infos[i].direction;
    e.g = [s, i](double t, VectorConstRef x) { return s->event_value(i, t, x); };
    if (infos[i].has_action) e.action = [s, i](double t, VectorRef x) { return s->event_action(i, t, x); };
    events.push_back(std::move(e));
  }
  initialize = [s](double t0, VectorConstRef x0) { s->initialize(t0, x0); };
  sampled = {};
  if (s->sample_period_s() > 0.0) {
    sampled = {s->sample_period_s(), [s](double t, VectorRef x) { s->sample_update(t, x); }};
  }
}

OdeProblem make_problem(std::unique_ptr<OdeSystem> system) {
  if (!system) throw std::invalid_argument("make_problem: no system given");
  OdeProblem problem;
  problem.state_names = system->state_names();
  problem.linear = system->linear_structure();
  problem.system_ = std::move(system);
  problem.bind_to_system();
  return problem;
}

}  // namespace aero
