// The compiled part of the Python package lfmcts (docs/python.md): lfmcts._lfmcts.
//
//   run(config=None)          one whole highway run in memory, its summary (summary.json's)
//   config_keys()             every configuration key, as docs/highway.md lists them
//   Planner(config=None)      one decision for a scene given as numpy arrays
//   load_dataset(path)        a training dataset (highway --record) as numpy arrays
//
// Configurations are the highway binary's JSON documents as Python dicts, checked by the same
// code (parse_config, resolve): a bad key or value is a ValueError with the binary's message.
// The GIL is released while the simulator and the planners run.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <lfmcts/highway/highway.hpp>
#include <lfmcts/nn/dataset.hpp>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"

#ifndef LFMCTS_HAVE_ZLIB
#define LFMCTS_HAVE_ZLIB 0
#endif
#if LFMCTS_HAVE_ZLIB
#include <lfmcts/highway/gzip_stream.hpp>
#include <lfmcts/nn/dataset_gz.hpp>
#endif

namespace py = pybind11;
namespace hw = lfmcts::highway;
namespace lf = lfmcts::lanefree;
using lfmcts::python::resolve_config;
using lfmcts::python::to_python;

namespace {

py::dict run(const py::object& config, const std::optional<std::string>& out_dir) {
  const hw::HighwayConfig c = resolve_config(config);
  (void)hw::make_checked_planner(hw::planner_registry(), c.planner);
  hw::RunOptions options;
  if (out_dir) options.out_dir = *out_dir;
#if LFMCTS_HAVE_ZLIB
  options.gzip_sink = hw::gzip_sink;
#endif
  hw::RunResult result;
  {
    py::gil_scoped_release release;
    result = hw::run_highway(c, hw::planner_registry(), options);
  }
  nlohmann::ordered_json j = hw::summary_json(result.metrics, c);
  j["complete"] = true;  // as summary.json says of a run that went to its end
  return to_python(j);
}

/// Reads one vehicle from a row of 7 values: px, py, vx, vy, desired_speed, length, width.
lf::Vehicle vehicle_from(const double* v, std::uint32_t id, const std::string& what) {
  const char* names[] = {"px", "py", "vx", "vy", "desired_speed", "length", "width"};
  for (int k = 0; k < 7; ++k)
    if (!std::isfinite(v[k]))
      throw py::value_error(what + ": " + names[k] + " = " + std::to_string(v[k]) +
                            ": allowed a finite number");
  if (v[2] < 0.0)
    throw py::value_error(what + ": vx = " + std::to_string(v[2]) + ": allowed >= 0 m/s");
  for (int k = 5; k < 7; ++k)
    if (!(v[k] > 0.0))
      throw py::value_error(what + ": " + names[k] + " = " + std::to_string(v[k]) +
                            ": allowed > 0 m");
  lf::Vehicle out;
  out.px_m = v[0];
  out.py_m = v[1];
  out.vx_mps = v[2];
  out.vy_mps = v[3];
  out.desired_speed_mps = v[4];
  out.length_m = v[5];
  out.width_m = v[6];
  out.id = id;
  return out;
}

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// One decision for a scene: the configured planner kind (the highway's registry), on the
/// configured road.
class PyPlanner {
 public:
  explicit PyPlanner(const py::object& config)
      : config_(resolve_config(config)),
        planner_(hw::make_checked_planner(hw::planner_registry(), config_.planner)) {}

  py::dict decide(const DoubleArray& ego, const DoubleArray& others, std::uint64_t seed) {
    if (ego.ndim() != 1 || ego.shape(0) != 7)
      throw py::value_error(
          "ego: expected 7 values [px, py, vx, vy, desired_speed, length, width]");
    if (!(others.size() == 0 || (others.ndim() == 2 && others.shape(1) == 7)))
      throw py::value_error(
          "others: expected an (n, 7) array of rows [px, py, vx, vy, desired_speed, length, "
          "width]");
    lf::Scene scene;
    scene.ego = vehicle_from(ego.data(), 0, "ego");
    const std::size_t n = others.size() == 0 ? 0 : static_cast<std::size_t>(others.shape(0));
    neighbours_.clear();
    for (std::size_t i = 0; i < n; ++i)
      neighbours_.push_back(vehicle_from(others.data() + 7 * i, static_cast<std::uint32_t>(i + 1),
                                         "others[" + std::to_string(i) + "]"));
    scene.neighbours = neighbours_;
    scene.road = config_.simulation.road;
    hw::AgentDecision d;
    std::vector<lfmcts::ChildStatistics> children;
    {
      py::gil_scoped_release release;
      lfmcts::DefaultRng rng(seed);
      std::unique_ptr<hw::AgentMemory> memory;  // a fresh one: no tree from an earlier call
      d = planner_->uses_memory() ? planner_->decide_with_memory(scene, rng, memory)
                                  : planner_->decide(scene, rng);
      if (d.search) children = d.search->children;
    }
    py::list kids;
    for (const lfmcts::ChildStatistics& ch : children)
      kids.append(py::dict(py::arg("action") = static_cast<int>(ch.action),
                           py::arg("visits") = ch.visits, py::arg("q") = ch.q,
                           py::arg("prior") = ch.prior, py::arg("legal") = ch.legal));
    return py::dict(py::arg("action") = d.action, py::arg("ax_mps2") = d.ax_mps2,
                    py::arg("ay_mps2") = d.ay_mps2, py::arg("children") = kids);
  }

