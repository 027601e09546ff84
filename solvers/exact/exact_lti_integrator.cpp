#include "aero/solvers/exact_lti.hpp"

#include "aero/core/lti_response.hpp"
#include "backend.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <vector>

namespace aero::solvers {
namespace {

/// Φ and Γ for one interval length Δ.
struct Propagator {
  double delta{0.0};
  ZohDiscretization zoh;
};

/// Φ and Γ of one (A, B, Δ), remembered across runs on this thread (recent_propagators).
struct RecentPropagator {
  Matrix A;
  Matrix B;
  Propagator propagator;
};

/// zoh_discretize(A, B, Δ) for exactly these A, B and Δ: the last few computed on this thread, or
/// computed now. A sampled problem is integrated as one run per sample interval (integrate_sampled),
/// each of which would otherwise compute the same exponential again (300 000 of them for 300 s
/// sampled at 1 kHz). The match is exact, so the result is bit for bit the one computed afresh.
/// Continuous problems (one run each) do not use it: each of their runs computes what it needs, and
/// so allocates the same whatever ran before on the thread (test_allocations).
ZohDiscretization recent_propagator(const LinearStructure& lin, double delta) {
  constexpr std::size_t kCapacity = 8;  // a sample grid's intervals take a few rounded values
  thread_local std::vector<RecentPropagator> recent;
  thread_local std::size_t next_slot = 0;
  for (const RecentPropagator& r : recent) {
    if (r.propagator.delta == delta && r.A.rows() == lin.A.rows() && r.A.cols() == lin.A.cols() &&
        r.B.cols() == lin.B.cols() && r.A == lin.A && r.B == lin.B) {
      return r.propagator.zoh;
    }
  }
  RecentPropagator computed{lin.A, lin.B, {delta, zoh_discretize(lin.A, lin.B, delta)}};
  if (recent.size() < kCapacity) {
    recent.push_back(computed);
  } else {
    recent[next_slot] = computed;
    next_slot = (next_slot + 1) % kCapacity;
  }
  return computed.propagator.zoh;
}

/// The run's pair for Δ = t_out − t, computed (or, for a sampled problem, taken from the thread's
/// recent ones) and counted as a linear set-up on first use in the run. Intervals that differ only
/// by the rounding of the output times (4ε·|t|) share one pair.
const ZohDiscretization& propagator(std::vector<Propagator>& cache, const OdeProblem& problem, double t,
                                    double t_out, IntegratorStats& stats) {
  const LinearStructure& lin = *problem.linear;
  const double delta = t_out - t;
  const double same = 4.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(t), std::abs(t_out));
  for (const Propagator& c : cache) {
    if (std::abs(c.delta - delta) <= same) return c.zoh;
  }
  const bool sampled = problem.sampled.period_s > 0.0;
  cache.push_back(Propagator{delta, sampled ? recent_propagator(lin, delta) : zoh_discretize(lin.A, lin.B, delta)});
  ++stats.linear_setups;
  return cache.back().zoh;
}

class ExactLtiIntegrator final : public detail::Backend {
 public:
  explicit ExactLtiIntegrator(const detail::BackendInfo& info) : Backend(info) {}

 private:
  IntegratorResult do_integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                const IntegratorOptions& options) const override;
};

IntegratorResult ExactLtiIntegrator::do_integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                                  const IntegratorOptions& options) const {
  const LinearStructure& lin = *problem.linear;  // integrate() refused a problem without one
  const Eigen::Index n = problem.n_states;
  if (lin.A.rows() != n || lin.A.cols() != n) {
    throw std::invalid_argument(fmt::format("exact-lti: the problem's A is {}×{}; it has {} states", lin.A.rows(),
                                            lin.A.cols(), n));
  }
  if (lin.B.rows() != n) {
    throw std::invalid_argument(fmt::format("exact-lti: the problem's B has {} rows; it has {} states", lin.B.rows(), n));
  }
  const Eigen::Index m = lin.B.cols();
  if (m > 0 && !lin.input) throw std::invalid_argument("exact-lti: the problem's linear structure has no input function");
  if (!lin.A.allFinite() || !lin.B.allFinite()) {
    throw std::invalid_argument("exact-lti: the problem's A or B has a non-finite entry");
  }

  IntegratorResult result;
  reserve_outputs(result, options, n);
  std::vector<Propagator> cache;
  Vector x = x0;
  Vector u = Vector::Zero(m);
  Vector next(n);
  double t = t0;
  for (const double t_out : options.output_times) {
    if (t_out == t0) {  // only the first output may equal t0 (validated)
      record_output(result, options, t_out, x);
      continue;
    }
    if (interrupt_requested() != 0) throw Interrupted(t);  // SIGINT/SIGTERM, polled once per output interval
    const ZohDiscretization& zoh = propagator(cache, problem, t, t_out, result.stats);
    if (m > 0) {
      lin.input(t, u);  // zero-order hold: the input at the left end of the interval
      if (!u.allFinite()) {
        throw std::invalid_argument(fmt::format("exact-lti: the input is not finite at t = {:.17g} s", t));
      }
    }
    next.noalias() = zoh.Phi * x;
    if (m > 0) next.noalias() += zoh.Gamma * u;
    x = next;
    ++result.stats.steps;
    result.stats.last_step_s = t_out - t;
    t = t_out;
    record_output(result, options, t_out, x);
  }
  return result;
}

}  // namespace

std::vector<IntegratorEntry> exact_lti_backends() {
  // Stiff: exact for any stiffness and any interval. Neither adaptive nor of any order: it has no
  // discretisation error. Refuses nonlinear problems and events.
  return {detail::register_backend<ExactLtiIntegrator>(
      {"exact-lti",
       {.stiff = true, .exact_for_lti = true, .solves_nonlinear = false},
       "matrix exponential (Eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
           "." + std::to_string(EIGEN_MINOR_VERSION) +
           "): exact zero-order-hold propagation of linear time-invariant problems between output times; no events"})};
}

}  // namespace aero::solvers
