#include "aero/app/reports.hpp"

#include "aero/app/json_number.hpp"
#include "aero/app/scenario.hpp"
#include "aero/core/closed_loop.hpp"
#include "aero/models/traction_capacity.hpp"
#include "aero/models/vehicle_system.hpp"
#include "aero/solvers/registry.hpp"

#include <Eigen/Core>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>

#ifndef AERO_VERSION
#define AERO_VERSION "unknown"
#endif

namespace aero::app {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

nlohmann::json complex_list(const ComplexVector& values) {
  nlohmann::json out = nlohmann::json::array();
  for (const Complex& z : values) out.push_back({z.real(), z.imag()});
  return out;
}

nlohmann::json matrix_json(const Matrix& m) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    out.push_back(row);
  }
  return out;
}

std::string complex_text(Complex z) {
  // Round-off of order ε·|z| in the real part of an undamped pole is shown as 0, as it is noise.
  if (std::abs(z.real()) < 1e-12 * std::abs(z)) z = Complex(0.0, z.imag());
  if (z.imag() == 0.0) return fmt::format("{:.6g}", z.real());
  return fmt::format("{:.6g} {} {:.6g}j", z.real(), z.imag() < 0 ? "-" : "+", std::abs(z.imag()));
}

std::string polynomial_text(const Polynomial& p) {
  std::string out;
  const auto degree = static_cast<int>(p.size()) - 1;
  for (int i = 0; i <= degree; ++i) {
    const double c = p[static_cast<std::size_t>(i)];
    const int power = degree - i;
    if (c == 0.0 && degree > 0) continue;
    std::string term = std::abs(c) == 1.0 && power >= 1 ? "" : fmt::format("{:.10g}", std::abs(c));
    if (power >= 1) term += (term.empty() ? "s" : " s") + (power == 1 ? std::string() : fmt::format("^{}", power));
    out += out.empty() ? (c < 0 ? "-" + term : term) : (c < 0 ? " - " : " + ") + term;
  }
  return out.empty() ? "0" : out;
}

std::string matrix_text(const std::string& title, const Matrix& m, const std::vector<std::string>& row_names,
                        const std::vector<std::string>& col_names) {
  std::string out = fmt::format("{} =\n", title);
  out += fmt::format("  {:>24}", "");
  for (const auto& c : col_names) out += fmt::format(" {:>24}", c);
  out += "\n";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out += fmt::format("  {:>24}", row_names[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = 0; j < m.cols(); ++j) out += fmt::format(" {:>24.10g}", m(i, j));
    out += "\n";
  }
  return out;
}

nlohmann::json stats_json(const IntegratorStats& s) {
  return {{"steps", s.steps},
          {"rhs_evals", s.rhs_evals},
          {"jacobian_evals", s.jacobian_evals},
          {"error_test_failures", s.error_test_failures},
          {"nonlinear_iterations", s.nonlinear_iterations},
          {"nonlinear_failures", s.nonlinear_failures},
          {"linear_setups", s.linear_setups},
          {"events", s.events},
          {"last_step_s", s.last_step_s}};
}

double peak_abs_deviation(const std::vector<double>& v, double reference) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x - reference));
  return m;
}

double peak_abs(const std::vector<double>& v) { return peak_abs_deviation(v, 0.0); }

}  // namespace

