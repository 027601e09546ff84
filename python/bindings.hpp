// The Python module `activeaero` (pybind11): what its translation units share.
//
// Every function copies what it needs from Python objects while it holds the GIL, releases the
// GIL while C++ runs (so Python threads can simulate side by side), and builds the Python results
// after taking it back. Results own their data (NumPy arrays, dicts, DataFrames): no Python object
// points into C++ memory that could go away.
#pragma once

#include "aero/app/config.hpp"

#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

namespace aero::python {

namespace py = pybind11;

void bind_config(py::module_& m);      ///< Config (config_bindings.cpp)
void bind_analysis(py::module_& m);    ///< trim, linearize, stepinfo, lsiminfo (analysis_bindings.cpp)
void bind_simulation(py::module_& m);  ///< simulate, work_precision, solvers (simulation_bindings.cpp)
void bind_lti(py::module_& m);         ///< margin, bode, stable_gain_intervals, analyze (lti_bindings.cpp)

/// The configuration a function argument names: an activeaero.Config, or None for the defaults.
/// Copied (the caller may change its Config in another thread) and checked across keys
/// (validate_config), so a bad combination raises ValueError before anything runs.
[[nodiscard]] app::Config config_argument(const py::object& config);

/// A JSON value as the Python objects json.loads makes of the same text (so a dict equals the
/// CLI's --json output read with json.load).
[[nodiscard]] py::object to_python(const nlohmann::json& value);

/// A 1-D float64 NumPy array holding a copy of `values`.
[[nodiscard]] py::object to_numpy(const std::vector<double>& values);

/// A sequence of numbers (list, tuple, NumPy array, pandas Series) as doubles; `what` names the
/// argument in the ValueError raised for anything else.
[[nodiscard]] std::vector<double> to_doubles(const py::handle& values, const std::string& what);

}  // namespace aero::python
