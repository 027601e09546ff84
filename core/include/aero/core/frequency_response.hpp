// Frequency response and classical stability margins of a SISO loop L(s) = num(s)/den(s) under
// unity negative feedback (MATLAB's bode, nyquist, allmargin and margin; python-control's
// frequency_response, stability_margins, margin).
//
// Crossover frequencies are roots, not grid readings. With N(ω) = num(jω), D(ω) = den(jω):
//   phase crossover  Im L(jω) = 0     ⟺  q(ω) = Im(N·conj D) = 0,
//   gain crossover   |L(jω)| = 1      ⟺  h(ω) = |N|² − |D|²  = 0,
// both real polynomials in ω. Their real non-negative roots (companion matrix, frequency scaled
// by a power of two) are polished by Newton's method on q and h evaluated from num and den
// directly, so the frequencies are exact to a few ulps of the response, not of the expanded
// polynomial.
#pragma once

#include "aero/core/lti.hpp"

#include <optional>
#include <string>
#include <vector>

namespace aero {

/// Proper, finite, nonzero denominator: else std::invalid_argument naming `what` and the problem.
void require_proper_loop(const TransferFunction& g, const std::string& what);

/// `points` frequencies log-spaced from w_min to w_max [rad/s] (0 < w_min < w_max, points ≥ 2).
[[nodiscard]] std::vector<double> log_frequency_grid(double w_min_rad_per_s, double w_max_rad_per_s, int points);

/// MATLAB-like automatic grid: whole decades from one below the smallest nonzero |pole| or |zero|
/// to one above the largest (0.1 … 10 rad/s if there are none), `points_per_decade` log-spaced, plus
/// ±4 half-bandwidths around each lightly damped pole and zero (ζ < 0.1) so resonances are resolved.
[[nodiscard]] std::vector<double> frequency_grid(const TransferFunction& g, int points_per_decade = 100);

struct FrequencyResponse {
  std::vector<double> omega_rad_per_s;
  std::vector<Complex> value;         ///< G(jω).
  std::vector<double> magnitude_dB;   ///< 20·log10|G(jω)|.
  /// Unwrapped phase [deg]: arg of the leading-coefficient ratio plus the continuous angle of every
  /// zero minus that of every pole (continuous in ω except where ω passes exactly through a pole or
  /// zero on the imaginary axis), snapped to the principal arg of G(jω) modulo 360°.
  std::vector<double> phase_deg;
};
/// G(jω) on the given frequencies [rad/s]. Throws std::invalid_argument for an improper or bad G.
[[nodiscard]] FrequencyResponse frequency_response(const TransferFunction& g, const std::vector<double>& omega);

/// Frequencies ω ≥ 0 [rad/s] where G(jω) is real and finite (python-control's
/// phase_crossover_frequencies), ascending; ω = 0 is included when G(0) is finite.
[[nodiscard]] std::vector<double> real_axis_crossings(const TransferFunction& g);
/// Frequencies ω > 0 [rad/s] where |G(jω)| = 1, ascending.
[[nodiscard]] std::vector<double> unit_gain_crossings(const TransferFunction& g);

/// MATLAB's allmargin(L) for a continuous-time SISO loop; members spelled as MATLAB's fields (like
/// StepInfo), each list ascending in frequency:
///   GainMargin[i] = 1/|L(jω)| at each ω ≥ 0 where L(jω) is real and negative (phase −180° mod
///     360°), as a ratio; ω = 0 counts when L(0) < 0, and GainMargin = 0 at ω = 0 when L has a
///     pole of even order 2, 6, … (or 4, 8, … with a negative gain) at s = 0 so that its phase there is
///     −180° (MATLAB: tf([10 1],[1 10 0 0]) gives Gm = 0 at ω = 0). A gain margin < 1 means the loop
///     goes unstable when the gain is reduced by that factor.
///   PhaseMargin[i] = 180° + ∠L(jω_c) wrapped to [−180°, 180°) at each ω_c > 0 with |L(jω_c)| = 1
///     (python-control's convention).
///   DelayMargin[i] = the smallest delay τ ≥ 0 [s] with e^{−jω_c τ}·L(jω_c) = −1, i.e. PM/ω_c for
///     PM ≥ 0 and (PM + 360°)/ω_c for PM < 0 (angles in rad); DMFrequency = PMFrequency.
///   Stable = every root of den + num has a negative real part (closed loop L/(1 + L)).
/// No crossing of a kind gives an empty list, as MATLAB. Throws std::invalid_argument for an
/// improper L, a zero denominator or non-finite coefficients.
struct AllMargins {
  std::vector<double> GainMargin;
  std::vector<double> GMFrequency;   ///< [rad/s]
  std::vector<double> PhaseMargin;   ///< [deg]
  std::vector<double> PMFrequency;   ///< [rad/s]
  std::vector<double> DelayMargin;   ///< [s]
  std::vector<double> DMFrequency;   ///< [rad/s]
  bool Stable{false};
};
[[nodiscard]] AllMargins allmargin(const TransferFunction& loop);

/// The single worst margins, as MATLAB's margin picks them: the gain margin closest to 1 in
/// |log GM| (closest to 0 dB), the phase margin smallest in |PM|, the smallest delay margin.
/// A kind without crossings gives margin +Inf and frequency NaN (MATLAB's Gm = Inf, Wcg = NaN).
struct LoopMargins {
  double gain_margin{0.0};              ///< GM as a ratio [-] (Inf: no phase crossover).
  double gm_frequency_rad_per_s{0.0};   ///< Wcg [rad/s] (NaN: none).
  double phase_margin_deg{0.0};         ///< PM [deg] (Inf: no gain crossover).
  double pm_frequency_rad_per_s{0.0};   ///< Wcp [rad/s] (NaN: none).
  double delay_margin_s{0.0};           ///< DM [s] (Inf: no gain crossover).
  double dm_frequency_rad_per_s{0.0};   ///< [rad/s] (NaN: none).
  bool stable{false};                   ///< Closed loop L/(1 + L) asymptotically stable.
  std::string error;                    ///< Empty, or why no margins exist (loop_margins only).
};
[[nodiscard]] LoopMargins worst_margins(const AllMargins& all);

/// margins of a loop for callers that must not stop on a bad point (the linearization study):
/// worst_margins(allmargin(L)); never throws. An unstable or marginal loop still gets its margins
/// (with stable = false), as MATLAB gives them. Input allmargin refuses (improper, zero or
/// non-finite) gives every number NaN, stable = false and the reason in `error`.
[[nodiscard]] LoopMargins loop_margins(const TransferFunction& loop) noexcept;

/// Roots of p strictly in the left half plane: max Re < −64·ε·max|root| (a root within rounding of
/// the imaginary axis counts as unstable). The zero polynomial and a constant are "stable" only if
/// they have no roots and are nonzero.
[[nodiscard]] bool is_hurwitz(const Polynomial& p);

/// Nyquist encirclements of −1 by L(jω), clockwise positive, from the winding of
/// 1 + L = (den + num)/den along the imaginary axis indented to the right around poles of L on it:
/// N = Z − P with Z the closed-loop poles and P the open-loop poles in the open right half plane.
struct NyquistCount {
  std::optional<int> encirclements;  ///< Empty when the curve passes through −1 (closed-loop pole on the axis).
  int open_loop_rhp_poles{0};        ///< P (poles on the axis are indented, so not counted).
  int closed_loop_rhp_poles{0};      ///< Z from the roots of den + num.
};
[[nodiscard]] NyquistCount nyquist_count(const TransferFunction& loop);

}  // namespace aero
