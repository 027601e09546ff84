// The vehicle plant: the seed plant (models/seed_plant.hpp) generalised with switchable extensions,
// every one of them OFF by default, in which case the plant reproduces the seed plant bit for bit
// (the same floating-point operations in the same order).
//
// Inputs u = [τ_cmd, v, r, ṙ]: torque command [N·m], vehicle speed [m/s], road height under the
// tyre [m] (positive up) and its rate [m/s]. Speed and road are inputs so the plant stays
// time-invariant (trim and linearise at v = v_nom, r = ṙ = 0); `speed_at`, `distance_at` and
// `road_at` below give them as functions of time for a scenario.
//
// Equations, as the code computes them (q = ½ρv², A = W·L, α = angle of attack):
//
//   Aero coefficients (aero.model):
//     seed, seed-ar : the seed's formulas (aero_loads_at in seed_plant.hpp, called unchanged)
//     flat-plate    : C_N = C_N90·sin α,  C_L = C_N·cos α,  C_D = C_D0 + C_N·sin α
//     stall         : attached  C_L,a = a·α with a = 2π/(1 + 2/AR),  C_D,a = C_D0 + C_L,a²/(π·e·AR)
//                     post-stall: the flat-plate law (C_L,f, C_D,f)
//                     σ = ½·(1 + tanh((α − α_s)/w)),  C = C_a + σ·(C_f − C_a)   (C∞ in α)
//   Centre of pressure (aero.center_of_pressure), distance from the hinge (leading edge):
//     centroid: x_cp = L/2 (seed);  moving: x_cp = L·(f_0 + (f_90 − f_0)·sin α)
//   Forces:   F_L = q·A·C_L (down on the car),  F_D = q·A·C_D
//   Hinge:    τ_aero = F_L·x_cp·cos α + F_D·x_cp·sin α
//
//   Motor (motor.model), torque on the flap axis τ_m:
//     ideal: τ_m = τ_cmd,  J_eff = J
//     dc:    τ_m = η·N·K_t·i,  J_eff = J + N²·J_rotor, and the armature with a current loop:
//            i_ref = clamp(τ_cmd/(η·N·K_t), ±I_max)
//            V     = clamp(K_p·(i_ref − i) + R·i_ref + K_e·N·α', ±V_sup),  K_p = ω_c·L_a − R
//            L_a·i' = V − R·i − K_e·N·α'
//            (unsaturated: L_a·i' = (K_p + R)·(i_ref − i), a first-order loop with pole −ω_c;
//             the clamps are hard: f is continuous but its Jacobian jumps where |τ_cmd| = η·N·K_t·I_max
//             or |V_cmd| = V_sup; there the AutoDiff Jacobian is the one-sided value of the
//             branch taken)
//            η multiplies the motor torque in both directions, also when the flap back-drives
//            the motor (a simplification: a back-driven gearhead has a lower efficiency)
//   Electrical power: P = V·i (dc), P = τ_m·α' (ideal, lossless); P < 0 is regenerated
//   Flap (mode = free):  J_eff·α'' = τ_net,  τ_net = τ_m − τ_aero − c·α'  (flap_net_torque)
//        (mode = pinned at a stop): α' = 0, α'' = 0 (the stop reaction absorbs τ_net)
//
//   Body and tyre (tire.model):
//     rigid (seed; wheel follows the road): x = body displacement below static equilibrium,
//            compression s = x + r,  m·x'' = F_L − F_L(α₀) − k·s − b·s',
//            F_L(α₀) = the trim downforce at the nominal speed base.speed_m_per_s (a constant),
//            ΔF_N = k·s + b·s',  F_N = F_N0 + ΔF_N  (not clipped: a rigid wheel cannot lift off)
//     deflecting: y_b, y_w = body and wheel displacements (down) from their positions with all
//            springs unloaded and the road at 0; m_s = m − m_u (the corner weight m·g is unchanged),
//            s = y_b − y_w,  δ = y_w + r (tyre deflection),  F_s = k·s + b·s',
//            F_N = (δ > 0) ? max(0, k_t·δ + c_t·δ') : 0   (lift-off: F_N = 0, non-smooth at 0),
//            m_s·y_b'' = F_L + m_s·g − F_s,   m_u·y_w'' = m_u·g + F_s − F_N,   ΔF_N = F_N − F_N0
//     F_N0 = F_L(α₀, v_nom) + m·g (the seed's static normal force).
//
//   Friction (tire.load_sensitivity p_D2, Pacejka's convention: μ = p_Dx1 + p_Dx2·df_z, here
//   written μ = μ₀·(1 + p_D2·df_z), i.e. p_D2 = p_Dx2/p_Dx1, df_z = (F_N − F_N0)/F_N0):
//     traction_delta = μ(F_N)·F_N − μ₀·F_N0 = μ₀·ΔF_N·(1 + p_D2·F_N/F_N0)
//                    (computed as μ₀·ΔF_N, the seed's way, when p_D2 = 0),
//     traction       = μ(F_N)·F_N  (μ₀·F_N when p_D2 = 0).
//
// The right-hand side and outputs are templates on the scalar type; Jacobians are exact by
// forward-mode AutoDiff (Eigen's AutoDiffScalar on derivative vectors of fixed capacity, so that
// neither the right-hand side nor the Jacobians allocate).
#pragma once

#include "aero/core/enum_names.hpp"
#include "aero/core/linearize.hpp"
#include "aero/core/types.hpp"
#include "aero/models/seed_plant.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace aero::models {

// ---------------------------------------------------------------------------------------------
// Switches
// ---------------------------------------------------------------------------------------------

// aero.model is the seed header's AeroModel (kAeroModelNames): one enum, stored once, in
// SeedPlantParameters::aero_model (p.base.aero_model), for both plants.

