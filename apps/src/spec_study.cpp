#include "aero/app/spec_study.hpp"
#include "source_helpers.hpp"

#include "aero/app/analyze.hpp"
#include "aero/app/interrupt.hpp"
#include "aero/app/json_number.hpp"
#include "aero/app/output_files.hpp"
#include "aero/app/parallel.hpp"
#include "aero/app/scenario.hpp"
#include "aero/models/traction_capacity.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <thread>
#include <tuple>
#include <utility>

namespace aero::app {
namespace {

/// |steady-state error| below this [%] is zero: the loop's equilibrium is found by Newton to
/// ~1e-12 relative, so an integrating loop's error is rounding of that size (±1e-9 % seen), far
/// inside the spec's [0, +10 %].
constexpr double kZeroSteadyErrorPct = 1e-6;

/// The point's own configuration: flat road, its speed profile, speed, demand and span.
Config point_config(const Config& base, const SpecPoint& p) {
  Config c = base;
  c.plant.road.profile = models::RoadProfile::kFlat;
  c.plant.vehicle.speed_profile = p.braking ? models::SpeedProfile::kBraking : models::SpeedProfile::kConstant;
  c.plant.base.speed_m_per_s = p.speed_m_per_s;
  c.scenario.demand_step_N = p.demand_N;
  c.scenario.t_end_s = p.t_end_s;
  validate_config(c);
  return c;
}

void braking_points(const Config& config, const SpecStudyOptions& o, std::vector<SpecPoint>& out) {
  models::VehiclePlantParameters p = config.plant;
  p.vehicle.speed_profile = models::SpeedProfile::kBraking;
  p.base.speed_m_per_s = o.braking_from_m_per_s;
  const double v0 = p.base.speed_m_per_s;
  for (const double demand : o.braking_demands_N) {
    // Judged while the demand is at most half of what the flap can deliver, as the constant-speed
    // steps are: until max ΔF_f(v) falls to twice the demand.
    const models::DemandSpeedRange range = models::demand_speed_range(p, traction_limits(config.actuator), 2.0 * demand);
    if (!range.deliverable_at_nominal) continue;
    const double horizon =
        p.vehicle.braking_start_s + (v0 - range.lowest_speed_m_per_s) / p.vehicle.deceleration_m_per_s2;
    if (!(horizon >= kMinBrakingHorizon_s)) continue;
    out.push_back({true, v0, demand, range.capacity_at_nominal_N, std::min(horizon, 2.0 * o.t_end_s)});
  }
}

void add_failure(SpecOutcome& o, bool failed, const std::string& what) {
  if (failed) o.failures.push_back(what);
}

void judge(SpecOutcome& o, const Specification& s, double current_limit_A) {
  add_failure(o, !(o.rise_time_s <= s.rise_time_max_s), "rise");
  add_failure(o, !(o.settling_time_s <= s.settling_time_max_s), "settling");
  add_failure(o, !(o.steady_error_pct >= s.steady_error_min_pct && o.steady_error_pct <= s.steady_error_max_pct),
              "steady-state error");
  add_failure(o, o.stop_contact, "hard stop");
  add_failure(o, current_limit_A > 0.0 && o.peak_current_A > current_limit_A, "current");
  add_failure(o, !(o.gain_margin_dB >= s.gain_margin_min_dB), "gain margin");
  add_failure(o, !(o.phase_margin_deg >= s.phase_margin_min_deg), "phase margin");
}

/// GM [dB] and PM [deg] of the configured loop (PM −inf when the loop is unstable).
std::pair<double, double> margins_dB_deg(const Config& c) {
  const LoopMargins m = worst_margins(analyze_loop(c).margins);
  return {20.0 * std::log10(m.gain_margin), m.stable ? m.phase_margin_deg : -std::numeric_limits<double>::infinity()};
}

/// The loop where a constant-speed step settles: the plant re-trimmed at the angle that delivers
/// the demand, the controller's input gain k(r, v) at that demand folded into controller.gain.
Config operating_point_config(const Config& c, const std::optional<InputGainTable>& gain, double alpha_rad) {
  Config op = c;
  if (gain) op.controller.gain *= gain->at(c.scenario.demand_step_N, c.plant.base.speed_m_per_s);
  op.plant.base.trim_angle_rad = alpha_rad;
  validate_config(op);
  return op;
}

/// The margins judged: of the configured loop at its trim (where the step starts) and of the loop
/// `op` where the run ends, re-trimmed at `op_alpha_rad` with k(r, v) of the run's input-gain
/// table (ScenarioSetup::input_gain, or none) folded in; the worse of the two.
void judge_margins(SpecOutcome& o, const Config& trim, const Config& op, double op_alpha_rad,
                   const std::optional<InputGainTable>& gain) {
  std::tie(o.gain_margin_trim_dB, o.phase_margin_trim_deg) = margins_dB_deg(trim);
  o.operating_alpha_rad = op_alpha_rad;
  std::tie(o.gain_margin_op_dB, o.phase_margin_op_deg) = margins_dB_deg(operating_point_config(op, gain, op_alpha_rad));
  o.gain_margin_dB = std::min(o.gain_margin_trim_dB, o.gain_margin_op_dB);
  o.phase_margin_deg = std::min(o.phase_margin_trim_deg, o.phase_margin_op_deg);
}

/// Braking: the loop where the window ends — at the speed reached, with the controller as it runs
/// there (held at the start speed with the speed feed-forward, as make_setup holds it; else
/// scheduled at the end speed).
Config braking_end_config(const Config& c, double end_speed_m_per_s) {
  Config end = c.controller.speed_feedforward_filter_s > 0.0 ? with_schedule_held(c, c.plant.base.speed_m_per_s) : c;
  end.plant.vehicle.speed_profile = models::SpeedProfile::kConstant;
  end.plant.base.speed_m_per_s = end_speed_m_per_s;
  validate_config(end);
  return end;
}

}  // namespace

std::vector<SpecPoint> spec_points(const Config& config, const SpecStudyOptions& o) {
  std::vector<SpecPoint> out;
  for (const double v : o.speeds_m_per_s) {
    const double capacity = models::traction_capacity(config.plant, traction_limits(config.actuator), v).increase.traction_delta_N;
    std::vector<double> demands{1.0};
    for (const double f : o.fractions) demands.push_back(f * capacity);
    for (const double d : demands) {
      if (d > 0.0 && d <= capacity) out.push_back({false, v, d, capacity, o.t_end_s});
    }
  }
  braking_points(config, o, out);
  return out;
}

SpecOutcome run_spec_point(const Config& config, const SpecPoint& point, const Specification& spec) {
  SpecOutcome o;
  o.point = point;
  o.gain_margin_dB = o.phase_margin_deg = o.gain_margin_trim_dB = o.phase_margin_trim_deg = kNaN;
  o.operating_alpha_rad = o.gain_margin_op_dB = o.phase_margin_op_deg = kNaN;
  try {
    const Config c = point_config(config, point);
    const ScenarioResult r = run_scenario(c, PlantSelection::kNonlinear);
    const StepInfo& step = r.stepinfo.front();
    o.rise_time_s = step.RiseTime;
    o.settling_time_s = step.SettlingTime;
    // Constant speed: the loop's equilibrium. Braking: no equilibrium while the car slows; the
    // traction at the end of the deliverable span.
    const double final = point.braking ? r.runs.front().signal("traction").back() : r.final_value.front();
    o.steady_error_pct = 100.0 * (final - point.demand_N) / point.demand_N;
    if (std::abs(o.steady_error_pct) < kZeroSteadyErrorPct) o.steady_error_pct = 0.0;
    const RunSummary& summary = r.summaries.front();
    o.peak_current_A = summary.peak_abs_current_A;
    o.stop_contact = c.actuator.hard_stops && (summary.peak_alpha_rad >= c.actuator.angle_max_rad ||
                                               summary.min_alpha_rad <= c.actuator.angle_min_rad);
    if (point.braking) {
      const PlantRun& run = r.runs.front();
      judge_margins(o, c, braking_end_config(c, run.signal("speed").back()), run.signal("alpha").back(), r.setup.input_gain);
    } else {
      const double settled_alpha_rad =
          models::steady_point_for_demand(c.plant, traction_limits(c.actuator), c.plant.base.speed_m_per_s, point.demand_N)
              .alpha_rad;
      judge_margins(o, c, c, settled_alpha_rad, r.setup.input_gain);
    }
    judge(o, spec, c.plant.motor.model == models::MotorModel::kDc ? c.plant.motor.current_limit_A : 0.0);
  } catch (const std::exception& e) {
    o.error = e.what();
  }
  return o;
}

namespace {

std::string csv_of(const std::vector<SpecOutcome>& outcomes) {
  std::string out =
      "profile,speed_m_per_s,demand_N,capacity_N,demand_fraction,t_end_s,rise_time_s,settling_time_s,"
      "steady_error_pct,peak_current_A,stop_contact,gain_margin_dB,phase_margin_deg,operating_alpha_rad,"
      "gain_margin_trim_dB,phase_margin_trim_deg,gain_margin_op_dB,phase_margin_op_deg,pass,failures,error\n";
  for (const SpecOutcome& o : outcomes) {
    const SpecPoint& p = o.point;
    std::string failures;
    for (const auto& f : o.failures) failures += (failures.empty() ? "" : ";") + f;
    std::string error = o.error;
    for (char& ch : error) {
      if (ch == ',' || ch == '\n' || ch == '"') ch = ' ';
    }
    out += fmt::format(
        "{},{},{:.6g},{:.6g},{:.4g},{:.4g},{:.6g},{:.6g},{:.6g},{:.6g},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
        "{},{},{}\n",
        p.braking ? "braking" : "constant", p.speed_m_per_s, p.demand_N, p.capacity_N, p.demand_N / p.capacity_N,
        p.t_end_s, o.rise_time_s, o.settling_time_s, o.steady_error_pct, o.peak_current_A, o.stop_contact ? 1 : 0,
        o.gain_margin_dB, o.phase_margin_deg, o.operating_alpha_rad, o.gain_margin_trim_dB, o.phase_margin_trim_deg,
        o.gain_margin_op_dB, o.phase_margin_op_deg, o.pass() ? 1 : 0, failures, error);
  }
  return out;
}

nlohmann::json json_of(const std::vector<SpecOutcome>& outcomes, const Specification& s) {
  nlohmann::json j;
  j["specification"] = {{"rise_time_max_s", s.rise_time_max_s},
                        {"settling_time_max_s", s.settling_time_max_s},
                        {"steady_error_pct", {s.steady_error_min_pct, s.steady_error_max_pct}},
                        {"gain_margin_min_dB", s.gain_margin_min_dB},
                        {"phase_margin_min_deg", s.phase_margin_min_deg}};
  int passed = 0;
  nlohmann::json points = nlohmann::json::array();
  for (const SpecOutcome& o : outcomes) {
    passed += o.pass() ? 1 : 0;
    points.push_back({{"profile", o.point.braking ? "braking" : "constant"},
                      {"speed_m_per_s", o.point.speed_m_per_s},
                      {"demand_N", o.point.demand_N},
                      {"capacity_N", o.point.capacity_N},
                      {"t_end_s", o.point.t_end_s},
                      {"rise_time_s", json_number(o.rise_time_s)},
                      {"settling_time_s", json_number(o.settling_time_s)},
                      {"steady_error_pct", json_number(o.steady_error_pct)},
                      {"peak_current_A", json_number(o.peak_current_A)},
                      {"stop_contact", o.stop_contact},
                      {"gain_margin_dB", json_number(o.gain_margin_dB)},
                      {"phase_margin_deg", json_number(o.phase_margin_deg)},
                      {"operating_alpha_rad", json_number(o.operating_alpha_rad)},
                      {"margins_at_trim",
                       {{"gain_margin_dB", json_number(o.gain_margin_trim_dB)},
                        {"phase_margin_deg", json_number(o.phase_margin_trim_deg)}}},
                      {"margins_at_operating_point",
                       {{"gain_margin_dB", json_number(o.gain_margin_op_dB)},
                        {"phase_margin_deg", json_number(o.phase_margin_op_deg)}}},
                      {"pass", o.pass()},
                      {"failures", o.failures},
                      {"error", o.error}});
  }
  j["points"] = points;
  j["passed"] = passed;
  j["total"] = outcomes.size();
  return j;
}

std::string text_of(const std::vector<SpecOutcome>& outcomes) {
  std::string out = fmt::format("{:>9} {:>7} {:>9} {:>6} {:>7} {:>9} {:>8} {:>8} {:>7} {:>7}  {}\n", "profile",
                                "v [m/s]", "demand[N]", "of cap", "rise[s]", "settle[s]", "ss err%", "|i| [A]",
                                "GM[dB]", "PM[deg]", "result");
  int passed = 0;
  for (const SpecOutcome& o : outcomes) {
    passed += o.pass() ? 1 : 0;
    std::string result = o.pass() ? "pass" : "FAIL:";
    for (const auto& f : o.failures) result += " " + f;
    if (!o.error.empty()) result += " run failed: " + o.error;
    out += fmt::format("{:>9} {:>7.4g} {:>9.4g} {:>5.0f}% {:>7.3f} {:>9.3f} {:>8.3g} {:>8.3g} {:>7.3g} {:>7.3g}  {}\n",
                       o.point.braking ? "braking" : "constant", o.point.speed_m_per_s, o.point.demand_N,
                       100.0 * o.point.demand_N / o.point.capacity_N, o.rise_time_s, o.settling_time_s,
                       o.steady_error_pct, o.peak_current_A, o.gain_margin_dB, o.phase_margin_deg, result);
  }
  out += "GM, PM: the worse of the loop linearised at the trim and at the steady state the step settles at\n";
  return out + fmt::format("{} of {} points meet the specification\n", passed, outcomes.size());
}

/// The map: demand fraction against speed, pass (filled circle) or fail (cross), braking apart.
std::string plot_script(const std::filesystem::path& csv, const std::filesystem::path& png, const std::string& title) {
  return fmt::format(
      "set terminal pngcairo noenhanced size 1000,650 font 'Sans,11'\nset output '{png}'\n"
      "set datafile separator ','\nset key outside right top\nset grid\n"
      "set title '{title}'\nset xlabel 'speed [m/s] (braking runs: the speed they start from)'\n"
      "set ylabel 'demand / traction capacity at that speed [-]'\nset yrange [0:0.75]\nset xrange [15:65]\n"
      "plot '{csv}' every ::1 using (strcol(1) eq \"constant\" && $19 == 1 ? $2 : 1/0):5 with points pt 7 ps 2 lc rgb '#1a9850' "
      "title 'pass', \\\n"
      "     '{csv}' every ::1 using (strcol(1) eq \"constant\" && $19 == 0 ? $2 : 1/0):5 with points pt 2 ps 2.5 lw 2 "
      "lc rgb '#d73027' title 'fail', \\\n"
      "     '{csv}' every ::1 using (strcol(1) eq \"braking\" && $19 == 1 ? $2 + 1.5 : 1/0):5 with points pt 9 ps 2 "
      "lc rgb '#1a9850' title 'braking: pass', \\\n"
      "     '{csv}' every ::1 using (strcol(1) eq \"braking\" && $19 == 0 ? $2 + 1.5 : 1/0):5 with points pt 8 ps 2 lw 2 "
      "lc rgb '#d73027' title 'braking: fail', \\\n"
      "     '{csv}' every ::1 using (strcol(1) eq \"constant\" ? $2 : $2 + 1.5):($5 + 0.02):(stringcolumn(20)) with labels rotate by 35 left "
      "offset 0.3,0 font ',7' notitle\n",
      fmt::arg("png", png.string()), fmt::arg("csv", csv.string()), fmt::arg("title", title));
}

}  // namespace

void SpecStudyCommand::add_to(CLI::App& study) {
  cmd_ = study.add_subcommand("spec", "the report's specification (issue 15) on the nonlinear plant over the envelope: "
                                      "spec.csv, spec.json, spec.png");
  config_.add_to(cmd_);
  cmd_->add_option("--speeds", options_.speeds_m_per_s, "constant speeds [m/s]")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_option("--fractions", options_.fractions, "demand steps as fractions of the capacity (besides 1 N)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, 1.0).description("in (0, 1]") & CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_option("--braking-demands", options_.braking_demands_N,
                   "demands [N] under the braking profile from --braking-from")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_option("--braking-from", options_.braking_from_m_per_s, "speed the braking runs start from [m/s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_option("--t-end", options_.t_end_s, "simulated span of the constant-speed steps [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd_->add_option("--jobs", options_.jobs, "threads (0 = every core)")->check(CLI::NonNegativeNumber);
  cmd_->add_option("-o,--output", out_dir_, "output directory")->capture_default_str();
}

int SpecStudyCommand::run() const {
  const Config config = config_.load();
  if (config.controller.type == ControllerType::kNone) {
    throw ConfigError("study spec: controller.type = \"none\": the specification is for a closed loop");
  }
  const std::vector<SpecPoint> points = spec_points(config, options_);
  const Specification spec;
  std::vector<SpecOutcome> outcomes(points.size());
  const int jobs = options_.jobs > 0 ? options_.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  parallel_for(points.size(), jobs, [] { return interrupt_requested() != 0; },
               [&](std::size_t k) { outcomes[k] = run_spec_point(config, points[k], spec); });
  stop_if_interrupted("during the spec study");
  OutputFileSet files(out_dir_);
  const std::string csv = csv_of(outcomes);
  files.write("spec.csv", csv);
  files.write("spec.json", json_of(outcomes, spec).dump(2) + "\n");
  const std::string title = fmt::format("{} controller against the specification", to_string(config.controller.type));
  const std::filesystem::path png = files.reserve("spec.png");
  const std::string plot_problem = render_gnuplot(plot_script(files.staged_path("spec.csv"), png, title), png);
  files.commit();
  std::cout << text_of(outcomes);
  std::cout << fmt::format("wrote {0}/spec.csv, {0}/spec.json{1}\n", out_dir_,
                           plot_problem.empty() ? ", " + out_dir_ + "/spec.png" : " (no plot: " + plot_problem + ")");
  return 0;
}

}  // namespace aero::app
