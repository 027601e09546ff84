// trim, linearize, stepinfo and lsiminfo: the numbers of `activeaero trim / linearize / lti`, from
// the same functions (apps/reports.hpp, core/step_metrics.hpp), as Python dicts and NumPy arrays.
#include "bindings.hpp"

#include "aero/app/reports.hpp"
#include "aero/core/lti.hpp"
#include "aero/core/step_metrics.hpp"
#include "aero/models/vehicle_plant.hpp"

#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <optional>
#include <utility>

namespace aero::python {
namespace {

/// What `linearize` returns: the numbers of `activeaero linearize --json`, as NumPy arrays.
struct LinearizationResult {
  py::object A, B, C, D;                 ///< Linearisation about the trim point (deviation variables).
  py::object state_names, input_names, output_names;
  py::object num, den;                   ///< G(s) = ΔF_f/τ̃, MATLAB order (highest power first), monic.
  py::object poles, zeros;               ///< Of G(s), complex arrays [rad/s].
  double dc_gain{0.0};                   ///< G(0) [N per N·m].
  double equilibrium_residual{0.0};      ///< ‖f(x0, u0)‖∞ of the operating point.
  py::object x0;                         ///< Trim state.
  double torque_N_m{0.0};                ///< Trim torque τ₀ [N·m].
  py::object closed_loop;                ///< dict (controller, prefilter, T(s), its poles) or None in open loop.
  py::object closed_form;                ///< dict (the seed plant's closed-form G(s)) or None.
  py::object json;                       ///< `linearize --json` as a dict.
};

py::object complex_array(const ComplexVector& values) {
  py::array_t<std::complex<double>> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

/// A 2-D float64 array holding a copy of `m` (row-major, as NumPy's default).
py::object matrix(const Matrix& m) {
  py::array_t<double> out({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto view = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) view(i, j) = m(i, j);
  }
  return out;
}

LinearizationResult make_result(const app::LinearizationReport& r) {
  const StateSpace& ss = r.linearization.system;
  LinearizationResult out;
  out.A = matrix(ss.A);
  out.B = matrix(ss.B);
  out.C = matrix(ss.C);
  out.D = matrix(ss.D);
  out.state_names = py::cast(ss.state_names);
  out.input_names = py::cast(ss.input_names);
  out.output_names = py::cast(ss.output_names);
  out.num = to_numpy(r.transfer_function.num);
  out.den = to_numpy(r.transfer_function.den);
  out.poles = complex_array(r.transfer_function.poles());
  out.zeros = complex_array(r.transfer_function.zeros());
  out.dc_gain = r.transfer_function.dc_gain();
  out.equilibrium_residual = r.linearization.equilibrium_residual;
  out.x0 = to_numpy(std::vector<double>(r.trim.x.data(), r.trim.x.data() + r.trim.x.size()));
  out.torque_N_m = r.trim.torque_N_m;
  out.json = to_python(app::linearization_json(r));
  const py::dict json = out.json;
  // A copy: its poles become a complex array, while to_dict() keeps the JSON's [re, im] pairs.
  out.closed_loop = json.contains("closed_loop") ? json["closed_loop"].attr("copy")() : py::none();
  out.closed_form = json.contains("closed_form_transfer_function") ? py::object(json["closed_form_transfer_function"])
                                                                    : py::none();
  if (r.closed_loop) out.closed_loop["poles"] = complex_array(r.closed_loop->poles());
  return out;
}

StepInfoOptions metric_options(const std::pair<double, double>& rise_limits, double settling_threshold) {
  StepInfoOptions options;
  options.rise_time_low = rise_limits.first;
  options.rise_time_high = rise_limits.second;
  options.settling_time_threshold = settling_threshold;
  validate(options);  // std::invalid_argument -> ValueError naming the option
  return options;
}

py::dict fields_dict(const std::vector<std::pair<std::string, double>>& fields) {
  py::dict out;
  for (const auto& [name, value] : fields) out[py::str(name)] = value;  // NaN and ±inf stay floats
  return out;
}

/// The form a stepinfo/lsiminfo call asks for: a model (num, den [, ts]) or data (t=, y=).
struct MetricInput {
  std::optional<TransferFunction> model;
  std::vector<double> t, y;
};

MetricInput metric_input(const py::object& num, const py::object& den, const py::object& t, const py::object& y,
                         const std::string& function) {
  const bool has_model = !num.is_none() || !den.is_none();
  const bool has_data = !t.is_none() || !y.is_none();
  if (has_model == has_data) {
    throw py::value_error(function + ": give a model, " + function + "(num, den), or data, " + function +
                          "(t=..., y=...)");
  }
  MetricInput in;
  if (has_data) {
    if (t.is_none() || y.is_none()) throw py::value_error(function + ": data need both t= and y=");
    in.t = to_doubles(t, "t");
    in.y = to_doubles(y, "y");
    return in;
  }
  if (num.is_none() || den.is_none()) throw py::value_error(function + ": a model needs both num and den");
  TransferFunction g{to_doubles(num, "num"), to_doubles(den, "den")};
  // stepinfo(t, y) written positionally would read a response as a transfer function of degree
  // thousands; say so instead of computing with it.
  if (g.num.size() == g.den.size() && g.num.size() > 32) {
    throw py::value_error(function + "(num, den) with " + std::to_string(g.num.size()) +
                          " coefficients each: for sampled data write " + function + "(t=..., y=...)");
  }
  in.model = std::move(g);
  return in;
}

StepInfo stepinfo_of(const MetricInput& in, std::optional<double> ts_s, std::optional<double> y_final,
                     std::optional<double> y_init, const StepInfoOptions& options) {
  if (in.model) {
    if (y_final || y_init) throw std::invalid_argument("y_final/y_init apply to data (t=, y=) only");
    return ts_s ? stepinfo_discrete(*in.model, *ts_s, options) : stepinfo(*in.model, options);
  }
  if (ts_s) throw std::invalid_argument("ts applies to a model (num, den), not to data, whose times are t");
  return stepinfo(in.t, in.y, y_final, y_init, options);
}

LsimInfo lsiminfo_of(const MetricInput& in, std::optional<double> ts_s, std::optional<double> y_final,
                     std::optional<double> y_init, double settling_threshold) {
  if (in.model) {
    if (y_final || y_init) throw std::invalid_argument("y_final/y_init apply to data (t=, y=) only");
    return lsiminfo_impulse(*in.model, ts_s.value_or(0.0), settling_threshold);
  }
  if (ts_s) throw std::invalid_argument("ts applies to a model (num, den), not to data, whose times are t");
  return lsiminfo(in.t, in.y, y_final, y_init, settling_threshold);
}

}  // namespace

namespace {

void bind_trim_linearize(py::module_& m) {
  m.def("trim",
        [](const py::object& config) {
          const app::Config c = config_argument(config);
          nlohmann::json j;
          {
            py::gil_scoped_release release;
            j = app::trim_report_json(c);
          }
          return to_python(j);
        },
        py::arg("config") = py::none(),
        "The operating point as a dict: the numbers of `activeaero trim --json` (alpha_rad, torque_N_m, "
        "downforce_N, drag_N, normal_force_N, traction_N, ..., the report's published values, and the traction "
        "capacity as \"capacity\").");

  py::class_<LinearizationResult>(m, "Linearization",
                                  "What linearize returns: `activeaero linearize --json` as NumPy arrays.")
      .def_readonly("A", &LinearizationResult::A)
      .def_readonly("B", &LinearizationResult::B)
      .def_readonly("C", &LinearizationResult::C)
      .def_readonly("D", &LinearizationResult::D)
      .def_readonly("state_names", &LinearizationResult::state_names)
      .def_readonly("input_names", &LinearizationResult::input_names)
      .def_readonly("output_names", &LinearizationResult::output_names)
      .def_readonly("num", &LinearizationResult::num, "G(s) = dF_f/tau~ numerator, highest power first")
      .def_readonly("den", &LinearizationResult::den, "G(s) denominator, monic, highest power first")
      .def_readonly("poles", &LinearizationResult::poles)
      .def_readonly("zeros", &LinearizationResult::zeros)
      .def_readonly("dc_gain", &LinearizationResult::dc_gain)
      .def_readonly("equilibrium_residual", &LinearizationResult::equilibrium_residual)
      .def_readonly("x0", &LinearizationResult::x0)
      .def_readonly("torque_N_m", &LinearizationResult::torque_N_m)
      .def_readonly("closed_loop", &LinearizationResult::closed_loop)
      .def_readonly("closed_form", &LinearizationResult::closed_form)
      .def("to_dict", [](const LinearizationResult& r) { return r.json; }, "`activeaero linearize --json` as a dict.")
      .def("__repr__", [](const LinearizationResult& r) {
        return "Linearization(states=" + py::repr(r.state_names).cast<std::string>() +
               ", poles=" + py::repr(r.poles).cast<std::string>() + ")";
      });

  m.def("linearize",
        [](const py::object& config) {
          const app::Config c = config_argument(config);
          std::optional<app::LinearizationReport> report;
          {
            py::gil_scoped_release release;
            report = app::make_linearization_report(c);
          }
          return make_result(*report);
        },
        py::arg("config") = py::none(),
        "Trim, then A, B, C, D by central differences, G(s) = dF_f/tau~, its poles and zeros, and in closed "
        "loop the controller and T(s): `activeaero linearize --json` as a Linearization.");

}

void bind_metrics(py::module_& m) {
  m.def("stepinfo",
        [](const py::object& num, const py::object& den, const py::object& t, const py::object& y,
           std::optional<double> y_final, std::optional<double> y_init, std::optional<double> ts,
           std::pair<double, double> rise_limits, double settling_threshold) {
          const StepInfoOptions options = metric_options(rise_limits, settling_threshold);
          const MetricInput in = metric_input(num, den, t, y, "stepinfo");
          StepInfo info{};
          {
            py::gil_scoped_release release;
            info = stepinfo_of(in, ts, y_final, y_init, options);
          }
          return fields_dict(stepinfo_fields(info));
        },
        py::arg("num") = py::none(), py::arg("den") = py::none(), py::kw_only(), py::arg("t") = py::none(),
        py::arg("y") = py::none(), py::arg("y_final") = py::none(), py::arg("y_init") = py::none(),
        py::arg("ts") = py::none(), py::arg("rise_limits") = std::pair<double, double>(0.1, 0.9),
        py::arg("settling_threshold") = 0.02,
        R"doc(MATLAB stepinfo, as `activeaero lti stepinfo`: a dict with MATLAB's field names (RiseTime,
TransientTime, SettlingTime, SettlingMin, SettlingMax, Overshoot, Undershoot, Peak, PeakTime) and
SteadyStateValue; an undefined metric is nan, an unbounded one inf.

    stepinfo(num, den)              a transfer function (MATLAB order, highest power first), exact
    stepinfo(num, den, ts=0.01)     ... in z, sample time ts [s]
    stepinfo(t=t, y=y)              a logged response; y_final (default: last sample), y_init (default 0))doc");

