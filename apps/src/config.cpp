#include "aero/app/config.hpp"

#include "aero/models/speed_feedforward.hpp"
#include "aero/models/vehicle_parameters.hpp"
#include "aero/solvers/registry.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <type_traits>
#include <variant>

namespace aero::app {
namespace {

using Descriptor = ParameterDescriptor<Config>;

// A generic accessor to a field of Config, for reading and writing.
#define AERO_FIELD(path) [](auto& c) -> auto& { return c.path; }

constexpr double kPi = std::numbers::pi;

std::vector<Descriptor> actuator_keys() {
  return {
      flag_parameter<Config>("actuator.hard_stops",
                             "flap hard stops at angle_min_rad/angle_max_rad, located as events", "seed: off",
                             AERO_FIELD(actuator.hard_stops)),
      number_parameter<Config>("actuator.angle_min_rad", "rad", interval(-kPi, true, kPi, true), "lower flap stop",
                               "report: 0, flap flat", AERO_FIELD(actuator.angle_min_rad)),
      number_parameter<Config>("actuator.angle_max_rad", "rad", interval(-kPi, true, kPi, true), "upper flap stop",
                               "report: pi/2, flap vertical", AERO_FIELD(actuator.angle_max_rad)),
      number_parameter<Config>("actuator.restitution", "-", interval(0.0, true, 1.0, true),
                               "coefficient of restitution at the stops; 0 = the flap stays on the stop",
                               "seed: 0, the flap stays on the stop", AERO_FIELD(actuator.restitution)),
      number_parameter<Config>("actuator.torque_limit_N_m", "N*m", non_negative(),
                               "motor torque limit |tau| <= this; 0 = unlimited",
                               "seed: an ideal torque source, unlimited", AERO_FIELD(actuator.torque_limit_N_m)),
  };
}

Descriptor prefilter_key() {
  Descriptor d;
  d.key = "controller.prefilter";
  d.kind = ParameterKind::kNumberOrAuto;
  d.unit = "-";
  d.doc = "reference prefilter F: \"auto\" = 1/T(0) of the linear loop (settles on the demand), or a number";
  d.source = "auto: the loop settles on the demand";
  d.get = [](const Config& c) {
    return c.controller.prefilter ? ParameterValue(*c.controller.prefilter) : ParameterValue(std::string("auto"));
  };
  d.set = [](Config& c, const ParameterValue& v) {
    if (const double* x = std::get_if<double>(&v)) {
      c.controller.prefilter = *x;
    } else {
      c.controller.prefilter.reset();
    }
  };
  return d;
}

std::vector<Descriptor> controller_keys() {
  const std::string pid_source = "chosen to reproduce the report's PID finding, zeros at 80 rad/s, zeta 0.5";
  const std::string pd_source = "chosen to reproduce the report's PID-PD finding, zero at -20 rad/s";
  const std::string ss_source = "none given: written by `activeaero design`";
  return {
      choice_parameter<Config>("controller.type", kControllerTypeNames,
                               "none = open loop (torque step); pid, pid-pd, notch, double-notch, state-space, scheduled",
                               "the report's final design, seed_model.md", AERO_FIELD(controller.type)),
      number_parameter<Config>("controller.gain", "N*m/N", any_finite(), "overall controller gain K",
                               "seed_model.md double-notch design: 0.400 s rise, 0.602 s settling",
                               AERO_FIELD(controller.gain)),
      prefilter_key(),
      number_parameter<Config>("controller.feedback_gain", "-", any_finite(), "feedback-path gain H",
                               "report: unity feedback", AERO_FIELD(controller.feedback_gain)),
      choice_parameter<Config>("controller.anti_windup", kAntiWindupNames,
                               "anti-windup while the torque limit is active: none, clamp (conditional integration), "
                               "back-calculation (Hanus conditioning)",
                               "the report: none", AERO_FIELD(controller.anti_windup)),
      number_parameter<Config>("controller.pid_kp", "-", any_finite(), "PID proportional weight k_p", pid_source,
                               AERO_FIELD(controller.pid.kp)),
      number_parameter<Config>("controller.pid_ki_per_s", "1/s", any_finite(), "PID integral weight k_i", pid_source,
                               AERO_FIELD(controller.pid.ki_per_s)),
      number_parameter<Config>("controller.pid_kd_s", "s", any_finite(), "PID derivative weight k_d", pid_source,
                               AERO_FIELD(controller.pid.kd_s)),
      number_parameter<Config>("controller.pid_filter_rad_per_s", "rad/s", positive(),
                               "PID derivative filter bandwidth N", pid_source,
                               AERO_FIELD(controller.pid.filter_rad_per_s)),
      number_parameter<Config>("controller.pd_kp", "-", any_finite(), "pid-pd second stage proportional weight",
                               pd_source, AERO_FIELD(controller.pd.kp)),
      number_parameter<Config>("controller.pd_kd_s", "s", any_finite(), "pid-pd second stage derivative weight",
                               pd_source, AERO_FIELD(controller.pd.kd_s)),
      number_parameter<Config>("controller.pd_filter_rad_per_s", "rad/s", positive(),
                               "pid-pd second stage derivative filter", pd_source,
                               AERO_FIELD(controller.pd.filter_rad_per_s)),
      number_parameter<Config>("controller.notch1_damping", "-", interval(-1.0, false, 1.0, true),
                               "notch (1st stage) zero damping zeta1", "seed_model.md: 0.06",
                               AERO_FIELD(controller.notch1.damping)),
      number_parameter<Config>("controller.notch1_frequency_rad_per_s", "rad/s", positive(),
                               "notch zero frequency omega1", "seed_model.md: 52",
                               AERO_FIELD(controller.notch1.frequency_rad_per_s)),
      number_parameter<Config>("controller.notch1_pole_rad_per_s", "rad/s", positive(), "notch double pole p1",
                               "seed_model.md: 52", AERO_FIELD(controller.notch1.pole_rad_per_s)),
      number_parameter<Config>("controller.notch2_damping", "-", interval(-1.0, false, 1.0, true),
                               "2nd notch zero damping zeta2", "seed_model.md: 0.05",
                               AERO_FIELD(controller.notch2.damping)),
      number_parameter<Config>("controller.notch2_frequency_rad_per_s", "rad/s", positive(),
                               "2nd notch zero frequency omega2", "seed_model.md: 14",
                               AERO_FIELD(controller.notch2.frequency_rad_per_s)),
      number_parameter<Config>("controller.notch2_pole_rad_per_s", "rad/s", positive(), "2nd notch double pole p2",
                               "seed_model.md: 6.4", AERO_FIELD(controller.notch2.pole_rad_per_s)),
      matrix_parameter<Config>("controller.ss_a", "1/s", "state-space controller A (n x n)", ss_source,
                               AERO_FIELD(controller.state_space.a)),
      matrix_parameter<Config>("controller.ss_b", "-", "state-space controller B (n x 1), input e [N]", ss_source,
                               AERO_FIELD(controller.state_space.b)),
      matrix_parameter<Config>("controller.ss_c", "-", "state-space controller C (1 x n), output v [N*m]", ss_source,
                               AERO_FIELD(controller.state_space.c)),
      number_parameter<Config>("controller.ss_d", "N*m/N", any_finite(), "state-space controller D", ss_source,
                               AERO_FIELD(controller.state_space.d)),
      matrix_parameter<Config>("controller.ss_br", "-",
                               "state-space controller B_r (n x 1; [] = none): the demand r [N] into the controller "
                               "(2-DOF)",
                               ss_source, AERO_FIELD(controller.state_space.br)),
      number_parameter<Config>("controller.ss_dr", "N*m/N", any_finite(),
                               "state-space controller D_r: the demand r straight to v (2-DOF)", ss_source,
                               AERO_FIELD(controller.state_space.dr)),
      matrix_parameter<Config>("controller.schedule_speeds_m_per_s", "m/s",
                               "scheduled: the design speeds, increasing (ss_a, ss_b, ss_br stack one block per speed, "
                               "ss_c one row per speed)",
                               ss_source, AERO_FIELD(controller.state_space.schedule_speeds)),
      number_parameter<Config>("controller.sample_time_s", "s", non_negative(),
                               "sample time T of the controller as discrete-time code (ZOH on its output); 0 = "
                               "continuous",
                               "the report's analogue design: continuous", AERO_FIELD(controller.sample_time_s)),
      choice_parameter<Config>("controller.discretization", kDiscretizationNames,
                               "c2d of a sampled controller: zoh (matrix exponential) or tustin (bilinear)",
                               "MATLAB's c2d default: zoh", AERO_FIELD(controller.discretization)),
      number_parameter<Config>("controller.prewarp_rad_per_s", "rad/s", non_negative(),
                               "tustin prewarp frequency (the discrete response equals the continuous one there); "
                               "0 = none",
                               "MATLAB's c2d default: no prewarp", AERO_FIELD(controller.prewarp_rad_per_s)),
      number_parameter<Config>("controller.speed_feedforward_filter_s", "s", non_negative(),
                               "speed feed-forward: the torque that keeps the downforce a demand needs as the speed "
                               "changes, following the measured speed through (1 + 2 tau s)/(1 + tau s)^2 of this tau; "
                               "0 = none",
                               "the report's loop has none: 0", AERO_FIELD(controller.speed_feedforward_filter_s)),
      number_parameter<Config>("controller.demand_margin", "-", interval(0.0, true, 0.1, true),
                               "the loop aims at (1 + margin) x the demand, a margin for the rule 'never less "
                               "traction than asked for' (steady-state error in [0, +10 %])",
                               "the report's loop aims at the demand: 0", AERO_FIELD(controller.demand_margin)),
      matrix_parameter<Config>("controller.input_gain_demand_N", "N",
                               "input-gain compensation: demands of the table, increasing along a row (one row, or one "
                               "per controller.schedule_speeds_m_per_s entry; [] = none)",
                               ss_source, AERO_FIELD(controller.state_space.input_gain_demand)),
      matrix_parameter<Config>("controller.input_gain", "-",
                               "input-gain compensation: k at each demand, the controller's output times k(r, v) (v: the "
                               "measured speed, between the rows)",
                               ss_source, AERO_FIELD(controller.state_space.input_gain)),
  };
}

std::vector<Descriptor> scenario_keys() {
  return {
      number_parameter<Config>("scenario.demand_step_N", "N", any_finite(),
                               "closed-loop additional-traction demand step at t = 0",
                               "issue default: 10 N, in the linear range", AERO_FIELD(scenario.demand_step_N)),
      number_parameter<Config>("scenario.torque_step_N_m", "N*m", any_finite(),
                               "open-loop torque step on top of the trim torque",
                               "unit step, as the report's plant step response", AERO_FIELD(scenario.torque_step_N_m)),
      number_parameter<Config>("scenario.t_end_s", "s", positive(), "simulated time",
                               "covers the 0.6 s settling of the report's design several times",
                               AERO_FIELD(scenario.t_end_s)),
      number_parameter<Config>("scenario.output_step_s", "s", positive(),
                               "output grid spacing (<= t_end_s, at most 1e7 samples)",
                               "resolves the 7.9 Hz flap mode with about 125 points per period",
                               AERO_FIELD(scenario.output_step_s)),
      flag_parameter<Config>("scenario.strict",
                             "stop a run at its first physical-range violation, with an error and no output "
                             "(same as simulate --strict)",
                             "default: report violations as warnings", AERO_FIELD(scenario.strict)),
  };
}

Descriptor solver_name_key() {
  Descriptor d;
  d.key = "solver.name";
  d.kind = ParameterKind::kChoice;
  d.doc = "integration back end (activeaero solvers lists them)";
  d.source = "project default: stiff BDF with the exact Jacobian";
  for (const auto& e : solvers::registered_integrators()) d.choices.push_back(e.name);
  d.get = [](const Config& c) { return ParameterValue(c.solver.name); };
  d.set = [](Config& c, const ParameterValue& v) { c.solver.name = std::get<std::string>(v); };
  return d;
}

Descriptor atol_per_state_key() {
  Descriptor d;
  d.key = "solver.atol_per_state";
  d.kind = ParameterKind::kNamedNumbers;
  d.unit = "state units";
  d.bounds = positive();
  d.doc = "absolute tolerance by state name, e.g. [solver.atol_per_state] alpha_rad = 1e-10; states not listed use "
          "solver.atol (names: the state_names of linearize --json)";
  d.source = "empty: solver.atol for every state";
  d.get = [](const Config& c) { return ParameterValue(c.solver.atol_per_state); };
  d.set = [](Config& c, const ParameterValue& v) { c.solver.atol_per_state = std::get<NamedNumbers>(v); };
  return d;
}

std::vector<Descriptor> solver_keys() {
  return {
      solver_name_key(),
      number_parameter<Config>("solver.rtol", "-", interval(0.0, false, 1.0, false), "relative tolerance",
                               "project default: tight, so the solver error is negligible in the step metrics",
                               AERO_FIELD(solver.rtol)),
      number_parameter<Config>("solver.atol", "state units", positive(),
                               "absolute tolerance of every state not in solver.atol_per_state",
                               "project default", AERO_FIELD(solver.atol)),
      atol_per_state_key(),
      integer_parameter<Config>("solver.max_steps", "-", positive(), "step budget per output interval",
                                "project default", AERO_FIELD(solver.max_steps)),
      integer_parameter<Config>("solver.max_total_steps", "-", non_negative(),
                                "step budget of a whole run (every output interval); 0 = derived from the problem: "
                                "max(1e5, 20*(output intervals + ceil(t_span*rho))), rho the spectral radius of the Jacobian at "
                                "the initial state, plus the steps of a fixed-step back end",
                                "project choice: 20x the steps an explicit method needs to resolve the fastest mode "
                                "once per output interval; a run that cannot make progress fails in seconds",
                                AERO_FIELD(solver.max_total_steps)),
      number_parameter<Config>("solver.min_step_relative", "-", interval(0.0, true, 1.0, false),
                               "step-size floor of adaptive back ends as a fraction of the run's span: h_min = "
                               "min_step_relative*(t_end - t0); 0 = no floor",
                               "project default: off (CVODE's hmin also clamps the first step and the restarts, "
                               "so a floor changes every trajectory; solver.max_total_steps bounds the run's time)",
                               AERO_FIELD(solver.min_step_relative)),
      number_parameter<Config>("solver.max_step_s", "s", non_negative(), "largest internal step; 0 = unlimited",
                               "project default: unlimited", AERO_FIELD(solver.max_step_s)),
      number_parameter<Config>("solver.fixed_step_s", "s", non_negative(),
                               "step of fixed-step back ends (odeint-rk4); 0 = one step per output interval",
                               "project default: one step per output interval", AERO_FIELD(solver.fixed_step_s)),
  };
}

#undef AERO_FIELD

}  // namespace

const std::vector<ParameterDescriptor<Config>>& config_descriptors() {
  static const std::vector<Descriptor> descriptors = [] {
    std::vector<Descriptor> all;
    for (const auto& d : models::vehicle_parameter_descriptors()) all.push_back(nested_parameter(d, &Config::plant));
    for (auto section : {actuator_keys(), controller_keys(), scenario_keys(), solver_keys()}) {
      all.insert(all.end(), section.begin(), section.end());
    }
    return all;
  }();
  return descriptors;
}

namespace {
const Descriptor* find_key(const std::string& key) {
  for (const auto& d : config_descriptors()) {
    if (d.key == key) return &d;
  }
  return nullptr;
}

std::string section_of(const std::string& key) { return key.substr(0, key.find('.')); }

std::string known_sections() {
  std::string out;
  std::string last;
  for (const auto& d : config_descriptors()) {
    const std::string section = section_of(d.key);
    if (section != last) {
      if (!out.empty()) out += ", ";
      out += section;
      last = section;
    }
  }
  return out;
}

std::string known_keys_in(const std::string& section) {
  std::string out;
  for (const auto& d : config_descriptors()) {
    if (d.key.rfind(section + ".", 0) == 0) {
      if (!out.empty()) out += ", ";
      out += d.key.substr(section.size() + 1);
    }
  }
  return out;
}

std::string describe_node(const toml::node& node) {
  if (node.is_string()) return fmt::format("\"{}\"", *node.value<std::string>());
  if (node.is_table()) return "a table";
  if (node.is_array()) return "an array";
  if (node.is_boolean()) return *node.value<bool>() ? "true" : "false";
  if (node.is_integer()) return fmt::format("{}", *node.value<int64_t>());
  if (node.is_floating_point()) return fmt::format("{}", *node.value<double>());
  return "a date/time";
}

std::string kind_name(ParameterKind kind) {
  switch (kind) {
    case ParameterKind::kNumber: return "a number";
    case ParameterKind::kInteger: return "an integer";
    case ParameterKind::kChoice: return "a string";
    case ParameterKind::kNumberOrAuto: return "a number or \"auto\"";
    case ParameterKind::kBool: return "true or false";
    case ParameterKind::kNamedNumbers: return "a table of state_name = number";
    case ParameterKind::kMatrix: return "an array of rows of numbers, [[a, b], [c, d]]";
  }
  return "?";
}

/// The value as the user wrote it, for messages: numbers shortest, strings quoted.
std::string value_text(const ParameterValue& v) {
  if (const double* x = std::get_if<double>(&v)) return fmt::format("{}", *x);
  return toml_text(v);
}

/// Throws the descriptor's complaint about `value`, if any, naming the key and the value.
void check(const Descriptor& d, const ParameterValue& value, const std::string& where) {
  if (const auto why = check_value(d, value)) {
    throw ConfigError(fmt::format("{}{} = {}: {}", where, d.key, value_text(value), *why));
  }
}

/// One entry of a name = number table: a finite number inside the bounds.
double read_named_number(const Descriptor& d, const std::string& name, const toml::node& node,
                         const std::string& where) {
  const std::string key = d.key + "." + name;
  if (!node.is_number()) {
    throw ConfigError(fmt::format("{}{} = {}: expected a number", where, key, describe_node(node)));
  }
  const double x = *node.value<double>();
  if (const auto why = check_value(ParameterKind::kNumber, d.bounds, d.unit, {}, x)) {
    throw ConfigError(fmt::format("{}{} = {}: {}", where, key, x, *why));
  }
  return x;
}

/// Where a node was written, as a message prefix ("FILE:LINE: " or "--set ").
using WhereOf = std::function<std::string(const toml::node&)>;

/// The entries of a TOML table in the order they were written (toml++ iterates sorted by key).
NamedNumbers read_named_numbers(const Descriptor& d, const toml::table& table, const WhereOf& where_of) {
  std::vector<std::pair<const toml::node*, std::string>> entries;
  for (const auto& [name, node] : table) entries.emplace_back(&node, std::string(name.str()));
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const auto& pa = a.first->source().begin;
    const auto& pb = b.first->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  NamedNumbers out;
  for (const auto& [node, name] : entries) out.emplace_back(name, read_named_number(d, name, *node, where_of(*node)));
  return out;
}

/// An array of arrays of numbers, row by row (the shape is check_value's); a flat array of numbers
/// is one row.
template <class TypeError>
NumberMatrix read_matrix(const toml::array& rows, const TypeError& type_error) {
  NumberMatrix out;
  if (!rows.empty() && std::all_of(rows.begin(), rows.end(), [](const toml::node& x) { return x.is_number(); })) {
    std::vector<double> row;
    for (const toml::node& x : rows) row.push_back(*x.value<double>());
    return {row};
  }
  for (const toml::node& row : rows) {
    if (!row.is_array()) throw type_error();
    std::vector<double> numbers;
    for (const toml::node& x : *row.as_array()) {
      if (!x.is_number()) throw type_error();
      numbers.push_back(*x.value<double>());
    }
    out.push_back(std::move(numbers));
  }
  return out;
}

/// Converts one TOML value for key `d` to its ParameterValue (types only); `where` prefixes messages.
ParameterValue convert(const Descriptor& d, const toml::node& node, const WhereOf& where_of) {
  const std::string where = where_of(node);
  const auto type_error = [&] {
    return ConfigError(fmt::format("{}{} = {}: expected {}", where, d.key, describe_node(node), kind_name(d.kind)));
  };
  switch (d.kind) {
    case ParameterKind::kNumber:
      if (node.is_number()) return *node.value<double>();
      if (node.is_array() && d.key == "solver.atol") {
        throw ConfigError(fmt::format("{}solver.atol = an array: solver.atol is one number; give per-state "
                                      "tolerances by state name in a [solver.atol_per_state] table, e.g. "
                                      "alpha_rad = 1e-10",
                                      where));
      }
      throw type_error();
    case ParameterKind::kInteger:
      if (node.is_integer()) return static_cast<long>(*node.value<int64_t>());
      throw type_error();
    case ParameterKind::kBool:
      if (node.is_boolean()) return *node.value<bool>();
      throw type_error();
    case ParameterKind::kChoice:
      if (node.is_string()) return *node.value<std::string>();
      throw type_error();
    case ParameterKind::kNumberOrAuto:
      if (node.is_string() && *node.value<std::string>() == "auto") return std::string("auto");
      if (node.is_number()) return *node.value<double>();
      throw type_error();
    case ParameterKind::kNamedNumbers:
      if (node.is_table()) return read_named_numbers(d, *node.as_table(), where_of);
      throw type_error();
    case ParameterKind::kMatrix:
      if (node.is_array()) return read_matrix(*node.as_array(), type_error);
      throw type_error();
  }
  throw type_error();
}

/// Converts, checks and stores one value.
void assign(Config& config, const Descriptor& d, const toml::node& node, const WhereOf& where_of) {
  const ParameterValue value = convert(d, node, where_of);
  check(d, value, where_of(node));
  d.set(config, value);
}

std::string line_of(const toml::node& node, const std::string& file) {
  const auto& src = node.source();
  if (src.begin.line > 0) return fmt::format("{}:{}: ", file, src.begin.line);
  return file + ": ";
}

void apply_table(Config& config, const toml::table& root, const std::string& file) {
  for (const auto& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    if (!section_node.is_table()) {
      throw ConfigError(fmt::format("{}'{}' is not a section: keys must be written as [section] key = value "
                                    "(known sections: {})",
                                    line_of(section_node, file), section, known_sections()));
    }
    const std::string keys = known_keys_in(section);
    if (keys.empty()) {
      throw ConfigError(fmt::format("{}unknown section [{}] (known sections: {})", line_of(section_node, file), section,
                                    known_sections()));
    }
    for (const auto& [name_key, node] : *section_node.as_table()) {
      const std::string key = section + "." + std::string(name_key.str());
      const Descriptor* d = find_key(key);
      if (d == nullptr) {
        throw ConfigError(fmt::format("{}unknown key '{}' (known keys in [{}]: {})", line_of(node, file), key, section,
                                      keys));
      }
      assign(config, *d, node, [&file](const toml::node& n) { return line_of(n, file); });
    }
  }
}

/// `KEY.NAME` of a name = number table (e.g. solver.atol_per_state.alpha_rad): its descriptor.
const Descriptor* find_table_entry_key(const std::string& key) {
  for (const auto& d : config_descriptors()) {
    if (d.kind == ParameterKind::kNamedNumbers && key.size() > d.key.size() + 1 && key.rfind(d.key + ".", 0) == 0) {
      return &d;
    }
  }
  return nullptr;
}

/// --set KEY.NAME=x: adds or replaces one entry of a name = number table.
void assign_table_entry(Config& config, const Descriptor& d, const std::string& name, const toml::node& node,
                        const std::string& where = "--set ") {
  const double x = read_named_number(d, name, node, where);
  auto table = std::get<NamedNumbers>(d.get(config));
  const auto it = std::find_if(table.begin(), table.end(), [&](const auto& e) { return e.first == name; });
  if (it != table.end()) {
    it->second = x;
  } else {
    table.emplace_back(name, x);
  }
  d.set(config, table);
}

void apply_assignment(Config& config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(fmt::format("--set '{}': expected section.key=value", assignment));
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  // The value is read as a TOML value; text that is not valid TOML is taken as a bare string.
  toml::table parsed;
  try {
    parsed = toml::parse("value = " + text);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"value", text}};
  }
  const toml::node& node = *parsed.get("value");
  if (const Descriptor* d = find_key(key)) return assign(config, *d, node, [](const toml::node&) { return "--set "; });
  if (const Descriptor* d = find_table_entry_key(key)) {
    return assign_table_entry(config, *d, key.substr(d->key.size() + 1), node);
  }
  const std::string section = section_of(key);
  const std::string keys = known_keys_in(section);
  if (keys.empty()) {
    throw ConfigError(fmt::format("--set: unknown key '{}' (known sections: {})", key, known_sections()));
  }
  throw ConfigError(fmt::format("--set: unknown key '{}' (known keys in [{}]: {})", key, section, keys));
}

