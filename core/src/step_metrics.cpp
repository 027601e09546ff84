#include "aero/core/step_metrics.hpp"
#include "source_helpers.hpp"

#include "aero/core/lti_response.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>

namespace aero {

namespace {


double sign_of(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

StepInfo all_nan() {
  return {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
}

// ---- Sampled data: the piecewise-linear interpolant of (t_k, y_k). ---------------------------------

struct Crossing {
  double t{kNaN};
  std::size_t index{0};  // first sample at or past the level
  bool found{false};
};

// First time the normalised response σ(y − y_init) reaches `level_abs` (= level·|Δy|).
Crossing first_crossing_sampled(const std::vector<double>& t, const std::vector<double>& y, double y_init,
                                double sigma, double level_abs) {
  Crossing c;
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double v = sigma * (y[k] - y_init);
    if (v >= level_abs) {
      c.found = true;
      c.index = k;
      if (k == 0) {
        c.t = t[0];
      } else {
        const double v0 = sigma * (y[k - 1] - y_init);
        c.t = t[k - 1] + (level_abs - v0) / (v - v0) * (t[k] - t[k - 1]);
      }
      return c;
    }
  }
  return c;
}

// First T with |y − y_final| ≤ band for all t ≥ T, on the interpolant; NaN if the last sample is
// still outside the band.
double settling_sampled(const std::vector<double>& t, const std::vector<double>& y, double y_final, double band) {
  std::size_t last_out = y.size();  // none
  for (std::size_t k = y.size(); k-- > 0;) {
    if (std::abs(y[k] - y_final) > band) {
      last_out = k;
      break;
    }
  }
  if (last_out == y.size()) return t[0];
  if (last_out == y.size() - 1) return kNaN;
  const std::size_t k = last_out;
  const double u0 = y[k] - y_final;
  const double u1 = y[k + 1] - y_final;
  const double target = sign_of(u0) * band;
  return t[k] + (target - u0) / (u1 - u0) * (t[k + 1] - t[k]);
}

StepInfo stepinfo_sampled(const std::vector<double>& t, const std::vector<double>& y, double y_final, double y_init,
                          const StepInfoOptions& options) {
  StepInfo info = all_nan();
  info.SteadyStateValue = y_final;
  const double dy = y_final - y_init;

  std::size_t peak_index = 0;
  double e_max = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (std::abs(y[k] - y_init) > std::abs(y[peak_index] - y_init)) peak_index = k;
    e_max = std::max(e_max, std::abs(y[k] - y_final));
  }
  info.Peak = std::abs(y[peak_index] - y_init);
  info.PeakTime = t[peak_index];
  info.TransientTime = settling_sampled(t, y, y_final, options.settling_time_threshold * e_max);
  if (dy == 0.0) return info;  // nothing to normalise by: the relative characteristics are undefined

  const double sigma = sign_of(dy);
  const double abs_dy = std::abs(dy);
  double yn_max = -kInf;
  double yn_min = kInf;
  for (double v : y) {
    const double yn = (v - y_init) / dy;
    yn_max = std::max(yn_max, yn);
    yn_min = std::min(yn_min, yn);
  }
  info.Overshoot = std::max(0.0, 100.0 * (yn_max - 1.0));
  info.Undershoot = std::max(0.0, -100.0 * yn_min);
  info.SettlingTime = settling_sampled(t, y, y_final, options.settling_time_threshold * abs_dy);

  const Crossing low = first_crossing_sampled(t, y, y_init, sigma, options.rise_time_low * abs_dy);
  const Crossing high = first_crossing_sampled(t, y, y_init, sigma, options.rise_time_high * abs_dy);
  if (high.found) {
    info.RiseTime = high.t - low.t;
    // The interpolant at t_high sits exactly on the level; then every sample from there on.
    double lo = y_init + options.rise_time_high * dy;
    double hi = lo;
    for (std::size_t k = high.index; k < y.size(); ++k) {
      lo = std::min(lo, y[k]);
      hi = std::max(hi, y[k]);
    }
    info.SettlingMin = lo;
    info.SettlingMax = hi;
  }
  return info;
}

// ---- Models: the exact continuous-time response. ----------------------------------------------------

// Unit-step response of one SISO channel (balanced realisation) sampled on t_k = k·dt, with the
// exact value and slope at any t from the nearest earlier sample: x(t) = Φ(τ)x_k + Γ(τ), τ = t − t_k.
class ExactStep {
 public:
  ExactStep(const StateSpace& channel, double t_end, double dt)
      : sys_(channel),
        a_(channel.A),
        b_(channel.B.col(0)),
        c_(channel.C.row(0)),
        d_(channel.D(0, 0)),
        dt_(dt),
        step_(zoh_discretize(channel, dt)) {
    const auto n_samples = static_cast<std::size_t>(std::ceil(t_end / dt)) + 1;
    t_.resize(n_samples);
    y_.resize(n_samples);
    ydot_.resize(n_samples);
    Vector x = Vector::Zero(a_.rows());
    for (std::size_t k = 0; k < n_samples; ++k) {
      if (k % kCheckpointEvery == 0) checkpoints_.push_back(x);
      t_[k] = static_cast<double>(k) * dt_;
      y_[k] = c_.dot(x) + d_;
      ydot_[k] = c_.dot(a_ * x + b_);
      x = step_.Phi * x + step_.Gamma.col(0);
    }
  }

  [[nodiscard]] std::size_t size() const { return t_.size(); }
  [[nodiscard]] const std::vector<double>& t() const { return t_; }
  [[nodiscard]] const std::vector<double>& y() const { return y_; }
  [[nodiscard]] const std::vector<double>& ydot() const { return ydot_; }

  // Exact y(t) and ẏ(t⁺) at any t in [0, t_end].
  [[nodiscard]] std::pair<double, double> at(double t) const {
    const Vector x = state_at(t);
    return {c_.dot(x) + d_, c_.dot(a_ * x + b_)};
  }
  [[nodiscard]] double y_at(double t) const { return at(t).first; }
  [[nodiscard]] double ydot_at(double t) const { return at(t).second; }

