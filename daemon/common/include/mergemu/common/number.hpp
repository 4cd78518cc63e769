// Numbers as text for messages and command lines: the shortest form that reads back as the same
// value (0.1 stays "0.1", 5.0 is "5", 1e-6 is "1e-06"), so an error shows what was written.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>

namespace mergemu::common {

[[nodiscard]] std::string FormatNumber(double value);
[[nodiscard]] std::string FormatNumber(long long value);
[[nodiscard]] std::string FormatNumber(unsigned long long value);

// Every other arithmetic type through the widest of its kind.
template <typename T>
requires std::is_arithmetic_v<T> &&(!std::is_same_v<T, bool>) [[nodiscard]] std::string
    FormatNumber(T value) {
  if constexpr (std::is_floating_point_v<T>) {
    return FormatNumber(static_cast<double>(value));
  } else if constexpr (std::is_signed_v<T>) {
    return FormatNumber(static_cast<long long>(value));
  } else {
    return FormatNumber(static_cast<unsigned long long>(value));
  }
}

}  // namespace mergemu::common
