// What a batch runs: the (seed, policy) pairs of a seed list and a policy list, and the slice of
// them one shard runs, so that N shards run every pair exactly once between them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/common/field_error.hpp"

namespace mergemu::batch {

// "1-50", "7", "1,3,10-12": ascending ranges, no duplicates. nullopt with `message` set
// ("--seeds = ...: expected ...") otherwise.
[[nodiscard]] std::optional<std::vector<std::uint64_t>> ParseSeeds(const std::string& text,
                                                                   std::string* message);

// A policy of the batch: "fixed:M" (mu = M > 0), "learned" (the network's mu, certified),
// "learned-raw" (the network's mu unchecked) or "optimal", as `mergemu run --policy` takes them,
// optionally at a penetration rate: "learned@0.5" (`mergemu run --penetration 0.5`).
// `label` is the text as given, used in outputs; `dir_name` is the label with ':' replaced by '-'.
struct PolicySpec {
  std::string label;
  std::string kind;  // fixed, learned, learned-raw or optimal (run's --policy).
  std::optional<double> fixed_mu;
  std::optional<double> penetration;  // The run's --penetration; none: the config's.

  [[nodiscard]] std::string dir_name() const;
  // The label without its "@P": the policy whatever the penetration.
  [[nodiscard]] std::string policy_label() const;
};
[[nodiscard]] std::optional<std::vector<PolicySpec>> ParsePolicies(const std::string& text,
                                                                   std::string* message);

// "0.25,0.5,1": distinct shares in [0, 1], at least one. nullopt with `message` set
// ("--penetrations = ...: ...") otherwise.
[[nodiscard]] std::optional<std::vector<double>> ParsePenetrations(const std::string& text,
                                                                   std::string* message);

// Every policy at every penetration, penetration-major (the policies in order at the first
// penetration, then at the second, ...), labelled "<label>@<P>". nullopt with `message` set when
// a policy already names its penetration.
[[nodiscard]] std::optional<std::vector<PolicySpec>> AtPenetrations(
    const std::vector<PolicySpec>& policies, const std::vector<double>& penetrations,
    std::string* message);

// Per policy, the index of the policy it is compared against: the first one at the same
// penetration (itself when it is that one). Without penetrations, 0 for all: the first policy.
[[nodiscard]] std::vector<std::size_t> BaselineIndices(const std::vector<PolicySpec>& policies);

// Shard i of N, 1 <= i <= N (as Slurm array indices 1..N and GNU parallel's {#}).
struct Shard {
  std::size_t index{1};
  std::size_t count{1};

  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};
// "i/N"; nullopt with `message` set when it does not parse or is not a valid shard.
[[nodiscard]] std::optional<Shard> ParseShard(const std::string& text, std::string* message);

struct RunKey {
  std::uint64_t seed{0};
  std::size_t policy{0};  // Index into the policy list.

  friend bool operator==(const RunKey&, const RunKey&) = default;
};

// Every pair, seed-major (seed 1 under each policy, then seed 2, ...); pair k belongs to shard
// (k mod N) + 1, so each shard gets every policy in near-equal numbers.
[[nodiscard]] std::vector<RunKey> ShardSlice(const std::vector<std::uint64_t>& seeds,
                                             std::size_t policies, const Shard& shard);

}  // namespace mergemu::batch
