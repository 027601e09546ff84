// Loop analysis from Python: the numbers of `activeaero lti margin / bode / rlocus` and of
// `activeaero analyze`, from the same functions (core/frequency_response.hpp, core/root_locus.hpp,
// apps/analyze.hpp), as dicts and pandas DataFrames.
#include "bindings.hpp"

#include "aero/app/analyze.hpp"
#include "aero/app/lti_analysis.hpp"
#include "aero/core/frequency_response.hpp"
#include "aero/core/root_locus.hpp"

#include <pybind11/stl.h>

#include <limits>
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

}  // namespace

void bind_lti(py::module_& m) {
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
