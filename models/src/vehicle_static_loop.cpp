// The seed-equivalent vehicle plant (every extension off, no hard stops: the seed plant of
// models/seed_plant.hpp) as a fixed-size model for the closed-loop kernel of core/static_loop.hpp.
// SeedLoopModel repeats vehicle_rhs and the ΔF_f output of VehiclePlant::output for that
// configuration operation for operation (ideal motor τ_m = τ_cmd with c = 0, rigid tyre,
// centroid centre of pressure, constant speed and road from u_trim):
//   s = x + r,  s' = x' + ṙ,
//   α'' = (τ_cmd − τ_aero(α, v)) / J,   x'' = (F_L(α, v) − F_L(α₀) − k·s − b·s') / m,
//   y_m = ΔF_f = μ₀·(k·s + b·s'),
// so that the loop's derivatives are the general loop's bit for bit; F_L(α₀) is the layout's
// precomputed constant. Its Jacobian is exact: ∂τ_aero/∂α and ∂F_L/∂α by forward-mode AutoDiff
// through the same aero_loads_at.
#include "aero/core/closed_loop.hpp"
#include "aero/core/static_loop.hpp"
#include "aero/models/vehicle_system.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace aero::models {
namespace {

struct SeedLoopModel {
  static constexpr int kStates = 4;
  SeedPlantParameters base;
  double speed_m_per_s{0.0};        ///< v, the trim input [m/s].
  double road_height_m{0.0};        ///< r, the trim input [m].
  double road_rate_m_per_s{0.0};    ///< ṙ, the trim input [m/s].
  double reference_downforce_N{0.0};  ///< F_L(α₀) at the nominal speed (VehicleConstants).
  double inertia_kg_m2{0.0};          ///< J_eff = J for the ideal motor (VehicleConstants).

  void rhs(const double* x, double u_c, double* xdot) const {
    const AeroLoads<double> loads = aero_loads_at<double, double>(base, base.aero_model, x[0], speed_m_per_s);
    xdot[0] = x[1];
    xdot[1] = (u_c - loads.hinge_torque_N_m) / inertia_kg_m2;
    const double compression = x[2] + road_height_m;
    const double compression_rate = x[3] + road_rate_m_per_s;
    xdot[2] = x[3];
    xdot[3] = (loads.downforce_N - reference_downforce_N - base.spring_N_per_m * compression -
               base.damper_N_s_per_m * compression_rate) /
              base.corner_mass_kg;
  }

  [[nodiscard]] double measured(const double* x) const {
    const double compression = x[2] + road_height_m;
    const double compression_rate = x[3] + road_rate_m_per_s;
    return base.friction_coefficient * (base.spring_N_per_m * compression + base.damper_N_s_per_m * compression_rate);
  }

  void jacobian(const double* x, double /*u_c*/, MatrixN<4, 4>& fx, VectorN<4>& fu) const {
    using AlphaDual = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
    const AlphaDual alpha(x[0], Eigen::Matrix<double, 1, 1>::Ones());
    const AeroLoads<AlphaDual> loads = aero_loads_at<AlphaDual, double>(base, base.aero_model, alpha, speed_m_per_s);
    const double m = base.corner_mass_kg;
    fx.setZero();
    fx(0, 1) = 1.0;
    fx(1, 0) = -loads.hinge_torque_N_m.derivatives()[0] / inertia_kg_m2;
    fx(2, 3) = 1.0;
    fx(3, 0) = loads.downforce_N.derivatives()[0] / m;
    fx(3, 2) = -base.spring_N_per_m / m;
    fx(3, 3) = -base.damper_N_s_per_m / m;
    fu << 0.0, 1.0 / inertia_kg_m2, 0.0, 0.0;
  }

  [[nodiscard]] Eigen::Matrix<double, 1, 4> measured_gradient(const double* /*x*/) const {
    const double mu = base.friction_coefficient;
    return {0.0, 0.0, mu * base.spring_N_per_m, mu * base.damper_N_s_per_m};
  }
};

}  // namespace

std::unique_ptr<LoopKernel> VehiclePlant::static_loop(const LoopSpec& spec) const {
  // The seed plant's loop on the torque command, fed back ΔF_f, in the free-flap mode for good.
  if (!is_seed_equivalent(p_) || stops_.enabled || mode_ != FlapMode::kFree) return nullptr;
  if (spec.control_input != vehicle::kTorqueCommand || spec.measured_output != vehicle::kTractionDelta) return nullptr;
  SeedLoopModel model;
  model.base = p_.base;
  model.speed_m_per_s = spec.u_trim[vehicle::kSpeed];
  model.road_height_m = spec.u_trim[vehicle::kRoadHeight];
  model.road_rate_m_per_s = spec.u_trim[vehicle::kRoadRate];
  model.reference_downforce_N = layout_.constants.reference_downforce_N;
  model.inertia_kg_m2 = layout_.constants.effective_inertia_kg_m2;
  StaticLoopConstants k;
  k.controller = &spec.controller;
  k.reference_input = &spec.controller_reference_input;
  k.reference_feedthrough = spec.controller_reference_feedthrough;
  k.prefilter = spec.prefilter;
  k.feedback_gain = spec.feedback_gain;
  k.output_trim = spec.output_trim;
  k.control_trim = spec.u_trim[vehicle::kTorqueCommand];
  k.reference = spec.reference;
  return make_static_loop_kernel(model, k);
}

}  // namespace aero::models