/// A sampled controller: a prewarp only with tustin, below the Nyquist frequency, and no
/// anti-windup mode (they switch continuous controller dynamics a sampled controller lacks).
void validate_sampling(const ControllerConfig& c) {
  const double t = c.sample_time_s;
  if (c.prewarp_rad_per_s > 0.0 && c.discretization != Discretization::kTustin) {
    throw ConfigError(fmt::format("controller.prewarp_rad_per_s = {}: prewarping applies to controller.discretization "
                                  "= \"tustin\" only, not \"{}\"",
                                  c.prewarp_rad_per_s, to_string(c.discretization)));
  }
  if (t == 0.0) return;
  if (c.prewarp_rad_per_s * t >= std::numbers::pi) {
    throw ConfigError(fmt::format("controller.prewarp_rad_per_s = {} rad/s must lie below the Nyquist frequency "
                                  "pi/controller.sample_time_s = {:.6g} rad/s",
                                  c.prewarp_rad_per_s, std::numbers::pi / t));
  }
  if (c.anti_windup != AntiWindup::kNone) {
    throw ConfigError(fmt::format("controller.anti_windup = \"{}\" is not supported with a sampled controller "
                                  "(controller.sample_time_s = {} s): use \"none\" or sample_time_s = 0",
                                  to_string(c.anti_windup), t));
  }
  if (c.type == ControllerType::kNone) {
    throw ConfigError(fmt::format("controller.sample_time_s = {} s needs a controller: controller.type = \"none\" "
                                  "is the open loop",
                                  t));
  }
}

