// mergemu plot on a real run: the time-space diagram's data are the run's main-road rows, its
// merge marks the run's merges, and gnuplot draws both figures.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/trajectories_csv.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;

std::size_t DataLines(const fs::path& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty() && line[0] != '#' ? 1 : 0;
  return n;
}

TEST(PlotCommand, RefusesADirectoryWithoutARun) {
  const Outcome o = RunWith({"plot", "/nonexistent-run-dir"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("RUN_DIR = /nonexistent-run-dir: expected the outputs of mergemu run"),
            std::string::npos)
      << o.err;
}

TEST(PlotCommand, DrawsTheTimeSpaceDiagramOfARun) {
  ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
  const fs::path dir = fs::temp_directory_path() / ("mergemu-plot-" + std::to_string(::getpid()));
  const Outcome run = RunWith({"run", "--policy", "fixed", "--duration", "120", "--quiet", "--out",
                               (dir / "run").string()});
  ASSERT_EQ(run.code, kExitOk) << run.err;
  const Outcome o = RunWith({"plot", (dir / "run").string(), "--out", (dir / "plots").string()});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  for (const char* png : {"time_space.png", "vehicles.png"}) {
    ASSERT_TRUE(fs::exists(dir / "plots" / png)) << png;
    EXPECT_GT(fs::file_size(dir / "plots" / png), 5000u) << png;
  }
  std::size_t main_rows = 0;
  for (const runtime::TrajectoryRow& row :
       config::ReadTrajectories((dir / "run" / "trajectories.csv").string())) {
    main_rows += row.road == runtime::Road::kMain ? 1 : 0;
  }
  EXPECT_EQ(DataLines(dir / "plots" / "time_space.dat"), main_rows);
  // One mark per merge record (merges.jsonl has no comment lines).
  EXPECT_EQ(DataLines(dir / "plots" / "time_space_merges.dat"),
            DataLines(dir / "run" / "merges.jsonl"));
  EXPECT_GT(DataLines(dir / "plots" / "time_space_merges.dat"), 0u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mergemu::cli
