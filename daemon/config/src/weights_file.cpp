#include "mergemu/config/weights_file.hpp"

#include "json_values.hpp"
#include "mergemu/common/fnv1a.hpp"
#include "mergemu/common/number.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_archive.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"

namespace mergemu::config {

using detail::Element;
using detail::ReadFinite;
using detail::ReadVector;
using detail::Required;
using detail::VectorJson;
using nlohmann::json;

namespace {

std::vector<int> ReadWidths(const json& v, const std::string& path) {
  if (!v.is_array() || v.empty()) throw ConfigError(path, Show(v), "a non-empty array of widths");
  std::vector<int> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number_integer() || v[i].get<long>() < 1 || v[i].get<long>() > net::kMaxWidth) {
      throw ConfigError(Element(path, i), Show(v[i]),
                        "an integer in [1, " + std::to_string(net::kMaxWidth) + "]");
    }
    out.push_back(v[i].get<int>());
  }
  return out;
}

json LayersJson(const std::vector<net::DenseLayer>& layers) {
  json out = json::array();
  for (const net::DenseLayer& layer : layers) {
    json rows = json::array();
    for (Eigen::Index r = 0; r < layer.weight.rows(); ++r) {
      rows.push_back(VectorJson(layer.weight.row(r).transpose()));
    }
    out.push_back({{"weight", rows}, {"bias", VectorJson(layer.bias)}});
  }
  return out;
}

// Reads a stack of layers whose shapes the architecture fixes: inputs -> widths[0] -> ...
std::vector<net::DenseLayer> ReadLayers(const json& v, const std::string& path, int inputs,
                                        const std::vector<int>& widths) {
  if (!v.is_array() || v.size() != widths.size()) {
    throw ConfigError(path, v.is_array() ? std::to_string(v.size()) + " layers" : Show(v),
                      std::to_string(widths.size()) + " layers (from the architecture)");
  }
  std::vector<net::DenseLayer> layers;
  for (std::size_t l = 0; l < v.size(); ++l) {
    const std::string lp = Element(path, l);
    ObjectReader r(v[l], lp);
    const json& weight = Required(r, "weight", "an array of rows");
    const json& bias = Required(r, "bias", "an array of numbers");
    r.Finish();
    const std::string wp = JoinPath(lp, "weight");
    if (!weight.is_array() || static_cast<int>(weight.size()) != widths[l]) {
      throw ConfigError(wp,
                        weight.is_array() ? std::to_string(weight.size()) + " rows" : Show(weight),
                        std::to_string(widths[l]) + " rows (the layer's outputs)");
    }
    net::DenseLayer layer;
    layer.weight.resize(widths[l], inputs);
    for (std::size_t row = 0; row < weight.size(); ++row) {
      layer.weight.row(static_cast<Eigen::Index>(row)) =
          ReadVector(weight[row], Element(wp, row), inputs).transpose();
    }
    layer.bias = ReadVector(bias, JoinPath(lp, "bias"), widths[l]);
    layers.push_back(std::move(layer));
    inputs = widths[l];
  }
  return layers;
}

// Throws when two values of a trained-for field differ beyond rounding of the JSON round trip.
void Same(double trained, double now, const std::string& field) {
  constexpr double kRelative = 1e-12;
  if (std::abs(trained - now) > kRelative * std::max(std::abs(trained), std::abs(now))) {
    throw ConfigError(field, common::FormatNumber(now),
                      common::FormatNumber(trained) +
                          " as the network was trained for (retrain, or use the "
                          "config it was trained with)");
  }
}

}  // namespace

std::string ContentHash(const json& j) {
  json copy = j;
  if (copy.is_object()) copy.erase("content_hash");
  return common::Fnv1a64Text(copy.dump());
}

