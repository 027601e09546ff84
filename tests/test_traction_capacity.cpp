// Traction capacity (models/traction_capacity.hpp) against independent references: the flat
// plate's closed forms (lift maximum at 45°, a stop below it, the torque, current and voltage
// limits, v² scaling, the braking edge), the seed law's range edge, and on configs/high-fidelity.toml
// the plant's own Newton trim at the capacity angle and a brute-force dense grid.
#include "aero/app/config.hpp"
#include "aero/app/scenario.hpp"
#include "aero/core/trim.hpp"
#include "aero/models/traction_capacity.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

using aero::Vector;
using namespace aero::models;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double kPi = std::numbers::pi;

/// The seed's geometry and mass with the flat-plate law, centroid centre of pressure, ideal motor,
/// rigid tyre, constant μ: the plant for which the closed forms below hold.
VehiclePlantParameters flat_plate(double speed_m_per_s) {
  VehiclePlantParameters p;
  p.base.aero_model = AeroModel::kFlatPlate;
  p.base.trim_angle_rad = 0.35;  // configs/high-fidelity.toml's trim, ≈ 20°
  p.base.speed_m_per_s = speed_m_per_s;
  return p;
}

TractionLimits stops(double lower_rad, double upper_rad, double torque_limit_N_m = 0.0) {
  TractionLimits limits;
  limits.stops.enabled = true;
  limits.stops.angle_min_rad = lower_rad;
  limits.stops.angle_max_rad = upper_rad;
  limits.torque_limit_N_m = torque_limit_N_m;
  return limits;
}

/// q·A [N] of the seed geometry at speed v.
double dynamic_force_N(const VehiclePlantParameters& p, double v) {
  return 0.5 * p.base.air_density_kg_per_m3 * v * v * p.base.flap_span_m * p.base.flap_chord_m;
}

/// Closed form, flat plate with constant μ: ΔF_f(α) = μ·q·A·C_N90·(sin α cos α − sin α₀ cos α₀).
double flat_plate_traction_N(const VehiclePlantParameters& p, double v, double alpha) {
  const double alpha0 = p.base.trim_angle_rad;
  return p.base.friction_coefficient * dynamic_force_N(p, v) * p.aero.normal_force_coefficient_90 *
         (std::sin(alpha) * std::cos(alpha) - std::sin(alpha0) * std::cos(alpha0));
}

/// Closed form, flat plate at the centroid: the hinge torque is
/// q·A·(L/2)·(C_L cos α + C_D sin α) = q·A·(L/2)·(C_N90 + C_D0)·sin α  (C_N(cos²α + sin²α) = C_N).
double flat_plate_torque_per_sin_N_m(const VehiclePlantParameters& p, double v) {
  return dynamic_force_N(p, v) * 0.5 * p.base.flap_chord_m *
         (p.aero.normal_force_coefficient_90 + p.aero.zero_lift_drag_coefficient);
}

aero::app::Config high_fidelity(const std::vector<std::string>& assignments = {}) {
  return aero::app::load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml", assignments);
}

/// The plant's own steady state with the flap held at α (a second method): aero::trim's Newton
/// solve on the full nonlinear right-hand side (tyre, motor current loop, load-sensitive friction),
/// started from the plant's trim, and the outputs there.
Vector newton_steady_outputs(const VehiclePlantParameters& p, double alpha_rad) {
  const VehicleLayout layout = vehicle_layout(p);
  const VehicleTrim start = vehicle_trim(p);
  aero::TrimSpec spec;
  spec.x_guess = start.x;
  spec.x_guess[layout.alpha] = alpha_rad;
  spec.u_guess = start.u;
  spec.state_fixed.assign(static_cast<std::size_t>(layout.n_states), false);
  spec.state_fixed[static_cast<std::size_t>(layout.alpha)] = true;
  spec.input_fixed = {false, true, true, true};
  const aero::TrimResult r = aero::trim(vehicle_control_system(p), spec);
  REQUIRE(r.converged);
  Vector y(vehicle::kNumOutputs);
  vehicle_outputs<double>(p, layout, r.x, r.u, y);
  return y;
}

}  // namespace

