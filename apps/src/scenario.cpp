#include "aero/app/scenario.hpp"

#include "aero/app/study.hpp"

#include "aero/core/closed_loop.hpp"
#include "aero/core/controllers.hpp"
#include "aero/core/open_loop.hpp"
#include "aero/models/speed_feedforward.hpp"
#include "aero/models/vehicle_plant.hpp"
#include "aero/models/vehicle_system.hpp"
#include "aero/solvers/registry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace aero::app {

PlantSelection parse_plant_selection(const std::string& name) {
  if (name == "nonlinear") return PlantSelection::kNonlinear;
  if (name == "linear") return PlantSelection::kLinear;
  if (name == "both") return PlantSelection::kBoth;
  throw std::invalid_argument(fmt::format("--plant {}: unknown plant; allowed: nonlinear, linear, both", name));
}

std::vector<double> output_grid(double t_end_s, double output_step_s) {
  std::vector<double> t;
  const auto n = static_cast<long>(std::floor(t_end_s / output_step_s * (1.0 + 1e-12)));
  t.reserve(static_cast<std::size_t>(n) + 2);
  for (long k = 0; k <= n; ++k) t.push_back(static_cast<double>(k) * output_step_s);
  // A last point that rounded onto (or just past) t_end is replaced by t_end itself.
  while (t.size() > 1 && t.back() >= t_end_s) t.pop_back();
  t.push_back(t_end_s);
  return t;
}

IntegratorOptions integrator_options(const SolverConfig& solver, std::vector<double> output_times,
                                     const std::vector<std::string>& state_names) {
  IntegratorOptions options;
  options.rtol = solver.rtol;
  options.atol = solver.atol;
  if (!solver.atol_per_state.empty()) options.atol_per_state = resolve_atol_per_state(solver, state_names);
  options.max_steps = solver.max_steps;
  if (solver.max_step_s > 0.0) options.max_step = solver.max_step_s;
  options.fixed_step = solver.fixed_step_s;
  options.output_times = std::move(output_times);
  return options;
}

/// The smallest derived budget: 10⁵ steps cost 0.2–1 s on this machine (2 µs per CVODE step
/// measured on the vehicle loop, up to 10 µs with the dc motor's 10 states), so short runs and
/// runs with a coarse output grid are never starved, and no run is bounded by more than that.
constexpr double kMinStepBudget = 1e5;

long derived_step_budget(const IntegratorOptions& options, double t0, double spectral_radius_per_s,
                         double sample_period_s) {
  const double span = options.output_times.back() - t0;
  // Each sample interval of a sampled loop is a restart, like an output interval.
  const double samples = sample_period_s > 0.0 ? std::ceil(span / sample_period_s) : 0.0;
  const auto intervals = static_cast<double>(options.output_times.size()) + samples;
  double budget = std::max(kMinStepBudget, 20.0 * (intervals + std::ceil(span * spectral_radius_per_s)));
  if (options.fixed_step > 0.0) budget += std::ceil(span / options.fixed_step) + intervals;
  // Far beyond any run that finishes in seconds; the cap only keeps the conversion defined.
  return static_cast<long>(std::min(budget, 1e15));
}

void bound_run(IntegratorOptions& options, const SolverConfig& solver, const OdeProblem& problem, double t0,
               VectorConstRef x0) {
  options.max_total_steps =
      solver.max_total_steps > 0 ? solver.max_total_steps : derived_step_budget(options, t0, spectral_radius(problem, t0, x0),
                                                                      problem.sampled.period_s);
  options.min_step = solver.min_step_relative * (options.output_times.back() - t0);
}

namespace {

Matrix to_matrix(const NumberMatrix& rows) {
  if (rows.empty()) return Matrix(0, 0);
  Matrix m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.front().size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) m(i, j) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  }
  return m;
}

/// controller.ss_*: the realisation, or a ConfigError naming the keys.
ControllerRealization make_realization(const ControllerConfig& c) {
  const StateSpaceControllerConfig& m = c.state_space;
  if (m.a.empty()) {
    throw ConfigError("controller.type = \"state-space\": controller.ss_a is empty; give controller.ss_a, ss_b, ss_c "
                      "(and ss_d), e.g. from `activeaero design -o DIR` as -c DIR/controller.toml");
  }
  try {
    return state_space_controller(c.gain, to_matrix(m.a), to_matrix(m.b), to_matrix(m.c), m.d, to_matrix(m.br), m.dr);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(fmt::format("controller.type = \"state-space\": {} (controller.ss_a is {}x{})", e.what(),
                                  m.a.size(), m.a.front().size()));
  }
}

