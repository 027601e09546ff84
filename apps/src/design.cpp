#include "aero/app/design.hpp"

#include "aero/app/analyze.hpp"
#include "aero/app/json_number.hpp"
#include "aero/app/output_files.hpp"
#include "aero/app/scenario.hpp"
#include "aero/core/parameter.hpp"
#include "aero/models/vehicle_plant.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>

namespace aero::app {
namespace {

/// The plant seen by the controller: τ̃ (motor torque command) → ΔF_f (additional traction).
StateSpace traction_plant(const Linearization& lin) {
  StateSpace g;
  g.A = lin.system.A;
  g.B = lin.system.B.col(models::vehicle::kTorqueCommand);
  g.C = lin.system.C.row(models::vehicle::kTractionDelta);
  g.D = Matrix::Constant(1, 1, lin.system.D(models::vehicle::kTractionDelta, models::vehicle::kTorqueCommand));
  g.state_names = lin.system.state_names;
  return g;
}

NumberMatrix rows_of(const Matrix& m) {
  NumberMatrix out(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) out[static_cast<std::size_t>(i)].push_back(m(i, j));
  }
  return out;
}

nlohmann::json complex_json(const ComplexVector& poles) {
  nlohmann::json out = nlohmann::json::array();
  for (const Complex& p : poles) out.push_back({json_number(p.real()), json_number(p.imag())});
  return out;
}

double slowest(const ComplexVector& poles) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const Complex& p : poles) worst = std::max(worst, p.real());
  return worst;
}

/// The configuration with the designed controller read back from its own fragment, as
/// `-c DIR/controller.toml` reads it.
Config with_controller(const Config& config, const std::string& fragment) {
  Config out = config;
  apply_toml(out, fragment, "controller.toml");
  validate_config(out);
  return out;
}

}  // namespace

ControllerDesign design_controller(const Config& config, const DesignTuning& tuning) {
  Config open = config;
  open.controller.type = ControllerType::kNone;
  const ScenarioSetup setup = make_setup(open);
  ControllerDesign d;
  d.speed_m_per_s = config.plant.base.speed_m_per_s;
  d.plant = traction_plant(setup.linearization);
  d.dc_gain_N_per_N_m = std::abs(d.plant.dc_gain()(0, 0));
  const models::FlapAuthority authority = models::flap_authority(config.plant, config.plant.base.trim_angle_rad);
  if (!authority.has_authority() || !(d.dc_gain_N_per_N_m > 0.0)) {
    throw ConfigError(fmt::format("design: the flap has no authority at aero.trim_angle_rad = {} rad (dF_L/dalpha = "
                                  "{:.3g} N/rad): no controller can move the traction; trim where the lift changes "
                                  "with the angle",
                                  config.plant.base.trim_angle_rad, authority.downforce_slope_N_per_rad));
  }
  const double g0 = d.dc_gain_N_per_N_m;
  d.weights.input_weight = 1.0;
  d.weights.integral_weight = std::pow(tuning.integral_bandwidth_rad_per_s / g0, 2);
  d.weights.output_weight = std::pow(tuning.output_weight / g0, 2);
  d.weights.measurement_noise = 1.0;
  d.weights.input_noise = std::pow(tuning.recovery / g0, 2);
  d.weights.state_noise = tuning.state_noise;
  d.weights.reference_to_observer = tuning.two_degrees_of_freedom;
  d.design = design_lqi(d.plant, d.weights);
  return d;
}

std::string controller_toml(const ControllerDesign& d, const std::string& provenance) {
  const ControllerRealization& k = d.design.controller;
  std::string out = fmt::format(
      "# ActiveAero controller: LQI (integral action on the traction error) with a Kalman-filter observer, {}.\n"
      "# Designed by `{}`\n"
      "# on the linearisation at vehicle.speed_m_per_s = {} m/s (G0 = {:.6g} N per N*m); {} controller states\n"
      "# (the observer's, in the balanced plant's scaled state units, then the integral of the traction error [N*s]).\n"
      "# Read it back as a later config file: activeaero simulate -c PLANT.toml -c controller.toml\n\n[controller]\n",
      k.two_degrees_of_freedom() ? "two degrees of freedom (the observer is told the demand)"
                                 : "one degree of freedom (C(s) on the error)",
      provenance, d.speed_m_per_s, d.dc_gain_N_per_N_m, k.feedback.n_states());
  out += "type = \"state-space\"\ngain = 1.0\nprefilter = 1.0  # integral action: the loop settles on the demand\n";
  out += "anti_windup = \"none\"\n";
  out += "ss_a = " + toml_text(rows_of(k.feedback.A)) + "\n";
  out += "ss_b = " + toml_text(rows_of(k.feedback.B)) + "\n";
  out += "ss_c = " + toml_text(rows_of(k.feedback.C)) + "\n";
  out += "ss_d = " + toml_text(k.feedback.D(0, 0)) + "\n";
  out += "ss_br = " + toml_text(k.reference_input.size() ? rows_of(Matrix(k.reference_input)) : NumberMatrix{}) + "\n";
  out += "ss_dr = " + toml_text(k.reference_feedthrough) + "\n";
  return out;
}

