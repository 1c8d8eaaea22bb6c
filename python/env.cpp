// The compiled core of lfmcts.HighwayParallelEnv and lfmcts.HighwayEnv (python/lfmcts/env.py):
// _Environment, over lfmcts::highway::Environment (environment.hpp). The dicts of a step are
// built here, keyed by the agents' names "veh_<id>", with one numpy array per step for the
// observations (each agent's observation a row view of it): no Python loop per vehicle. The
// GIL is released while the simulator and the planners run.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <lfmcts/highway/environment.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common.hpp"

#ifndef LFMCTS_HAVE_ZLIB
#define LFMCTS_HAVE_ZLIB 0
#endif
#if LFMCTS_HAVE_ZLIB
#include <lfmcts/highway/gzip_stream.hpp>
#endif

namespace lfmcts::python {
namespace {

namespace lf = lfmcts::lanefree;

py::str name_of(std::uint32_t id) {
  return py::str("veh_" + std::to_string(id));
}

/// A vehicle as the 7 values [px, py, vx, vy, desired_speed, length, width].
void write_vehicle(const lf::Vehicle& v, double* out) {
  out[0] = v.px_m;
  out[1] = v.py_m;
  out[2] = v.vx_mps;
  out[3] = v.vy_mps;
  out[4] = v.desired_speed_mps;
  out[5] = v.length_m;
  out[6] = v.width_m;
}

class PyEnvironment {
 public:
  PyEnvironment(const py::object& config, const std::optional<std::string>& out_dir)
      : env_(checked(resolve_config(config)), hw::planner_registry()), out_dir_(out_dir) {
    if (out_dir_)
      hw::RunOutputs::check(env_.config(), outputs_in(*out_dir_));  // gzip without zlib: here
    else if (env_.config().output.dataset)
      throw py::value_error(
          "output.dataset = true needs out_dir (the environments write files only into a "
          "folder: out_dir/episode_<k>/dataset.csv)");
  }

  /// A new run; with an output folder, its files go to <out_dir>/episode_<k>, k = 0, 1, ...
  /// the runs of this environment.
  void reset(std::uint64_t seed) {
    std::optional<hw::RunOptions> outputs;
    if (out_dir_)
      outputs =
          outputs_in(std::filesystem::path(*out_dir_) / ("episode_" + std::to_string(episodes_)));
    {
      py::gil_scoped_release release;
      env_.reset(seed, outputs);
    }
    ++episodes_;
  }

  /// Ends the current run: with an output folder, a run cut short leaves its incomplete
  /// summary.json (as the next reset would).
  void close() {
    env_.close();
    names_.clear();
  }
  void warm_up(double t_s) {
    py::gil_scoped_release release;
    env_.warm_up(t_s);
  }
  std::uint32_t place(double x, double y, double vx, double desired, double length, double width,
                      double clearance) {
    lf::Vehicle v;
    v.px_m = x;
    v.py_m = y;
    v.vx_mps = vx;
    v.desired_speed_mps = desired;
    v.length_m = length;
    v.width_m = width;
    return env_.place(v, hw::Controller::constant, clearance);  // bad values: ValueError
  }

  /// Begins the first step: (observations, infos) of the agents that act in it.
  py::tuple begin(bool neighbours) {
    neighbours_ = neighbours;
    {
      py::gil_scoped_release release;
      env_.begin();
    }
    name_agents();
    const py::array_t<float> obs = observation_array();
    py::dict observations, infos;
    for (std::size_t k = 0; k < names_.size(); ++k) {
      observations[names_[k]] = row(obs, k);
      infos[names_[k]] = agent_info(k);
    }
    return py::make_tuple(observations, infos);
  }

