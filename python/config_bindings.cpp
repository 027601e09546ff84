// activeaero.Config: the driver's configuration (apps/config.hpp), set from Python values and
// checked by the same descriptors as `-c FILE` and `--set KEY=VALUE`.
#include "bindings.hpp"

#include "aero/core/parameter.hpp"

#include <pybind11/stl.h>

#include <fstream>
#include <sstream>

namespace aero::python {
namespace {

using app::Config;

/// A Python value as the ParameterValue of its type (bool before int: bool is an int in Python);
/// whether the key takes that type is set_value's check, as it is --set's.
ParameterValue parameter_value(const std::string& key, const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::float_>(value)) return value.cast<double>();
  if (PyIndex_Check(value.ptr())) return value.cast<long>();  // int, numpy integers
  if (py::hasattr(value, "__float__")) return py::float_(py::reinterpret_borrow<py::object>(value)).cast<double>();
  if (py::isinstance<py::dict>(value)) {
    NamedNumbers table;
    for (const auto& [name, x] : value.cast<py::dict>()) {
      const std::string entry = key + "." + py::str(name).cast<std::string>();
      if (py::isinstance<py::bool_>(x) || !py::hasattr(x, "__float__")) {
        throw app::ConfigError(entry + " = " + py::repr(x).cast<std::string>() + ": expected a number");
      }
      table.emplace_back(py::str(name).cast<std::string>(), py::float_(py::reinterpret_borrow<py::object>(x)).cast<double>());
    }
    return table;
  }
  if (py::isinstance<py::sequence>(value)) {  // a matrix: a sequence of rows (lists, tuples, a 2-D array)
    NumberMatrix rows;
    for (const auto& row : value.cast<py::sequence>()) {
      if (!py::isinstance<py::sequence>(row) || py::isinstance<py::str>(row)) {
        throw app::ConfigError(key + " = " + py::repr(value).cast<std::string>() + ": expected a sequence of rows");
      }
      std::vector<double> numbers;
      for (const auto& x : row.cast<py::sequence>()) {
        if (py::isinstance<py::bool_>(x) || !py::hasattr(x, "__float__")) {
          throw app::ConfigError(key + " = " + py::repr(value).cast<std::string>() + ": expected numbers");
        }
        numbers.push_back(py::float_(py::reinterpret_borrow<py::object>(x)).cast<double>());
      }
      rows.push_back(std::move(numbers));
    }
    return rows;
  }
  throw app::ConfigError(key + " = " + py::repr(value).cast<std::string>() +
                         ": expected a number, a string, true/false, a table of numbers or a matrix");
}

py::object python_value(const ParameterValue& value) {
  return std::visit(
      [](const auto& x) -> py::object {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, NamedNumbers>) {
          py::dict table;
          for (const auto& [name, number] : x) table[py::str(name)] = number;
          return table;
        } else {
          return py::cast(x);
        }
      },
      value);
}

bool is_descriptor_key(const std::string& key) {
  for (const auto& d : app::config_descriptors()) {
    if (d.key == key) return true;
  }
  return false;
}

/// Applies {"vehicle": {"speed_m_per_s": 45}}, {"vehicle.speed_m_per_s": 45} or a mix of both:
/// a mapping is descended into until its dotted path is a key (solver.atol_per_state keeps its table).
void apply_mapping(Config& config, const py::handle& mapping, const std::string& prefix) {
  for (const auto& [name, value] : py::reinterpret_borrow<py::dict>(mapping)) {
    const std::string key = prefix + py::str(name).cast<std::string>();
    if (py::isinstance<py::dict>(value) && !is_descriptor_key(key)) {
      apply_mapping(config, value, key + ".");
    } else {
      app::set_value(config, key, parameter_value(key, value));
    }
  }
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw app::ConfigError("cannot read config file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Config make_config(const py::object& source, const py::kwargs& overrides) {
  Config config;
  if (py::isinstance<py::dict>(source)) {
    apply_mapping(config, source, "");
  } else if (py::isinstance<Config>(source)) {
    config = source.cast<const Config&>();
  } else if (!source.is_none()) {
    // A path: str or os.PathLike.
    const std::string path = py::str(py::module_::import("os").attr("fspath")(source)).cast<std::string>();
    app::apply_toml(config, read_text(path), path);
  }
  apply_mapping(config, overrides, "");
  app::validate_config(config);
  return config;
}

/// "Config({'vehicle.speed_m_per_s': 45.0})": the keys that differ from the defaults.
std::string repr(const Config& config) {
  const Config defaults;
  py::dict changed;
  for (const auto& d : app::config_descriptors()) {
    const ParameterValue value = d.get(config);
    if (toml_text(value) != toml_text(d.get(defaults))) changed[py::str(d.key)] = python_value(value);
  }
  return "Config(" + (py::len(changed) == 0 ? std::string() : py::repr(changed).cast<std::string>()) + ")";
}

}  // namespace

