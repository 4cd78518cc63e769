#include <exception>
#include <ostream>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::cli {
namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>&, Io);
};

constexpr Command kCommands[] = {
    {"simulate", "run the closed loop for initial conditions read as JSON lines", RunSimulate},
    {"optimize", "find the optimal gain mu (seed eq. 8) for each initial condition", RunOptimize},
    {"run", "co-simulate with SUMO: cruise control, merges, gains reassigned at each merge",
     RunRun},
    {"check-scenario", "check a network and config without running them; print what was found",
     RunCheckScenario},
    {"plot", "draw one run: a time-space diagram and chosen vehicles' speed and acceleration",
     RunPlot},
    {"reproduce", "reproduce a figure of the seed paper (section4)", RunReproduce},
    {"plan-merge", "plan ramp vehicles' cubic merge trajectories (seed Section 5)", RunPlanMerge},
    {"dataset", "draw initial conditions and solve each for mu* (network training data)",
     RunDataset},
    {"train", "train the mu network on data sets (seed Section 3.2)", RunTrain},
    {"ensemble", "combine trained networks into one ensemble file, its spread the doubt",
     RunEnsemble},
    {"predict", "the mu network's gain for each initial condition read as JSON lines", RunPredict},
    {"eval-net", "compare the mu network with the optimiser on a data set", RunEvaluateNet},
    {"batch", "seeded runs of each policy, one process each, compared pair by pair", RunBatch},
    {"report", "merge batch (shard) directories into one comparison, plots and report", RunReport},
};

void PrintUsage(std::ostream& out) {
  out << "usage: mergemu COMMAND [FLAGS]   (mergemu COMMAND --help for its flags)\n\ncommands:\n";
  for (const Command& c : kCommands) {
    std::string name = c.name;
    name.resize(16, ' ');
    out << "  " << name << c.summary << "\n";
  }
}

}  // namespace

int Run(const std::vector<std::string>& args, Io io) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    PrintUsage(args.empty() ? io.err : io.out);
    return args.empty() ? kExitBadInput : kExitOk;
  }
  for (const Command& c : kCommands) {
    if (args[0] != c.name) continue;
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    try {
      return c.run(rest, io);
    } catch (const UsageError& e) {
      io.err << "mergemu " << c.name << ": " << config::Excerpt(e.what(), kMessageLimitBytes)
             << " (see mergemu " << c.name << " --help)\n";
      return kExitBadInput;
    } catch (const config::ConfigError& e) {
      io.err << "mergemu " << c.name << ": " << config::Excerpt(e.what(), kMessageLimitBytes)
             << "\n";
      return kExitBadInput;
    } catch (const std::exception& e) {
      io.err << "mergemu " << c.name << ": " << config::Excerpt(e.what(), kMessageLimitBytes)
             << "\n";
      return kExitFailure;
    }
  }
  io.err << "mergemu: unknown command '" << args[0] << "'\n";
  PrintUsage(io.err);
  return kExitBadInput;
}

}  // namespace mergemu::cli
