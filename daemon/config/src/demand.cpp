#include "mergemu/config/demand.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string ReadText(const fs::path& file, const std::string& what) {
  std::ifstream in(file);
  if (!in) throw ConfigError(what, "\"" + file.string() + "\"", "a readable file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The value of attribute `name` in one element's start tag, or nullopt.
std::optional<std::string> Attribute(const std::string& tag, const std::string& name) {
  const std::regex re("\\s" + name + "\\s*=\\s*\"([^\"]*)\"");
  std::smatch m;
  if (!std::regex_search(tag, m, re)) return std::nullopt;
  return m[1].str();
}

// The start tag of the element <kind ... id="id" ...>, with its offset in `text`.
struct Tag {
  std::string text;
  std::size_t offset{std::string::npos};
};
Tag FindElement(const std::string& text, const std::string& kind, const std::string& id) {
  const std::regex re("<" + kind + "\\b[^>]*>");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    const std::string tag = it->str();
    if (Attribute(tag, "id") == id) return {tag, static_cast<std::size_t>(it->position())};
  }
  return {};
}

double Number(const std::string& text, double fallback) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  return end != text.c_str() && std::isfinite(v) ? v : fallback;
}

// "exp(r)" -> r; anything else -> NaN (not a Poisson flow).
double PoissonRate(const std::optional<std::string>& period) {
  static const std::regex re("\\s*exp\\(\\s*([^)\\s]+)\\s*\\)\\s*");
  std::smatch m;
  if (!period || !std::regex_match(*period, m, re)) return std::nan("");
  return Number(m[1].str(), std::nan(""));
}

// A distribution's mean ("normc(1.0,0.04,0.9,1.1)" -> 1.0) or a plain number.
double SpeedFactorMean(const std::optional<std::string>& text) {
  if (!text) return 1.0;
  const auto open = text->find('(');
  return Number(open == std::string::npos ? *text : text->substr(open + 1), 1.0);
}

std::string FormatRate(double rate) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.12g", rate);
  return buffer;
}

struct ScenarioFiles {
  fs::path route_file;
  std::string route_text;
  std::string net_text;
};

ScenarioFiles ReadScenarioFiles(const std::string& sumocfg) {
  const std::string cfg = ReadText(sumocfg, "scenario.sumocfg");
  const fs::path dir = fs::path(sumocfg).parent_path();
  const std::regex routes_re("<route-files\\s+value\\s*=\\s*\"([^\",]*)");
  const std::regex net_re("<net-file\\s+value\\s*=\\s*\"([^\"]*)\"");
  std::smatch m;
  ScenarioFiles files;
  if (!std::regex_search(cfg, m, routes_re)) {
    throw ConfigError("scenario.sumocfg", "\"" + sumocfg + "\"", "a <route-files> entry");
  }
  files.route_file = dir / m[1].str();
  files.route_text = ReadText(files.route_file, "scenario route file");
  if (std::regex_search(cfg, m, net_re)) files.net_text = ReadText(dir / m[1].str(), "net-file");
  return files;
}

// The flow's rate, period and the q_max of its vehicle type on its departure lane.
FlowDemand DescribeFlow(const ScenarioFiles& files, const Tag& flow) {
  FlowDemand f;
  f.id = Attribute(flow.text, "id").value_or("");
  f.rate_vps = PoissonRate(Attribute(flow.text, "period"));
  f.begin_s = Number(Attribute(flow.text, "begin").value_or("0"), 0.0);
  f.end_s = Number(Attribute(flow.text, "end").value_or("1e30"), 1e30);
  const Tag type =
      FindElement(files.route_text, "vType", Attribute(flow.text, "type").value_or(""));
  const Tag route =
      FindElement(files.route_text, "route", Attribute(flow.text, "route").value_or(""));
  std::istringstream edges(Attribute(route.text, "edges").value_or(""));
  std::string first_edge;
  edges >> first_edge;
  const std::string lane = first_edge + "_" + Attribute(flow.text, "departLane").value_or("0");
  const double lane_speed =
      Number(Attribute(FindElement(files.net_text, "lane", lane).text, "speed").value_or(""), 0.0);
  const std::string depart = Attribute(flow.text, "departSpeed").value_or("desired");
  const double factor = SpeedFactorMean(Attribute(type.text, "speedFactor"));
  f.depart_speed_mps = Number(depart, lane_speed * factor);
  f.limit_vps =
      InsertionLimitVps(Number(Attribute(type.text, "length").value_or("5"), 5.0),
                        Number(Attribute(type.text, "minGap").value_or("2.5"), 2.5),
                        Number(Attribute(type.text, "tau").value_or("1"), 1.0), f.depart_speed_mps);
  return f;
}

// Writes `rate` into the flow's start tag (period="exp(rate)", other rate attributes removed),
// or removes the flow for a rate of 0.
void SetRate(std::string& text, const std::string& id, double rate) {
  const Tag flow = FindElement(text, "flow", id);
  std::size_t end = flow.offset + flow.text.size();
  if (rate == 0.0) {
    if (flow.text.size() < 2 || flow.text.compare(flow.text.size() - 2, 2, "/>") != 0) {
      const std::size_t close = text.find("</flow>", end);
      end = close == std::string::npos ? end : close + 7;
    }
    text.replace(flow.offset, end - flow.offset, "<!-- flow " + id + " removed: rate 0 -->");
    return;
  }
  static const std::regex rate_attributes(
      "\\s(period|vehsPerHour|probability|number)\\s*=\\s*\"[^\"]*\"");
  std::string tag = std::regex_replace(flow.text, rate_attributes, "");
  tag.insert(5, " period=\"exp(" + FormatRate(rate) + ")\"");
  text.replace(flow.offset, flow.text.size(), tag);
}

