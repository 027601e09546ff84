// c2d (discretize.hpp) against independent references: closed forms of the ZOH discretisation,
// the bilinear substitution done by hand, and the defining property of prewarping.
#include "aero/core/discretize.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

using namespace aero;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

StateSpace siso(Matrix a, Matrix b, Matrix c, double d) {
  StateSpace s;
  s.A = std::move(a);
  s.B = std::move(b);
  s.C = std::move(c);
  s.D = Matrix::Constant(1, 1, d);
  return s;
}

StateSpace scalar(double a, double b, double c, double d) {
  return siso(Matrix::Constant(1, 1, a), Matrix::Constant(1, 1, b), Matrix::Constant(1, 1, c), d);
}

/// C(jωI − A)⁻¹B + D of a SISO continuous system.
Complex continuous_response(const StateSpace& s, double omega) {
  const Eigen::Index n = s.A.rows();
  const Eigen::MatrixXcd m = Complex(0.0, omega) * Eigen::MatrixXcd::Identity(n, n) - s.A.cast<Complex>();
  const Eigen::VectorXcd x = m.partialPivLu().solve(s.B.col(0).cast<Complex>());
  return (s.C.row(0).cast<Complex>() * x)(0, 0) + s.D(0, 0);
}

}  // namespace

TEST_CASE("ZOH of a scalar system equals its closed form", "[discretize]") {
  // x' = a x + b u held over T: Φ = e^{aT}, Γ = (e^{aT} − 1)/a·b; C and D unchanged.
  for (const double a : {-3.0, 0.5}) {
    const double b = 2.0;
    const double t = 0.1;
    const DiscreteStateSpace d = c2d(scalar(a, b, 1.5, 0.25), t, Discretization::kZoh);
    CHECK_THAT(d.Phi(0, 0), WithinRel(std::exp(a * t), 1e-14));
    CHECK_THAT(d.Gamma(0, 0), WithinRel((std::exp(a * t) - 1.0) / a * b, 1e-13));
    CHECK(d.C(0, 0) == 1.5);
    CHECK(d.D(0, 0) == 0.25);
    CHECK(d.sample_time_s == t);
  }
}

TEST_CASE("ZOH of a double integrator equals its closed form", "[discretize]") {
  // x'' = u: Φ = [[1, T], [0, 1]], Γ = [T²/2; T] (Franklin, Powell & Workman, Digital Control, ex. 4.11).
  Matrix a(2, 2);
  a << 0.0, 1.0, 0.0, 0.0;
  Matrix b(2, 1);
  b << 0.0, 1.0;
  Matrix c(1, 2);
  c << 1.0, 0.0;
  const double t = 0.05;
  const DiscreteStateSpace d = c2d(siso(a, b, c, 0.0), t, Discretization::kZoh);
  CHECK_THAT(d.Phi(0, 0), WithinAbs(1.0, 1e-15));
  CHECK_THAT(d.Phi(0, 1), WithinRel(t, 1e-14));
  CHECK_THAT(d.Phi(1, 0), WithinAbs(0.0, 1e-15));
  CHECK_THAT(d.Phi(1, 1), WithinAbs(1.0, 1e-15));
  CHECK_THAT(d.Gamma(0, 0), WithinRel(t * t / 2.0, 1e-14));
  CHECK_THAT(d.Gamma(1, 0), WithinRel(t, 1e-14));
}

TEST_CASE("Tustin of a first-order lag equals the bilinear substitution by hand", "[discretize]") {
  // G(s) = 1/(τs + 1) with s = (2/T)(z − 1)/(z + 1):  G(z) = (z + 1)/((2τ/T + 1) z + (1 − 2τ/T)).
  const double tau = 0.02;
  const double t = 0.005;
  const DiscreteStateSpace d = c2d(scalar(-1.0 / tau, 1.0 / tau, 1.0, 0.0), t, Discretization::kTustin);
  const double q = 2.0 * tau / t;
  CHECK_THAT(d.Phi(0, 0), WithinRel((q - 1.0) / (q + 1.0), 1e-14));  // the pole of G(z)
  for (const double omega : {0.0, 3.0, 50.0, 400.0, 1000.0}) {
    const Complex z = std::polar(1.0, omega * t);
    const Complex by_hand = (z + 1.0) / ((q + 1.0) * z + (1.0 - q));
    const Complex h = discrete_frequency_response(d, omega);
    CHECK_THAT(h.real(), WithinAbs(by_hand.real(), 1e-13));
    CHECK_THAT(h.imag(), WithinAbs(by_hand.imag(), 1e-13));
  }
}