  /// One step. `actions`: a dict {name: action or None}, or a sequence aligned with agents()
  /// (None or -1: the vehicle's own controller drives it).
  py::tuple step(const py::object& actions) {
    const std::vector<std::int32_t> chosen = parse_actions(actions);
    std::vector<py::str> acted;
    acted.swap(names_);
    {
      py::gil_scoped_release release;
      env_.step(chosen);
    }
    // The agents' names: those that go on keep theirs, the newcomers get one.
    names_.assign(env_.agents().size(), py::str());
    for (std::size_t k = 0; k < env_.outcomes().size(); ++k) {
      const hw::AgentOutcome& o = env_.outcomes()[k];
      if (!o.terminated && !o.truncated) names_[o.row] = acted[k];
    }
    for (std::size_t k = 0; k < names_.size(); ++k)
      if (env_.is_new(k)) names_[k] = name_of(env_.agents()[k]);
    const py::array_t<float> obs = observation_array();
    const std::span<const float> final_rows = env_.final_observations();
    const std::size_t features = env_.feature_count();
    const std::size_t ended = final_rows.size() / features;
    py::array_t<float> finals(
        {static_cast<py::ssize_t>(ended), static_cast<py::ssize_t>(features)});
    if (ended > 0) std::memcpy(finals.mutable_data(), final_rows.data(), final_rows.size_bytes());
    py::dict observations, rewards, terminations, truncations, infos;
    const std::span<const hw::AgentOutcome> outcomes = env_.outcomes();
    for (std::size_t k = 0; k < outcomes.size(); ++k) {
      const hw::AgentOutcome& o = outcomes[k];
      const py::str& name = acted[k];
      const bool gone = o.terminated || o.truncated;  // not among the agents of the next step
      observations[name] = gone ? row(finals, o.row) : row(obs, o.row);
      rewards[name] = o.reward;
      terminations[name] = o.terminated;
      truncations[name] = o.truncated;
      py::dict info = gone ? py::dict() : agent_info(o.row);
      info["action"] = o.action;
      if (gone) info["end"] = end_name(o.end);
      infos[name] = info;
    }
    for (std::size_t k = 0; k < names_.size(); ++k) {
      if (!env_.is_new(k)) continue;  // appeared in this step: in every dict, as PettingZoo's
      observations[names_[k]] = row(obs, k);
      rewards[names_[k]] = 0.0;
      terminations[names_[k]] = false;
      truncations[names_[k]] = false;
      infos[names_[k]] = agent_info(k);
    }
    return py::make_tuple(observations, rewards, terminations, truncations, infos);
  }

  py::list agents() const {
    py::list out;
    for (const py::str& n : names_) out.append(n);
    return out;
  }
  /// The agents' ids, aligned with agents().
  py::array_t<std::uint32_t> agent_ids() const {
    const std::span<const std::uint32_t> ids = env_.agents();
    py::array_t<std::uint32_t> out(static_cast<py::ssize_t>(ids.size()));
    if (!ids.empty()) std::memcpy(out.mutable_data(), ids.data(), ids.size_bytes());
    return out;
  }
  /// The observations of agents(), one row each: a fresh (n, features) array.
  py::array_t<float> observation_array() const {
    const std::span<const float> rows = env_.observations();
    const std::size_t features = env_.feature_count();
    py::array_t<float> out(
        {static_cast<py::ssize_t>(rows.size() / features), static_cast<py::ssize_t>(features)});
    if (!rows.empty()) std::memcpy(out.mutable_data(), rows.data(), rows.size_bytes());
    return out;
  }
  /// Every vehicle on the road: (n, 8) [id, px, py, vx, vy, desired_speed, length, width].
  py::array_t<double> vehicles() const {
    const auto& on_road = env_.simulator().agents();
    py::array_t<double> out({static_cast<py::ssize_t>(on_road.size()), py::ssize_t{8}});
    double* p = out.mutable_data();
    for (std::size_t i = 0; i < on_road.size(); ++i, p += 8) {
      p[0] = on_road[i].vehicle.id;
      write_vehicle(on_road[i].vehicle, p + 1);
    }
    return out;
  }
  double time_s() const { return env_.simulator().time_s(); }
  bool done() const { return env_.done(); }
  py::object summary() const {
    return to_python(hw::summary_json(env_.simulator().metrics(), env_.config()));
  }
  py::object config() const { return to_python(hw::to_json(env_.config())); }
  std::size_t capacity() const { return env_.config().simulation.capacity; }
  std::size_t feature_count() const { return env_.feature_count(); }

