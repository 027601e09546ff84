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

nlohmann::json complex_json(const ComplexVector& poles) {
  nlohmann::json out = nlohmann::json::array();
  for (const Complex& p : poles) out.push_back({json_number(p.real()), json_number(p.imag())});
  return out;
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

StateSpace traction_plant(const Config& config) {
  Config open = config;
  open.controller.type = ControllerType::kNone;
  const Linearization lin = make_setup(open).linearization;
  StateSpace g;
  g.A = lin.system.A;
  g.B = lin.system.B.col(models::vehicle::kTorqueCommand);
  g.C = lin.system.C.row(models::vehicle::kTractionDelta);
  g.D = Matrix::Constant(1, 1, lin.system.D(models::vehicle::kTractionDelta, models::vehicle::kTorqueCommand));
  g.state_names = lin.system.state_names;
  return g;
}

std::optional<StateSpace> reference_filter(const StateSpace& plant, const DesignTuning& tuning) {
  if (!(tuning.notch_max_damping > 0.0)) return std::nullopt;
  StateSpace f = mode_notch_filter(plant, tuning.notch_max_damping, 1.0, 100.0);
  if (f.n_states() == 0) return std::nullopt;
  return f;
}

ControllerDesign design_controller(const Config& config, const DesignTuning& tuning, const Vector& scaling,
                                   const std::optional<StateSpace>& filter) {
  ControllerDesign d;
  d.speed_m_per_s = config.plant.base.speed_m_per_s;
  d.tuning = tuning;
  d.plant = traction_plant(config);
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
  d.weights.state_weight = Matrix::Zero(d.plant.n_states(), d.plant.n_states());
  const auto weigh = [&d](const char* state, double weight) {
    if (weight == 0.0) return;
    const auto it = std::find(d.plant.state_names.begin(), d.plant.state_names.end(), state);
    if (it == d.plant.state_names.end()) {
      throw ConfigError(fmt::format("design: the configured plant has no state {} to weigh", state));
    }
    const auto i = static_cast<Eigen::Index>(it - d.plant.state_names.begin());
    d.weights.state_weight(i, i) = weight * weight;
  };
  weigh("alpha_rate_rad_per_s", tuning.rate_weight_N_m_s_per_rad);
  weigh("body_velocity_m_per_s", tuning.body_rate_weight_N_m_s_per_m);
  d.weights.measurement_noise = 1.0;
  d.weights.input_noise = std::pow(tuning.recovery / g0, 2);
  d.weights.state_noise = tuning.state_noise;
  d.weights.regulator_decay_per_s = tuning.regulator_decay_per_s;
  d.weights.observer_decay_per_s = tuning.observer_decay_per_s;
  d.weights.reference_to_observer = tuning.two_degrees_of_freedom;
  d.design = design_lqi(d.plant, d.weights, scaling);
  if (filter) d.design.controller = with_reference_filter(d.design.controller, *filter);
  return d;
}

namespace {

/// The designs' matrices stacked block by block (scheduled) or the one design's.
Matrix stacked(const std::vector<ControllerDesign>& designs, Matrix (*part)(const ControllerRealization&)) {
  std::vector<Matrix> blocks;
  Eigen::Index rows = 0;
  for (const ControllerDesign& d : designs) {
    blocks.push_back(part(d.design.controller));
    rows += blocks.back().rows();
  }
  Matrix out(rows, blocks.front().cols());
  Eigen::Index at = 0;
  for (const Matrix& b : blocks) {
    out.middleRows(at, b.rows()) = b;
    at += b.rows();
  }
  return out;
}

Matrix part_a(const ControllerRealization& k) { return k.feedback.A; }
Matrix part_b(const ControllerRealization& k) { return k.feedback.B; }
Matrix part_c(const ControllerRealization& k) { return k.feedback.C; }
Matrix part_br(const ControllerRealization& k) { return k.reference_input; }

}  // namespace

GainTable input_gain_table(const Config& config) {
  constexpr double kStep_rad = 0.02, kMaxGain = 3.0;
  const double alpha0 = config.plant.base.trim_angle_rad;
  const double traction0 = models::vehicle_trim(config.plant).traction_N;
  const double g0 = std::abs(traction_plant(config).dc_gain()(0, 0));
  const double high = config.actuator.hard_stops ? config.actuator.angle_max_rad : alpha0 + 1.0;
  GainTable t;
  for (int i = 0;; ++i) {
    const double a = alpha0 + kStep_rad * i;
    if (a > high) break;
    Config at = config;
    at.plant.base.trim_angle_rad = a;
    double g = 0.0, traction = 0.0;
    try {
      g = traction_plant(at).dc_gain()(0, 0);
      traction = models::vehicle_trim(at.plant).traction_N;
    } catch (const std::exception&) {
      break;  // no trim there (the motor cannot hold it): the table ends
    }
    const double demand = traction - traction0;
    if (!(g > 0.0) || g0 / g > kMaxGain || (!t.demand_N.empty() && !(demand > t.demand_N.back()))) break;
    t.demand_N.push_back(i == 0 ? 0.0 : demand);
    t.gain.push_back(i == 0 ? 1.0 : g0 / g);
  }
  return t;
}

std::string controller_toml(const std::vector<ControllerDesign>& designs, const std::string& provenance,
                            const std::vector<GainTable>& gain_tables, const DesignTuning& shared) {
  const ControllerRealization& k = designs.front().design.controller;
  const bool scheduled = designs.size() > 1;
  std::string speeds, gains;
  std::vector<double> speed_row;
  for (const ControllerDesign& d : designs) {
    speeds += fmt::format("{}{}", speeds.empty() ? "" : ", ", d.speed_m_per_s);
    gains += fmt::format("{}{:.6g}", gains.empty() ? "" : ", ", d.dc_gain_N_per_N_m);
    speed_row.push_back(d.speed_m_per_s);
  }
  std::string out = fmt::format(
      "# ActiveAero controller: LQI (integral action on the traction error) with a Kalman-filter observer, {}.\n"
      "# Designed by `{}`\n"
      "# on the linearisation at vehicle.speed_m_per_s = {} m/s (G0 = {} N per N*m); {} controller states\n"
      "# (the observer's, in the balanced plant's scaled state units, then the integral of the traction error [N*s]).\n"
      "{}"
      "# Read it back as a later config file: activeaero simulate -c PLANT.toml -c controller.toml\n\n[controller]\n",
      k.two_degrees_of_freedom() ? "two degrees of freedom (the observer is told the demand)"
                                 : "one degree of freedom (C(s) on the error)",
      provenance, speeds, gains, k.feedback.n_states(),
      scheduled ? "# Scheduled: interpolated linearly on the measured speed, held beyond the end speeds; ss_a, ss_b and\n"
                  "# ss_br stack one block per speed, ss_c one row per speed.\n"
                : "");
  out += fmt::format("type = \"{}\"\ngain = 1.0\n", scheduled ? "scheduled" : "state-space");
  out += "prefilter = 1.0  # integral action: the loop settles on the demand\n";
  out += "anti_windup = \"none\"\n";
  out += fmt::format("speed_feedforward_filter_s = {}  # the torque that keeps the downforce as the speed changes\n",
                     toml_text(shared.speed_feedforward_filter_s));
  out += fmt::format("demand_margin = {}  # aim {} % above the demand: never less traction than asked for\n",
                     toml_text(shared.demand_margin), 100.0 * shared.demand_margin);
  if (scheduled) out += "schedule_speeds_m_per_s = " + toml_text(NumberMatrix{speed_row}) + "\n";
  out += "ss_a = " + toml_text(rows_of(stacked(designs, part_a))) + "\n";
  out += "ss_b = " + toml_text(rows_of(stacked(designs, part_b))) + "\n";
  out += "ss_c = " + toml_text(rows_of(stacked(designs, part_c))) + "\n";
  out += "ss_d = " + toml_text(k.feedback.D(0, 0)) + "\n";
  out += "ss_br = " + toml_text(k.reference_input.size() ? rows_of(stacked(designs, part_br)) : NumberMatrix{}) + "\n";
  out += "ss_dr = " + toml_text(k.reference_feedthrough) + "\n";
  if (!gain_tables.empty()) {
    out += "# Input-gain compensation scheduled on the demand r: the output times k(r) = G0(trim)/G0(the steady\n";
    out += "# state delivering r), the plant's DC gain (1 at r = 0, so the margins above are unchanged).\n";
    if (scheduled) out += "# One row per schedule speed, interpolated on the measured speed.\n";
    NumberMatrix demands, gains_rows;
    for (const GainTable& t : gain_tables) {
      demands.push_back(t.demand_N);
      gains_rows.push_back(t.gain);
    }
    out += "input_gain_demand_N = " + toml_text(demands) + "\n";
    out += "input_gain = " + toml_text(gains_rows) + "\n";
  }
  return out;
}

std::vector<GainTable> gain_tables(const std::vector<ControllerDesign>& designs, const Config& config) {
  std::vector<GainTable> out;
  std::size_t common = 0;
  for (const ControllerDesign& d : designs) {
    Config at = config;
    at.plant.base.speed_m_per_s = d.speed_m_per_s;
    out.push_back(input_gain_table(at));
    common = out.size() == 1 ? out.back().gain.size() : std::min(common, out.back().gain.size());
  }
  for (GainTable& t : out) {  // one rectangular matrix: every row on the same trim angles
    t.demand_N.resize(common);
    t.gain.resize(common);
  }
  return out;
}

const std::vector<TuningKnob>& tuning_knobs() {
  static const std::vector<TuningKnob> knobs{
      {"--integral-bandwidth", "integral_bandwidth_rad_per_s", &DesignTuning::integral_bandwidth_rad_per_s,
       "omega_i [rad/s]: bandwidth of the integral action, q_i = (omega_i/G0)^2", false},
      {"--output-weight", "output_weight", &DesignTuning::output_weight,
       "w_y [-]: weight on the traction deviation, q_y = (w_y/G0)^2", true},
      {"--rate-weight", "rate_weight_N_m_s_per_rad", &DesignTuning::rate_weight_N_m_s_per_rad,
       "w_a [N*m*s/rad]: weight on the flap rate, as torque per rad/s (damps the flap mode)", true},
      {"--body-rate-weight", "body_rate_weight_N_m_s_per_m", &DesignTuning::body_rate_weight_N_m_s_per_m,
       "w_b [N*m*s/m]: weight on the body's vertical velocity, as torque per m/s (damps the body mode; deflecting "
       "tyre only)",
       true},
      {"--recovery", "recovery", &DesignTuning::recovery,
       "beta [-]: input disturbance against measurement noise of the Kalman filter (large: faster observer, the "
       "full-state loop's margins recovered)",
       false},
      {"--state-noise", "state_noise", &DesignTuning::state_noise,
       "sigma_x^2 [-]: white noise on every (balanced) plant state, relative to the input disturbance: damps the "
       "observer's error on modes the input barely excites",
       false},
      {"--regulator-decay", "regulator_decay_per_s", &DesignTuning::regulator_decay_per_s,
       "a_r [1/s]: every pole of the full-state loop to the left of -a_r (prescribed degree of stability)", true},
      {"--observer-decay", "observer_decay_per_s", &DesignTuning::observer_decay_per_s,
       "a_o [1/s]: every observer-error pole to the left of -a_o (prescribed degree of stability; a plant off the "
       "design point rings at slow observer poles)",
       true},
  };
  return knobs;
}

DesignTuning DesignCommand::tuning_at(std::size_t i, std::size_t n) const {
  DesignTuning t = tuning_;
  for (std::size_t k = 0; k < knob_values_.size(); ++k) {  // empty before add_to: every knob at its default
    const std::vector<double>& v = knob_values_[k];
    if (v.empty()) continue;
    if (v.size() != 1 && v.size() != n) {
      throw ConfigError(fmt::format("design: {} has {} values for {} design speed{}: give one, or one per speed",
                                    tuning_knobs()[k].option, v.size(), n, n == 1 ? "" : "s"));
    }
    t.*tuning_knobs()[k].field = v.size() == 1 ? v.front() : v[i];
  }
  return t;
}

namespace {

nlohmann::json tuning_json(const DesignTuning& t) {
  nlohmann::json j;
  for (const TuningKnob& knob : tuning_knobs()) j[knob.json_name] = t.*knob.field;
  return j;
}

}  // namespace

void DesignCommand::add_to(CLI::App& app) {
  cmd_ = app.add_subcommand("design", "a controller for the configured plant from its linearisation (LQI + Kalman "
                                      "observer), written as DIR/controller.toml for a later -c");
  config_.add_to(cmd_);
  cmd_->add_option("--method", method_, "design method: lqi (integral action + observer)")
      ->check(CLI::IsMember({"lqi"}))
      ->capture_default_str();
  knob_values_.assign(tuning_knobs().size(), {});
  for (std::size_t k = 0; k < tuning_knobs().size(); ++k) {
    const TuningKnob& knob = tuning_knobs()[k];
    cmd_->add_option(knob.option, knob_values_[k], std::string(knob.help) + " (one value, or one per --speeds entry)")
        ->delimiter(',')
        ->check(knob.zero_allowed ? CLI::Validator(CLI::NonNegativeNumber) : CLI::Validator(CLI::PositiveNumber))
        ->default_str(fmt::format("{}", DesignTuning{}.*knob.field));
  }
  cmd_->add_option("--notch-damping", tuning_.notch_max_damping,
                   "reference shaping: notch the demand at plant modes with damping below this (0 = none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd_->add_option("--speed-feedforward-filter", tuning_.speed_feedforward_filter_s,
                   "speed feed-forward: time constant [s] of its speed filter, written as "
                   "controller.speed_feedforward_filter_s (0 = none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd_->add_option("--demand-margin", tuning_.demand_margin,
                   "the loop aims at (1 + this) x the demand, written as controller.demand_margin")
      ->check(CLI::Range(0.0, 0.1))
      ->capture_default_str();
  cmd_->add_flag("--no-gain-compensation{false}", tuning_.gain_compensation,
                 "no input-gain compensation of the plant's DC gain falling with the flap angle");
  cmd_->add_flag("--one-dof{false}", tuning_.two_degrees_of_freedom,
                 "one degree of freedom: the observer sees only the error (default: it is told the demand)");
  cmd_->add_option("--speeds", speeds_,
                   "design speeds [m/s], e.g. 20,30,40,50,60: a controller scheduled on the measured speed "
                   "(default: one controller at vehicle.speed_m_per_s)")
      ->delimiter(',');
  cmd_->add_option("-o,--output", out_dir_, "output directory for controller.toml and design.json")->capture_default_str();
  cmd_->add_flag("--json", json_, "print design.json to stdout");
}

namespace {

/// One design point's report: the plant, poles, and the loop analysed with the fragment read back.
nlohmann::json point_json(const ControllerDesign& d, const LoopAnalysis& a) {
  const LoopMargins m = worst_margins(a.margins);
  return {{"speed_m_per_s", d.speed_m_per_s},
          {"plant_dc_gain_N_per_N_m", d.dc_gain_N_per_N_m},
          {"regulator_poles", complex_json(d.design.regulator.closed_loop_poles)},
          {"observer_poles", complex_json(d.design.observer_poles)},
          {"margins",
           {{"gain_margin_dB", json_number(20.0 * std::log10(m.gain_margin))},
            {"phase_margin_deg", json_number(m.phase_margin_deg)},
            {"delay_margin_s", json_number(m.delay_margin_s)},
            {"stable", m.stable}}},
          {"linear_step",
           {{"rise_time_s", json_number(a.step.RiseTime)},
            {"settling_time_s", json_number(a.step.SettlingTime)},
            {"overshoot_pct", json_number(a.step.Overshoot)}}}};
}

std::string point_text(const nlohmann::json& p) {
  const auto number = [](const nlohmann::json& x) { return x.is_number() ? x.get<double>() : std::nan(""); };
  const nlohmann::json& m = p["margins"];
  const nlohmann::json& st = p["linear_step"];
  return fmt::format("  v = {:>5} m/s  G0 = {:<8.4g} GM = {:5.3g} dB  PM = {:5.3g} deg  DM = {:.3g} s  {}  linear step: rise "
                     "{:.3g} s, settling {:.3g} s, overshoot {:.3g} %\n",
                     p["speed_m_per_s"].get<double>(), p["plant_dc_gain_N_per_N_m"].get<double>(),
                     number(m["gain_margin_dB"]), number(m["phase_margin_deg"]), number(m["delay_margin_s"]),
                     m["stable"].get<bool>() ? "stable" : "UNSTABLE", number(st["rise_time_s"]),
                     number(st["settling_time_s"]), number(st["overshoot_pct"]));
}

}  // namespace

std::vector<ControllerDesign> DesignCommand::designs(const Config& config) const {
  const StateSpace reference_plant = traction_plant(config);
  const std::optional<StateSpace> filter = reference_filter(reference_plant, tuning_);
  if (speeds_.empty()) return {design_controller(config, tuning_at(0, 1), Vector(), filter)};
  // One set of state coordinates and one reference filter for every point (those at the
  // configured speed), so the schedule's matrices can be interpolated.
  const Vector scaling = balancing_scaling(reference_plant);
  std::vector<ControllerDesign> out;
  for (std::size_t i = 0; i < speeds_.size(); ++i) {
    Config at = config;
    at.plant.base.speed_m_per_s = speeds_[i];
    validate_config(at);
    out.push_back(design_controller(at, tuning_at(i, speeds_.size()), scaling, filter));
  }
  return out;
}

std::string DesignCommand::provenance() const {
  std::string out = "activeaero design --method " + method_;
  for (const auto& f : config_.files) out += " -c " + f;
  for (const auto& a : config_.assignments) out += " --set " + a;
  if (!speeds_.empty()) out += fmt::format(" --speeds {}", fmt::join(speeds_, ","));
  for (std::size_t k = 0; k < knob_values_.size(); ++k) {
    if (!knob_values_[k].empty()) out += fmt::format(" {} {}", tuning_knobs()[k].option, fmt::join(knob_values_[k], ","));
  }
  if (tuning_.notch_max_damping != DesignTuning{}.notch_max_damping) {
    out += fmt::format(" --notch-damping {}", tuning_.notch_max_damping);
  }
  if (!tuning_.gain_compensation) out += " --no-gain-compensation";
  if (tuning_.speed_feedforward_filter_s != DesignTuning{}.speed_feedforward_filter_s) {
    out += fmt::format(" --speed-feedforward-filter {}", tuning_.speed_feedforward_filter_s);
  }
  if (tuning_.demand_margin != DesignTuning{}.demand_margin) out += fmt::format(" --demand-margin {}", tuning_.demand_margin);
  if (!tuning_.two_degrees_of_freedom) out += " --one-dof";
  return out;
}

int DesignCommand::run() const {
  const Config config = config_.load();
  const std::vector<ControllerDesign> designs = this->designs(config);
  const std::string provenance = this->provenance();
  const std::vector<GainTable> gains = tuning_.gain_compensation ? gain_tables(designs, config) : std::vector<GainTable>{};
  const std::string fragment = controller_toml(designs, provenance, gains, tuning_);
  const Config designed = with_controller(config, fragment);

  nlohmann::json j;
  j["method"] = method_;
  j["tuning"] = {{"two_degrees_of_freedom", tuning_.two_degrees_of_freedom},
                 {"notch_max_damping", tuning_.notch_max_damping},
                 {"gain_compensation", tuning_.gain_compensation},
                 {"speed_feedforward_filter_s", tuning_.speed_feedforward_filter_s},
                 {"demand_margin", tuning_.demand_margin}};
  j["points"] = nlohmann::json::array();
  for (const ControllerDesign& d : designs) {
    Config at = designed;
    at.plant.base.speed_m_per_s = d.speed_m_per_s;  // a schedule is analysed at its own design speed
    j["points"].push_back(point_json(d, analyze_loop(at)));
    j["points"].back()["tuning"] = tuning_json(d.tuning);
  }
  OutputFileSet files(out_dir_);
  files.write("controller.toml", fragment);
  files.write("design.json", j.dump(2) + "\n");
  files.commit();
  if (json_) {
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::cout << fmt::format("LQI design ({}), {}\n", tuning_.two_degrees_of_freedom ? "2-DOF" : "1-DOF", provenance);
  for (const nlohmann::json& p : j["points"]) std::cout << point_text(p);
  std::cout << fmt::format("wrote {0}/controller.toml, {0}/design.json\n", out_dir_);
  return 0;
}

}  // namespace aero::app
