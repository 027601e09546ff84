// No heap allocation in the hot path (issue 8; OdeProblem promises it): the global operator new
// of this executable counts every allocation, and the suite asserts that
//   - the right-hand side, the Jacobian and the event functions of every scenario problem (seed
//     and high-fidelity, nonlinear and linear, open and closed loop) allocate nothing, and
//   - an integration step allocates nothing on any back end: integrating the same problem over
//     a longer interval with the same outputs takes many more steps but not one more allocation.
#include "aero/app/scenario.hpp"
#include "aero/core/static_loop.hpp"

#include "aero/solvers/registry.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>
#include <tuple>
#include <vector>

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
// The nothrow forms too (Catch2 uses them): memory they return is released by the plain delete
// below, so they must come from the same malloc (ASan reports any new/free mismatch).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace {

using namespace aero;
using namespace aero::app;

/// Allocations made while `f` runs.
template <class F>
long allocations_in(F&& f) {
  const long before = g_allocations.load();
  f();
  return g_allocations.load() - before;
}

Config high_fidelity(const std::vector<std::string>& extra = {}) {
  return load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml", extra);
}

struct Case {
  std::string label;
  Config config;
};

std::vector<Case> cases() {
  Config open_loop;
  open_loop.controller.type = ControllerType::kNone;
  Config stops;  // the seed loop on the general evaluation (the plant's events rule out the kernel)
  stops.actuator.hard_stops = true;
  return {{"seed closed loop", Config{}},
          {"seed closed loop with hard stops", stops},
          {"seed open loop", open_loop},
          {"high-fidelity closed loop", high_fidelity()},
          {"high-fidelity open loop", high_fidelity({"controller.type=\"none\""})},
          // braking from 0.2 s, so the evaluations at 0.5 s are inside it, with the speed feed-forward
          {"high-fidelity closed loop braking with the speed feed-forward",
           high_fidelity({"controller.speed_feedforward_filter_s=0.003", "vehicle.braking_start_s=0.2"})}};
}

}  // namespace

TEST_CASE("right-hand sides, Jacobians and event functions do not allocate", "[allocation]") {
  for (const Case& c : cases()) {
    const ScenarioSetup setup = make_setup(c.config);
    for (ScenarioProblem sp : build_scenario(c.config, setup, PlantSelection::kBoth)) {
      INFO(c.label << ", " << sp.plant << " plant");
      const OdeProblem& problem = sp.problem;
      // The default seed loop is evaluated by the fixed-size kernel (core/static_loop.hpp).
      if (c.label == "seed closed loop" && sp.plant == "nonlinear") CHECK(uses_static_loop(problem));
      Vector x = sp.x0;
      x[0] += 1e-3;  // off the trim point, so every branch of the loop is taken
      Vector xdot(problem.n_states);
      Matrix J = Matrix::Zero(problem.n_states, problem.n_states);
      problem.rhs(0.5, x, xdot);  // warm-up: any lazy set-up happens here
      REQUIRE(problem.has_jacobian());
      problem.jacobian(0.5, x, J);
      CHECK(allocations_in([&] {
              for (int k = 0; k < 100; ++k) problem.rhs(0.5 + 1e-3 * k, x, xdot);
            }) == 0);
      CHECK(allocations_in([&] {
              for (int k = 0; k < 10; ++k) problem.jacobian(0.5 + 1e-3 * k, x, J);
            }) == 0);
      for (const Event& e : problem.events) {
        INFO("event " << e.name);
        CHECK(allocations_in([&] { (void)e.g(0.5, x); }) == 0);
      }
    }
  }
}

TEST_CASE("an integration step allocates nothing, on every back end", "[allocation]") {
  // The seed loop and the high-fidelity loop at 10 N on a flat road at constant speed: limits and
  // stops are armed (their event functions run every step) but never reached, so the run is in
  // steady stepping after the first step.
  Config seed;
  Config hf = high_fidelity({"road.profile=\"flat\"", "vehicle.speed_profile=\"constant\""});
  for (const auto& [label, config, t_short, t_long] :
       {std::tuple{"seed", seed, 0.2, 0.6}, std::tuple{"high-fidelity", hf, 0.02, 0.06}}) {
    const ScenarioSetup setup = make_setup(config);
    for (const ScenarioProblem& sp : build_scenario(config, setup, PlantSelection::kBoth)) {
      for (const IntegratorEntry& entry : solvers::registered_integrators()) {
        if (!unsupported_reason(entry.name, entry.capabilities, sp.problem).empty()) continue;
        INFO(label << ", " << sp.plant << " plant, " << entry.name);
        const auto integrator = entry.make();
        IntegratorOptions options = integrator_options(config.solver, {t_short}, sp.problem.state_names);
        options.fixed_step = 1e-4;
        options.max_steps = 10'000'000;
        const auto run = [&](double t_end, long& steps) {
          options.output_times = {t_end};
          return allocations_in([&] {
            const IntegratorResult r = integrator->integrate(sp.problem, sp.t0, sp.x0, options);
            REQUIRE(r.ok());
            steps = r.stats.steps;
          });
        };
        long steps_warm = 0, steps_short = 0, steps_long = 0;
        (void)run(t_short, steps_warm);  // warm-up
        const long short_run = run(t_short, steps_short);
        const long long_run = run(t_long, steps_long);
        // An exact back end takes one step per output interval whatever its length.
        if (!entry.capabilities.exact_for_lti) CHECK(steps_long > steps_short);
        CHECK(long_run == short_run);
      }
    }
  }
}

TEST_CASE("an output sample allocates nothing, on every back end", "[allocation]") {
  // The same runs on a grid of 10 and of 100 output times over the same interval: the outputs are
  // stored in one block reserved before the run (IntegratorResult::x, a Trajectory), so ten times
  // the samples cost not one more allocation. The observer sees every sample as it is recorded.
  Config seed;
  Config hf = high_fidelity({"road.profile=\"flat\"", "vehicle.speed_profile=\"constant\""});
  for (const auto& [label, config, t_end] : {std::tuple{"seed", seed, 0.2}, std::tuple{"high-fidelity", hf, 0.02}}) {
    const ScenarioSetup setup = make_setup(config);
    for (const ScenarioProblem& sp : build_scenario(config, setup, PlantSelection::kBoth)) {
      for (const IntegratorEntry& entry : solvers::registered_integrators()) {
        if (!unsupported_reason(entry.name, entry.capabilities, sp.problem).empty()) continue;
        INFO(label << ", " << sp.plant << " plant, " << entry.name);
        const auto integrator = entry.make();
        IntegratorOptions options = integrator_options(config.solver, {t_end}, sp.problem.state_names);
        options.fixed_step = 1e-4;
        options.max_steps = 10'000'000;
        long observed = 0;
        options.output_observer = [&observed](double, VectorConstRef) { ++observed; };
        const auto run = [&](std::size_t samples) {
          options.output_times = output_grid(t_end, t_end / static_cast<double>(samples - 1));
          REQUIRE(options.output_times.size() == samples);
          return allocations_in([&] {
            const IntegratorResult r = integrator->integrate(sp.problem, sp.t0, sp.x0, options);
            REQUIRE(r.ok());
            REQUIRE(r.x.size() == samples);
          });
        };
        (void)run(10);  // warm-up
        observed = 0;
        const long coarse = run(10);
        const long fine = run(100);
        CHECK(observed == 110);
        CHECK(fine == coarse);
      }
    }
  }
}
