// `exact-lti`: exact zero-order-hold propagation of a linear time-invariant problem
//   x' = A x + B u(t),   u(t) = u(t_k) on [t_k, t_{k+1})  (t_k the output times),
// for problems that carry their LinearStructure (OdeProblem::linear; make_lti_problem and the
// linear closed loops set it). Over an interval Δ = t_{k+1} − t_k
//   x_{k+1} = Φ x_k + Γ u(t_k),   Φ = e^{AΔ},   Γ = ∫₀^Δ e^{As} ds · B,
// both read off one matrix exponential, exp([[A, B], [0, 0]]·Δ) = [[Φ, Γ], [0, I]] (Van Loan),
// computed by core's zoh_discretize (lti_response.hpp: Eigen's scaling-and-squaring Padé
// approximant, to rounding accuracy), the discretisation `lti stepinfo` uses too. Φ and Γ are
// computed once per distinct Δ: intervals that differ only by the rounding of the output times
// themselves (|Δ − Δ'| ≤ 4ε·|t|, as for a grid t_k = k·h) share one pair, an error of order
// ε·|t|·|x'| — the precision to which the output times are known at all. For a sampled problem each
// thread remembers the last few pairs it computed, keyed by the exact A, B and Δ, so the runs into
// which the problem is cut (one per sample interval) do not compute the same exponential again.
//
// Exact (to rounding) for the piecewise-constant inputs the scenarios use, for any stiffness and
// any interval; it takes no steps inside an interval, evaluates neither f nor J, and therefore
// neither needs nor honours tolerances, max_step or max_steps. Its capabilities (solves_nonlinear
// = false, events = false) make integrate() refuse a problem without a LinearStructure or with
// events (std::invalid_argument).
//
// Statistics: steps = output intervals propagated; linear_setups = distinct Δ of the run, each one
// matrix exponential (computed, or found among the thread's recent ones).
#pragma once

#include "aero/core/integrator.hpp"

#include <vector>

namespace aero::solvers {

/// The registry entry of `exact-lti` (name, capabilities, factory).
[[nodiscard]] std::vector<IntegratorEntry> exact_lti_backends();

}  // namespace aero::solvers
