#include "aero/core/root_locus.hpp"
#include "source_helpers.hpp"

#include "aero/core/frequency_response.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {

namespace {


Polynomial characteristic(const TransferFunction& loop, double gain) {
  Polynomial kn = loop.num;
  for (double& c : kn) c *= gain;
  return poly_add(loop.den, kn);
}

/// Open-loop poles within 1e-10 relative of the imaginary axis: at K = 0 they are closed-loop poles.
bool has_axis_pole(const TransferFunction& loop) {
  const ComplexVector poles = loop.poles();
  return std::any_of(poles.begin(), poles.end(), [](const Complex& p) {
    return std::abs(p.real()) <= 1e-10 * std::abs(p) || p == Complex{0.0, 0.0};
  });
}

/// A gain strictly inside (lo, hi) (either may be infinite): the geometric mean across decades.
double test_gain(double lo, double hi, double scale) {
  if (std::isinf(lo) && std::isinf(hi)) return 0.0;
  if (std::isinf(hi)) return lo > 0.0 ? 2.0 * lo : (lo < 0.0 ? 0.5 * lo : scale);
  if (std::isinf(lo)) return hi < 0.0 ? 2.0 * hi : (hi > 0.0 ? 0.5 * hi : -scale);
  if (lo > 0.0 && hi > 4.0 * lo) return std::sqrt(lo * hi);
  if (hi < 0.0 && lo < 4.0 * hi) return -std::sqrt(lo * hi);
  return 0.5 * (lo + hi);
}

/// `next` reordered so that next[b] is the root nearest to previous[b] (greedy over all pairs).
ComplexVector match(const ComplexVector& previous, const ComplexVector& next) {
  const std::size_t n = std::min(previous.size(), next.size());
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < previous.size(); ++i) {
    for (std::size_t j = 0; j < next.size(); ++j) pairs.emplace_back(std::abs(previous[i] - next[j]), i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  ComplexVector out(previous.size(), Complex{kInf, 0.0});
  std::vector<bool> used_i(previous.size()), used_j(next.size());
  std::size_t assigned = 0;
  for (const auto& [d, i, j] : pairs) {
    if (assigned == n) break;
    if (used_i[i] || used_j[j]) continue;
    out[i] = next[j];
    used_i[i] = used_j[j] = true;
    ++assigned;
  }
  return out;
}

/// Largest move of a pole relative to its allowed step (3 % of max(|pole|, floor)).
double relative_move(const ComplexVector& a, const ComplexVector& b, double floor) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(b[i].real())) return kInf;
    worst = std::max(worst, std::abs(b[i] - a[i]) / (0.03 * std::max(std::abs(a[i]), floor)));
  }
  return worst;
}

}  // namespace

ComplexVector closed_loop_poles(const TransferFunction& loop, double gain) {
  return roots(characteristic(loop, gain));
}

double characteristic_gain(const TransferFunction& loop) {
  require_proper_loop(loop, "characteristic_gain");
  double sum_log = 0.0;
  int count = 0;
  for (const ComplexVector& rs : {loop.zeros(), loop.poles()}) {
    for (const Complex& r : rs) {
      if (std::abs(r) > 0.0) {
        sum_log += std::log(std::abs(r));
        ++count;
      }
    }
  }
  const Complex s{0.0, count == 0 ? 1.0 : std::exp(sum_log / count)};
  const double k = std::abs(polyval(loop.den, s)) / std::abs(polyval(loop.num, s));
  return std::isfinite(k) && k > 0.0 ? k : 1.0;
}

std::vector<AxisCrossing> imaginary_axis_crossings(const TransferFunction& loop) {
  require_proper_loop(loop, "root locus");
  if (strip_leading_zeros(loop.num).empty()) throw std::invalid_argument("root locus: the numerator is zero (K has no effect)");
  std::vector<AxisCrossing> out;
  for (const double w : real_axis_crossings(loop)) {
    if (w == 0.0) continue;
    const Complex s{0.0, w};
    const Complex n = polyval(loop.num, s), d = polyval(loop.den, s);
    if (std::norm(n) == 0.0) continue;
    out.push_back({-std::real(d * std::conj(n)) / std::norm(n), w});
  }
  const double n0 = loop.num.back(), d0 = loop.den.back();
  if (n0 != 0.0) out.push_back({-d0 / n0, 0.0});
  if (has_axis_pole(loop)) out.push_back({0.0, 0.0});
  const Polynomial n = strip_leading_zeros(loop.num), d = strip_leading_zeros(loop.den);
  if (n.size() == d.size()) out.push_back({-d.front() / n.front(), kInf});
  std::sort(out.begin(), out.end(), [](const AxisCrossing& a, const AxisCrossing& b) {
    return a.gain != b.gain ? a.gain < b.gain : a.omega_rad_per_s < b.omega_rad_per_s;
  });
  return out;
}

std::vector<GainInterval> stable_gain_intervals(const TransferFunction& loop, double k_low, double k_high) {
  if (!(k_low < k_high)) {
    throw std::invalid_argument(fmt::format("gain range {}:{} is empty (need low < high)", k_low, k_high));
  }
  std::vector<double> cuts{k_low};
  for (const AxisCrossing& c : imaginary_axis_crossings(loop)) {
    if (c.gain > k_low && c.gain < k_high && c.gain != cuts.back()) cuts.push_back(c.gain);
  }
  cuts.push_back(k_high);
  const double scale = characteristic_gain(loop);
  std::vector<GainInterval> out;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    if (is_hurwitz(characteristic(loop, test_gain(cuts[i], cuts[i + 1], scale)))) out.push_back({cuts[i], cuts[i + 1]});
  }
  return out;
}

RootLocus root_locus(const TransferFunction& loop, double k_low, double k_high, int max_points) {
  if (!(std::isfinite(k_low) && std::isfinite(k_high) && k_low < k_high)) {
    throw std::invalid_argument(fmt::format("root locus: gain range {}:{} must be finite and non-empty", k_low, k_high));
  }
  RootLocus locus;
  locus.open_loop_poles = loop.poles();
  locus.open_loop_zeros = loop.zeros();
  const double k_ref = characteristic_gain(loop);
  double scale = 0.0;
  for (const ComplexVector* rs : {&locus.open_loop_poles, &locus.open_loop_zeros}) {
    for (const Complex& r : *rs) scale = std::max(scale, std::abs(r));
  }
  const double floor = 1e-3 * std::max(scale, 1e-12);
  const double u_end = std::asinh(k_high / k_ref);
  double u = std::asinh(k_low / k_ref);
  const double du_min = (u_end - u) * 1e-9;
  double du = (u_end - u) / 200.0;
  locus.gain.push_back(k_low);
  locus.poles.push_back(closed_loop_poles(loop, k_low));
  while (u < u_end && static_cast<int>(locus.gain.size()) < max_points) {
    const double u_next = std::min(u + du, u_end);
    const double k = u_next == u_end ? k_high : k_ref * std::sinh(u_next);
    const ComplexVector next = match(locus.poles.back(), closed_loop_poles(loop, k));
    const double move = relative_move(locus.poles.back(), next, floor);
    if (move > 1.0 && du > du_min) {
      du *= 0.5;
      continue;
    }
    locus.gain.push_back(k);
    locus.poles.push_back(next);
    u = u_next;
    if (move < 0.25) du *= 1.5;
  }
  return locus;
}

}  // namespace aero