void DesignCommand::add_to(CLI::App& app) {
  cmd_ = app.add_subcommand("design", "a controller for the configured plant from its linearisation (LQI + Kalman "
                                      "observer), written as DIR/controller.toml for a later -c");
  config_.add_to(cmd_);
  cmd_->add_option("--method", method_, "design method: lqi (integral action + observer)")
      ->check(CLI::IsMember({"lqi"}))
      ->capture_default_str();
  cmd_->add_option("--integral-bandwidth", tuning_.integral_bandwidth_rad_per_s,
                   "omega_i [rad/s]: bandwidth of the integral action, q_i = (omega_i/G0)^2")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_option("--output-weight", tuning_.output_weight, "w_y [-]: weight on the traction deviation, q_y = (w_y/G0)^2")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd_->add_option("--recovery", tuning_.recovery,
                   "beta [-]: input disturbance against measurement noise of the Kalman filter (large: faster "
                   "observer, the full-state loop's margins recovered)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_option("--state-noise", tuning_.state_noise,
                   "sigma_x^2 [-]: white noise on every (balanced) plant state, relative to the input disturbance: "
                   "damps the observer's error on modes the input barely excites")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_flag("--one-dof{false}", tuning_.two_degrees_of_freedom,
                 "one degree of freedom: the observer sees only the error (default: it is told the demand)");
  cmd_->add_option("-o,--output", out_dir_, "output directory for controller.toml and design.json")->capture_default_str();
  cmd_->add_flag("--json", json_, "print design.json to stdout");
}

int DesignCommand::run() const {
  const Config config = config_.load();
  const ControllerDesign d = design_controller(config, tuning_);
  std::string provenance = "activeaero design --method " + method_;
  for (const auto& f : config_.files) provenance += " -c " + f;
  for (const auto& a : config_.assignments) provenance += " --set " + a;
  const std::string fragment = controller_toml(d, provenance);
  const LoopAnalysis a = analyze_loop(with_controller(config, fragment));
  const LoopMargins m = worst_margins(a.margins);

  nlohmann::json j;
  j["method"] = method_;
  j["speed_m_per_s"] = d.speed_m_per_s;
  j["plant_dc_gain_N_per_N_m"] = d.dc_gain_N_per_N_m;
  j["tuning"] = {{"integral_bandwidth_rad_per_s", tuning_.integral_bandwidth_rad_per_s},
                 {"output_weight", tuning_.output_weight},
                 {"recovery", tuning_.recovery},
                 {"two_degrees_of_freedom", tuning_.two_degrees_of_freedom}};
  j["regulator_poles"] = complex_json(d.design.regulator.closed_loop_poles);
  j["observer_poles"] = complex_json(d.design.observer_poles);
  j["margins"] = {{"gain_margin_dB", json_number(20.0 * std::log10(m.gain_margin))},
                  {"phase_margin_deg", json_number(m.phase_margin_deg)},
                  {"delay_margin_s", json_number(m.delay_margin_s)},
                  {"stable", m.stable}};
  j["linear_step"] = {{"rise_time_s", json_number(a.step.RiseTime)},
                      {"settling_time_s", json_number(a.step.SettlingTime)},
                      {"overshoot_pct", json_number(a.step.Overshoot)}};
  OutputFileSet files(out_dir_);
  files.write("controller.toml", fragment);
  files.write("design.json", j.dump(2) + "\n");
  files.commit();
  if (json_) {
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::cout << fmt::format(
      "LQI design at v = {} m/s (G0 = {:.4g} N per N*m): omega_i = {} rad/s, w_y = {}, beta = {}, {}\n"
      "  slowest regulator pole {:.4g} 1/s, slowest observer pole {:.4g} 1/s\n"
      "  linear loop: GM = {:.3g} dB, PM = {:.3g} deg, delay margin = {:.3g} s, {}\n"
      "  linear step: rise {:.3g} s, settling (2 %) {:.3g} s, overshoot {:.3g} %\n"
      "wrote {}/controller.toml, {}/design.json\n",
      d.speed_m_per_s, d.dc_gain_N_per_N_m, tuning_.integral_bandwidth_rad_per_s, tuning_.output_weight,
      tuning_.recovery, tuning_.two_degrees_of_freedom ? "2-DOF" : "1-DOF", slowest(d.design.regulator.closed_loop_poles),
      slowest(d.design.observer_poles), 20.0 * std::log10(m.gain_margin), m.phase_margin_deg, m.delay_margin_s,
      m.stable ? "stable" : "UNSTABLE", a.step.RiseTime, a.step.SettlingTime, a.step.Overshoot, out_dir_, out_dir_);
  return 0;
}

}  // namespace aero::app
