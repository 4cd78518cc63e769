// Seeded draws of initial conditions. Sample i of a seed is a pure function of (seed, i), so a
// data set is the same whatever the number of threads that draws it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/model/closed_loop.hpp"

namespace mergemu::model {

// SplitMix64 (Steele, Lea, Flood 2014): a small, well-mixed 64-bit generator whose output does
// not depend on the standard library, unlike std::uniform_real_distribution.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next();
  // Uniform on [lo, hi), 53 random bits.
  double Uniform(double lo, double hi);

 private:
  std::uint64_t state_;
};

// The generator for sample `index` of `seed`: independent streams per sample.
[[nodiscard]] SplitMix64 StreamFor(std::uint64_t seed, std::uint64_t index);

// Spacings s_i(0) and speeds v_i(0) drawn independently and uniformly from boxes, leader at 0.
// The seed's Section 4 box is the default: n = 7, s in (16, 24) m, v in (27, 34) m/s.
struct BoxDistribution {
  int vehicles{7};
  double spacing_min_m{16.0};
  double spacing_max_m{24.0};
  double speed_min_mps{27.0};
  double speed_max_mps{34.0};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(vehicles));
    a->Visit(MERGEMU_NVP(spacing_min_m));
    a->Visit(MERGEMU_NVP(spacing_max_m));
    a->Visit(MERGEMU_NVP(speed_min_mps));
    a->Visit(MERGEMU_NVP(speed_max_mps));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

[[nodiscard]] PlatoonState SampleBox(const BoxDistribution& box, std::uint64_t seed,
                                     std::uint64_t index);

}  // namespace mergemu::model