json ToJson(const NetFile& f) {
  const net::MuNetworkWeights& w = f.weights;
  json j;
  j["format"] = kNetFormat;
  j["version"] = kNetVersion;
  const net::Architecture& a = w.architecture;
  const bool log_spacing = a.position_input == net::PositionInput::kLogSpacing;
  const bool log_gain = a.gain_target == net::GainTarget::kLog;
  j["architecture"] = {
      {"vehicles", net::kZoneVehicles},
      {"inputs", log_spacing ? "speeds (m/s) then 0 and ln(max(s_i - spacing_offset_m, 1e-3 m))"
                             : "speeds (m/s) then positions relative to the leader (m)"},
      {"activation", "relu"},
      {"output", log_gain ? "linear, mu = mu_min (mu_max / mu_min)^y, clamped"
                          : "linear, mu = mu_min + y (mu_max - mu_min), clamped"},
      {"branch_widths", a.branch_widths},
      {"merge_widths", a.merge_widths},
      {"position_input", common::NameOf(a.position_input)},
      {"gain_target", common::NameOf(a.gain_target)},
      {"spacing_offset_m", a.spacing_offset_m}};
  j["normalisation"] = {{"input_mean", VectorJson(w.normalisation.input_mean)},
                        {"input_scale", VectorJson(w.normalisation.input_scale)},
                        {"mu_min", w.normalisation.mu_min},
                        {"mu_max", w.normalisation.mu_max}};
  j["zone_rule"] = ToJson(w.zone_rule);
  j["trained_for"] = ToJson(f.trained_for);
  j["training"] = f.training;
  j["layers"] = {{"speed_branch", LayersJson(w.speed_branch)},
                 {"position_branch", LayersJson(w.position_branch)},
                 {"merge", LayersJson(w.merge)}};
  j["content_hash"] = ContentHash(j);
  return j;
}

namespace {

// format, version and content_hash; returns the hash of the content.
std::string CheckHeader(ObjectReader& r, const json& j) {
  const json& format = Required(r, "format", "\"mergemu-mu-network\"");
  if (format != kNetFormat) {
    throw ConfigError("format", Show(format), std::string("\"") + kNetFormat + "\"");
  }
  const json& version = Required(r, "version", "an integer");
  if (!version.is_number_integer() || version.get<long>() != kNetVersion) {
    throw ConfigError("version", Show(version),
                      std::to_string(kNetVersion) + " (the version this program reads)");
  }
  const json& hash = Required(r, "content_hash", "a string");
  if (!hash.is_string()) throw ConfigError("content_hash", Show(hash), "a string");
  const std::string computed = ContentHash(j);
  if (hash.get<std::string>() != computed) {
    throw ConfigError("content_hash", Show(hash),
                      computed + ", the hash of the content (the file is corrupt or was edited)");
  }
  return computed;
}

template <NamedEnum E>
void ReadName(ObjectReader& r, const char* key, E& out) {
  const json* v = r.Find(key);
  if (v == nullptr) return;
  const std::optional<E> parsed =
      v->is_string() ? common::ValueNamed<E>(v->get<std::string>()) : std::nullopt;
  if (!parsed) throw ConfigError(r.PathOf(key), Show(*v), ExpectedNames<E>());
  out = *parsed;
}

net::Architecture ReadArchitecture(const json& v) {
  ObjectReader a(v, "architecture");
  const json& vehicles = Required(a, "vehicles", "an integer");
  if (vehicles != net::kZoneVehicles) {
    throw ConfigError("architecture.vehicles", Show(vehicles),
                      std::to_string(net::kZoneVehicles) + " (the zone size of this build)");
  }
  for (const char* descriptive : {"inputs", "activation", "output"}) {
    std::string text;
    a.Read(descriptive, text);
  }
  const json* activation = a.Find("activation");
  if (activation != nullptr && *activation != "relu") {
    throw ConfigError("architecture.activation", Show(*activation), "\"relu\"");
  }
  net::Architecture architecture;
  architecture.branch_widths =
      ReadWidths(Required(a, "branch_widths", "an array of widths"), "architecture.branch_widths");
  architecture.merge_widths =
      ReadWidths(Required(a, "merge_widths", "an array of widths"), "architecture.merge_widths");
  // Absent in files written before the encodings existed: the seed's (relative, linear).
  ReadName(a, "position_input", architecture.position_input);
  ReadName(a, "gain_target", architecture.gain_target);
  if (const json* offset = a.Find("spacing_offset_m")) {
    architecture.spacing_offset_m = ReadFinite(*offset, "architecture.spacing_offset_m");
  }
  a.Finish();
  ThrowIfInvalid(architecture.Validate(), "architecture");
  return architecture;
}

net::Normalisation ReadNormalisation(const json& v) {
  ObjectReader n(v, "normalisation");
  net::Normalisation out;
  out.input_mean =
      ReadVector(Required(n, "input_mean", "an array"), "normalisation.input_mean", net::kInputs);
  out.input_scale =
      ReadVector(Required(n, "input_scale", "an array"), "normalisation.input_scale", net::kInputs);
  out.mu_min = ReadFinite(Required(n, "mu_min", "a number"), "normalisation.mu_min");
  out.mu_max = ReadFinite(Required(n, "mu_max", "a number"), "normalisation.mu_max");
  n.Finish();
  return out;
}

// Every section required, each read strictly through its field list.
NetTrainedFor ReadTrainedFor(const json& v) {
  ObjectReader t(v, "trained_for");
  for (const char* section : {"controller", "horizon", "acceleration_bounds", "optimizer"}) {
    (void)Required(t, section, "an object");
  }
  t.Finish();
  NetTrainedFor out;
  JsonReadArchive::Read(v, "trained_for", out);
  return out;
}

void ReadLayerSection(const json& v, net::MuNetworkWeights& w) {
  ObjectReader l(v, "layers");
  const std::vector<int>& b = w.architecture.branch_widths;
  std::vector<int> merge_out = w.architecture.merge_widths;
  merge_out.push_back(1);
  w.speed_branch = ReadLayers(Required(l, "speed_branch", "an array of layers"),
                              "layers.speed_branch", net::kZoneVehicles, b);
  w.position_branch = ReadLayers(Required(l, "position_branch", "an array of layers"),
                                 "layers.position_branch", net::kZoneVehicles, b);
  w.merge = ReadLayers(Required(l, "merge", "an array of layers"), "layers.merge", 2 * b.back(),
                       merge_out);
  l.Finish();
}

}  // namespace

