#include "mergemu/sumo/scenario_files.hpp"

#include <charconv>
#include <filesystem>
#include <sstream>

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>

namespace mergemu::sumo {
namespace {

namespace fs = std::filesystem;
namespace pt = boost::property_tree;

// `value` split at commas (SUMO's list separator in a configuration), each made relative to
// `base` unless absolute.
std::vector<std::string> Paths(const std::string& value, const fs::path& base) {
  std::vector<std::string> out;
  std::istringstream items(value);
  for (std::string item; std::getline(items, item, ',');) {
    const auto first = item.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    item = item.substr(first, item.find_last_not_of(" \t") - first + 1);
    const fs::path p(item);
    out.push_back(p.is_absolute() ? item : (base / p).lexically_normal().string());
  }
  return out;
}

bool Load(const std::string& file, pt::ptree* tree, std::string* message) {
  try {
    pt::read_xml(file, *tree, pt::xml_parser::no_comments);
    return true;
  } catch (const pt::xml_parser_error& e) {
    *message = file + ": " + e.message() + " (line " + std::to_string(e.line()) + ")";
    return false;
  }
}

void CollectTypes(const pt::ptree& node, const std::string& file, std::vector<VehicleTypeInfo>* out,
                  bool* bad, std::string* message) {
  for (const auto& [name, child] : node) {
    if (name == "vTypeDistribution") CollectTypes(child, file, out, bad, message);
    if (name != "vType" || *bad) continue;
    VehicleTypeInfo type;
    type.file = file;
    type.id = child.get<std::string>("<xmlattr>.id", "");
    if (const auto length = child.get_optional<std::string>("<xmlattr>.length")) {
      const char* begin = length->data();
      const char* end = begin + length->size();
      const auto [ptr, ec] = std::from_chars(begin, end, type.length_m);
      if (ec != std::errc() || ptr != end) {
        *message = file + ": vType \"" + type.id + "\" length = \"" + *length +
                   "\": expected a number of metres";
        *bad = true;
        return;
      }
      type.length_given = true;
    }
    out->push_back(type);
  }
}

}  // namespace

bool ReadSumocfg(const std::string& sumocfg, SumocfgFiles* out, std::string* message) {
  pt::ptree tree;
  if (!Load(sumocfg, &tree, message)) return false;
  const auto root = tree.get_child_optional("configuration");
  if (!root) {
    *message = sumocfg + ": expected a SUMO configuration (<configuration> at the top)";
    return false;
  }
  const fs::path base = fs::path(sumocfg).parent_path();
  const std::string net = root->get<std::string>("input.net-file.<xmlattr>.value", "");
  if (net.empty()) {
    *message = sumocfg + ": input/net-file: expected the network's file";
    return false;
  }
  *out = {};
  out->net_file = Paths(net, base).front();
  out->route_files = Paths(root->get<std::string>("input.route-files.<xmlattr>.value", ""), base);
  out->additional_files =
      Paths(root->get<std::string>("input.additional-files.<xmlattr>.value", ""), base);
  return true;
}

bool ReadVehicleTypes(const std::string& route_file, std::vector<VehicleTypeInfo>* out,
                      std::string* message) {
  pt::ptree tree;
  if (!Load(route_file, &tree, message)) return false;
  bool bad = false;
  for (const auto& [name, child] : tree) {
    if (name == "routes" || name == "additional")
      CollectTypes(child, route_file, out, &bad, message);
  }
  return !bad;
}

}  // namespace mergemu::sumo
