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
  positive(w.integral_weight, "integral weight");
  positive(w.input_weight, "input weight");
  non_negative(w.input_noise, "input noise");
  positive(w.state_noise, "state noise");
  positive(w.measurement_noise, "measurement noise");
  non_negative(w.regulator_decay_per_s, "regulator decay rate");
  non_negative(w.observer_decay_per_s, "observer decay rate");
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

/// The regulator on z = [x; x_i], x_i' = r − y; `qx` is Q_x in g's (scaled) coordinates.
RiccatiSolution augmented_regulator(const StateSpace& g, const LqiWeights& w, const Matrix& qx) {
  const Eigen::Index n = g.n_states();
  Matrix a = Matrix::Zero(n + 1, n + 1);
  a.topLeftCorner(n, n) = g.A;
  a.bottomLeftCorner(1, n) = -g.C;
  Matrix b = Matrix::Zero(n + 1, 1);
  b.topRows(n) = g.B;
  Matrix q = Matrix::Zero(n + 1, n + 1);
  q.topLeftCorner(n, n) = w.output_weight * g.C.transpose() * g.C;
  if (qx.size() > 0) q.topLeftCorner(n, n) += qx;
  q(n, n) = w.integral_weight;
  const Matrix shift = w.regulator_decay_per_s * Matrix::Identity(n + 1, n + 1);
  RiccatiSolution s = lqr(a + shift, b, q, Matrix::Constant(1, 1, w.input_weight));
  const Eigen::EigenSolver<Matrix> eig(a - b * s.K, false);
  s.closed_loop_poles.clear();
  for (Eigen::Index i = 0; i <= n; ++i) s.closed_loop_poles.push_back(eig.eigenvalues()[i]);
  return s;
}

Matrix observer_gain(const StateSpace& g, const LqiWeights& w) {
  const Eigen::Index n = g.n_states();
  const double b_scale = g.B.cwiseAbs().maxCoeff();
  Matrix noise = w.input_noise * g.B * g.B.transpose();
  noise += w.state_noise * std::max(w.input_noise, 1.0) * b_scale * b_scale * Matrix::Identity(n, n);
  const Matrix shift = w.observer_decay_per_s * Matrix::Identity(n, n);
  return lqe(g.A + shift, g.C, noise, Matrix::Constant(1, 1, w.measurement_noise));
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
  const Vector d_scale = scaling.size() ? scaling : balancing_scaling(plant);
  const StateSpace g = scaled(plant, d_scale);
  if (w.state_weight.size() > 0 && (w.state_weight.rows() != plant.n_states() || w.state_weight.cols() != plant.n_states() ||
                                    !w.state_weight.allFinite())) {
    throw std::invalid_argument(fmt::format("design_lqi: Q_x is {}x{}, expected {}x{} and finite", w.state_weight.rows(),
                                            w.state_weight.cols(), plant.n_states(), plant.n_states()));
  }
  // x = D·x_b, so xᵀQ_x x = x_bᵀ(D Q_x D)x_b.
  const Matrix qx = w.state_weight.size() ? Matrix(d_scale.asDiagonal() * w.state_weight * d_scale.asDiagonal()) : Matrix();
  const Eigen::Index n = g.n_states();
  LqiDesign d;
  d.regulator = augmented_regulator(g, w, qx);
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

ControllerRealization with_reference_filter(const ControllerRealization& k, const StateSpace& f) {
  f.check_dimensions();
  if (f.n_inputs() != 1 || f.n_outputs() != 1) throw std::invalid_argument("with_reference_filter: the filter must be SISO");
  const StateSpace& c = k.feedback;
  const Eigen::Index n = c.n_states(), nf = f.n_states();
  const Vector br = k.reference_input.size() ? k.reference_input : Vector(Vector::Zero(n));
  const double df = f.D(0, 0), d = c.D(0, 0), dr = k.reference_feedthrough;
  ControllerRealization out;
  StateSpace& g = out.feedback;
  g.A = Matrix::Zero(n + nf, n + nf);
  g.A.topLeftCorner(n, n) = c.A;
  g.A.topRightCorner(n, nf) = (c.B + br) * f.C;
  g.A.bottomRightCorner(nf, nf) = f.A;
  g.B = Matrix::Zero(n + nf, 1);
  g.B.topRows(n) = c.B;
  g.C = Matrix::Zero(1, n + nf);
  g.C.leftCols(n) = c.C;
  g.C.rightCols(nf) = (d + dr) * f.C;
  g.D = c.D;
  out.reference_input = Vector::Zero(n + nf);
  out.reference_input.head(n) = c.B.col(0) * (df - 1.0) + br * df;
  out.reference_input.tail(nf) = f.B.col(0);
  out.reference_feedthrough = d * (df - 1.0) + dr * df;
  return out;
}

StateSpace mode_notch_filter(const StateSpace& plant, double max_damping, double min_w, double max_w) {
  TransferFunction shape{{1.0}, {1.0}};
  bool any = false;
  for (const Mode& m : damp(plant.poles())) {
    if (m.pole.imag() <= 0.0 || !(m.damping_ratio < max_damping) || m.natural_frequency_rad_per_s < min_w ||
        m.natural_frequency_rad_per_s > max_w) {
      continue;
    }
    const double w = m.natural_frequency_rad_per_s;
    shape = series(shape, TransferFunction{{1.0, 2.0 * m.damping_ratio * w, w * w}, {1.0, 2.0 * 0.7 * w, w * w}});
    any = true;
  }
  if (!any) return StateSpace{Matrix(0, 0), Matrix(0, 1), Matrix(1, 0), Matrix::Constant(1, 1, 1.0), {}, {}, {}};
  return to_state_space(shape);
}

}  // namespace aero