NetFile NetFileFromJson(const json& j) {
  ObjectReader r(j, "");
  const std::string computed = CheckHeader(r, j);
  NetFile f;
  net::MuNetworkWeights& w = f.weights;
  w.architecture = ReadArchitecture(Required(r, "architecture", "an object"));
  w.normalisation = ReadNormalisation(Required(r, "normalisation", "an object"));
  JsonReadArchive::Read(Required(r, "zone_rule", "an object"), "zone_rule", w.zone_rule);
  f.trained_for = ReadTrainedFor(Required(r, "trained_for", "an object"));
  f.training = Required(r, "training", "an object");
  if (!f.training.is_object()) throw ConfigError("training", Show(f.training), "an object");
  ReadLayerSection(Required(r, "layers", "an object"), w);
  r.Finish();
  ThrowIfInvalid(w.Validate(), "");
  if (w.normalisation.mu_min != f.trained_for.optimizer.mu_min ||
      w.normalisation.mu_max != f.trained_for.optimizer.mu_max) {
    throw ConfigError("normalisation.mu_min, mu_max",
                      common::FormatNumber(w.normalisation.mu_min) + ", " +
                          common::FormatNumber(w.normalisation.mu_max),
                      "trained_for.optimizer's mu_min, mu_max");
  }
  f.content_hash = computed;
  return f;
}

NetFile LoadNetFile(const std::string& file) {
  return ParseNetFile(ReadBoundedFile("weights file", file, kWeightsFileLimitBytes), file);
}

json ParseWeightsJson(const std::string& text, const std::string& file) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for numbers beyond double (1e999).
    throw ConfigError("weights file", file, "valid JSON (" + LibraryMessage(e.what()) + ")");
  }
}

NetFile ParseNetFile(const std::string& text, const std::string& file) {
  const json j = ParseWeightsJson(text, file);
  try {
    return NetFileFromJson(j);
  } catch (const ConfigError& e) {
    throw ConfigError(file + ": " + e.path(), e.value(), e.expected());
  }
}

void SaveNetFile(const std::string& file, const NetFile& net_file) {
  WriteFileAtomically(file, ToJson(net_file).dump(1) + "\n");
}

void CheckTrainedFor(const NetTrainedFor& t, const model::ControllerParams& c,
                     const model::HorizonOptions& h, const model::AccelBounds& b,
                     const model::OptimizerOptions& o) {
  const std::string p = "controller.";
  Same(t.controller.min_spacing_m, c.min_spacing_m, p + "min_spacing_m");
  Same(t.controller.interaction_range_m, c.interaction_range_m, p + "interaction_range_m");
  Same(t.controller.desired_speed_mps, c.desired_speed_mps, p + "desired_speed_mps");
  Same(t.controller.max_speed_mps, c.max_speed_mps, p + "max_speed_mps");
  Same(t.controller.smoothing_mps2, c.smoothing_mps2, p + "smoothing_mps2");
  Same(t.horizon.horizon_s, h.horizon_s, "horizon.horizon_s");
  Same(t.acceleration_bounds.min_mps2, b.min_mps2, "acceleration_bounds.min_mps2");
  Same(t.acceleration_bounds.max_mps2, b.max_mps2, "acceleration_bounds.max_mps2");
  Same(t.optimizer.mu_min, o.mu_min, "optimizer.mu_min");
  Same(t.optimizer.mu_max, o.mu_max, "optimizer.mu_max");
}

}  // namespace mergemu::config
