#include "aero/models/traction_capacity.hpp"

#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/toms748_solve.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace aero::models {

namespace {

/// Largest grid spacing over the flap's range [rad] (0.05°: 1800 points over 0…π/2; the refinement
/// then needs only a unimodal bracket of two grid cells).
constexpr double kGridStep_rad = 0.05 * std::numbers::pi / 180.0;
/// Largest speed step of the demand_speed_range scan [m/s].
constexpr double kSpeedStep_m_per_s = 0.5;
/// An extremum closer than this to an end of the range is that end's [rad]: Brent's tolerance at
/// digits/2 bits is ≈ 1.5·10⁻⁸·|α|, far below this, and 10⁻⁷ rad moves F_L by < 10⁻⁶ of q·A.
constexpr double kEndTolerance_rad = 1e-7;
/// |1 + p_D2·(2F_N/F_N0 − 1)| below this: the interior extremum is the friction law's, not the lift's.
constexpr double kFrictionSlopeTolerance = 1e-6;
constexpr std::uintmax_t kMaxIterations = 200;

/// The plant's steady state at angle α and speed v, ΔF_f against the trim of `p` (its layout).
class SteadyState {
 public:
  SteadyState(const VehiclePlantParameters& p, double speed_m_per_s)
      : p_(p), layout_(vehicle_layout(p)), speed_m_per_s_(speed_m_per_s) {}

  [[nodiscard]] AeroLoads<double> loads(double alpha_rad) const {
    return vehicle_aero_loads<double, double>(p_, alpha_rad, speed_m_per_s_);
  }
  /// F_N = F_L + m·g (deflecting tyre: clipped at lift-off, as tire_normal_force_N clips it).
  [[nodiscard]] double normal_force_N(double downforce_N) const {
    const double f = downforce_N + p_.base.corner_mass_kg * p_.base.gravity_m_per_s2;
    return p_.tire.model == TireModel::kDeflecting ? std::max(0.0, f) : f;
  }
  [[nodiscard]] double traction_delta_N(double alpha_rad) const {
    const double normal = normal_force_N(loads(alpha_rad).downforce_N);
    const NormalLoad<double> load{normal - layout_.constants.static_normal_force_N, normal, 0.0};
    return models::traction_delta_N<double>(p_, layout_, load);
  }
  [[nodiscard]] double hold_torque_N_m(double alpha_rad) const { return loads(alpha_rad).hinge_torque_N_m; }
  /// d(μ(F_N)·F_N)/dF_N / μ₀ = 1 + p_D2·(2F_N/F_N0 − 1).
  [[nodiscard]] double friction_slope(double alpha_rad) const {
    const double f0 = layout_.constants.static_normal_force_N;
    return 1.0 + p_.tire.load_sensitivity * (2.0 * normal_force_N(loads(alpha_rad).downforce_N) / f0 - 1.0);
  }
  [[nodiscard]] SteadyFlapPoint point(double alpha_rad, EnvelopeLimit limit) const {
    const AeroLoads<double> l = loads(alpha_rad);
    SteadyFlapPoint out;
    out.alpha_rad = alpha_rad;
    out.traction_delta_N = traction_delta_N(alpha_rad);
    out.downforce_N = l.downforce_N;
    out.hold_torque_N_m = l.hinge_torque_N_m;
    out.motor_current_A = p_.motor.model == MotorModel::kDc ? l.hinge_torque_N_m / motor_torque_per_ampere(p_.motor) : 0.0;
    out.limit = limit;
    return out;
  }

