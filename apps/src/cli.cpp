#include "aero/app/cli.hpp"

#include "aero/app/analyze.hpp"
#include "aero/app/design.hpp"
#include "aero/app/spec_study.hpp"
#include "aero/app/lti_analysis.hpp"
#include "aero/app/config.hpp"
#include "aero/app/config_options.hpp"
#include "aero/app/interrupt.hpp"
#include "aero/app/json_number.hpp"
#include "aero/app/linearization_study.hpp"
#include "aero/app/lti_input.hpp"
#include "aero/app/scenario.hpp"
#include "aero/app/study.hpp"
#include "aero/core/step_metrics.hpp"
#include "aero/app/output_files.hpp"
#include "aero/app/parameter_docs.hpp"
#include "aero/app/reports.hpp"
#include "aero/core/integrator.hpp"
#include "aero/solvers/registry.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef AERO_VERSION
#define AERO_VERSION "unknown"
#endif

namespace aero::app {
namespace {

constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

/// Rewrites the generated tables of each file in place (whole or not at all); names the files changed.
int update_docs(const std::vector<std::string>& files) {
  for (const std::string& file : files) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(fmt::format("cannot read '{}'", file));
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string updated = update_generated_tables(text);
    if (updated == text) continue;
    const std::string temporary = file + ".update-docs.tmp";
    {
      std::ofstream out(temporary, std::ios::binary);
      out << updated;
      if (!out) throw std::runtime_error(fmt::format("cannot write '{}'", temporary));
    }
    std::filesystem::rename(temporary, file);
    std::cout << "updated " << file << '\n';
  }
  return 0;
}

void print_json(const nlohmann::json& j) { std::cout << j.dump(2) << '\n'; }

/// Parses "0.1,0.9" (comma or space separated) into rise-time limits.
StepInfoOptions metric_options(const std::string& rise_limits, double settling_threshold) {
  StepInfoOptions options;
  std::string text = rise_limits;
  std::replace(text.begin(), text.end(), ',', ' ');
  std::istringstream in(text);
  double low = 0.0, high = 0.0;
  std::string rest;
  if (!(in >> low >> high) || (in >> rest)) {
    throw std::invalid_argument(fmt::format("--rise-limits '{}': expected two numbers, e.g. 0.1,0.9", rise_limits));
  }
  options.rise_time_low = low;
  options.rise_time_high = high;
  options.settling_time_threshold = settling_threshold;
  try {
    validate(options);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("--rise-limits {} / --settling-threshold {}: {}", rise_limits,
                                            settling_threshold, e.what()));
  }
  return options;
}

int run_simulate(const Config& config, const std::string& plant_name, const std::string& out_dir, bool json,
                 const StepInfoOptions& metrics) {
  const PlantSelection plants = parse_plant_selection(plant_name);
  const ScenarioResult result = run_scenario(config, plants, metrics);
  stop_if_interrupted("writing the outputs");
  const nlohmann::json summary = simulation_json(config, result);

  OutputFileSet files(out_dir);
  files.write("timeseries.csv", timeseries_csv(result));
  std::vector<std::pair<std::string, std::string>> traction;
  std::vector<std::pair<std::string, std::string>> alpha;
  if (result.setup.closed_loop) traction.emplace_back("demand_N", "demand");
  for (const PlantRun& run : result.runs) {
    const std::string label = run.plant == "nonlinear" ? "nonlinear plant" : "linearised plant";
    traction.emplace_back(column_name({"traction", "N"}, run.plant), label);
    alpha.emplace_back(column_name({"alpha", "rad"}, run.plant), label);
  }
  const std::string title =
      result.setup.closed_loop
          ? fmt::format("{} controller, demand step {:g} N", to_string(config.controller.type), config.scenario.demand_step_N)
          : fmt::format("Open-loop torque step {:+g} N*m", config.scenario.torque_step_N_m);
  const std::string plot_problem =
      plot_response(files.staged_path("timeseries.csv"), files.reserve("response.png"), traction, alpha, title);
  files.write("summary.json", summary.dump(2) + "\n");
  // Last poll: a signal after it lets the renames finish, so the set is complete either way
  // (the handler only sets a flag; no rename is cut short).
  stop_if_interrupted("writing the outputs");
  files.commit();

  if (json) {
    print_json(summary);
    std::cerr << warnings_text(result);  // the text report has them; with --json, stderr does
  } else {
    std::cout << simulation_text(config, result);
    std::cout << fmt::format("Wrote {0}/timeseries.csv, {0}/summary.json", files.directory().string());
    std::cout << (plot_problem.empty() ? fmt::format(", {}/response.png\n", files.directory().string())
                                       : fmt::format(" (no response.png: {})\n", plot_problem));
  }
  return 0;
}

