// The Integrator around an odeint adapter: every Boost.Odeint back end is this template over its
// adapter (the stepping code, see odeint_driver.hpp for what an adapter provides) plus one
// registration (backend.hpp) that names it and states its capabilities.
//
// Private to solvers/odeint/ (compiled as C++17 too, by rosenbrock4.cpp).
#pragma once

#include "backend.hpp"
#include "odeint_driver.hpp"
#include "odeint_system.hpp"

#include <type_traits>
#include <utility>

namespace aero::solvers::odeint_detail {

/// Whether the adapter counts linear-solver set-ups (`long linear_setups() const`).
template <class Adapter, class = void>
struct CountsLinearSetups : std::false_type {};
template <class Adapter>
struct CountsLinearSetups<Adapter, std::void_t<decltype(std::declval<const Adapter&>().linear_setups())>>
    : std::true_type {};

/// One run of adapter `Adapter`, constructed as Adapter(OdeintSystem&, const IntegratorOptions&)
/// and driven by the shared step loop.
template <class Adapter>
IntegratorResult run_adapter(const OdeProblem& problem, double t0, VectorConstRef x0, const IntegratorOptions& options) {
  OdeintSystem sys(problem, options);
  Adapter adapter(sys, options);
  Driver<Adapter> driver(adapter, sys, options);
  IntegratorResult result = driver.run(t0, x0);
  if constexpr (CountsLinearSetups<Adapter>::value) result.stats.linear_setups = adapter.linear_setups();
  return result;
}

/// Back end `Adapter` (run_adapter for every run).
template <class Adapter>
class OdeintIntegrator final : public detail::Backend {
 public:
  explicit OdeintIntegrator(const detail::BackendInfo& info) : Backend(info) {}

 private:
  IntegratorResult do_integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                const IntegratorOptions& options) const override {
    return run_adapter<Adapter>(problem, t0, x0, options);
  }
};

}  // namespace aero::solvers::odeint_detail