TEST_CASE("flat plate: the maximum is the lift maximum at 45 degrees, the minimum the lower stop",
          "[capacity][flat-plate]") {
  const VehiclePlantParameters p = flat_plate(40.0);
  const TractionEnvelope e = traction_capacity(p, stops(0.0, kPi / 2.0), 40.0);
  // C_L = C_N90 sin α cos α = (C_N90/2) sin 2α peaks at π/4 (Brent: α to ≈ √ε; ΔF_f is flat there).
  CHECK_THAT(e.increase.alpha_rad, WithinAbs(kPi / 4.0, 1e-6));
  CHECK(e.increase.limit == EnvelopeLimit::kLiftMaximum);
  CHECK_THAT(e.increase.traction_delta_N, WithinRel(flat_plate_traction_N(p, 40.0, kPi / 4.0), 1e-12));
  // Hand value: μ q A C_N90 (½ − ½ sin 0.7) = 0.7 · 147 · 1.98 · 0.17789 = 36.24 N.
  CHECK_THAT(e.increase.traction_delta_N, WithinAbs(36.24, 0.01));
  CHECK(e.reduction.alpha_rad == 0.0);
  CHECK(e.reduction.limit == EnvelopeLimit::kStop);
  CHECK_THAT(e.reduction.traction_delta_N, WithinRel(flat_plate_traction_N(p, 40.0, 0.0), 1e-12));
  CHECK(e.trim.traction_delta_N == 0.0);
  CHECK(e.lowest.limit == EnvelopeLimit::kStop);
  CHECK(e.highest.limit == EnvelopeLimit::kStop);
  CHECK(e.highest.alpha_rad == kPi / 2.0);
  // The hold torque at the maximum is the closed-form hinge torque.
  CHECK_THAT(e.increase.hold_torque_N_m, WithinRel(flat_plate_torque_per_sin_N_m(p, 40.0) * std::sin(kPi / 4.0), 1e-9));

  // Stops that put 45° between grid points (0.05° cells from 0.0123 rad): the refinement, not the
  // grid, finds the maximum (a grid point would miss α by up to 4·10⁻⁴ rad, ΔF_f by ≈ 10⁻⁶ of it).
  const TractionEnvelope off_grid = traction_capacity(p, stops(0.0123, 1.5), 40.0);
  CHECK_THAT(off_grid.increase.alpha_rad, WithinAbs(kPi / 4.0, 1e-6));
  CHECK_THAT(off_grid.increase.traction_delta_N, WithinRel(flat_plate_traction_N(p, 40.0, kPi / 4.0), 1e-12));

  // With the stops off the same angles bound the model's range, named as such.
  TractionLimits off = stops(0.0, kPi / 2.0);
  off.stops.enabled = false;
  const TractionEnvelope free = traction_capacity(p, off, 40.0);
  CHECK(free.reduction.limit == EnvelopeLimit::kAngleRange);
  CHECK(free.increase.limit == EnvelopeLimit::kLiftMaximum);
}

TEST_CASE("flat plate: a stop below 45 degrees limits the maximum there", "[capacity][flat-plate]") {
  const VehiclePlantParameters p = flat_plate(40.0);
  const TractionEnvelope e = traction_capacity(p, stops(0.1, 0.6), 40.0);
  CHECK(e.increase.alpha_rad == 0.6);
  CHECK(e.increase.limit == EnvelopeLimit::kStop);
  CHECK_THAT(e.increase.traction_delta_N, WithinRel(flat_plate_traction_N(p, 40.0, 0.6), 1e-12));
  CHECK(e.reduction.alpha_rad == 0.1);
  CHECK_THAT(e.reduction.traction_delta_N, WithinRel(flat_plate_traction_N(p, 40.0, 0.1), 1e-12));
}

