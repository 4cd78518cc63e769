#include "mergemu/common/number.hpp"

#include <charconv>
#include <cmath>

namespace mergemu::common {
namespace {

template <typename T>
std::string ToChars(T value) {
  char text[40];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

}  // namespace

std::string FormatNumber(double value) {
  // to_chars writes "inf" and "nan"; messages show them as JSON-minded readers expect.
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return ToChars(value);
}

std::string FormatNumber(long long value) { return ToChars(value); }

std::string FormatNumber(unsigned long long value) { return ToChars(value); }

}  // namespace mergemu::common