 private:
  static hw::HighwayConfig checked(hw::HighwayConfig c) {
    (void)hw::make_checked_planner(hw::planner_registry(), c.planner);  // a bad model: here
    return c;
  }

  static const char* end_name(hw::AgentEnd e) {
    switch (e) {
      case hw::AgentEnd::exited:
        return "exited";
      case hw::AgentEnd::removed:
        return "removed";
      case hw::AgentEnd::left:
        return "left";
      case hw::AgentEnd::none:
        break;
    }
    return "on_road";
  }

  void name_agents() {
    names_.clear();
    for (std::uint32_t id : env_.agents()) names_.push_back(name_of(id));
  }

  /// Row k of a (n, features) array, as a view of it (numpy's own a[k]: a few times cheaper
  /// than building the view through py::array).
  static py::object row(const py::array_t<float>& a, std::size_t k) {
    PyObject* view = PySequence_GetItem(a.ptr(), static_cast<Py_ssize_t>(k));
    if (view == nullptr) throw py::error_already_set();
    return py::reinterpret_steal<py::object>(view);
  }

  /// agents()[k]'s info: with the neighbours option, its own state and its neighbours' ((k, 7)
  /// rows, as Planner.decide takes them).
  py::dict agent_info(std::size_t k) {
    py::dict info;
    if (!neighbours_) return info;
    const lf::Scene s = env_.scene(k, view_);
    py::array_t<double> ego(7),
        others({static_cast<py::ssize_t>(s.neighbours.size()), py::ssize_t{7}});
    write_vehicle(s.ego, ego.mutable_data());
    for (std::size_t j = 0; j < s.neighbours.size(); ++j)
      write_vehicle(s.neighbours[j], others.mutable_data() + 7 * j);
    info["ego"] = ego;
    info["neighbours"] = others;
    return info;
  }

  std::vector<std::int32_t> parse_actions(const py::object& actions) const {
    const std::size_t n = names_.size();
    std::vector<std::int32_t> out(n, -1);
    if (actions.is_none()) return out;
    const auto value = [](const py::handle& a, const std::string& who) -> std::int32_t {
      if (a.is_none()) return -1;
      if (PyBool_Check(a.ptr()) || !(py::isinstance<py::int_>(a) || PyIndex_Check(a.ptr())))
        throw py::type_error("actions[" + who + "]: expected an int 0 .. 14 or None, got " +
                             std::string(py::str(py::type::of(a).attr("__name__"))));
      const long long v = py::int_(py::reinterpret_borrow<py::object>(a));
      if (v < -1 || v > 14)
        throw py::value_error("actions[" + who + "] = " + std::to_string(v) +
                              ": allowed 0 .. 14 (the accelerations of lfmcts' action table; 7 "
                              "is neutral), or None for the vehicle's own controller");
      return static_cast<std::int32_t>(v);
    };
    if (py::isinstance<py::dict>(actions)) {
      const py::dict d = py::reinterpret_borrow<py::dict>(actions);
      std::size_t matched = 0;
      for (std::size_t k = 0; k < n; ++k) {
        PyObject* a = PyDict_GetItemWithError(d.ptr(), names_[k].ptr());
        if (a == nullptr) {
          if (PyErr_Occurred()) throw py::error_already_set();
          continue;
        }
        ++matched;
        out[k] = value(py::handle(a), std::string(names_[k]));
      }
      if (matched < py::len(d))
        for (const auto& [key, v] : d) {
          bool known = false;
          for (const py::str& name : names_) known = known || key.equal(name);
          if (!known)
            throw py::value_error("actions: " + std::string(py::repr(key)) +
                                  " is not an agent of this step (env.agents: veh_<id> of the "
                                  "vehicles on the road)");
        }
      return out;
    }
    if (py::isinstance<py::str>(actions) || !py::isinstance<py::sequence>(actions)) {
      if (!py::hasattr(actions, "__len__") || !py::hasattr(actions, "__getitem__"))
        throw py::type_error(
            "actions: expected a dict {agent: action} or a sequence aligned with env.agents");
    }
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(actions);
    if (py::len(seq) != n)
      throw py::value_error("actions: a sequence of " + std::to_string(py::len(seq)) + " for " +
                            std::to_string(n) + " agents (env.agents)");
    for (std::size_t k = 0; k < n; ++k) out[k] = value(seq[k], std::to_string(k));
    return out;
  }