Matrix block(const Matrix& m, Eigen::Index i, Eigen::Index rows) {
  return m.rows() == 0 ? Matrix(0, 0) : Matrix(m.middleRows(i * rows, rows));
}

/// controller.type = "scheduled": one realisation per speed of controller.schedule_speeds_m_per_s,
/// from the stacked controller.ss_* blocks (speed is plant input kSpeed).
ControllerSchedule make_schedule(const ControllerConfig& c) {
  const StateSpaceControllerConfig& m = c.state_space;
  if (m.schedule_speeds.size() != 1 || m.a.empty()) {
    throw ConfigError("controller.type = \"scheduled\": give controller.schedule_speeds_m_per_s (one row of speeds) "
                      "and the stacked controller.ss_a, ss_b, ss_c, e.g. from `activeaero design --speeds ... -o DIR`");
  }
  ControllerSchedule s;
  s.input = models::vehicle::kSpeed;
  s.points = m.schedule_speeds.front();
  const auto k = static_cast<Eigen::Index>(s.points.size());
  const Matrix a = to_matrix(m.a), b = to_matrix(m.b), cm = to_matrix(m.c), br = to_matrix(m.br);
  const Eigen::Index n = a.cols();
  if (a.rows() != k * n || b.rows() != k * n || cm.rows() != k || (br.size() > 0 && br.rows() != k * n)) {
    throw ConfigError(fmt::format("controller.type = \"scheduled\": {} speeds need controller.ss_a with {}x{} (it is "
                                  "{}x{}), ss_b with {} rows ({}), ss_c with {} rows ({}) and ss_br empty or with {} "
                                  "rows ({})",
                                  k, k * n, n, a.rows(), n, k * n, b.rows(), k, cm.rows(), k * n, br.rows()));
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    try {
      s.controllers.push_back(
          state_space_controller(c.gain, block(a, i, n), block(b, i, n), block(cm, i, 1), m.d, block(br, i, n), m.dr));
    } catch (const std::invalid_argument& e) {
      throw ConfigError(fmt::format("controller.type = \"scheduled\", speed {} m/s: {}", s.points[static_cast<std::size_t>(i)],
                                    e.what()));
    }
  }
  for (std::size_t i = 1; i < s.points.size(); ++i) {
    if (!(s.points[i] > s.points[i - 1])) {
      throw ConfigError(fmt::format("controller.schedule_speeds_m_per_s: the speeds must increase ({} then {})",
                                    s.points[i - 1], s.points[i]));
    }
  }
  return s;
}

/// controller.input_gain_demand_N / input_gain: the table on the demand (one row, or one row per
/// speed of a scheduled controller's controller.schedule_speeds_m_per_s), or none.
std::optional<InputGainTable> make_input_gain(const ControllerConfig& c) {
  const StateSpaceControllerConfig& m = c.state_space;
  if (m.input_gain_demand.empty() && m.input_gain.empty()) return std::nullopt;
  if (m.input_gain_demand.size() != m.input_gain.size() ||
      (!m.input_gain.empty() && m.input_gain_demand.front().size() != m.input_gain.front().size())) {
    const auto row_length = [](const NumberMatrix& x) { return x.empty() ? std::size_t{0} : x.front().size(); };
    throw ConfigError(fmt::format("controller.input_gain_demand_N ({} rows of {}) and controller.input_gain ({} rows of {}) "
                                  "must have the same shape",
                                  m.input_gain_demand.size(), row_length(m.input_gain_demand), m.input_gain.size(),
                                  row_length(m.input_gain)));
  }
  InputGainTable t;
  if (m.input_gain.size() > 1) {
    const std::size_t speeds = m.schedule_speeds.empty() ? 0 : m.schedule_speeds.front().size();
    if (c.type != ControllerType::kScheduled || speeds != m.input_gain.size()) {
      throw ConfigError(fmt::format("controller.input_gain has {} rows: several rows need controller.type = \"scheduled\" "
                                    "and one row per speed of controller.schedule_speeds_m_per_s ({} speeds)",
                                    m.input_gain.size(), speeds));
    }
    t.schedule_points = m.schedule_speeds.front();
  }
  for (std::size_t row = 0; row < m.input_gain.size(); ++row) {
    InputGainTable::Row r{m.input_gain_demand[row], m.input_gain[row]};
    for (std::size_t i = 0; i < r.points.size(); ++i) {
      if (i > 0 && !(r.points[i] > r.points[i - 1])) {
        throw ConfigError(fmt::format("controller.input_gain_demand_N: the demands must increase along a row ({} then {})",
                                      r.points[i - 1], r.points[i]));
      }
      if (!(r.gains[i] > 0.0)) {
        throw ConfigError(fmt::format("controller.input_gain = {} at a demand of {} N: must be > 0", r.gains[i], r.points[i]));
      }
    }
    t.rows.push_back(std::move(r));
  }
  if (c.anti_windup == AntiWindup::kBackCalculation) {
    throw ConfigError("controller.anti_windup = \"back-calculation\" cannot take an input gain "
                      "(controller.input_gain): choose \"none\" or \"clamp\"");
  }
  return t;
}

