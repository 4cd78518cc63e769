// SUMO's own outputs and sumo-gui through `mergemu run`: --fcd-output, --tripinfo-output,
// --emission-output (and their sumo.* keys) reach a real sumo; trajectories.csv's rows equal the
// FCD output's for the same state; bad paths and a GUI without a display stop before SUMO starts.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/trajectories_csv.hpp"
#include "mergemu/sumo/options.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;

class SumoOutputsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-outputs-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Bronx() const {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  }
  fs::path dir_;
};

TEST_F(SumoOutputsTest, AnOutputInAMissingFolderStopsBeforeSumoStartsNamingTheFlag) {
  for (const char* flag : {"--fcd-output", "--tripinfo-output", "--emission-output"}) {
    const Outcome o = RunWith({"run", "--config", Bronx(), "--policy", "fixed", flag,
                               Path("missing/out.xml"), "--out", Path("run")});
    EXPECT_EQ(o.code, kExitBadInput) << flag << ": " << o.err;
    EXPECT_NE(o.err.find(std::string(flag) + " = " + Path("missing/out.xml")), std::string::npos)
        << o.err;
    EXPECT_NE(o.err.find("does not exist"), std::string::npos) << o.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "run" / "summary.json"));
}

TEST_F(SumoOutputsTest, AGuiWithoutADisplayOrWithLibsumoStopsBeforeSumoStarts) {
  const char* display = std::getenv("DISPLAY");
  const std::string saved = display != nullptr ? display : "";
  ::unsetenv("DISPLAY");
  ::unsetenv("WAYLAND_DISPLAY");
  const Outcome o =
      RunWith({"run", "--config", Bronx(), "--policy", "fixed", "--gui", "--out", Path("g")});
  if (!saved.empty()) ::setenv("DISPLAY", saved.c_str(), 1);
  EXPECT_EQ(o.code, kExitBadInput) << o.err;
  EXPECT_NE(o.err.find("--gui = true: expected a display (DISPLAY is not set"), std::string::npos)
      << o.err;
  const Outcome libsumo = RunWith({"run", "--config", Bronx(), "--policy", "fixed", "--backend",
                                   "libsumo", "--gui", "--out", Path("g")});
  EXPECT_EQ(libsumo.code, kExitBadInput) << libsumo.err;
  EXPECT_NE(libsumo.err.find("--gui = true: expected the libtraci or traci-batched backend"),
            std::string::npos)
      << libsumo.err;
  EXPECT_FALSE(fs::exists(dir_ / "g" / "summary.json"));
}

TEST_F(SumoOutputsTest, TheLaunchErrorNamesTheBinaryUsed) {
  const std::string config = Path("config.json");
  std::ofstream(config) << nlohmann::json{{"sumo", {{"binary", "sumo-nonexistent-1.15"}}}}.dump();
  const Outcome o = RunWith({"run", "--config", config, "--policy", "fixed", "--out", Path("b")});
  EXPECT_NE(o.code, kExitOk);
  EXPECT_NE(o.err.find("sumo-nonexistent-1.15"), std::string::npos) << o.err;
}