/// What the lti subcommands share: a model (--num/--den, in z with --ts) or logged data (--csv).
struct LtiInput {
  std::string num, den, csv, column;
  std::optional<double> y_final, y_init, ts_s;

  /// Checks the combination of options; names the offending option and value.
  void check(const std::string& command) const {
    if (ts_s && !(std::isfinite(*ts_s) && *ts_s > 0.0)) {
      throw std::invalid_argument(fmt::format("--ts {}: the sample time must be a finite number > 0 [s]", *ts_s));
    }
    if (!csv.empty()) {
      if (!num.empty() || !den.empty()) throw std::invalid_argument("give either --num/--den or --csv, not both");
      if (ts_s) {
        throw std::invalid_argument(fmt::format("--ts {} applies to a model given by --num/--den, not to --csv data "
                                                "(whose times are in its first column)",
                                                *ts_s));
      }
    } else {
      if (num.empty() || den.empty()) {
        throw std::invalid_argument(fmt::format("lti {} needs --num and --den, or --csv FILE", command));
      }
      if (y_final || y_init) throw std::invalid_argument("--yfinal/--yinit apply to --csv data only");
    }
  }
  [[nodiscard]] TransferFunction model() const {
    return {parse_coefficients("--num", num), parse_coefficients("--den", den)};
  }
};

int run_lti_stepinfo(const LtiInput& in, const StepInfoOptions& options, bool json) {
  in.check("stepinfo");
  StepInfo info{};
  if (!in.csv.empty()) {
    const auto [t, y] = read_csv_columns(in.csv, in.column);
    info = stepinfo(t, y, in.y_final, in.y_init, options);
  } else if (in.ts_s) {
    info = stepinfo_discrete(in.model(), *in.ts_s, options);
  } else {
    info = stepinfo(in.model(), options);
  }
  if (json) {
    print_json(stepinfo_json(info));
  } else {
    std::cout << format_stepinfo(info, !in.csv.empty());
  }
  return 0;
}

int run_lti_lsiminfo(const LtiInput& in, double settling_threshold, bool json) {
  in.check("lsiminfo");
  LsimInfo info{};
  if (!in.csv.empty()) {
    const auto [t, y] = read_csv_columns(in.csv, in.column);
    info = lsiminfo(t, y, in.y_final, in.y_init, settling_threshold);
  } else {
    info = lsiminfo_impulse(in.model(), in.ts_s.value_or(0.0), settling_threshold);
  }
  if (json) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, value] : lsiminfo_fields(info)) j[name] = json_number(value);
    print_json(j);
  } else {
    std::cout << format_lsiminfo(info);
  }
  return 0;
}

int list_solvers() {
  fmt::print("{:<22} {:<6} {:<9} {:<9} {:<7}  {}\n", "name", "stiff", "adaptive", "jacobian", "events", "description");
  const auto yes_no = [](bool b) { return b ? "yes" : "no"; };
  for (const auto& entry : solvers::registered_integrators()) {
    const IntegratorCapabilities& c = entry.capabilities;
    fmt::print("{:<22} {:<6} {:<9} {:<9} {:<7}  {}\n", entry.name, yes_no(c.stiff), yes_no(c.adaptive),
               yes_no(c.uses_jacobian), yes_no(c.events), entry.make()->description());
  }
  return 0;
}

}  // namespace