TransferFunction make_controller(const ControllerConfig& c) {
  switch (c.type) {
    case ControllerType::kPid: return pid_controller(c.gain, c.pid);
    case ControllerType::kPidPd: return pid_pd_controller(c.gain, c.pid, c.pd);
    case ControllerType::kNotch: return notch_controller(c.gain, c.notch1);
    case ControllerType::kDoubleNotch: return double_notch_controller(c.gain, c.notch1, c.notch2);
    case ControllerType::kNone:
    case ControllerType::kStateSpace:
    case ControllerType::kScheduled: break;
  }
  throw ConfigError(fmt::format("controller.type = \"{}\": no controller to build", to_string(c.type)));
}


/// |T(0)| below which `prefilter = "auto"` is refused: √ε = 2⁻²⁶ ≈ 1.5·10⁻⁸. T(0) is already on the
/// plant's own scale — newtons of additional traction per newton of demand, 1 for perfect tracking
/// (0.264 for the report's design without prefilter) — so the threshold is on a dimensionless
/// number. Below √ε, F = 1/T(0) exceeds 6.7·10⁷: T(0) comes from polynomial coefficients
/// (ss2tf of the linearisation) whose cancellation error near a vanishing DC gain is of that order,
/// so neither the size nor the sign of 1/T(0) can be trusted, and the loop would be asked to
/// track 10⁸ times the demand.
constexpr double kMinAutoPrefilterDcGain = 1.4901161193847656e-08;

/// F = 1/T(0) of the linear loop for `prefilter = "auto"`, else the configured number. Refuses a
/// trim where the flap has no authority (∂F_L/∂α ≈ 0, models::flap_authority) and a DC gain too
/// small to invert (kMinAutoPrefilterDcGain).
double resolve_prefilter(const Config& config, const ScenarioSetup& s) {
  if (config.controller.prefilter) return *config.controller.prefilter;
  if (s.realization && s.realization->two_degrees_of_freedom()) {
    throw ConfigError("controller.prefilter = \"auto\": the state-space controller has a reference path "
                      "(controller.ss_br/ss_dr), which 1/T(0) of the error loop does not account for; give "
                      "controller.prefilter a number (1 for a design with integral action)");
  }
  const models::FlapAuthority authority = models::flap_authority(config.plant, config.plant.base.trim_angle_rad);
  if (!authority.has_authority()) {
    throw ConfigError(fmt::format(
        "controller.prefilter = \"auto\": the flap has no authority at the trim point: dF_L/dalpha = {:.3g} N/rad at "
        "aero.trim_angle_rad = {} rad (|dF_L/dalpha| <= {:.3g} N/rad, sqrt(eps) of q*A*2*pi = {:.4g} N/rad), so the "
        "plant's DC gain vanishes and 1/T(0) is meaningless; trim where the lift still changes with the angle "
        "(aero.trim_angle_rad), or give controller.prefilter a number",
        authority.downforce_slope_N_per_rad, config.plant.base.trim_angle_rad,
        models::kNoAuthorityRelativeSlope * authority.scale_N_per_rad, authority.scale_N_per_rad));
  }
  const TransferFunction plant =
      s.linearization.system.to_transfer_function(models::vehicle::kTractionDelta, models::vehicle::kTorqueCommand)
          .normalized();
  const double t0 = closed_loop_dc_gain(*s.controller, plant, s.feedback_gain);
  if (!std::isfinite(t0) || !(std::abs(t0) >= kMinAutoPrefilterDcGain)) {
    throw ConfigError(fmt::format("controller.prefilter = \"auto\": the linear loop's DC gain T(0) = {:.6g} is too "
                                  "small to invert (|T(0)| < {:.3g}, sqrt(eps): 1/T(0) would be rounding noise); give "
                                  "controller.prefilter a number (1 = unity feedback)",
                                  t0, kMinAutoPrefilterDcGain));
  }
  return 1.0 / t0;
}

