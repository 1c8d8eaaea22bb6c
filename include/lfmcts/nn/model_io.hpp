#pragma once
/// @file model_io.hpp
/// JSON model files of the MLP ("lfmcts-mlp", versions 1 and 2). Layout (docs/nn.md has every
/// field):
///
///   { "format": "lfmcts-mlp", "version": 1,
///     "layer_sizes": [62, 512, 256, 128, 15],            // n_0 .. n_L
///     "activations": ["relu", "relu", "relu", "softmax"], // one per layer
///     "input_normalization": { "mean": [n_0 numbers], "scale": [n_0 numbers] },
///     "layers": [ { "weights": [[n_0 numbers] x n_1 rows], "bias": [n_1 numbers] }, ... ],
///     "value_head": { "weights": [[n_{L-1} numbers]], "bias": [1 number] },  // version 2, 3
///     "input_features": "boundaries",                      // version 3
///     "metadata": { ... }                                  // optional, free-form, not read
///   }
///
/// Version 2 is version 1 plus the value head (a linear 1 x n_{L-1} layer on the last hidden
/// activations). Version 3 adds "input_features", a non-empty string naming what the inputs
/// mean (the lane-free domain's "boundaries": lanefree/features.hpp), and makes the value head
/// optional. A network is written in the oldest version that holds it: 3 when it names its
/// inputs, else 2 with a value head, else 1, so older readers still read what they can. All
/// three versions are read.
/// weights[o][i] is the weight from input i to output o (row o of W). Floats are written as
/// the shortest decimal that reparses to the same double, and every float32 is exactly a double,
/// so save() then load() gives bit-identical weights.
///
/// Thread safety: the functions are reentrant; concurrent save() calls to one path are not
/// coordinated (the last rename wins, and neither leaves a half-written file).

#include <lfmcts/input.hpp>
#include <lfmcts/nn/mlp.hpp>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace lfmcts::nn {

/// A model file that cannot be read or does not describe a valid network.
class ModelFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Sizes a caller requires of a loaded model (unset: any size is accepted).
struct ModelExpectations {
  std::optional<Eigen::Index> input_size = std::nullopt;   ///< n_0, e.g. 62 features
  std::optional<Eigen::Index> output_size = std::nullopt;  ///< n_L, e.g. 15 actions
};

/// Identifier in the "format" field.
inline constexpr const char* model_format_name = "lfmcts-mlp";
/// Newest version: written by to_json() for a network that names its inputs (2 for one with a
/// value head, 1 otherwise); from_json() reads versions 1, 2 and 3.
inline constexpr int model_format_version = 3;

/// The version to_json() writes for `net`: the oldest that holds it.
inline int model_version_for(const Mlp& net) noexcept {
  if (!net.input_features().empty()) return 3;
  return net.has_value_head() ? 2 : 1;
}