nlohmann::json versions_json() {
  nlohmann::json v = {{"activeaero", AERO_VERSION},
                      {"eigen", fmt::format("{}.{}.{}", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
                      {"compiler", fmt::format("gcc {}.{}.{}", __GNUC__, __GNUC_MINOR__, __GNUC_PATCHLEVEL__)}};
  for (const auto& [name, version] : solvers::backend_versions()) v[name] = version;
  return v;
}

std::string trim_text(const Config& config, const models::VehicleTrim& trim) {
  const models::PublishedTrim pub;
  const bool seed = models::is_seed_equivalent(config.plant);
  std::string out = fmt::format("Trim point (aero model {}, motor {}, tire {}, v = {} m/s)\n",
                                models::to_string(config.plant.base.aero_model), models::to_string(config.plant.motor.model),
                                models::to_string(config.plant.tire.model), config.plant.base.speed_m_per_s);
  out += fmt::format("  {:<28} {:>12} {:>14}\n", "", "computed", seed ? "as published" : "");
  const auto published = [seed](double x) { return seed ? fmt::format("{:g}", x) : std::string(); };
  out += fmt::format("  {:<28} {:>12.6f} {:>14}\n", "angle of attack alpha [rad]", trim.x[0], seed ? "0.785398" : "");
  out += fmt::format("  {:<28} {:>12.3f} {:>14}\n", "  (in degrees)", trim.x[0] * kRadToDeg, seed ? "45" : "");
  out += fmt::format("  {:<28} {:>12.3f} {:>14}\n", "motor torque tau0 [N*m]", trim.torque_N_m, published(pub.torque_N_m));
  out += fmt::format("  {:<28} {:>12.2f} {:>14}\n", "downforce F_L [N]", trim.downforce_N, published(pub.downforce_N));
  out += fmt::format("  {:<28} {:>12.2f} {:>14}\n", "drag F_D [N]", trim.drag_N, seed ? "-" : "");
  out += fmt::format("  {:<28} {:>12.1f} {:>14}\n", "normal force F_N [N]", trim.normal_force_N, published(pub.normal_force_N));
  out += fmt::format("  {:<28} {:>12.1f} {:>14}\n", "traction F_f = mu*F_N [N]", trim.traction_N, published(pub.traction_N));
  out += fmt::format("  {:<28} {:>12.4g}\n", "spring static deflection [m]", trim.suspension_static_deflection_m);
  if (config.plant.tire.model == models::TireModel::kDeflecting) {
    out += fmt::format("  {:<28} {:>12.4g}\n", "tire static deflection [m]", trim.tire_static_deflection_m);
  }
  if (config.plant.motor.model == models::MotorModel::kDc) {
    out += fmt::format("  {:<28} {:>12.4g}\n", "motor current i0 [A]", trim.motor_current_A);
    out += fmt::format("  {:<28} {:>12.4g}\n", "motor voltage V0 [V]", trim.motor_voltage_V);
  }
  out += fmt::format("  equilibrium residual |f(x0, u0)|_inf = {:.2e} after {} Newton iterations\n", trim.residual,
                     trim.iterations);
  if (seed) {
    out += "  The published column is the report's table; it cannot hold with the report's own geometry\n"
           "  (1920 N of lift at the flap centroid already needs >= 135.8 N*m).\n";
  }
  return out;
}

nlohmann::json trim_json(const Config& config, const models::VehicleTrim& trim) {
  const models::PublishedTrim pub;
  nlohmann::json j = {{"aero_model", models::to_string(config.plant.base.aero_model)},
                      {"alpha_rad", trim.x[0]},
                      {"torque_N_m", trim.torque_N_m},
                      {"downforce_N", trim.downforce_N},
                      {"drag_N", trim.drag_N},
                      {"normal_force_N", trim.normal_force_N},
                      {"traction_N", trim.traction_N},
                      {"suspension_static_deflection_m", trim.suspension_static_deflection_m},
                      {"tire_static_deflection_m", trim.tire_static_deflection_m},
                      {"motor_current_A", trim.motor_current_A},
                      {"motor_voltage_V", trim.motor_voltage_V},
                      {"equilibrium_residual", trim.residual},
                      {"newton_iterations", trim.iterations}};
  if (models::is_seed_equivalent(config.plant)) {
    j["published"] = {{"torque_N_m", pub.torque_N_m},
                      {"downforce_N", pub.downforce_N},
                      {"normal_force_N", pub.normal_force_N},
                      {"traction_N", pub.traction_N}};
  }
  return j;
}

CapacityReport make_capacity_report(const Config& config) {
  const models::TractionLimits limits = traction_limits(config.actuator);
  CapacityReport r;
  try {
    r.capacity = models::traction_capacity(config.plant, limits, config.plant.base.speed_m_per_s);
    if (config.plant.vehicle.speed_profile == models::SpeedProfile::kBraking) {
      r.braking_zero = models::demand_speed_range(config.plant, limits, 0.0);
      r.braking_half = models::demand_speed_range(config.plant, limits, 0.5 * r.capacity->increase.traction_delta_N);
    }
  } catch (const std::invalid_argument& e) {
    r = CapacityReport{};
    r.unavailable = e.what();
  }
  return r;
}

namespace {

std::string flap_point_text(const std::string& what, const models::SteadyFlapPoint& point) {
  return fmt::format("  {:<36} {:>10.4f}  at alpha = {:.6f} rad ({:.3f} deg), limited by: {}\n", what,
                     point.traction_delta_N, point.alpha_rad, point.alpha_rad * kRadToDeg, models::to_string(point.limit));
}

std::string braking_text(const models::DemandSpeedRange& r, const std::string& what) {
  if (!r.deliverable_at_nominal) {
    return fmt::format("    {} ({:.4g} N): not deliverable even at {} m/s\n", what, r.demand_N, r.nominal_speed_m_per_s);
  }
  return fmt::format("    {} ({:.4g} N): deliverable down to v = {:.2f} m/s{}\n", what, r.demand_N,
                     r.lowest_speed_m_per_s,
                     r.lowest_speed_m_per_s > r.floor_speed_m_per_s
                         ? fmt::format(", where the largest dF_f (limited by: {}) falls to it",
                                       models::to_string(r.limit_at_lowest))
                         : std::string(" (the braking floor)"));
}

nlohmann::json flap_point_json(const models::SteadyFlapPoint& point) {
  return {{"alpha_rad", point.alpha_rad},           {"traction_delta_N", point.traction_delta_N},
          {"downforce_N", point.downforce_N},       {"hold_torque_N_m", point.hold_torque_N_m},
          {"motor_current_A", point.motor_current_A}, {"limit", models::to_string(point.limit)}};
}

nlohmann::json braking_json(const models::DemandSpeedRange& r) {
  return {{"demand_N", r.demand_N},
          {"deliverable_at_nominal", r.deliverable_at_nominal},
          {"lowest_speed_m_per_s", json_number(r.lowest_speed_m_per_s)},
          {"limit_at_lowest", models::to_string(r.limit_at_lowest)}};
}

}  // namespace

std::string capacity_text(const CapacityReport& report) {
  if (!report.capacity) return fmt::format("Traction capacity: not available: {}\n", report.unavailable);
  const models::TractionEnvelope& e = *report.capacity;
  std::string out = fmt::format(
      "Traction capacity at v = {} m/s (steady state, the flap held by the motor; dF_f against this trim)\n",
      e.speed_m_per_s);
  out += flap_point_text("largest additional traction dF_f [N]", e.increase);
  out += flap_point_text("largest reduction dF_f [N]", e.reduction);
  out += fmt::format("  {:<36} {:.6f} .. {:.6f} (lower end: {}, upper end: {})\n", "holdable flap range [rad]",
                     e.lowest.alpha_rad, e.highest.alpha_rad, models::to_string(e.lowest.limit),
                     models::to_string(e.highest.limit));
  out += fmt::format("  {:<36} {:.6g} (set by: {})\n", "holdable torque [N*m]", e.holdable_torque_N_m,
                     std::isinf(e.holdable_torque_N_m) ? std::string("nothing, ideal unlimited motor")
                                                       : models::to_string(e.motor_limit));
  out += fmt::format("  at the largest dF_f: hold torque {:.4g} N*m, motor current {:.4g} A, downforce {:.2f} N\n",
                     e.increase.hold_torque_N_m, e.increase.motor_current_A, e.increase.downforce_N);
  if (report.braking_zero && report.braking_half) {
    out += fmt::format("  braking from {} to {} m/s, dF_f against the trim at {} m/s:\n",
                       report.braking_zero->nominal_speed_m_per_s, report.braking_zero->floor_speed_m_per_s,
                       report.braking_zero->nominal_speed_m_per_s);
    out += braking_text(*report.braking_zero, "no loss of traction");
    out += braking_text(*report.braking_half, "half the capacity");
  }
  return out;
}

nlohmann::json capacity_json(const CapacityReport& report) {
  if (!report.capacity) return {{"available", false}, {"reason", report.unavailable}};
  const models::TractionEnvelope& e = *report.capacity;
  nlohmann::json j = {{"available", true},
                      {"speed_m_per_s", e.speed_m_per_s},
                      {"max_traction_delta_N", e.increase.traction_delta_N},
                      {"min_traction_delta_N", e.reduction.traction_delta_N},
                      {"increase", flap_point_json(e.increase)},
                      {"reduction", flap_point_json(e.reduction)},
                      {"lowest", flap_point_json(e.lowest)},
                      {"highest", flap_point_json(e.highest)},
                      {"holdable_torque_N_m", json_number(e.holdable_torque_N_m)},
                      {"motor_limit", models::to_string(e.motor_limit)}};
  if (report.braking_zero && report.braking_half) {
    j["braking"] = {{"nominal_speed_m_per_s", report.braking_zero->nominal_speed_m_per_s},
                    {"floor_speed_m_per_s", report.braking_zero->floor_speed_m_per_s},
                    {"no_loss", braking_json(*report.braking_zero)},
                    {"half_capacity", braking_json(*report.braking_half)}};
  }
  return j;
}

LinearizationReport make_linearization_report(const Config& config) {
  LinearizationReport r;
  const ScenarioSetup setup = make_setup(config);
  r.trim = setup.trim;
  r.linearization = setup.linearization;
  r.transfer_function =
      r.linearization.system.to_transfer_function(models::vehicle::kTractionDelta, models::vehicle::kTorqueCommand)
          .normalized();
  if (models::is_seed_equivalent(config.plant)) r.closed_form = models::seed_closed_form(config.plant.base);
  r.controller_type = to_string(config.controller.type);
  if (config.controller.type != ControllerType::kNone) {
    r.controller = setup.controller;
    r.prefilter = setup.prefilter;
    r.feedback_gain = setup.feedback_gain;
    r.closed_loop = setup.realization && setup.realization->two_degrees_of_freedom()
                        ? closed_loop_transfer_function(*setup.controller,
                                                        setup.realization->reference_transfer_function(),
                                                        r.transfer_function, setup.prefilter, setup.feedback_gain)
                        : closed_loop_transfer_function(*setup.controller, r.transfer_function, setup.prefilter,
                                                        setup.feedback_gain);
  }
  return r;
}

std::string linearization_text(const LinearizationReport& r) {
  const StateSpace& ss = r.linearization.system;
  std::string out = fmt::format(
      "Linearisation about the trim point (central differences; |f(x0,u0)|_inf = {:.2e})\n"
      "  states x~ = x - x0, input tau~ = tau - tau0 = {:.4f} N*m + tau~\n\n",
      r.linearization.equilibrium_residual, r.trim.torque_N_m);
  out += matrix_text("A", ss.A, ss.state_names, ss.state_names);
  out += matrix_text("B", ss.B, ss.state_names, ss.input_names);
  out += matrix_text("C", ss.C, ss.output_names, ss.state_names);
  out += matrix_text("D", ss.D, ss.output_names, ss.input_names);
  out += "\nTransfer function G(s) = dF_f/tau~ [N per N*m]\n";
  out += fmt::format("  numerical   : ({}) / ({})\n", polynomial_text(r.transfer_function.num),
                     polynomial_text(r.transfer_function.den));
  if (r.closed_form) {
    out += fmt::format("  closed form : ({}) / ({})\n", polynomial_text(r.closed_form->plant.num),
                       polynomial_text(r.closed_form->plant.den));
    out += fmt::format("  closed form uses K_L = dF_L/dalpha = {:.5g} N/rad, kappa = dtau_aero/dalpha = {:.5g} N*m/rad\n",
                       r.closed_form->lift_slope_N_per_rad, r.closed_form->aero_stiffness_N_m_per_rad);
    out += fmt::format("  DC gain     : {:.6g} (closed form {:.6g})\n", r.transfer_function.dc_gain(),
                       r.closed_form->plant.dc_gain());
  } else {
    out += "  (no closed form: it holds for the seed plant only, with every extension off)\n";
    out += fmt::format("  DC gain     : {:.6g}\n", r.transfer_function.dc_gain());
  }
  out += "  zeros       :";
  for (const Complex& z : r.transfer_function.zeros()) out += "  " + complex_text(z);
  out += "\n\n  Modes (MATLAB damp):\n";
  out += fmt::format("  {:>28} {:>14} {:>12} {:>14}\n", "pole [rad/s]", "wn [rad/s]", "zeta", "f [Hz]");
  for (const Mode& m : damp(r.transfer_function.poles())) {
    const double zeta = std::abs(m.damping_ratio) < 1e-12 ? 0.0 : m.damping_ratio;  // round-off, as for the pole
    out += fmt::format("  {:>28} {:>14.6g} {:>12.4g} {:>14.4g}\n", complex_text(m.pole), m.natural_frequency_rad_per_s,
                       zeta, m.natural_frequency_rad_per_s / (2.0 * std::numbers::pi));
  }
  if (r.closed_loop) {
    out += fmt::format("\nClosed loop with the {} controller: T(s) = F*C*G/(1 + H*C*G), F = {:.6g}, H = {:g}\n",
                       r.controller_type, r.prefilter, r.feedback_gain);
    out += fmt::format("  C(s) = ({}) / ({})\n", polynomial_text(r.controller->num), polynomial_text(r.controller->den));
    out += fmt::format("  T(s) = ({}) / ({})\n", polynomial_text(r.closed_loop->num), polynomial_text(r.closed_loop->den));
    out += fmt::format("  T(0) = {:.6g}\n", r.closed_loop->dc_gain());
    out += fmt::format("  {:>28} {:>14} {:>12}\n", "closed-loop pole [rad/s]", "wn [rad/s]", "zeta");
    bool stable = true;
    for (const Mode& m : damp(r.closed_loop->poles())) {
      stable = stable && m.pole.real() < 0.0;
      out += fmt::format("  {:>28} {:>14.6g} {:>12.4g}\n", complex_text(m.pole), m.natural_frequency_rad_per_s,
                         m.damping_ratio);
    }
    out += stable ? "  all closed-loop poles in the open left half plane: the linear loop is stable\n"
                  : "  WARNING: a closed-loop pole is not in the open left half plane: the linear loop is unstable\n";
  }
  return out;
}

nlohmann::json linearization_json(const LinearizationReport& r) {
  const StateSpace& ss = r.linearization.system;
  nlohmann::json modes = nlohmann::json::array();
  for (const Mode& m : damp(r.transfer_function.poles())) {
    modes.push_back({{"pole", {m.pole.real(), m.pole.imag()}},
                     {"natural_frequency_rad_per_s", m.natural_frequency_rad_per_s},
                     {"damping_ratio", m.damping_ratio}});
  }
  std::vector<double> x0(r.trim.x.data(), r.trim.x.data() + r.trim.x.size());
  nlohmann::json j = {{"operating_point", {{"x0", x0}, {"torque_N_m", r.trim.torque_N_m}}},
          {"equilibrium_residual", r.linearization.equilibrium_residual},
          {"state_names", ss.state_names},
          {"input_names", ss.input_names},
          {"output_names", ss.output_names},
          {"A", matrix_json(ss.A)},
          {"B", matrix_json(ss.B)},
          {"C", matrix_json(ss.C)},
          {"D", matrix_json(ss.D)},
          {"transfer_function", {{"num", r.transfer_function.num}, {"den", r.transfer_function.den}}},
          {"poles", complex_list(r.transfer_function.poles())},
          {"zeros", complex_list(r.transfer_function.zeros())},
          {"dc_gain", r.transfer_function.dc_gain()},
          {"modes", modes}};
  if (r.closed_form) {
    j["closed_form_transfer_function"] = {{"num", r.closed_form->plant.num},
                                          {"den", r.closed_form->plant.den},
                                          {"lift_slope_N_per_rad", r.closed_form->lift_slope_N_per_rad},
                                          {"aero_stiffness_N_m_per_rad", r.closed_form->aero_stiffness_N_m_per_rad}};
  }
  if (r.closed_loop) {
    j["closed_loop"] = {{"controller_type", r.controller_type},
                        {"controller", {{"num", r.controller->num}, {"den", r.controller->den}}},
                        {"prefilter", r.prefilter},
                        {"feedback_gain", r.feedback_gain},
                        {"transfer_function", {{"num", r.closed_loop->num}, {"den", r.closed_loop->den}}},
                        {"poles", complex_list(r.closed_loop->poles())},
                        {"dc_gain", r.closed_loop->dc_gain()}};
  }
  return j;
}

std::string column_name(const SignalInfo& signal, const std::string& plant) {
  if (plant == "nonlinear") {
    return signal.stem == "traction" ? "traction_nonlinear_" + signal.unit : signal.stem + "_" + signal.unit;
  }
  return signal.stem + "_" + plant + "_" + signal.unit;
}

std::vector<std::pair<std::string, std::vector<double>>> timeseries_columns(const ScenarioResult& r) {
  std::vector<std::pair<std::string, std::vector<double>>> columns;
  columns.emplace_back("t_s", r.t_s);
  if (r.setup.closed_loop) {
    std::vector<double> demand;
    for (const double t : r.t_s) demand.push_back(r.setup.demand_N(t));
    columns.emplace_back("demand_N", std::move(demand));
  }
  for (const PlantRun& run : r.runs) {
    for (std::size_t i = 0; i < run.signals.size(); ++i) {
      columns.emplace_back(column_name(run.signals[i], run.plant), run.values[i]);
    }
  }
  return columns;
}

std::string timeseries_csv(const ScenarioResult& r) {
  const auto columns = timeseries_columns(r);
  std::string out;
  for (const auto& [name, values] : columns) out += (out.empty() ? "" : ",") + name;
  out += "\n";
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c > 0) out += ',';
      out += fmt::format("{}", columns[c].second[k]);
    }
    out += "\n";
  }
  return out;
}