/// The motor's torque limit must hold the trim, and an open-loop command must respect it (the
/// actuator's stated limit is never exceeded silently).
void check_torque_limit(const Config& config, const ScenarioSetup& s) {
  const double limit = config.actuator.torque_limit_N_m;
  if (!(limit > 0.0)) return;
  if (limit <= std::abs(s.trim.torque_N_m)) {
    throw ConfigError(fmt::format("actuator.torque_limit_N_m = {} N*m: the trim needs tau0 = {:.4f} N*m, so the limit "
                                  "must be larger",
                                  limit, s.trim.torque_N_m));
  }
  if (s.closed_loop) return;  // the loop saturates its command at the limit (with anti-windup)
  const double command = s.trim.torque_N_m + config.scenario.torque_step_N_m;
  if (std::abs(command) > limit) {
    throw ConfigError(fmt::format("scenario.torque_step_N_m = {} N*m: the open-loop command tau0 + step = {:.4f} N*m "
                                  "exceeds actuator.torque_limit_N_m = {} N*m; choose a step within [{:.4f}, {:.4f}] "
                                  "N*m or raise the limit",
                                  config.scenario.torque_step_N_m, command, limit, -limit - s.trim.torque_N_m,
                                  limit - s.trim.torque_N_m));
  }
}

}  // namespace

NumberMatrix rows_of(const Matrix& m) {
  NumberMatrix rows(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) rows[static_cast<std::size_t>(i)].push_back(m(i, j));
  }
  return rows;
}

Config with_schedule_held(const Config& config, double speed_m_per_s) {
  if (config.controller.type != ControllerType::kScheduled) return config;
  const ControllerRealization held = controller_at(make_schedule(config.controller), speed_m_per_s);
  Config out = config;
  StateSpaceControllerConfig& m = out.controller.state_space;
  out.controller.type = ControllerType::kStateSpace;
  out.controller.gain = 1.0;  // the realisation carries it
  m.a = rows_of(held.feedback.A);
  m.b = rows_of(held.feedback.B);
  m.c = rows_of(held.feedback.C);
  m.d = held.feedback.D(0, 0);
  m.br = held.reference_input.size() > 0 ? rows_of(held.reference_input) : NumberMatrix{};
  m.dr = held.reference_feedthrough;
  m.schedule_speeds.clear();
  if (const std::optional<InputGainTable> gain = make_input_gain(config.controller)) {
    const InputGainTable::Row row = gain->held_at(speed_m_per_s).rows.front();
    m.input_gain_demand = {row.points};
    m.input_gain = {row.gains};
  }
  return out;
}

ScenarioSetup make_setup(const Config& config) {
  if (config.controller.speed_feedforward_filter_s > 0.0 && config.controller.type == ControllerType::kScheduled) {
    return make_setup(with_schedule_held(config, config.plant.base.speed_m_per_s));
  }
  ScenarioSetup s;
  const models::VehiclePlantParameters& p = config.plant;
  s.layout = models::vehicle_layout(p);
  s.trim = models::vehicle_trim(p);
  s.linearization = linearize(models::vehicle_control_system(p), s.trim.x, s.trim.u);
  s.closed_loop = config.controller.type != ControllerType::kNone;
  s.feedback_gain = config.controller.feedback_gain;
  check_torque_limit(config, s);
  if (!s.closed_loop) {
    s.demand_N = [](double) { return 0.0; };
    return s;
  }
  s.input_gain = make_input_gain(config.controller);
  if (config.controller.type == ControllerType::kScheduled) {
    // The linear analysis sees the schedule at the nominal speed.
    s.schedule = make_schedule(config.controller);
    s.realization = controller_at(*s.schedule, p.base.speed_m_per_s);
    s.controller = s.realization->feedback.to_transfer_function();
  } else if (config.controller.type == ControllerType::kStateSpace) {
    s.realization = make_realization(config.controller);
    s.controller = s.realization->feedback.to_transfer_function();
  } else {
    s.controller = make_controller(config.controller);
  }
  if (s.controller->relative_degree() < 0) {
    throw ConfigError(fmt::format("controller.type = \"{}\": the controller is improper", to_string(config.controller.type)));
  }
  s.prefilter = resolve_prefilter(config, s);
  s.demand_N = loop_reference(config, config.scenario.demand_step_N);
  return s;
}

