#include "aero/core/discretize.hpp"

#include "aero/core/lti_response.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace aero {
namespace {

void require_c2d(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument("c2d: " + message);
}

DiscreteStateSpace tustin(const StateSpace& sys, double sample_time_s, double prewarp_rad_per_s) {
  // T' = T, or 2·tan(ω_p T/2)/ω_p so that s = ω_p/tan(ω_p T/2)·(z − 1)/(z + 1) maps jω_p onto e^{jω_p T}.
  const double t_eff = prewarp_rad_per_s > 0.0
                           ? 2.0 * std::tan(0.5 * prewarp_rad_per_s * sample_time_s) / prewarp_rad_per_s
                           : sample_time_s;
  const Eigen::Index n = sys.A.rows();
  const Matrix identity = Matrix::Identity(n, n);
  const Eigen::PartialPivLU<Matrix> lu(identity - 0.5 * t_eff * sys.A);
  require_c2d(n == 0 || std::abs(lu.determinant()) > 0.0,
              fmt::format("Tustin: I - A*T'/2 is singular at T' = {} s (A has an eigenvalue at 2/T')", t_eff));
  const Matrix m = lu.inverse();
  DiscreteStateSpace d;
  d.Phi = m * (identity + 0.5 * t_eff * sys.A);
  d.Gamma = m * sys.B * t_eff;
  d.C = sys.C * m;
  d.D = sys.D + 0.5 * sys.C * d.Gamma;
  d.sample_time_s = sample_time_s;
  return d;
}

}  // namespace

DiscreteStateSpace c2d(const StateSpace& sys, double sample_time_s, Discretization method, double prewarp_rad_per_s) {
  sys.check_dimensions();
  require_c2d(sys.A.allFinite() && sys.B.allFinite() && sys.C.allFinite() && sys.D.allFinite(),
              "the system has a non-finite entry");
  require_c2d(std::isfinite(sample_time_s) && sample_time_s > 0.0,
              fmt::format("sample time T = {} s must be finite and > 0", sample_time_s));
  require_c2d(std::isfinite(prewarp_rad_per_s) && prewarp_rad_per_s >= 0.0,
              fmt::format("prewarp frequency {} rad/s must be finite and >= 0 (0 = none)", prewarp_rad_per_s));
  require_c2d(prewarp_rad_per_s * sample_time_s < std::numbers::pi,
              fmt::format("prewarp frequency {} rad/s must lie below the Nyquist frequency pi/T = {} rad/s",
                          prewarp_rad_per_s, std::numbers::pi / sample_time_s));
  if (method == Discretization::kTustin) return tustin(sys, sample_time_s, prewarp_rad_per_s);
  require_c2d(prewarp_rad_per_s == 0.0, "prewarping applies to Tustin only, not to ZOH");
  const ZohDiscretization zoh = zoh_discretize(sys.A, sys.B, sample_time_s);
  return {zoh.Phi, zoh.Gamma, sys.C, sys.D, sample_time_s};
}

Complex discrete_frequency_response(const DiscreteStateSpace& sys, double omega_rad_per_s, int output, int input) {
  const Eigen::Index n = sys.Phi.rows();
  const Complex z = std::polar(1.0, omega_rad_per_s * sys.sample_time_s);
  const Eigen::MatrixXcd resolvent = z * Eigen::MatrixXcd::Identity(n, n) - sys.Phi.cast<Complex>();
  const Eigen::VectorXcd x = resolvent.partialPivLu().solve(sys.Gamma.col(input).cast<Complex>());
  return (sys.C.row(output).cast<Complex>() * x)(0, 0) + sys.D(output, input);
}

Matrix sampled_loop_matrix(const StateSpace& plant, const DiscreteStateSpace& controller, double feedback_gain) {
  plant.check_dimensions();
  if (plant.n_inputs() != 1 || plant.n_outputs() != 1 || plant.D(0, 0) != 0.0) {
    throw std::invalid_argument("sampled_loop_matrix: the plant must be SISO without feedthrough");
  }
  const ZohDiscretization p = zoh_discretize(plant.A, plant.B, controller.sample_time_s);
  const Eigen::Index np = plant.A.rows();
  const Eigen::Index nc = controller.Phi.rows();
  const double dd = controller.D(0, 0);
  Matrix loop(np + nc, np + nc);
  loop.topLeftCorner(np, np) = p.Phi - feedback_gain * dd * p.Gamma * plant.C;
  loop.topRightCorner(np, nc) = p.Gamma * controller.C.row(0);
  loop.bottomLeftCorner(nc, np) = -feedback_gain * controller.Gamma.col(0) * plant.C;
  loop.bottomRightCorner(nc, nc) = controller.Phi;
  return loop;
}

double largest_eigenvalue_modulus(const Matrix& transition) {
  const Eigen::VectorXcd lambda = transition.eigenvalues();
  return lambda.size() == 0 ? 0.0 : lambda.cwiseAbs().maxCoeff();
}

}  // namespace aero