namespace {

/// Every option and subcommand of the driver, filled by CLI11.
struct Cli {
  ConfigOptions common;
  bool json = false;
  bool markdown = false;
  std::vector<std::string> doc_files;
  std::string out_dir = "out";
  std::string plant = "both";
  std::string rise_limits = "0.1,0.9";
  double settling_threshold = 0.02;
  std::string solver_choice;
  bool strict = false;
  std::string tolerances_text = "1e-3,1e-4,1e-5,1e-6,1e-7,1e-8,1e-9,1e-10";
  int repeats = 3;
  std::string study_dir = "out/study";
  LtiInput lti_input;
  LtiAnalysisCommands lti_analysis;  // lti margin, bode, nyquist, rlocus
  AnalyzeCommand analyze;
  DesignCommand design;
  SpecStudyCommand spec_study;
  LinearizationCommand linearization;
  std::vector<std::string> merge_dirs;
  std::string merge_out;
  CLI::App* study_linearization_cmd = nullptr;
  CLI::App* study_merge_cmd = nullptr;
  CLI::App* show_cmd = nullptr;
  CLI::App* update_docs_cmd = nullptr;
  CLI::App* trim_cmd = nullptr;
  CLI::App* lin_cmd = nullptr;
  CLI::App* sim_cmd = nullptr;
  CLI::App* solvers_cmd = nullptr;
  CLI::App* study_solvers_cmd = nullptr;
  CLI::App* stepinfo_cmd = nullptr;
  CLI::App* lsiminfo_cmd = nullptr;
};

void add_config_commands(CLI::App& app, Cli& c) {
  auto* config_cmd = app.add_subcommand("config", "inspect the configuration");
  config_cmd->require_subcommand(1);
  c.show_cmd = config_cmd->add_subcommand("show", "print the full effective configuration as TOML");
  c.common.add_to(c.show_cmd);
  c.show_cmd->add_flag("--markdown", c.markdown,
                       "print the README's table of every key instead: defaults, units, bounds, choices, sources (ignores -c and --set)");
  c.update_docs_cmd = config_cmd->add_subcommand(
      "update-docs", "rewrite the generated parameter tables of Markdown files from the descriptors (make docs)");
  c.update_docs_cmd->add_option("files", c.doc_files, "Markdown files, e.g. README.md docs/high_fidelity.md")->required();
}

void add_model_commands(CLI::App& app, Cli& c) {
  c.trim_cmd = app.add_subcommand(
      "trim", "operating point: angle, torque, downforce, drag, normal force, traction, traction capacity");
  c.common.add_to(c.trim_cmd);
  c.trim_cmd->add_flag("--json", c.json, "print JSON instead of text");

  c.lin_cmd = app.add_subcommand("linearize", "A, B, C, D, transfer function, poles, zeros, modes");
  c.common.add_to(c.lin_cmd);
  c.lin_cmd->add_flag("--json", c.json, "print JSON instead of text");

  c.sim_cmd = app.add_subcommand(
      "simulate", "closed-loop demand step (or open-loop torque step) on the nonlinear plant and its linearisation");
  c.common.add_to(c.sim_cmd);
  c.sim_cmd->add_option("-o,--output", c.out_dir, "output directory for timeseries.csv, summary.json, response.png")
      ->capture_default_str();
  c.sim_cmd->add_flag("--json", c.json, "print the summary JSON to stdout");
  c.sim_cmd->add_option("--plant", c.plant, "which plant to simulate: nonlinear, linear or both")->capture_default_str();
  c.sim_cmd->add_option("--rise-limits", c.rise_limits, "rise-time limits as fractions of the step (MATLAB RiseTimeLimits)")
      ->capture_default_str();
  c.sim_cmd->add_option("--settling-threshold", c.settling_threshold, "settling band as a fraction of the step")
      ->capture_default_str();
  c.sim_cmd->add_option("--solver", c.solver_choice,
                        "integration back end (overrides solver.name), or 'all': run every applicable back end and "
                        "report the largest discrepancy per signal against the tightest one");
  c.sim_cmd->add_flag("--strict", c.strict,
                      "stop at the first physical-range violation with an error and no output (scenario.strict)");
}

/// `study linearization` and `study merge` (apps/include/aero/app/linearization_study.hpp).
void add_linearization_study_commands(CLI::App* study_cmd, Cli& c) {
  LinearizationCommand& l = c.linearization;
  c.study_linearization_cmd = study_cmd->add_subcommand(
      "linearization", "where the linear model stops telling the truth: sweep keys, re-linearise at every point, "
                       "compare nonlinear and linear runs, find the validity envelope");
  c.common.add_to(c.study_linearization_cmd);
  c.study_linearization_cmd->add_option("--sweep", l.sweeps, "KEY=a,b,c | KEY=start:stop:count | KEY=start:stop:count:log (repeatable: the full grid)")
      ->type_name("KEY=SPEC")->required()->take_all();
  c.study_linearization_cmd->add_option("--threshold", l.threshold_pct, "envelope threshold on the metric [%]")->capture_default_str();
  c.study_linearization_cmd->add_option("--metric", l.metric, "envelope metric: relative_error_pct, rms_relative_error_pct, steady_state_difference_pct, overshoot_difference_pct, settling_time_difference_pct")->capture_default_str();
  c.study_linearization_cmd->add_option("--jobs", l.jobs, "threads (default: one per core)");
  c.study_linearization_cmd->add_option("--shard", l.shard, "run only shard K of N (K = 0 … N-1) into -o DIR; combine with study merge")->type_name("K/N");
  c.study_linearization_cmd->add_flag("--resume", l.resume, "finish an interrupted study from its journal in -o DIR");
  c.study_linearization_cmd->add_option("-o,--output", l.out_dir, "output directory")->required();
  c.study_linearization_cmd->add_flag("--json", l.json, "print summary and envelope as JSON (no progress line)");
  c.study_merge_cmd = study_cmd->add_subcommand("merge", "combine the shard directories of one study into its whole output");
  c.study_merge_cmd->add_option("dirs", c.merge_dirs, "shard directories (study linearization --shard K/N -o DIR)")->required();
  c.study_merge_cmd->add_option("-o,--output", c.merge_out, "output directory")->required();
  c.study_merge_cmd->add_flag("--json", c.json, "print summary and envelope as JSON");
}

void add_study_commands(CLI::App& app, Cli& c) {
  c.solvers_cmd = app.add_subcommand("solvers", "list the integration back ends and their capabilities");
  auto* study_cmd = app.add_subcommand("study", "numerical studies");
  study_cmd->require_subcommand(1);
  c.study_solvers_cmd =
      study_cmd->add_subcommand("solvers", "work-precision study: error vs wall time of every back end and tolerance");
  c.common.add_to(c.study_solvers_cmd);
  c.study_solvers_cmd->add_option("--tolerances", c.tolerances_text, "rtol = atol values, comma-separated")
      ->capture_default_str();
  c.study_solvers_cmd->add_option("--repeats", c.repeats, "in-process repeats per point (median wall time)")
      ->capture_default_str();
  c.study_solvers_cmd->add_option("-o,--output", c.study_dir, "output directory for work_precision.{csv,json,png}")
      ->capture_default_str();
  c.study_solvers_cmd->add_flag("--json", c.json, "print work_precision.json to stdout");
  add_linearization_study_commands(study_cmd, c);
  c.spec_study.add_to(*study_cmd);
}

void add_lti_input(CLI::App* sub, LtiInput& in) {
  sub->add_option("--num", in.num,
                  "numerator coefficients, highest power first (\"b0 b1 ...\" or b0,b1,...), of s or, with --ts, of z");
  sub->add_option("--den", in.den, "denominator coefficients, highest power first");
  sub->add_option("--ts", in.ts_s, "sample time [s]: the model is discrete time, in z (MATLAB tf(num, den, Ts))");
  sub->add_option("--csv", in.csv, "CSV file with a header row: first column time [s], data in --column");
  sub->add_option("--column", in.column,
                  "CSV column to analyse (default traction_nonlinear_N if present, else the last)");
  sub->add_option("--yfinal", in.y_final, "steady-state value of a logged response (default: last sample)");
  sub->add_option("--yinit", in.y_init, "initial value of a logged response (default 0, as MATLAB)");
}

void add_lti_commands(CLI::App& app, Cli& c) {
  auto* lti_cmd = app.add_subcommand("lti", "linear-systems tools");
  lti_cmd->require_subcommand(1);
  c.stepinfo_cmd = lti_cmd->add_subcommand(
      "stepinfo", "step metrics (MATLAB stepinfo) of a transfer function or of a logged response");
  add_lti_input(c.stepinfo_cmd, c.lti_input);
  c.stepinfo_cmd->add_option("--rise-limits", c.rise_limits, "rise-time limits as fractions")->capture_default_str();
  c.stepinfo_cmd->add_option("--settling-threshold", c.settling_threshold, "settling band fraction")
      ->capture_default_str();
  c.stepinfo_cmd->add_flag("--json", c.json, "print JSON with MATLAB's field names (NaN as null, Inf as \"Inf\")");
  c.lsiminfo_cmd = lti_cmd->add_subcommand(
      "lsiminfo", "response metrics (MATLAB lsiminfo) of a model's impulse response or of a logged response");
  add_lti_input(c.lsiminfo_cmd, c.lti_input);
  c.lsiminfo_cmd->add_option("--settling-threshold", c.settling_threshold, "settling band fraction")
      ->capture_default_str();
  c.lsiminfo_cmd->add_flag("--json", c.json, "print JSON with MATLAB's field names (NaN as null, Inf as \"Inf\")");
  c.lti_analysis.add_to(*lti_cmd);
}

/// CLI11 would only say "A subcommand is required" for a misspelt one; name it instead.
bool unknown_subcommand(const CLI::App& app, int argc, char** argv) {
  if (argc <= 1 || argv[1][0] == '-') return false;
  const std::string first = argv[1];
  const auto subcommands = app.get_subcommands([](const CLI::App*) { return true; });
  const bool known = std::any_of(subcommands.begin(), subcommands.end(),
                                 [&first](const CLI::App* sub) { return sub->get_name() == first; });
  if (known) return false;
  std::string names;
  for (const CLI::App* sub : subcommands) names += (names.empty() ? "" : ", ") + sub->get_name();
  std::cerr << fmt::format("activeaero: unknown subcommand '{}' (known: {}); see activeaero --help\n", first, names);
  return true;
}

/// Parses argv; returns an exit code when the run ends here (help, version, a usage error).
std::optional<int> parse(CLI::App& app, int argc, char** argv) {
  if (unknown_subcommand(app, argc, argv)) return kExitUsage;
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    (void)app.exit(e);
    return kExitUsage;
  }
  return std::nullopt;
}