std::function<double(double)> demand_step(double demand_N) {
  return [demand_N](double t) { return t >= 0.0 ? demand_N : 0.0; };
}

std::function<double(double)> loop_reference(const Config& config, double demand_N) {
  return demand_step((1.0 + config.controller.demand_margin) * demand_N);
}

namespace {

/// The absolute-torque limits for a plant in deviation variables (offset τ₀) or absolute ones.
std::pair<double, double> torque_limits(double limit_N_m, double offset_N_m) {
  return {-limit_N_m - offset_N_m, limit_N_m - offset_N_m};
}

/// The plant prototype for one of the two plants: the nonlinear vehicle (with its hard stops) or
/// its linearisation about the trim point (deviation variables, the vehicle's signals).
std::unique_ptr<Plant> scenario_plant(const Config& config, const ScenarioSetup& setup, bool nonlinear) {
  models::VehiclePlant vehicle(config.plant, hard_stops(config.actuator));
  if (nonlinear) return vehicle.clone();
  Vector y_trim(models::vehicle::kNumOutputs);
  vehicle.g(setup.trim.x, setup.trim.u, y_trim);  // outputs do not depend on the stops
  return make_linearized_plant(setup.linearization.system, setup.trim.x, setup.trim.u, y_trim, vehicle.signal_map());
}

/// The exogenous inputs (speed, road) of one plant: absolute for the nonlinear plant, deviations
/// from the trim inputs for the linear one.
InputFunction scenario_exogenous(const Config& config, const ScenarioSetup& setup, bool nonlinear) {
  InputFunction absolute = models::vehicle_exogenous_inputs(config.plant);
  if (nonlinear) return absolute;
  return as_deviation(std::move(absolute), setup.trim.u, models::vehicle::kTorqueCommand);
}

/// Open loop: the torque step on top of τ₀ (nonlinear) or the step itself (linear).
OdeProblem open_loop_problem(const Config& config, const ScenarioSetup& setup, bool nonlinear) {
  const double step = config.scenario.torque_step_N_m;
  const double command = nonlinear ? setup.trim.torque_N_m + step : step;
  InputFunction input = constant_command(command, models::vehicle::kTorqueCommand,
                                         scenario_exogenous(config, setup, nonlinear));
  // Inputs that vary within output intervals rule out the exact (zero-order-hold) back end.
  return make_open_loop(scenario_plant(config, setup, nonlinear), std::move(input),
                        !models::has_time_varying_inputs(config.plant));
}

/// Closed loop: the controller regulates ΔF_f through the motor torque.
ClosedLoop closed_loop_problem(const Config& config, const ScenarioSetup& setup, bool nonlinear) {
  const int n = setup.layout.n_states;
  LoopSpec spec;
  spec.plant = scenario_plant(config, setup, nonlinear);
  spec.x_trim = nonlinear ? Vector(setup.trim.x) : Vector(Vector::Zero(n));
  spec.u_trim = nonlinear ? Vector(setup.trim.u) : Vector(Vector::Zero(models::vehicle::kNumInputs));
  spec.control_input = models::vehicle::kTorqueCommand;
  spec.measured_output = models::vehicle::kTractionDelta;
  spec.output_trim = 0.0;  // ΔF_f is zero at trim for both plants
  spec.input_gain = setup.input_gain;
  if (setup.schedule) {
    spec.schedule = setup.schedule;
    // The linear plant's speed input is the deviation from the trim speed.
    spec.schedule->offset = nonlinear ? 0.0 : setup.trim.u[models::vehicle::kSpeed];
  } else if (setup.realization) {
    spec.controller = setup.realization->feedback;
    spec.controller_reference_input = setup.realization->reference_input;
    spec.controller_reference_feedthrough = setup.realization->reference_feedthrough;
  } else {
    spec.controller = to_state_space(*setup.controller);
  }
  spec.prefilter = setup.prefilter;
  spec.feedback_gain = setup.feedback_gain;
  spec.reference = setup.demand_N;
  spec.sample_time_s = config.controller.sample_time_s;
  spec.discretization = config.controller.discretization;
  spec.prewarp_rad_per_s = config.controller.prewarp_rad_per_s;
  if (models::has_time_varying_inputs(config.plant)) spec.exogenous = scenario_exogenous(config, setup, nonlinear);
  if (config.controller.speed_feedforward_filter_s > 0.0) {
    spec.feedforward = models::speed_feedforward(config.plant, traction_limits(config.actuator),
                                                 config.controller.speed_feedforward_filter_s);
  }
  if (config.actuator.torque_limit_N_m > 0.0) {
    // The limit is on the absolute motor torque; the linear plant works in deviations from τ₀.
    spec.input_limits = torque_limits(config.actuator.torque_limit_N_m, nonlinear ? 0.0 : setup.trim.torque_N_m);
    spec.anti_windup = config.controller.anti_windup;
  }
  return make_closed_loop(spec);
}

}  // namespace