void CheckAgainstLimit(const FlowDemand& f, double rate, const std::string& source) {
  if (!(f.limit_vps > 0.0) || rate <= f.limit_vps) return;
  std::ostringstream expected;
  expected.precision(4);
  expected << "a rate in [0, " << f.limit_vps << "] veh/s: flow \"" << f.id
           << "\" cannot be inserted faster than v / (length + minGap + v tau) at its departure "
              "speed "
           << f.depart_speed_mps << " m/s";
  throw ConfigError(source, FormatRate(rate), expected.str());
}

}  // namespace

double InsertionLimitVps(double length_m, double min_gap_m, double tau_s, double speed_mps) {
  const double spacing = length_m + min_gap_m + speed_mps * tau_s;
  if (!(speed_mps > 0.0) || !(spacing > 0.0) || !std::isfinite(spacing)) return 0.0;
  return speed_mps / spacing;
}

void CheckFlowValue(double rate_vps, const std::string& source) {
  if (!std::isfinite(rate_vps) || rate_vps < 0.0) {
    throw ConfigError(source, FormatRate(rate_vps), "a finite rate >= 0 veh/s");
  }
}

void FromJson(const json& j, const std::string& path, DemandConfig& out) {
  ObjectReader r(j, path);
  auto read_rate = [&](const char* key, std::optional<double>& field, std::string& source) {
    const json* v = r.Find(key);
    if (v == nullptr || v->is_null()) return;
    if (!v->is_number()) throw ConfigError(r.PathOf(key), Show(*v), "a rate in veh/s or null");
    field = v->get<double>();
    source = r.PathOf(key);
    CheckFlowValue(*field, source);
  };
  read_rate("main_flow_vps", out.main_flow_vps, out.main_flow_source);
  read_rate("ramp_flow_vps", out.ramp_flow_vps, out.ramp_flow_source);
  r.Read("main_flow_id", out.main_flow_id);
  r.Read("ramp_flow_id", out.ramp_flow_id);
  r.Finish();
}

json ToJson(const DemandConfig& d) {
  auto rate = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  return {{"main_flow_vps", rate(d.main_flow_vps)},
          {"ramp_flow_vps", rate(d.ramp_flow_vps)},
          {"main_flow_id", d.main_flow_id},
          {"ramp_flow_id", d.ramp_flow_id}};
}

double RunDemand::Due(const FlowDemand& f, double start_s, double duration_s) {
  const double overlap =
      std::max(0.0, std::min(f.end_s, start_s + duration_s) - std::max(f.begin_s, start_s));
  return std::isfinite(f.rate_vps) ? f.rate_vps * overlap : std::nan("");
}

std::optional<RunDemand> PrepareDemand(const std::string& sumocfg, const DemandConfig& demand) {
  const ScenarioFiles files = ReadScenarioFiles(sumocfg);
  const Tag main = FindElement(files.route_text, "flow", demand.main_flow_id);
  const Tag ramp = FindElement(files.route_text, "flow", demand.ramp_flow_id);
  const bool configured = demand.main_flow_vps || demand.ramp_flow_vps;
  if (main.text.empty() && ramp.text.empty() && !configured) return std::nullopt;
  auto need = [&](const Tag& tag, const std::string& id, const std::string& key) {
    if (tag.text.empty()) {
      throw ConfigError(key, "\"" + id + "\"",
                        "the id of a <flow> in " + files.route_file.string());
    }
  };
  need(main, demand.main_flow_id, "demand.main_flow_id");
  need(ramp, demand.ramp_flow_id, "demand.ramp_flow_id");
  RunDemand run;
  run.source_route_file = files.route_file.string();
  run.route_text = files.route_text;
  run.main = DescribeFlow(files, main);
  run.ramp = DescribeFlow(files, ramp);
  auto apply = [&](FlowDemand& f, const std::optional<double>& rate, const std::string& source) {
    if (!rate) return;
    CheckFlowValue(*rate, source);
    CheckAgainstLimit(f, *rate, source);
    SetRate(run.route_text, f.id, *rate);
    f.rate_vps = *rate;
  };
  apply(run.main, demand.main_flow_vps, demand.main_flow_source);
  apply(run.ramp, demand.ramp_flow_vps, demand.ramp_flow_source);
  return run;
}

json ToJson(const RunDemand& d, double start_s, double duration_s) {
  auto flow = [&](const FlowDemand& f) {
    return json{{"id", f.id},
                {"rate_vps", std::isfinite(f.rate_vps) ? json(f.rate_vps) : json(nullptr)},
                {"rate_vph", std::isfinite(f.rate_vps) ? json(3600.0 * f.rate_vps) : json(nullptr)},
                {"insertion_limit_vps", f.limit_vps},
                {"depart_speed_mps", f.depart_speed_mps},
                {"due", std::isfinite(RunDemand::Due(f, start_s, duration_s))
                            ? json(RunDemand::Due(f, start_s, duration_s))
                            : json(nullptr)}};
  };
  return {
      {"source_route_file", d.source_route_file}, {"main", flow(d.main)}, {"ramp", flow(d.ramp)}};
}

}  // namespace mergemu::config