TEST_CASE("Tustin with prewarping matches the continuous response at the prewarp frequency", "[discretize]") {
  // A lightly damped notch (the seed's aero stage, ζ 0.06 at 52 rad/s over (s + 52)²) sampled
  // slowly, so that warping is large: with ω_p = 52 rad/s, H(e^{jω_p T}) = C(jω_p) exactly.
  const double w = 52.0;
  const double zeta = 0.06;
  Matrix a(2, 2);  // (s² + 2ζωs + ω²)/(s + w)² = 1 + ((2ζω − 2w)s + ω² − w²)/(s² + 2ws + w²)
  a << 0.0, 1.0, -w * w, -2.0 * w;
  Matrix b(2, 1);
  b << 0.0, 1.0;
  Matrix c(1, 2);
  c << 0.0, 2.0 * zeta * w - 2.0 * w;  // ω = w: the constant term ω² − w² vanishes
  const StateSpace notch = siso(a, b, c, 1.0);
  const double t = 0.02;  // ω_p T = 1.04 rad: strong warping
  const Complex want = continuous_response(notch, w);
  const DiscreteStateSpace warped = c2d(notch, t, Discretization::kTustin, w);
  const Complex got = discrete_frequency_response(warped, w);
  CHECK_THAT(got.real(), WithinAbs(want.real(), 1e-12));
  CHECK_THAT(got.imag(), WithinAbs(want.imag(), 1e-12));
  CHECK_THAT(std::abs(got), WithinAbs(0.06, 1e-12));  // |C(jω)| = ζ·2ω·ω/(2ω²) = ζ at the notch
  // Without prewarping the notch lands elsewhere: at 52 rad/s the response misses the continuous
  // one by more than the notch's whole depth |C(jω)| = 0.06.
  const Complex plain = discrete_frequency_response(c2d(notch, t, Discretization::kTustin), w);
  CHECK(std::abs(plain - want) > 0.06);
}

TEST_CASE("Tustin keeps the DC gain and ZOH is exact at the samples of a step", "[discretize]") {
  const StateSpace lag = scalar(-40.0, 40.0, 1.0, 0.0);
  const DiscreteStateSpace tustin = c2d(lag, 0.01, Discretization::kTustin);
  CHECK_THAT(discrete_frequency_response(tustin, 0.0).real(), WithinRel(1.0, 1e-14));
  // ZOH step: y[k] = 1 − e^{−40 k T}.
  const DiscreteStateSpace zoh = c2d(lag, 0.01, Discretization::kZoh);
  double x = 0.0;
  for (int k = 1; k <= 20; ++k) {
    x = zoh.Phi(0, 0) * x + zoh.Gamma(0, 0);
    CHECK_THAT(x, WithinRel(1.0 - std::exp(-40.0 * 0.01 * k), 1e-13));
  }
}

TEST_CASE("c2d discretises a second input column (the 2-DOF reference path) alongside the first", "[discretize]") {
  StateSpace two = scalar(-2.0, 1.0, 3.0, 0.5);
  two.B.conservativeResize(1, 2);
  two.B(0, 1) = -4.0;
  two.D.conservativeResize(1, 2);
  two.D(0, 1) = 0.75;
  const double t = 0.1;
  const DiscreteStateSpace d = c2d(two, t, Discretization::kZoh);
  CHECK_THAT(d.Gamma(0, 1), WithinRel((std::exp(-2.0 * t) - 1.0) / -2.0 * -4.0, 1e-13));
  CHECK(d.D(0, 1) == 0.75);
}

TEST_CASE("sampled_loop_matrix of a first-order plant under a discrete integrator", "[discretize]") {
  // x' = −a x + b v (v held), e = −x, x_c[k+1] = x_c + T e, v = k_i x_c (ZOH of k_i/s):
  // [x; x_c][k+1] = [[φ, γ k_i], [−T, 1]]·[x; x_c][k], φ = e^{−aT}, γ = b(1 − φ)/a.
  const double a = 5.0, b = 2.0, ki = 30.0, t = 0.01;
  const DiscreteStateSpace c = c2d(scalar(0.0, 1.0, ki, 0.0), t, Discretization::kZoh);
  const Matrix m = sampled_loop_matrix(scalar(-a, b, 1.0, 0.0), c, 1.0);
  const double phi = std::exp(-a * t);
  CHECK_THAT(m(0, 0), WithinRel(phi, 1e-14));
  CHECK_THAT(m(0, 1), WithinRel(b * (1.0 - phi) / a * ki, 1e-13));
  CHECK_THAT(m(1, 0), WithinRel(-t, 1e-14));
  CHECK_THAT(m(1, 1), WithinRel(1.0, 1e-15));
  // The characteristic polynomial z² − (φ + 1) z + φ + γ k_i T: |z|² = φ + γ k_i T for complex roots.
  const double gamma = b * (1.0 - phi) / a;
  CHECK_THAT(largest_eigenvalue_modulus(m), WithinRel(std::sqrt(phi + gamma * ki * t), 1e-12));
}

TEST_CASE("c2d refuses bad sample times and prewarp frequencies", "[discretize]") {
  const StateSpace lag = scalar(-1.0, 1.0, 1.0, 0.0);
  CHECK_THROWS_WITH(c2d(lag, 0.0, Discretization::kZoh), Catch::Contains("sample time T = 0 s"));
  CHECK_THROWS_WITH(c2d(lag, -1.0, Discretization::kTustin), Catch::Contains("must be finite and > 0"));
  CHECK_THROWS_WITH(c2d(lag, 0.1, Discretization::kZoh, 5.0), Catch::Contains("Tustin only"));
  CHECK_THROWS_WITH(c2d(lag, 0.1, Discretization::kTustin, 40.0), Catch::Contains("Nyquist"));
  // A pole at 2/T makes I − A·T/2 singular.
  CHECK_THROWS_WITH(c2d(scalar(20.0, 1.0, 1.0, 0.0), 0.1, Discretization::kTustin), Catch::Contains("singular"));
}