models::HardStopParameters hard_stops(const ActuatorConfig& actuator) {
  return {actuator.hard_stops, actuator.angle_min_rad, actuator.angle_max_rad, actuator.restitution};
}

models::TractionLimits traction_limits(const ActuatorConfig& actuator) {
  return {hard_stops(actuator), actuator.torque_limit_N_m};
}

void ScenarioProblem::evaluate_signals(double t, VectorConstRef x, VectorRef values) const {
  problem.system()->evaluate_signals(t, x, values);
}

std::vector<ScenarioProblem> build_scenario(const Config& config, const ScenarioSetup& setup, PlantSelection plants) {
  const std::vector<double> grid = output_grid(config.scenario.t_end_s, config.scenario.output_step_s);
  std::vector<ScenarioProblem> problems;
  for (const bool nonlinear : {true, false}) {
    if (nonlinear && plants == PlantSelection::kLinear) continue;
    if (!nonlinear && plants == PlantSelection::kNonlinear) continue;
    ScenarioProblem sp;
    sp.plant = nonlinear ? "nonlinear" : "linear";
    sp.output_times = grid;
    if (setup.closed_loop) {
      ClosedLoop loop = closed_loop_problem(config, setup, nonlinear);
      sp.problem = std::move(loop.problem);
      sp.x0 = loop.z0;
    } else {
      sp.problem = open_loop_problem(config, setup, nonlinear);
      sp.x0 = nonlinear ? Vector(setup.trim.x) : Vector(Vector::Zero(setup.layout.n_states));
    }
    sp.signals = sp.problem.system()->signals();
    problems.push_back(std::move(sp));
  }
  return problems;
}

const std::vector<double>& PlantRun::signal(const std::string& stem) const {
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (signals[i].stem == stem) return values[i];
  }
  throw std::invalid_argument(fmt::format("no signal '{}' in the {} run", stem, plant));
}

namespace {

/// The signals of `run` at its recorded samples.
void evaluate_run_signals(const ScenarioProblem& scenario, PlantRun& run) {
  const std::size_t n = run.integration.t.size();
  run.values.assign(scenario.signals.size(), std::vector<double>(n));
  Vector out(static_cast<Eigen::Index>(scenario.signals.size()));
  for (std::size_t k = 0; k < n; ++k) {
    scenario.evaluate_signals(run.integration.t[k], run.integration.x[k], out);
    for (std::size_t i = 0; i < scenario.signals.size(); ++i) run.values[i][k] = out[static_cast<Eigen::Index>(i)];
  }
}

/// "; before it failed: <first range warning>" for a failed run that had left its valid range.
std::string range_note(const ScenarioProblem& scenario, PlantRun& run, const std::vector<RangeRule>& ranges) {
  if (ranges.empty() || run.integration.t.empty()) return "";
  evaluate_run_signals(scenario, run);
  const std::vector<RangeWarning> warnings = check_ranges(ranges, run.signals, run.integration.t, run.values);
  return warnings.empty() ? "" : "; before it failed, " + warnings.front().message;
}

}  // namespace

