#pragma once
// What the compiled module's source files share (python/module.cpp, python/env.cpp).
#include <pybind11/pybind11.h>

#include <lfmcts/highway/highway.hpp>
#include <string>

namespace lfmcts::python {

namespace py = pybind11;
namespace hw = lfmcts::highway;

/// A Python configuration (a dict, or None for the defaults) as a JSON document, by Python's
/// json module; then checked as the binary checks a --config file.
inline hw::HighwayConfig resolve_config(const py::object& config) {
  nlohmann::ordered_json document = nlohmann::ordered_json::object();
  if (!config.is_none()) {
    if (!py::isinstance<py::dict>(config))
      throw py::type_error(
          "config: expected a dict (the highway binary's JSON configuration) "
          "or None, got " +
          std::string(py::str(py::type::of(config).attr("__name__"))));
    const std::string text = py::str(py::module_::import("json").attr("dumps")(config));
    document = hw::parse_config_json(text, "config");
  }
  hw::HighwayConfig c = hw::parse_config(document);
  hw::resolve(c, hw::planner_registry());
  return c;
}

/// A JSON document as Python objects, by Python's json module.
inline py::object to_python(const nlohmann::ordered_json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

/// Adds HighwayParallelEnv's and HighwayEnv's compiled core, _Environment (python/env.cpp).
void bind_environments(py::module_& m);

}  // namespace lfmcts::python