/// aero.center_of_pressure: "centroid" | "moving".
enum class CenterOfPressure { kCentroid, kMoving };
/// motor.model: "ideal" | "dc".
enum class MotorModel { kIdeal, kDc };
/// tire.model: "rigid" | "deflecting".
enum class TireModel { kRigid, kDeflecting };
/// road.profile: "flat" | "bump" | "sine".
enum class RoadProfile { kFlat, kBump, kSine };
/// vehicle.speed_profile: "constant" | "braking".
enum class SpeedProfile { kConstant, kBraking };
/// Flap contact mode for the hybrid hard-stop scenario (the stop angles are configuration).
enum class FlapMode { kFree, kPinnedLower, kPinnedUpper };

/// One name table per switch: to_string, the parsers and the configuration's choices read them.
inline constexpr EnumTable<CenterOfPressure, 2> kCenterOfPressureNames{
    {{"centroid", CenterOfPressure::kCentroid}, {"moving", CenterOfPressure::kMoving}}};
inline constexpr EnumTable<MotorModel, 2> kMotorModelNames{{{"ideal", MotorModel::kIdeal}, {"dc", MotorModel::kDc}}};
inline constexpr EnumTable<TireModel, 2> kTireModelNames{
    {{"rigid", TireModel::kRigid}, {"deflecting", TireModel::kDeflecting}}};
inline constexpr EnumTable<RoadProfile, 3> kRoadProfileNames{
    {{"flat", RoadProfile::kFlat}, {"bump", RoadProfile::kBump}, {"sine", RoadProfile::kSine}}};
inline constexpr EnumTable<SpeedProfile, 2> kSpeedProfileNames{
    {{"constant", SpeedProfile::kConstant}, {"braking", SpeedProfile::kBraking}}};

[[nodiscard]] std::string to_string(CenterOfPressure cp);
[[nodiscard]] std::string to_string(MotorModel model);
[[nodiscard]] std::string to_string(TireModel model);
[[nodiscard]] std::string to_string(RoadProfile profile);
[[nodiscard]] std::string to_string(SpeedProfile profile);
[[nodiscard]] std::string to_string(FlapMode mode);
/// Each parse throws std::invalid_argument naming the unknown value and listing the known ones
/// (aero.model: parse_aero_model in seed_plant.hpp).
[[nodiscard]] CenterOfPressure parse_center_of_pressure(const std::string& name);
[[nodiscard]] MotorModel parse_motor_model(const std::string& name);
[[nodiscard]] TireModel parse_tire_model(const std::string& name);
[[nodiscard]] RoadProfile parse_road_profile(const std::string& name);
[[nodiscard]] SpeedProfile parse_speed_profile(const std::string& name);

// ---------------------------------------------------------------------------------------------
// Parameters (one struct per extension; defaults: unit in brackets, source in parentheses)
// ---------------------------------------------------------------------------------------------

/// Extension 1: aerodynamic coefficients and centre of pressure. The coefficient law itself is
/// `base.aero_model` (SeedPlantParameters), shared with the seed plant; these are its constants.
struct VehicleAeroParameters {
  CenterOfPressure center_of_pressure{CenterOfPressure::kCentroid};  ///< x_cp law (seed: L/2).
  double normal_force_coefficient_90{1.98};   ///< C_N90, normal-force coefficient at 90° [-] (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3: 2-D flat plate normal to the flow, C_D ≈ 1.98; an infinite-span value — finite plates of AR 3.75 give ≈ 1.2).
  double zero_lift_drag_coefficient{0.02};    ///< C_D0, plate drag at zero lift [-] (Hoerner, Fluid-Dynamic Drag, ch. 2: skin friction of both faces, C_f ≈ 0.005 per face at Re = vL/ν ≈ 5·10⁵, plus edge drag; rounded to 0.02).
  double stall_angle_rad{12.0 * std::numbers::pi / 180.0};  ///< α_s, stall angle [rad] (12°; Hoerner & Borst, Fluid-Dynamic Lift, 1975, ch. 4: thin sections and plates stall at ≈ 10–15° at Re ≈ 10⁵–10⁶).
  double stall_blend_width_rad{3.0 * std::numbers::pi / 180.0};  ///< w, width of the tanh blend [rad] (3°; modelling choice, keeps f and ∂f/∂x continuous).
  double span_efficiency{0.7};                ///< e in C_D,i = C_L²/(π·e·AR) [-] (NASA Glenn "Induced drag coefficient" page, the 0.7 the seed-ar variant uses).
  double cp_fraction_small_angle{0.25};       ///< f_0 = x_cp/L as α → 0 [-] (thin-airfoil theory: quarter chord; Anderson, Fundamentals of Aerodynamics, §4.7).
  double cp_fraction_normal{0.5};             ///< f_90 = x_cp/L at 90° [-] (plate normal to the flow: mid-chord by symmetry; Hoerner, Fluid-Dynamic Lift, ch. 2; the sin α interpolation between the two is a modelling choice).
};