 private:
  VehiclePlantParameters p_;
  VehicleLayout layout_;
  double speed_m_per_s_;
};

/// The holdable torque min(τ_lim, η·N·K_t·min(I_max, V_sup/R)) and which limit sets it.
std::pair<double, EnvelopeLimit> holdable_torque(const VehiclePlantParameters& p, const TractionLimits& limits) {
  double torque = limits.torque_limit_N_m > 0.0 ? limits.torque_limit_N_m : std::numeric_limits<double>::infinity();
  EnvelopeLimit which = EnvelopeLimit::kTorque;
  if (p.motor.model == MotorModel::kDc) {
    const double per_ampere = motor_torque_per_ampere(p.motor);
    const double stall_current_A = p.motor.supply_voltage_V / p.motor.resistance_ohm;
    const bool voltage = stall_current_A < p.motor.current_limit_A;
    const double motor_torque = per_ampere * (voltage ? stall_current_A : p.motor.current_limit_A);
    if (motor_torque < torque) {
      torque = motor_torque;
      which = voltage ? EnvelopeLimit::kVoltage : EnvelopeLimit::kCurrent;
    }
  }
  return {torque, which};
}

void check_inputs(const VehiclePlantParameters& p, const TractionLimits& limits, double speed_m_per_s) {
  if (!std::isfinite(speed_m_per_s) || !(speed_m_per_s > 0.0)) {
    throw std::invalid_argument(
        fmt::format("traction capacity: speed = {} m/s: expected a finite speed > 0", speed_m_per_s));
  }
  validate(p);
  const HardStopParameters& s = limits.stops;
  if (!std::isfinite(s.angle_min_rad) || !std::isfinite(s.angle_max_rad) || !(s.angle_min_rad < s.angle_max_rad)) {
    throw std::invalid_argument(fmt::format(
        "traction capacity: actuator.angle_min_rad = {} must be finite and below actuator.angle_max_rad = {}",
        s.angle_min_rad, s.angle_max_rad));
  }
  const double alpha0 = p.base.trim_angle_rad;
  if (!(alpha0 >= s.angle_min_rad && alpha0 <= s.angle_max_rad)) {
    throw std::invalid_argument(fmt::format(
        "traction capacity: aero.trim_angle_rad = {} lies outside [actuator.angle_min_rad, actuator.angle_max_rad] = "
        "[{}, {}]",
        alpha0, s.angle_min_rad, s.angle_max_rad));
  }
  if (!std::isfinite(limits.torque_limit_N_m) || limits.torque_limit_N_m < 0.0) {
    throw std::invalid_argument(fmt::format(
        "traction capacity: actuator.torque_limit_N_m = {} N*m: expected a finite limit >= 0 (0 = unlimited)",
        limits.torque_limit_N_m));
  }
}

std::string motor_limit_key(EnvelopeLimit limit) {
  switch (limit) {
    case EnvelopeLimit::kCurrent: return "motor.current_limit_A";
    case EnvelopeLimit::kVoltage: return "motor.supply_voltage_V";
    default: return "actuator.torque_limit_N_m";
  }
}

/// The root of g in [a, b] (g(a), g(b) of opposite signs or zero) by TOMS 748; returns the end of
/// the final bracket on the side of `a`.
double bracketed_root(const std::function<double(double)>& g, double a, double b) {
  const bool ascending = a < b;
  const double lo = ascending ? a : b;
  const double hi = ascending ? b : a;
  std::uintmax_t iterations = kMaxIterations;
  const std::pair<double, double> r = boost::math::tools::toms748_solve(
      g, lo, hi, g(lo), g(hi), boost::math::tools::eps_tolerance<double>(std::numeric_limits<double>::digits - 3),
      iterations);
  return ascending ? r.first : r.second;
}

/// Walks from α₀ towards `end` in steps ≤ kGridStep_rad; the first angle the motor cannot hold
/// ends the range at the root of |τ_h| − τ_hold, otherwise `end` does (a stop or the model's range).
SteadyFlapPoint range_end(const SteadyState& state, double alpha0, double end, double holdable_N_m,
                          EnvelopeLimit motor_limit, EnvelopeLimit range_limit) {
  const auto excess = [&state, holdable_N_m](double alpha) {
    return std::abs(state.hold_torque_N_m(alpha)) - holdable_N_m;
  };
  const int n = std::max(1, static_cast<int>(std::ceil(std::abs(end - alpha0) / kGridStep_rad)));
  double previous = alpha0;
  for (int k = 1; k <= n; ++k) {
    const double alpha = k == n ? end : alpha0 + (end - alpha0) * static_cast<double>(k) / n;
    if (excess(alpha) > 0.0) return state.point(bracketed_root(excess, previous, alpha), motor_limit);
    previous = alpha;
  }
  return state.point(end, range_limit);
}

/// What an extremum of ΔF_f inside the range is: the lift's (ΔF_f follows F_L where μ(F_N)·F_N
/// rises with F_N, the opposite way where it falls) or the friction law's own.
EnvelopeLimit interior_limit(const SteadyState& state, double alpha, bool maximum, double load_sensitivity) {
  const double slope = state.friction_slope(alpha);
  if (std::abs(slope) <= kFrictionSlopeTolerance) {
    return load_sensitivity < 0.0 ? EnvelopeLimit::kFrictionMaximum : EnvelopeLimit::kFrictionMinimum;
  }
  return (maximum == (slope > 0.0)) ? EnvelopeLimit::kLiftMaximum : EnvelopeLimit::kLiftMinimum;
}

/// max (maximum = true) or min of ΔF_f over [lowest, highest]: the best point of a grid of
/// spacing ≤ kGridStep_rad, refined by Brent's method on its two neighbouring cells.
SteadyFlapPoint extremum(const SteadyState& state, const SteadyFlapPoint& lowest, const SteadyFlapPoint& highest,
                         bool maximum, double load_sensitivity) {
  const double a = lowest.alpha_rad;
  const double b = highest.alpha_rad;
  const double sign = maximum ? -1.0 : 1.0;  // Brent minimises sign·ΔF_f
  const auto objective = [&state, sign](double alpha) { return sign * state.traction_delta_N(alpha); };
  const int n = std::max(1, static_cast<int>(std::ceil((b - a) / kGridStep_rad)));
  const auto grid = [a, b, n](int k) { return k == n ? b : a + (b - a) * static_cast<double>(k) / n; };
  int best = 0;
  double best_value = objective(a);
  for (int k = 1; k <= n; ++k) {
    const double value = objective(grid(k));
    if (value < best_value) {
      best = k;
      best_value = value;
    }
  }
  double alpha = grid(best);
  const double left = grid(std::max(0, best - 1));
  const double right = grid(std::min(n, best + 1));
  if (right > left) {
    std::uintmax_t iterations = kMaxIterations;
    const std::pair<double, double> refined = boost::math::tools::brent_find_minima(
        objective, left, right, std::numeric_limits<double>::digits / 2, iterations);
    if (refined.second < best_value) alpha = refined.first;
  }
  if (std::abs(alpha - b) <= kEndTolerance_rad) return state.point(b, highest.limit);
  if (std::abs(alpha - a) <= kEndTolerance_rad) return state.point(a, lowest.limit);
  return state.point(alpha, interior_limit(state, alpha, maximum, load_sensitivity));
}

}  // namespace

