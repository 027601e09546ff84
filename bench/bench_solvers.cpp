// BM_ClosedLoop/<solver>/seed: the seed closed loop (default configuration: the double-notch
// design on the nonlinear seed plant; 10 N traction demand step, 3 s, outputs every 1 ms) on every
// registered back end at rtol = atol = 1e-8. exact-lti, which solves only linear problems, runs the
// same loop around the linearised plant (labelled so in the output). A back end whose capability
// record excludes the problem (no events where the loop has them) is not registered. The fixed-step back end steps by the work-precision
// study's mapping of 1e-8 (study.hpp), so its accuracy is comparable.
//
// BM_ClosedLoop/<solver>/high-fidelity: configs/high-fidelity.toml (stall aero, dc motor with its
// 1 kHz current loop — stiff: the electrical pole is ~660x the flap mode —, deflecting tyre, bump,
// braking, hard stops and torque limit as events) over the same 3 s, 1 ms outputs and tolerances,
// on every back end that takes its events.
//
// BM_ClosedLoopScaling/<solver>/t_end:<T>s and /output:<dt>ms: the seed loop on cvode-bdf and
// odeint-dopri5 over 3, 30 and 300 s at 1 ms outputs, and over 3 s at 0.1, 1 and 10 ms outputs:
// the cost must grow linearly with the simulated time and with the number of outputs
// (bench/compare_scipy.py fits the exponents).
//
// Counters: steps, rhs (f calls) and jac (Jacobian evaluations) of one run.
#include "aero/app/config.hpp"
#include "aero/app/scenario.hpp"
#include "aero/app/study.hpp"
#include "aero/solvers/registry.hpp"

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>

#include <memory>
#include <string>
#include <vector>

namespace {

using aero::app::ScenarioProblem;

constexpr double kTolerance = 1e-8;

struct Case {
  ScenarioProblem scenario;
  aero::IntegratorOptions options;
  std::unique_ptr<aero::Integrator> integrator;
};

/// The benchmark's loop: the default configuration (the seed plant in its default loop) or
/// configs/high-fidelity.toml, over `t_end_s` with outputs every `output_step_s`.
aero::app::Config closed_loop_config(bool high_fidelity, double t_end_s = 3.0, double output_step_s = 1e-3) {
  aero::app::Config config;
  if (high_fidelity) config = aero::app::load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml", {});
  config.scenario.demand_step_N = 10.0;
  config.scenario.t_end_s = t_end_s;
  config.scenario.output_step_s = output_step_s;
  config.solver.rtol = kTolerance;
  config.solver.atol = kTolerance;
  return config;
}

void run_case(benchmark::State& state, const std::shared_ptr<const Case>& c) {
  if (c->scenario.plant == "linear") state.SetLabel("linearised plant");
  aero::IntegratorStats stats;
  for (auto _ : state) {
    const aero::IntegratorResult r =
        c->integrator->integrate(c->scenario.problem, c->scenario.t0, c->scenario.x0, c->options);
    if (!r.ok()) {
      state.SkipWithError(r.brief_report().c_str());
      break;
    }
    stats = r.stats;
    benchmark::DoNotOptimize(r.x.back().data());
  }
  state.counters["steps"] = static_cast<double>(stats.steps);
  state.counters["rhs"] = static_cast<double>(stats.rhs_evals);
  state.counters["jac"] = static_cast<double>(stats.jacobian_evals);
}

/// A case for back end `entry` on the first of `problems` it accepts (the nonlinear loop first; the
/// linear one only for a back end that refuses the nonlinear loop); null when it accepts none.
std::shared_ptr<Case> make_case(const aero::IntegratorEntry& entry, const aero::app::Config& config,
                                const std::vector<ScenarioProblem>& problems) {
  const aero::IntegratorCapabilities& capabilities = entry.capabilities;
  for (const ScenarioProblem& sp : problems) {
    if (!aero::unsupported_reason(entry.name, capabilities, sp.problem).empty()) continue;
    auto c = std::make_shared<Case>();
    c->scenario = sp;
    c->options = aero::app::integrator_options(config.solver, sp.output_times, sp.problem.state_names);
    if (!capabilities.adaptive && !capabilities.exact_for_lti) {
      c->options.fixed_step = aero::app::fixed_step_for_tolerance(
          kTolerance, aero::app::spectral_radius(sp.problem, sp.t0, sp.x0));
    }
    c->integrator = entry.make();
    return c;
  }
  return nullptr;
}

void register_cases(const std::string& suffix, const aero::app::Config& config,
                    const std::vector<std::string>& solvers = {}) {
  const aero::app::ScenarioSetup setup = aero::app::make_setup(config);
  const auto problems = aero::app::build_scenario(config, setup, aero::app::PlantSelection::kBoth);
  for (const auto& entry : aero::solvers::registered_integrators()) {
    if (!solvers.empty() && std::find(solvers.begin(), solvers.end(), entry.name) == solvers.end()) continue;
    const std::shared_ptr<const Case> c = make_case(entry, config, problems);
    if (!c) continue;
    const std::string name = (solvers.empty() ? "BM_ClosedLoop/" : "BM_ClosedLoopScaling/") + entry.name + "/" + suffix;
    benchmark::RegisterBenchmark(name.c_str(), [c](benchmark::State& state) { run_case(state, c); })
        ->Unit(benchmark::kMillisecond);
  }
}

[[maybe_unused]] const bool registered = [] {
  register_cases("seed", closed_loop_config(false));
  register_cases("high-fidelity", closed_loop_config(true));
  const std::vector<std::string> scaling_solvers = {"cvode-bdf", "odeint-dopri5"};
  for (const double t_end_s : {3.0, 30.0, 300.0}) {
    register_cases(fmt::format("t_end:{}s", t_end_s), closed_loop_config(false, t_end_s), scaling_solvers);
  }
  for (const double step_ms : {0.1, 1.0, 10.0}) {
    register_cases(fmt::format("output:{}ms", step_ms), closed_loop_config(false, 3.0, step_ms * 1e-3), scaling_solvers);
  }
  return true;
}();

}  // namespace