 private:
  static constexpr std::size_t kCheckpointEvery = 64;

  [[nodiscard]] Vector state_at(double t) const {
    auto k = static_cast<std::size_t>(std::floor(t / dt_));
    k = std::min(k, t_.size() - 1);
    Vector x = checkpoints_[k / kCheckpointEvery];
    for (std::size_t j = (k / kCheckpointEvery) * kCheckpointEvery; j < k; ++j) x = step_.Phi * x + step_.Gamma.col(0);
    const double tau = t - t_[k];
    if (tau > 0.0) {
      const ZohDiscretization part = zoh_discretize(sys_, tau);
      x = part.Phi * x + part.Gamma.col(0);
    }
    return x;
  }

  StateSpace sys_;
  Matrix a_;
  Vector b_;
  Eigen::RowVectorXd c_;
  double d_;
  double dt_;
  ZohDiscretization step_;
  std::vector<double> t_, y_, ydot_;
  std::vector<Vector> checkpoints_;
};

// Root of f on [a, b] where f(a) and f(b) differ in sign (f(a) < 0 ≤ f(b) or the reverse), by
// bisection down to adjacent doubles.
template <typename F>
double bisect(F&& f, double a, double b) {
  const bool a_negative = f(a) < 0.0;
  for (int iter = 0; iter < 200; ++iter) {
    const double m = 0.5 * (a + b);
    if (m <= a || m >= b) break;
    if ((f(m) < 0.0) == a_negative) {
      a = m;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

struct Extremum {
  double t{kNaN};
  double y{kNaN};
};

class ModelAnalysis {
 public:
  explicit ModelAnalysis(const ExactStep& r) : r_(r) {}

  // The exact extremum of σ·y near sample j (j ≥ the first sample at or after t_min), searched in
  // [max(t_{j−1}, t_min), t_{j+1}] as the zero of σ·ẏ; the sample itself if ẏ does not change sign.
  [[nodiscard]] Extremum refine(std::size_t j, double sigma, double t_min) const {
    const auto& t = r_.t();
    const std::size_t last = r_.size() - 1;
    const double tj = std::max(t[j], t_min);
    Extremum best{tj, r_.y_at(tj)};
    const auto slope = [&](double s) { return sigma * r_.ydot_at(s); };
    // At sample times the propagated slopes are already known (equal to the exact ones to rounding).
    const auto slope_near = [&](double s, std::size_t k) { return s == t[k] ? sigma * r_.ydot()[k] : slope(s); };
    const double sj = slope_near(tj, j);
    double a = tj;
    double b = tj;
    if (sj > 0.0) {
      if (j == last) return best;
      b = t[j + 1];
      if (slope_near(b, j + 1) > 0.0) return best;
    } else if (sj < 0.0) {
      if (j == 0) return best;
      a = std::max(t[j - 1], t_min);
      if (a >= tj || slope_near(a, j - 1) < 0.0) return best;
    } else {
      return best;
    }
    const double te = bisect(slope, a, b);
    const double ye = r_.y_at(te);
    if (sigma * ye > sigma * best.y) best = {te, ye};
    return best;
  }

  // How far the true extremum near sample k can exceed the sample: (Δt²/8)·|ÿ| ≈ |Δ²y_k|/8, taken
  // with a factor 8 to spare.
  [[nodiscard]] double slack(std::size_t k) const {
    const auto& y = r_.y();
    if (k == 0 || k + 1 >= y.size()) return 0.0;
    return std::abs(y[k + 1] - 2.0 * y[k] + y[k - 1]);
  }

  // Global maximum of σ·y over t ≥ t_min (t_min ≤ the horizon), including t_min itself.
  [[nodiscard]] Extremum global_max(double sigma, double t_min) const {
    const auto& t = r_.t();
    const auto& y = r_.y();
    const std::size_t n = r_.size();
    std::size_t k0 = 0;
    while (k0 < n && t[k0] < t_min) ++k0;
    Extremum best{t_min, r_.y_at(t_min)};
    if (k0 == n) return best;
    double v_best = -kInf;
    for (std::size_t k = k0; k < n; ++k) v_best = std::max(v_best, sigma * y[k]);
    std::vector<std::size_t> candidates;
    for (std::size_t k = k0; k < n; ++k) {
      const double v = sigma * y[k];
      const bool left_ok = k == k0 || v >= sigma * y[k - 1];
      const bool right_ok = k + 1 == n || v >= sigma * y[k + 1];
      if (left_ok && right_ok && v + slack(k) >= v_best) candidates.push_back(k);
    }
    std::sort(candidates.begin(), candidates.end(),
              [&](std::size_t p, std::size_t q) { return sigma * y[p] > sigma * y[q]; });
    if (candidates.size() > kMaxCandidates) candidates.resize(kMaxCandidates);
    for (std::size_t k : candidates) {
      const Extremum e = refine(k, sigma, t_min);
      if (sigma * e.y > sigma * best.y || (sigma * e.y == sigma * best.y && e.t < best.t)) best = e;
    }
    return best;
  }

  // First time σ(y − y_init) reaches level_abs; NaN if it never does within the horizon.
  [[nodiscard]] double first_crossing(double y_init, double sigma, double level_abs) const {
    const auto& y = r_.y();
    const auto& t = r_.t();
    for (std::size_t k = 0; k < y.size(); ++k) {
      if (sigma * (y[k] - y_init) >= level_abs) {
        if (k == 0) return t[0];
        return bisect([&](double s) { return sigma * (r_.y_at(s) - y_init) - level_abs; }, t[k - 1], t[k]);
      }
    }
    return kNaN;
  }

  // First T with |y − y_final| ≤ band for all t ≥ T (the caller guarantees the tail beyond the
  // horizon is inside the band). Exits between samples are caught by refining every late local
  // extremum of |y − y_final| that comes within its interpolation slack of the band.
  [[nodiscard]] double settling(double y_final, double band) const {
    const auto& y = r_.y();
    const auto& t = r_.t();
    const std::size_t n = r_.size();
    const auto err = [&](std::size_t k) { return std::abs(y[k] - y_final); };
    std::size_t last_out = n;
    for (std::size_t k = n; k-- > 0;) {
      if (err(k) > band) {
        last_out = k;
        break;
      }
    }
    if (last_out == n - 1) return kNaN;
    const std::size_t first_in = last_out == n ? 0 : last_out + 1;
    // Latest excursion between in-band samples, scanning back from the end.
    for (std::size_t j = n - 1; j > first_in; --j) {
      const bool local_max = err(j) >= err(j - 1) && (j + 1 == n || err(j) >= err(j + 1));
      if (!local_max || err(j) + slack(j) <= band) continue;
      const double sigma = sign_of(y[j] - y_final);
      const Extremum e = refine(j, sigma, t[j - 1]);
      if (std::abs(e.y - y_final) > band) {
        const double t_end = j + 1 < n ? t[j + 1] : t[j];
        return bisect([&](double s) { return sigma * (r_.y_at(s) - y_final) - band; }, e.t, t_end);
      }
    }
    if (last_out == n) return 0.0;
    const double sigma = sign_of(y[last_out] - y_final);
    return bisect([&](double s) { return sigma * (r_.y_at(s) - y_final) - band; }, t[last_out], t[last_out + 1]);
  }

 private:
  static constexpr std::size_t kMaxCandidates = 16;
  const ExactStep& r_;
};

StepInfo unstable_info() {
  StepInfo info = all_nan();
  info.Peak = kInf;
  info.PeakTime = kInf;
  return info;
}

// The modes of the step error e(t) = y(t) − y_final = Σ_j r_j e^{λ_j t} of a Hurwitz channel, when the
// eigenvector matrix is well conditioned (cond V < 1e8; not for defective or nearly defective A).
struct ModalTail {
  bool available{false};
  std::vector<Complex> lambda;
  std::vector<double> residue;  // |r_j|
};

ModalTail modal_tail(const StateSpace& ch) {
  ModalTail m;
  if (ch.A.rows() == 0) return m;
  const Eigen::EigenSolver<Matrix> eig(ch.A);
  if (eig.info() != Eigen::Success) return m;
  const Eigen::MatrixXcd v = eig.eigenvectors();
  const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(v);
  const auto& sv = svd.singularValues();
  if (!(sv(sv.size() - 1) > 1e-8 * sv(0))) return m;
  // e(t) = −C e^{At} A⁻¹B = −Σ_j (C v_j)(V⁻¹A⁻¹B)_j e^{λ_j t}.
  const Vector z0 = ch.A.partialPivLu().solve(Vector(ch.B.col(0)));
  const Eigen::VectorXcd w = v.partialPivLu().solve(z0.cast<Complex>());
  const Eigen::RowVectorXcd cv = ch.C.row(0).cast<Complex>() * v;
  for (Eigen::Index j = 0; j < w.size(); ++j) {
    m.lambda.push_back(eig.eigenvalues()[j]);
    m.residue.push_back(std::abs(cv[j] * w[j]));
  }
  m.available = true;
  return m;
}

// True if, from T on, the error e(t) provably keeps one sign, so that no extremum beyond y_final can
// come after T and a response seen approaching y_final may stop there (the 0.1 % relaxation). Modes
// with |r_j| ≤ negligible are left out. Certified when the slowest remaining mode is a single real
// one, d, whose term already outweighs all the others at T: |r_d|e^{λ_d T} > Σ_{j≠d}|r_j|e^{Re λ_j T}.
// Every other mode decays at least as fast, so the inequality holds for all t ≥ T. Without a modal
// decomposition (defective A) the tail is assumed one-signed, as before this rule existed.
bool tail_one_signed(const ModalTail& m, double t, double negligible) {
  if (!m.available) return true;
  std::size_t d = m.lambda.size();
  for (std::size_t j = 0; j < m.lambda.size(); ++j) {
    if (m.residue[j] <= negligible) continue;
    if (d == m.lambda.size() || m.lambda[j].real() > m.lambda[d].real()) d = j;
  }
  if (d == m.lambda.size()) return true;
  const double rate = m.lambda[d].real();
  double others = 0.0;
  for (std::size_t j = 0; j < m.lambda.size(); ++j) {
    if (j == d || m.residue[j] <= negligible) continue;
    // A second mode as slow as d (a complex pair, a repeated rate) can turn the sign forever.
    if (m.lambda[j].real() >= rate - 1e-9 * std::abs(rate)) return false;
    others += m.residue[j] * std::exp(m.lambda[j].real() * t);
  }
  if (m.lambda[d].imag() != 0.0) return false;
  return m.residue[d] * std::exp(rate * t) > others;
}

// Grid spacing: ~60 samples per period of the fastest mode, at least 4000 samples over the horizon,
// at most 10⁶.
double grid_step(double horizon, double omega_max) {
  double dt = horizon / 4000.0;
  if (omega_max > 0.0) dt = std::min(dt, 0.1 / omega_max);
  return std::max(dt, horizon / 1e6);
}

}  // namespace

void validate(const StepInfoOptions& options) {
  const double lo = options.rise_time_low;
  const double hi = options.rise_time_high;
  const double st = options.settling_time_threshold;
  require(std::isfinite(lo) && std::isfinite(hi) && lo >= 0.0 && lo < hi && hi <= 1.0,
          fmt::format("stepinfo: rise-time limits [{}, {}] must satisfy 0 ≤ low < high ≤ 1 (MATLAB's RiseTimeLimits)",
                      lo, hi));
  require(std::isfinite(st) && st > 0.0 && st < 1.0,
          fmt::format("stepinfo: settling-time threshold {} must satisfy 0 < threshold < 1 (MATLAB's "
                      "SettlingTimeThreshold)",
                      st));
}

StepInfo stepinfo(const std::vector<double>& t, const std::vector<double>& y, std::optional<double> y_final,
                  std::optional<double> y_init, const StepInfoOptions& options) {
  validate(options);
  require(t.size() == y.size(),
          fmt::format("stepinfo: t has {} samples but y has {}; they must match", t.size(), y.size()));
  require(t.size() >= 2, fmt::format("stepinfo: need at least 2 samples, got {}", t.size()));
  for (std::size_t k = 0; k < t.size(); ++k) {
    require(std::isfinite(t[k]), fmt::format("stepinfo: t[{}] = {} is not finite", k, t[k]));
    require(std::isfinite(y[k]), fmt::format("stepinfo: y[{}] = {} is not finite", k, y[k]));
    if (k > 0) {
      require(t[k] > t[k - 1], fmt::format("stepinfo: t must be strictly increasing, but t[{}] = {} ≤ t[{}] = {}", k,
                                           t[k], k - 1, t[k - 1]));
    }
  }
  const double yf = y_final.value_or(y.back());
  const double yi = y_init.value_or(0.0);
  require(std::isfinite(yf), fmt::format("stepinfo: y_final = {} is not finite", yf));
  require(std::isfinite(yi), fmt::format("stepinfo: y_init = {} is not finite", yi));
  return stepinfo_sampled(t, y, yf, yi, options);
}

StepInfo stepinfo(const TransferFunction& g, const StepInfoOptions& options) {
  validate(options);
  return stepinfo(to_state_space(g), options, 0, 0);
}

StepInfo stepinfo(const StateSpace& sys, const StepInfoOptions& options, int output, int input) {
  validate(options);
  require(output >= 0 && output < sys.n_outputs(),
          fmt::format("stepinfo: output index {} is out of range; the system has {} output(s)", output,
                      sys.n_outputs()));
  require(input >= 0 && input < sys.n_inputs(),
          fmt::format("stepinfo: input index {} is out of range; the system has {} input(s)", input, sys.n_inputs()));
  require(sys.A.rows() == sys.A.cols() && sys.B.rows() == sys.A.rows() && sys.C.cols() == sys.A.rows() &&
              sys.D.rows() == sys.C.rows() && sys.D.cols() == sys.B.cols(),
          "stepinfo: the state-space matrices do not fit together");
  require(sys.A.allFinite() && sys.B.allFinite() && sys.C.allFinite() && sys.D.allFinite(),
          "stepinfo: the state-space matrices contain NaN or Inf");

  StateSpace siso;
  siso.A = sys.A;
  siso.B = sys.B.col(input);
  siso.C = sys.C.row(output);
  siso.D = Matrix::Constant(1, 1, sys.D(output, input));
  const StateSpace ch = balanced_realization(siso);
  if (!is_asymptotically_stable(ch)) return unstable_info();

  const Eigen::Index n = ch.A.rows();
  const double d = ch.D(0, 0);
  const double y_init = 0.0;  // MATLAB: the model is at rest before the step
  const double y_final = n == 0 ? d : d - ch.C.row(0).dot(ch.A.partialPivLu().solve(Vector(ch.B.col(0))));
  const double dy = y_final - y_init;
  const double st = options.settling_time_threshold;

  double omega_max = 0.0;
  double slowest = kInf;
  if (n > 0) {
    const Eigen::ComplexSchur<Matrix> schur(ch.A, /*computeU=*/false);
    for (const Complex& l : Eigen::VectorXcd(schur.matrixT().diagonal())) {
      omega_max = std::max(omega_max, std::abs(l));
      slowest = std::min(slowest, std::abs(l.real()));
    }
  }

  // The horizon T must be long enough that nothing after it can change a result. With b(T) the
  // certified bound on sup_{t≥T} |y − y_final| (step_settling_bound), that needs
  //   b(T) ≤ ST·|Δy| and ≤ ST·e_max        no band exit after T (SettlingTime, TransientTime);
  //   b(T) ≤ max_{[0,T]} y − y_final         the maximum (Peak, Overshoot, SettlingMax) is inside;
  //   b(T) ≤ y_final − min_{[t_high,T]} y    likewise SettlingMin (mirrored for a negative step).
  // A response that approaches y_final without an extremum has no finite such T; there the last
  // two are relaxed to 0.1 % of the step (MATLAB's horizon dependence, 7 τ for a first order) —
  // but only once the tail is certified one-signed (tail_one_signed): then nothing after T can pass
  // y_final. Otherwise a slow mode (however slow, e.g. a nearly cancelled pole behind a fast one)
  // can still carry the response past y_final, and the relaxation is only to the negligible level
  // 1e-6 of the step: a mode that small moves Overshoot by less than its last printed digit (1e-4 %).
  // The extrema are known only after sampling, so the horizon is grown until it is consistent.
  const double e0 = std::abs(d - y_final);
  const ModalTail tail = modal_tail(ch);
  const double negligible = 1e-6 * std::max(std::abs(dy), e0);
  double tol_settle = kInf;
  for (double s : {std::abs(dy), e0}) {
    if (s > 0.0) tol_settle = std::min(tol_settle, st * s);
  }
  const auto horizon_for = [&](double tol) {
    double h = (n > 0 && std::isfinite(tol) && tol > 0.0) ? step_settling_bound(ch, tol) : 0.0;
    if (h == 0.0) h = n > 0 ? 7.0 / slowest : 1.0;
    return h;
  };
  const double sigma_step = dy < 0.0 ? -1.0 : 1.0;
  const double rise_level = y_init + options.rise_time_high * dy;
  double horizon = horizon_for(tol_settle);
  std::unique_ptr<ExactStep> response;
  for (int pass = 0; pass < 12; ++pass) {
    response = std::make_unique<ExactStep>(ch, horizon, grid_step(horizon, omega_max));
    const auto& ys = response->y();
    double e_max = 0.0;
    double y_hi = -kInf;
    double y_lo = kInf;
    bool risen = false;
    for (double v : ys) {
      e_max = std::max(e_max, std::abs(v - y_final));
      risen = risen || sigma_step * (v - rise_level) >= 0.0;
      y_hi = std::max(y_hi, v);
      if (risen || dy == 0.0) y_lo = std::min(y_lo, v);
    }
    double floor = 1e-3 * (dy != 0.0 ? std::abs(dy) : std::max(e0, e_max));
    if (!tail_one_signed(tail, horizon, negligible)) floor = std::min(floor, std::max(negligible, 1e-6 * e_max));
    double need = tol_settle;
    if (e_max > 0.0) need = std::min(need, st * e_max);
    if (floor > 0.0) {
      need = std::min(need, std::max(floor, y_hi - y_final));
      if (std::isfinite(y_lo)) need = std::min(need, std::max(floor, y_final - y_lo));
    }
    const double wanted = horizon_for(need);
    if (wanted <= horizon) break;
    horizon = wanted;
  }
  const ModelAnalysis analysis(*response);

  StepInfo info = all_nan();
  info.SteadyStateValue = y_final;
  const Extremum y_max = analysis.global_max(+1.0, 0.0);
  const Extremum y_min = analysis.global_max(-1.0, 0.0);
  if (y_max.y - y_init >= y_init - y_min.y) {
    info.Peak = y_max.y - y_init;
    info.PeakTime = y_max.t;
  } else {
    info.Peak = y_init - y_min.y;
    info.PeakTime = y_min.t;
  }
  const double e_max = std::max(std::abs(y_max.y - y_final), std::abs(y_min.y - y_final));
  info.TransientTime = analysis.settling(y_final, st * e_max);
  if (dy == 0.0) return info;

  const double sigma = sign_of(dy);
  const double abs_dy = std::abs(dy);
  const double yn_max = ((sigma > 0 ? y_max.y : y_min.y) - y_init) / dy;
  const double yn_min = ((sigma > 0 ? y_min.y : y_max.y) - y_init) / dy;
  info.Overshoot = std::max(0.0, 100.0 * (yn_max - 1.0));
  info.Undershoot = std::max(0.0, -100.0 * yn_min);
  info.SettlingTime = analysis.settling(y_final, st * abs_dy);

  const double t_low = analysis.first_crossing(y_init, sigma, options.rise_time_low * abs_dy);
  const double t_high = analysis.first_crossing(y_init, sigma, options.rise_time_high * abs_dy);
  if (std::isfinite(t_high)) {
    info.RiseTime = t_high - t_low;
    info.SettlingMin = analysis.global_max(-1.0, t_high).y;
    info.SettlingMax = analysis.global_max(+1.0, t_high).y;
  }
  return info;
}

// ---- Discrete time and lsiminfo ---------------------------------------------------------------------

namespace {

StateSpace checked_channel(const StateSpace& sys, int output, int input, const char* who) {
  require(output >= 0 && output < sys.n_outputs(),
          fmt::format("{}: output index {} is out of range; the system has {} output(s)", who, output, sys.n_outputs()));
  require(input >= 0 && input < sys.n_inputs(),
          fmt::format("{}: input index {} is out of range; the system has {} input(s)", who, input, sys.n_inputs()));
  require(sys.A.rows() == sys.A.cols() && sys.B.rows() == sys.A.rows() && sys.C.cols() == sys.A.rows() &&
              sys.D.rows() == sys.C.rows() && sys.D.cols() == sys.B.cols(),
          fmt::format("{}: the state-space matrices do not fit together", who));
  require(sys.A.allFinite() && sys.B.allFinite() && sys.C.allFinite() && sys.D.allFinite(),
          fmt::format("{}: the state-space matrices contain NaN or Inf", who));
  StateSpace siso;
  siso.A = sys.A;
  siso.B = sys.B.col(input);
  siso.C = sys.C.row(output);
  siso.D = Matrix::Constant(1, 1, sys.D(output, input));
  return balanced_realization(siso);
}

void require_sample_time(double ts_s, const char* who) {
  require(std::isfinite(ts_s) && ts_s > 0.0,
          fmt::format("{}: sample time Ts = {} s must be finite and > 0", who, ts_s));
}

// Schur stable: every |λ| < 1 − 1e-12.
bool schur_stable(const Matrix& a) {
  if (a.rows() == 0) return true;
  const Eigen::ComplexSchur<Matrix> schur(a, /*computeU=*/false);
  for (const Complex& l : Eigen::VectorXcd(schur.matrixT().diagonal())) {
    if (!(std::abs(l) < 1.0 - 1e-12)) return false;
  }
  return true;
}

// A certified bound on sup_{k≥N} |c·z_k| for z_{k+1} = A z_k (A Schur stable): the smaller of
//  * energy: sup_{k≥N} |c z_k| ≤ (Σ_{k≥N} (c z_k)²)^{½} = √(z_Nᵀ W z_N), W = Σ_k (Aᵀ)^k cᵀc A^k,
//    the discrete observability Gramian (AᵀWA − W + cᵀc = 0), summed by Smith's doubling;
//  * modal: Σ_j |r_j|·|λ_j|^(k−N₀) with c z_k = Σ_j r_j λ_j^(k−N₀), when V is well conditioned.
class DiscreteTail {
 public:
  DiscreteTail(const Matrix& a, const Eigen::RowVectorXd& c, const Vector& z_start, int k_start)
      : k_start_(k_start) {
    const Eigen::Index n = a.rows();
    w_ = c.transpose() * c;
    Matrix ak = a;
    for (int iter = 0; iter < 200; ++iter) {
      const Matrix dw = ak.transpose() * w_ * ak;
      w_ += dw;
      ak = ak * ak;
      if (dw.norm() <= 1e-17 * w_.norm() || ak.norm() < 1e-200) break;
    }
    w_ = 0.5 * (w_ + w_.transpose());
    if (n == 0) return;
    const Eigen::EigenSolver<Matrix> eig(a);
    if (eig.info() != Eigen::Success) return;
    const Eigen::MatrixXcd v = eig.eigenvectors();
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(v);
    const auto& sv = svd.singularValues();
    if (!(sv(sv.size() - 1) > 1e-8 * sv(0))) return;
    const Eigen::VectorXcd coef = v.partialPivLu().solve(z_start.cast<Complex>());
    const Eigen::RowVectorXcd cv = c.cast<Complex>() * v;
    for (Eigen::Index j = 0; j < n; ++j) {
      modal_.lambda.push_back(eig.eigenvalues()[j]);
      modal_.residue.push_back(std::abs(cv[j] * coef[j]));
    }
    modal_.available = true;
  }

  [[nodiscard]] double at(const Vector& z, int k) const {
    double bound = std::sqrt(std::max(0.0, z.dot(w_ * z)));
    if (modal_.available) {
      double m = 0.0;
      for (std::size_t j = 0; j < modal_.lambda.size(); ++j) {
        m += modal_.residue[j] * std::pow(std::abs(modal_.lambda[j]), k - k_start_);
      }
      bound = std::min(bound, m);
    }
    return bound;
  }

  // As tail_one_signed, for z-plane modes: one-signed from sample k on if the slowest
  // non-negligible mode is a single real positive λ_d whose term outweighs all the others at k.
  [[nodiscard]] bool one_signed(int k, double negligible) const {
    const ModalTail& m = modal_;
    if (!m.available) return true;
    std::size_t d = m.lambda.size();
    for (std::size_t j = 0; j < m.lambda.size(); ++j) {
      if (m.residue[j] <= negligible) continue;
      if (d == m.lambda.size() || std::abs(m.lambda[j]) > std::abs(m.lambda[d])) d = j;
    }
    if (d == m.lambda.size()) return true;
    if (m.lambda[d].imag() != 0.0 || m.lambda[d].real() <= 0.0) return false;
    const double rho = std::abs(m.lambda[d]);
    double others = 0.0;
    for (std::size_t j = 0; j < m.lambda.size(); ++j) {
      if (j == d || m.residue[j] <= negligible) continue;
      if (std::abs(m.lambda[j]) >= rho * (1.0 - 1e-9)) return false;
      others += m.residue[j] * std::pow(std::abs(m.lambda[j]), k - k_start_);
    }
    return m.residue[d] * std::pow(rho, k - k_start_) > others;
  }

 private:
  int k_start_;
  Matrix w_;
  ModalTail modal_;
};

// The exact samples y[k] = c x_k + d_k of x_{k+1} = A x_k + b u_k, u_k = u_first for k = 0 and
// u_rest after, d_k = d_first·u_first for k = 0 and d·u_rest after; y → y_final. Samples are produced until the tail
// bound meets the horizon rule of stepinfo (relative to the step dy, or to e_max when dy = 0).
std::vector<double> discrete_samples(const StateSpace& ch, double u_first, double u_rest, double y_final, double dy,
                                     double settling_threshold, double rise_high) {
  const Matrix& a = ch.A;
  const Vector b = ch.B.col(0);
  const Eigen::RowVectorXd c = ch.C.row(0);
  const double d = ch.D(0, 0);
  const Eigen::Index n = a.rows();
  // Tail from k = 1 on: z_k = x_k − x_∞, z_{k+1} = A z_k, with x_∞ = (I − A)⁻¹ b·u_rest.
  const Vector x_inf = n == 0 ? Vector() : Vector((Matrix::Identity(n, n) - a).partialPivLu().solve(b * u_rest));
  Vector x = Vector::Zero(n);
  std::vector<double> y;
  y.push_back(c.dot(x) + d * u_first);
  if (n == 0) {
    y.push_back(d * u_rest);
    return y;
  }
  x = a * x + b * u_first;
  const DiscreteTail tail(a, c, x - x_inf, 1);
  const double e0 = std::abs(y[0] - y_final);
  const double negligible = 1e-6 * std::max(std::abs(dy), e0);
  const double sigma = dy < 0.0 ? -1.0 : 1.0;
  double e_max = e0;
  double y_hi = y[0];
  double y_lo = kInf;
  bool risen = dy == 0.0 || sigma * (y[0] - rise_high) >= 0.0;
  if (risen) y_lo = y[0];
  constexpr int kMaxSamples = 10'000'000;
  for (int k = 1; k < kMaxSamples; ++k) {
    const double v = c.dot(x) + d * u_rest;
    y.push_back(v);
    e_max = std::max(e_max, std::abs(v - y_final));
    y_hi = std::max(y_hi, v);
    risen = risen || sigma * (v - rise_high) >= 0.0;
    if (risen) y_lo = std::min(y_lo, v);
    double need = kInf;
    if (dy != 0.0) need = settling_threshold * std::abs(dy);
    if (e_max > 0.0) need = std::min(need, settling_threshold * e_max);
    double floor = 1e-3 * (dy != 0.0 ? std::abs(dy) : e_max);
    if (!tail.one_signed(k, negligible)) floor = std::min(floor, std::max(negligible, 1e-6 * e_max));
    if (floor > 0.0) {
      need = std::min(need, std::max(floor, y_hi - y_final));
      if (std::isfinite(y_lo)) need = std::min(need, std::max(floor, y_final - y_lo));
    }
    if (!std::isfinite(need)) {
      // Every sample so far exactly at y_final with no step: n more zero samples of the free
      // response mean zero forever (Cayley–Hamilton).
      if (k > n) return y;
    } else if (tail.at(x - x_inf, k) <= need) {
      return y;
    }
    x = a * x + b * u_rest;
  }
  throw std::runtime_error(fmt::format("stepinfo: the discrete response has not settled after {} samples (a pole "
                                       "too close to the unit circle)",
                                       kMaxSamples));
}

// First sample index where σ(y − y_init) ≥ level_abs, or y.size().
std::size_t first_sample_at(const std::vector<double>& y, double y_init, double sigma, double level_abs) {
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (sigma * (y[k] - y_init) >= level_abs) return k;
  }
  return y.size();
}

// The sample after the last one with |y − y_final| > band (t[0] if none); NaN if the last is out.
double settling_discrete(const std::vector<double>& t, const std::vector<double>& y, double y_final, double band) {
  for (std::size_t k = y.size(); k-- > 0;) {
    if (std::abs(y[k] - y_final) > band) return k + 1 < y.size() ? t[k + 1] : kNaN;
  }
  return t[0];
}

StepInfo stepinfo_samples_discrete(const std::vector<double>& t, const std::vector<double>& y, double y_final,
                                   double y_init, const StepInfoOptions& options) {
  StepInfo info = all_nan();
  info.SteadyStateValue = y_final;
  const double dy = y_final - y_init;
  std::size_t peak = 0;
  double e_max = 0.0;
  double yn_max = -kInf;
  double yn_min = kInf;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (std::abs(y[k] - y_init) > std::abs(y[peak] - y_init)) peak = k;
    e_max = std::max(e_max, std::abs(y[k] - y_final));
    if (dy != 0.0) {
      yn_max = std::max(yn_max, (y[k] - y_init) / dy);
      yn_min = std::min(yn_min, (y[k] - y_init) / dy);
    }
  }
  info.Peak = std::abs(y[peak] - y_init);
  info.PeakTime = t[peak];
  info.TransientTime = settling_discrete(t, y, y_final, options.settling_time_threshold * e_max);
  if (dy == 0.0) return info;
  const double sigma = sign_of(dy);
  const double abs_dy = std::abs(dy);
  info.Overshoot = std::max(0.0, 100.0 * (yn_max - 1.0));
  info.Undershoot = std::max(0.0, -100.0 * yn_min);
  info.SettlingTime = settling_discrete(t, y, y_final, options.settling_time_threshold * abs_dy);
  const std::size_t k_low = first_sample_at(y, y_init, sigma, options.rise_time_low * abs_dy);
  const std::size_t k_high = first_sample_at(y, y_init, sigma, options.rise_time_high * abs_dy);
  if (k_high < y.size()) {
    info.RiseTime = t[k_high] - t[k_low];
    info.SettlingMin = *std::min_element(y.begin() + static_cast<std::ptrdiff_t>(k_high), y.end());
    info.SettlingMax = *std::max_element(y.begin() + static_cast<std::ptrdiff_t>(k_high), y.end());
  }
  return info;
}

std::vector<double> sample_times(std::size_t n, double ts_s) {
  std::vector<double> t(n);
  for (std::size_t k = 0; k < n; ++k) t[k] = static_cast<double>(k) * ts_s;
  return t;
}

LsimInfo lsiminfo_unbounded() { return {kNaN, kNaN, kNaN, kNaN, kInf, kInf}; }

void check_samples(const std::vector<double>& t, const std::vector<double>& y, const char* who) {
  require(t.size() == y.size(), fmt::format("{}: t has {} samples but y has {}; they must match", who, t.size(), y.size()));
  require(t.size() >= 2, fmt::format("{}: need at least 2 samples, got {}", who, t.size()));
  for (std::size_t k = 0; k < t.size(); ++k) {
    require(std::isfinite(t[k]), fmt::format("{}: t[{}] = {} is not finite", who, k, t[k]));
    require(std::isfinite(y[k]), fmt::format("{}: y[{}] = {} is not finite", who, k, y[k]));
    if (k > 0) {
      require(t[k] > t[k - 1], fmt::format("{}: t must be strictly increasing, but t[{}] = {} ≤ t[{}] = {}", who, k,
                                           t[k], k - 1, t[k - 1]));
    }
  }
}

void validate_threshold(double st) {
  require(std::isfinite(st) && st > 0.0 && st < 1.0,
          fmt::format("lsiminfo: settling-time threshold {} must satisfy 0 < threshold < 1", st));
}

}  // namespace

StepInfo stepinfo_discrete(const TransferFunction& g, double ts_s, const StepInfoOptions& options) {
  validate(options);
  require_sample_time(ts_s, "stepinfo");
  return stepinfo_discrete(to_state_space(g), ts_s, options, 0, 0);
}

StepInfo stepinfo_discrete(const StateSpace& sys, double ts_s, const StepInfoOptions& options, int output, int input) {
  validate(options);
  require_sample_time(ts_s, "stepinfo");
  const StateSpace ch = checked_channel(sys, output, input, "stepinfo");
  if (!schur_stable(ch.A)) return unstable_info();
  const Eigen::Index n = ch.A.rows();
  const double d = ch.D(0, 0);
  const double y_final =
      n == 0 ? d : d + ch.C.row(0).dot((Matrix::Identity(n, n) - ch.A).partialPivLu().solve(Vector(ch.B.col(0))));
  const std::vector<double> y = discrete_samples(ch, 1.0, 1.0, y_final, y_final, options.settling_time_threshold,
                                                 options.rise_time_high * y_final);
  return stepinfo_samples_discrete(sample_times(y.size(), ts_s), y, y_final, 0.0, options);
}

LsimInfo lsiminfo(const std::vector<double>& t, const std::vector<double>& y, std::optional<double> y_final,
                  std::optional<double> y_init, double st, bool discrete) {
  validate_threshold(st);
  check_samples(t, y, "lsiminfo");
  const double yf = y_final.value_or(y.back());
  const double yi = y_init.value_or(0.0);
  require(std::isfinite(yf), fmt::format("lsiminfo: y_final = {} is not finite", yf));
  require(std::isfinite(yi), fmt::format("lsiminfo: y_init = {} is not finite", yi));
  LsimInfo info{};
  const auto lo = std::min_element(y.begin(), y.end());
  const auto hi = std::max_element(y.begin(), y.end());
  info.Min = *lo;
  info.MinTime = t[static_cast<std::size_t>(lo - y.begin())];
  info.Max = *hi;
  info.MaxTime = t[static_cast<std::size_t>(hi - y.begin())];
  double e_max = 0.0;
  for (double v : y) e_max = std::max(e_max, std::abs(v - yf));
  const auto settle = [&](double band) {
    return discrete ? settling_discrete(t, y, yf, band) : settling_sampled(t, y, yf, band);
  };
  info.TransientTime = settle(st * e_max);
  info.SettlingTime = yf != yi ? settle(st * std::abs(yf - yi)) : kNaN;
  return info;
}

LsimInfo lsiminfo_impulse(const TransferFunction& g, double ts_s, double st) {
  validate_threshold(st);
  require(std::isfinite(ts_s) && ts_s >= 0.0,
          fmt::format("lsiminfo: sample time Ts = {} s must be finite and > 0 (or 0 for continuous time)", ts_s));
  const StateSpace ch = checked_channel(to_state_space(g), 0, 0, "lsiminfo");
  const Eigen::Index n = ch.A.rows();
  LsimInfo info{};
  // Poles on the stability boundary (1/s, 1/(s² + 1), z = 1) give an impulse response that may stay
  // bounded without settling (or grow polynomially): no model value is defined, say so.
  bool outside = false;
  bool on_boundary = false;
  if (n > 0) {
    const Eigen::ComplexSchur<Matrix> poles(ch.A, /*computeU=*/false);
    for (const Complex& l : Eigen::VectorXcd(poles.matrixT().diagonal())) {
      const double margin = ts_s > 0.0 ? std::abs(l) - 1.0 : l.real() / std::max(1.0, std::abs(l));
      if (margin > 1e-9) outside = true;
      else if (margin > -1e-12) on_boundary = true;
    }
  }
  if (outside) return lsiminfo_unbounded();
  require(!on_boundary, "lsiminfo: the model has a pole on the stability boundary (an integrator or an undamped "
                        "mode), so its impulse response does not settle; simulate it and pass the data with --csv");
  if (ts_s > 0.0) {
    const std::vector<double> y = discrete_samples(ch, 1.0 / ts_s, 0.0, 0.0, 0.0, st, 0.0);
    return lsiminfo(sample_times(y.size(), ts_s), y, 0.0, 0.0, st, /*discrete=*/true);
  }
  if (n == 0) return {0.0, kNaN, 0.0, 0.0, 0.0, 0.0};  // a static gain: the impulse response is the Dirac alone
  // y = C e^{At} B is the step response of (A, B, CA, CB): C A ∫₀ᵗ e^{Aτ}B dτ + CB = C e^{At} B.
  StateSpace imp;
  imp.A = ch.A;
  imp.B = ch.B;
  imp.C = ch.C * ch.A;
  imp.D = ch.C * ch.B;
  const ModalTail tail = modal_tail(imp);
  const double y0 = imp.D(0, 0);
  double omega_max = 0.0;
  double slowest = kInf;
  const Eigen::ComplexSchur<Matrix> schur(ch.A, /*computeU=*/false);
  for (const Complex& l : Eigen::VectorXcd(schur.matrixT().diagonal())) {
    omega_max = std::max(omega_max, std::abs(l));
    slowest = std::min(slowest, std::abs(l.real()));
  }
  // Same horizon rule as stepinfo with y_final = 0, relative to e_max = max |y|.
  double horizon = step_time_horizon(imp);
  std::unique_ptr<ExactStep> response;
  for (int pass = 0; pass < 12; ++pass) {
    response = std::make_unique<ExactStep>(imp, horizon, grid_step(horizon, omega_max));
    double e_max = 0.0, y_hi = -kInf, y_lo = kInf;
    for (double v : response->y()) {
      e_max = std::max(e_max, std::abs(v));
      y_hi = std::max(y_hi, v);
      y_lo = std::min(y_lo, v);
    }
    if (e_max == 0.0) break;
    const double negligible = 1e-6 * std::max(e_max, std::abs(y0));
    double floor = 1e-3 * e_max;
    if (!tail_one_signed(tail, horizon, negligible)) floor = std::min(floor, negligible);
    const double need = std::min({st * e_max, std::max(floor, y_hi), std::max(floor, -y_lo)});
    double wanted = step_settling_bound(imp, need);
    if (wanted == 0.0) wanted = 7.0 / slowest;
    if (wanted <= horizon) break;
    horizon = wanted;
  }
  const ModelAnalysis analysis(*response);
  const Extremum y_max = analysis.global_max(+1.0, 0.0);
  const Extremum y_min = analysis.global_max(-1.0, 0.0);
  info.Max = y_max.y;
  info.MaxTime = y_max.t;
  info.Min = y_min.y;
  info.MinTime = y_min.t;
  const double e_max = std::max(std::abs(y_max.y), std::abs(y_min.y));
  info.TransientTime = analysis.settling(0.0, st * e_max);
  info.SettlingTime = kNaN;  // y_final = y_init = 0: no step to be relative to
  return info;
}

std::vector<std::pair<std::string, double>> lsiminfo_fields(const LsimInfo& s) {
  return {{"TransientTime", s.TransientTime}, {"SettlingTime", s.SettlingTime}, {"Min", s.Min},
          {"MinTime", s.MinTime},             {"Max", s.Max},                   {"MaxTime", s.MaxTime}};
}

std::string format_lsiminfo(const LsimInfo& info) {
  const auto fields = lsiminfo_fields(info);
  std::size_t width = 0;
  for (const auto& f : fields) width = std::max(width, f.first.size());
  std::string out;
  for (const auto& [name, value] : fields) out += fmt::format("{:>{}}: {}\n", name, width + 4, format_matlab_short(value));
  return out;
}

std::vector<std::pair<std::string, double>> stepinfo_fields(const StepInfo& s) {
  return {{"RiseTime", s.RiseTime},       {"TransientTime", s.TransientTime},
          {"SettlingTime", s.SettlingTime}, {"SettlingMin", s.SettlingMin},
          {"SettlingMax", s.SettlingMax},   {"Overshoot", s.Overshoot},
          {"Undershoot", s.Undershoot},     {"Peak", s.Peak},
          {"PeakTime", s.PeakTime},         {"SteadyStateValue", s.SteadyStateValue}};
}

std::string format_matlab_short(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "Inf" : "-Inf";
  if (v == std::round(v) && std::abs(v) < 1e9) return fmt::format("{}", static_cast<std::int64_t>(v));
  const double a = std::abs(v);
  if (a >= 1e-3 && a < 1e3) return fmt::format("{:.4f}", v);
  return fmt::format("{:.4e}", v);
}

std::string format_stepinfo(const StepInfo& info, bool include_steady_state_value) {
  auto fields = stepinfo_fields(info);
  if (!include_steady_state_value) fields.pop_back();
  std::size_t width = 0;
  for (const auto& f : fields) width = std::max(width, f.first.size());
  std::string out;
  for (const auto& [name, value] : fields) {
    out += fmt::format("{:>{}}: {}\n", name, width + 4, format_matlab_short(value));
  }
  return out;
}

}  // namespace aero