std::string to_string(EnvelopeLimit limit) {
  switch (limit) {
    case EnvelopeLimit::kLiftMaximum: return "lift maximum";
    case EnvelopeLimit::kLiftMinimum: return "lift minimum";
    case EnvelopeLimit::kFrictionMaximum: return "friction maximum";
    case EnvelopeLimit::kFrictionMinimum: return "friction minimum";
    case EnvelopeLimit::kStop: return "stop";
    case EnvelopeLimit::kAngleRange: return "angle range";
    case EnvelopeLimit::kTorque: return "torque";
    case EnvelopeLimit::kCurrent: return "current";
    case EnvelopeLimit::kVoltage: return "voltage";
  }
  return "unknown";
}

TractionEnvelope traction_envelope(const VehiclePlantParameters& p, const TractionLimits& limits, double speed_m_per_s) {
  check_inputs(p, limits, speed_m_per_s);
  const SteadyState state(p, speed_m_per_s);
  const auto [holdable_N_m, motor_limit] = holdable_torque(p, limits);
  const double alpha0 = p.base.trim_angle_rad;

  TractionEnvelope out;
  out.speed_m_per_s = speed_m_per_s;
  out.reference_speed_m_per_s = p.base.speed_m_per_s;
  out.holdable_torque_N_m = holdable_N_m;
  out.motor_limit = motor_limit;
  out.trim = state.point(alpha0, EnvelopeLimit::kLiftMaximum);
  if (std::abs(out.trim.hold_torque_N_m) > holdable_N_m) {
    throw std::invalid_argument(fmt::format(
        "traction capacity at {} m/s: the trim at aero.trim_angle_rad = {} rad needs tau0 = {:.6g} N*m, beyond what "
        "{} allows ({:.6g} N*m on the flap axis)",
        speed_m_per_s, alpha0, out.trim.hold_torque_N_m, motor_limit_key(motor_limit), holdable_N_m));
  }
  const EnvelopeLimit range_limit = limits.stops.enabled ? EnvelopeLimit::kStop : EnvelopeLimit::kAngleRange;
  out.lowest = range_end(state, alpha0, limits.stops.angle_min_rad, holdable_N_m, motor_limit, range_limit);
  out.highest = range_end(state, alpha0, limits.stops.angle_max_rad, holdable_N_m, motor_limit, range_limit);
  out.increase = extremum(state, out.lowest, out.highest, true, p.tire.load_sensitivity);
  out.reduction = extremum(state, out.lowest, out.highest, false, p.tire.load_sensitivity);
  return out;
}

