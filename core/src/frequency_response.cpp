#include "aero/core/frequency_response.hpp"
#include "source_helpers.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace aero {

namespace {

constexpr double kPi = std::numbers::pi;

Polynomial scaled(Polynomial p, double factor) {
  for (double& c : p) c *= factor;
  return p;
}

Polynomial derivative(const Polynomial& p) {
  Polynomial d;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i + 1 < n; ++i) d.push_back(p[i] * static_cast<double>(n - 1 - i));
  return d.empty() ? Polynomial{0.0} : d;
}

/// p(σ·s): coefficient of s^k times σ^k.
Polynomial argument_scaled(const Polynomial& p, double sigma) {
  Polynomial out = p;
  double f = 1.0;
  for (std::size_t i = out.size(); i-- > 0;) {
    out[i] *= f;
    f *= sigma;
  }
  return out;
}

/// p(jω) = re(ω) + j·im(ω) as two real polynomials in ω (highest power first).
struct JwParts {
  Polynomial re;
  Polynomial im;
};
JwParts jw_parts(const Polynomial& p) {
  JwParts out{Polynomial(p.size(), 0.0), Polynomial(p.size(), 0.0)};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t power = p.size() - 1 - i;
    // j^power cycles 1, j, −1, −j.
    const double sign = (power % 4 < 2) ? 1.0 : -1.0;
    (power % 2 == 0 ? out.re : out.im)[i] = sign * p[i];
  }
  return out;
}

/// A power of two near the geometric mean of the nonzero root magnitudes of num and den, so the
/// crossing polynomials in x = ω/σ have roots of order one.
double frequency_scale(const TransferFunction& g) {
  double sum_log = 0.0;
  int count = 0;
  for (const ComplexVector& rs : {roots(g.num), roots(g.den)}) {
    for (const Complex& r : rs) {
      if (std::abs(r) > 0.0) {
        sum_log += std::log2(std::abs(r));
        ++count;
      }
    }
  }
  return count == 0 ? 1.0 : std::exp2(std::round(sum_log / count));
}

/// Real roots x ≥ 0 of p (companion eigenvalues within 1e-5 relative of the real axis).
std::vector<double> nonnegative_real_roots(const Polynomial& p) {
  std::vector<double> out;
  for (const Complex& r : roots(p)) {
    if (std::abs(r.imag()) <= 1e-5 * std::abs(r) && r.real() >= -1e-12) out.push_back(std::max(0.0, r.real()));
  }
  return out;
}

/// f and f' at ω, and the size of the terms f is a difference of (for a relative residual test).
struct Residual {
  double value;
  double slope;
  double scale;
};
using ResidualFunction = std::function<Residual(double)>;

/// Newton on f from ω0; the iterate with the smallest |f|. nullopt unless |f| ≤ 1e-8·scale there
/// (a root of the expanded polynomial that the exact response does not confirm).
std::optional<double> polish(double omega0, const ResidualFunction& f) {
  double omega = omega0;
  Residual r = f(omega);
  double best = omega;
  double best_abs = std::abs(r.value);
  for (int it = 0; it < 40 && r.slope != 0.0 && std::isfinite(r.slope); ++it) {
    const double step = r.value / r.slope;
    omega -= step;
    if (!(omega >= 0.0)) break;
    r = f(omega);
    if (std::abs(r.value) < best_abs) {
      best_abs = std::abs(r.value);
      best = omega;
    }
    if (std::abs(step) <= 4.0 * kEps * std::abs(omega)) break;
  }
  const Residual at = f(best);
  if (!(std::abs(at.value) <= 1e-8 * at.scale)) return std::nullopt;
  return best;
}

/// Sorted, with values equal to 1e-9 relative merged.
std::vector<double> unique_sorted(std::vector<double> w) {
  std::sort(w.begin(), w.end());
  std::vector<double> out;
  for (const double x : w) {
    if (out.empty() || std::abs(x - out.back()) > 1e-9 * std::max(std::abs(x), 1e-300)) out.push_back(x);
  }
  return out;
}

/// Polished non-negative real roots ω of the crossing polynomial `poly_in_x` (in x = ω/σ).
std::vector<double> crossings(const Polynomial& poly_in_x, double sigma, const ResidualFunction& f) {
  std::vector<double> w;
  for (const double x : nonnegative_real_roots(poly_in_x)) {
    if (const std::optional<double> omega = polish(x * sigma, f)) w.push_back(*omega);
  }
  return unique_sorted(w);
}

