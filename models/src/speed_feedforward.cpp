#include "aero/models/speed_feedforward.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace aero::models {
namespace {

using Slope = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
using Partials = Eigen::AutoDiffScalar<Eigen::Vector2d>;

}  // namespace

SpeedFeedforward::SpeedFeedforward(const VehiclePlantParameters& p, const TractionLimits& limits, double filter_time_s)
    : p_(p), filter_time_s_(filter_time_s) {
  if (!std::isfinite(filter_time_s) || !(filter_time_s >= kMinSpeedFeedforwardFilter_s)) {
    throw std::invalid_argument(fmt::format("speed feed-forward: filter time = {} s: expected a finite time >= {} s",
                                            filter_time_s, kMinSpeedFeedforwardFilter_s));
  }
  const VehicleLayout layout = vehicle_layout(p);
  inertia_kg_m2_ = layout.constants.effective_inertia_kg_m2;
  reference_downforce_N_ = layout.constants.reference_downforce_N;
  static_normal_force_N_ = layout.constants.static_normal_force_N;
  if (p.motor.model == MotorModel::kDc) current_loop_rad_per_s_ = p.motor.current_loop_bandwidth_rad_per_s;
  const double t_end = braking_end_s(p);
  if (std::isfinite(t_end)) {
    const double a = p.vehicle.deceleration_m_per_s2;
    kinks_ = {Kink{p.vehicle.braking_start_s, -a}, Kink{t_end, a}};
    n_kinks_ = 2;
  }
  const TractionEnvelope envelope = traction_envelope(p, limits, p.base.speed_m_per_s);
  alpha_hi_rad_ = envelope.increase.alpha_rad;
  // The lift curve need not rise all the way from the reduction's angle to the trim (the stall
  // model's attached-flow peak lies below a post-stall trim, with the same lift at 10.3 and 20
  // degrees on configs/high-fidelity.toml): the stretch kept is the one through the trim, down to
  // where F_L stops falling (on a 0.05 degree scan).
  const double v0 = p.base.speed_m_per_s;
  const double step_rad = 0.05 * std::numbers::pi / 180.0;
  alpha_lo_rad_ = envelope.reduction.alpha_rad;
  for (double a = p.base.trim_angle_rad - step_rad; a > envelope.reduction.alpha_rad; a -= step_rad) {
    if (!(downforce_N(a, v0) < downforce_N(a + step_rad, v0))) {
      alpha_lo_rad_ = a + step_rad;
      break;
    }
  }
}

double SpeedFeedforward::speed_rate(double t_s) const {
  double rate = 0.0;
  for (std::size_t i = 0; i < n_kinks_; ++i) {
    if (t_s >= kinks_[i].time_s) rate += kinks_[i].change_m_per_s2;
  }
  return rate;
}

double SpeedFeedforward::downforce_N(double alpha_rad, double speed_m_per_s) const {
  return vehicle_aero_loads<double, double>(p_, alpha_rad, speed_m_per_s).downforce_N;
}

double SpeedFeedforward::hinge_torque_N_m(double alpha_rad, double speed_m_per_s) const {
  return vehicle_aero_loads<double, double>(p_, alpha_rad, speed_m_per_s).hinge_torque_N_m;
}

double SpeedFeedforward::downforce_for(double demand_N) const {
  const double mu0 = p_.base.friction_coefficient;
  const double p_d2 = p_.tire.load_sensitivity;
  const double a = mu0 * p_d2 / static_normal_force_N_;
  const double b = mu0 * (1.0 + p_d2);
  // Beyond the friction law's maximum no load delivers the demand: the load of the maximum.
  const double discriminant = std::max(0.0, b * b + 4.0 * a * demand_N);
  return reference_downforce_N_ + 2.0 * demand_N / (b + std::sqrt(discriminant));
}

