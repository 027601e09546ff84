// Throughput of study linearization: BM_Study/linearization/seed/<points>/jobs:<N> runs the
// points of a 1-D log sweep of the closed-loop demand (1 … 100 N, the Done-when sweep) on
// the seed's default scenario (double-notch loop, 3 s, 1 ms outputs, cvode-bdf at rtol 1e-8) with
// N threads, every point trimmed, linearised and simulated on both plants. Reports points/s
// (wall time: the threads share the work). The envelope's bisection is not included.
#include "aero/app/config.hpp"
#include "aero/app/linearization_study.hpp"

#include <benchmark/benchmark.h>

#include <string>

using namespace aero;

namespace {

void BM_StudyLinearization(benchmark::State& state, int points, int jobs) {
  const app::Config base = app::load_config(std::nullopt, {});
  app::StudySpec spec;
  spec.axes.push_back(app::parse_sweep("scenario.demand_step_N=1:100:" + std::to_string(points) + ":log"));
  const std::vector<std::size_t> grid = app::study_points(base, spec);
  for (auto _ : state) {
    const std::vector<app::StudyPoint> result = app::run_points(base, spec, grid, {}, jobs);
    benchmark::DoNotOptimize(result.back().max_abs_error_N);
  }
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsIterationInvariantRate);
}

const bool registered = [] {
  for (const int jobs : {1, 2}) {
    benchmark::RegisterBenchmark(("BM_Study/linearization/seed/12/jobs:" + std::to_string(jobs)).c_str(),
                                 BM_StudyLinearization, 12, jobs)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  return true;
}();

}  // namespace
