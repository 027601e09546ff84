#include "aero/app/study.hpp"
#include "source_helpers.hpp"

#include "aero/app/interrupt.hpp"
#include "aero/app/output_files.hpp"
#include "aero/solvers/registry.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <system_error>

namespace aero::app {

namespace {

constexpr double kReferenceTolerance = 1e-12;  // rtol = atol of the tight reference and check runs

/// Whether the back end `name` with `capabilities` takes `sp`, as its record says; `reason` is the
/// message integrate() would refuse it with.
bool accepts(const std::string& name, const IntegratorCapabilities& capabilities, const ScenarioProblem& sp,
             std::string& reason) {
  reason = unsupported_reason(name, capabilities, sp.problem);
  return reason.empty();
}

bool accepts(const Integrator& integrator, const ScenarioProblem& sp, std::string& reason) {
  return accepts(integrator.name(), integrator.capabilities(), sp, reason);
}

/// Fixed-step back ends get a step for a tolerance; exact ones need none.
bool takes_fixed_step(const IntegratorCapabilities& capabilities) {
  return !capabilities.adaptive && !capabilities.exact_for_lti;
}

/// The first registered back end that is exact for `sp` (an LTI problem), or nullptr.
const IntegratorEntry* exact_backend_for(const ScenarioProblem& sp) {
  std::string reason;
  for (const auto& entry : solvers::registered_integrators()) {
    if (entry.capabilities.exact_for_lti && accepts(entry.name, entry.capabilities, sp, reason)) return &entry;
  }
  return nullptr;
}

IntegratorOptions with_tolerance(IntegratorOptions options, double tol) {
  options.rtol = tol;
  options.atol = tol;
  options.atol_per_state.resize(0);
  return options;
}

/// The reference run of a plant and the independent run that checks it.
struct Reference {
  std::string label;
  bool exact{false};  ///< From an exact_for_lti back end.
  std::string check_label;
  PlantRun run;
  double check_difference{kNaN};
};

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return kNaN;
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

double max_abs(const std::vector<double>& a) {
  double m = 0.0;
  for (const double v : a) m = std::max(m, std::abs(v));
  return m;
}

Reference make_reference(const ScenarioProblem& sp, const IntegratorOptions& base) {
  Reference ref;
  std::string reason;
  const IntegratorEntry* exact_entry = exact_backend_for(sp);
  const auto bdf = solvers::make_integrator("cvode-bdf");
  const IntegratorOptions tight = with_tolerance(base, kReferenceTolerance);
  std::unique_ptr<Integrator> check;
  IntegratorOptions check_options = tight;
  if (exact_entry != nullptr) {
    const auto exact = exact_entry->make();
    ref.label = exact_entry->name;
    ref.exact = true;
    ref.run = simulate(sp, *exact, base);
    ref.check_label = fmt::format("cvode-bdf (rtol = atol = {:g})", kReferenceTolerance);
    check = solvers::make_integrator("cvode-bdf");
  } else {
    ref.label = fmt::format("cvode-bdf (rtol = atol = {:g})", kReferenceTolerance);
    ref.run = simulate(sp, *bdf, tight);
    // An independent method (explicit, 8th order, different error control) at the same tolerance.
    check = solvers::make_integrator("odeint-rkf78");
    ref.check_label = fmt::format("odeint-rkf78 (rtol = atol = {:g})", kReferenceTolerance);
  }
  if (accepts(*check, sp, reason)) {
    try {
      const PlantRun c = simulate(sp, *check, check_options);
      ref.check_difference = max_abs_difference(c.signal("traction"), ref.run.signal("traction"));
    } catch (const IntegrationError&) {
      ref.check_difference = kNaN;
    }
  }
  return ref;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string csv_always_quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

double fixed_step_for_tolerance(double tolerance, double spectral_radius_per_s) {
  if (!(tolerance > 0.0 && tolerance < 1.0)) {
    throw std::invalid_argument(fmt::format("tolerance {} must lie in (0, 1)", tolerance));
  }
  if (!(spectral_radius_per_s >= 0.0) || !std::isfinite(spectral_radius_per_s)) {
    throw std::invalid_argument(fmt::format("spectral radius {} must be finite and >= 0", spectral_radius_per_s));
  }
  if (spectral_radius_per_s == 0.0) return std::numeric_limits<double>::infinity();
  return std::pow(120.0 * tolerance, 0.2) / spectral_radius_per_s;
}

Matrix state_jacobian(const OdeProblem& problem, double t0, VectorConstRef x0) {
  const Eigen::Index n = problem.n_states;
  Matrix J = Matrix::Zero(n, n);
  if (problem.has_jacobian()) {
    problem.jacobian(t0, x0, J);
    return J;
  }
  // Central differences, h_j = ε^(1/3)·max(1, |x_j|) (truncation O(h²) against rounding O(ε/h)).
  Vector x = x0;
  Vector fp(n);
  Vector fm(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double h = std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(x0[j]));
    x[j] = x0[j] + h;
    problem.rhs(t0, x, fp);
    x[j] = x0[j] - h;
    problem.rhs(t0, x, fm);
    x[j] = x0[j];
    J.col(j) = (fp - fm) / (2.0 * h);
  }
  return J;
}

double spectral_radius(const OdeProblem& problem, double t0, VectorConstRef x0) {
  const Matrix J = state_jacobian(problem, t0, x0);
  if (!J.allFinite()) throw std::runtime_error("spectral_radius: the Jacobian at the initial state is not finite");
  const Eigen::EigenSolver<Matrix> eig(J, false);
  return eig.eigenvalues().cwiseAbs().maxCoeff();
}

// ================================================================================================
// Work-precision

WorkPrecisionStudy run_work_precision(const Config& config, const std::vector<double>& tolerances, int repeats) {
  if (tolerances.empty()) throw std::invalid_argument("run_work_precision: no tolerances given");
  for (const double tol : tolerances) {
    if (!(tol > 0.0 && tol < 1.0)) {
      throw std::invalid_argument(fmt::format("run_work_precision: tolerance {} must lie in (0, 1)", tol));
    }
  }
  if (repeats < 1) throw std::invalid_argument(fmt::format("run_work_precision: repeats = {} must be >= 1", repeats));

  WorkPrecisionStudy study;
  study.tolerances = tolerances;
  study.repeats = repeats;
  const ScenarioSetup setup = make_setup(config);
  study.closed_loop = setup.closed_loop;
  const std::vector<ScenarioProblem> problems = build_scenario(config, setup, PlantSelection::kBoth);

  for (const ScenarioProblem& sp : problems) {
    WorkPrecisionPlant plant;
    plant.plant = sp.plant;
    IntegratorOptions base = integrator_options(config.solver, sp.output_times, sp.problem.state_names);
    bound_run(base, config.solver, sp.problem, sp.t0, sp.x0);  // every run of the study fails in bounded time
    const Reference ref = make_reference(sp, base);
    plant.reference = ref.label;
    plant.reference_exact = ref.exact;
    plant.reference_check = ref.check_label;
    plant.reference_check_difference_N = ref.check_difference;
    plant.spectral_radius_per_s = spectral_radius(sp.problem, sp.t0, sp.x0);
    const std::vector<double>& reference_traction = ref.run.signal("traction");

    for (const auto& entry : solvers::registered_integrators()) {
      std::string reason;
      if (!accepts(entry.name, entry.capabilities, sp, reason)) {
        plant.skipped.push_back({entry.name, reason});
        continue;
      }
      const auto integrator = entry.make();
      for (const double tol : tolerances) {
        WorkPrecisionPoint point;
        point.solver = entry.name;
        point.tolerance = tol;
        IntegratorOptions options = with_tolerance(base, tol);
        if (takes_fixed_step(entry.capabilities)) {
          options.fixed_step = fixed_step_for_tolerance(tol, plant.spectral_radius_per_s);
          point.fixed_step_s = options.fixed_step;
          bound_run(options, config.solver, sp.problem, sp.t0, sp.x0);  // the budget counts the fixed steps
        }
        try {
          const PlantRun run = simulate(sp, *integrator, options);
          std::vector<double> times = {run.integration.stats.wall_time_s};
          for (int r = 1; r < repeats; ++r) {
            const IntegratorResult again = integrator->integrate(sp.problem, sp.t0, sp.x0, options);
            again.require_success();
            times.push_back(again.stats.wall_time_s);
          }
          const IntegratorStats& s = run.integration.stats;
          point.error_N = max_abs_difference(run.signal("traction"), reference_traction);
          point.wall_time_s = median(times);
          point.steps = s.steps;
          point.rhs_evals = s.rhs_evals;
          point.jacobian_evals = s.jacobian_evals;
          point.rejected_steps = s.error_test_failures;
          if (!std::isfinite(point.error_N)) {
            point.ok = false;
            point.failure = "the run ended before the last output time";
          }
        } catch (const IntegrationError& e) {
          point.ok = false;
          point.failure = e.what();
          point.error_N = kNaN;
        } catch (const Interrupted& e) {
          throw RunInterrupted(fmt::format("{} of {} at tolerance {:g} ({} plant)", e.what(), entry.name, tol,
                                           plant.plant));
        }
        plant.points.push_back(std::move(point));
      }
    }
    study.plants.push_back(std::move(plant));
  }
  return study;
}

std::string work_precision_csv(const WorkPrecisionStudy& study) {
  std::string csv =
      "plant,solver,tolerance,fixed_step_s,status,traction_error_N,wall_time_s,steps,rhs_evals,jacobian_evals,"
      "rejected_steps,failure\n";
  for (const WorkPrecisionPlant& plant : study.plants) {
    for (const WorkPrecisionPoint& p : plant.points) {
      csv += fmt::format("{},{},{:g},{},{},{},{},{},{},{},{},{}\n", plant.plant, p.solver, p.tolerance,
                         p.fixed_step_s > 0.0 ? fmt::format("{:.6e}", p.fixed_step_s) : std::string(),
                         p.ok ? "ok" : "failed", p.ok ? fmt::format("{:.6e}", p.error_N) : std::string(),
                         p.ok ? fmt::format("{:.6e}", p.wall_time_s) : std::string(), p.steps, p.rhs_evals,
                         p.jacobian_evals, p.rejected_steps, csv_always_quoted(p.failure));
    }
  }
  return csv;
}

nlohmann::json work_precision_json(const WorkPrecisionStudy& study) {
  nlohmann::json j;
  j["signal"] = study.signal;
  j["unit"] = study.unit;
  j["tolerances"] = study.tolerances;
  j["repeats"] = study.repeats;
  j["closed_loop"] = study.closed_loop;
  j["fixed_step_mapping"] = "h = (120*tol)^(1/5) / spectral_radius";
  j["plants"] = nlohmann::json::array();
  for (const WorkPrecisionPlant& plant : study.plants) {
    nlohmann::json jp;
    jp["plant"] = plant.plant;
    jp["reference"] = plant.reference;
    jp["reference_check"] = plant.reference_check;
    jp["reference_check_difference_N"] = finite_or_null(plant.reference_check_difference_N);
    jp["spectral_radius_per_s"] = plant.spectral_radius_per_s;
    jp["skipped"] = nlohmann::json::array();
    for (const SkippedBackend& s : plant.skipped) jp["skipped"].push_back({{"solver", s.solver}, {"reason", s.reason}});
    jp["points"] = nlohmann::json::array();
    for (const WorkPrecisionPoint& p : plant.points) {
      nlohmann::json pt = {{"solver", p.solver},
                           {"tolerance", p.tolerance},
                           {"ok", p.ok},
                           {"traction_error_N", p.ok ? finite_or_null(p.error_N) : nlohmann::json(nullptr)},
                           {"wall_time_s", p.ok ? finite_or_null(p.wall_time_s) : nlohmann::json(nullptr)},
                           {"steps", p.steps},
                           {"rhs_evals", p.rhs_evals},
                           {"jacobian_evals", p.jacobian_evals},
                           {"rejected_steps", p.rejected_steps}};
      pt["fixed_step_s"] = p.fixed_step_s > 0.0 ? nlohmann::json(p.fixed_step_s) : nlohmann::json(nullptr);
      if (!p.ok) pt["failure"] = p.failure;
      jp["points"].push_back(std::move(pt));
    }
    j["plants"].push_back(std::move(jp));
  }
  nlohmann::json versions;
  for (const auto& [library, version] : solvers::backend_versions()) versions[library] = version;
  j["versions"] = versions;
  return j;
}

std::string format_work_precision(const WorkPrecisionStudy& study) {
  std::string out;
  for (const WorkPrecisionPlant& plant : study.plants) {
    out += fmt::format("{} plant ({}): error = max |traction - reference| [N], reference {}", plant.plant,
                       study.closed_loop ? "closed loop" : "open loop", plant.reference);
    out += std::isfinite(plant.reference_check_difference_N)
               ? fmt::format("; check {} differs by {:.2e} N\n", plant.reference_check,
                             plant.reference_check_difference_N)
               : fmt::format("; check run {} failed\n", plant.reference_check);
    out += fmt::format("  {:<22} {:>8} {:>10} {:>10} {:>10} {:>8} {:>9} {:>6} {:>6}\n", "solver", "tol", "h [s]",
                       "error [N]", "time [ms]", "steps", "rhs", "jac", "rej");
    for (const WorkPrecisionPoint& p : plant.points) {
      const std::string h = p.fixed_step_s > 0.0 ? fmt::format("{:.3e}", p.fixed_step_s) : "-";
      if (!p.ok) {
        out += fmt::format("  {:<22} {:>8.0e} {:>10} FAILED: {}\n", p.solver, p.tolerance, h, p.failure);
        continue;
      }
      out += fmt::format("  {:<22} {:>8.0e} {:>10} {:>10.3e} {:>10.3f} {:>8} {:>9} {:>6} {:>6}\n", p.solver,
                         p.tolerance, h, p.error_N, p.wall_time_s * 1e3, p.steps, p.rhs_evals, p.jacobian_evals,
                         p.rejected_steps);
    }
    for (const SkippedBackend& s : plant.skipped) out += fmt::format("  {:<22} skipped: {}\n", s.solver, s.reason);
  }
  return out;
}

namespace {

/// The gnuplot script for work_precision.png; datasets inline (gnuplot 5 datablocks).
std::string work_precision_script(const WorkPrecisionStudy& study, const std::filesystem::path& png) {
  std::string script = fmt::format(
      "set terminal pngcairo size {},650 font 'Sans,10'\n"
      "set output '{}'\n"
      "set multiplot layout 1,{} title 'Work-precision, {}: max |{} error| [{}] against wall time "
      "(median of {} runs); one point per tolerance'\n",
      600 * std::max<std::size_t>(1, study.plants.size()) + 200, png.string(), std::max<std::size_t>(1, study.plants.size()),
      study.closed_loop ? "closed loop" : "open loop", study.signal, study.unit, study.repeats);
  int block = 0;
  for (const WorkPrecisionPlant& plant : study.plants) {
    std::vector<std::pair<std::string, std::string>> datasets;  // (block name, solver)
    std::string exact_time;
    std::string exact_solver;  // the point with error 0: the reference itself
    std::string current;
    std::string data;
    const auto flush = [&]() {
      if (!current.empty() && !data.empty()) {
        const std::string name = fmt::format("$d{}", block++);
        script += name + " << EOD\n" + data + "EOD\n";
        datasets.emplace_back(name, current);
      }
      data.clear();
    };
    for (const WorkPrecisionPoint& p : plant.points) {
      if (p.solver != current) {
        flush();
        current = p.solver;
      }
      if (!p.ok || !(p.wall_time_s > 0.0)) continue;
      if (p.error_N > 0.0) {
        data += fmt::format("{:.6e} {:.6e}\n", p.wall_time_s, p.error_N);
      } else if (exact_time.empty()) {
        exact_time = fmt::format("{:.6e}", p.wall_time_s);  // the reference itself (error 0): a marker line
        exact_solver = p.solver;
      }
    }
    flush();
    script += fmt::format(
        "set title '{} plant; reference: {}'\n"
        "set logscale xy\nset format x '10^{{%L}}'\nset format y '10^{{%L}}'\nset grid\n"
        "set xlabel 'wall time per run [s]'\nset ylabel 'max |{} error| [{}]'\n"
        "set key top right font ',9'\nunset arrow\nunset label\n",
        plant.plant, plant.reference, study.signal, study.unit);
    const bool exact_reference = plant.reference_exact;
    if (!exact_reference && std::isfinite(plant.reference_check_difference_N) &&
        plant.reference_check_difference_N > 0.0) {
      // The reference's own error, as estimated by the check run: errors below it are not resolved.
      script += fmt::format(
          "set arrow from graph 0, first {0:.6e} to graph 1, first {0:.6e} nohead dashtype 2 lc rgb 'gray40'\n"
          "set label 'reference accuracy (vs {1})' at graph 0.02, first {0:.6e} offset 0,0.6 font ',8' "
          "tc rgb 'gray40'\n",
          plant.reference_check_difference_N, plant.reference_check);
    }
    if (!exact_time.empty()) {
      script += fmt::format(
          "set arrow from first {0}, graph 0 to first {0}, graph 1 nohead dashtype 3 lc rgb 'black'\n"
          "set label '{1} (the reference)' at first {0}, graph 0.95 offset 0.5,0 font ',8'\n", exact_time,
          exact_solver);
    }
    if (datasets.empty()) {
      script += "set label 'no successful runs' at graph 0.5, graph 0.5 center\nunset logscale\nplot [0:1][0:1] 2 notitle\n";
      continue;
    }
    std::string plots;
    for (const auto& [name, solver] : datasets) {
      if (!plots.empty()) plots += ", ";
      plots += fmt::format("{} using 1:2 with linespoints lw 2 pt 7 ps 0.8 title '{}'", name, solver);
    }
    script += "plot " + plots + "\n";
  }
  script += "unset multiplot\n";
  return script;
}

}  // namespace

std::string write_work_precision(const WorkPrecisionStudy& study, const std::filesystem::path& directory) {
  OutputFileSet files(directory);
  files.write("work_precision.csv", work_precision_csv(study));
  files.write("work_precision.json", work_precision_json(study).dump(2) + "\n");
  const std::filesystem::path png = files.reserve("work_precision.png");
  const std::string problem = render_gnuplot(work_precision_script(study, png), png);
  stop_if_interrupted("writing the outputs");  // after it, the renames all finish (see run_simulate)
  files.commit();
  return problem;
}

// ================================================================================================
// Cross-check

CrossCheck cross_check(const Config& config, PlantSelection plants) {
  CrossCheck check;
  check.rtol = config.solver.rtol;
  check.atol = config.solver.atol;
  const ScenarioSetup setup = make_setup(config);
  const std::vector<ScenarioProblem> problems = build_scenario(config, setup, plants);
  for (const ScenarioProblem& sp : problems) {
    CrossCheckPlant plant;
    plant.plant = sp.plant;
    IntegratorOptions base = integrator_options(config.solver, sp.output_times, sp.problem.state_names);
    bound_run(base, config.solver, sp.problem, sp.t0, sp.x0);  // every run of the study fails in bounded time
    const Reference ref = make_reference(sp, base);
    plant.reference = ref.label;
    const double rho = spectral_radius(sp.problem, sp.t0, sp.x0);
    for (const SignalInfo& s : sp.signals) plant.worst.push_back({s.stem, s.unit, 0.0, 0.0, ""});

    for (const auto& entry : solvers::registered_integrators()) {
      std::string reason;
      if (!accepts(entry.name, entry.capabilities, sp, reason)) {
        plant.skipped.push_back({entry.name, reason});
        continue;
      }
      const auto integrator = entry.make();
      CrossCheckRun run;
      run.solver = entry.name;
      IntegratorOptions options = base;
      if (takes_fixed_step(entry.capabilities) && options.fixed_step == 0.0) {
        options.fixed_step = fixed_step_for_tolerance(std::min(options.rtol, 0.5), rho);
        bound_run(options, config.solver, sp.problem, sp.t0, sp.x0);  // the budget counts the fixed steps
      }
      run.fixed_step_s = entry.capabilities.adaptive ? 0.0 : options.fixed_step;
      try {
        const PlantRun r = simulate(sp, *integrator, options);
        run.stats = r.integration.stats;
        for (std::size_t i = 0; i < sp.signals.size(); ++i) {
          SignalDiscrepancy d{sp.signals[i].stem, sp.signals[i].unit, 0.0, 0.0, entry.name};
          d.max_abs = max_abs_difference(r.values[i], ref.run.values[i]);
          const double scale = max_abs(ref.run.values[i]);
          d.relative = scale > 0.0 ? d.max_abs / scale : 0.0;
          if (!std::isfinite(d.max_abs)) {
            run.ok = false;
            run.failure = "the run ended before the last output time";
          }
          run.signals.push_back(d);
        }
      } catch (const IntegrationError& e) {
        run.ok = false;
        run.failure = e.what();
      }
      if (run.ok) {
        for (std::size_t i = 0; i < run.signals.size(); ++i) {
          if (run.signals[i].max_abs >= plant.worst[i].max_abs) plant.worst[i] = run.signals[i];
        }
      }
      plant.runs.push_back(std::move(run));
    }
    check.plants.push_back(std::move(plant));
  }
  return check;
}

nlohmann::json cross_check_json(const CrossCheck& check) {
  nlohmann::json j;
  j["rtol"] = check.rtol;
  j["atol"] = check.atol;
  j["plants"] = nlohmann::json::array();
  const auto discrepancy = [](const SignalDiscrepancy& d) {
    return nlohmann::json{{"signal", d.signal}, {"unit", d.unit}, {"max_abs", finite_or_null(d.max_abs)},
                          {"relative", finite_or_null(d.relative)}, {"solver", d.solver}};
  };
  for (const CrossCheckPlant& plant : check.plants) {
    nlohmann::json jp;
    jp["plant"] = plant.plant;
    jp["reference"] = plant.reference;
    jp["runs"] = nlohmann::json::array();
    for (const CrossCheckRun& r : plant.runs) {
      nlohmann::json jr = {{"solver", r.solver}, {"ok", r.ok}, {"steps", r.stats.steps}, {"rhs_evals", r.stats.rhs_evals},
                           {"jacobian_evals", r.stats.jacobian_evals}, {"rejected_steps", r.stats.error_test_failures},
                           {"events", r.stats.events}};
      jr["fixed_step_s"] = r.fixed_step_s > 0.0 ? nlohmann::json(r.fixed_step_s) : nlohmann::json(nullptr);
      if (!r.ok) jr["failure"] = r.failure;
      jr["signals"] = nlohmann::json::array();
      for (const SignalDiscrepancy& d : r.signals) jr["signals"].push_back(discrepancy(d));
      jp["runs"].push_back(std::move(jr));
    }
    jp["worst"] = nlohmann::json::array();
    for (const SignalDiscrepancy& d : plant.worst) jp["worst"].push_back(discrepancy(d));
    jp["skipped"] = nlohmann::json::array();
    for (const SkippedBackend& s : plant.skipped) jp["skipped"].push_back({{"solver", s.solver}, {"reason", s.reason}});
    j["plants"].push_back(std::move(jp));
  }
  return j;
}

std::string format_cross_check(const CrossCheck& check) {
  std::string out = fmt::format("Cross-check at rtol = {:g}, atol = {:g}: largest |signal - reference| per back end\n",
                                check.rtol, check.atol);
  for (const CrossCheckPlant& plant : check.plants) {
    out += fmt::format("{} plant, reference {}\n", plant.plant, plant.reference);
    if (plant.worst.empty()) continue;
    out += fmt::format("  {:<22}", "solver");
    for (const SignalDiscrepancy& d : plant.worst) out += fmt::format(" {:>14}", fmt::format("{} [{}]", d.signal, d.unit));
    out += fmt::format(" {:>8}\n", "steps");
    for (const CrossCheckRun& r : plant.runs) {
      if (!r.ok) {
        out += fmt::format("  {:<22} FAILED: {}\n", r.solver, r.failure);
        continue;
      }
      out += fmt::format("  {:<22}", r.solver);
      for (const SignalDiscrepancy& d : r.signals) out += fmt::format(" {:>14.3e}", d.max_abs);
      out += fmt::format(" {:>8}\n", r.stats.steps);
    }
    out += fmt::format("  {:<22}", "largest (relative)");
    for (const SignalDiscrepancy& d : plant.worst) out += fmt::format(" {:>14.2e}", d.relative);
    out += "\n";
    for (const SkippedBackend& s : plant.skipped) out += fmt::format("  {:<22} skipped: {}\n", s.solver, s.reason);
  }
  return out;
}

}  // namespace aero::app