/// Extension 2: flap motor. Defaults: maxon RE 40 Ø40 mm, graphite brushes, 150 W, order
/// no. 148877 (24 V winding), maxon catalogue data sheet, with a maxon planetary gearhead GP 42 C
/// 156:1 (3 stages). Note: the seed's trim hold torque (60.7 N·m) is 4× the gearhead's
/// continuous rating (15 N·m) and needs ≈ 18 A, 3× the motor's nominal current (≈ 6 A).
struct MotorParameters {
  MotorModel model{MotorModel::kIdeal};        ///< Motor model (seed: ideal torque source).
  double damping_N_m_s_per_rad{0.0};           ///< c, viscous damping on the flap axis [N·m·s/rad] (seed: 0, any motor model).
  double resistance_ohm{0.299};                ///< R, terminal resistance [Ω] (RE 40 148877 data sheet).
  double inductance_H{0.082e-3};               ///< L_a, terminal inductance [H] (RE 40 148877: 0.082 mH).
  double torque_constant_N_m_per_A{30.2e-3};   ///< K_t [N·m/A] (RE 40 148877: 30.2 mN·m/A).
  double back_emf_constant_V_s_per_rad{60.0 / (2.0 * std::numbers::pi * 317.0)};  ///< K_e [V·s/rad] (RE 40 148877 speed constant 317 rpm/V → 0.03012).
  double rotor_inertia_kg_m2{142.0e-7};        ///< J_rotor [kg·m²] (RE 40 148877: 142 g·cm²).
  double gear_ratio{156.0};                    ///< N, motor turns per flap turn [-] (GP 42 C, 156:1).
  double gear_efficiency{0.72};                ///< η [-] (GP 42 C, 3-stage maximum efficiency 72 %; applied in both directions, also when back-driven: a simplification, docs/high_fidelity.md).
  double supply_voltage_V{24.0};               ///< V_sup, |V| ≤ V_sup [V] (RE 40 148877 nominal voltage).
  double current_limit_A{30.0};                ///< I_max, |i_ref| ≤ I_max [A] (maxon ESCON 70/10 servo controller: 30 A peak output current).
  double current_loop_bandwidth_rad_per_s{2.0 * std::numbers::pi * 1000.0};  ///< ω_c, current-loop closed-loop pole [rad/s] (design choice: 1 kHz, a usual servo-drive current-loop bandwidth and > R/L_a = 3646 rad/s so K_p ≥ 0).
};

