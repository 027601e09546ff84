#include "aero/models/vehicle_system.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace aero::models {
namespace {

/// How far inside a stop a flap that leaves it restarts [rad]: far above the event-time tolerance
/// times any flap rate, far below any angle of interest.
constexpr double kStopClearance_rad = 1e-9;
/// A rebound slower than this only chatters [rad/s]: the flap stays on the stop instead.
constexpr double kNegligibleRebound_rad_per_s = 1e-6;

enum StopEvent : std::size_t { kLowerContact, kUpperContact, kRelease, kNumStopEvents };

}  // namespace

VehicleSignalMap::VehicleSignalMap(const VehiclePlantParameters& p)
    : alpha_(vehicle_layout(p).alpha),
      dc_(p.motor.model == MotorModel::kDc),
      deflecting_(p.tire.model == TireModel::kDeflecting),
      braking_(p.vehicle.speed_profile == SpeedProfile::kBraking),
      road_(p.road.profile != RoadProfile::kFlat) {
  signals_ = {{"torque", "N_m"},     {"alpha", "rad"},    {"downforce", "N"},
              {"normal_force", "N"}, {"traction", "N"},   {"electrical_power", "W"}};
  if (dc_) {
    signals_.push_back({"motor_current", "A"});
    signals_.push_back({"motor_voltage", "V"});
  }
  if (deflecting_) signals_.push_back({"tire_deflection", "m"});
  if (braking_) signals_.push_back({"speed", "m_per_s"});
  if (road_) signals_.push_back({"road_height", "m"});
}

void VehicleSignalMap::evaluate(VectorConstRef x, VectorConstRef u, VectorConstRef y, VectorRef out) const {
  using namespace vehicle;
  out[0] = u[kTorqueCommand];
  out[1] = x[alpha_];
  out[2] = y[kDownforce];
  out[3] = y[kNormalForce];
  out[4] = y[kTractionDelta];
  out[5] = y[kElectricalPower];
  Eigen::Index k = 6;
  if (dc_) {
    out[k++] = y[kMotorCurrent];
    out[k++] = y[kMotorVoltage];
  }
  if (deflecting_) out[k++] = y[kTireDeflection];
  if (braking_) out[k++] = u[kSpeed];
  if (road_) out[k++] = u[kRoadHeight];
}

VehiclePlant::VehiclePlant(const VehiclePlantParameters& p, const HardStopParameters& stops)
    : p_(p), layout_(vehicle_layout(p)), stops_(stops), map_(std::make_shared<const VehicleSignalMap>(p)) {
  if (stops_.enabled && !(stops_.angle_min_rad < stops_.angle_max_rad)) {
    throw std::invalid_argument(fmt::format("hard stops: the lower stop {} rad must lie below the upper stop {} rad",
                                            stops_.angle_min_rad, stops_.angle_max_rad));
  }
  u_ = Vector::Zero(vehicle::kNumInputs);
  y_ = Vector::Zero(vehicle::kNumOutputs);
}

void VehiclePlant::f(VectorConstRef x, VectorConstRef u, VectorRef xdot) {
  vehicle_rhs<double>(p_, layout_, mode_, x, u, xdot);
}

void VehiclePlant::g(VectorConstRef x, VectorConstRef u, VectorRef y) { vehicle_outputs<double>(p_, layout_, x, u, y); }

void VehiclePlant::output(int i, VectorConstRef x, VectorConstRef u, VectorRef y) {
  if (i != vehicle::kTractionDelta) return g(x, u, y);
  y[i] = traction_delta_N<double>(p_, layout_, vehicle_normal_load<double>(p_, layout_, x, u));
}

void VehiclePlant::jacobian(VectorConstRef x, VectorConstRef u, MatrixRef fx, MatrixRef fu) {
  vehicle_jacobian(p_, layout_, mode_, x, u, fx, fu);
}

void VehiclePlant::output_jacobian(VectorConstRef x, VectorConstRef u, MatrixRef gx, MatrixRef gu) {
  vehicle_output_jacobian(p_, layout_, x, u, gx, gu);
}

