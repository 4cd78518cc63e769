#include <ostream>
#include <sstream>

#include "args.hpp"
#include "commands.hpp"
#include "mergemu/config/network_set.hpp"

namespace mergemu::cli {
namespace {

const std::vector<FlagSpec> kFlags = {
    {"members", "FILES", "network weights files from mergemu train, comma-separated (required)"},
    {"out", "FILE", "ensemble file to write (required), e.g. net/weights/mu_net.json"},
};

constexpr const char* kHelp =
    "usage: mergemu ensemble --members FILES --out FILE\n\n"
    "Writes an ensemble file: the members' gains are combined by their geometric mean, and\n"
    "their spread, max ln mu_k - min ln mu_k, is the ensemble's doubt (docs/network.md). Each\n"
    "member is named as given, so relative to OUT's folder unless absolute, and pinned by its\n"
    "content hash. The members must have been trained for the same model; 1 to 4 of them.\n"
    "Any command that takes --weights (and coordinator.gain.weights) reads the file.\n\nflags:\n";

std::vector<std::string> CommaList(const std::string& list) {
  std::vector<std::string> out;
  std::istringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    if (item.empty()) throw UsageError("--members = " + list + ": expected no empty file name");
    out.push_back(item);
  }
  return out;
}

}  // namespace

int RunEnsemble(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const auto members = args.Get("members");
  const auto out = args.Get("out");
  if (!members || !out) throw UsageError("--members and --out are required");
  const std::vector<std::string> files = CommaList(*members);
  config::SaveEnsembleFile(*out, files);
  const config::NetworkSet set = config::LoadNetworkSet(*out);
  io.out << "wrote " << *out << " (" << set.content_hash << "): " << set.members.size()
         << " members\n";
  for (std::size_t k = 0; k < set.members.size(); ++k) {
    io.out << "  " << set.member_files[k] << " (" << set.members[k].content_hash << ")\n";
  }
  return kExitOk;
}

}  // namespace mergemu::cli
