// simulate and the work-precision study: `activeaero simulate` and `activeaero study solvers`,
// from the same functions (apps/scenario.hpp, apps/reports.hpp, apps/study.hpp), with the time
// series as a pandas DataFrame whose columns are timeseries.csv's.
#include "bindings.hpp"

#include "aero/app/reports.hpp"
#include "aero/app/scenario.hpp"
#include "aero/app/study.hpp"
#include "aero/solvers/registry.hpp"

#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <utility>

namespace aero::python {
namespace {

/// What `simulate` returns. The C++ result is kept (immutable) for to_csv(); everything else is
/// Python objects made when the run finished.
struct SimulationResult {
  std::shared_ptr<const app::ScenarioResult> result;
  py::object timeseries;  ///< pandas.DataFrame, the columns of timeseries.csv.
  py::dict stepinfo;      ///< plant -> MATLAB stepinfo dict of ΔF_f (closed loop; empty in open loop).
  py::dict stats;         ///< plant -> solver statistics (summary.json's, plus wall_time_s).
  py::dict events;        ///< plant -> [{"t_s", "kind", "direction"}, ...].
  py::object summary;     ///< summary.json as a dict.
  py::object deviation;   ///< summary.json's linear-vs-nonlinear deviation, None unless both plants ran.
  py::list plants;        ///< The plants run, in order.
};

py::object dataframe(const std::vector<std::pair<std::string, std::vector<double>>>& columns) {
  py::dict data;
  for (const auto& [name, values] : columns) data[py::str(name)] = to_numpy(values);
  return py::module_::import("pandas").attr("DataFrame")(data);
}

SimulationResult make_result(std::shared_ptr<const app::ScenarioResult> r, const nlohmann::json& summary) {
  SimulationResult out;
  out.summary = to_python(summary);
  const py::dict summary_dict = out.summary;
  out.deviation = summary_dict.contains("deviation") ? py::object(summary_dict["deviation"]) : py::none();
  const py::list runs = summary_dict["runs"];
  for (std::size_t i = 0; i < r->runs.size(); ++i) {
    const app::PlantRun& run = r->runs[i];
    const py::str plant(run.plant);
    out.plants.append(plant);
    py::dict stats = runs[i]["stats"].attr("copy")();  // a copy: summary keeps summary.json's fields
    stats["wall_time_s"] = run.integration.stats.wall_time_s;
    out.stats[plant] = stats;
    out.events[plant] = runs[i]["events"];
    if (i < r->stepinfo.size()) {
      py::dict info;
      for (const auto& [name, value] : stepinfo_fields(r->stepinfo[i])) info[py::str(name)] = value;
      out.stepinfo[plant] = info;
    }
  }
  out.timeseries = dataframe(app::timeseries_columns(*r));
  out.result = std::move(r);
  return out;
}

app::PlantSelection plant_selection(const std::string& plants) {
  try {
    return app::parse_plant_selection(plants);
  } catch (const std::exception& e) {
    throw py::value_error(std::string("plants: ") + e.what());
  }
}

SimulationResult simulate(const py::object& config, const std::string& plants, const std::optional<std::string>& solver,
                          std::pair<double, double> rise_limits, double settling_threshold) {
  app::Config c = config_argument(config);
  if (solver) app::set_value(c, "solver.name", *solver);
  const app::PlantSelection selection = plant_selection(plants);
  StepInfoOptions metrics;
  metrics.rise_time_low = rise_limits.first;
  metrics.rise_time_high = rise_limits.second;
  metrics.settling_time_threshold = settling_threshold;
  std::shared_ptr<const app::ScenarioResult> result;
  nlohmann::json summary;
  {
    py::gil_scoped_release release;
    result = std::make_shared<const app::ScenarioResult>(app::run_scenario(c, selection, metrics));
    summary = app::simulation_json(c, *result);
  }
  return make_result(std::move(result), summary);
}

py::object work_precision(const py::object& config, const std::vector<double>& tolerances, int repeats) {
  const app::Config c = config_argument(config);
  std::string csv;
  nlohmann::json json;
  {
    py::gil_scoped_release release;
    const app::WorkPrecisionStudy study = app::run_work_precision(c, tolerances, repeats);
    csv = app::work_precision_csv(study);
    json = app::work_precision_json(study);
  }
  // work_precision.csv itself, read back: the same columns, units and status as the CLI's file.
  const py::object text = py::module_::import("io").attr("StringIO")(csv);
  py::object frame = py::module_::import("pandas").attr("read_csv")(text, py::arg("float_precision") = "round_trip",
                                                                    py::arg("keep_default_na") = false,
                                                                    py::arg("na_values") = py::make_tuple(""));
  frame.attr("attrs")["study"] = to_python(json);
  return frame;
}

py::list solver_list() {
  py::list out;
  for (const IntegratorEntry& e : solvers::registered_integrators()) {
    py::dict d;
    d["name"] = e.name;
    d["stiff"] = e.capabilities.stiff;
    d["adaptive"] = e.capabilities.adaptive;
    d["order"] = e.capabilities.order;
    d["uses_jacobian"] = e.capabilities.uses_jacobian;
    d["events"] = e.capabilities.events;
    d["exact_for_lti"] = e.capabilities.exact_for_lti;
    d["solves_nonlinear"] = e.capabilities.solves_nonlinear;
    out.append(d);
  }
  return out;
}

}  // namespace

void bind_simulation(py::module_& m) {
  py::class_<SimulationResult>(m, "SimulationResult", "What simulate returns (`activeaero simulate`'s outputs).")
      .def_readonly("timeseries", &SimulationResult::timeseries,
                    "pandas.DataFrame with the columns of timeseries.csv (t_s, demand_N, torque_N_m, ..., "
                    "traction_nonlinear_N, ..., traction_linear_N, ...)")
      .def_readonly("stepinfo", &SimulationResult::stepinfo, "plant -> MATLAB stepinfo of dF_f (closed loop)")
      .def_readonly("stats", &SimulationResult::stats, "plant -> solver statistics")
      .def_readonly("events", &SimulationResult::events, "plant -> events located (time, kind, direction)")
      .def_readonly("summary", &SimulationResult::summary, "summary.json as a dict")
      .def_readonly("deviation", &SimulationResult::deviation, "linear-vs-nonlinear deviation, or None")
      .def_readonly("plants", &SimulationResult::plants)
      .def("to_csv", [](const SimulationResult& r) { return app::timeseries_csv(*r.result); },
           "timeseries.csv's text, byte for byte what `activeaero simulate` writes.")
      .def("__repr__", [](const SimulationResult& r) {
        return "SimulationResult(plants=" + py::repr(r.plants).cast<std::string>() + ", " +
               std::to_string(r.result->t_s.size()) + " samples, stepinfo=" + py::repr(r.stepinfo).cast<std::string>() +
               ")";
      });

  m.def("simulate", &simulate, py::arg("config") = py::none(), py::arg("plants") = "both",
        py::arg("solver") = py::none(), py::arg("rise_limits") = std::pair<double, double>(0.1, 0.9),
        py::arg("settling_threshold") = 0.02,
        "Runs the configured scenario (`activeaero simulate`): plants 'nonlinear', 'linear' or 'both'; solver a "
        "back end name (default: the config's solver.name). Raises activeaero.IntegrationError (t, h, flag) if the "
        "integration fails, ConfigError (ValueError) for a bad configuration.");
  m.def("work_precision", &work_precision, py::arg("config") = py::none(),
        py::arg("tolerances") = std::vector<double>{1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10}, py::arg("repeats") = 3,
        "The work-precision study of every back end (`activeaero study solvers`): work_precision.csv as a "
        "DataFrame; .attrs['study'] holds work_precision.json (references, checks).");
  m.def("solvers", &solver_list, "The integration back ends and their capabilities (`activeaero solvers`).");
}

}  // namespace aero::python