TEST_CASE("flat plate: torque, current and voltage limits end the range where the hold torque reaches them",
          "[capacity][flat-plate][motor]") {
  VehiclePlantParameters p = flat_plate(40.0);
  const double per_sin = flat_plate_torque_per_sin_N_m(p, 40.0);
  const double tau0 = per_sin * std::sin(p.base.trim_angle_rad);
  // A limit 20 % above the trim torque: τ_h = per_sin·sin α reaches it at α* = asin(1.2 sin α₀),
  // below 45°, so the motor, not the lift, sets the maximum.
  const double limit = 1.2 * tau0;
  const double alpha_star = std::asin(1.2 * std::sin(p.base.trim_angle_rad));
  REQUIRE(alpha_star < kPi / 4.0);

  SECTION("torque limit") {
    const TractionEnvelope e = traction_capacity(p, stops(0.0, kPi / 2.0, limit), 40.0);
    CHECK(e.motor_limit == EnvelopeLimit::kTorque);
    CHECK(e.highest.limit == EnvelopeLimit::kTorque);
    CHECK_THAT(e.highest.alpha_rad, WithinAbs(alpha_star, 1e-12));
    CHECK(e.increase.limit == EnvelopeLimit::kTorque);
    CHECK_THAT(e.increase.alpha_rad, WithinAbs(alpha_star, 1e-12));
    CHECK_THAT(e.increase.hold_torque_N_m, WithinRel(limit, 1e-12));
    CHECK_THAT(e.increase.traction_delta_N, WithinRel(flat_plate_traction_N(p, 40.0, alpha_star), 1e-9));
    CHECK(e.lowest.limit == EnvelopeLimit::kStop);  // less lift needs less torque
  }
  SECTION("current limit of the dc motor") {
    p.motor.model = MotorModel::kDc;
    const double per_ampere = p.motor.gear_efficiency * p.motor.gear_ratio * p.motor.torque_constant_N_m_per_A;
    p.motor.current_limit_A = limit / per_ampere;
    const TractionEnvelope e = traction_capacity(p, stops(0.0, kPi / 2.0, 10.0 * limit), 40.0);
    CHECK(e.motor_limit == EnvelopeLimit::kCurrent);
    CHECK(e.increase.limit == EnvelopeLimit::kCurrent);
    CHECK_THAT(e.increase.alpha_rad, WithinAbs(alpha_star, 1e-10));
    CHECK_THAT(e.increase.motor_current_A, WithinRel(p.motor.current_limit_A, 1e-10));
  }
  SECTION("supply voltage of the dc motor (stall: V = R i)") {
    p.motor.model = MotorModel::kDc;
    const double per_ampere = p.motor.gear_efficiency * p.motor.gear_ratio * p.motor.torque_constant_N_m_per_A;
    p.motor.supply_voltage_V = p.motor.resistance_ohm * limit / per_ampere;
    REQUIRE(p.motor.supply_voltage_V / p.motor.resistance_ohm < p.motor.current_limit_A);
    const TractionEnvelope e = traction_capacity(p, stops(0.0, kPi / 2.0), 40.0);
    CHECK(e.increase.limit == EnvelopeLimit::kVoltage);
    CHECK_THAT(e.increase.alpha_rad, WithinAbs(alpha_star, 1e-10));
  }
}

TEST_CASE("flat plate: the capacity grows with v squared at the same angle", "[capacity][flat-plate]") {
  const VehiclePlantParameters p = flat_plate(40.0);
  const std::vector<TractionEnvelope> e = traction_capacity_over_speeds(p, stops(0.0, kPi / 2.0), {20.0, 60.0});
  REQUIRE(e.size() == 2);
  CHECK(e[0].speed_m_per_s == 20.0);
  CHECK(e[0].reference_speed_m_per_s == 20.0);
  CHECK_THAT(e[1].increase.traction_delta_N / e[0].increase.traction_delta_N, WithinRel(9.0, 1e-10));
  CHECK_THAT(e[1].increase.alpha_rad, WithinAbs(e[0].increase.alpha_rad, 1e-6));
}