nlohmann::json stepinfo_json(const StepInfo& info) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, value] : stepinfo_fields(info)) j[name] = json_number(value);  // NaN null, Inf "Inf"
  return j;
}

namespace {

double steady_state_error_percent(const StepInfo& info, double demand) {
  return demand != 0.0 ? 100.0 * (info.SteadyStateValue - demand) / demand : 0.0;
}

}  // namespace

std::string run_status(const RunSummary& summary) { return summary.diverged ? "diverged" : "ok"; }

std::string warnings_text(const ScenarioResult& r) {
  std::string out;
  for (std::size_t i = 0; i < r.runs.size(); ++i) {
    for (const RangeWarning& w : r.summaries[i].warnings) {
      out += fmt::format("warning: {} run: {}\n", r.runs[i].plant, w.message);
    }
    if (r.summaries[i].diverged) {
      out += fmt::format("warning: {} run: status diverged: its results beyond t = {:.6g} s are outside the model's "
                         "validity (--strict stops there with an error)\n",
                         r.runs[i].plant, r.summaries[i].warnings.front().first_time_s);
    }
  }
  return out;
}

nlohmann::json warnings_json(const ScenarioResult& r) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < r.runs.size(); ++i) {
    for (const RangeWarning& w : r.summaries[i].warnings) {
      list.push_back({{"plant", r.runs[i].plant}, {"signal", w.stem + "_" + w.unit}, {"condition", w.condition},
                      {"first_time_s", w.first_time_s}, {"value", json_number(w.value)},
                      {"limit", json_number(w.limit)}, {"diverges", w.diverges}, {"message", w.message}});
    }
  }
  return list;
}