double lowest_nonzero(const Polynomial& p, int& order) {
  order = 0;
  for (std::size_t i = p.size(); i-- > 0;) {
    if (p[i] != 0.0) return p[i];
    ++order;
  }
  return 0.0;
}

double wrap_phase_margin(double phase_deg) {
  // 180 + phase wrapped to [−180, 180).
  double pm = std::fmod(phase_deg + 180.0, 360.0);
  if (pm < -180.0) pm += 360.0;
  if (pm >= 180.0) pm -= 360.0;
  return pm;
}

/// Continuous angle of (jω − r): no jump in ω unless r lies on the imaginary axis. A real part
/// within 1e-12 relative of zero is taken as zero (round-off of an undamped pole), so such a root
/// turns the phase by 180° as the limit of a lightly damped one does. Right-half-plane roots with
/// Im r > 0 are shifted by −2π so that a conjugate pair contributes 0 at ω = 0, as a stable pair does.
double continuous_angle(double omega, const Complex& r) {
  const double a = std::abs(r.real()) <= 1e-12 * std::abs(r) ? 0.0 : r.real();
  const double y = omega - r.imag();
  if (a > 0.0) return kPi - std::atan2(y, a) - (r.imag() > 0.0 ? 2.0 * kPi : 0.0);  // jω − r = −(a − jy)
  return std::atan2(y, -a);
}

}  // namespace

void require_proper_loop(const TransferFunction& g, const std::string& what) {
  for (const auto* p : {&g.num, &g.den}) {
    for (std::size_t i = 0; i < p->size(); ++i) {
      if (!std::isfinite((*p)[i])) {
        throw std::invalid_argument(fmt::format("{}: {} coefficient {} is not finite ({})", what,
                                                p == &g.num ? "numerator" : "denominator", i, (*p)[i]));
      }
    }
  }
  const Polynomial d = strip_leading_zeros(g.den);
  if (d.empty()) throw std::invalid_argument(fmt::format("{}: the denominator is zero", what));
  const Polynomial n = strip_leading_zeros(g.num);
  if (n.size() > d.size()) {
    throw std::invalid_argument(fmt::format("{}: the transfer function is improper (numerator degree {} > denominator "
                                            "degree {})",
                                            what, n.size() - 1, d.size() - 1));
  }
}

std::vector<double> log_frequency_grid(double w_min, double w_max, int points) {
  if (!(std::isfinite(w_min) && std::isfinite(w_max) && w_min > 0.0 && w_max > w_min)) {
    throw std::invalid_argument(
        fmt::format("frequency grid: need 0 < w_min < w_max, finite (got w_min = {}, w_max = {}) [rad/s]", w_min, w_max));
  }
  if (points < 2) throw std::invalid_argument(fmt::format("frequency grid: need at least 2 points (got {})", points));
  std::vector<double> w(static_cast<std::size_t>(points));
  const double a = std::log10(w_min);
  const double b = std::log10(w_max);
  for (int i = 0; i < points; ++i) w[static_cast<std::size_t>(i)] = std::pow(10.0, a + (b - a) * i / (points - 1));
  w.front() = w_min;
  w.back() = w_max;
  return w;
}

std::vector<double> frequency_grid(const TransferFunction& g, int points_per_decade) {
  require_proper_loop(g, "frequency_grid");
  std::vector<Complex> all = roots(g.num);
  const ComplexVector p = roots(g.den);
  all.insert(all.end(), p.begin(), p.end());
  double lo = kInf, hi = 0.0;
  for (const Complex& r : all) {
    if (std::abs(r) > 0.0) {
      lo = std::min(lo, std::abs(r));
      hi = std::max(hi, std::abs(r));
    }
  }
  if (hi == 0.0) lo = hi = 1.0;
  const double d_lo = std::floor(std::log10(lo)) - 1.0;
  const double d_hi = std::ceil(std::log10(hi)) + 1.0;
  const int decades = static_cast<int>(d_hi - d_lo);
  std::vector<double> w = log_frequency_grid(std::pow(10.0, d_lo), std::pow(10.0, d_hi), decades * points_per_decade + 1);
  for (const Mode& m : damp(all)) {
    const double zeta = std::abs(m.damping_ratio);
    if (zeta >= 0.1 || m.natural_frequency_rad_per_s == 0.0) continue;
    // Around a resonance |G| varies over ζ·ωn: resolve ±4 ζωn with 81 points (at least 1e-6·ωn apart).
    const double half_width = std::max(zeta, 1e-6) * m.natural_frequency_rad_per_s;
    for (int k = -40; k <= 40; ++k) w.push_back(std::abs(m.pole.imag()) + 0.1 * k * half_width);
  }
  const double w_lo = std::pow(10.0, d_lo), w_hi = std::pow(10.0, d_hi);
  w.erase(std::remove_if(w.begin(), w.end(), [&](double x) { return !(x >= w_lo && x <= w_hi); }), w.end());
  return unique_sorted(w);
}