  m.def("lsiminfo",
        [](const py::object& num, const py::object& den, const py::object& t, const py::object& y,
           std::optional<double> y_final, std::optional<double> y_init, std::optional<double> ts,
           double settling_threshold) {
          const MetricInput in = metric_input(num, den, t, y, "lsiminfo");
          LsimInfo info{};
          {
            py::gil_scoped_release release;
            info = lsiminfo_of(in, ts, y_final, y_init, settling_threshold);
          }
          return fields_dict(lsiminfo_fields(info));
        },
        py::arg("num") = py::none(), py::arg("den") = py::none(), py::kw_only(), py::arg("t") = py::none(),
        py::arg("y") = py::none(), py::arg("y_final") = py::none(), py::arg("y_init") = py::none(),
        py::arg("ts") = py::none(), py::arg("settling_threshold") = 0.02,
        R"doc(MATLAB lsiminfo, as `activeaero lti lsiminfo`: a dict (TransientTime, SettlingTime, Min, MinTime,
Max, MaxTime) of a model's impulse response, lsiminfo(num, den[, ts=]), or of data, lsiminfo(t=, y=).)doc");
}

}  // namespace

void bind_analysis(py::module_& m) {
  bind_trim_linearize(m);
  bind_metrics(m);
}

}  // namespace aero::python