/// The speed feed-forward: 0 (none) or a filter time it can differentiate (models/speed_feedforward.hpp
/// takes α_r''' by differences on a step of τ/20), and a loop to add it to.
void validate_feedforward(const ControllerConfig& c) {
  const double tau = c.speed_feedforward_filter_s;
  if (tau == 0.0) return;
  if (tau < models::kMinSpeedFeedforwardFilter_s) {
    throw ConfigError(fmt::format("controller.speed_feedforward_filter_s = {} s: use 0 (none) or at least {} s (the "
                                  "feed-forward differentiates the filtered speed three times on a step of a 20th of it)",
                                  tau, models::kMinSpeedFeedforwardFilter_s));
  }
  if (c.type == ControllerType::kNone) {
    throw ConfigError(fmt::format("controller.speed_feedforward_filter_s = {} s needs a controller: controller.type = "
                                  "\"none\" is the open loop",
                                  tau));
  }
}

void validate_consistency(const Config& c) {
  if (c.actuator.angle_min_rad >= c.actuator.angle_max_rad) {
    throw ConfigError(fmt::format("actuator.angle_min_rad = {} must be below actuator.angle_max_rad = {}",
                                  c.actuator.angle_min_rad, c.actuator.angle_max_rad));
  }
  if (c.actuator.hard_stops &&
      !(c.plant.base.trim_angle_rad > c.actuator.angle_min_rad && c.plant.base.trim_angle_rad < c.actuator.angle_max_rad)) {
    throw ConfigError(fmt::format("aero.trim_angle_rad = {} lies outside the flap stops [{}, {}]",
                                  c.plant.base.trim_angle_rad, c.actuator.angle_min_rad, c.actuator.angle_max_rad));
  }
  try {
    models::validate(c.plant);  // the cross-field checks (every key was checked as it was read)
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
  if (c.controller.anti_windup != AntiWindup::kNone && c.actuator.torque_limit_N_m == 0.0) {
    throw ConfigError(fmt::format("controller.anti_windup = \"{}\" needs a torque limit: set actuator.torque_limit_N_m > 0",
                                  to_string(c.controller.anti_windup)));
  }
  validate_sampling(c.controller);
  validate_feedforward(c.controller);
  if (c.scenario.output_step_s > c.scenario.t_end_s) {
    throw ConfigError(fmt::format("scenario.output_step_s = {} s is longer than scenario.t_end_s = {} s",
                                  c.scenario.output_step_s, c.scenario.t_end_s));
  }
  const double samples = c.scenario.t_end_s / c.scenario.output_step_s;
  if (samples > 1e7) {
    throw ConfigError(fmt::format("scenario.t_end_s / scenario.output_step_s = {:.3g} output samples; at most 1e7 "
                                  "are allowed (increase scenario.output_step_s)",
                                  samples));
  }
}

}  // namespace

