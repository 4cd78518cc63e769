// Strict reading of JSON objects into parameter structs: every key known, every value of the
// expected type and finite, every error naming the JSON path, the value and what was expected.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/common/field_error.hpp"

namespace mergemu::config {

// A bad value in a config file or an input line. what() reads
// "<path> = <value>: expected <expected>".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string path, std::string value, std::string expected);
  const std::string& path() const { return path_; }
  const std::string& value() const { return value_; }
  const std::string& expected() const { return expected_; }

 private:
  std::string path_;
  std::string value_;
  std::string expected_;
};

// "a.b" + "c" -> "a.b.c"; "" + "c" -> "c".
[[nodiscard]] std::string JoinPath(const std::string& parent, const std::string& key);

// A short rendering of a JSON value for messages (long values are cut).
[[nodiscard]] std::string Show(const nlohmann::json& value);

// Reads the keys of one JSON object; Finish() rejects the keys nobody asked for.
class ObjectReader {
 public:
  ObjectReader(const nlohmann::json& object, std::string path);

  // Each Read leaves `field` as it is when the key is absent (defaults live in the structs).
  void Read(const char* key, double& field);
  void Read(const char* key, int& field);
  void Read(const char* key, long& field);
  // An integer >= 0 that fits in a long (a seed, a size).
  void Read(const char* key, unsigned long& field);
  void Read(const char* key, bool& field);
  void Read(const char* key, std::string& field);
  // null clears the field.
  void Read(const char* key, std::optional<double>& field);
  void Read(const char* key, std::vector<std::string>& field);
  void Read(const char* key, std::vector<int>& field);
  void Read(const char* key, std::vector<double>& field);

  // The value under `key` (for nested objects and arrays), or nullptr when absent.
  const nlohmann::json* Find(const char* key);
  [[nodiscard]] std::string PathOf(const char* key) const { return JoinPath(path_, key); }
  [[nodiscard]] const std::string& path() const { return path_; }

  // Throws ConfigError for the first key that no Read or Find asked for.
  void Finish() const;

 private:
  const nlohmann::json& object_;
  std::string path_;
  std::set<std::string> known_;
};

// A struct's Validate() result as a ConfigError, its field under `path`; nothing when valid.
void ThrowIfInvalid(const std::optional<common::FieldError>& error, const std::string& path);

}  // namespace mergemu::config