nlohmann::json simulation_json(const Config& config, const ScenarioResult& r) {
  nlohmann::json runs = nlohmann::json::array();
  for (std::size_t i = 0; i < r.runs.size(); ++i) {
    const PlantRun& run = r.runs[i];
    const auto& traction = run.signal("traction");
    nlohmann::json entry = {{"plant", run.plant},
                            {"status", run_status(r.summaries[i])},
                            {"solver", run.integration.solver},
                            {"stats", stats_json(run.integration.stats)},
                            {"final_traction_N", traction.back()},
                            {"peak_abs_traction_N", peak_abs(traction)},
                            {"final_alpha_rad", run.signal("alpha").back()},
                            {"peak_abs_torque_delta_N_m", peak_abs_deviation(run.signal("torque"), r.setup.trim.torque_N_m)}};
    const RunSummary& sum = r.summaries[i];
    entry["physics"] = {{"min_normal_force_N", sum.min_normal_force_N},
                        {"unloaded_time_s", sum.unloaded_time_s},
                        {"peak_alpha_rad", sum.peak_alpha_rad},
                        {"min_alpha_rad", sum.min_alpha_rad},
                        {"peak_abs_motor_current_A", sum.peak_abs_current_A},
                        {"electrical_energy_J", sum.electrical_energy_J}};
    nlohmann::json events = nlohmann::json::array();
    for (const EventRecord& e : run.integration.events) {
      events.push_back({{"t_s", e.t}, {"kind", e.name}, {"direction", e.direction}});
    }
    entry["events"] = events;
    if (i < r.disturbance_lsiminfo.size()) {
      nlohmann::json d = {{"onset_s", *r.disturbance_onset_s}};
      for (const auto& [name, value] : lsiminfo_fields(r.disturbance_lsiminfo[i])) d[name] = json_number(value);
      entry["disturbance_lsiminfo"] = d;
    }
    if (r.setup.closed_loop) {
      entry["stepinfo"] = stepinfo_json(r.stepinfo[i]);
      entry["final_value_N"] = r.final_value[i];
      entry["final_value_source"] = r.final_value_source[i];
      entry["steady_state_error_percent"] = steady_state_error_percent(r.stepinfo[i], config.scenario.demand_step_N);
    }
    runs.push_back(entry);
  }
  nlohmann::json j = {{"scenario", r.setup.closed_loop ? "closed-loop traction demand step" : "open-loop torque step"},
                      {"config", to_json(config)},
                      {"trim", trim_json(config, r.setup.trim)},
                      {"samples", r.t_s.size()},
                      {"runs", runs},
                      {"warnings", warnings_json(r)},
                      {"versions", versions_json()}};
  if (r.setup.closed_loop) {
    const DemandCheck demand = check_demand(config);
    j["loop"] = {{"controller", {{"num", r.setup.controller->num}, {"den", r.setup.controller->den}}},
                 {"prefilter", r.setup.prefilter},
                 {"feedback_gain", r.setup.feedback_gain},
                 {"demand_step_N", config.scenario.demand_step_N},
                 {"demand_deliverable", demand.deliverable},
                 {"demand_capacity_N", json_number(demand.capacity_N)},
                 {"demand_note", demand.message}};
  }
  if (r.traction_deviation) {
    nlohmann::json dev = {{"signal", "additional traction, nonlinear - linear"},
                          {"max_abs_N", r.traction_deviation->max_abs},
                          {"rms_N", r.traction_deviation->rms},
                          {"max_abs_relative_to_linear_peak", r.traction_deviation->max_abs_relative}};
    if (r.setup.closed_loop && r.stepinfo.size() == 2) {
      nlohmann::json diff = nlohmann::json::object();
      const auto a = stepinfo_fields(r.stepinfo[0]);
      const auto b = stepinfo_fields(r.stepinfo[1]);
      for (std::size_t k = 0; k < a.size(); ++k) {
        diff[a[k].first] = json_number(a[k].second - b[k].second);
      }
      dev["stepinfo_difference"] = diff;
    }
    j["deviation"] = dev;
  }
  return j;
}

