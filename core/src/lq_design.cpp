#include "aero/core/lq_design.hpp"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

// SLICOT 5.0 TB01ID: balances [A B; C 0] by a diagonal similarity D (A ← D⁻¹AD, B ← D⁻¹B, C ← CD).
extern "C" void tb01id_(const char* job, const int* n, const int* m, const int* p, double* maxred, double* a,
                        const int* lda, double* b, const int* ldb, double* c, const int* ldc, double* scale, int* info,
                        std::size_t);

namespace aero {
namespace {

/// The plant in the coordinates x = D·x_b: A_b = D⁻¹AD, B_b = D⁻¹B, C_b = CD.
StateSpace scaled(const StateSpace& g, const Vector& d) {
  StateSpace out = g;
  out.A = d.cwiseInverse().asDiagonal() * g.A * d.asDiagonal();
  out.B = d.cwiseInverse().asDiagonal() * g.B;
  out.C = g.C * d.asDiagonal();
  return out;
}

void check_weights(const LqiWeights& w) {
  const auto positive = [](double x, const char* what) {
    if (!(std::isfinite(x) && x > 0.0)) throw std::invalid_argument(fmt::format("design_lqi: {} = {} must be > 0", what, x));
  };
  const auto non_negative = [](double x, const char* what) {
    if (!(std::isfinite(x) && x >= 0.0)) {
      throw std::invalid_argument(fmt::format("design_lqi: {} = {} must be >= 0", what, x));
    }
  };
  non_negative(w.output_weight, "output weight");
  non_negative(w.state_weight, "state weight");
  positive(w.integral_weight, "integral weight");
  positive(w.input_weight, "input weight");
  non_negative(w.input_noise, "input noise");
  positive(w.state_noise, "state noise");
  positive(w.measurement_noise, "measurement noise");
}

void check_plant(const StateSpace& g) {
  g.check_dimensions();
  if (g.n_inputs() != 1 || g.n_outputs() != 1) {
    throw std::invalid_argument(
        fmt::format("design_lqi: the plant must be SISO, it has {} inputs and {} outputs", g.n_inputs(), g.n_outputs()));
  }
  if (g.n_states() == 0) throw std::invalid_argument("design_lqi: the plant has no states");
  if (g.D(0, 0) != 0.0) throw std::invalid_argument("design_lqi: the plant has a direct feedthrough D != 0");
}

/// The regulator on z = [x; x_i], x_i' = r − y.
RiccatiSolution augmented_regulator(const StateSpace& g, const LqiWeights& w) {
  const Eigen::Index n = g.n_states();
  Matrix a = Matrix::Zero(n + 1, n + 1);
  a.topLeftCorner(n, n) = g.A;
  a.bottomLeftCorner(1, n) = -g.C;
  Matrix b = Matrix::Zero(n + 1, 1);
  b.topRows(n) = g.B;
  Matrix q = Matrix::Zero(n + 1, n + 1);
  q.topLeftCorner(n, n) = w.output_weight * g.C.transpose() * g.C + w.state_weight * Matrix::Identity(n, n);
  q(n, n) = w.integral_weight;
  return lqr(a, b, q, Matrix::Constant(1, 1, w.input_weight));
}

Matrix observer_gain(const StateSpace& g, const LqiWeights& w) {
  const Eigen::Index n = g.n_states();
  const double b_scale = g.B.cwiseAbs().maxCoeff();
  Matrix noise = w.input_noise * g.B * g.B.transpose();
  noise += w.state_noise * std::max(w.input_noise, 1.0) * b_scale * b_scale * Matrix::Identity(n, n);
  return lqe(g.A, g.C, noise, Matrix::Constant(1, 1, w.measurement_noise));
}

}  // namespace

Vector balancing_scaling(const StateSpace& plant) {
  plant.check_dimensions();
  StateSpace g = plant;
  const int n = g.n_states(), m = g.n_inputs(), p = g.n_outputs();
  double maxred = 0.0;  // SLICOT's default, 10
  Vector scale(n);
  int info = 0;
  tb01id_("A", &n, &m, &p, &maxred, g.A.data(), &n, g.B.data(), &n, g.C.data(), &p, scale.data(), &info, 1);
  if (info != 0) throw std::logic_error(fmt::format("balancing_scaling: TB01ID rejected argument {}", -info));
  return scale;
}

LqiDesign design_lqi(const StateSpace& plant, const LqiWeights& w, const Vector& scaling) {
  check_plant(plant);
  check_weights(w);
  if (scaling.size() != 0 && (scaling.size() != plant.n_states() || !(scaling.array() > 0.0).all())) {
    throw std::invalid_argument(fmt::format("design_lqi: the state scaling has {} entries for {} states, or one <= 0",
                                            scaling.size(), plant.n_states()));
  }
  const StateSpace g = scaled(plant, scaling.size() ? scaling : balancing_scaling(plant));
  const Eigen::Index n = g.n_states();
  LqiDesign d;
  d.regulator = augmented_regulator(g, w);
  d.observer_gain = observer_gain(g, w);
  const Matrix kx = d.regulator.K.leftCols(n);
  const double ki = d.regulator.K(0, n);
  const Matrix& l = d.observer_gain;
  const Eigen::EigenSolver<Matrix> eig(g.A - l * g.C, false);
  for (Eigen::Index i = 0; i < n; ++i) d.observer_poles.push_back(eig.eigenvalues()[i]);

  StateSpace& c = d.controller.feedback;
  c.A = Matrix::Zero(n + 1, n + 1);
  c.A.topLeftCorner(n, n) = g.A - g.B * kx - l * g.C;
  c.A.topRightCorner(n, 1) = -g.B * ki;
  c.B = Matrix::Zero(n + 1, 1);
  c.B.topRows(n) = -l;
  c.B(n, 0) = 1.0;
  c.C = Matrix::Zero(1, n + 1);
  c.C.leftCols(n) = -kx;
  c.C(0, n) = -ki;
  c.D = Matrix::Zero(1, 1);
  if (w.reference_to_observer) {
    d.controller.reference_input = Vector::Zero(n + 1);
    d.controller.reference_input.head(n) = l.col(0);
  }
  return d;
}

}  // namespace aero