TractionEnvelope traction_capacity(const VehiclePlantParameters& p, const TractionLimits& limits, double speed_m_per_s) {
  VehiclePlantParameters at_speed = p;
  at_speed.base.speed_m_per_s = speed_m_per_s;
  return traction_envelope(at_speed, limits, speed_m_per_s);
}

std::vector<TractionEnvelope> traction_capacity_over_speeds(const VehiclePlantParameters& p,
                                                            const TractionLimits& limits,
                                                            const std::vector<double>& speeds_m_per_s) {
  std::vector<TractionEnvelope> out;
  out.reserve(speeds_m_per_s.size());
  for (double v : speeds_m_per_s) out.push_back(traction_capacity(p, limits, v));
  return out;
}

SteadyFlapPoint steady_point_for_demand(const VehiclePlantParameters& p, const TractionLimits& limits,
                                        double speed_m_per_s, double demand_N) {
  if (!std::isfinite(demand_N)) {
    throw std::invalid_argument(fmt::format("traction capacity: demand = {} N: expected a finite demand", demand_N));
  }
  VehiclePlantParameters at_speed = p;
  at_speed.base.speed_m_per_s = speed_m_per_s;
  const TractionEnvelope e = traction_envelope(at_speed, limits, speed_m_per_s);
  const SteadyFlapPoint& edge = demand_N >= 0.0 ? e.increase : e.reduction;
  if (demand_N == 0.0) return e.trim;
  if (demand_N >= 0.0 ? demand_N > edge.traction_delta_N : demand_N < edge.traction_delta_N) {
    throw std::invalid_argument(fmt::format("traction capacity at {} m/s: a demand of {} N is beyond the {} of {:.6g} N "
                                            "(limited by: {})",
                                            speed_m_per_s, demand_N, demand_N > 0.0 ? "capacity" : "largest reduction",
                                            edge.traction_delta_N, to_string(edge.limit)));
  }
  if (demand_N == edge.traction_delta_N) return edge;
  const SteadyState state(at_speed, speed_m_per_s);
  const auto excess = [&state, demand_N](double alpha) { return state.traction_delta_N(alpha) - demand_N; };
  return state.point(bracketed_root(excess, e.trim.alpha_rad, edge.alpha_rad), edge.limit);
}

DemandSpeedRange demand_speed_range(const VehiclePlantParameters& p, const TractionLimits& limits, double demand_N) {
  if (!std::isfinite(demand_N)) {
    throw std::invalid_argument(fmt::format("traction capacity: demand = {} N: expected a finite demand", demand_N));
  }
  const double v_nom = p.base.speed_m_per_s;
  const auto margin = [&p, &limits, demand_N](double v) {
    return traction_envelope(p, limits, v).increase.traction_delta_N - demand_N;
  };
  DemandSpeedRange out;
  out.demand_N = demand_N;
  out.nominal_speed_m_per_s = v_nom;
  out.floor_speed_m_per_s = p.vehicle.floor_speed_m_per_s;
  const TractionEnvelope nominal = traction_envelope(p, limits, v_nom);
  out.capacity_at_nominal_N = nominal.increase.traction_delta_N;
  out.deliverable_at_nominal = demand_N <= out.capacity_at_nominal_N;
  out.limit_at_lowest = nominal.increase.limit;
  if (!out.deliverable_at_nominal) {
    out.lowest_speed_m_per_s = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  const double v_floor = std::min(v_nom, out.floor_speed_m_per_s);
  const int n = std::max(1, static_cast<int>(std::ceil((v_nom - v_floor) / kSpeedStep_m_per_s)));
  double previous = v_nom;
  out.lowest_speed_m_per_s = v_floor;
  for (int k = 1; k <= n && v_floor < v_nom; ++k) {
    const double v = k == n ? v_floor : v_nom - (v_nom - v_floor) * static_cast<double>(k) / n;
    if (margin(v) < 0.0) {
      out.lowest_speed_m_per_s = bracketed_root(margin, previous, v);
      break;
    }
    previous = v;
  }
  out.limit_at_lowest = traction_envelope(p, limits, out.lowest_speed_m_per_s).increase.limit;
  return out;
}

}  // namespace aero::models