DemandCheck check_demand(const Config& config) {
  DemandCheck c;
  const double demand = config.scenario.demand_step_N;
  const models::TractionLimits limits = traction_limits(config.actuator);
  const double v0 = config.plant.base.speed_m_per_s;
  try {
    const models::TractionEnvelope e = models::traction_envelope(config.plant, limits, v0);
    c.capacity_N = e.increase.traction_delta_N;
    const models::SteadyFlapPoint& edge = demand >= 0.0 ? e.increase : e.reduction;
    if (demand > e.increase.traction_delta_N || demand < e.reduction.traction_delta_N) {
      c.deliverable = false;
      c.message = fmt::format("the demand {} N is beyond what the flap can hold at {} m/s: {} {:.4g} N at alpha = "
                              "{:.4g} rad ({:.1f} deg), limited by {}",
                              demand, v0, demand >= 0.0 ? "at most" : "at least", edge.traction_delta_N,
                              edge.alpha_rad, edge.alpha_rad * 180.0 / std::numbers::pi, to_string(edge.limit));
      return c;
    }
    if (config.plant.vehicle.speed_profile == models::SpeedProfile::kBraking && demand > 0.0) {
      const models::DemandSpeedRange range = models::demand_speed_range(config.plant, limits, demand);
      if (range.lowest_speed_m_per_s > range.floor_speed_m_per_s) {
        const double t = config.plant.vehicle.braking_start_s +
                         (v0 - range.lowest_speed_m_per_s) / config.plant.vehicle.deceleration_m_per_s2;
        c.deliverable = false;
        c.message = fmt::format("the demand {} N is deliverable while braking only down to {:.4g} m/s (t = {:.4g} s; "
                                "limited by {}); below it the flap cannot restore the trim's downforce",
                                demand, range.lowest_speed_m_per_s, t, to_string(range.limit_at_lowest));
      }
    }
  } catch (const std::invalid_argument& e) {
    c.message = std::string("the traction capacity is not available: ") + e.what();
  }
  return c;
}

