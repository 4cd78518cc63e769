#include "mergemu/config/demand.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>

#include "mergemu/common/number.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/sumo/scenario_files.hpp"

namespace mergemu::config {

namespace pt = boost::property_tree;
using common::Quoted;
using nlohmann::json;

namespace {

// SUMO's defaults where a vType or flow leaves an attribute out (SUMO 1.15, passenger class).
constexpr double kDefaultLengthM = 5.0;
constexpr double kDefaultMinGapM = 2.5;
constexpr double kDefaultTauS = 1.0;
constexpr double kDefaultFlowEndS = 86400.0;

// A number, or nullopt for text that is not one (SUMO's keywords, distributions).
std::optional<double> Number(const std::string& text) {
  std::istringstream in(text);
  double v = 0.0;
  in >> v;
  if (in.fail() || !in.eof() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string Attr(const pt::ptree& node, const std::string& name) {
  return node.get<std::string>("<xmlattr>." + name, "");
}

double AttrNumber(const pt::ptree& node, const std::string& name, double fallback) {
  return Number(Attr(node, name)).value_or(fallback);
}

// The child `kind` of `parent` whose id is `id`, or nullptr.
pt::ptree* FindChild(pt::ptree& parent, const std::string& kind, const std::string& id) {
  for (auto& [name, child] : parent) {
    if (name == kind && Attr(child, "id") == id) return &child;
  }
  return nullptr;
}

// One route file as read: its tree and its <routes> (or <additional>) element.
struct RouteFile {
  std::string path;
  pt::ptree tree;
  pt::ptree* root{nullptr};
};

std::vector<RouteFile> ReadRouteFiles(const std::vector<std::string>& paths) {
  std::vector<RouteFile> files(paths.size());
  for (std::size_t i = 0; i < paths.size(); ++i) {
    files[i].path = paths[i];
    try {
      pt::read_xml(paths[i], files[i].tree,
                   pt::xml_parser::no_comments | pt::xml_parser::trim_whitespace);
    } catch (const pt::xml_parser_error& e) {
      throw ConfigError("scenario route file", Quoted(paths[i]),
                        "a readable SUMO route file (" + e.message() + ")");
    }
    for (const char* top : {"routes", "additional"}) {
      if (auto child = files[i].tree.get_child_optional(top)) files[i].root = &*child;
    }
  }
  return files;
}

// The vType `id` in any of the files (also inside a vTypeDistribution), or nullptr.
const pt::ptree* FindType(std::vector<RouteFile>& files, const std::string& id) {
  for (RouteFile& f : files) {
    if (f.root == nullptr) continue;
    if (const pt::ptree* t = FindChild(*f.root, "vType", id)) return t;
    for (auto& [name, child] : *f.root) {
      if (name != "vTypeDistribution") continue;
      if (const pt::ptree* t = FindChild(child, "vType", id)) return t;
    }
  }
  return nullptr;
}

// The flow's first edge: of its route (by id or nested), else its `from`.
std::string FirstEdge(std::vector<RouteFile>& files, pt::ptree& flow) {
  std::string edges;
  if (const std::string route = Attr(flow, "route"); !route.empty()) {
    for (RouteFile& f : files) {
      if (f.root == nullptr) continue;
      if (const pt::ptree* r = FindChild(*f.root, "route", route)) edges = Attr(*r, "edges");
    }
  } else if (const auto nested = flow.get_child_optional("route")) {
    edges = Attr(*nested, "edges");
  } else {
    edges = Attr(flow, "from");
  }
  std::istringstream in(edges);
  std::string first;
  in >> first;
  return first;
}

// The speed of the lane `index` of `edge` in the network, 0 when absent.
double LaneSpeed(const pt::ptree& net, const std::string& edge, int index) {
  const auto root = net.get_child_optional("net");
  if (!root) return 0.0;
  for (const auto& [name, e] : *root) {
    if (name != "edge" || Attr(e, "id") != edge) continue;
    for (const auto& [lane_name, lane] : e) {
      if (lane_name == "lane" && AttrNumber(lane, "index", -1.0) == index) {
        return AttrNumber(lane, "speed", 0.0);
      }
    }
  }
  return 0.0;
}

// "normc(1.0,0.04,0.9,1.1)" -> 1.0 (a distribution's mean comes first), "1.1" -> 1.1.
double SpeedFactorMean(const std::string& text) {
  if (text.empty()) return 1.0;
  const auto open = text.find('(');
  if (open == std::string::npos) return Number(text).value_or(1.0);
  const auto comma = text.find_first_of(",)", open + 1);
  return Number(text.substr(open + 1, comma - open - 1)).value_or(1.0);
}

// The flow's Poisson rate; a deterministic flow's mean rate; NaN for anything else.
double RateOf(const pt::ptree& flow) {
  const std::string period = Attr(flow, "period");
  if (period.rfind("exp(", 0) == 0 && period.back() == ')') {
    return Number(period.substr(4, period.size() - 5)).value_or(std::nan(""));
  }
  if (const auto p = Number(period); p && *p > 0.0) return 1.0 / *p;
  if (const auto h = Number(Attr(flow, "vehsPerHour"))) return *h / 3600.0;
  return std::nan("");
}

FlowDemand Describe(std::vector<RouteFile>& files, const pt::ptree& net, pt::ptree& flow) {
  FlowDemand f;
  f.id = Attr(flow, "id");
  f.rate_vps = RateOf(flow);
  f.begin_s = AttrNumber(flow, "begin", 0.0);
  f.end_s = AttrNumber(flow, "end", kDefaultFlowEndS);
  const pt::ptree empty;
  const pt::ptree* type = FindType(files, Attr(flow, "type"));
  if (type == nullptr) type = &empty;
  // A keyword ("desired", "max", "random") or none: the lane's speed times the mean speed
  // factor. q_max grows with v, so the fastest likely departure bounds every slower one.
  const auto lane = Number(Attr(flow, "departLane"));
  const double desired =
      LaneSpeed(net, FirstEdge(files, flow), lane ? static_cast<int>(*lane) : 0) *
      SpeedFactorMean(Attr(*type, "speedFactor"));
  f.depart_speed_mps = Number(Attr(flow, "departSpeed")).value_or(desired);
  f.limit_vps = InsertionLimitVps(AttrNumber(*type, "length", kDefaultLengthM),
                                  AttrNumber(*type, "minGap", kDefaultMinGapM),
                                  AttrNumber(*type, "tau", kDefaultTauS), f.depart_speed_mps);
  return f;
}

// period="exp(rate)" in place of any other rate attribute, or no flow at all for a rate of 0.
void SetRate(pt::ptree& root, const std::string& id, double rate) {
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (it->first != "flow" || Attr(it->second, "id") != id) continue;
    if (rate == 0.0) {
      root.erase(it);
      return;
    }
    pt::ptree& attributes = it->second.get_child("<xmlattr>");
    for (const char* key : {"period", "vehsPerHour", "probability", "number"})
      attributes.erase(key);
    attributes.put("period", "exp(" + common::FormatNumber(rate) + ")");
    return;
  }
}

void CheckLimit(const FlowDemand& f, double rate, const std::string& source) {
  if (!(f.limit_vps > 0.0) || rate <= f.limit_vps) return;
  std::ostringstream expected;
  expected << std::setprecision(3) << "a rate in [0, " << f.limit_vps << "] veh/s (flow "
           << Quoted(f.id)
           << " inserts at most v / (length + minGap + v tau) at v = " << f.depart_speed_mps
           << " m/s)";
  throw ConfigError(source, common::FormatNumber(rate), expected.str());
}

pt::ptree ReadNet(const std::string& path) {
  pt::ptree net;
  try {
    pt::read_xml(path, net, pt::xml_parser::no_comments);
  } catch (const pt::xml_parser_error& e) {
    throw ConfigError("scenario net-file", Quoted(path),
                      "a readable SUMO network (" + e.message() + ")");
  }
  return net;
}

// The file index and element of flow `id`; throws naming `key` when no route file holds it.
std::pair<std::size_t, pt::ptree*> Locate(std::vector<RouteFile>& files, const std::string& id,
                                          const std::string& key) {
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (files[i].root == nullptr) continue;
    if (pt::ptree* flow = FindChild(*files[i].root, "flow", id)) return {i, flow};
  }
  std::string names;
  for (const RouteFile& f : files) names += (names.empty() ? "" : ", ") + f.path;
  throw ConfigError(key, Quoted(id),
                    "the id of a <flow> in the scenario's route files (" +
                        (names.empty() ? "none" : names) + ")");
}

std::string RouteText(const RouteFile& file) {
  pt::ptree out = file.tree;
  out.push_front({"<xmlcomment>", pt::ptree(" Written by mergemu run from " + file.path +
                                            ": the demand section's rates in place. ")});
  std::ostringstream text;
  pt::write_xml(text, out, pt::xml_writer_make_settings<std::string>(' ', 2));
  return text.str();
}

}  // namespace

std::optional<common::FieldError> CheckFlowRate(const std::string& field, double rate_vps) {
  if (std::isfinite(rate_vps) && rate_vps >= 0.0) return std::nullopt;
  return common::Invalid(field, rate_vps, "a finite rate >= 0 veh/s");
}

std::optional<common::FieldError> DemandConfig::Validate() const {
  if (main_flow_vps) {
    if (auto e = CheckFlowRate("main_flow_vps", *main_flow_vps)) return e;
  }
  if (ramp_flow_vps) {
    if (auto e = CheckFlowRate("ramp_flow_vps", *ramp_flow_vps)) return e;
  }
  if (main_flow_id.empty()) return common::Invalid("main_flow_id", main_flow_id, "a <flow> id");
  if (ramp_flow_id.empty()) return common::Invalid("ramp_flow_id", ramp_flow_id, "a <flow> id");
  if (main_flow_id == ramp_flow_id) {
    return common::Invalid("ramp_flow_id", ramp_flow_id, "an id other than main_flow_id");
  }
  return std::nullopt;
}

double InsertionLimitVps(double length_m, double min_gap_m, double tau_s, double speed_mps) {
  const double spacing_m = length_m + min_gap_m + speed_mps * tau_s;
  if (!(speed_mps > 0.0) || !(spacing_m > 0.0) || !std::isfinite(spacing_m)) return 0.0;
  return speed_mps / spacing_m;
}

double FlowDemand::Due(double start_s, double duration_s) const {
  const double overlap_s =
      std::max(0.0, std::min(end_s, start_s + duration_s) - std::max(begin_s, start_s));
  return rate_vps * overlap_s;
}

namespace {

RunDemand Prepare(const std::string& sumocfg, const DemandConfig& demand,
                  const DemandSources& sources) {
  sumo::SumocfgFiles cfg;
  std::string message;
  if (!sumo::ReadSumocfg(sumocfg, &cfg, &message)) {
    throw ConfigError("scenario.sumocfg", Quoted(sumocfg),
                      "a SUMO configuration (" + message + ")");
  }
  std::vector<RouteFile> files = ReadRouteFiles(cfg.route_files);
  const auto main_at = Locate(files, demand.main_flow_id, "demand.main_flow_id");
  const auto ramp_at = Locate(files, demand.ramp_flow_id, "demand.ramp_flow_id");
  const std::size_t main_file = main_at.first;
  const pt::ptree net = ReadNet(cfg.net_file);
  RunDemand run;
  run.source_route_file = files[main_file].path;
  run.main = Describe(files, net, *main_at.second);
  run.ramp = Describe(files, net, *ramp_at.second);
  if (!demand.Configured()) return run;
  if (ramp_at.first != main_file) {
    throw ConfigError("demand.ramp_flow_id", Quoted(demand.ramp_flow_id),
                      "a <flow> in the same route file as " + Quoted(demand.main_flow_id) + " (" +
                          files[main_file].path + ")");
  }
  const auto apply = [&](FlowDemand& f, const std::optional<double>& rate,
                         const std::string& source) {
    if (!rate) return;
    CheckLimit(f, *rate, source);
    SetRate(*files[main_file].root, f.id, *rate);
    f.rate_vps = *rate;
  };
  apply(run.main, demand.main_flow_vps, sources.main_flow);
  apply(run.ramp, demand.ramp_flow_vps, sources.ramp_flow);
  run.rewritten = true;
  run.route_text = RouteText(files[main_file]);
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (i != main_file) run.other_route_files.push_back(files[i].path);
  }
  return run;
}

}  // namespace

std::optional<RunDemand> PrepareDemand(const std::string& sumocfg, const DemandConfig& demand,
                                       const DemandSources& sources) {
  ThrowIfInvalid(demand.Validate(), "demand");
  if (demand.Configured()) return Prepare(sumocfg, demand, sources);
  // Only described: a scenario whose files do not hold both flows (or that this reader cannot
  // read; SUMO reads them itself) runs as it is, without a demand in its summary.
  try {
    return Prepare(sumocfg, demand, sources);
  } catch (const ConfigError&) {
    return std::nullopt;
  }
}

json ToJson(const RunDemand& d, double start_s, double duration_s) {
  const auto finite = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  const auto flow = [&](const FlowDemand& f) {
    return json{{"id", f.id},
                {"rate_vps", finite(f.rate_vps)},
                {"rate_vph", finite(3600.0 * f.rate_vps)},
                {"insertion_limit_vps", f.limit_vps},
                {"depart_speed_mps", f.depart_speed_mps},
                {"due", finite(f.Due(start_s, duration_s))}};
  };
  return {{"source_route_file", d.source_route_file},
          {"rewritten", d.rewritten},
          {"main", flow(d.main)},
          {"ramp", flow(d.ramp)}};
}

}  // namespace mergemu::config