  const std::string& kind() const noexcept { return config_.planner.kind; }
  py::object config() const { return to_python(hw::to_json(config_)); }

 private:
  hw::HighwayConfig config_;
  std::unique_ptr<hw::AgentPlanner> planner_;
  std::vector<lf::Vehicle> neighbours_;
};

/// A column-major rows x n matrix as an (n, rows) numpy array over the same memory, which
/// `owner` keeps alive.
py::array_t<float> records_view(const Eigen::MatrixXf& m, const py::object& owner) {
  const auto rows = static_cast<py::ssize_t>(m.rows());
  return py::array_t<float>(
      {static_cast<py::ssize_t>(m.cols()), rows},
      {rows * static_cast<py::ssize_t>(sizeof(float)), static_cast<py::ssize_t>(sizeof(float))},
      m.data(), owner);
}

py::dict load_dataset(const std::string& path) {
  auto data = std::make_unique<lfmcts::nn::Dataset>();
  {
    py::gil_scoped_release release;
#if LFMCTS_HAVE_ZLIB
    *data = lfmcts::nn::read_dataset_any(path);
#else
    *data = lfmcts::nn::read_dataset(path);
#endif
  }
  const lfmcts::nn::Dataset& d = *data;
  py::array_t<std::int32_t> actions(static_cast<py::ssize_t>(d.actions.size()));
  for (std::size_t i = 0; i < d.actions.size(); ++i)
    actions.mutable_at(static_cast<py::ssize_t>(i)) = d.actions[i];
  const py::capsule owner(data.release(),
                          [](void* p) { delete static_cast<lfmcts::nn::Dataset*>(p); });
  py::dict out;
  out["features"] = records_view(d.features, owner);
  out["actions"] = actions;
  out["visits"] = records_view(d.visits, owner);
  if (d.has_values()) {
    out["q"] = records_view(d.q, owner);
    out["values"] =
        py::array_t<float>({static_cast<py::ssize_t>(d.values.size())},
                           {static_cast<py::ssize_t>(sizeof(float))}, d.values.data(), owner);
  }
  out["config"] = d.config_json;
  return out;
}

}  // namespace

PYBIND11_MODULE(_lfmcts, m) {
  lfmcts::python::bind_environments(m);
  m.doc() = "lane-free MCTS and the open-highway simulator (docs/python.md)";
  m.attr("__version__") = lfmcts::version_string;
  m.attr("feature_count") = lf::feature_count;
  m.attr("action_count") = lf::action_count;
  py::register_exception<lfmcts::nn::DatasetError>(m, "DatasetError", PyExc_ValueError);

  m.def("run", &run, py::arg("config") = py::none(), py::kw_only(), py::arg("out_dir") = py::none(),
        "Runs the highway simulator for one whole configuration (a dict of the highway "
        "binary's JSON keys, or None for the defaults) and returns summary.json's content as a "
        "dict. Writes no files unless out_dir is given (then summary.json, trips.csv and what "
        "the output keys ask for, as highway --out).");
  m.def("config_keys", &hw::config_keys, "Every configuration key, as section.key.");
  py::class_<PyPlanner>(m, "Planner",
                        "One decision for a scene, by the configured planner kind (planner.kind) "
                        "on the configured road (road.length_m, road.width_m).")
      .def(py::init<const py::object&>(), py::arg("config") = py::none())
      .def("decide", &PyPlanner::decide, py::arg("ego"),
           py::arg("others") = DoubleArray(std::vector<py::ssize_t>{0, 7}), py::arg("seed") = 0,
           "ego: [px, py, vx, vy, desired_speed, length, width] (m, m/s); others: an (n, 7) "
           "array of such rows. Returns a dict: action (index of lanefree::action_table, -1 "
           "when not discrete), ax_mps2, ay_mps2 and children (action, visits, q, prior, legal "
           "of each root action; empty for planners that do not search).")
      .def_property_readonly("kind", &PyPlanner::kind)
      .def_property_readonly("config", &PyPlanner::config,
                             "the effective configuration, every key present");
  m.def("load_dataset", &load_dataset, py::arg("path"),
        "Reads a dataset file (highway --record FILE, .gz too) into numpy arrays: features "
        "(n, 62) float32, actions (n,) int32, visits (n, 15) float32, with version 2 files q "
        "(n, 15) and values (n,) too, and config (the JSON text of the run that made it).");
}
