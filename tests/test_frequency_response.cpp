// allmargin/margin, Nyquist counts and root-locus gain intervals against closed forms and published
// values (MATLAB's allmargin documentation, python-control's margin_test.py).
#include "aero/core/frequency_response.hpp"
#include "aero/core/root_locus.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>

using namespace aero;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// Bisection for f(x) = 0 on [a, b] with a sign change: an independent root finder.
template <class F>
double bisect_sign_change(F f, double a, double b) {
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    if ((f(a) < 0.0) == (f(m) < 0.0)) {
      a = m;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

/// Routh–Hurwitz: every first-column entry of the Routh array positive (no zero pivots expected).
bool routh_stable(Polynomial p) {
  if (p.front() < 0.0) {
    for (double& c : p) c = -c;
  }
  std::vector<double> a, b;
  for (std::size_t i = 0; i < p.size(); i += 2) a.push_back(p[i]);
  for (std::size_t i = 1; i < p.size(); i += 2) b.push_back(p[i]);
  while (!b.empty()) {
    if (!(a.front() > 0.0 && b.front() > 0.0)) return false;
    std::vector<double> c;
    for (std::size_t i = 0; i + 1 < a.size(); ++i) {
      c.push_back((b.front() * a[i + 1] - a.front() * (i + 1 < b.size() ? b[i + 1] : 0.0)) / b.front());
    }
    a = b;
    b = c;
  }
  return a.front() > 0.0;
}

Polynomial characteristic(const TransferFunction& l, double k) {
  Polynomial kn = l.num;
  for (double& c : kn) c *= k;
  return poly_add(l.den, kn);
}

}  // namespace

TEST_CASE("K/(s(s+1)(s+2)): GM = 6/K at sqrt(2), PM from the exact gain crossover, stable for 0 < K < 6",
          "[margins]") {
  for (const double k : {0.5, 1.0, 2.0, 4.0}) {
    const TransferFunction l{{k}, {1.0, 3.0, 2.0, 0.0}};
    const AllMargins m = allmargin(l);
    // Phase −180° where ω² = 2 (den(jω) = −3ω² + j(2ω − ω³)); |L| = K/(√2·√3·√6) = K/6 there.
    REQUIRE(m.GainMargin.size() == 1);
    CHECK_THAT(m.GainMargin[0], WithinRel(6.0 / k, 1e-12));
    CHECK_THAT(m.GMFrequency[0], WithinRel(std::sqrt(2.0), 1e-12));
    // |L(jω)| = 1 ⟺ ω²(ω² + 1)(ω² + 4) = K²; PM = 90° − atan ω − atan(ω/2).
    const double wc = bisect_sign_change([k](double w) { return w * w * (w * w + 1) * (w * w + 4) - k * k; }, 1e-6, 10.0);
    REQUIRE(m.PhaseMargin.size() == 1);
    CHECK_THAT(m.PMFrequency[0], WithinRel(wc, 1e-12));
    const double pm = 90.0 - (std::atan(wc) + std::atan(wc / 2.0)) * 180.0 / std::numbers::pi;
    CHECK_THAT(m.PhaseMargin[0], WithinAbs(pm, 1e-10));
    CHECK_THAT(m.DelayMargin[0], WithinRel((pm >= 0 ? pm : pm + 360.0) * std::numbers::pi / 180.0 / wc, 1e-12));
    CHECK(m.Stable == (k < 6.0));
  }
  const std::vector<GainInterval> iv = stable_gain_intervals({{1.0}, {1.0, 3.0, 2.0, 0.0}});
  REQUIRE(iv.size() == 1);
  CHECK(iv[0].low == 0.0);
  CHECK_THAT(iv[0].high, WithinRel(6.0, 1e-12));
}

TEST_CASE("K/(s(s+a)): no phase crossover, PM = 90 deg - atan(wc/a) in closed form, stable for every K > 0",
          "[margins]") {
  for (const auto& [k, a] : {std::pair{1.0, 1.0}, std::pair{10.0, 2.0}, std::pair{0.01, 5.0}}) {
    const AllMargins m = allmargin({{k}, {1.0, a, 0.0}});
    // ω_c² = (√(a⁴ + 4K²) − a²)/2, written without cancellation.
    const double wc = std::sqrt(2.0 * k * k / (a * a + std::sqrt(a * a * a * a + 4.0 * k * k)));
    CHECK(m.GainMargin.empty());
    REQUIRE(m.PhaseMargin.size() == 1);
    CHECK_THAT(m.PMFrequency[0], WithinRel(wc, 1e-12));
    CHECK_THAT(m.PhaseMargin[0], WithinAbs(90.0 - std::atan(wc / a) * 180.0 / std::numbers::pi, 1e-10));
    const LoopMargins w = loop_margins({{k}, {1.0, a, 0.0}});
    CHECK(std::isinf(w.gain_margin));
    CHECK(std::isnan(w.gm_frequency_rad_per_s));
    CHECK(w.stable);
    const std::vector<GainInterval> iv = stable_gain_intervals({{k}, {1.0, a, 0.0}});
    REQUIRE(iv.size() == 1);
    CHECK(iv[0].low == 0.0);
    CHECK(std::isinf(iv[0].high));
  }
}

TEST_CASE("K/(s+1)^3: GM = 8/K at sqrt(3); stable for -1 < K < 8 over the whole real line", "[margins][rlocus]") {
  const TransferFunction l{{1.0}, {1.0, 3.0, 3.0, 1.0}};
  const AllMargins m = allmargin(l);
  REQUIRE(m.GainMargin.size() == 1);
  CHECK_THAT(m.GainMargin[0], WithinRel(8.0, 1e-12));
  CHECK_THAT(m.GMFrequency[0], WithinRel(std::sqrt(3.0), 1e-12));
  CHECK(m.PhaseMargin.empty());  // |L| ≤ 1 everywhere, = 1 only at ω = 0
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<GainInterval> iv = stable_gain_intervals(l, -inf, inf);
  REQUIRE(iv.size() == 1);
  CHECK_THAT(iv[0].low, WithinRel(-1.0, 1e-12));  // (s + 1)³ − 1 has a root at s = 0
  CHECK_THAT(iv[0].high, WithinRel(8.0, 1e-12));
}

TEST_CASE("MATLAB's allmargin example: L = 25/(s^3 + 10 s^2 + 10 s + 10)", "[margins]") {
  // https://mathworks.com/help/control/ref/dynamicsystem.allmargin.html, printed to 4 decimals.
  const AllMargins m = allmargin({{25.0}, {1.0, 10.0, 10.0, 10.0}});
  REQUIRE(m.GainMargin.size() == 1);
  CHECK_THAT(m.GainMargin[0], WithinAbs(3.6000, 5e-5));
  CHECK_THAT(m.GMFrequency[0], WithinAbs(3.1623, 5e-5));
  REQUIRE(m.PhaseMargin.size() == 1);
  CHECK_THAT(m.PhaseMargin[0], WithinAbs(29.1104, 5e-5));
  CHECK_THAT(m.PMFrequency[0], WithinAbs(1.7844, 5e-5));
  CHECK_THAT(m.DelayMargin[0], WithinAbs(0.2847, 5e-5));
  CHECK_THAT(m.DMFrequency[0], WithinAbs(1.7844, 5e-5));
  CHECK(m.Stable);
}

TEST_CASE("python-control margin_test.py reference systems", "[margins]") {
  // python-control control/tests/margin_test.py (commit e60e5ebc), tsys fixture; its tolerance atol 1.5e-2.
  SECTION("8.75 (4s^2 + 0.4s + 1) / ((100s + 1)(s^2 + 0.22s + 1)(s^2/100 + 0.008s + 1))") {
    const Polynomial den = poly_multiply(poly_multiply({100.0, 1.0}, {1.0, 0.22, 1.0}), {0.01, 0.008, 1.0});
    const AllMargins m = allmargin({{35.0, 3.5, 8.75}, den});
    REQUIRE(m.GainMargin.size() == 1);
    CHECK_THAT(m.GainMargin[0], WithinAbs(2.2716, 1.5e-2));
    CHECK_THAT(m.GMFrequency[0], WithinAbs(10.0053, 1.5e-2));
    REQUIRE(m.PhaseMargin.size() == 3);
    const double pm[] = {97.5941, -157.7844, 134.7359};
    const double wc[] = {0.0850, 0.9373, 1.0919};
    for (int i = 0; i < 3; ++i) {
      CHECK_THAT(m.PhaseMargin[i], WithinAbs(pm[i], 1.5e-2));
      CHECK_THAT(m.PMFrequency[i], WithinAbs(wc[i], 1.5e-2));
    }
    const LoopMargins w = worst_margins(m);  // margin(): smallest |PM|
    CHECK_THAT(w.phase_margin_deg, WithinAbs(97.5941, 1.5e-2));
    CHECK_THAT(w.pm_frequency_rad_per_s, WithinAbs(0.0850, 1.5e-3));
  }
  SECTION("1/(s^3 + 2s^2 + 3s + 4): GM 2 at 1.7321, no gain crossover") {
    const AllMargins m = allmargin({{1.0}, {1.0, 2.0, 3.0, 4.0}});
    REQUIRE(m.GainMargin.size() == 1);
    CHECK_THAT(m.GainMargin[0], WithinAbs(2.0, 1.5e-3));
    CHECK_THAT(m.GMFrequency[0], WithinAbs(1.7321, 1.5e-3));
    CHECK(m.PhaseMargin.empty());
  }
  SECTION("0.01 (10 - s)/((2 + s)(1 + s)): GM 300 at 5.6569") {
    const AllMargins m = allmargin({{-0.01, 0.1}, {1.0, 3.0, 2.0}});
    REQUIRE(m.GainMargin.size() == 1);
    CHECK_THAT(m.GainMargin[0], WithinAbs(300.0, 1.5e-2));
    CHECK_THAT(m.GMFrequency[0], WithinAbs(5.6569, 1.5e-3));
  }
  SECTION("3 (10 + s)/(2 + s) and 1/(1 + s): no crossings, margin() gives Inf and NaN") {
    for (const TransferFunction& l : {TransferFunction{{3.0, 30.0}, {1.0, 2.0}}, TransferFunction{{1.0}, {1.0, 1.0}}}) {
      const LoopMargins w = loop_margins(l);
      CHECK(std::isinf(w.gain_margin));
      CHECK(std::isinf(w.phase_margin_deg));
      CHECK(std::isnan(w.gm_frequency_rad_per_s));
      CHECK(std::isnan(w.pm_frequency_rad_per_s));
    }
  }
}

TEST_CASE("Gain margin 0 at w = 0 for a double integrator, and a gain-reduction margin of an unstable plant",
          "[margins]") {
  // MATLAB Answers 748412: margin(tf([10 1],[1 10 0 0])) gives Gm = 0 at Wcg = 0.
  const AllMargins m = allmargin({{10.0, 1.0}, {1.0, 10.0, 0.0, 0.0}});
  REQUIRE(!m.GainMargin.empty());
  CHECK(m.GainMargin[0] == 0.0);
  CHECK(m.GMFrequency[0] == 0.0);
  // L = 2/(s − 1): closed loop s + 1, stable; L(0) = −2, so halving the gain reaches the boundary.
  const AllMargins u = allmargin({{2.0}, {1.0, -1.0}});
  REQUIRE(u.GainMargin.size() == 1);
  CHECK_THAT(u.GainMargin[0], WithinRel(0.5, 1e-14));
  CHECK(u.Stable);
}

TEST_CASE("Delay margin puts L(jw) exp(-jw DM) on -1", "[margins]") {
  const TransferFunction l{{25.0}, {1.0, 10.0, 10.0, 10.0}};
  const AllMargins m = allmargin(l);
  for (std::size_t i = 0; i < m.DelayMargin.size(); ++i) {
    const double w = m.DMFrequency[i];
    const Complex v = l.evaluate({0.0, w}) * std::polar(1.0, -w * m.DelayMargin[i]);
    CHECK_THAT(v.real(), WithinAbs(-1.0, 1e-10));
    CHECK_THAT(v.imag(), WithinAbs(0.0, 1e-10));
  }
}

TEST_CASE("Nyquist encirclements agree with Z - P from the closed-loop roots", "[nyquist]") {
  struct Case {
    TransferFunction l;
    int expected;
  };
  // K/(s+1)^3: Routh gives 2 RHP closed-loop poles for K > 8; 2/(s − 1): one counter-clockwise
  // encirclement (N = −1) stabilises P = 1, 0.5/(s − 1) (a circle through −0.5) leaves it (Z = 1); K/(s(s+1)(s+2)) with K = 10 > 6: Z = 2 (integrator indented).
  const Case cases[] = {{{{4.0}, {1.0, 3.0, 3.0, 1.0}}, 0},   {{{10.0}, {1.0, 3.0, 3.0, 1.0}}, 2},
                        {{{2.0}, {1.0, -1.0}}, -1},          {{{0.5}, {1.0, -1.0}}, 0},
                        {{{10.0}, {1.0, 3.0, 2.0, 0.0}}, 2}, {{{1.0}, {1.0, 3.0, 2.0, 0.0}}, 0},
                        {{{1.0, 0.0, 1.0}, {1.0, 0.1, 3.0, 0.0}}, 0}};
  for (const Case& c : cases) {
    const NyquistCount n = nyquist_count(c.l);
    REQUIRE(n.encirclements.has_value());
    CHECK(*n.encirclements == c.expected);
    CHECK(*n.encirclements == n.closed_loop_rhp_poles - n.open_loop_rhp_poles);
  }
  // K = 6: closed-loop poles at ±j√2, the curve passes through −1.
  CHECK_FALSE(nyquist_count({{6.0}, {1.0, 3.0, 2.0, 0.0}}).encirclements.has_value());
}

TEST_CASE("Axis crossings of the root locus: roots on the imaginary axis, Routh agrees on both sides",
          "[rlocus]") {
  const TransferFunction loops[] = {{{1.0}, {1.0, 3.0, 2.0, 0.0}},
                                    {{1.0, 2.0}, {1.0, 1.0, 4.0, -1.0, 2.0}},
                                    {{1.0, 0.5, 4.0}, {1.0, 2.0, 3.0, 4.0, 5.0}}};
  for (const TransferFunction& l : loops) {
    for (const AxisCrossing& c : imaginary_axis_crossings(l)) {
      if (!std::isfinite(c.omega_rad_per_s) || c.gain == 0.0) continue;
      // A closed-loop pole at jω: distance relative to the size of the largest pole.
      double closest = std::numeric_limits<double>::infinity(), size = 0.0;
      for (const Complex& r : closed_loop_poles(l, c.gain)) {
        closest = std::min(closest, std::abs(r - Complex{0.0, c.omega_rad_per_s}));
        size = std::max(size, std::abs(r));
      }
      CHECK(closest <= 1e-9 * size);
    }
    for (const GainInterval& i : stable_gain_intervals(l, -1e3, 1e3)) {
      const double mid = 0.5 * (i.low + i.high);
      CHECK(routh_stable(characteristic(l, mid)));
      if (i.high < 1e3) CHECK_FALSE(routh_stable(characteristic(l, i.high + 1e-6 * std::abs(i.high) + 1e-9)));
    }
  }
}

TEST_CASE("Root locus branches are continuous and pass the breakaway point of K/(s(s+1)(s+2))", "[rlocus]") {
  const TransferFunction l{{1.0}, {1.0, 3.0, 2.0, 0.0}};
  const RootLocus locus = root_locus(l, 0.0, 20.0);
  REQUIRE(locus.gain.size() > 50);
  CHECK(locus.gain.front() == 0.0);
  CHECK(locus.gain.back() == 20.0);
  double nearest_breakaway = 1.0;
  const double s_b = -1.0 + 1.0 / std::sqrt(3.0);  // d/ds[s(s+1)(s+2)] = 0
  for (std::size_t k = 1; k < locus.gain.size(); ++k) {
    CHECK(locus.gain[k] > locus.gain[k - 1]);
    for (std::size_t b = 0; b < 3; ++b) {
      const Complex a = locus.poles[k - 1][b], c = locus.poles[k][b];
      // Continuity: no branch jumps by more than the 3 % step bound (plus the floor near 0).
      CHECK(std::abs(c - a) <= 0.0301 * std::max(std::abs(a), 2e-3) + 1e-12);
      nearest_breakaway = std::min(nearest_breakaway, std::abs(c - s_b));
    }
  }
  CHECK(nearest_breakaway < 0.02);
}

TEST_CASE("Unwrapped phase is continuous past -180 deg", "[bode]") {
  const TransferFunction l{{1.0}, {1.0, 3.0, 2.0, 0.0}};
  const std::vector<double> w = log_frequency_grid(1e-2, 1e2, 201);
  const FrequencyResponse r = frequency_response(l, w);
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double exact = -90.0 - (std::atan(w[i]) + std::atan(w[i] / 2.0)) * 180.0 / std::numbers::pi;
    CHECK_THAT(r.phase_deg[i], WithinAbs(exact, 1e-9));
  }
}

TEST_CASE("Bad loops are refused with a reason; loop_margins never throws", "[margins]") {
  CHECK_THROWS_WITH(allmargin({{1.0, 2.0, 3.0}, {1.0, 1.0}}), Catch::Contains("improper"));
  CHECK_THROWS_WITH(allmargin({{1.0}, {0.0, 0.0}}), Catch::Contains("denominator is zero"));
  CHECK_THROWS_WITH(allmargin({{std::nan("")}, {1.0, 1.0}}), Catch::Contains("not finite"));
  CHECK_THROWS_WITH(stable_gain_intervals({{1.0}, {1.0, 1.0}}, 2.0, 1.0), Catch::Contains("empty"));
  const LoopMargins bad = loop_margins({{1.0, 2.0, 3.0}, {1.0, 1.0}});
  CHECK(std::isnan(bad.gain_margin));
  CHECK(std::isnan(bad.phase_margin_deg));
  CHECK_FALSE(bad.stable);
  CHECK_THAT(bad.error, Catch::Contains("improper"));
}
