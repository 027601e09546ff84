// PYBIND11_MODULE(activeaero): the module's docstring, its exception classes and the bindings
// of config_bindings.cpp, analysis_bindings.cpp and simulation_bindings.cpp.
#include "bindings.hpp"

#include "aero/core/integrator.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#ifndef AERO_VERSION
#define AERO_VERSION "unknown"
#endif

namespace aero::python {

app::Config config_argument(const py::object& config) {
  if (!config.is_none() && !py::isinstance<app::Config>(config)) {
    throw py::type_error("config: expected an activeaero.Config or None, got " + py::repr(config).cast<std::string>());
  }
  app::Config copy = config.is_none() ? app::Config{} : config.cast<const app::Config&>();
  app::validate_config(copy);
  return copy;
}

py::object to_python(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

py::object to_numpy(const std::vector<double>& values) {
  py::array_t<double> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

std::vector<double> to_doubles(const py::handle& values, const std::string& what) {
  try {
    const auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
    if (!array || array.ndim() != 1) throw py::value_error();
    return {array.data(), array.data() + array.size()};
  } catch (const py::error_already_set&) {
  } catch (const py::value_error&) {
  }
  throw py::value_error(what + ": expected a one-dimensional sequence of numbers, got " +
                        py::repr(values).cast<std::string>());
}

namespace {

/// activeaero.IntegrationError(RuntimeError): the message, and t [s], h [s], flag, solver.
void register_integration_error(py::module_& m) {
  // Created once and never freed: the interpreter owns the class for the module's lifetime.
  static PyObject* type = PyErr_NewExceptionWithDoc(
      "activeaero.IntegrationError",
      "The integrator could not go on. Attributes: t (time reached [s]), h (step size attempted [s]), "
      "flag (the back end's return code name, e.g. CV_TOO_MUCH_WORK), solver, message (the back end's words).",
      PyExc_RuntimeError, nullptr);
  m.add_object("IntegrationError", py::handle(type).inc_ref());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const IntegrationError& e) {
      py::object error = py::reinterpret_steal<py::object>(PyObject_CallFunction(type, "s", e.what()));
      if (!error) return;  // the Python error raised by the call stands
      const IntegrationFailure& f = e.failure();
      error.attr("t") = f.t;
      error.attr("h") = f.h;
      error.attr("flag") = f.flag;
      error.attr("message") = f.message;
      error.attr("solver") = std::string(e.what()).substr(0, std::string(e.what()).find(' '));
      PyErr_SetObject(type, error.ptr());
    }
  });
}

}  // namespace

}  // namespace aero::python

PYBIND11_MODULE(activeaero, m) {
  namespace py = pybind11;
  m.doc() =
      "ActiveAero from Python: configurations validated like the CLI's, trim, linearisation, the closed-loop "
      "simulation of the nonlinear plant and its linearisation (pandas DataFrame of timeseries.csv), MATLAB "
      "stepinfo/lsiminfo and the integrators' work-precision study. See docs/python.md.";
  m.attr("__version__") = AERO_VERSION;
  // Bad configuration: a ValueError subclass, so `except ValueError` catches it.
  py::register_exception<aero::app::ConfigError>(m, "ConfigError", PyExc_ValueError);
  aero::python::register_integration_error(m);
  aero::python::bind_config(m);
  aero::python::bind_analysis(m);
  aero::python::bind_simulation(m);
  aero::python::bind_lti(m);
}