PlantRun simulate(const ScenarioProblem& scenario, const Integrator& integrator, const IntegratorOptions& options,
                  const std::vector<RangeRule>& ranges) {
  PlantRun run;
  run.plant = scenario.plant;
  run.signals = scenario.signals;
  run.integration = integrator.integrate(scenario.problem, scenario.t0, scenario.x0, options);
  if (!run.integration.ok()) {
    IntegrationFailure failure = run.integration.failure;
    failure.message += range_note(scenario, run, ranges);
    const Vector& x = failure.x;
    if (x.size() == scenario.x0.size()) {
      // The states furthest outside their normal range: |x − x0| relative to max(|x0|, atol/rtol),
      // the solver's own scale below which a state counts as small.
      const auto n = static_cast<std::size_t>(x.size());
      std::vector<std::pair<double, std::size_t>> excess(n);
      for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<Eigen::Index>(i);
        const double atol = options.atol_per_state.size() == x.size() ? options.atol_per_state[k] : options.atol;
        const double scale = std::max(std::abs(scenario.x0[k]), atol / options.rtol);
        const double e = std::abs(x[k] - scenario.x0[k]) / scale;
        excess[i] = {std::isfinite(e) ? e : std::numeric_limits<double>::infinity(), i};
      }
      std::sort(excess.begin(), excess.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      std::string worst;
      for (std::size_t j = 0; j < std::min<std::size_t>(3, n); ++j) {
        const auto k = static_cast<Eigen::Index>(excess[j].second);
        worst += fmt::format("{}{} = {:.4g} (start {:.4g})", j == 0 ? "" : ", ", scenario.problem.state_names[excess[j].second],
                             x[k], scenario.x0[k]);
      }
      failure.message += "; states furthest from their normal range: " + worst;
    }
    throw IntegrationError(run.integration.solver.empty() ? integrator.name() : run.integration.solver,
                           std::move(failure));
  }
  evaluate_run_signals(scenario, run);
  return run;
}

Deviation deviation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("deviation: signals of different lengths");
  Deviation d;
  double sum_sq = 0.0;
  double peak = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double e = a[i] - b[i];
    d.max_abs = std::max(d.max_abs, std::abs(e));
    sum_sq += e * e;
    peak = std::max(peak, std::abs(b[i]));
  }
  d.rms = a.empty() ? 0.0 : std::sqrt(sum_sq / static_cast<double>(a.size()));
  d.max_abs_relative = peak > 0.0 ? d.max_abs / peak : 0.0;
  return d;
}

const PlantRun* ScenarioResult::run(const std::string& plant) const {
  for (const auto& r : runs) {
    if (r.plant == plant) return &r;
  }
  return nullptr;
}

namespace {

/// lsiminfo of each run's ΔF_f from the onset of the road or braking disturbance on.
void add_disturbance_metrics(const Config& config, const StepInfoOptions& metrics, ScenarioResult& result) {
  const double onset = models::disturbance_onset_s(config.plant);
  if (!std::isfinite(onset)) return;
  const auto first = static_cast<std::size_t>(
      std::lower_bound(result.t_s.begin(), result.t_s.end(), onset) - result.t_s.begin());
  if (first + 2 > result.t_s.size()) return;  // the disturbance starts at or after the last samples
  result.disturbance_onset_s = onset;
  const std::vector<double> t(result.t_s.begin() + static_cast<std::ptrdiff_t>(first), result.t_s.end());
  for (std::size_t i = 0; i < result.runs.size(); ++i) {
    const std::vector<double>& traction = result.runs[i].signal("traction");
    const std::vector<double> y(traction.begin() + static_cast<std::ptrdiff_t>(first), traction.end());
    const std::optional<double> y_final =
        i < result.final_value.size() ? std::optional<double>(result.final_value[i]) : std::nullopt;
    result.disturbance_lsiminfo.push_back(lsiminfo(t, y, y_final, y.front(), metrics.settling_time_threshold));
  }
}

}  // namespace

RangeViolationError::RangeViolationError(const std::string& plant, RangeWarning warning)
    : std::runtime_error(fmt::format("--strict: the {} run stopped at t = {:.6g} s: {}", plant, warning.first_time_s,
                                     warning.message)),
      warning_(std::move(warning)) {}

std::vector<RangeRule> scenario_ranges(const Config& config) {
  return models::physical_ranges(config.plant, hard_stops(config.actuator));
}

std::function<void(double, VectorConstRef)> strict_observer(const ScenarioProblem& scenario,
                                                            const std::vector<RangeRule>& ranges) {
  auto monitor = std::make_shared<RangeMonitor>(ranges, scenario.signals);
  auto values = std::make_shared<Vector>(static_cast<Eigen::Index>(scenario.signals.size()));
  return [&scenario, monitor, values](double t, VectorConstRef x) {
    scenario.evaluate_signals(t, x, *values);
    if (monitor->observe(t, *values)) throw RangeViolationError(scenario.plant, monitor->warnings().front());
  };
}

