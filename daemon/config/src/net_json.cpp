#include "mergemu/config/net_json.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>

#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"

namespace mergemu::config {

using nlohmann::json;

namespace {

std::string Number(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

std::string Element(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

const json& Required(ObjectReader& r, const char* key, const char* expected) {
  const json* v = r.Find(key);
  if (v == nullptr) throw ConfigError(r.PathOf(key), "(missing)", expected);
  return *v;
}

double ReadFinite(const json& v, const std::string& path) {
  if (!v.is_number()) throw ConfigError(path, Show(v), "a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw ConfigError(path, Show(v), "a finite number");
  return d;
}

Eigen::VectorXd ReadVector(const json& v, const std::string& path, Eigen::Index expected_size) {
  if (!v.is_array()) throw ConfigError(path, Show(v), "an array of numbers");
  if (expected_size >= 0 && static_cast<Eigen::Index>(v.size()) != expected_size) {
    throw ConfigError(path, std::to_string(v.size()) + " elements",
                      std::to_string(expected_size) + " elements");
  }
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    out(static_cast<Eigen::Index>(i)) = ReadFinite(v[i], Element(path, i));
  }
  return out;
}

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

json VectorJson(const Eigen::VectorXd& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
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

json TrainedForJson(const NetTrainedFor& t) {
  return {{"controller", ToJson(t.controller)},
          {"horizon", ToJson(t.horizon)},
          {"acceleration_bounds", ToJson(t.acceleration_bounds)},
          {"optimizer", ToJson(t.optimizer)}};
}

// Throws when two values of a trained-for field differ beyond rounding of the JSON round trip.
void Same(double trained, double now, const std::string& field) {
  constexpr double kRelative = 1e-12;
  if (std::abs(trained - now) > kRelative * std::max(std::abs(trained), std::abs(now))) {
    throw ConfigError(field, Number(now),
                      Number(trained) +
                          " as the network was trained for (retrain, or use the "
                          "config it was trained with)");
  }
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

// ---- Distributions -------------------------------------------------------------------------

void FromJson(const json& j, const std::string& path, net::MergeDistribution& out) {
  ObjectReader r(j, path);
  r.Read("vehicles", out.vehicles);
  r.Read("spacing_min_m", out.spacing_min_m);
  r.Read("spacing_max_m", out.spacing_max_m);
  r.Read("speed_min_mps", out.speed_min_mps);
  r.Read("speed_max_mps", out.speed_max_mps);
  r.Read("merged_gap_min_m", out.merged_gap_min_m);
  r.Read("merged_speed_min_mps", out.merged_speed_min_mps);
  r.Read("merged_speed_max_mps", out.merged_speed_max_mps);
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

json ToJson(const net::MergeDistribution& d) {
  return {{"vehicles", d.vehicles},
          {"spacing_min_m", d.spacing_min_m},
          {"spacing_max_m", d.spacing_max_m},
          {"speed_min_mps", d.speed_min_mps},
          {"speed_max_mps", d.speed_max_mps},
          {"merged_gap_min_m", d.merged_gap_min_m},
          {"merged_speed_min_mps", d.merged_speed_min_mps},
          {"merged_speed_max_mps", d.merged_speed_max_mps}};
}

json ToJson(const net::ZoneDistribution& d) {
  if (const auto* box = std::get_if<model::BoxDistribution>(&d)) {
    json j = ToJson(*box);
    j["kind"] = "box";
    return j;
  }
  json j = ToJson(std::get<net::MergeDistribution>(d));
  j["kind"] = "merge";
  return j;
}

net::ZoneDistribution ZoneDistributionFromJson(const json& j, const std::string& path) {
  if (!j.is_object()) throw ConfigError(path, Show(j), "a JSON object");
  const auto kind = j.find("kind");
  if (kind == j.end())
    throw ConfigError(JoinPath(path, "kind"), "(missing)", "\"box\" or \"merge\"");
  json fields = j;
  fields.erase("kind");
  if (*kind == "box") {
    model::BoxDistribution box;
    FromJson(fields, path, box);
    return box;
  }
  if (*kind == "merge") {
    net::MergeDistribution merge;
    FromJson(fields, path, merge);
    return merge;
  }
  throw ConfigError(JoinPath(path, "kind"), Show(*kind), "\"box\" or \"merge\"");
}

std::map<std::string, net::ZoneDistribution> LoadDistributions(const std::string& file) {
  const std::string text =
      ReadBoundedFile("distributions file", file, kDistributionsFileLimitBytes);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw ConfigError("distributions file", file, "valid JSON (" + Excerpt(e.what()) + ")");
  }
  ObjectReader r(j, "");
  const json& version = Required(r, "version", "1");
  if (version != 1) throw ConfigError("version", Show(version), "1");
  const json& list = Required(r, "distributions", "an object of named distributions");
  if (const json* comment = r.Find("comment"); comment != nullptr && !comment->is_string()) {
    throw ConfigError("comment", Show(*comment), "a string");
  }
  r.Finish();
  if (!list.is_object() || list.empty()) {
    throw ConfigError("distributions", Show(list), "a non-empty object of named distributions");
  }
  std::map<std::string, net::ZoneDistribution> out;
  for (const auto& [name, value] : list.items()) {
    out.emplace(name, ZoneDistributionFromJson(value, "distributions." + name));
  }
  return out;
}

net::ZoneDistribution LoadDistribution(const std::string& file, const std::string& name) {
  const auto all = LoadDistributions(file);
  const auto it = all.find(name);
  if (it == all.end()) {
    std::string names;
    for (const auto& [n, d] : all) names += (names.empty() ? "" : ", ") + n;
    throw ConfigError("--distribution", name, "a distribution of " + file + " (" + names + ")");
  }
  return it->second;
}

// ---- Weights -------------------------------------------------------------------------------

std::string ContentHash(const json& j) {
  json copy = j;
  if (copy.is_object()) copy.erase("content_hash");
  // FNV-1a, 64 bits: small and dependency-free; it detects accidental corruption and edits,
  // not tampering.
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : copy.dump()) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  char text[40];
  std::snprintf(text, sizeof text, "fnv1a64:%016llx", static_cast<unsigned long long>(hash));
  return text;
}

json ToJson(const NetFile& f) {
  const net::MuNetworkWeights& w = f.weights;
  json j;
  j["format"] = kNetFormat;
  j["version"] = kNetVersion;
  j["architecture"] = {{"vehicles", net::kZoneVehicles},
                       {"inputs", "speeds (m/s) then positions relative to the leader (m)"},
                       {"activation", "relu"},
                       {"output", "linear, mu = mu_min + y (mu_max - mu_min), clamped"},
                       {"branch_widths", w.architecture.branch_widths},
                       {"merge_widths", w.architecture.merge_widths}};
  j["normalisation"] = {{"input_mean", VectorJson(w.normalisation.input_mean)},
                        {"input_scale", VectorJson(w.normalisation.input_scale)},
                        {"mu_min", w.normalisation.mu_min},
                        {"mu_max", w.normalisation.mu_max}};
  j["zone_rule"] = {{"padding_spacing_m", w.zone_rule.padding_spacing_m},
                    {"padding_speed_mps", w.zone_rule.padding_speed_mps}};
  j["trained_for"] = TrainedForJson(f.trained_for);
  j["training"] = f.training;
  j["layers"] = {{"speed_branch", LayersJson(w.speed_branch)},
                 {"position_branch", LayersJson(w.position_branch)},
                 {"merge", LayersJson(w.merge)}};
  j["content_hash"] = ContentHash(j);
  return j;
}

NetFile NetFileFromJson(const json& j) {
  ObjectReader r(j, "");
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

  NetFile f;
  net::MuNetworkWeights& w = f.weights;
  {
    ObjectReader a(Required(r, "architecture", "an object"), "architecture");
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
    w.architecture.branch_widths = ReadWidths(Required(a, "branch_widths", "an array of widths"),
                                              "architecture.branch_widths");
    w.architecture.merge_widths =
        ReadWidths(Required(a, "merge_widths", "an array of widths"), "architecture.merge_widths");
    a.Finish();
    std::string message;
    ThrowIfInvalid(w.architecture.IsValid(&message), "architecture", message);
  }
  {
    ObjectReader n(Required(r, "normalisation", "an object"), "normalisation");
    w.normalisation.input_mean =
        ReadVector(Required(n, "input_mean", "an array"), "normalisation.input_mean", net::kInputs);
    w.normalisation.input_scale = ReadVector(Required(n, "input_scale", "an array"),
                                             "normalisation.input_scale", net::kInputs);
    w.normalisation.mu_min = ReadFinite(Required(n, "mu_min", "a number"), "normalisation.mu_min");
    w.normalisation.mu_max = ReadFinite(Required(n, "mu_max", "a number"), "normalisation.mu_max");
    n.Finish();
  }
  {
    ObjectReader z(Required(r, "zone_rule", "an object"), "zone_rule");
    z.Read("padding_spacing_m", w.zone_rule.padding_spacing_m);
    z.Read("padding_speed_mps", w.zone_rule.padding_speed_mps);
    z.Finish();
  }
  {
    ObjectReader t(Required(r, "trained_for", "an object"), "trained_for");
    FromJson(Required(t, "controller", "an object"), "trained_for.controller",
             f.trained_for.controller);
    FromJson(Required(t, "horizon", "an object"), "trained_for.horizon", f.trained_for.horizon);
    FromJson(Required(t, "acceleration_bounds", "an object"), "trained_for.acceleration_bounds",
             f.trained_for.acceleration_bounds);
    FromJson(Required(t, "optimizer", "an object"), "trained_for.optimizer",
             f.trained_for.optimizer);
    t.Finish();
  }
  f.training = Required(r, "training", "an object");
  if (!f.training.is_object()) throw ConfigError("training", Show(f.training), "an object");
  {
    ObjectReader l(Required(r, "layers", "an object"), "layers");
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
  r.Finish();
  std::string message;
  ThrowIfInvalid(w.IsValid(&message), "", message);
  if (w.normalisation.mu_min != f.trained_for.optimizer.mu_min ||
      w.normalisation.mu_max != f.trained_for.optimizer.mu_max) {
    throw ConfigError("normalisation.mu_min, mu_max",
                      Number(w.normalisation.mu_min) + ", " + Number(w.normalisation.mu_max),
                      "trained_for.optimizer's mu_min, mu_max");
  }
  f.content_hash = computed;
  return f;
}

NetFile LoadNetFile(const std::string& file) {
  return ParseNetFile(ReadBoundedFile("weights file", file, kWeightsFileLimitBytes), file);
}

NetFile ParseNetFile(const std::string& text, const std::string& file) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for numbers beyond double (1e999).
    throw ConfigError("weights file", file, "valid JSON (" + Excerpt(e.what()) + ")");
  }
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

// ---- Data sets -----------------------------------------------------------------------------

DataFormat DataFormatFor(const std::string& file, const std::string& flag) {
  const std::string lower = Lower(file);
  if (EndsWith(lower, ".csv")) return DataFormat::kCsv;
  if (EndsWith(lower, ".jsonl") || EndsWith(lower, ".ndjson")) return DataFormat::kJsonLines;
  throw ConfigError(flag, file, "a file name ending in .csv, .jsonl or .ndjson");
}

namespace {

json RecordJson(const DataRecord& d) {
  return {{"index", d.index},
          {"positions", VectorJson(d.state.position_m)},
          {"speeds", VectorJson(d.state.speed_mps)},
          {"mu_star", d.mu_star},
          {"cost_star", d.cost_star},
          {"feasible", d.feasible},
          {"status", d.status},
          {"violation", std::isfinite(d.violation_mps2) ? json(d.violation_mps2) : json(nullptr)},
          {"max_accel", d.max_accel_mps2},
          {"min_accel", d.min_accel_mps2},
          {"cost_0_5", d.cost_0_5},
          {"feasible_0_5", d.feasible_0_5}};
}

DataRecord RecordFromJson(const json& j, const std::string& path) {
  ObjectReader r(j, path);
  DataRecord d;
  const json& index = Required(r, "index", "an integer >= 0");
  if (!index.is_number_unsigned())
    throw ConfigError(r.PathOf("index"), Show(index), "an integer >= 0");
  d.index = index.get<std::uint64_t>();
  d.state.position_m = ReadVector(Required(r, "positions", "an array"), r.PathOf("positions"), -1);
  d.state.speed_mps =
      ReadVector(Required(r, "speeds", "an array"), r.PathOf("speeds"), d.state.position_m.size());
  if (d.state.position_m.size() == 0) {
    throw ConfigError(r.PathOf("positions"), "[]", "at least one vehicle");
  }
  d.mu_star = ReadFinite(Required(r, "mu_star", "a number"), r.PathOf("mu_star"));
  d.cost_star = ReadFinite(Required(r, "cost_star", "a number"), r.PathOf("cost_star"));
  r.Read("feasible", d.feasible);
  r.Read("status", d.status);
  const json& violation = Required(r, "violation", "a number or null");
  d.violation_mps2 = violation.is_null() ? std::numeric_limits<double>::infinity()
                                         : ReadFinite(violation, r.PathOf("violation"));
  d.max_accel_mps2 = ReadFinite(Required(r, "max_accel", "a number"), r.PathOf("max_accel"));
  d.min_accel_mps2 = ReadFinite(Required(r, "min_accel", "a number"), r.PathOf("min_accel"));
  d.cost_0_5 = ReadFinite(Required(r, "cost_0_5", "a number"), r.PathOf("cost_0_5"));
  r.Read("feasible_0_5", d.feasible_0_5);
  r.Finish();
  return d;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::vector<std::string> CsvHeader(int n) {
  std::vector<std::string> h{"index"};
  for (int i = 0; i < n; ++i) h.push_back("x" + std::to_string(i));
  for (int i = 0; i < n; ++i) h.push_back("v" + std::to_string(i));
  for (const char* c : {"mu_star", "cost_star", "feasible", "status", "violation", "max_accel",
                        "min_accel", "cost_0_5", "feasible_0_5"}) {
    h.emplace_back(c);
  }
  return h;
}

}  // namespace

void WriteDataSet(std::ostream& out, DataFormat format, const DataSet& data) {
  if (format == DataFormat::kJsonLines) {
    out << json{{"recipe", data.recipe}}.dump() << "\n";
    for (const DataRecord& d : data.records) out << RecordJson(d).dump() << "\n";
    return;
  }
  const int n =
      data.records.empty() ? 0 : static_cast<int>(data.records[0].state.position_m.size());
  out << "# " << data.recipe.dump() << "\n";
  const std::vector<std::string> header = CsvHeader(n);
  for (std::size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
  out << "\n" << std::setprecision(17);
  for (const DataRecord& d : data.records) {
    out << d.index;
    for (int i = 0; i < n; ++i) out << "," << d.state.position_m(i);
    for (int i = 0; i < n; ++i) out << "," << d.state.speed_mps(i);
    out << "," << d.mu_star << "," << d.cost_star << "," << (d.feasible ? 1 : 0) << "," << d.status
        << "," << d.violation_mps2 << "," << d.max_accel_mps2 << "," << d.min_accel_mps2 << ","
        << d.cost_0_5 << "," << (d.feasible_0_5 ? 1 : 0) << "\n";
  }
}

DataSet ReadDataSet(const std::string& file) {
  const DataFormat format = DataFormatFor(file, "data file");
  BoundedFileStream in("data file", file, kDataFileLimitBytes);
  DataSet data;
  std::string line;
  long number = 0;
  auto where = [&] { return file + ":" + std::to_string(number); };
  auto next_line = [&] {
    const LineRead read = ReadLine(in, &line);
    if (read == LineRead::kTooLong) {
      throw ConfigError(file + ":" + std::to_string(number + 1), Excerpt(line, kQuotedLimitBytes),
                        "a line of at most " + DescribeLimit(kInputLineLimitBytes));
    }
    return read == LineRead::kLine;
  };
  if (format == DataFormat::kJsonLines) {
    while (next_line()) {
      ++number;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      json j;
      try {
        j = json::parse(line);
      } catch (const json::exception& e) {
        throw ConfigError(where(), "(line)", "valid JSON (" + Excerpt(e.what()) + ")");
      }
      if (number == 1 && j.is_object() && j.contains("recipe")) {
        data.recipe = j["recipe"];
        continue;
      }
      data.records.push_back(RecordFromJson(j, where()));
    }
    return data;
  }
  std::vector<std::string> header;
  int n = -1;
  while (next_line()) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line.rfind("# ", 0) == 0) {
      try {
        data.recipe = json::parse(line.substr(2));
      } catch (const json::exception& e) {
        throw ConfigError(where(), "(recipe comment)", "valid JSON (" + Excerpt(e.what()) + ")");
      }
      continue;
    }
    const std::vector<std::string> cells = SplitCsv(line);
    if (header.empty()) {
      header = cells;
      n = static_cast<int>((header.size() - 10) / 2);
      if (header.size() < 12 || CsvHeader(n) != header) {
        throw ConfigError(where(), Show(line), "the header written by mergemu dataset");
      }
      continue;
    }
    if (cells.size() != header.size()) {
      throw ConfigError(where(), std::to_string(cells.size()) + " columns",
                        std::to_string(header.size()) + " columns");
    }
    auto cell = [&](std::size_t c) {
      const std::string& text = cells[c];
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      const bool inf_ok = header[c] == "violation" && std::isinf(v);
      if (text.empty() || end != text.c_str() + text.size() || (!std::isfinite(v) && !inf_ok)) {
        throw ConfigError(where() + ": " + header[c], Show(json(text)), "a finite number");
      }
      return v;
    };
    DataRecord d;
    d.index = static_cast<std::uint64_t>(cell(0));
    d.state.position_m.resize(n);
    d.state.speed_mps.resize(n);
    for (int i = 0; i < n; ++i) {
      d.state.position_m(i) = cell(1 + i);
      d.state.speed_mps(i) = cell(1 + n + i);
    }
    std::size_t c = 1 + 2 * static_cast<std::size_t>(n);
    d.mu_star = cell(c++);
    d.cost_star = cell(c++);
    d.feasible = cell(c++) != 0.0;
    d.status = cells[c++];
    d.violation_mps2 = cell(c++);
    d.max_accel_mps2 = cell(c++);
    d.min_accel_mps2 = cell(c++);
    d.cost_0_5 = cell(c++);
    d.feasible_0_5 = cell(c++) != 0.0;
    data.records.push_back(std::move(d));
  }
  if (header.empty()) throw ConfigError("data file", file, "a header line and data rows");
  return data;
}

}  // namespace mergemu::config