std::string simulation_text(const Config& config, const ScenarioResult& r) {
  std::string out;
  if (!r.setup.closed_loop) {
    out += fmt::format(
        "Open-loop response: torque step {:+g} N*m on tau0 = {:.3f} N*m at t = 0, {} s, output every {} s ({} "
        "samples)\n",
        config.scenario.torque_step_N_m, r.setup.trim.torque_N_m, config.scenario.t_end_s,
        config.scenario.output_step_s, r.t_s.size());
    out += fmt::format("  {:<10} {:>16} {:>18} {:>18}\n", "plant", "final dF_f [N]", "peak |dF_f| [N]",
                       "final alpha [rad]");
    for (const PlantRun& run : r.runs) {
      out += fmt::format("  {:<10} {:>16.5f} {:>18.5f} {:>18.6f}\n", run.plant, run.signal("traction").back(),
                         peak_abs(run.signal("traction")), run.signal("alpha").back());
    }
  } else {
    out += fmt::format(
        "Closed loop: {} controller, demand step {:g} N of additional traction at t = 0, prefilter F = {:.6g}{}, "
        "feedback H = {:g}; {} s, output every {} s\n",
        to_string(config.controller.type), config.scenario.demand_step_N, r.setup.prefilter,
        config.controller.prefilter ? "" : " (auto = 1/T(0))", r.setup.feedback_gain, config.scenario.t_end_s,
        config.scenario.output_step_s);
    out += "  Step metrics of the additional traction (MATLAB stepinfo; y_init = 0, y_final = the loop's "
           "equilibrium under the demand):\n";
    out += fmt::format("  {:<18}", "");
    for (const PlantRun& run : r.runs) out += fmt::format(" {:>14}", run.plant);
    if (r.stepinfo.size() == 2) out += fmt::format(" {:>14}", "difference");
    out += "\n";
    const auto row = [&](const std::string& label, auto field) {
      out += fmt::format("  {:<18}", label);
      for (const StepInfo& info : r.stepinfo) out += fmt::format(" {:>14}", format_matlab_short(field(info)));
      if (r.stepinfo.size() == 2) {
        out += fmt::format(" {:>14}", format_matlab_short(field(r.stepinfo[0]) - field(r.stepinfo[1])));
      }
      out += "\n";
    };
    row("RiseTime [s]", [](const StepInfo& i) { return i.RiseTime; });
    row("SettlingTime [s]", [](const StepInfo& i) { return i.SettlingTime; });
    row("TransientTime [s]", [](const StepInfo& i) { return i.TransientTime; });
    row("SettlingMin [N]", [](const StepInfo& i) { return i.SettlingMin; });
    row("SettlingMax [N]", [](const StepInfo& i) { return i.SettlingMax; });
    row("Overshoot [%]", [](const StepInfo& i) { return i.Overshoot; });
    row("Undershoot [%]", [](const StepInfo& i) { return i.Undershoot; });
    row("Peak [N]", [](const StepInfo& i) { return i.Peak; });
    row("PeakTime [s]", [](const StepInfo& i) { return i.PeakTime; });
    row("SteadyState [N]", [](const StepInfo& i) { return i.SteadyStateValue; });
    const double demand = config.scenario.demand_step_N;
    row("SS error [%]", [demand](const StepInfo& i) { return steady_state_error_percent(i, demand); });
    const auto run_row = [&](const std::string& label, auto field) {
      out += fmt::format("  {:<18}", label);
      for (const PlantRun& run : r.runs) out += fmt::format(" {:>14}", format_matlab_short(field(run)));
      out += "\n";
    };
    const double tau0 = r.setup.trim.torque_N_m;
    run_row("peak alpha [rad]", [](const PlantRun& run) {
      const auto& a = run.signal("alpha");
      return *std::max_element(a.begin(), a.end());
    });
    run_row("peak |tau~| [N*m]", [tau0](const PlantRun& run) { return peak_abs_deviation(run.signal("torque"), tau0); });
    out += "  y_final:";
    for (std::size_t i = 0; i < r.runs.size(); ++i) {
      out += fmt::format(" {} {} ({})", r.runs[i].plant, format_matlab_short(r.final_value[i]), r.final_value_source[i]);
      out += i + 1 < r.runs.size() ? ";" : "\n";
    }
  }
  if (r.traction_deviation) {
    out += fmt::format(
        "  nonlinear - linear traction: max |dev| = {:.4g} N ({:.3g} % of the linear peak), RMS = {:.4g} N\n",
        r.traction_deviation->max_abs, 100.0 * r.traction_deviation->max_abs_relative, r.traction_deviation->rms);
  }
  out += fmt::format("  {:<10} {:>14} {:>14} {:>16} {:>14} {:>16} {:>8}\n", "plant", "min F_N [N]", "unloaded [s]",
                     "alpha range [rad]", "peak |i| [A]", "elec. energy [J]", "events");
  for (std::size_t i = 0; i < r.runs.size(); ++i) {
    const RunSummary& sum = r.summaries[i];
    out += fmt::format("  {:<10} {:>14.2f} {:>14.4g} {:>7.4f}..{:<7.4f} {:>14.4g} {:>16.4g} {:>8}\n", r.runs[i].plant,
                       sum.min_normal_force_N, sum.unloaded_time_s, sum.min_alpha_rad, sum.peak_alpha_rad,
                       sum.peak_abs_current_A, sum.electrical_energy_J, r.runs[i].integration.events.size());
  }
  for (const PlantRun& run : r.runs) {
    if (run.integration.events.empty()) continue;
    std::map<std::string, int> counts;
    for (const EventRecord& e : run.integration.events) ++counts[e.name];
    out += fmt::format("  {} events:", run.plant);
    for (const auto& [name, count] : counts) out += fmt::format(" {} x{}", name, count);
    out += fmt::format(" (first at t = {:.6g} s; all in summary.json)\n", run.integration.events.front().t);
  }
  if (r.disturbance_onset_s && !r.disturbance_lsiminfo.empty()) {
    out += fmt::format("  Disturbance response of the additional traction from t = {:.4g} s (MATLAB lsiminfo):\n",
                       *r.disturbance_onset_s);
    out += fmt::format("  {:<10} {:>14} {:>14} {:>12} {:>12} {:>12} {:>12}\n", "plant", "Transient [s]",
                       "Settling [s]", "Min [N]", "MinTime [s]", "Max [N]", "MaxTime [s]");
    for (std::size_t i = 0; i < r.disturbance_lsiminfo.size(); ++i) {
      const LsimInfo& d = r.disturbance_lsiminfo[i];
      out += fmt::format("  {:<10} {:>14} {:>14} {:>12} {:>12} {:>12} {:>12}\n", r.runs[i].plant,
                         format_matlab_short(d.TransientTime), format_matlab_short(d.SettlingTime),
                         format_matlab_short(d.Min), format_matlab_short(d.MinTime), format_matlab_short(d.Max),
                         format_matlab_short(d.MaxTime));
    }
  }
  out += "  solver statistics:\n";
  for (const PlantRun& run : r.runs) out += fmt::format("    {:<10} {}\n", run.plant, run.integration.brief_report());
  if (r.setup.closed_loop) {
    const DemandCheck demand = check_demand(config);
    if (!demand.message.empty()) out += fmt::format("  {}: {}\n", demand.deliverable ? "note" : "WARNING", demand.message);
  }
  return out + warnings_text(r);
}

std::string trim_report_text(const Config& config) {
  return trim_text(config, models::vehicle_trim(config.plant)) + capacity_text(make_capacity_report(config));
}

nlohmann::json trim_report_json(const Config& config) {
  nlohmann::json j = trim_json(config, models::vehicle_trim(config.plant));
  j["capacity"] = capacity_json(make_capacity_report(config));
  return j;
}

}  // namespace aero::app
