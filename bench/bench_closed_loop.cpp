// One evaluation of the closed loop's right-hand side and Jacobian, as an integrator calls them
// through the type-erased OdeProblem (plant + double-notch controller, off the trim point):
//   BM_ClosedLoopRhs/seed            the default loop (seed plant); target ≤ 3× BM_SeedRhs (issue 11)
//   BM_ClosedLoopRhs/high-fidelity   configs/high-fidelity.toml (stall aero, dc motor, deflecting
//                                    tyre, bump road, braking: 7 plant states + 4 controller states)
//   BM_ClosedLoopJacobian/…          the exact Jacobian of the same loops
#include "aero/app/config.hpp"
#include "aero/app/scenario.hpp"

#include <benchmark/benchmark.h>

#include <string>

namespace {

using namespace aero;

app::Config loop_config(bool high_fidelity) {
  if (!high_fidelity) return app::Config{};
  return app::load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml", {});
}

/// The nonlinear loop of the configuration and a state off its trim point.
struct LoopPoint {
  app::ScenarioProblem scenario;
  Vector z;
};

LoopPoint loop_point(bool high_fidelity) {
  const app::Config config = loop_config(high_fidelity);
  const app::ScenarioSetup setup = app::make_setup(config);
  LoopPoint point{app::build_scenario(config, setup, app::PlantSelection::kNonlinear).front(), {}};
  point.z = point.scenario.x0;
  point.z[0] += 1e-3;  // flap 1 mrad off trim
  point.z[point.z.size() - 1] += 1e-2;  // and the controller's last state off rest
  return point;
}

void BM_ClosedLoopRhs(benchmark::State& state, bool high_fidelity) {
  const LoopPoint point = loop_point(high_fidelity);
  const OdeProblem& problem = point.scenario.problem;
  Vector zdot(problem.n_states);
  double t = 0.5;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t);
    problem.rhs(t, point.z, zdot);
    benchmark::DoNotOptimize(zdot.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK_CAPTURE(BM_ClosedLoopRhs, seed, false);
BENCHMARK_CAPTURE(BM_ClosedLoopRhs, high-fidelity, true);

void BM_ClosedLoopJacobian(benchmark::State& state, bool high_fidelity) {
  const LoopPoint point = loop_point(high_fidelity);
  const OdeProblem& problem = point.scenario.problem;
  Matrix J = Matrix::Zero(problem.n_states, problem.n_states);
  double t = 0.5;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t);
    problem.jacobian(t, point.z, J);
    benchmark::DoNotOptimize(J.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK_CAPTURE(BM_ClosedLoopJacobian, seed, false);
BENCHMARK_CAPTURE(BM_ClosedLoopJacobian, high-fidelity, true);

}  // namespace