FrequencyResponse frequency_response(const TransferFunction& g, const std::vector<double>& omega) {
  require_proper_loop(g, "frequency_response");
  const TransferFunction n = g.normalized();
  const ComplexVector z = roots(n.num);
  const ComplexVector p = roots(n.den);
  const double gain = strip_leading_zeros(n.num).empty() ? 0.0 : strip_leading_zeros(n.num).front();
  FrequencyResponse r;
  r.omega_rad_per_s = omega;
  for (const double w : omega) {
    const Complex value = n.evaluate(Complex{0.0, w});
    double phase = gain < 0.0 ? kPi : 0.0;
    for (const Complex& zi : z) phase += continuous_angle(w, zi);
    for (const Complex& pi : p) phase -= continuous_angle(w, pi);
    // The angle sum is continuous; the direct evaluation is exact modulo 2π: take the branch of
    // the exact value nearest the continuous sum.
    const double principal = std::arg(value);
    phase = principal + 2.0 * kPi * std::round((phase - principal) / (2.0 * kPi));
    r.value.push_back(value);
    r.magnitude_dB.push_back(20.0 * std::log10(std::abs(value)));
    r.phase_deg.push_back(phase * 180.0 / kPi);
  }
  return r;
}

std::vector<double> real_axis_crossings(const TransferFunction& g) {
  require_proper_loop(g, "real_axis_crossings");
  const double sigma = frequency_scale(g);
  const JwParts n = jw_parts(argument_scaled(g.num, sigma));
  const JwParts d = jw_parts(argument_scaled(g.den, sigma));
  // q(x) = Im(N·conj D) = n_im·d_re − n_re·d_im
  const Polynomial q = poly_add(poly_multiply(n.im, d.re), scaled(poly_multiply(n.re, d.im), -1.0));
  const Polynomial dn = derivative(g.num);
  const Polynomial dd = derivative(g.den);
  const ResidualFunction f = [&](double w) {
    const Complex s{0.0, w};
    const Complex nv = polyval(g.num, s), dv = polyval(g.den, s);
    const Complex nd = Complex{0.0, 1.0} * polyval(dn, s), ddv = Complex{0.0, 1.0} * polyval(dd, s);
    return Residual{std::imag(nv * std::conj(dv)), std::imag(nd * std::conj(dv) + nv * std::conj(ddv)),
                    std::abs(nv) * std::abs(dv)};
  };
  std::vector<double> w = strip_leading_zeros(q).empty() ? std::vector<double>{} : crossings(q, sigma, f);
  // ω = 0 is always a root of the odd polynomial q (kept only where G(0) is finite); a polished root
  // below 1e-6·σ is that root's round-off image.
  w.erase(std::remove_if(w.begin(), w.end(),
                         [&](double x) { return x <= 1e-6 * sigma || polyval(g.den, Complex{0.0, x}) == 0.0; }),
          w.end());
  if (g.den.back() != 0.0) w.insert(w.begin(), 0.0);
  return unique_sorted(w);
}

std::vector<double> unit_gain_crossings(const TransferFunction& g) {
  require_proper_loop(g, "unit_gain_crossings");
  const double sigma = frequency_scale(g);
  const JwParts n = jw_parts(argument_scaled(g.num, sigma));
  const JwParts d = jw_parts(argument_scaled(g.den, sigma));
  const Polynomial n2 = poly_add(poly_multiply(n.re, n.re), poly_multiply(n.im, n.im));
  const Polynomial d2 = poly_add(poly_multiply(d.re, d.re), poly_multiply(d.im, d.im));
  const Polynomial h = poly_add(n2, scaled(d2, -1.0));
  const Polynomial dn = derivative(g.num);
  const Polynomial dd = derivative(g.den);
  const ResidualFunction f = [&](double w) {
    const Complex s{0.0, w};
    const Complex nv = polyval(g.num, s), dv = polyval(g.den, s);
    const Complex nd = Complex{0.0, 1.0} * polyval(dn, s), ddv = Complex{0.0, 1.0} * polyval(dd, s);
    return Residual{std::norm(nv) - std::norm(dv), 2.0 * std::real(std::conj(nv) * nd - std::conj(dv) * ddv),
                    std::norm(nv) + std::norm(dv)};
  };
  if (strip_leading_zeros(h).empty()) return {};  // |G(jω)| = 1 everywhere (an all-pass): no isolated crossing
  std::vector<double> w = crossings(h, sigma, f);
  w.erase(std::remove(w.begin(), w.end(), 0.0), w.end());
  return w;
}