std::vector<EventInfo> VehiclePlant::events() const {
  if (!stops_.enabled) return {};
  return {{"flap_lower_stop", -1, true}, {"flap_upper_stop", -1, true}, {"flap_leaves_stop", +1, true}};
}

double VehiclePlant::net_torque(VectorConstRef x, const PlantInputSource& u) {
  u.input(u_);
  return flap_net_torque(p_, layout_, x, u_);
}

double VehiclePlant::event_value(std::size_t i, VectorConstRef x, const PlantInputSource& u) {
  const int ia = layout_.alpha;
  switch (i) {
    case kLowerContact:
      return mode_ != FlapMode::kFree ? 1.0 : x[ia] - stops_.angle_min_rad;  // pinned: no contact to find
    case kUpperContact:
      return mode_ != FlapMode::kFree ? 1.0 : stops_.angle_max_rad - x[ia];
    case kRelease:
      if (mode_ == FlapMode::kPinnedLower) return net_torque(x, u);   // lifts off when τ_net > 0
      if (mode_ == FlapMode::kPinnedUpper) return -net_torque(x, u);  // leaves when τ_net < 0
      return -1.0;
    default: break;
  }
  throw std::out_of_range(fmt::format("vehicle plant: no event #{}", i));
}

EventResponse VehiclePlant::contact(bool upper, VectorRef x, const PlantInputSource& u) {
  const int ia = layout_.alpha;
  const int ir = layout_.alpha_rate;
  const double lo = stops_.angle_min_rad;
  const double hi = stops_.angle_max_rad;
  x[ia] = upper ? hi : lo;
  const double rebound = -stops_.restitution * x[ir];
  const double pressing = net_torque(x, u);
  const bool pushes_in = upper ? pressing > 0.0 : pressing < 0.0;
  if (std::abs(rebound) > kNegligibleRebound_rad_per_s && !(upper ? rebound > 0.0 : rebound < 0.0)) {
    x[ir] = rebound;  // bounce back into the free range
  } else if (pushes_in) {
    x[ir] = 0.0;
    mode_ = upper ? FlapMode::kPinnedUpper : FlapMode::kPinnedLower;
  } else {
    // At rest on the stop but pulled away: free, a hair inside, so that a later contact is a
    // genuine sign change of the contact function (a root that starts at zero is not seen).
    x[ir] = 0.0;
    x[ia] = upper ? hi - kStopClearance_rad : lo + kStopClearance_rad;
  }
  return EventResponse::kContinue;
}

EventResponse VehiclePlant::event_action(std::size_t i, VectorRef x, const PlantInputSource& u) {
  switch (i) {
    case kLowerContact: return contact(false, x, u);
    case kUpperContact: return contact(true, x, u);
    case kRelease:
      x[layout_.alpha] = mode_ == FlapMode::kPinnedUpper ? stops_.angle_max_rad - kStopClearance_rad
                                                         : stops_.angle_min_rad + kStopClearance_rad;
      mode_ = FlapMode::kFree;
      return EventResponse::kContinue;
    default: break;
  }
  throw std::out_of_range(fmt::format("vehicle plant: no event #{}", i));
}

void VehiclePlant::reset_modes(VectorConstRef) { mode_ = FlapMode::kFree; }

void VehiclePlant::evaluate_signals(VectorConstRef x, VectorConstRef u, VectorRef out) {
  g(x, u, y_);
  map_->evaluate(x, u, y_, out);
}

InputFunction vehicle_exogenous_inputs(const VehiclePlantParameters& p) {
  return [p](double t, VectorRef u) {
    const double torque = u[vehicle::kTorqueCommand];
    scenario_inputs(p, t, torque, u);
  };
}

bool has_time_varying_inputs(const VehiclePlantParameters& p) {
  return p.vehicle.speed_profile == SpeedProfile::kBraking || p.road.profile != RoadProfile::kFlat;
}