  static hw::RunOptions outputs_in(const std::filesystem::path& folder) {
    hw::RunOptions o;
    o.out_dir = folder;
#if LFMCTS_HAVE_ZLIB
    o.gzip_sink = hw::gzip_sink;
#endif
    return o;
  }

  hw::Environment env_;
  std::optional<std::string> out_dir_;
  std::uint64_t episodes_ = 0;
  std::vector<py::str> names_;
  bool neighbours_ = false;
  std::vector<lf::Vehicle> view_;
};

}  // namespace

void bind_environments(py::module_& m) {
  py::class_<PyEnvironment>(m, "_Environment",
                            "The compiled core of HighwayParallelEnv and HighwayEnv "
                            "(lfmcts/env.py): the simulator a step at a time.")
      .def(py::init<const py::object&, const std::optional<std::string>&>(),
           py::arg("config") = py::none(), py::arg("out_dir") = py::none())
      .def("reset", &PyEnvironment::reset, py::arg("seed"))
      .def("close", &PyEnvironment::close)
      .def("warm_up", &PyEnvironment::warm_up, py::arg("t_s"))
      .def("place", &PyEnvironment::place, py::arg("x_m"), py::arg("y_m"), py::arg("vx_mps"),
           py::arg("desired_speed_mps"), py::arg("length_m"), py::arg("width_m"),
           py::arg("clearance_m"))
      .def("begin", &PyEnvironment::begin, py::arg("neighbours") = false)
      .def("step", &PyEnvironment::step, py::arg("actions"))
      .def_property_readonly("agents", &PyEnvironment::agents)
      .def("agent_ids", &PyEnvironment::agent_ids)
      .def("observation_array", &PyEnvironment::observation_array)
      .def("vehicles", &PyEnvironment::vehicles)
      .def_property_readonly("time_s", &PyEnvironment::time_s)
      .def_property_readonly("done", &PyEnvironment::done)
      .def_property_readonly("capacity", &PyEnvironment::capacity)
      .def_property_readonly("feature_count", &PyEnvironment::feature_count)
      .def("summary", &PyEnvironment::summary)
      .def("config", &PyEnvironment::config);
  m.def(
      "derive_seed",
      [](std::uint64_t seed, const std::vector<std::uint64_t>& streams) {
        switch (streams.size()) {
          case 0:
            return lfmcts::derive_seed(seed);
          case 1:
            return lfmcts::derive_seed(seed, streams[0]);
          case 2:
            return lfmcts::derive_seed(seed, streams[0], streams[1]);
          case 3:
            return lfmcts::derive_seed(seed, streams[0], streams[1], streams[2]);
          default:
            throw py::value_error("derive_seed: " + std::to_string(streams.size()) +
                                  " streams: allowed 0 .. 3");
        }
      },
      py::arg("seed"), py::arg("streams"),
      "The library's seed derivation (core/random.hpp): derive_seed(seed, [a, b]) is "
      "lfmcts::derive_seed(seed, a, b). A vehicle's planner at a step draws from "
      "derive_seed(run seed, [vehicle id, step]).");
}

}  // namespace lfmcts::python