TEST_CASE("strong load sensitivity: the friction law's own maximum limits the traction inside the range",
          "[capacity][friction]") {
  // μ₀·F_N·(1 + p_D2·(F_N − F_N0)/F_N0) peaks at F_N* = F_N0·(p_D2 − 1)/(2·p_D2) (d/dF_N = 0). With
  // p_D2 = −0.9 and a light 60 kg corner at 60 m/s, F_N* − m·g lies between the trim lift and the
  // flat plate's lift maximum, so the flap stops short of 45°, at F_L(α*) = F_N* − m·g on the
  // rising side: α* = ½·asin(2·(F_N* − m·g)/(q·A·C_N90)).
  VehiclePlantParameters p = flat_plate(60.0);
  p.base.corner_mass_kg = 60.0;
  p.tire.unsprung_mass_kg = 10.0;
  p.tire.load_sensitivity = -0.9;
  const double mu0 = p.base.friction_coefficient;
  const double weight_N = p.base.corner_mass_kg * p.base.gravity_m_per_s2;
  const double qa_cn = dynamic_force_N(p, 60.0) * p.aero.normal_force_coefficient_90;
  const double f0 = qa_cn * std::sin(0.35) * std::cos(0.35) + weight_N;
  const double f_star = f0 * (-0.9 - 1.0) / (2.0 * -0.9);
  REQUIRE(f_star - weight_N < 0.5 * qa_cn);
  const double alpha_star = 0.5 * std::asin(2.0 * (f_star - weight_N) / qa_cn);
  const TractionEnvelope e = traction_capacity(p, stops(0.0, kPi / 2.0), 60.0);
  CHECK(e.increase.limit == EnvelopeLimit::kFrictionMaximum);
  CHECK_THAT(e.increase.alpha_rad, WithinAbs(alpha_star, 1e-6));
  CHECK_THAT(e.increase.traction_delta_N, WithinRel(mu0 * (f_star * (1.0 - 0.9 * (f_star - f0) / f0) - f0), 1e-10));
}

TEST_CASE("seed law: lift rises with the angle, so the range's end sets the maximum", "[capacity][seed]") {
  const VehiclePlantParameters p;  // the seed plant: C_L = 2πα, trim at 45°, 40 m/s
  TractionLimits limits;            // stops off at 0 and π/2, no torque limit
  const TractionEnvelope e = traction_capacity(p, limits, p.base.speed_m_per_s);
  CHECK(e.increase.alpha_rad == kPi / 2.0);
  CHECK(e.increase.limit == EnvelopeLimit::kAngleRange);
  // ΔF_f = μ q A 2π (π/2 − π/4) (rigid tyre, constant μ).
  CHECK_THAT(e.increase.traction_delta_N,
             WithinRel(p.base.friction_coefficient * dynamic_force_N(p, 40.0) * 2.0 * kPi * (kPi / 4.0), 1e-12));
  // The trim hold torque is the plant's trim (Newton on the full system, a second method).
  CHECK_THAT(e.trim.hold_torque_N_m, WithinRel(vehicle_trim(p).torque_N_m, 1e-9));
}

TEST_CASE("braking: the demand stays deliverable down to the speed where the largest lift falls to it",
          "[capacity][braking]") {
  const VehiclePlantParameters p = flat_plate(60.0);
  const TractionLimits limits = stops(0.0, kPi / 2.0);
  // Against the trim at 60 m/s, max ΔF_f(v) = μ(½ρv²A·C_N90/2 − F_L(α₀, 60)); it equals D at
  // v = sqrt((D/μ + F_L0)/(½ρA·C_N90/2)).
  const double fl0 = dynamic_force_N(p, 60.0) * p.aero.normal_force_coefficient_90 * std::sin(0.35) * std::cos(0.35);
  const double per_v2 =
      0.5 * p.base.air_density_kg_per_m3 * p.base.flap_span_m * p.base.flap_chord_m * p.aero.normal_force_coefficient_90 * 0.5;
  for (double demand : {0.0, 20.0}) {
    const DemandSpeedRange r = demand_speed_range(p, limits, demand);
    CHECK(r.deliverable_at_nominal);
    CHECK(r.nominal_speed_m_per_s == 60.0);
    CHECK_THAT(r.lowest_speed_m_per_s, WithinRel(std::sqrt((demand / p.base.friction_coefficient + fl0) / per_v2), 1e-9));
    CHECK(r.limit_at_lowest == EnvelopeLimit::kLiftMaximum);
  }
  // Zero room: v* = 60·sqrt(sin 2α₀) = 60·sqrt(sin 0.7) = 48.16 m/s (hand value).
  CHECK_THAT(demand_speed_range(p, limits, 0.0).lowest_speed_m_per_s, WithinAbs(48.16, 0.01));
  // A demand above the capacity at 60 m/s is not deliverable at all.
  const DemandSpeedRange beyond = demand_speed_range(p, limits, 1e4);
  CHECK_FALSE(beyond.deliverable_at_nominal);
  CHECK(std::isnan(beyond.lowest_speed_m_per_s));
  // A demand below −μ·F_L(α₀, 60) (the flap at 45° always gives more) holds down to the floor.
  CHECK(demand_speed_range(p, limits, -p.base.friction_coefficient * fl0).lowest_speed_m_per_s ==
        p.vehicle.floor_speed_m_per_s);
}