namespace {
toml::table parse_config_file(const std::string& file) {
  try {
    return toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    if (src.begin.line == 0) {
      throw ConfigError(fmt::format("cannot read config file '{}': {}", file, e.description()));
    }
    throw ConfigError(
        fmt::format("{}:{}:{}: TOML syntax error: {}", file, src.begin.line, src.begin.column, e.description()));
  }
}
}  // namespace

Config load_config(const std::vector<std::string>& files, const std::vector<std::string>& assignments) {
  Config config;
  for (const std::string& file : files) apply_table(config, parse_config_file(file), file);
  for (const auto& assignment : assignments) apply_assignment(config, assignment);
  validate_consistency(config);
  return config;
}

Config load_config(const std::optional<std::string>& file, const std::vector<std::string>& assignments) {
  return load_config(file ? std::vector<std::string>{*file} : std::vector<std::string>{}, assignments);
}

void apply_toml(Config& config, const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, src.begin.line, src.begin.column,
                                  e.description()));
  }
  apply_table(config, root, source);
}

namespace {

/// `value` as the kind `d` stores, or a ConfigError "KEY = VALUE: expected ..." (TOML's rules: a
/// number key also takes an integer).
ParameterValue coerce(const Descriptor& d, const ParameterValue& value) {
  const long* integer = std::get_if<long>(&value);
  const bool number = integer != nullptr || std::holds_alternative<double>(value);
  const auto as_double = [&]() -> ParameterValue {
    return integer ? static_cast<double>(*integer) : std::get<double>(value);
  };
  switch (d.kind) {
    case ParameterKind::kNumber:
      if (number) return as_double();
      break;
    case ParameterKind::kNumberOrAuto:
      if (number) return as_double();
      if (const auto* text = std::get_if<std::string>(&value); text && *text == "auto") return value;
      break;
    case ParameterKind::kInteger:
      if (integer) return value;
      break;
    case ParameterKind::kBool:
      if (std::holds_alternative<bool>(value)) return value;
      break;
    case ParameterKind::kChoice:
      if (std::holds_alternative<std::string>(value)) return value;
      break;
    case ParameterKind::kNamedNumbers:
      if (std::holds_alternative<NamedNumbers>(value)) return value;
      break;
    case ParameterKind::kMatrix:
      if (std::holds_alternative<NumberMatrix>(value)) return value;
      break;
  }
  throw ConfigError(fmt::format("{} = {}: expected {}", d.key, value_text(value), kind_name(d.kind)));
}

}  // namespace

