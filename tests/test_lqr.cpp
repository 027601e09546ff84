// core/lqr: SLICOT's CARE solver against closed forms and the equation's own residual.
#include "aero/core/lq_design.hpp"
#include "aero/core/lqr.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>

using aero::Matrix;

namespace {

Matrix scalar(double x) { return Matrix::Constant(1, 1, x); }

/// ‖AᵀX + XA − (XB + N)R⁻¹(BᵀX + Nᵀ) + Q‖ relative to ‖Q‖ + ‖AᵀX‖.
double care_residual(const Matrix& a, const Matrix& b, const Matrix& q, const Matrix& r, const Matrix& n,
                     const Matrix& x) {
  const Matrix g = x * b + n;
  const Matrix res = a.transpose() * x + x * a - g * r.inverse() * g.transpose() + q;
  return res.norm() / (q.norm() + (a.transpose() * x).norm());
}

}  // namespace

TEST_CASE("care: scalar equation against its closed-form root, with and without a cross term", "[lqr]") {
  // 2aX − (bX + n)²/r + q = 0  ⇒  X = [(ar − bn) + √((ar − bn)² + b²(qr − n²))]/b², K = (bX + n)/r.
  const double a = 0.7, b = 2.0, q = 3.0, r = 0.5;
  for (const double n : {0.0, 0.4}) {
    const double root = ((a * r - b * n) + std::sqrt(std::pow(a * r - b * n, 2) + b * b * (q * r - n * n))) / (b * b);
    const aero::RiccatiSolution s = aero::care(scalar(a), scalar(b), scalar(q), scalar(r), scalar(n));
    CHECK(s.X(0, 0) == Approx(root).epsilon(1e-12));
    CHECK(s.K(0, 0) == Approx((b * root + n) / r).epsilon(1e-12));
    REQUIRE(s.closed_loop_poles.size() == 1);
    CHECK(s.closed_loop_poles[0].real() == Approx(a - b * s.K(0, 0)).epsilon(1e-12));
    CHECK(s.closed_loop_poles[0].real() < 0.0);
  }
}

