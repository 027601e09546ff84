#include "aero/core/controllers.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace aero {
namespace {

void require_finite(double x, const char* what) {
  if (!std::isfinite(x)) throw std::invalid_argument(fmt::format("controller: {} = {} is not finite", what, x));
}

void require_positive(double x, const char* what) {
  require_finite(x, what);
  if (x <= 0.0) throw std::invalid_argument(fmt::format("controller: {} = {} must be > 0", what, x));
}

TransferFunction notch_shape(const NotchStage& s) {
  require_finite(s.damping, "notch damping");
  require_positive(s.frequency_rad_per_s, "notch frequency");
  require_positive(s.pole_rad_per_s, "notch pole");
  const double w = s.frequency_rad_per_s;
  const double p = s.pole_rad_per_s;
  return {{1.0, 2.0 * s.damping * w, w * w}, {1.0, 2.0 * p, p * p}};
}

void require_shape(const Matrix& m, Eigen::Index rows, Eigen::Index cols, const char* what) {
  if (m.rows() != rows || m.cols() != cols) {
    throw std::invalid_argument(
        fmt::format("controller: {} is {}x{}, expected {}x{}", what, m.rows(), m.cols(), rows, cols));
  }
  if (!m.allFinite()) throw std::invalid_argument(fmt::format("controller: {} has a non-finite entry", what));
}

}  // namespace

TransferFunction ControllerRealization::reference_transfer_function() const {
  if (reference_input.size() == 0) return {{reference_feedthrough}, {1.0}};
  StateSpace r = feedback;
  r.B = reference_input;
  r.D = Matrix::Constant(1, 1, reference_feedthrough);
  return r.to_transfer_function();
}

ControllerRealization state_space_controller(double gain, const Matrix& a, const Matrix& b, const Matrix& c, double d,
                                             const Matrix& br, double dr) {
  require_finite(gain, "gain");
  require_finite(d, "D");
  require_finite(dr, "D_r");
  const Eigen::Index n = a.rows();
  require_shape(a, n, n, "A");
  require_shape(b, n, 1, "B");
  require_shape(c, 1, n, "C");
  if (br.size() > 0) require_shape(br, n, 1, "B_r");
  ControllerRealization out;
  out.feedback.A = a;
  out.feedback.B = b;
  out.feedback.C = gain * c;
  out.feedback.D = Matrix::Constant(1, 1, gain * d);
  out.reference_input = br.size() > 0 ? Vector(br.col(0)) : Vector();
  out.reference_feedthrough = gain * dr;
  // B_r acts through C, already scaled by K.
  return out;
}

TransferFunction pid_controller(double gain, const PidGains& g) {
  require_finite(gain, "gain");
  require_finite(g.kp, "kp");
  require_finite(g.ki_per_s, "ki");
  require_finite(g.kd_s, "kd");
  require_positive(g.filter_rad_per_s, "derivative filter");
  const double n = g.filter_rad_per_s;
  return {{gain * (g.kp + g.kd_s * n), gain * (g.kp * n + g.ki_per_s), gain * g.ki_per_s * n}, {1.0, n, 0.0}};
}

TransferFunction pid_pd_controller(double gain, const PidGains& pid, const PdGains& pd) {
  require_finite(pd.kp, "pd kp");
  require_finite(pd.kd_s, "pd kd");
  require_positive(pd.filter_rad_per_s, "pd derivative filter");
  const double n = pd.filter_rad_per_s;
  const TransferFunction second{{pd.kp + pd.kd_s * n, pd.kp * n}, {1.0, n}};
  return series(pid_controller(gain, pid), second);
}

TransferFunction notch_controller(double gain, const NotchStage& stage) {
  require_finite(gain, "gain");
  TransferFunction c = notch_shape(stage);
  for (double& b : c.num) b *= gain;
  return c;
}

TransferFunction double_notch_controller(double gain, const NotchStage& first, const NotchStage& second) {
  return series(notch_controller(gain, first), notch_shape(second));
}

}  // namespace aero
