// `mergemu run` on the three backends for the same seed: the same trajectories.csv byte for byte
// and the same merges.jsonl record for record (the policy's wall-clock latency aside), against a
// real sumo on the Bronx scenario.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The merge records without the wall-clock field.
std::vector<nlohmann::json> Merges(const fs::path& file) {
  std::vector<nlohmann::json> records = testing::Lines(ReadAll(file));
  for (nlohmann::json& r : records) r.erase("policy_latency_s");
  return records;
}

TEST(Backends, SameSeedSameTrajectoriesAndMergesOnEveryBackend) {
  const fs::path dir =
      fs::temp_directory_path() / ("mergemu_backends_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
  const std::string config = std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  for (const char* backend : {"libtraci", "traci-batched", "libsumo"}) {
    const testing::Outcome o = testing::RunWith(
        {"run", "--config", config, "--backend", backend, "--policy", "fixed", "--seed", "42",
         "--duration", "300", "--quiet", "--out", (dir / backend).string()});
    ASSERT_EQ(o.code, 0) << backend << ": " << o.err;
  }
  const std::string trajectories = ReadAll(dir / "libtraci" / "trajectories.csv");
  const std::vector<nlohmann::json> merges = Merges(dir / "libtraci" / "merges.jsonl");
  EXPECT_GT(std::count(trajectories.begin(), trajectories.end(), '\n'), 1000);
  EXPECT_GE(merges.size(), 3u);
  for (const char* backend : {"traci-batched", "libsumo"}) {
    EXPECT_TRUE(ReadAll(dir / backend / "trajectories.csv") == trajectories) << backend;
    EXPECT_EQ(Merges(dir / backend / "merges.jsonl"), merges) << backend;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mergemu::cli