void set_value(Config& config, const std::string& key, const ParameterValue& value) {
  if (const Descriptor* d = find_key(key)) {
    const ParameterValue v = coerce(*d, value);
    check(*d, v, "");
    return d->set(config, v);
  }
  if (const Descriptor* d = find_table_entry_key(key)) {
    const std::string name = key.substr(d->key.size() + 1);
    const long* integer = std::get_if<long>(&value);
    const double* x = std::get_if<double>(&value);
    if (integer == nullptr && x == nullptr) {
      throw ConfigError(fmt::format("{} = {}: expected a number", key, value_text(value)));
    }
    return assign_table_entry(config, *d, name, toml::value<double>(integer ? static_cast<double>(*integer) : *x), "");
  }
  const std::string section = section_of(key);
  const std::string keys = known_keys_in(section);
  if (keys.empty()) throw ConfigError(fmt::format("unknown key '{}' (known sections: {})", key, known_sections()));
  throw ConfigError(fmt::format("unknown key '{}' (known keys in [{}]: {})", key, section, keys));
}

ParameterValue get_value(const Config& config, const std::string& key) {
  if (const Descriptor* d = find_key(key)) return d->get(config);
  throw ConfigError(fmt::format("unknown key '{}' (known sections: {})", key, known_sections()));
}