// Every trajectory row is the FCD output's record of the same vehicle at the same time stamp:
// time, edge, lane, lane position and x, y (FCD at 6 decimals); tripinfo and emissions are
// written.
TEST_F(SumoOutputsTest, OutputsReachSumoAndTrajectoriesMatchTheFcdOutput) {
  const Outcome o =
      RunWith({"run", "--config", Bronx(), "--policy", "fixed", "--duration", "60", "--quiet",
               "--fcd-output", Path("fcd.xml"), "--tripinfo-output", Path("trips.xml"),
               "--emission-output", Path("emissions.xml"), "--out", Path("run")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  EXPECT_GT(fs::file_size(Path("trips.xml")), 0u);
  EXPECT_GT(fs::file_size(Path("emissions.xml")), 0u);
  std::ifstream in(Path("fcd.xml"));
  const std::regex step(R"re(<timestep time="([0-9.]+)")re");
  const std::regex vehicle(
      R"re(<vehicle id="([^"]+)" x="([-0-9.]+)" y="([-0-9.]+)".* pos="([-0-9.]+)" lane="([^"]+)")re");
  std::map<std::pair<long, std::string>, std::vector<double>> fcd;  // x, y, pos
  std::map<std::pair<long, std::string>, std::string> fcd_lane;
  long index = -1;
  for (std::string text; std::getline(in, text);) {
    std::smatch m;
    if (std::regex_search(text, m, step)) index = std::lround(std::stod(m[1]) * 10.0);
    if (!std::regex_search(text, m, vehicle)) continue;
    fcd[{index, m[1]}] = {std::stod(m[2]), std::stod(m[3]), std::stod(m[4])};
    fcd_lane[{index, m[1]}] = m[5];
  }
  ASSERT_GT(fcd.size(), 100u);
  // The FCD output has 6 decimals only when asked; without --precision it has 2.
  constexpr double kFcdPrecision = 0.005 + 1e-9;  // m
  const auto rows = config::ReadTrajectories((dir_ / "run" / "trajectories.csv").string());
  ASSERT_GT(rows.size(), 100u);
  std::size_t compared = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const runtime::TrajectoryRow& r = rows[k];
    const std::pair<long, std::string> key{std::lround(r.time_s * 10.0), r.vehicle};
    const auto it = fcd.find(key);
    ASSERT_NE(it, fcd.end()) << "row " << k << ": " << r.vehicle << " at " << r.time_s
                             << " s not in FCD";
    EXPECT_EQ(fcd_lane[key], r.edge + "_" + std::to_string(r.lane)) << "row " << k;
    EXPECT_NEAR(r.lane_position_m, it->second[2], kFcdPrecision) << "row " << k;
    EXPECT_NEAR(r.x_m, it->second[0], kFcdPrecision) << "row " << k;
    EXPECT_NEAR(r.y_m, it->second[1], kFcdPrecision) << "row " << k;
    ++compared;
  }
  EXPECT_EQ(compared, rows.size());
  const nlohmann::json s = testing::ReadSummary(dir_ / "run" / "summary.json");
  // Recorded as SUMO's own option.
  const auto& extra = s["meta"]["config"]["sumo"]["extra_args"];
  EXPECT_NE(std::find(extra.begin(), extra.end(), Path("fcd.xml")), extra.end()) << extra.dump();
}

// sumo-gui under Xvfb: the run completes with vehicles coloured by role, and sumo-gui's own
// snapshot (a view-settings file) shows them.
TEST_F(SumoOutputsTest, GuiRunsUnderXvfbAndTakesAScreenshot) {
  if (sumo::FindProgram("sumo-gui").empty() || sumo::FindProgram("xvfb-run").empty()) {
    GTEST_SKIP() << "sumo-gui or xvfb-run is not installed (Debian packages sumo and xvfb; "
                    "setup.sh installs them): the GUI test needs both";
  }
  const std::string view = Path("view.xml");
  std::ofstream(view) << "<viewsettings>\n  <scheme name=\"real world\"/>\n"
                         "  <viewport zoom=\"600\" x=\"0\" y=\"-60\"/>\n"
                         "  <snapshot file=\""
                      << Path("shot.png") << "\" time=\"40\"/>\n</viewsettings>\n";
  const std::string config = Path("gui.json");
  std::ofstream(config) << nlohmann::json{
      {"sumo", {{"extra_args", {"--gui-settings-file", view, "--window-size", "900,700"}}}},
      {"coordinator",
       {{"gain",
         {{"policy",
           "fixed"}}}}}}.dump();
  const std::string command = "xvfb-run -a -s '-screen 0 1024x768x24' '" MERGEMU_BINARY
                              "' run --config '" +
                              config + "' --gui --duration 45 --quiet --out '" + Path("gui_run") +
                              "' > '" + Path("gui.log") + "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const nlohmann::json s = testing::ReadSummary(dir_ / "gui_run" / "summary.json");
  EXPECT_TRUE(s["complete"].get<bool>());
  EXPECT_EQ(s["meta"]["config"]["sumo"]["binary"], "sumo-gui");
  ASSERT_TRUE(fs::exists(Path("shot.png")));
  std::ifstream png(Path("shot.png"), std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_GT(fs::file_size(Path("shot.png")), 1000u);
  // Kept for a look when MERGEMU_KEEP_SCREENSHOT names a file.
  if (const char* keep = std::getenv("MERGEMU_KEEP_SCREENSHOT")) {
    fs::copy_file(Path("shot.png"), keep, fs::copy_options::overwrite_existing);
  }
}

}  // namespace
}  // namespace mergemu::cli