TEST_CASE("high-fidelity car: the capacity is the plant's own steady state and the best of a dense grid",
          "[capacity][high-fidelity]") {
  const aero::app::Config c = high_fidelity();
  const TractionLimits limits = aero::app::traction_limits(c.actuator);
  CHECK(limits.stops.enabled);
  CHECK(limits.torque_limit_N_m == 75.0);
  for (double v : {20.0, 40.0, 60.0}) {
    CAPTURE(v);
    const TractionEnvelope e = traction_capacity(c.plant, limits, v);
    VehiclePlantParameters at_v = c.plant;
    at_v.base.speed_m_per_s = v;
    // Second method: Newton on the full nonlinear plant with the flap held at the capacity angle
    // (deflecting tyre, dc motor, p_D2 = −0.1): the same traction, torque and current.
    const Vector y = newton_steady_outputs(at_v, e.increase.alpha_rad);
    CHECK_THAT(y[vehicle::kTractionDelta], WithinRel(e.increase.traction_delta_N, 1e-8));
    CHECK_THAT(y[vehicle::kMotorTorque], WithinRel(e.increase.hold_torque_N_m, 1e-8));
    CHECK_THAT(y[vehicle::kMotorCurrent], WithinRel(e.increase.motor_current_A, 1e-8));
    // Third: a brute-force grid of 10⁵ + 1 angles over the stops never beats the result, and its
    // best point is within the grid's resolution (ΔF_f'' ~ μ q A C_N90·2 ⇒ ≤ 1e-7 N at 8e-6 rad).
    double best = -std::numeric_limits<double>::infinity();
    const VehicleLayout layout = vehicle_layout(at_v);
    for (int k = 0; k <= 100'000; ++k) {
      const double alpha = kPi / 2.0 * k / 100'000.0;
      const double fl = vehicle_aero_loads<double, double>(at_v, alpha, v).downforce_N;
      const double fn = fl + at_v.base.corner_mass_kg * at_v.base.gravity_m_per_s2;
      const NormalLoad<double> load{fn - layout.constants.static_normal_force_N, fn, 0.0};
      best = std::max(best, traction_delta_N<double>(at_v, layout, load));
    }
    CHECK(best <= e.increase.traction_delta_N + 1e-9);
    CHECK_THAT(best, WithinAbs(e.increase.traction_delta_N, 1e-6));
    // The stall model is the flat plate above ≈ 20°, so the lift maximum sits at 45° to within the
    // tanh tail (σ(45°) = 1 − 3·10⁻¹⁰) and the torque limit (75 N·m) is not reached.
    CHECK(e.increase.limit == EnvelopeLimit::kLiftMaximum);
    CHECK_THAT(e.increase.alpha_rad, WithinAbs(kPi / 4.0, 1e-4));
    CHECK(e.increase.hold_torque_N_m < 75.0);
  }
}

