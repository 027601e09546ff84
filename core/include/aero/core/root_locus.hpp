// Root locus of a SISO loop L(s) = num(s)/den(s): the closed-loop poles, roots of the characteristic
// polynomial P(s; K) = den(s) + K·num(s) of 1 + K·L(s) = 0, as the gain K varies (MATLAB rlocus,
// python-control root_locus), and the exact gain intervals on which every one of them lies in the
// open left half plane.
//
// The stable set can change only where a root crosses the imaginary axis, P(jω; K) = 0, or passes
// through infinity (deg P drops). For ω > 0 that needs K = −den(jω)/num(jω) to be real, i.e.
// Im(num(jω)·conj den(jω)) = 0: the phase-crossover frequencies of L (frequency_response.hpp),
// found as polished polynomial roots; ω = 0 gives K = −den(0)/num(0); a degree drop gives
// K = −lead(den)/lead(num). Between consecutive boundaries the number of right-half-plane roots is
// constant, so one test gain per interval (is_hurwitz on P) decides it exactly.
#pragma once

#include "aero/core/lti.hpp"

#include <limits>
#include <vector>

namespace aero {

/// A gain at which a closed-loop pole is on the imaginary axis (at ±jω), or at infinity.
struct AxisCrossing {
  double gain{0.0};            ///< K [units of 1/L].
  double omega_rad_per_s{0.0};  ///< ω ≥ 0; +Inf for the degree drop (a root through infinity).
};
/// Every real K with such a crossing, ascending in K. Throws std::invalid_argument for an improper
/// or bad L.
[[nodiscard]] std::vector<AxisCrossing> imaginary_axis_crossings(const TransferFunction& loop);

/// An open interval (low, high) of K; high = +Inf when unbounded, low may be −Inf.
struct GainInterval {
  double low{0.0};
  double high{std::numeric_limits<double>::infinity()};
};
/// The open intervals of K within (k_low, k_high) on which den + K·num is Hurwitz (closed loop
/// asymptotically stable), ascending. Throws std::invalid_argument for a bad L or an empty range
/// (k_low ≥ k_high or NaN), naming the values.
[[nodiscard]] std::vector<GainInterval> stable_gain_intervals(
    const TransferFunction& loop, double k_low = 0.0, double k_high = std::numeric_limits<double>::infinity());

/// The closed-loop poles at gain K: roots of den + K·num.
[[nodiscard]] ComplexVector closed_loop_poles(const TransferFunction& loop, double gain);

/// The gain that makes |K·L(jω)| = 1 at the geometric mean of the nonzero pole and zero
/// magnitudes (ω = 1 if there are none): the natural unit of K for stepping and default ranges.
[[nodiscard]] double characteristic_gain(const TransferFunction& loop);

/// The locus on [k_low, k_high] (finite, k_low < k_high), sampled in u = asinh(K/K_c) (K_c =
/// characteristic_gain), so K = 0 and decades of K are both resolved. Steps adapt: a step is
/// halved until no pole moves by more than 3 % of max(|pole|, 1e-3·scale), scale the largest
/// open-loop pole or zero; it grows by 1.5 after an easy step. Each new set of poles is matched to
/// the previous one by greedy nearest pairing, so branch b is continuous in K.
struct RootLocus {
  std::vector<double> gain;                ///< Ascending.
  std::vector<ComplexVector> poles;        ///< poles[k][b]: branch b at gain[k].
  ComplexVector open_loop_poles;           ///< Roots of den.
  ComplexVector open_loop_zeros;           ///< Roots of num.
};
[[nodiscard]] RootLocus root_locus(const TransferFunction& loop, double k_low, double k_high, int max_points = 4000);

}  // namespace aero