namespace detail {

[[noreturn]] inline void model_error(const std::string& what) {
  throw ModelFormatError("model file: " + what);
}

inline const nlohmann::json& require(const nlohmann::json& object, const char* key,
                                     const std::string& where) {
  if (!object.is_object()) model_error(where + " must be an object, got " + object.type_name());
  const auto it = object.find(key);
  if (it == object.end())
    model_error("missing field \"" + where + (where.empty() ? "" : ".") + key + "\"");
  return *it;
}

/// A JSON value for a message: its text, cut to 60 characters (depth is bounded by the
/// pre-check, so the dump is safe; the cut keeps a message one short line).
inline std::string brief(const nlohmann::json& value) {
  std::string s = value.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

inline float read_float(const nlohmann::json& value, const std::string& where) {
  if (!value.is_number())
    model_error(where + ": expected a number, got " + std::string(value.type_name()) +
                (value.is_null() ? " (non-finite numbers are written as null)" : ""));
  const double d = value.get<double>();
  if (!std::isfinite(d)) model_error(where + ": non-finite number");
  if (std::abs(d) > static_cast<double>(std::numeric_limits<float>::max()))
    model_error(where + ": " + detail::brief(value) + " is out of the float32 range");
  return static_cast<float>(d);
}

inline const nlohmann::json& require_array(const nlohmann::json& value, std::size_t size,
                                           const std::string& where) {
  if (!value.is_array()) model_error(where + ": expected an array, got " + value.type_name());
  if (value.size() != size)
    model_error(where + ": expected " + std::to_string(size) + " entries, got " +
                std::to_string(value.size()));
  return value;
}

inline Eigen::VectorXf read_vector(const nlohmann::json& value, std::size_t size,
                                   const std::string& where) {
  require_array(value, size, where);
  Eigen::VectorXf v(static_cast<Eigen::Index>(size));
  for (std::size_t i = 0; i < size; ++i)
    v(static_cast<Eigen::Index>(i)) = read_float(value[i], where + "[" + std::to_string(i) + "]");
  return v;
}

inline nlohmann::json vector_json(const Eigen::VectorXf& v) {
  nlohmann::json array = nlohmann::json::array();
  array.get_ref<nlohmann::json::array_t&>().reserve(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) array.push_back(static_cast<double>(v(i)));
  return array;
}

}  // namespace detail

/// The model as a JSON document (format "lfmcts-mlp", version model_version_for(net)).
inline nlohmann::json to_json(const Mlp& net, const nlohmann::json& metadata = nlohmann::json()) {
  using nlohmann::json;
  json doc;
  doc["format"] = model_format_name;
  doc["version"] = model_version_for(net);
  json sizes = json::array();
  for (auto n : net.layer_sizes()) sizes.push_back(n);
  doc["layer_sizes"] = sizes;
  json activations = json::array();
  for (const auto& layer : net.layers()) activations.push_back(to_string(layer.activation));
  doc["activations"] = activations;
  doc["input_normalization"] = {{"mean", detail::vector_json(net.input_mean())},
                                {"scale", detail::vector_json(net.input_scale())}};
  json layers = json::array();
  for (const auto& layer : net.layers()) {
    json rows = json::array();
    for (Eigen::Index o = 0; o < layer.outputs(); ++o)
      rows.push_back(detail::vector_json(layer.weights.row(o).transpose()));
    layers.push_back({{"weights", std::move(rows)}, {"bias", detail::vector_json(layer.bias)}});
  }
  doc["layers"] = std::move(layers);
  if (net.has_value_head())
    doc["value_head"] = {
        {"weights",
         json::array({detail::vector_json(net.value_head().weights.row(0).transpose())})},
        {"bias", detail::vector_json(net.value_head().bias)}};
  if (!net.input_features().empty()) doc["input_features"] = net.input_features();
  if (!metadata.is_null()) doc["metadata"] = metadata;
  return doc;
}

/// Reads a model from a JSON document; throws ModelFormatError naming the field at fault.
inline Mlp from_json(const nlohmann::json& doc, const ModelExpectations& expect = {}) {
  using detail::model_error;
  using detail::require;
  if (!doc.is_object())
    model_error(std::string("top level must be an object, got ") + doc.type_name());

  const auto& format = require(doc, "format", "");
  if (!format.is_string() || format.get<std::string>() != model_format_name)
    model_error("\"format\": expected \"" + std::string(model_format_name) + "\", got " +
                detail::brief(format));
  const auto& version = require(doc, "version", "");
  if (!version.is_number_integer() || version.get<std::int64_t>() < 1 ||
      version.get<std::int64_t>() > model_format_version)
    model_error("\"version\": expected 1, 2 or 3 (the versions this build reads), got " +
                detail::brief(version));
  const std::int64_t v = version.get<std::int64_t>();
  const bool with_value = v == 2 || (v == 3 && doc.contains("value_head"));
  std::string input_features;
  if (v == 3) {
    const auto& names = require(doc, "input_features", "");
    if (!names.is_string() || names.get<std::string>().empty() ||
        names.get<std::string>().size() > 64)
      model_error("\"input_features\": expected a name of 1 to 64 characters (version 3), got " +
                  detail::brief(names));
    input_features = names.get<std::string>();
  }

  const auto& sizes_json = require(doc, "layer_sizes", "");
  if (!sizes_json.is_array() || sizes_json.size() < 2)
    model_error("\"layer_sizes\": expected an array of at least 2 sizes, got " +
                detail::brief(sizes_json));
  std::vector<std::size_t> sizes;
  for (std::size_t i = 0; i < sizes_json.size(); ++i) {
    const auto& n = sizes_json[i];
    if (!n.is_number_integer() || n.get<std::int64_t>() < 1 || n.get<std::int64_t>() > (1 << 20))
      model_error("\"layer_sizes[" + std::to_string(i) +
                  "]\": expected an integer in [1, 1048576], got " + detail::brief(n));
    sizes.push_back(n.get<std::size_t>());
  }
  const std::size_t n_layers = sizes.size() - 1;
  if (expect.input_size && static_cast<Eigen::Index>(sizes.front()) != *expect.input_size)
    model_error("input size (\"layer_sizes[0]\") is " + std::to_string(sizes.front()) +
                ", expected " + std::to_string(*expect.input_size) + " features");
  if (expect.output_size && static_cast<Eigen::Index>(sizes.back()) != *expect.output_size)
    model_error("output size (\"layer_sizes[" + std::to_string(n_layers) + "]\") is " +
                std::to_string(sizes.back()) + ", expected " + std::to_string(*expect.output_size) +
                " actions");

  const auto& activations =
      detail::require_array(require(doc, "activations", ""), n_layers, "\"activations\"");
  std::vector<Activation> acts;
  for (std::size_t l = 0; l < n_layers; ++l) {
    const bool last = l + 1 == n_layers;
    const char* expected = last ? "softmax" : "relu";
    if (!activations[l].is_string() || activations[l].get<std::string>() != expected)
      model_error("\"activations[" + std::to_string(l) + "]\": expected \"" + expected +
                  "\" (hidden layers are relu, the output softmax), got " +
                  detail::brief(activations[l]));
    acts.push_back(last ? Activation::softmax : Activation::relu);
  }

  const auto& norm = require(doc, "input_normalization", "");
  Eigen::VectorXf mean = detail::read_vector(require(norm, "mean", "input_normalization"),
                                             sizes.front(), "\"input_normalization.mean\"");
  Eigen::VectorXf scale = detail::read_vector(require(norm, "scale", "input_normalization"),
                                              sizes.front(), "\"input_normalization.scale\"");

  const auto& layers_json =
      detail::require_array(require(doc, "layers", ""), n_layers, "\"layers\"");
  std::vector<Mlp::Layer> layers(n_layers);
  for (std::size_t l = 0; l < n_layers; ++l) {
    const std::string where = "layers[" + std::to_string(l) + "]";
    const std::size_t in = sizes[l], out = sizes[l + 1];
    const auto& rows = detail::require_array(
        require(layers_json[l], "weights", where), out,
        "\"" + where + ".weights\" (rows = layer_sizes[" + std::to_string(l + 1) + "])");
    Mlp::Layer& layer = layers[l];
    layer.weights.resize(static_cast<Eigen::Index>(out), static_cast<Eigen::Index>(in));
    for (std::size_t o = 0; o < out; ++o) {
      const std::string row_where = "\"" + where + ".weights[" + std::to_string(o) + "]\"";
      detail::require_array(rows[o], in,
                            row_where + " (columns = layer_sizes[" + std::to_string(l) + "])");
      for (std::size_t i = 0; i < in; ++i)
        layer.weights(static_cast<Eigen::Index>(o), static_cast<Eigen::Index>(i)) =
            detail::read_float(rows[o][i], row_where + "[" + std::to_string(i) + "]");
    }
    layer.bias =
        detail::read_vector(require(layers_json[l], "bias", where), out, "\"" + where + ".bias\"");
    layer.activation = acts[l];
  }
  if (with_value) {
    const auto& head = require(doc, "value_head", "");
    const std::size_t hidden = sizes[n_layers - 1];
    const auto& rows =
        detail::require_array(require(head, "weights", "value_head"), 1, "\"value_head.weights\"");
    Mlp::Layer value;
    value.weights = detail::read_vector(rows[0], hidden,
                                        "\"value_head.weights[0]\" (columns = layer_sizes[" +
                                            std::to_string(n_layers - 1) + "])")
                        .transpose();
    value.bias = detail::read_vector(require(head, "bias", "value_head"), 1, "\"value_head.bias\"");
    value.activation = Activation::linear;
    try {
      Mlp net(std::move(layers), std::move(mean), std::move(scale), std::move(value));
      net.set_input_features(std::move(input_features));
      return net;
    } catch (const std::invalid_argument& e) {
      model_error(e.what());
    }
  }
  try {
    Mlp net(std::move(layers), std::move(mean), std::move(scale));
    net.set_input_features(std::move(input_features));
    return net;
  } catch (const std::invalid_argument& e) {
    model_error(e.what());  // unreachable after the checks above, kept as a backstop
  }
}

/// Writes `text` to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a half-written file. Throws std::runtime_error on I/O failure.
inline void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
  std::filesystem::path tmp = path;
  tmp += ".tmp-" + std::to_string(stamp);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot create " + tmp.string());
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw std::runtime_error("cannot write " + tmp.string());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             ec.message());
  }
}

