#include "mergemu/config/network_set.hpp"

#include <filesystem>

#include "json_values.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using detail::Element;
using detail::Required;
using nlohmann::json;

namespace {

constexpr const char* kCombine = "geometric_mean";

std::string Resolve(const std::string& ensemble_file, const std::string& member) {
  const std::filesystem::path p(member);
  if (p.is_absolute()) return member;
  return (std::filesystem::path(ensemble_file).parent_path() / p).string();
}

ConfigError Prefixed(const std::string& prefix, const ConfigError& e) {
  return ConfigError(prefix + e.path(), e.value(), e.expected());
}

void CheckEnsembleHeader(ObjectReader& r, const json& j) {
  if (const json& version = Required(r, "version", "an integer");
      !version.is_number_integer() || version.get<long>() != kEnsembleVersion) {
    throw ConfigError("version", Show(version),
                      std::to_string(kEnsembleVersion) + " (the version this program reads)");
  }
  if (const json& combine = Required(r, "combine", "\"geometric_mean\""); combine != kCombine) {
    throw ConfigError("combine", Show(combine), "\"geometric_mean\"");
  }
  const json& hash = Required(r, "content_hash", "a string");
  const std::string computed = ContentHash(j);
  if (!hash.is_string() || hash.get<std::string>() != computed) {
    throw ConfigError("content_hash", Show(hash),
                      computed + ", the hash of the content (the file is corrupt or was edited)");
  }
}

// Member k's network file, loaded and checked against its pinned hash and members[0]'s model.
void ReadMember(const json& v, std::size_t k, const std::string& ensemble_file, NetworkSet& set) {
  const std::string path = Element("members", k);
  ObjectReader r(v, path);
  const json& file = Required(r, "file", "a network file's path");
  const json& hash = Required(r, "content_hash", "a string");
  r.Finish();
  if (!file.is_string() || file.get<std::string>().empty()) {
    throw ConfigError(path + ".file", Show(file), "a network file's path");
  }
  const std::string resolved = Resolve(ensemble_file, file.get<std::string>());
  NetFile member;
  try {
    member = LoadNetFile(resolved);
  } catch (const ConfigError& e) {
    throw Prefixed(path + ": ", e);
  }
  if (!hash.is_string() || hash.get<std::string>() != member.content_hash) {
    throw ConfigError(path + ".content_hash", Show(hash),
                      member.content_hash + ", the hash of " + resolved +
                          " (the member changed: write the ensemble again)");
  }
  if (k > 0) {
    const NetTrainedFor& first = set.members.front().trained_for;
    try {
      const NetTrainedFor& t = member.trained_for;
      CheckTrainedFor(first, t.controller, t.horizon, t.acceleration_bounds, t.optimizer);
    } catch (const ConfigError& e) {
      throw ConfigError(path + ".trained_for." + e.path(), e.value(),
                        "members[0]'s value (every member must be trained for one model)");
    }
  }
  set.members.push_back(std::move(member));
  set.member_files.push_back(resolved);
}

NetworkSet EnsembleFromJson(const json& j, const std::string& file) {
  ObjectReader r(j, "");
  (void)Required(r, "format", "\"mergemu-mu-ensemble\"");
  CheckEnsembleHeader(r, j);
  const json& members = Required(r, "members", "an array of members");
  r.Finish();
  if (!members.is_array() || members.empty() || members.size() > net::kMaxEnsembleMembers) {
    throw ConfigError("members", members.is_array() ? std::to_string(members.size()) + " members"
                                                    : Show(members),
                      "1 to " + std::to_string(net::kMaxEnsembleMembers) + " members");
  }
  NetworkSet set;
  set.ensemble = true;
  set.content_hash = ContentHash(j);
  for (std::size_t k = 0; k < members.size(); ++k) ReadMember(members[k], k, file, set);
  return set;
}

}  // namespace

net::MuEnsemble NetworkSet::Ensemble() const {
  std::vector<net::MuNetworkWeights> weights;
  for (const NetFile& member : members) weights.push_back(member.weights);
  return net::MuEnsemble(std::move(weights));
}

NetworkSet LoadNetworkSet(const std::string& file) {
  return ParseNetworkSet(ReadBoundedFile("weights file", file, kWeightsFileLimitBytes), file);
}

NetworkSet ParseNetworkSet(const std::string& text, const std::string& file) {
  const json j = ParseWeightsJson(text, file);
  const json* format = j.is_object() && j.contains("format") ? &j.at("format") : nullptr;
  if (format != nullptr && *format != kNetFormat && *format != kEnsembleFormat) {
    throw ConfigError(file + ": format", Show(*format),
                      "\"mergemu-mu-network\" or \"mergemu-mu-ensemble\"");
  }
  try {
    if (format != nullptr && *format == kEnsembleFormat) return EnsembleFromJson(j, file);
    NetworkSet set;
    set.members.push_back(NetFileFromJson(j));
    set.member_files.push_back(file);
    set.content_hash = set.members.front().content_hash;
    return set;
  } catch (const ConfigError& e) {
    throw Prefixed(file + ": ", e);
  }
}

void SaveEnsembleFile(const std::string& file, const std::vector<std::string>& member_files) {
  json j;
  j["format"] = kEnsembleFormat;
  j["version"] = kEnsembleVersion;
  j["combine"] = kCombine;
  j["members"] = json::array();
  for (std::size_t k = 0; k < member_files.size(); ++k) {
    std::string hash;
    try {
      hash = LoadNetFile(Resolve(file, member_files[k])).content_hash;
    } catch (const ConfigError& e) {
      throw Prefixed(Element("members", k) + ": ", e);
    }
    j["members"].push_back({{"file", member_files[k]}, {"content_hash", hash}});
  }
  j["content_hash"] = ContentHash(j);
  (void)EnsembleFromJson(j, file);  // The checks a reader makes: count, one model.
  WriteFileAtomically(file, j.dump(1) + "\n");
}

void CheckTrainedFor(const NetworkSet& set, const model::ControllerParams& controller,
                     const model::HorizonOptions& horizon, const model::AccelBounds& bounds,
                     const model::OptimizerOptions& optimizer) {
  CheckTrainedFor(set.trained_for(), controller, horizon, bounds, optimizer);
}

}  // namespace mergemu::config
