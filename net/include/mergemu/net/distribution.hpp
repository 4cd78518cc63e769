// Named distributions of initial conditions for the mu network's data sets. Their values live in
// config/distributions.json (mapped by the config layer); this header holds the shapes and the
// draws. Sample i of a seed is a pure function of (seed, i) through model::StreamFor, so a data
// set is the same whatever the thread count.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/sampling.hpp"

namespace mergemu::net {

// The state just after a ramp vehicle merged into a main-road zone (seed Section 5). The
// vehicles - 1 main-road vehicles have spacings uniform in (spacing_min_m, spacing_max_m) and
// speeds uniform in (speed_min_mps, speed_max_mps). The merged vehicle takes a uniformly drawn
// place among them: between two main-road vehicles it splits their gap uniformly, keeping at
// least merged_gap_min_m to both; ahead of the leader or behind the last it sits at a gap
// uniform in (merged_gap_min_m, spacing_max_m). Its speed is uniform in
// (merged_speed_min_mps, merged_speed_max_mps): the seed draws the merging speed from
// [23 m/s, v_max] (Section 5).
struct MergeDistribution {
  int vehicles{7};
  double spacing_min_m{30.0};
  double spacing_max_m{120.0};
  double speed_min_mps{27.0};
  double speed_max_mps{33.0};
  double merged_gap_min_m{10.0};
  double merged_speed_min_mps{23.0};
  double merged_speed_max_mps{35.0};

  // vehicles in [2, 10000], ranges ordered and finite, merged_gap_min_m > 0 and
  // spacing_min_m >= 2 merged_gap_min_m (so every main-road gap can take the merged vehicle).
  [[nodiscard]] std::optional<common::FieldError> Validate() const;

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(vehicles));
    a->Visit(MERGEMU_NVP(spacing_min_m));
    a->Visit(MERGEMU_NVP(spacing_max_m));
    a->Visit(MERGEMU_NVP(speed_min_mps));
    a->Visit(MERGEMU_NVP(speed_max_mps));
    a->Visit(MERGEMU_NVP(merged_gap_min_m));
    a->Visit(MERGEMU_NVP(merged_speed_min_mps));
    a->Visit(MERGEMU_NVP(merged_speed_max_mps));
  }
};

[[nodiscard]] model::PlatoonState SampleMerge(const MergeDistribution& d, std::uint64_t seed,
                                              std::uint64_t index);

// One named distribution: the seed's Section 4 box or a post-merge one.
using ZoneDistribution = std::variant<model::BoxDistribution, MergeDistribution>;

[[nodiscard]] model::PlatoonState Sample(const ZoneDistribution& d, std::uint64_t seed,
                                         std::uint64_t index);

}  // namespace mergemu::net
