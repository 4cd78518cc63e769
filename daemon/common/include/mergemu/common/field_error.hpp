// A bad parameter, as every struct's Validate() reports it: the field (a dotted path inside the
// struct, "planner.min_time_gap_s"), the value as written ("-5", "\"\"") and what was expected
// ("a finite value > 0"). The config layer puts the JSON path of the struct in front of the
// field; other callers print Message().
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include "mergemu/common/number.hpp"

namespace mergemu::common {

struct FieldError {
  std::string field;
  std::string value;
  std::string expected;

  // "field = value: expected what".
  [[nodiscard]] std::string Message() const;
  // The same error with `section.` in front of the field ("zone" + "upstream_m").
  [[nodiscard]] FieldError Under(std::string_view section) const;

  friend bool operator==(const FieldError&, const FieldError&) = default;
};

// A string value as it is shown in an error: in double quotes, with " and \ escaped.
[[nodiscard]] std::string Quoted(std::string_view text);

// The error for `field` holding `value`: numbers in their shortest exact form (FormatNumber),
// booleans as true/false, strings quoted. A check then reads
//   if (bad) return Invalid("field", field, "a finite value > 0");
template <typename T>
[[nodiscard]] FieldError Invalid(std::string field, const T& value, std::string expected) {
  std::string shown;
  if constexpr (std::is_same_v<T, bool>) {
    shown = value ? "true" : "false";
  } else if constexpr (std::is_arithmetic_v<T>) {
    shown = FormatNumber(value);
  } else {
    shown = Quoted(std::string_view(value));
  }
  return FieldError{std::move(field), std::move(shown), std::move(expected)};
}

// A section's error under its name, or nothing when the section is valid.
[[nodiscard]] inline std::optional<FieldError> Within(std::string_view section,
                                                      const std::optional<FieldError>& error) {
  if (!error) return std::nullopt;
  return error->Under(section);
}

}  // namespace mergemu::common