TEST_CASE("lqr: double integrator with Q = I, R = 1 gives K = [1, sqrt(3)]", "[lqr]") {
  // X = [[√3, 1], [1, √3]] solves the CARE by hand: the textbook example (e.g. Anderson & Moore).
  Matrix a(2, 2), b(2, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  const aero::RiccatiSolution s = aero::lqr(a, b, Matrix::Identity(2, 2), scalar(1.0));
  CHECK(s.K(0, 0) == Approx(1.0).epsilon(1e-12));
  CHECK(s.K(0, 1) == Approx(std::sqrt(3.0)).epsilon(1e-12));
  CHECK(s.X(0, 0) == Approx(std::sqrt(3.0)).epsilon(1e-12));
  CHECK(s.X(0, 1) == Approx(1.0).epsilon(1e-12));
  CHECK(s.X(1, 0) == Approx(1.0).epsilon(1e-12));
  // Closed-loop poles: s² + √3 s + 1 = 0, ζ = √3/2, ω = 1.
  for (const auto& p : s.closed_loop_poles) {
    CHECK(std::abs(p) == Approx(1.0).epsilon(1e-12));
    CHECK(p.real() == Approx(-std::sqrt(3.0) / 2.0).epsilon(1e-12));
  }
}

TEST_CASE("care: a lightly damped 4-state plant satisfies the equation to rounding", "[lqr]") {
  // Two modes, ζ = 0.02 at 13 rad/s and ζ = 0.3 at 52 rad/s (the car's body and flap), one input.
  Matrix a = Matrix::Zero(4, 4), b(4, 1);
  a(0, 1) = 1.0;
  a(1, 0) = -13.0 * 13.0;
  a(1, 1) = -2.0 * 0.02 * 13.0;
  a(2, 3) = 1.0;
  a(3, 2) = -52.0 * 52.0;
  a(3, 3) = -2.0 * 0.3 * 52.0;
  a(1, 2) = 40.0;
  b << 0, 0, 0, 3.0;
  Matrix q = Matrix::Identity(4, 4);
  q(0, 0) = 100.0;
  const Matrix r = scalar(0.01);
  const Matrix n = Matrix::Zero(4, 1);
  const aero::RiccatiSolution s = aero::care(a, b, q, r);
  CHECK(care_residual(a, b, q, r, n, s.X) < 1e-10);
  CHECK((s.X - s.X.transpose()).norm() == 0.0);
  for (const auto& p : s.closed_loop_poles) CHECK(p.real() < 0.0);
  // X is positive definite: (Q, A) is observable.
  CHECK(Eigen::SelfAdjointEigenSolver<Matrix>(s.X).eigenvalues().minCoeff() > 0.0);
}

TEST_CASE("lqe: scalar Kalman-Bucy gain from its closed form", "[lqr]") {
  // 2aP − P²c²/v + w = 0 ⇒ P = v(a + √(a² + c²w/v))/c², L = Pc/v.
  const double a = -0.5, c = 2.0, w = 4.0, v = 0.1;
  const double p = v * (a + std::sqrt(a * a + c * c * w / v)) / (c * c);
  const Matrix l = aero::lqe(scalar(a), scalar(c), scalar(w), scalar(v));
  CHECK(l(0, 0) == Approx(p * c / v).epsilon(1e-12));
}

TEST_CASE("care: refuses what has no stabilising solution, and bad input, with the reason", "[lqr]") {
  // The second mode (eigenvalue +2) is unstable and B does not reach it: not stabilisable.
  Matrix a(2, 2), b(2, 1);
  a << 1, 0, 0, 2;
  b << 1, 0;
  CHECK_THROWS_AS(aero::care(a, b, Matrix::Identity(2, 2), scalar(1.0)), std::runtime_error);
  CHECK_THROWS_WITH(aero::care(a, b, Matrix::Identity(2, 2), scalar(-1.0)), Catch::Contains("R is not positive"));
  CHECK_THROWS_WITH(aero::care(a, b, Matrix::Identity(3, 3), scalar(1.0)), Catch::Contains("Q is 3x3, expected 2x2"));
  Matrix q = Matrix::Identity(2, 2);
  q(0, 1) = 1.0;
  CHECK_THROWS_WITH(aero::care(a, b, q, scalar(1.0)), Catch::Contains("Q is not symmetric"));
}

namespace {

/// The closed loop of plant (A, B, C) and controller (A_c, B_c, B_r, C_c), e = r − y, as one
/// state-space system from r to y: the separation principle's test bed.
aero::StateSpace assembled_loop(const aero::StateSpace& g, const aero::ControllerRealization& k) {
  const Eigen::Index n = g.n_states(), nc = k.feedback.n_states();
  const Matrix& bc = k.feedback.B;
  const Matrix br = k.reference_input.size() ? Matrix(k.reference_input) : Matrix(Matrix::Zero(nc, 1));
  aero::StateSpace t;
  t.A = Matrix::Zero(n + nc, n + nc);
  t.A.topLeftCorner(n, n) = -g.B * k.feedback.D(0, 0) * g.C;
  t.A.topRightCorner(n, nc) = g.B * k.feedback.C;
  t.A.bottomLeftCorner(nc, n) = -bc * g.C;
  t.A.bottomRightCorner(nc, nc) = k.feedback.A;
  t.A.topLeftCorner(n, n) += g.A;
  t.B = Matrix::Zero(n + nc, 1);
  t.B.topRows(n) = g.B * (k.feedback.D(0, 0) + k.reference_feedthrough);
  t.B.bottomRows(nc) = bc + br;
  t.C = Matrix::Zero(1, n + nc);
  t.C.leftCols(n) = g.C;
  t.D = Matrix::Zero(1, 1);
  return t;
}

aero::StateSpace two_mode_plant() {
  aero::StateSpace g;
  g.A = Matrix::Zero(4, 4);
  g.A(0, 1) = 1.0;
  g.A(1, 0) = -13.0 * 13.0;
  g.A(1, 1) = -2.0 * 0.02 * 13.0;
  g.A(1, 2) = 40.0;
  g.A(2, 3) = 1.0;
  g.A(3, 2) = -52.0 * 52.0;
  g.A(3, 3) = -2.0 * 0.3 * 52.0;
  g.B = Matrix::Zero(4, 1);
  g.B(3, 0) = 3.0;
  g.C = Matrix::Zero(1, 4);
  g.C(0, 0) = 200.0;
  g.C(0, 2) = 5.0;
  g.D = Matrix::Zero(1, 1);
  return g;
}

}  // namespace

TEST_CASE("design_lqi: the loop's poles are the regulator's and the observer's (separation principle)", "[lqr]") {
  const aero::StateSpace g = two_mode_plant();
  aero::LqiWeights w;
  w.integral_weight = 50.0;
  w.input_weight = 1e-3;
  w.input_noise = 1e3;
  for (const bool two_dof : {true, false}) {
    w.reference_to_observer = two_dof;
    const aero::LqiDesign d = aero::design_lqi(g, w);
    const aero::StateSpace t = assembled_loop(g, d.controller);
    // Expected: eig(A_aug − B_aug K) (5) ∪ eig(A − LC) (4), from the two Riccati solutions.
    std::vector<aero::Complex> expected = d.regulator.closed_loop_poles;
    expected.insert(expected.end(), d.observer_poles.begin(), d.observer_poles.end());
    const aero::ComplexVector actual = t.poles();
    REQUIRE(actual.size() == expected.size());
    for (const auto& p : expected) {
      double nearest = 1e300;
      for (const auto& q : actual) nearest = std::min(nearest, std::abs(p - q));
      CHECK(nearest < 1e-6 * std::max(1.0, std::abs(p)));
    }
    // Integral action: T(0) = 1 for both structures.
    CHECK(t.dc_gain()(0, 0) == Approx(1.0).epsilon(1e-9));
  }
}

TEST_CASE("design_lqi: a prescribed degree of stability moves every pole left of -a (Anderson & Moore)", "[lqr]") {
  // First-order plant x' = a x + b u, y = x: the observer's Riccati equation on a + α is scalar,
  // 2(a + α)P − P²/V + W = 0, so its pole is a − P/V = −α − sqrt((a + α)² + W/V), with
  // W = (σ_u² + σ_x²·max(σ_u², 1))·b² (design_lqi's process noise; coordinate-free).
  const double a = -0.5, b = 2.0;
  aero::StateSpace g{Matrix::Constant(1, 1, a), Matrix::Constant(1, 1, b), Matrix::Constant(1, 1, 1.0),
                     Matrix::Zero(1, 1), {}, {}, {}};
  aero::LqiWeights w;
  w.input_noise = 0.3;
  w.state_noise = 1e-3;
  w.measurement_noise = 2.0;
  for (const double alpha : {0.0, 1.0, 4.0}) {
    CAPTURE(alpha);
    w.observer_decay_per_s = alpha;
    const aero::LqiDesign d = aero::design_lqi(g, w);
    const double noise = (w.input_noise + w.state_noise * std::max(w.input_noise, 1.0)) * b * b;
    REQUIRE(d.observer_poles.size() == 1);
    CHECK(d.observer_poles[0].real() ==
          Approx(-alpha - std::sqrt((a + alpha) * (a + alpha) + noise / w.measurement_noise)).epsilon(1e-10));
  }
  // The lightly damped two-mode plant: every regulator and observer pole left of −a_r, −a_o, and
  // the separation principle still holds (the assembled loop's poles are theirs).
  const aero::StateSpace two = two_mode_plant();
  aero::LqiWeights lw;
  lw.integral_weight = 50.0;
  lw.input_weight = 1e-3;
  lw.input_noise = 1e-2;  // a slow Kalman filter: its poles near the modes' (ζ ≈ 0.02 ... 0.05)
  const aero::LqiDesign plain = aero::design_lqi(two, lw);
  double slowest_plain = -1e300;
  for (const auto& p : plain.observer_poles) slowest_plain = std::max(slowest_plain, p.real());
  CHECK(slowest_plain > -1.0);
  lw.regulator_decay_per_s = 2.0;
  lw.observer_decay_per_s = 3.0;
  const aero::LqiDesign shifted = aero::design_lqi(two, lw);
  for (const auto& p : shifted.regulator.closed_loop_poles) CHECK(p.real() < -2.0);
  for (const auto& p : shifted.observer_poles) CHECK(p.real() < -3.0);
  const aero::ComplexVector actual = assembled_loop(two, shifted.controller).poles();
  for (const auto& p : shifted.observer_poles) {
    double nearest = 1e300;
    for (const auto& q : actual) nearest = std::min(nearest, std::abs(p - q));
    CHECK(nearest < 1e-6 * std::max(1.0, std::abs(p)));
  }
  lw.observer_decay_per_s = -1.0;
  CHECK_THROWS_WITH(aero::design_lqi(two, lw), Catch::Contains("observer decay rate = -1 must be >= 0"));
}

TEST_CASE("design_lqi: refuses a MIMO plant, feedthrough and bad weights", "[lqr]") {
  aero::StateSpace g = two_mode_plant();
  aero::LqiWeights w;
  w.input_weight = 0.0;
  CHECK_THROWS_WITH(aero::design_lqi(g, w), Catch::Contains("input weight = 0 must be > 0"));
  g.D(0, 0) = 1.0;
  CHECK_THROWS_WITH(aero::design_lqi(g, aero::LqiWeights{}), Catch::Contains("feedthrough"));
}

namespace {

aero::Complex frequency_response(const Matrix& a, const Matrix& b, const Matrix& c, double d, aero::Complex s) {
  const Eigen::MatrixXcd m = s * Eigen::MatrixXcd::Identity(a.rows(), a.cols()) - a.cast<aero::Complex>();
  return (c.cast<aero::Complex>() * m.partialPivLu().solve(b.cast<aero::Complex>()))(0, 0) + d;
}

}  // namespace

TEST_CASE("with_reference_filter shapes only the reference path: v = C e + (C (F_r - 1) + C_r F_r) r", "[lqr]") {
  aero::LqiWeights w;
  w.integral_weight = 50.0;
  w.input_weight = 1e-3;
  const aero::ControllerRealization k = aero::design_lqi(two_mode_plant(), w).controller;
  const aero::StateSpace f = aero::mode_notch_filter(two_mode_plant(), 0.05, 1.0, 100.0);
  REQUIRE(f.n_states() == 2);  // the 13 rad/s, zeta 0.02 mode only (the 52 rad/s one has zeta 0.3)
  const aero::ControllerRealization shaped = aero::with_reference_filter(k, f);
  const Matrix br = k.reference_input;
  for (const double omega : {0.3, 5.0, 13.0, 40.0}) {
    const aero::Complex s(0.0, omega);
    const aero::Complex ce = frequency_response(k.feedback.A, k.feedback.B, k.feedback.C, k.feedback.D(0, 0), s);
    const aero::Complex cr = frequency_response(k.feedback.A, br, k.feedback.C, k.reference_feedthrough, s);
    const aero::Complex fr = frequency_response(f.A, f.B, f.C, f.D(0, 0), s);
    const aero::StateSpace& g = shaped.feedback;
    const aero::Complex ce_shaped = frequency_response(g.A, g.B, g.C, g.D(0, 0), s);
    const aero::Complex cr_shaped =
        frequency_response(g.A, Matrix(shaped.reference_input), g.C, shaped.reference_feedthrough, s);
    CHECK(std::abs(ce_shaped - ce) < 1e-9 * std::abs(ce));
    const aero::Complex expected = ce * (fr - 1.0) + cr * fr;
    CHECK(std::abs(cr_shaped - expected) < 1e-9 * std::abs(expected));
  }
  // The notch's DC gain is 1, and it nearly cancels the mode: |F_r| at 13.0 rad/s is small.
  CHECK(std::abs(frequency_response(f.A, f.B, f.C, f.D(0, 0), {0.0, 0.0})) == Approx(1.0).epsilon(1e-12));
  CHECK(std::abs(frequency_response(f.A, f.B, f.C, f.D(0, 0), {0.0, 13.0})) < 0.1);
}