/// Extensions 3 and 5: tyre vertical model and load-sensitive friction.
struct TireParameters {
  TireModel model{TireModel::kRigid};          ///< Tyre model (seed: rigid, wheel fixed to the road).
  double unsprung_mass_kg{50.0};               ///< m_u, wheel, hub, brake, half the links [kg] (13 % of the 375 kg corner; Gillespie, Fundamentals of Vehicle Dynamics, 1992, ch. 5: unsprung ≈ 10–15 % of the corner mass; with k and k_t the wheel-hop mode is at 12.0 Hz, Gillespie: 10–12 Hz).
  double stiffness_N_per_m{200'000.0};         ///< k_t, tyre vertical stiffness [N/m] (Gillespie ch. 5: passenger-car tyre rate ≈ an order of magnitude above the ride rate; 200 kN/m ≈ 1140 lb/in).
  double damping_N_s_per_m{0.0};               ///< c_t, tyre vertical damping [N·s/m] (Gillespie ch. 5: tyre damping is small and commonly neglected).
  double load_sensitivity{0.0};                ///< p_D2 = p_Dx2/p_Dx1 [-] (seed: 0, constant μ; Pacejka, Tire and Vehicle Dynamics, 3rd ed., §4.3.2 — passenger-car tyres have p_Dx2 < 0).
};

/// Road profile under the tyre (extension 3), as a function of distance travelled.
struct RoadParameters {
  RoadProfile profile{RoadProfile::kFlat};     ///< Road profile (seed: flat).
  double bump_height_m{0.03};                  ///< h, (1 − cos) bump height [m] (scenario choice).
  double bump_length_m{3.0};                   ///< ℓ, bump length [m] (scenario choice: crossed in 75 ms at 40 m/s, ≈ 13 Hz, near wheel hop).
  double bump_start_m{20.0};                   ///< s_b, distance at which the bump begins [m] (scenario choice: 0.5 s at 40 m/s).
  double sine_amplitude_m{0.01};               ///< A_r, sine amplitude [m] (scenario choice).
  double sine_wavelength_m{3.6};               ///< λ, sine wavelength [m] (scenario choice: 11 Hz at 40 m/s, wheel hop).
};

/// Extension 4: speed profile (starts from base.speed_m_per_s).
struct VehicleMotionParameters {
  SpeedProfile speed_profile{SpeedProfile::kConstant};  ///< Speed profile (seed: constant).
  double braking_start_s{1.0};                 ///< t_b, braking begins [s] (scenario choice).
  double deceleration_m_per_s2{6.867};         ///< a_b [m/s²] (friction-limited braking a = μ·g = 0.7·9.81; Gillespie ch. 3).
  double floor_speed_m_per_s{10.0};            ///< v_f, speed at which braking ends [m/s] (scenario choice: q is 1/16 of nominal).
};

/// Everything: the seed's parameters plus one struct per extension.
struct VehiclePlantParameters {
  SeedPlantParameters base;          ///< The seed plant (v = base.speed_m_per_s is the nominal speed).
  VehicleAeroParameters aero;
  MotorParameters motor;
  TireParameters tire;
  RoadParameters road;
  VehicleMotionParameters vehicle;
};

/// The vehicle parameters equivalent to a seed plant (all extensions off; the aero model is the
/// seed's own `aero_model`).
[[nodiscard]] VehiclePlantParameters vehicle_parameters_from_seed(const SeedPlantParameters& seed);

/// Throws std::invalid_argument naming the key (e.g. "motor.inductance_H") of the first invalid
/// value: every field against its descriptor's bounds (models/vehicle_parameters.hpp, the same
/// records the configuration checks), then m_u < m.
void validate(const VehiclePlantParameters& p);

// ---------------------------------------------------------------------------------------------
// Layouts
// ---------------------------------------------------------------------------------------------

/// Constants derived from the parameters, computed once by vehicle_layout() and read by the
/// right-hand side and outputs instead of being recomputed in every call.
struct VehicleConstants {
  double reference_downforce_N{0.0};    ///< F_L(α₀) at the nominal speed [N] (vehicle_reference_downforce_N)
  double static_normal_force_N{0.0};    ///< F_N0 = F_L(α₀) + m·g [N] (vehicle_static_normal_force_N)
  double effective_inertia_kg_m2{0.0};  ///< J_eff [kg·m²] (flap_effective_inertia_kg_m2)
};

/// What is derived from the parameters once: the state layout — α, α' always first; then the body
/// (rigid: x, x' as in the seed; deflecting: y_b, y_b', y_w, y_w'); then the motor current (dc);
/// −1 = absent — and the constants of the right-hand side.
struct VehicleLayout {
  int alpha{0};
  int alpha_rate{1};
  int compression{-1};          ///< rigid: body displacement below static equilibrium [m]
  int compression_rate{-1};     ///< rigid [m/s]
  int body_displacement{-1};    ///< deflecting: y_b [m], down, from unloaded springs
  int body_velocity{-1};        ///< deflecting [m/s]
  int wheel_displacement{-1};   ///< deflecting: y_w [m], down, from unloaded tyre on road 0
  int wheel_velocity{-1};       ///< deflecting [m/s]
  int motor_current{-1};        ///< dc: i [A]
  int n_states{0};
  std::vector<std::string> state_names;  ///< With units; rigid + ideal gives the seed's names.
  VehicleConstants constants;            ///< Of the parameters the layout was derived from.
};
[[nodiscard]] VehicleLayout vehicle_layout(const VehiclePlantParameters& p);

namespace vehicle {
enum Input : int { kTorqueCommand, kSpeed, kRoadHeight, kRoadRate, kNumInputs };
/// The first four are the seed's outputs, in the seed's order.
enum Output : int {
  kTractionDelta,     ///< μ(F_N)·F_N − μ₀·F_N0 [N]
  kDownforce,         ///< F_L [N]
  kNormalForce,       ///< F_N [N]
  kDrag,              ///< F_D [N]
  kMotorCurrent,      ///< i [A] (ideal motor: 0)
  kMotorVoltage,      ///< V after the clamp [V] (ideal motor: 0)
  kTireDeflection,    ///< δ [m] (rigid: 0)
  kElectricalPower,   ///< dc: V·i; ideal: τ_m·α' [W]; > 0 drawn from the supply, < 0 regenerated (not clipped)
  kTraction,          ///< μ(F_N)·F_N [N]
  kMotorTorque,       ///< τ_m on the flap axis [N·m]
  kNumOutputs
};
}  // namespace vehicle

[[nodiscard]] const std::vector<std::string>& vehicle_input_names();
[[nodiscard]] const std::vector<std::string>& vehicle_output_names();

template <class T>
using DynVector = Eigen::Matrix<T, Eigen::Dynamic, 1>;

// ---------------------------------------------------------------------------------------------
// Scalar helpers (value comparisons for clamps; constants with the right derivative size)
// ---------------------------------------------------------------------------------------------
namespace vehicle_detail {
inline double value_of(double x) { return x; }
template <class D>
double value_of(const Eigen::AutoDiffScalar<D>& x) {
  return x.value();
}
/// A constant of the scalar type of `like` (for AutoDiff: zero derivatives of the same size).
inline double constant_like(double /*like*/, double c) { return c; }
template <class D>
Eigen::AutoDiffScalar<D> constant_like(const Eigen::AutoDiffScalar<D>& like, double c) {
  return Eigen::AutoDiffScalar<D>(c, D::Zero(like.derivatives().size()));
}
/// clamp(x, −limit, limit); hard: the derivative is 0 outside.
template <class T>
T clamp_symmetric(const T& x, double limit) {
  if (value_of(x) > limit) return constant_like(x, limit);
  if (value_of(x) < -limit) return constant_like(x, -limit);
  return x;
}
}  // namespace vehicle_detail

// ---------------------------------------------------------------------------------------------
// Aerodynamics
// ---------------------------------------------------------------------------------------------

template <class T>
struct AeroCoefficients {
  T lift;  ///< C_L [-]
  T drag;  ///< C_D [-]
};

/// Flat plate: C_N = C_N90 sin α, C_L = C_N cos α, C_D = C_D0 + C_N sin α (valid 0…π/2).
template <class T>
[[nodiscard]] AeroCoefficients<T> flat_plate_coefficients(const VehicleAeroParameters& a, const T& alpha) {
  using std::cos;
  using std::sin;
  const T sin_alpha = sin(alpha);
  const T normal = a.normal_force_coefficient_90 * sin_alpha;
  return {normal * cos(alpha), a.zero_lift_drag_coefficient + normal * sin_alpha};
}

/// Attached flow: lifting-line slope a = 2π/(1 + 2/AR) (Prandtl, elliptic loading),
/// C_L = a·α, C_D = C_D0 + C_L²/(π e AR).
template <class T>
[[nodiscard]] AeroCoefficients<T> attached_coefficients(const VehicleAeroParameters& a, double aspect_ratio,
                                                        const T& alpha) {
  constexpr double pi = std::numbers::pi;
  const double slope = 2.0 * pi / (1.0 + 2.0 / aspect_ratio);
  const T cl = slope * alpha;
  return {cl, a.zero_lift_drag_coefficient + cl * cl / (pi * a.span_efficiency * aspect_ratio)};
}

/// σ(α) = ½(1 + tanh((α − α_s)/w)): 0 in attached flow, 1 post-stall.
template <class T>
[[nodiscard]] T stall_blend(const VehicleAeroParameters& a, const T& alpha) {
  using std::tanh;
  return 0.5 * (1.0 + tanh((alpha - a.stall_angle_rad) / a.stall_blend_width_rad));
}

/// Stall model: C = C_attached + σ·(C_flat-plate − C_attached).
template <class T>
[[nodiscard]] AeroCoefficients<T> stall_coefficients(const VehicleAeroParameters& a, double aspect_ratio,
                                                     const T& alpha) {
  const AeroCoefficients<T> att = attached_coefficients<T>(a, aspect_ratio, alpha);
  const AeroCoefficients<T> post = flat_plate_coefficients<T>(a, alpha);
  const T sigma = stall_blend<T>(a, alpha);
  return {att.lift + sigma * (post.lift - att.lift), att.drag + sigma * (post.drag - att.drag)};
}

/// Coefficients, forces and hinge torque at angle α and speed v (S = double or T).
template <class T, class S>
[[nodiscard]] AeroLoads<T> vehicle_aero_loads(const VehiclePlantParameters& p, const T& alpha, const S& speed_m_per_s) {
  using std::cos;
  using std::sin;
  const VehicleAeroParameters& a = p.aero;
  const SeedPlantParameters& b = p.base;
  if (is_seed_law(b.aero_model)) {
    AeroLoads<T> loads = aero_loads_at<T, S>(b, b.aero_model, alpha, speed_m_per_s);
    if (a.center_of_pressure == CenterOfPressure::kCentroid) return loads;  // the seed, unchanged
    const T arm = b.flap_chord_m * (a.cp_fraction_small_angle +
                                    (a.cp_fraction_normal - a.cp_fraction_small_angle) * sin(alpha));
    loads.hinge_torque_N_m = loads.downforce_N * arm * cos(alpha) + loads.drag_N * arm * sin(alpha);
    return loads;
  }
  const double aspect_ratio = b.flap_span_m / b.flap_chord_m;
  const AeroCoefficients<T> c = b.aero_model == AeroModel::kFlatPlate
                                    ? flat_plate_coefficients<T>(a, alpha)
                                    : stall_coefficients<T>(a, aspect_ratio, alpha);
  const S dynamic_pressure_Pa = 0.5 * b.air_density_kg_per_m3 * speed_m_per_s * speed_m_per_s;
  const double area_m2 = b.flap_span_m * b.flap_chord_m;
  const T lift = dynamic_pressure_Pa * area_m2 * c.lift;
  const T drag = dynamic_pressure_Pa * area_m2 * c.drag;
  if (a.center_of_pressure == CenterOfPressure::kCentroid) {
    const double half_chord_m = 0.5 * b.flap_chord_m;
    const T torque = lift * half_chord_m * cos(alpha) + drag * half_chord_m * sin(alpha);
    return {c.lift, c.drag, lift, drag, torque};
  }
  const T arm = b.flap_chord_m * (a.cp_fraction_small_angle +
                                  (a.cp_fraction_normal - a.cp_fraction_small_angle) * sin(alpha));
  const T torque = lift * arm * cos(alpha) + drag * arm * sin(alpha);
  return {c.lift, c.drag, lift, drag, torque};
}

/// F_L(α₀) at the nominal speed: the reference the rigid body state is measured from.
[[nodiscard]] inline double vehicle_reference_downforce_N(const VehiclePlantParameters& p) {
  return vehicle_aero_loads<double, double>(p, p.base.trim_angle_rad, p.base.speed_m_per_s).downforce_N;
}
/// F_N0 = F_L(α₀) + m·g [N], the static normal force at trim.
[[nodiscard]] inline double vehicle_static_normal_force_N(const VehiclePlantParameters& p) {
  return vehicle_reference_downforce_N(p) + p.base.corner_mass_kg * p.base.gravity_m_per_s2;
}

// ---------------------------------------------------------------------------------------------
// Motor, tyre, friction
// ---------------------------------------------------------------------------------------------

/// η·N·K_t [N·m/A]: flap torque per ampere.
[[nodiscard]] inline double motor_torque_per_ampere(const MotorParameters& m) {
  return m.gear_efficiency * m.gear_ratio * m.torque_constant_N_m_per_A;
}
/// K_p = ω_c·L_a − R [V/A], so that the unsaturated loop has its pole at −ω_c.
[[nodiscard]] inline double current_loop_gain_V_per_A(const MotorParameters& m) {
  return m.current_loop_bandwidth_rad_per_s * m.inductance_H - m.resistance_ohm;
}
/// J_eff = J (ideal) or J + N²·J_rotor (dc) [kg·m²].
[[nodiscard]] inline double flap_effective_inertia_kg_m2(const VehiclePlantParameters& p) {
  if (p.motor.model == MotorModel::kIdeal) return p.base.flap_inertia_kg_m2;
  return p.base.flap_inertia_kg_m2 + p.motor.gear_ratio * p.motor.gear_ratio * p.motor.rotor_inertia_kg_m2;
}

/// Terminal voltage of the dc motor after the current loop and the supply clamp [V].
template <class T>
[[nodiscard]] T motor_voltage_V(const MotorParameters& m, const T& torque_command_N_m, const T& current_A,
                                const T& alpha_rate) {
  const T current_ref = vehicle_detail::clamp_symmetric<T>(torque_command_N_m / motor_torque_per_ampere(m),
                                                           m.current_limit_A);
  const T back_emf = (m.back_emf_constant_V_s_per_rad * m.gear_ratio) * alpha_rate;
  const T command = current_loop_gain_V_per_A(m) * (current_ref - current_A) + m.resistance_ohm * current_ref + back_emf;
  return vehicle_detail::clamp_symmetric<T>(command, m.supply_voltage_V);
}

/// Motor torque on the flap axis τ_m [N·m].
template <class T>
[[nodiscard]] T motor_torque_N_m(const VehiclePlantParameters& p, const VehicleLayout& layout,
                                 const Eigen::Ref<const DynVector<T>>& x, const Eigen::Ref<const DynVector<T>>& u) {
  if (p.motor.model == MotorModel::kIdeal) return u[vehicle::kTorqueCommand];
  return motor_torque_per_ampere(p.motor) * x[layout.motor_current];
}

/// τ_net = τ_m − τ_aero − c·α' [N·m] (positive raises α), given the hinge torque.
template <class T>
[[nodiscard]] T flap_net_torque_from(const VehiclePlantParameters& p, const T& motor_torque, const T& hinge_torque,
                                     const T& alpha_rate) {
  T net = motor_torque - hinge_torque;
  // Branch on the parameter so that c = 0 evaluates exactly the seed's operations.
  if (p.motor.damping_N_m_s_per_rad != 0.0) net = net - p.motor.damping_N_m_s_per_rad * alpha_rate;
  return net;
}

/// Tyre normal force: (δ > 0) ? max(0, k_t δ + c_t δ') : 0 [N].
template <class T>
[[nodiscard]] T tire_normal_force_N(const TireParameters& t, const T& deflection_m, const T& deflection_rate) {
  if (!(vehicle_detail::value_of(deflection_m) > 0.0)) return vehicle_detail::constant_like(deflection_m, 0.0);
  const T force = t.stiffness_N_per_m * deflection_m + t.damping_N_s_per_m * deflection_rate;
  if (vehicle_detail::value_of(force) < 0.0) return vehicle_detail::constant_like(deflection_m, 0.0);
  return force;
}

/// μ(F_N) = μ₀·(1 + p_D2·(F_N − F_N0)/F_N0) [-], with F_N0 given.
template <class T>
[[nodiscard]] T friction_coefficient_at(const VehiclePlantParameters& p, double f0, const T& normal_force_N) {
  return p.base.friction_coefficient * (1.0 + p.tire.load_sensitivity * (normal_force_N - f0) / f0);
}
/// μ(F_N) = μ₀·(1 + p_D2·(F_N − F_N0)/F_N0) [-].
template <class T>
[[nodiscard]] T friction_coefficient(const VehiclePlantParameters& p, const T& normal_force_N) {
  return friction_coefficient_at<T>(p, vehicle_static_normal_force_N(p), normal_force_N);
}

// ---------------------------------------------------------------------------------------------
// Right-hand side and outputs
// ---------------------------------------------------------------------------------------------

/// xdot = f(x, u) in flap mode `mode`. Pure; allocation-free for T = double. x, xdot have
/// layout.n_states entries, u has vehicle::kNumInputs.
template <class T>
void vehicle_rhs(const VehiclePlantParameters& p, const VehicleLayout& layout, FlapMode mode,
                 const Eigen::Ref<const DynVector<T>>& x, const Eigen::Ref<const DynVector<T>>& u,
                 Eigen::Ref<DynVector<T>> xdot) {
  using namespace vehicle;
  const SeedPlantParameters& b = p.base;
  const T& alpha = x[layout.alpha];
  const T& alpha_rate = x[layout.alpha_rate];
  const AeroLoads<T> loads = vehicle_aero_loads<T, T>(p, alpha, u[kSpeed]);

  // Flap.
  const T motor_torque = motor_torque_N_m<T>(p, layout, x, u);
  if (mode == FlapMode::kFree) {
    xdot[layout.alpha] = alpha_rate;
    xdot[layout.alpha_rate] =
        flap_net_torque_from<T>(p, motor_torque, loads.hinge_torque_N_m, alpha_rate) / layout.constants.effective_inertia_kg_m2;
  } else {
    // Pinned at a stop: the stop reaction cancels τ_net.
    xdot[layout.alpha] = vehicle_detail::constant_like(alpha, 0.0);
    xdot[layout.alpha_rate] = vehicle_detail::constant_like(alpha, 0.0);
  }

  // Motor armature with its current loop.
  if (p.motor.model == MotorModel::kDc) {
    const MotorParameters& m = p.motor;
    const T& current = x[layout.motor_current];
    const T voltage = motor_voltage_V<T>(m, u[kTorqueCommand], current, alpha_rate);
    const T back_emf = (m.back_emf_constant_V_s_per_rad * m.gear_ratio) * alpha_rate;
    xdot[layout.motor_current] = (voltage - m.resistance_ohm * current - back_emf) / m.inductance_H;
  }

  // Body and tyre.
  if (p.tire.model == TireModel::kRigid) {
    const T compression = x[layout.compression] + u[kRoadHeight];
    const T compression_rate = x[layout.compression_rate] + u[kRoadRate];
    xdot[layout.compression] = x[layout.compression_rate];
    xdot[layout.compression_rate] = (loads.downforce_N - layout.constants.reference_downforce_N -
                                     b.spring_N_per_m * compression - b.damper_N_s_per_m * compression_rate) /
                                    b.corner_mass_kg;
  } else {
    const double unsprung_kg = p.tire.unsprung_mass_kg;
    const double sprung_kg = b.corner_mass_kg - unsprung_kg;
    const T& body_velocity = x[layout.body_velocity];
    const T& wheel_velocity = x[layout.wheel_velocity];
    const T suspension = x[layout.body_displacement] - x[layout.wheel_displacement];
    const T suspension_rate = body_velocity - wheel_velocity;
    const T suspension_force = b.spring_N_per_m * suspension + b.damper_N_s_per_m * suspension_rate;
    const T normal_force = tire_normal_force_N<T>(p.tire, x[layout.wheel_displacement] + u[kRoadHeight],
                                                  wheel_velocity + u[kRoadRate]);
    xdot[layout.body_displacement] = body_velocity;
    xdot[layout.body_velocity] = (loads.downforce_N + sprung_kg * b.gravity_m_per_s2 - suspension_force) / sprung_kg;
    xdot[layout.wheel_displacement] = wheel_velocity;
    xdot[layout.wheel_velocity] =
        (unsprung_kg * b.gravity_m_per_s2 + suspension_force - normal_force) / unsprung_kg;
  }
}

/// The tyre's normal force at (x, u): ΔF_N, F_N and the tyre deflection δ (rigid: 0).
template <class T>
struct NormalLoad {
  T delta_N;         ///< ΔF_N = F_N − F_N0 [N]
  T total_N;         ///< F_N [N]
  T deflection_m;    ///< δ [m] (rigid: 0)
};
template <class T>
[[nodiscard]] NormalLoad<T> vehicle_normal_load(const VehiclePlantParameters& p, const VehicleLayout& layout,
                                                const Eigen::Ref<const DynVector<T>>& x,
                                                const Eigen::Ref<const DynVector<T>>& u) {
  using namespace vehicle;
  const SeedPlantParameters& b = p.base;
  const T& alpha = x[layout.alpha];
  const double static_normal_force_N = layout.constants.static_normal_force_N;
  NormalLoad<T> load{vehicle_detail::constant_like(alpha, 0.0), vehicle_detail::constant_like(alpha, 0.0),
                     vehicle_detail::constant_like(alpha, 0.0)};
  if (p.tire.model == TireModel::kRigid) {
    const T compression = x[layout.compression] + u[kRoadHeight];
    const T compression_rate = x[layout.compression_rate] + u[kRoadRate];
    load.delta_N = b.spring_N_per_m * compression + b.damper_N_s_per_m * compression_rate;
    load.total_N = static_normal_force_N + load.delta_N;
  } else {
    load.deflection_m = x[layout.wheel_displacement] + u[kRoadHeight];
    load.total_N = tire_normal_force_N<T>(p.tire, load.deflection_m, x[layout.wheel_velocity] + u[kRoadRate]);
    load.delta_N = load.total_N - static_normal_force_N;
  }
  return load;
}

/// The additional traction μ(F_N)·F_N − μ₀·F_N0 of a normal load (μ₀·ΔF_N, the seed's operation,
/// when p_D2 = 0; μ₀·ΔF_N·(1 + p_D2·F_N/F_N0) otherwise, without cancellation).
template <class T>
[[nodiscard]] T traction_delta_N(const VehiclePlantParameters& p, const VehicleLayout& layout, const NormalLoad<T>& load) {
  const double mu0 = p.base.friction_coefficient;
  if (p.tire.load_sensitivity == 0.0) return mu0 * load.delta_N;
  return mu0 * load.delta_N * (1.0 + p.tire.load_sensitivity * load.total_N / layout.constants.static_normal_force_N);
}

/// y = g(x, u), vehicle::Output layout (kNumOutputs entries).
template <class T>
void vehicle_outputs(const VehiclePlantParameters& p, const VehicleLayout& layout,
                     const Eigen::Ref<const DynVector<T>>& x, const Eigen::Ref<const DynVector<T>>& u,
                     Eigen::Ref<DynVector<T>> y) {
  using namespace vehicle;
  const T& alpha = x[layout.alpha];
  const AeroLoads<T> loads = vehicle_aero_loads<T, T>(p, alpha, u[kSpeed]);
  const NormalLoad<T> load = vehicle_normal_load<T>(p, layout, x, u);
  const T& normal_force = load.total_N;
  y[kTractionDelta] = traction_delta_N<T>(p, layout, load);
  if (p.tire.load_sensitivity == 0.0) {
    y[kTraction] = p.base.friction_coefficient * normal_force;
  } else {
    y[kTraction] = friction_coefficient_at<T>(p, layout.constants.static_normal_force_N, normal_force) * normal_force;
  }
  y[kDownforce] = loads.downforce_N;
  y[kNormalForce] = normal_force;
  y[kDrag] = loads.drag_N;
  y[kTireDeflection] = load.deflection_m;

  const T motor_torque = motor_torque_N_m<T>(p, layout, x, u);
  y[kMotorTorque] = motor_torque;
  if (p.motor.model == MotorModel::kDc) {
    const T& current = x[layout.motor_current];
    const T voltage = motor_voltage_V<T>(p.motor, u[kTorqueCommand], current, x[layout.alpha_rate]);
    y[kMotorCurrent] = current;
    y[kMotorVoltage] = voltage;
    y[kElectricalPower] = voltage * current;
  } else {
    y[kMotorCurrent] = vehicle_detail::constant_like(alpha, 0.0);
    y[kMotorVoltage] = vehicle_detail::constant_like(alpha, 0.0);
    y[kElectricalPower] = motor_torque * x[layout.alpha_rate];  // ideal, lossless source
  }
}

/// τ_net = τ_m − τ_aero − c·α' [N·m] at (x, u) (positive raises α): the "leave the stop" test is
/// τ_net > 0 at the lower stop, τ_net < 0 at the upper one. Allocation-free.
[[nodiscard]] double flap_net_torque(const VehiclePlantParameters& p, const VehicleLayout& layout, VectorConstRef x,
                                     VectorConstRef u);

/// Exact A = ∂f/∂x (n×n) and B = ∂f/∂u (n×4), forward-mode AutoDiff with derivative vectors of
/// fixed capacity (kMaxJacobianDirections): allocation-free.
void vehicle_jacobian(const VehiclePlantParameters& p, const VehicleLayout& layout, FlapMode mode, VectorConstRef x,
                      VectorConstRef u, MatrixRef A, MatrixRef B);
/// Exact C = ∂g/∂x (kNumOutputs×n) and D = ∂g/∂u (kNumOutputs×4).
void vehicle_output_jacobian(const VehiclePlantParameters& p, const VehicleLayout& layout, VectorConstRef x,
                             VectorConstRef u, MatrixRef C, MatrixRef D);

/// The plant as an input–output system in flap mode `mode`, with exact Jacobians and names.
[[nodiscard]] ControlSystem vehicle_control_system(const VehiclePlantParameters& p, FlapMode mode = FlapMode::kFree);

/// Operating point at α = α₀, u = [τ₀, v_nom, 0, 0] (aero::trim; everything else free).
struct VehicleTrim {
  Vector x;                                ///< Trim state (layout of vehicle_layout(p)).
  Vector u;                                ///< [τ₀, v_nom, 0, 0].
  double torque_N_m{0};                    ///< τ₀, torque command holding the flap at α₀.
  double downforce_N{0};                   ///< F_L(α₀).
  double drag_N{0};                        ///< F_D(α₀).
  double normal_force_N{0};                ///< F_N0 = F_L(α₀) + m·g.
  double traction_N{0};                    ///< μ₀·F_N0.
  double suspension_static_deflection_m{0};  ///< Spring compression from free length: rigid (m·g + F_L0)/k (not a state); deflecting y_b − y_w.
  double tire_static_deflection_m{0};        ///< Tyre deflection: rigid 0; deflecting y_w = (m·g + F_L0)/k_t.
  double motor_current_A{0};               ///< dc: i₀ = τ₀/(η N K_t); ideal: 0.
  double motor_voltage_V{0};               ///< dc: V₀ = R·i₀ (stall); ideal: 0.
  double residual{0};                      ///< ‖f(x, u)‖∞.
  int iterations{0};                       ///< Newton iterations.
};
/// Throws std::runtime_error naming aero.trim_angle_rad (and the current limit for dc) if no trim
/// is found.
[[nodiscard]] VehicleTrim vehicle_trim(const VehiclePlantParameters& p);

/// The flap's authority over the downforce at angle α and the nominal speed v₀:
///   ∂F_L/∂α = q·A·∂C_L/∂α  [N/rad], exact (forward-mode AutoDiff through the aero model),
/// and the scale it is judged against, q·A·2π [N/rad]: the thin-airfoil lift slope, the steepest
/// of every aero model here (flat plate C_N90 ≤ 2, stall and seed-ar below 2π).
struct FlapAuthority {
  double downforce_slope_N_per_rad{0.0};  ///< ∂F_L/∂α at (α, v₀).
  double scale_N_per_rad{0.0};            ///< q·A·2π at v₀.
  /// False when |∂F_L/∂α| ≤ kNoAuthorityRelativeSlope·scale: "∂F_L/∂α ≈ 0" (see below).
  [[nodiscard]] bool has_authority() const;
};
/// "∂F_L/∂α ≈ 0" means |∂F_L/∂α| ≤ √ε·q·A·2π (≈ 1.5·10⁻⁸ of the steepest lift slope). Why √ε: at a
/// lift maximum the computed slope is rounding, ~ε·q·A·C_N90 (e.g. cos 2α₀ = 6·10⁻¹⁷ at the
/// rounded α₀ = π/4), so √ε is 10⁸ above rounding; and a slope that small moves F_L by less than
/// 10⁻⁸·q·A·2π per radian (1.4·10⁻⁵ N/rad on the report's car), so the plant's DC gain
/// ΔF_f/Δτ ∝ ∂F_L/∂α is as good as zero and no finite torque changes the traction.
inline constexpr double kNoAuthorityRelativeSlope = 1.4901161193847656e-08;  // √ε = 2^-26
[[nodiscard]] FlapAuthority flap_authority(const VehiclePlantParameters& p, double alpha_rad);

// ---------------------------------------------------------------------------------------------
// Scenario: speed, distance and road as functions of time (pure, analytic)
// ---------------------------------------------------------------------------------------------

/// v(t) [m/s]: constant v₀ = base.speed_m_per_s, or braking: v₀ for t < t_b, then
/// max(v_f, v₀ − a_b·(t − t_b)). Continuous; its derivative jumps at t_b and at the end of braking.
[[nodiscard]] double speed_at(const VehiclePlantParameters& p, double t_s);
/// End of braking t_b + (v₀ − v_f)/a_b [s] (+inf when not braking or a_b = 0): a kink of v(t).
[[nodiscard]] double braking_end_s(const VehiclePlantParameters& p);
/// s(t) = ∫₀ᵗ v dt' [m] (closed form; v₀·t for t ≤ t_b).
[[nodiscard]] double distance_at(const VehiclePlantParameters& p, double t_s);

struct RoadSample {
  double height_m{0};        ///< r [m], positive up.
  double rate_m_per_s{0};    ///< ṙ = (dr/ds)·v [m/s].
};
/// Road at distance s and speed v: flat 0; bump r = (h/2)(1 − cos(2π(s − s_b)/ℓ)) on [s_b, s_b + ℓ];
/// sine r = A_r·sin(2π s/λ).
[[nodiscard]] RoadSample road_at_distance(const RoadParameters& road, double s_m, double speed_m_per_s);
/// Road at time t: road_at_distance(s(t), v(t)).
[[nodiscard]] RoadSample road_at(const VehiclePlantParameters& p, double t_s);
/// u(t) = [τ_cmd, v(t), r(t), ṙ(t)] written into u (size 4).
void scenario_inputs(const VehiclePlantParameters& p, double t_s, double torque_command_N_m, VectorRef u);

}  // namespace aero::models