template <class Json, class Text>
int report(bool json, const Json& as_json, const Text& as_text) {
  if (json) {
    print_json(as_json());
  } else {
    std::cout << as_text();
  }
  return 0;
}

int run_study_solvers(const Cli& c, const Config& config) {
  std::vector<double> tolerances;
  for (double x : parse_coefficients("--tolerances", c.tolerances_text)) tolerances.push_back(x);
  const WorkPrecisionStudy study = run_work_precision(config, tolerances, c.repeats);
  const std::string plot_problem = write_work_precision(study, c.study_dir);
  return report(c.json, [&] { return work_precision_json(study); },
                [&] {
                  return format_work_precision(study) +
                         fmt::format("Wrote {0}/work_precision.csv, {0}/work_precision.json{1}\n", c.study_dir,
                                     plot_problem.empty() ? fmt::format(", {}/work_precision.png", c.study_dir)
                                                          : fmt::format(" (no work_precision.png: {})", plot_problem));
                });
}

int run_simulate_command(const Cli& c, const Config& loaded) {
  Config config = loaded;
  if (c.strict) config.scenario.strict = true;
  if (c.solver_choice == "all") {
    const CrossCheck check = cross_check(config, parse_plant_selection(c.plant));
    return report(c.json, [&] { return cross_check_json(check); }, [&] { return format_cross_check(check); });
  }
  if (c.solver_choice.empty()) {
    return run_simulate(config, c.plant, c.out_dir, c.json, metric_options(c.rise_limits, c.settling_threshold));
  }
  std::vector<std::string> assignments = c.common.assignments;
  assignments.push_back("solver.name=" + c.solver_choice);
  Config with_solver = load_config(c.common.files, assignments);
  with_solver.scenario.strict = config.scenario.strict;
  return run_simulate(with_solver, c.plant, c.out_dir, c.json, metric_options(c.rise_limits, c.settling_threshold));
}

