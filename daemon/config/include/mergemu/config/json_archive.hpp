// The one mapping between parameter structs and JSON. Each struct names its fields once in
// `template <class Archive> void Serialize(Archive* a)` (mergemu/common/name_value.hpp); these
// two archives read and write any such struct:
//
//   JsonReadArchive::Read(j, "coordinator.zone", zone);   // strict, then zone.Validate()
//   nlohmann::json j = JsonWriteArchive::Write(zone);     // every field
//
// Reading keeps the config's rules: keys absent from the JSON keep the struct's defaults; an
// unknown key, a value of the wrong type, a non-finite number, a fractional integer or an enum
// name its layer does not know is a ConfigError naming the JSON path ("coordinator.zone.
// upstream_m"), the value and what was expected; then the struct's Validate(), when it has one,
// reports its first bad field under the same path. The key of a field is its name.
#pragma once

#include <concepts>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

class JsonReadArchive;
class JsonWriteArchive;

// A struct with a field list.
template <typename T>
concept Serializable = requires(T& t, JsonReadArchive* r, JsonWriteArchive* w) {
  t.Serialize(r);
  t.Serialize(w);
};

template <typename T>
concept Validatable = requires(const T& t) {
  { t.Validate() } -> std::same_as<std::optional<common::FieldError>>;
};

// An enum whose layer declares EnumNames(E) (found by argument-dependent lookup).
template <typename E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
  EnumNames(e);
};

// "one of \"a\", \"b\"" for an enum's names.
template <NamedEnum E>
[[nodiscard]] std::string ExpectedNames() {
  std::string out = "one of";
  bool first = true;
  for (const auto& e : EnumNames(E{})) {
    out += std::string(first ? " \"" : ", \"") + e.name + "\"";
    first = false;
  }
  return out;
}

class JsonReadArchive {
 public:
  // Reads `j` over the values already in `out` and validates it; errors are named under `path`.
  template <Serializable T>
  static void Read(const nlohmann::json& j, const std::string& path, T& out) {
    JsonReadArchive archive(j, path);
    out.Serialize(&archive);
    archive.reader_.Finish();
    if constexpr (Validatable<T>) ThrowIfInvalid(out.Validate(), path);
  }

  template <typename T>
  void Visit(const common::NameValue<T>& field) {
    ReadField(field.name, *field.value);
  }

 private:
  JsonReadArchive(const nlohmann::json& j, std::string path) : reader_(j, std::move(path)) {}

  template <typename T>
  void ReadField(const char* key, T& value) {
    if constexpr (Serializable<T>) {
      if (const nlohmann::json* v = reader_.Find(key)) Read(*v, reader_.PathOf(key), value);
    } else if constexpr (NamedEnum<T>) {
      ReadEnum(key, value);
    } else {
      reader_.Read(key, value);
    }
  }

  template <NamedEnum E>
  void ReadEnum(const char* key, E& value) {
    const nlohmann::json* v = reader_.Find(key);
    if (v == nullptr) return;
    const std::optional<E> parsed =
        v->is_string() ? common::ValueNamed<E>(v->get<std::string>()) : std::nullopt;
    if (!parsed) throw ConfigError(reader_.PathOf(key), Show(*v), ExpectedNames<E>());
    value = *parsed;
  }

  ObjectReader reader_;
};

template <Serializable T>
[[nodiscard]] nlohmann::json ToJson(const T& value);

class JsonWriteArchive {
 public:
  // Every field of `value` as a JSON object (nested structs as objects, enums by name, an
  // unset optional as null).
  template <Serializable T>
  [[nodiscard]] static nlohmann::json Write(const T& value) {
    JsonWriteArchive archive;
    // Serialize takes a mutable struct so that one field list serves both directions; writing
    // only reads the fields.
    const_cast<T&>(value).Serialize(&archive);
    return std::move(archive.out_);
  }

  template <typename T>
  void Visit(const common::NameValue<T>& field) {
    out_[field.name] = ToValue(*field.value);
  }

 private:
  template <typename T>
  static nlohmann::json ToValue(const T& value) {
    if constexpr (Serializable<T>) {
      // Through ToJson, so that a section with its own writer (the endpoint's hidden token)
      // is written by it.
      return ToJson(value);
    } else if constexpr (NamedEnum<T>) {
      const char* name = common::NameOf(value);
      return name != nullptr ? nlohmann::json(name) : nlohmann::json(ToString(value));
    } else if constexpr (std::is_same_v<T, std::optional<double>>) {
      return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
    } else {
      return nlohmann::json(value);
    }
  }

  nlohmann::json out_ = nlohmann::json::object();
};

// The generic mappings, for every struct with a field list.
template <Serializable T>
void FromJson(const nlohmann::json& j, const std::string& path, T& out) {
  JsonReadArchive::Read(j, path, out);
}

template <Serializable T>
nlohmann::json ToJson(const T& value) {
  return JsonWriteArchive::Write(value);
}

}  // namespace mergemu::config