namespace {

/// The time the car has travelled s_m, by bisection on the monotone distance s(t) (closed form in
/// distance_at); +inf when it never gets there (v ≥ v_f > 0 keeps s(t) unbounded, so only a
/// zero speed can make it unreachable).
double time_at_distance(const VehiclePlantParameters& p, double s_m) {
  if (s_m <= 0.0) return 0.0;
  double hi = 1.0;
  for (int k = 0; distance_at(p, hi) < s_m; ++k) {
    if (k == 200) return std::numeric_limits<double>::infinity();
    hi *= 2.0;
  }
  double lo = 0.0;
  for (int k = 0; k < 200 && hi - lo > 1e-12 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (distance_at(p, mid) < s_m ? lo : hi) = mid;
  }
  return hi;
}

}  // namespace

double disturbance_onset_s(const VehiclePlantParameters& p) {
  double onset = std::numeric_limits<double>::infinity();
  if (p.vehicle.speed_profile == SpeedProfile::kBraking) onset = std::min(onset, p.vehicle.braking_start_s);
  if (p.road.profile == RoadProfile::kSine) onset = 0.0;
  if (p.road.profile == RoadProfile::kBump) onset = std::min(onset, time_at_distance(p, p.road.bump_start_m));
  return onset;
}

bool is_seed_equivalent(const VehiclePlantParameters& p) {
  return is_seed_law(p.base.aero_model) &&
         p.aero.center_of_pressure == CenterOfPressure::kCentroid && p.motor.model == MotorModel::kIdeal &&
         p.motor.damping_N_m_s_per_rad == 0.0 && p.tire.model == TireModel::kRigid && p.tire.load_sensitivity == 0.0;
}

std::vector<RangeRule> physical_ranges(const VehiclePlantParameters& p, const HardStopParameters& stops) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<RangeRule> rules;
  if (!stops.enabled) {
    rules.push_back({"alpha", stops.angle_min_rad, stops.angle_max_rad, true, "flap angle",
                     "the flap's travel from actuator.angle_min_rad to actuator.angle_max_rad, with the hard stops off "
                     "(actuator.hard_stops = false)"});
  }
  if (p.tire.model == TireModel::kRigid) {
    rules.push_back({"normal_force", 0.0, inf, true, "normal force",
                     "the rigid tyre (tire.model = \"rigid\") cannot pull the car down; the wheel would lift off"});
  }
  rules.push_back({"speed", 0.0, inf, true, "speed", "the car would be reversing"});
  const double i_max = p.motor.current_limit_A;
  rules.push_back({"motor_current", -i_max, i_max, false, "motor current",
                   "the drive's peak current motor.current_limit_A; the real drive would trip"});
  const double v_sup = p.motor.supply_voltage_V;
  rules.push_back({"motor_voltage", -v_sup, v_sup, false, "motor voltage", "the supply motor.supply_voltage_V"});
  return rules;
}

RunSummary summarize_run(const std::vector<double>& t, const std::vector<SignalInfo>& signals,
                         const std::vector<std::vector<double>>& values, const std::vector<RangeRule>& ranges) {
  const auto signal = [&](const std::string& stem) -> const std::vector<double>& {
    return values[static_cast<std::size_t>(signal_index(signals, stem))];
  };
  RunSummary sum;
  const auto& fn = signal("normal_force");
  const auto& alpha = signal("alpha");
  const auto& power = signal("electrical_power");
  sum.min_normal_force_N = *std::min_element(fn.begin(), fn.end());
  sum.peak_alpha_rad = *std::max_element(alpha.begin(), alpha.end());
  sum.min_alpha_rad = *std::min_element(alpha.begin(), alpha.end());
  for (std::size_t k = 1; k < t.size(); ++k) {
    const double dt = t[k] - t[k - 1];
    sum.electrical_energy_J += 0.5 * (power[k] + power[k - 1]) * dt;
    sum.unloaded_time_s += 0.5 * ((fn[k] <= 0.0 ? 1.0 : 0.0) + (fn[k - 1] <= 0.0 ? 1.0 : 0.0)) * dt;
  }
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (signals[i].stem != "motor_current") continue;
    for (double c : values[i]) sum.peak_abs_current_A = std::max(sum.peak_abs_current_A, std::abs(c));
  }
  sum.warnings = check_ranges(ranges, signals, t, values);
  sum.diverged = std::any_of(sum.warnings.begin(), sum.warnings.end(), [](const RangeWarning& w) { return w.diverges; });
  return sum;
}

}  // namespace aero::models
