// What a weights path names: one network file (weights_file.hpp), or an ensemble file that
// lists network files, each pinned by its content hash (net/mu_ensemble.hpp; docs/network.md,
// "Ensembles"):
//
//   {"format": "mergemu-mu-ensemble", "version": 1, "combine": "geometric_mean",
//    "members": [{"file": "mu_net.json", "content_hash": "fnv1a64:..."}, ...],
//    "content_hash": "fnv1a64:..."}
//
// A member's "file" is relative to the ensemble file's folder (or absolute). Read strictly: every
// member is loaded as a network file, its hash must equal the pinned one, and all members must
// have been trained for the same model.
#pragma once

#include <string>
#include <vector>

#include "mergemu/config/weights_file.hpp"
#include "mergemu/net/mu_ensemble.hpp"

namespace mergemu::config {

inline constexpr const char* kEnsembleFormat = "mergemu-mu-ensemble";
inline constexpr int kEnsembleVersion = 1;

struct NetworkSet {
  std::vector<NetFile> members;           // One for a network file.
  std::vector<std::string> member_files;  // As resolved; the file itself for a network file.
  std::string content_hash;               // The named file's own hash.
  bool ensemble{false};                   // The named file is an ensemble file.

  [[nodiscard]] const NetTrainedFor& trained_for() const { return members.front().trained_for; }
  // The members' weights as one ensemble (an ensemble of one for a network file).
  [[nodiscard]] net::MuEnsemble Ensemble() const;
};

// Reads FILE, either kind (ConfigError naming the file and the field on any fault; a member's
// errors name "members[k]" and the member's file).
[[nodiscard]] NetworkSet LoadNetworkSet(const std::string& file);
// As LoadNetworkSet, from the file's text; `file` names it in errors and places its members.
[[nodiscard]] NetworkSet ParseNetworkSet(const std::string& text, const std::string& file);

// Writes an ensemble file at `file` listing `member_files` as given (relative to `file`'s folder
// unless absolute), each loaded to pin its hash; refuses what LoadNetworkSet would refuse.
void SaveEnsembleFile(const std::string& file, const std::vector<std::string>& member_files);

// CheckTrainedFor for the set's model (every member was trained for the same one).
void CheckTrainedFor(const NetworkSet& set, const model::ControllerParams& controller,
                     const model::HorizonOptions& horizon, const model::AccelBounds& bounds,
                     const model::OptimizerOptions& optimizer);

}  // namespace mergemu::config