double SpeedFeedforward::angle_for(double demand_N, double speed_m_per_s, double guess_rad) const {
  const double target = downforce_for(demand_N);
  double lo = alpha_lo_rad_;
  double hi = alpha_hi_rad_;
  if (target <= downforce_N(lo, speed_m_per_s)) return lo;
  if (target >= downforce_N(hi, speed_m_per_s)) return hi;
  // Newton inside the bracket [lo, hi] (F_L increasing), bisecting when a step leaves it; once
  // the steps are below 1e-6 rad the slope is kept (a chord step, converging by the factor
  // |1 − F_L'(α*)/slope| ≈ 1e-6 per step, on plain evaluations: the exact slope costs several);
  // done when the step is below 2 ulp of the angle.
  double alpha = guess_rad > lo && guess_rad < hi ? guess_rad : 0.5 * (lo + hi);
  double slope = 0.0, step = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration < 100; ++iteration) {
    double excess = 0.0;
    if (!(slope > 0.0) || std::abs(step) > 1e-6) {
      const Slope a(alpha, Eigen::Matrix<double, 1, 1>::Ones());
      const Slope exact = vehicle_aero_loads<Slope, double>(p_, a, speed_m_per_s).downforce_N - target;
      excess = exact.value();
      slope = exact.derivatives()[0];
    } else {
      excess = downforce_N(alpha, speed_m_per_s) - target;
    }
    (excess > 0.0 ? hi : lo) = alpha;
    double next = slope > 0.0 ? alpha - excess / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double tiny = 2.0 * std::numeric_limits<double>::epsilon() * hi;
    if (std::abs(next - alpha) <= tiny || hi - lo <= 2.0 * tiny) return next;
    step = next - alpha;
    alpha = next;
  }
  return alpha;
}

double SpeedFeedforward::filtered_speed(double t_s) const {
  const double tau = filter_time_s_;
  double v = speed_at(p_, t_s);
  for (std::size_t i = 0; i < n_kinks_; ++i) {
    const Kink& k = kinks_[i];
    const double u = (t_s - k.time_s) / tau;  // t'/τ
    if (!(u > 0.0)) continue;
    // ⅔·φ'/τ + φ''/6 with φ = t³e^{−t/τ}: τ·e^{−u}·(⅔·(3u² − u³) + (6u − 6u² + u³)/6).
    const double shape = tau * std::exp(-u) * (2.0 / 3.0 * (3.0 * u * u - u * u * u) + (6.0 * u - 6.0 * u * u + u * u * u) / 6.0);
    v -= k.change_m_per_s2 * shape;
  }
  return v;
}

double SpeedFeedforward::reference_angle(double t_s, double demand_N, double guess_rad) const {
  return angle_for(demand_N, filtered_speed(t_s), guess_rad);
}

double SpeedFeedforward::operator()(double t_s, double demand_N) const {
  const double delta = std::min(1e-4, filter_time_s_ / 20.0);
  if (n_kinks_ == 0 || t_s + 2.0 * delta <= kinks_[0].time_s) return 0.0;  // constant speed so far
  const double v0 = p_.base.speed_m_per_s;
  // α_r and its derivatives in t by five-point central differences.
  // The centre first; its neighbours, δ apart, from its angle (a Newton step or two each).
  std::array<double, 5> a{};
  a[2] = reference_angle(t_s, demand_N);
  for (int j : {0, 1, 3, 4}) a[j] = reference_angle(t_s + (j - 2) * delta, demand_N, a[2]);
  const double rate = (a[0] - 8.0 * a[1] + 8.0 * a[3] - a[4]) / (12.0 * delta);
  const double accel = (-a[0] + 16.0 * a[1] - 30.0 * a[2] + 16.0 * a[3] - a[4]) / (12.0 * delta * delta);
  const double jerk = (-a[0] + 2.0 * a[1] - 2.0 * a[3] + a[4]) / (2.0 * delta * delta * delta);
  // τ_aero(α_r, v) and its partial derivatives (AutoDiff in α and v).
  const Partials alpha_ad(a[2], Eigen::Vector2d(1.0, 0.0));
  const Partials speed_ad(speed_at(p_, t_s), Eigen::Vector2d(0.0, 1.0));
  const Partials hinge = vehicle_aero_loads<Partials, Partials>(p_, alpha_ad, speed_ad).hinge_torque_N_m;
  const double c = p_.motor.damping_N_m_s_per_rad;
  const double torque = inertia_kg_m2_ * accel + c * rate + hinge.value();
  const double torque_rate = inertia_kg_m2_ * jerk + c * accel + hinge.derivatives()[0] * rate +
                             hinge.derivatives()[1] * speed_rate(t_s);
  const double lead = current_loop_rad_per_s_ > 0.0 ? torque_rate / current_loop_rad_per_s_ : 0.0;
  return torque + lead - hinge_torque_N_m(angle_for(demand_N, v0, a[2]), v0);
}

std::function<double(double t, double r)> speed_feedforward(const VehiclePlantParameters& p,
                                                            const TractionLimits& limits, double filter_time_s) {
  if (!std::isfinite(braking_end_s(p))) return {};
  return [ff = SpeedFeedforward(p, limits, filter_time_s)](double t, double r) { return ff(t, r); };
}

}  // namespace aero::models
