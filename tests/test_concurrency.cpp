// Problems own their state (issue 8): a copied scenario problem shares no mutable state with the
// original, so the seed and high-fidelity loops integrated on four threads at once give results
// bit-identical to a serial run. Before problems owned their state, the loop's work buffers and
// the flap's contact mode lived in shared_ptrs that every copy shared: concurrent runs then
// overwrote each other's plant input between evaluation and use.
#include "aero/app/scenario.hpp"

#include "aero/solvers/registry.hpp"

#include <catch2/catch.hpp>

#include <string>
#include <thread>
#include <vector>

namespace {

using namespace aero;
using namespace aero::app;

struct Case {
  std::string label;
  Config config;
};

std::vector<Case> cases() {
  Config seed;  // the report's double-notch loop at 10 N
  seed.scenario.t_end_s = 1.0;
  Config hf = load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml", {"scenario.demand_step_N=300"});
  hf.scenario.t_end_s = 0.6;  // through the bump at 0.5 s, with stop contacts and torque saturation
  return {{"seed", seed}, {"high-fidelity 300 N", hf}};
}

/// States and signals of one integration of `sp` (a private copy of it).
struct Outcome {
  Trajectory x;
  std::vector<Vector> signals;
  long steps{0};
};

Outcome run_copy(const ScenarioProblem& shared, const Config& config) {
  const ScenarioProblem sp = shared;  // each thread works on its own copy
  const auto integrator = solvers::make_integrator(config.solver.name);
  const IntegratorOptions options = integrator_options(config.solver, sp.output_times, sp.problem.state_names);
  const IntegratorResult r = integrator->integrate(sp.problem, sp.t0, sp.x0, options).require_success();
  Outcome out;
  out.x = r.x;
  out.steps = r.stats.steps;
  Vector values(static_cast<Eigen::Index>(sp.signals.size()));
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    sp.evaluate_signals(r.t[k], r.x[k], values);
    out.signals.push_back(values);
  }
  return out;
}

}  // namespace

TEST_CASE("a copied problem owns its own system", "[concurrency]") {
  const Config config;
  const ScenarioSetup setup = make_setup(config);
  const std::vector<ScenarioProblem> problems = build_scenario(config, setup, PlantSelection::kBoth);
  for (const ScenarioProblem& sp : problems) {
    const ScenarioProblem copy = sp;
    REQUIRE(sp.problem.system() != nullptr);
    CHECK(copy.problem.system() != sp.problem.system());
    // The copy evaluates exactly what the original does.
    Vector a(static_cast<Eigen::Index>(sp.signals.size())), b(a.size());
    sp.evaluate_signals(0.1, sp.x0, a);
    copy.evaluate_signals(0.1, copy.x0, b);
    CHECK(a == b);
  }
}

TEST_CASE("seed and high-fidelity loops on four threads are bit-identical to a serial run", "[concurrency]") {
  constexpr int kThreads = 4;
  for (const Case& c : cases()) {
    INFO(c.label);
    const ScenarioSetup setup = make_setup(c.config);
    const std::vector<ScenarioProblem> problems = build_scenario(c.config, setup, PlantSelection::kBoth);
    for (const ScenarioProblem& sp : problems) {
      INFO(sp.plant << " plant");
      const Outcome serial = run_copy(sp, c.config);
      REQUIRE(serial.steps > 0);
      std::vector<Outcome> parallel(kThreads);
      std::vector<std::thread> threads;
      // Every thread copies the same problem object and integrates its copy at the same time.
      for (int i = 0; i < kThreads; ++i) {
        threads.emplace_back([&, i] { parallel[static_cast<std::size_t>(i)] = run_copy(sp, c.config); });
      }
      for (std::thread& t : threads) t.join();
      for (const Outcome& p : parallel) {
        CHECK(p.steps == serial.steps);
        REQUIRE(p.x.size() == serial.x.size());
        bool identical = true;
        for (std::size_t k = 0; k < p.x.size(); ++k) {
          identical = identical && p.x[k] == serial.x[k] && p.signals[k] == serial.signals[k];
        }
        CHECK(identical);
      }
    }
  }
}