ScenarioResult run_scenario(const Config& config, PlantSelection plants, const StepInfoOptions& metrics) {
  validate(metrics);
  return run_scenario(config, make_setup(config), plants, metrics);
}

namespace {

/// y_final of a sampled loop: the equilibrium of its continuous twin (the same loop with
/// controller.sample_time_s = 0). ZOH and Tustin keep the controller's DC gain, H_d(1) = C(0), so
/// both loops have the same steady state; the twin's equilibrium is found by Newton (final_value)
/// from the sampled run's last plant and controller states (the held output dropped). Whether the
/// sampled loop reaches it is the discrete loop's eigenvalues' question (sampled_loop_matrix).
FinalValue sampled_final_value(const Config& config, const ScenarioSetup& setup, const ScenarioProblem& sampled,
                               double t_end, const PlantRun& run) {
  Config continuous = config;
  continuous.controller.sample_time_s = 0.0;
  const PlantSelection plant = sampled.plant == "linear" ? PlantSelection::kLinear : PlantSelection::kNonlinear;
  const ScenarioProblem twin = build_scenario(continuous, setup, plant).front();
  const Eigen::Index traction_slot = signal_index(twin.signals, "traction");
  Vector values(static_cast<Eigen::Index>(twin.signals.size()));
  const auto traction_at = [&twin, &values, t_end, traction_slot](VectorConstRef z) {
    twin.evaluate_signals(t_end, z, values);
    return values[traction_slot];
  };
  const Vector z_end = run.integration.x.back().head(twin.problem.n_states);
  return final_value(twin.problem, t_end, z_end, traction_at, run.signal("traction"));
}

}  // namespace

ScenarioResult run_scenario(const Config& config, ScenarioSetup setup, PlantSelection plants,
                            const StepInfoOptions& metrics) {
  validate(metrics);
  ScenarioResult result;
  result.setup = std::move(setup);
  const std::vector<ScenarioProblem> problems = build_scenario(config, result.setup, plants);
  const auto integrator = solvers::make_integrator(config.solver.name);
  const std::vector<RangeRule> ranges = scenario_ranges(config);
  result.t_s = problems.front().output_times;
  for (const ScenarioProblem& sp : problems) {
    IntegratorOptions options = integrator_options(config.solver, result.t_s, sp.problem.state_names);
    bound_run(options, config.solver, sp.problem, sp.t0, sp.x0);
    if (config.scenario.strict) options.output_observer = strict_observer(sp, ranges);
    result.runs.push_back(simulate(sp, *integrator, options, ranges));
  }
  const PlantRun* nl = result.run("nonlinear");
  const PlantRun* li = result.run("linear");
  if (nl && li) result.traction_deviation = deviation(nl->signal("traction"), li->signal("traction"));
  for (const PlantRun& r : result.runs) {
    result.summaries.push_back(models::summarize_run(r.integration.t, r.signals, r.values, ranges));
  }
  if (result.setup.closed_loop) {
    for (std::size_t i = 0; i < problems.size(); ++i) {
      const ScenarioProblem& sp = problems[i];
      const PlantRun& r = result.runs[i];
      // The steady state the response is heading for: the loop's equilibrium under the (by now
      // constant) demand. A lightly damped loop is still ringing at t_end, so its last sample is
      // a poor y_final; the equilibrium is exact and independent of t_end.
      const double t_end = result.t_s.back();
      const Eigen::Index traction_slot = signal_index(sp.signals, "traction");
      Vector values(static_cast<Eigen::Index>(sp.signals.size()));
      const auto traction_at = [&sp, &values, t_end, traction_slot](VectorConstRef z) {
        sp.evaluate_signals(t_end, z, values);
        return values[traction_slot];
      };
      const FinalValue y_final = sp.problem.sampled.period_s > 0.0
                                     ? sampled_final_value(config, result.setup, sp, t_end, r)
                                     : final_value(sp.problem, t_end, r.integration.x.back(), traction_at,
                                                   r.signal("traction"));
      result.final_value.push_back(y_final.value);
      result.final_value_source.push_back(y_final.from_equilibrium ? "equilibrium" : "last sample");
      // y_init = 0: the loop starts at trim, where the additional traction is zero.
      result.stepinfo.push_back(stepinfo(result.t_s, r.signal("traction"), y_final.value, 0.0, metrics));
    }
  }
  add_disturbance_metrics(config, metrics, result);
  return result;
}

}  // namespace aero::app