void bind_config(py::module_& m) {
  py::class_<Config>(m, "Config", R"doc(
The configuration of a run: every key of `activeaero config show`, checked as the CLI checks it.

    Config()                                   the embedded defaults (the report's parameters)
    Config("my.toml")                          a TOML file on top of the defaults (str or path)
    Config({"vehicle": {"speed_m_per_s": 45}})  a nested dict (or dotted keys in a dict)
    Config(**{"vehicle.speed_m_per_s": 45})    dotted keys as keyword arguments (after the source)
    Config(aero={"model": "stall"})            a section as a keyword argument

A bad key or value raises activeaero.ConfigError (a ValueError) naming the key, the value and
what is allowed; the checks across keys (stop order, output grid, ...) run when the Config is made
and again when it is used.)doc")
      .def(py::init(&make_config), py::arg("source") = py::none(), "See the class documentation.")
      .def_static("from_toml",
                  [](const std::string& text) {
                    Config config;
                    app::apply_toml(config, text, "<toml>");
                    app::validate_config(config);
                    return config;
                  },
                  py::arg("text"), "A Config from TOML text (as to_toml writes it), on top of the defaults.")
      .def("set", [](Config& c, const std::string& key, const py::object& value) {
             app::set_value(c, key, parameter_value(key, value));
           },
           py::arg("key"), py::arg("value"),
           "Sets one key, e.g. cfg.set('aero.model', 'stall'); ConfigError (ValueError) if the key or value is bad.")
      .def("get", [](const Config& c, const std::string& key) { return python_value(app::get_value(c, key)); },
           py::arg("key"), "The value of one key.")
      .def("__getitem__", [](const Config& c, const std::string& key) { return python_value(app::get_value(c, key)); })
      .def("__setitem__", [](Config& c, const std::string& key, const py::object& value) {
        app::set_value(c, key, parameter_value(key, value));
      })
      .def("validate", &app::validate_config, "Runs the checks across keys (ConfigError if one fails).")
      .def("to_toml", &app::to_toml, "The full configuration as TOML (what `activeaero config show` prints).")
      .def("to_dict", [](const Config& c) { return to_python(app::to_json(c)); },
           "The configuration as a nested dict by section (summary.json's config echo).")
      .def_static("keys", [] {
                    std::vector<std::string> keys;
                    for (const auto& d : app::config_descriptors()) keys.push_back(d.key);
                    return keys;
                  },
                  "Every key, in `config show` order.")
      .def("copy", [](const Config& c) { return c; })
      .def("__copy__", [](const Config& c) { return c; })
      .def("__deepcopy__", [](const Config& c, const py::dict&) { return c; })
      .def("__eq__", [](const Config& a, const Config& b) { return app::to_toml(a) == app::to_toml(b); })
      .def("__repr__", &repr)
      .def(py::pickle([](const Config& c) { return app::to_toml(c); },
                      [](const std::string& text) {
                        Config config;
                        app::apply_toml(config, text, "<pickle>");
                        return config;
                      }));
  // A Config is equal by value and mutable, so it is not hashable.
  m.attr("Config").attr("__hash__") = py::none();
}

}  // namespace aero::python