bool is_hurwitz(const Polynomial& p) {
  const Polynomial c = strip_leading_zeros(p);
  if (c.empty()) return false;
  const ComplexVector r = roots(c);
  double size = 0.0, max_re = -kInf;
  for (const Complex& z : r) {
    size = std::max(size, std::abs(z));
    max_re = std::max(max_re, z.real());
  }
  return r.empty() || max_re < -64.0 * kEps * size;
}

AllMargins allmargin(const TransferFunction& loop) {
  require_proper_loop(loop, "allmargin");
  AllMargins m;
  // Phase −180°: L real and negative. At ω = 0 with a pole at the origin of order r, L ≈ c/(jω)^r,
  // real and negative when r is even and c·(−1)^(r/2) < 0: gain margin 0 (MATLAB's Gm = 0 at 0).
  int num_order = 0, den_order = 0;
  const double c0 = lowest_nonzero(loop.num, num_order) / lowest_nonzero(loop.den, den_order);
  const int r = den_order - num_order;
  if (r > 0 && r % 2 == 0 && c0 * ((r / 2) % 2 == 0 ? 1.0 : -1.0) < 0.0) {
    m.GainMargin.push_back(0.0);
    m.GMFrequency.push_back(0.0);
  }
  for (const double w : real_axis_crossings(loop)) {
    const Complex l = loop.evaluate(Complex{0.0, w});
    if (l.real() < 0.0) {
      m.GainMargin.push_back(1.0 / std::abs(l));
      m.GMFrequency.push_back(w);
    }
  }
  for (const double w : unit_gain_crossings(loop)) {
    const double pm = wrap_phase_margin(std::arg(loop.evaluate(Complex{0.0, w})) * 180.0 / kPi);
    m.PhaseMargin.push_back(pm);
    m.PMFrequency.push_back(w);
    m.DelayMargin.push_back((pm >= 0.0 ? pm : pm + 360.0) * kPi / 180.0 / w);
    m.DMFrequency.push_back(w);
  }
  m.Stable = is_hurwitz(poly_add(loop.den, loop.num));
  return m;
}

LoopMargins worst_margins(const AllMargins& all) {
  LoopMargins out{kInf, kNaN, kInf, kNaN, kInf, kNaN, all.Stable, {}};
  double best_gm = kInf;
  for (std::size_t i = 0; i < all.GainMargin.size(); ++i) {
    const double distance = std::abs(std::log(all.GainMargin[i]));
    if (distance < best_gm) {
      best_gm = distance;
      out.gain_margin = all.GainMargin[i];
      out.gm_frequency_rad_per_s = all.GMFrequency[i];
    }
  }
  for (std::size_t i = 0; i < all.PhaseMargin.size(); ++i) {
    if (std::abs(all.PhaseMargin[i]) < std::abs(out.phase_margin_deg)) {
      out.phase_margin_deg = all.PhaseMargin[i];
      out.pm_frequency_rad_per_s = all.PMFrequency[i];
    }
    if (all.DelayMargin[i] < out.delay_margin_s) {
      out.delay_margin_s = all.DelayMargin[i];
      out.dm_frequency_rad_per_s = all.DMFrequency[i];
    }
  }
  return out;
}

LoopMargins loop_margins(const TransferFunction& loop) noexcept {
  try {
    return worst_margins(allmargin(loop));
  } catch (const std::exception& e) {
    return LoopMargins{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, false, e.what()};
  }
}