/// What a stopped run prints; the exit status is the shell's 128 + signal number.
int report_interrupt(const std::string& where) {
  const int signal_number = interrupt_requested();
  std::cerr << fmt::format("activeaero: {} received, stopped {}; no output written\n", signal_name(signal_number),
                           where);
  return 128 + signal_number;
}

/// Runs the subcommand that was given; throws what the library throws.
int dispatch(const Cli& c) {
  if (*c.solvers_cmd) return list_solvers();
  if (*c.stepinfo_cmd) return run_lti_stepinfo(c.lti_input, metric_options(c.rise_limits, c.settling_threshold), c.json);
  if (*c.update_docs_cmd) return update_docs(c.doc_files);
  if (*c.lsiminfo_cmd) return run_lti_lsiminfo(c.lti_input, c.settling_threshold, c.json);
  if (c.lti_analysis.selected()) return c.lti_analysis.run();
  if (c.analyze.selected()) return c.analyze.run();
  if (c.design.selected()) return c.design.run();
  if (c.spec_study.selected()) return c.spec_study.run();
  if (*c.study_merge_cmd) return run_merge_command(c.merge_dirs, c.merge_out, c.json);
  if (*c.study_linearization_cmd) {
    LinearizationCommand command = c.linearization;
    if (!c.common.files.empty()) command.config_files = c.common.files;
    command.assignments = c.common.assignments;
    return run_linearization_command(command);
  }
  const Config config = c.common.load();
  if (*c.show_cmd) {
    std::cout << (c.markdown ? doc_table_markdown("config-keys") : to_toml(config));
    return 0;
  }
  if (*c.trim_cmd) {
    return report(c.json, [&] { return trim_report_json(config); }, [&] { return trim_report_text(config); });
  }
  if (*c.lin_cmd) {
    const LinearizationReport r = make_linearization_report(config);
    return report(c.json, [&] { return linearization_json(r); }, [&] { return linearization_text(r); });
  }
  if (*c.study_solvers_cmd) return run_study_solvers(c, config);
  if (*c.sim_cmd) return run_simulate_command(c, config);
  return kExitUsage;
}

}  // namespace

