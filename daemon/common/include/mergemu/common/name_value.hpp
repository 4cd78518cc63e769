// The field lists of parameter structs, free of any file format. Each struct names its fields
// once, in a member template that an archive (config::JsonReadArchive, JsonWriteArchive) calls:
//
//   template <class Archive>
//   void Serialize(Archive* a) {
//     a->Visit(MERGEMU_NVP(min_spacing_m));
//     a->Visit(MERGEMU_NVP(max_speed_mps));
//   }
//
// The field's name is its key in files. A nested struct with its own Serialize is a nested
// object; an enum is written by name, through an EnumNames(E) table its layer declares next to
// the enum and finds by argument-dependent lookup:
//
//   inline constexpr common::EnumName<CostRule> kCostRuleNames[] = {{CostRule::kRk4, "rk4"}, ...};
//   constexpr std::span<const common::EnumName<CostRule>> EnumNames(CostRule) { return ...; }
#pragma once

#include <optional>
#include <span>
#include <string_view>

namespace mergemu::common {

template <typename T>
struct NameValue {
  const char* name;
  T* value;
};

template <typename T>
constexpr NameValue<T> MakeNameValue(const char* name, T* value) {
  return NameValue<T>{name, value};
}

// One selectable value of an enum and its name in files and on the command line.
template <typename E>
struct EnumName {
  E value;
  const char* name;
};

// The name of `value` in its layer's table; nullptr when it has none.
template <typename E>
[[nodiscard]] constexpr const char* NameOf(E value) {
  for (const EnumName<E>& e : EnumNames(E{})) {
    if (e.value == value) return e.name;
  }
  return nullptr;
}

// The value called `name` in its layer's table; nullopt for any other text.
template <typename E>
[[nodiscard]] constexpr std::optional<E> ValueNamed(std::string_view name) {
  for (const EnumName<E>& e : EnumNames(E{})) {
    if (name == e.name) return e.value;
  }
  return std::nullopt;
}

}  // namespace mergemu::common

// A struct member as a name-value pair: MERGEMU_NVP(min_spacing_m) names it "min_spacing_m".
#define MERGEMU_NVP(member) ::mergemu::common::MakeNameValue(#member, &(member))