namespace {

/// A piece of the Nyquist path: s(t) for t in [0, 1], walked in `pieces` equal steps of t first.
struct PathPiece {
  std::function<Complex(double)> s;
  int pieces;
};

/// Counter-clockwise winding (in turns) of p(s(t)) about 0 over the piece, by bisection until every
/// step turns the argument by less than 0.3 rad.
double winding_turns(const Polynomial& p, const PathPiece& piece) {
  double total = 0.0;
  std::function<void(double, Complex, double, Complex, int)> walk = [&](double a, Complex pa, double b, Complex pb,
                                                                        int depth) {
    const double step = std::arg(pb / pa);
    if (std::abs(step) < 0.3 || depth > 60) {
      total += step;
      return;
    }
    const double m = 0.5 * (a + b);
    const Complex pm = polyval(p, piece.s(m));
    walk(a, pa, m, pm, depth + 1);
    walk(m, pm, b, pb, depth + 1);
  };
  for (int i = 0; i < piece.pieces; ++i) {
    const double a = static_cast<double>(i) / piece.pieces;
    const double b = static_cast<double>(i + 1) / piece.pieces;
    walk(a, polyval(p, piece.s(a)), b, polyval(p, piece.s(b)), 0);
  }
  return total / (2.0 * kPi);
}

/// The imaginary-axis path from −jR to +jR, indented to the right (radius ρ) around each ω in
/// `axis`. Along the axis ω = ω0·sinh(u) with u evenly stepped (0.05 per step): steps of 5 % in ω
/// above ω0, so every root of the polynomials, whatever its size, is passed in many steps.
std::vector<PathPiece> nyquist_path(std::vector<double> axis, double radius, double extent, double omega0) {
  std::sort(axis.begin(), axis.end());
  std::vector<PathPiece> path;
  const auto line = [omega0](double a, double b) {
    const double ua = std::asinh(a / omega0), ub = std::asinh(b / omega0);
    const int n = std::max(8, static_cast<int>(std::ceil((ub - ua) / 0.05)));
    return PathPiece{[=](double t) { return Complex{0.0, omega0 * std::sinh(ua + (ub - ua) * t)}; }, n};
  };
  double from = -extent;
  for (const double w : axis) {
    path.push_back(line(from, w - radius));
    path.push_back({[w, radius](double t) { return Complex{0.0, w} + radius * std::polar(1.0, kPi * (t - 0.5)); }, 16});
    from = w + radius;
  }
  path.push_back(line(from, extent));
  return path;
}

/// A tenth of the smallest nonzero root magnitude of either polynomial (1 if they have none).
double smallest_scale(const Polynomial& a, const Polynomial& b) {
  double lo = kInf;
  for (const Polynomial* p : {&a, &b}) {
    for (const Complex& r : roots(*p)) {
      if (std::abs(r) > 0.0) lo = std::min(lo, std::abs(r));
    }
  }
  return std::isfinite(lo) ? 0.1 * lo : 1.0;
}

}  // namespace

NyquistCount nyquist_count(const TransferFunction& loop) {
  require_proper_loop(loop, "nyquist_count");
  const Polynomial den = strip_leading_zeros(loop.den);
  const Polynomial closed = strip_leading_zeros(poly_add(loop.den, loop.num));
  NyquistCount out;
  std::vector<double> axis;
  double extent = 1.0;
  for (const Complex& p : roots(den)) {
    extent = std::max(extent, std::abs(p));
    if (std::abs(p.real()) <= 1e-10 * std::max(std::abs(p), 1e-300) || p == Complex{0.0, 0.0}) {
      axis.push_back(p.imag());
    } else if (p.real() > 0.0) {
      ++out.open_loop_rhp_poles;
    }
  }
  bool through_critical = closed.size() != den.size();  // L(∞) = −1: the closed loop is improper
  for (const Complex& z : roots(closed)) {
    extent = std::max(extent, std::abs(z));
    if (std::abs(z.real()) <= 1e-10 * std::max(std::abs(z), 1e-300)) through_critical = true;
    if (z.real() > 0.0) ++out.closed_loop_rhp_poles;
  }
  if (through_critical) return out;
  // Beyond R = 1e6·(largest root) each polynomial turns by < 1e-6 rad per root; the two have equal
  // degree, so what is left of the infinite path cancels in the difference.
  const double radius = 1e-7 * extent;
  double turns = 0.0;
  for (const PathPiece& piece : nyquist_path(axis, radius, 1e6 * extent, smallest_scale(den, closed))) {
    turns += winding_turns(closed, piece) - winding_turns(den, piece);
  }
  // Going up the axis is the clockwise Nyquist contour: clockwise encirclements = −(ccw winding).
  out.encirclements = -static_cast<int>(std::lround(turns));
  return out;
}

}  // namespace aero