int run_cli(int argc, char** argv) {
  CLI::App app{"activeaero: active aerodynamic traction control simulator", "activeaero"};
  app.set_version_flag("--version", std::string("activeaero ") + AERO_VERSION);
  app.require_subcommand(1);
  Cli cli;
  add_config_commands(app, cli);
  add_model_commands(app, cli);
  add_study_commands(app, cli);
  add_lti_commands(app, cli);
  cli.analyze.add_to(app);
  cli.design.add_to(app);
  if (const std::optional<int> done = parse(app, argc, argv)) return *done;
  // The long-running commands stop cleanly on SIGINT/SIGTERM; the others keep the default action.
  if (*cli.sim_cmd || *cli.study_solvers_cmd || *cli.study_linearization_cmd || *cli.study_merge_cmd ||
      cli.spec_study.selected()) {
    install_interrupt_handlers();
  }
  try {
    return dispatch(cli);
  } catch (const Interrupted& e) {
    return report_interrupt(e.what());
  } catch (const RunInterrupted& e) {
    return report_interrupt(e.what());
  } catch (const ConfigError& e) {
    std::cerr << "activeaero: configuration error: " << e.what() << '\n';
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "activeaero: invalid argument: " << e.what() << '\n';
    return kExitUsage;
  } catch (const IntegrationError& e) {
    std::cerr << "activeaero: solver failure: " << e.what() << '\n';
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "activeaero: error: " << e.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace aero::app