void validate_config(const Config& config) { validate_consistency(config); }

Vector resolve_atol_per_state(const SolverConfig& solver, const std::vector<std::string>& state_names) {
  Vector atol = Vector::Constant(static_cast<Eigen::Index>(state_names.size()), solver.atol);
  for (const auto& [name, value] : solver.atol_per_state) {
    const auto it = std::find(state_names.begin(), state_names.end(), name);
    if (it == state_names.end()) {
      throw ConfigError(fmt::format("solver.atol_per_state.{} = {}: '{}' is not a state of this problem (its states: "
                                    "{})",
                                    name, value, name, fmt::join(state_names, ", ")));
    }
    atol[it - state_names.begin()] = value;
  }
  return atol;
}

std::string to_toml(const Config& config) {
  std::string out = "# ActiveAero effective configuration (SI units)\n";
  std::string section;
  for (const auto& d : config_descriptors()) {
    const auto dot = d.key.find('.');
    const std::string this_section = d.key.substr(0, dot);
    if (this_section != section) {
      out += fmt::format("\n[{}]\n", this_section);
      section = this_section;
    }
    const std::string unit = d.unit.empty() ? "" : fmt::format("[{}] ", d.unit);
    out += fmt::format("{} = {}  # {}{} ({})\n", d.key.substr(dot + 1), toml_text(d.get(config)), unit, d.doc,
                       d.source);
  }
  return out;
}

std::vector<KeyInfo> config_keys() {
  std::vector<KeyInfo> keys;
  for (const auto& d : config_descriptors()) keys.push_back({d.key, d.unit, fmt::format("{} ({})", d.doc, d.source)});
  return keys;
}

nlohmann::json to_json(const Config& config) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& d : config_descriptors()) {
    const auto dot = d.key.find('.');
    auto& slot = j[d.key.substr(0, dot)][d.key.substr(dot + 1)];
    std::visit(
        [&slot](const auto& x) {
          if constexpr (std::is_same_v<std::decay_t<decltype(x)>, NamedNumbers>) {
            slot = nlohmann::json::object();
            for (const auto& [name, value] : x) slot[name] = value;
          } else {
            slot = x;
          }
        },
        d.get(config));
  }
  return j;
}

}  // namespace aero::app
