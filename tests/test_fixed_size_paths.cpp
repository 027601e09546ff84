// The fixed-size paths of the back ends (issue 11) against the exact solution and against their
// general-size twins: CVODE's compiled dense LU (solvers/cvode/compiled_dense_solver.hpp, sizes
// 1…12) and its fixed-length vector kernels (serial_kernels.hpp, lengths 1…12), and dopri5 on
// std::array states (sizes 8 and 11, explicit_steppers.cpp).
//
// The problem: m identical damped rotations x' = A x, A = [[−σ, ω], [−ω, −σ]] per 2×2 block
// (σ = 0.5 /s, ω = 10 rad/s), x(0) = (1, 0) per block, exactly
//   x₁(t) = e^(−σt) cos ωt,  x₂(t) = −e^(−σt) sin ωt.
// With identical blocks the error norms of CVODE (WRMS) and odeint (max) are those of one block,
// so runs with different block counts take the same steps.
#include "aero/solvers/registry.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <utility>

using namespace aero;

namespace {

constexpr double kRotationSigma = 0.5;
constexpr double kRotationOmega = 10.0;

OdeProblem rotations(int blocks) {
  OdeProblem p;
  p.n_states = 2 * blocks;
  p.rhs = [](double, VectorConstRef x, VectorRef xdot) {
    for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) {
      xdot[i] = -kRotationSigma * x[i] + kRotationOmega * x[i + 1];
      xdot[i + 1] = -kRotationOmega * x[i] - kRotationSigma * x[i + 1];
    }
  };
  p.jacobian = [](double, VectorConstRef x, MatrixRef J) {
    for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) {
      J(i, i) = -kRotationSigma;
      J(i, i + 1) = kRotationOmega;
      J(i + 1, i) = -kRotationOmega;
      J(i + 1, i + 1) = -kRotationSigma;
    }
  };
  return p;
}

Vector start(int blocks) {
  Vector x = Vector::Zero(2 * blocks);
  for (int b = 0; b < blocks; ++b) x[2 * b] = 1.0;
  return x;
}

IntegratorResult run(const char* solver, int blocks) {
  IntegratorOptions options;
  options.rtol = 1e-9;
  options.atol = 1e-12;
  for (int k = 0; k <= 20; ++k) options.output_times.push_back(0.1 * k);
  return solvers::make_integrator(solver)->integrate(rotations(blocks), 0.0, start(blocks), options);
}

/// Largest deviation of any block from the exact solution, over the outputs.
double worst_error(const IntegratorResult& r) {
  double worst = 0.0;
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    const double decay = std::exp(-kRotationSigma * r.t[k]);
    for (Eigen::Index i = 0; i + 1 < r.x[k].size(); i += 2) {
      worst = std::max(worst, std::abs(r.x[k][i] - decay * std::cos(kRotationOmega * r.t[k])));
      worst = std::max(worst, std::abs(r.x[k][i + 1] + decay * std::sin(kRotationOmega * r.t[k])));
    }
  }
  return worst;
}

/// Runs `solver` on `fixed` and on `general` blocks; both must succeed, lie within the global error
/// rtol 1e-9 allows on an amplitude ≤ 1 over 20 oscillation periods (≲ 1e-6), and take the same
/// steps (identical blocks).
std::pair<IntegratorResult, IntegratorResult> both(const char* solver, int fixed, int general) {
  std::pair<IntegratorResult, IntegratorResult> r{run(solver, fixed), run(solver, general)};
  REQUIRE(r.first.ok());
  REQUIRE(r.second.ok());
  CHECK(worst_error(r.first) < 2e-6);
  CHECK(worst_error(r.second) < 2e-6);
  CHECK(r.first.stats.steps == r.second.stats.steps);
  return r;
}

}  // namespace

TEST_CASE("CVODE's fixed-size LU and vector kernels and the general ones both give the exact rotation", "[fixed-size][cvode]") {
  // 4 blocks: 8 states, the compiled solver and the fixed-length vector kernels; 7 blocks: 14
  // states, beyond both, SUNDIALS' dense LU and the run-time-length kernels.
  const auto [compiled, general] = both("cvode-bdf", 4, 7);
  // The two LU implementations round differently: the Newton iterates agree to far below the
  // error test.
  double diff = 0.0;
  for (std::size_t k = 0; k < compiled.x.size(); ++k) {
    diff = std::max(diff, (compiled.x[k] - general.x[k].head(8)).cwiseAbs().maxCoeff());
  }
  CHECK(diff < 1e-9);
}

TEST_CASE("dopri5 on a fixed-size state is dopri5 on a vector, bit for bit", "[fixed-size][odeint]") {
  // 4 blocks: 8 states, std::array; 3 blocks: 6 states, std::vector.
  const auto [fixed, dynamic] = both("odeint-dopri5", 4, 3);
  for (std::size_t k = 0; k < fixed.x.size(); ++k) {
    INFO("t = " << fixed.t[k]);
    CHECK((fixed.x[k].head(6).array() == dynamic.x[k].array()).all());
  }
}