/// Saves `net` as a JSON model file (temporary file + rename). `metadata`, if given, is stored
/// under "metadata" (e.g. the training configuration).
inline void save(const Mlp& net, const std::filesystem::path& path,
                 const nlohmann::json& metadata = nlohmann::json()) {
  write_file_atomically(path, to_json(net, metadata).dump() + "\n");
}

inline Mlp load_text(const std::string& text, const std::string& source,
                     const ModelExpectations& expect = {});

/// Loads a JSON model file; throws ModelFormatError (a std::runtime_error) naming the problem:
/// unreadable or malformed file, unknown format or version, missing field, wrong shape, sizes
/// that do not chain, non-finite number, or a size other than `expect` requires.
inline Mlp load(const std::filesystem::path& path, const ModelExpectations& expect = {}) {
  std::string text;
  if (const std::string problem =
          input::read_file_bounded(path, input::FileLimits::max_model_bytes, text);
      !problem.empty())
    throw ModelFormatError("model file " + path.string() + ": " + problem +
                           " (allowed a JSON file of at most " +
                           input::byte_text(input::FileLimits::max_model_bytes) + ")");
  return load_text(text, path.string(), expect);
}

/// Parses the text of a model file (what load() does once the file is read); `source` names it
/// in the messages.
inline Mlp load_text(const std::string& text, const std::string& source,
                     const ModelExpectations& expect) {
  // Iterative pre-check: nesting depth, duplicate keys, numbers out of range, malformed text.
  if (std::string problem = input::json_problem(text); !problem.empty()) {
    const std::string_view malformed = "malformed JSON: ";
    if (problem.rfind(malformed, 0) == 0)  // the wording model files have always used
      problem =
          std::string("malformed or truncated JSON (") + problem.substr(malformed.size()) + ")";
    else if (problem.find("out of range") != std::string::npos)
      problem = std::string("malformed or truncated JSON: ") + problem;
    throw ModelFormatError("model file " + source + ": " + problem);
  }
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range on 1e999
    throw ModelFormatError("model file " + source + ": malformed or truncated JSON (" + e.what() +
                           ")");
  }
  try {
    return from_json(doc, expect);
  } catch (const ModelFormatError& e) {
    throw ModelFormatError(source + ": " + e.what());
  }
}

}  // namespace lfmcts::nn
