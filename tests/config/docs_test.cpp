// docs/model.md lists every config key: each leaf of the written default config has a row
// "| `section.key` | ..." in its parameter tables, and each such row is a key.
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "mergemu/config/config.hpp"

namespace mergemu::config {
namespace {

using nlohmann::json;

// "a.b.c" for every non-object value under `j` (arrays are values).
void Leaves(const json& j, const std::string& prefix, std::set<std::string>& out) {
  for (const auto& [key, value] : j.items()) {
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (value.is_object()) {
      Leaves(value, path, out);
    } else {
      out.insert(path);
    }
  }
}

// The first cell of every table row of the Parameters section that is a dotted key.
std::set<std::string> DocumentedKeys() {
  std::ifstream in(std::string(MERGEMU_SOURCE_DIR) + "/docs/model.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const auto start = doc.find("## Parameters (the config file)");
  EXPECT_NE(start, std::string::npos) << "docs/model.md has no Parameters section";
  std::set<std::string> keys;
  const std::regex row(R"(\n\| `([a-z_]+(\.[a-z_0-9]+)+)` \|)");
  const std::string section = start == std::string::npos ? "" : doc.substr(start);
  for (std::sregex_iterator it(section.begin(), section.end(), row), end; it != end; ++it) {
    keys.insert((*it)[1]);
  }
  return keys;
}

TEST(ConfigDocs, EveryKeyHasARowAndEveryRowIsAKey) {
  std::set<std::string> keys;
  const Config defaults;
  Leaves(ToJson(defaults), "", keys);
  const std::set<std::string> documented = DocumentedKeys();
  ASSERT_GT(keys.size(), 50u);
  for (const std::string& key : keys) {
    EXPECT_EQ(documented.count(key), 1u) << key << " has no row in docs/model.md's parameters";
  }
  for (const std::string& key : documented) {
    EXPECT_EQ(keys.count(key), 1u) << "docs/model.md lists " << key << ", which is no config key";
  }
}

}  // namespace
}  // namespace mergemu::config
