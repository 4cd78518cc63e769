#include "mergemu/common/field_error.hpp"

namespace mergemu::common {

std::string FieldError::Message() const { return field + " = " + value + ": expected " + expected; }

FieldError FieldError::Under(std::string_view section) const {
  FieldError out = *this;
  if (!section.empty()) out.field = std::string(section) + (field.empty() ? "" : ".") + field;
  return out;
}

std::string Quoted(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace mergemu::common
