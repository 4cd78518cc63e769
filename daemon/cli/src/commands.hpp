// One function per subcommand; each parses its own flags and prints its own --help.
#pragma once

#include <string>
#include <vector>

#include "mergemu/cli/cli.hpp"

namespace mergemu::cli {

[[nodiscard]] int RunSimulate(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunOptimize(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunReproduce(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunRun(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunCheckScenario(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunPlot(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunPlanMerge(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunDataset(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunTrain(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunEnsemble(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunPredict(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunEvaluateNet(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunBatch(const std::vector<std::string>& args, Io io);
[[nodiscard]] int RunReport(const std::vector<std::string>& args, Io io);

}  // namespace mergemu::cli
