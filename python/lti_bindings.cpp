// Loop analysis and the linearization study from Python: the numbers of `activeaero lti margin /
// bode / rlocus`, `activeaero analyze` and `activeaero study linearization`, from the same functions
// (core/frequency_response.hpp, core/root_locus.hpp, apps/analyze.hpp, apps/linearization_study.hpp),
// as dicts and pandas DataFrames.
#include "bindings.hpp"

#include "aero/app/analyze.hpp"
#include "aero/app/linearization_study.hpp"
#include "aero/app/lti_analysis.hpp"
#include "aero/core/frequency_response.hpp"
#include "aero/core/root_locus.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <limits>
#include <string>
#include <thread>
#include <vector>
#include <optional>
#include <utility>

namespace aero::python {
namespace {

TransferFunction loop_argument(const py::object& num, const py::object& den) {
  return TransferFunction{to_doubles(num, "num"), to_doubles(den, "den")};
}

py::object bode_frame(const FrequencyResponse& r) {
  py::dict data;
  data["w_rad_per_s"] = to_numpy(r.omega_rad_per_s);
  data["magnitude_dB"] = to_numpy(r.magnitude_dB);
  data["phase_deg"] = to_numpy(r.phase_deg);
  return py::module_::import("pandas").attr("DataFrame")(data);
}

/// The whole-grid study of `activeaero study linearization` (no shard, no journal), in memory.
app::LinearizationStudy run_study(const app::Config& base, const std::vector<std::string>& sweeps, double threshold_pct,
                                  const std::string& metric, int jobs) {
  app::LinearizationStudy study;
  study.base = base;
  for (const std::string& s : sweeps) study.spec.axes.push_back(app::parse_sweep(s));
  study.spec.threshold_pct = threshold_pct;
  study.spec.metric = metric;
  study.closed_loop = base.controller.type != ControllerType::kNone;
  const std::vector<std::size_t> points = app::study_points(base, study.spec);
  study.points = app::run_points(base, study.spec, points, {}, jobs);
  app::finish_study(study, jobs);
  return study;
}

py::object study_frame(const app::LinearizationStudy& study) {
  const py::object text = py::module_::import("io").attr("StringIO")(app::points_csv(study));
  py::object frame = py::module_::import("pandas").attr("read_csv")(text, py::arg("float_precision") = "round_trip",
                                                                     py::arg("keep_default_na") = false,
                                                                     py::arg("na_values") = py::make_tuple(""));
  frame.attr("attrs")["summary"] = to_python(app::summary_json(study));
  if (study.envelope) frame.attr("attrs")["envelope"] = to_python(app::envelope_json(*study.envelope));
  return frame;
}

}  // namespace

void bind_lti(py::module_& m) {
  m.def("study_linearization",
        [](const py::object& config, const std::vector<std::string>& sweeps, double threshold_pct,
           const std::string& metric, int jobs) {
          const app::Config c = config_argument(config);
          if (jobs <= 0) jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
          std::optional<app::LinearizationStudy> study;
          {
            py::gil_scoped_release release;
            study = run_study(c, sweeps, threshold_pct, metric, jobs);
          }
          return study_frame(*study);
        },
        py::arg("config") = py::none(), py::arg("sweeps"), py::arg("threshold_pct") = 5.0,
        py::arg("metric") = "relative_error_pct", py::arg("jobs") = 0,
        "`activeaero study linearization --sweep KEY=SPEC ...` in memory: a DataFrame of points.csv (one row per "
        "grid point: the swept keys, status, message, the errors, the linear loop's poles and margins, both "
        "stepinfo sets), with .attrs['summary'] (summary.json) and .attrs['envelope'] (envelope.json). sweeps: "
        "e.g. ['scenario.demand_step_N=1:100:12:log']; jobs 0 = the machine's cores (results do not depend on it).");

  m.def("margin",
        [](const py::object& num, const py::object& den) {
          const TransferFunction loop = loop_argument(num, den);
          nlohmann::json j;
          {
            py::gil_scoped_release release;
            j = app::margins_json(allmargin(loop));
          }
          return to_python(j);
        },
        py::arg("num"), py::arg("den"),
        "Margins of L = num/den under unity negative feedback, as `activeaero lti margin --json`: a dict with "
        "'allmargin' (MATLAB allmargin: GainMargin ratios, GMFrequency, PhaseMargin deg, PMFrequency, "
        "DelayMargin s, DMFrequency rad/s, Stable) and 'margin' (MATLAB margin's worst ones); Inf as \"Inf\", "
        "NaN as None, where MATLAB gives them.");

  m.def("bode",
        [](const py::object& num, const py::object& den, const py::object& w) {
          const TransferFunction loop = loop_argument(num, den);
          const std::vector<double> omega = w.is_none() ? frequency_grid(loop) : to_doubles(w, "w");
          std::optional<FrequencyResponse> r;
          {
            py::gil_scoped_release release;
            r = frequency_response(loop, omega);
          }
          return bode_frame(*r);
        },
        py::arg("num"), py::arg("den"), py::arg("w") = py::none(),
        "Frequency response of num/den as a DataFrame (w_rad_per_s, magnitude_dB, phase_deg unwrapped), on w "
        "[rad/s] or the automatic grid of `activeaero lti bode`.");

  m.def("stable_gain_intervals",
        [](const py::object& num, const py::object& den, std::pair<double, double> gain_range) {
          const TransferFunction loop = loop_argument(num, den);
          std::vector<GainInterval> intervals;
          {
            py::gil_scoped_release release;
            intervals = stable_gain_intervals(loop, gain_range.first, gain_range.second);
          }
          return to_python(app::intervals_json(intervals));
        },
        py::arg("num"), py::arg("den"),
        py::arg("gain_range") = std::pair<double, double>(0.0, std::numeric_limits<double>::infinity()),
        "The exact intervals of K in gain_range on which 1 + K*num/den = 0 has all roots in the open left "
        "half plane, as `activeaero lti rlocus --json`'s stable_gain_intervals: [low, high] pairs, high None "
        "when unbounded.");

  m.def("analyze",
        [](const py::object& config) {
          const app::Config c = config_argument(config);
          nlohmann::json j;
          {
            py::gil_scoped_release release;
            j = app::analysis_json(app::analyze_loop(c));
          }
          return to_python(j);
        },
        py::arg("config") = py::none(),
        "The configured loop analysed at its operating point, as `activeaero analyze --json`: C, G, L, T, "
        "poles, all margins of L, the stable interval of controller.gain, step metrics of T.");
}

}  // namespace aero::python
