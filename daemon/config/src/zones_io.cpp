#include "mergemu/config/zones_io.hpp"

#include <cmath>
#include <ostream>

#include <nlohmann/json.hpp>

#include "json_values.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_archive.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using detail::ReadFinite;
using detail::ReadVector;
using detail::Required;
using nlohmann::json;

namespace {

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json HeaderJson(const ZonesHeader& h) {
  return {{"mergemu_zones", kZonesFormatVersion},
          {"scenario", h.scenario},
          {"seed", h.seed},
          {"policy", h.policy},
          {"complete", h.complete},
          {"controller", ToJson(h.controller)}};
}

json ZoneJson(const ZonesHeader& h, const runtime::MergeRecord& r) {
  // One gain for the whole zone (the policies assign a uniform mu); null when none was assigned.
  const double mu = r.assigned_mu.empty() ? runtime::kNone : r.assigned_mu.front();
  return {{"scenario", h.scenario},          {"seed", h.seed},
          {"time_s", r.gain_time_s},         {"merged_vehicle", r.vehicle},
          {"vehicles", r.zone_vehicles}, {"position_m", r.zone_position_m},
          {"speed_mps", r.zone_speed_mps},   {"policy", r.policy},
          {"mu", NumberOrNull(mu)}};
}

std::uint64_t ReadSeed(ObjectReader& r) {
  const json& seed = Required(r, "seed", "an integer >= 0");
  if (!seed.is_number_unsigned())
    throw ConfigError(r.PathOf("seed"), Show(seed), "an integer >= 0");
  return seed.get<std::uint64_t>();
}

std::string ReadString(ObjectReader& r, const char* key) {
  const json& v = Required(r, key, "a string");
  if (!v.is_string()) throw ConfigError(r.PathOf(key), Show(v), "a string");
  return v.get<std::string>();
}

// The recorded controller parameters must be this config's, field by field.
void CheckController(const json& recorded, const std::string& path,
                     const model::ControllerParams& controller) {
  if (!recorded.is_object()) throw ConfigError(path, Show(recorded), "an object");
  const json ours = ToJson(controller);
  for (const auto& [key, value] : ours.items()) {
    const auto it = recorded.find(key);
    const std::string field = path + "." + key;
    if (it == recorded.end()) throw ConfigError(field, "(missing)", Show(value));
    if (*it != value) {
      throw ConfigError(field, Show(*it),
                        Show(value) +
                            ", this config's (the zones were recorded for another "
                            "parameter set)");
    }
  }
}

ZonesHeader HeaderFromJson(const json& j, const std::string& path,
                           const model::ControllerParams& controller) {
  ObjectReader r(j, path);
  const json& version = Required(r, "mergemu_zones", "1");
  if (version != kZonesFormatVersion) {
    throw ConfigError(r.PathOf("mergemu_zones"), Show(version), "1 (this build's zones format)");
  }
  ZonesHeader h;
  h.scenario = ReadString(r, "scenario");
  h.seed = ReadSeed(r);
  h.policy = ReadString(r, "policy");
  r.Read("complete", h.complete);
  CheckController(Required(r, "controller", "an object"), r.PathOf("controller"), controller);
  h.controller = controller;
  r.Finish();
  return h;
}

RecordedZone ZoneFromJson(const json& j, const std::string& path,
                          const model::ControllerParams& controller) {
  ObjectReader r(j, path);
  RecordedZone z;
  z.scenario = ReadString(r, "scenario");
  z.seed = ReadSeed(r);
  z.time_s = ReadFinite(Required(r, "time_s", "a number"), r.PathOf("time_s"));
  z.merged_vehicle = ReadString(r, "merged_vehicle");
  r.Read("vehicles", z.vehicles);
  z.state.position_m =
      ReadVector(Required(r, "position_m", "an array"), r.PathOf("position_m"), -1);
  if (z.state.position_m.size() == 0)
    throw ConfigError(r.PathOf("position_m"), "[]", "at least one vehicle");
  z.state.speed_mps = ReadVector(Required(r, "speed_mps", "an array"), r.PathOf("speed_mps"),
                                 z.state.position_m.size());
  if (!z.vehicles.empty() &&
      static_cast<Eigen::Index>(z.vehicles.size()) != z.state.position_m.size()) {
    throw ConfigError(r.PathOf("vehicles"), std::to_string(z.vehicles.size()) + " ids",
                      "one id per position");
  }
  z.policy = ReadString(r, "policy");
  const json& mu = Required(r, "mu", "a number or null");
  z.mu = mu.is_null() ? runtime::kNone : ReadFinite(mu, r.PathOf("mu"));
  r.Finish();
  if (const model::StateProblem p = model::CheckState(controller, z.state); !p.Ok()) {
    // CheckState names the model's fields; the file's keys carry their units.
    const std::string field = p.field == "speeds" ? "speed_mps" : "position_m";
    const std::string key = p.index >= 0 ? field + "[" + std::to_string(p.index) + "]" : field;
    throw ConfigError(path + " " + key, json(p.value).dump(),
                      p.expected + " (a zone inside the model's state space)");
  }
  return z;
}

}  // namespace

void WriteZones(std::ostream& out, const ZonesHeader& header,
                const std::vector<runtime::MergeRecord>& merges) {
  out << HeaderJson(header).dump() << "\n";
  for (const runtime::MergeRecord& r : merges) {
    if (r.zone_position_m.empty()) continue;  // No gain assigned: an empty zone or none at all.
    out << ZoneJson(header, r).dump() << "\n";
  }
}

ZonesFile ReadZones(const std::string& file, const model::ControllerParams& controller) {
  BoundedFileStream in("zones file", file, kDataFileLimitBytes);
  ZonesFile zones;
  std::string line;
  long number = 0;
  bool have_header = false;
  auto where = [&] { return file + ":" + std::to_string(number); };
  for (;;) {
    const LineRead read = ReadLine(in, &line);
    if (read == LineRead::kEnd) break;
    ++number;
    if (read == LineRead::kTooLong) {
      throw ConfigError(where(), Excerpt(line),
                        "a line of at most " + DescribeLimit(kInputLineLimitBytes));
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      throw ConfigError(where(), "(line)", "valid JSON (" + LibraryMessage(e.what()) + ")");
    }
    if (!have_header) {
      zones.header = HeaderFromJson(j, where(), controller);
      have_header = true;
      continue;
    }
    zones.zones.push_back(ZoneFromJson(j, where(), controller));
  }
  if (!have_header)
    throw ConfigError("zones file", file, "a header line written by mergemu run --record-zones");
  return zones;
}

}  // namespace mergemu::config