TEST_CASE("steady_point_for_demand: the angle whose steady state delivers the demand", "[capacity]") {
  // Flat plate, constant μ: ΔF_f(α) = μ q A C_N90 (sin α cos α − sin α₀ cos α₀), so the angle for a
  // demand d is α = ½ asin(2 (d/(μ q A C_N90) + sin α₀ cos α₀)) below 45° (the closed form).
  const VehiclePlantParameters p = flat_plate(40.0);
  const TractionLimits limits = stops(0.0, kPi / 2.0);
  for (const double v : {30.0, 50.0}) {
    const double scale = p.base.friction_coefficient * dynamic_force_N(p, v) * p.aero.normal_force_coefficient_90;
    const double s0 = std::sin(p.base.trim_angle_rad) * std::cos(p.base.trim_angle_rad);
    const double capacity = traction_capacity(p, limits, v).increase.traction_delta_N;
    for (const double fraction : {0.25, 0.5, 0.9}) {
      const double d = fraction * capacity;
      CAPTURE(v, d);
      const SteadyFlapPoint s = steady_point_for_demand(p, limits, v, d);
      CHECK_THAT(s.alpha_rad, WithinAbs(0.5 * std::asin(2.0 * (d / scale + s0)), 1e-9));
      CHECK_THAT(s.traction_delta_N, WithinAbs(d, 1e-9 * capacity));
    }
    CHECK(steady_point_for_demand(p, limits, v, 0.0).alpha_rad == p.base.trim_angle_rad);
    const double reduction = traction_capacity(p, limits, v).reduction.traction_delta_N;
    CHECK_THAT(steady_point_for_demand(p, limits, v, 0.5 * reduction).traction_delta_N,
               WithinAbs(0.5 * reduction, 1e-9 * capacity));
    CHECK_THROWS_WITH(steady_point_for_demand(p, limits, v, 1.01 * capacity),
                      Contains("is beyond the capacity") && Contains("lift maximum"));
  }
  // The high-fidelity car (deflecting tyre, p_D2, dc motor): Newton on the whole plant with the
  // flap held at the returned angle gives the demanded traction (a second method).
  const aero::app::Config c = high_fidelity();
  VehiclePlantParameters at40 = c.plant;
  at40.base.speed_m_per_s = 40.0;
  const SteadyFlapPoint s = steady_point_for_demand(c.plant, aero::app::traction_limits(c.actuator), 40.0, 16.0);
  CHECK_THAT(newton_steady_outputs(at40, s.alpha_rad)[vehicle::kTractionDelta], WithinAbs(16.0, 1e-7));
}

TEST_CASE("bad input is refused with a message naming the value", "[capacity][bad-input]") {
  const VehiclePlantParameters p = flat_plate(40.0);
  const TractionLimits limits = stops(0.0, kPi / 2.0);
  for (double v : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    CHECK_THROWS_AS(traction_capacity(p, limits, v), std::invalid_argument);
  }
  CHECK_THROWS_WITH(traction_capacity(p, limits, -1.0), Contains("speed = -1 m/s"));
  CHECK_THROWS_WITH(traction_capacity(p, stops(1.0, 0.5), 40.0), Contains("actuator.angle_min_rad = 1"));
  CHECK_THROWS_WITH(traction_capacity(p, stops(0.5, 1.0), 40.0), Contains("aero.trim_angle_rad = 0.35 lies outside"));
  CHECK_THROWS_WITH(traction_capacity(p, stops(0.0, 1.0, -2.0), 40.0), Contains("actuator.torque_limit_N_m = -2"));
  // A limit below the trim torque: the trim itself cannot be held.
  CHECK_THROWS_WITH(traction_capacity(p, stops(0.0, 1.0, 1.0), 40.0),
                    Contains("actuator.torque_limit_N_m") && Contains("needs tau0"));
  VehiclePlantParameters bad = p;
  bad.base.corner_mass_kg = -1.0;
  CHECK_THROWS_AS(traction_capacity(bad, limits, 40.0), std::invalid_argument);
  CHECK_THROWS_WITH(demand_speed_range(p, limits, std::numeric_limits<double>::quiet_NaN()), Contains("demand"));
}
