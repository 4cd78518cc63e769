#include "mergemu/config/json_reader.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace mergemu::config {

ConfigError::ConfigError(std::string path, std::string value, std::string expected)
    : std::runtime_error(path + " = " + value + ": expected " + expected),
      path_(std::move(path)),
      value_(std::move(value)),
      expected_(std::move(expected)) {}

std::string JoinPath(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string Show(const nlohmann::json& value) {
  std::string text = value.dump();
  constexpr std::size_t kMaxShown = 60;
  if (text.size() > kMaxShown) text = text.substr(0, kMaxShown) + "...";
  return text;
}

ObjectReader::ObjectReader(const nlohmann::json& object, std::string path)
    : object_(object), path_(std::move(path)) {
  if (!object_.is_object()) {
    throw ConfigError(path_.empty() ? "(top level)" : path_, Show(object_), "a JSON object");
  }
}

const nlohmann::json* ObjectReader::Find(const char* key) {
  known_.insert(key);
  const auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

void ObjectReader::Read(const char* key, double& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  if (!v->is_number()) throw ConfigError(PathOf(key), Show(*v), "a number");
  const double d = v->get<double>();
  if (!std::isfinite(d)) throw ConfigError(PathOf(key), Show(*v), "a finite number");
  field = d;
}

void ObjectReader::Read(const char* key, long& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  // An unsigned value beyond long (18446744073709551615) would wrap to a negative one.
  if (v->is_number_integer() &&
      !(v->is_number_unsigned() &&
        v->get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<long>::max()))) {
    field = v->get<long>();
    return;
  }
  // 40.0 is accepted as 40; 40.5 is not.
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9e15) {
      field = static_cast<long>(d);
      return;
    }
  }
  throw ConfigError(PathOf(key), Show(*v), "an integer");
}

void ObjectReader::Read(const char* key, unsigned long& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  long wide = 0;
  Read(key, wide);
  if (wide < 0) throw ConfigError(PathOf(key), std::to_string(wide), "an integer >= 0");
  field = static_cast<unsigned long>(wide);
}

void ObjectReader::Read(const char* key, int& field) {
  long wide = field;
  Read(key, wide);
  if (wide < std::numeric_limits<int>::min() || wide > std::numeric_limits<int>::max()) {
    throw ConfigError(PathOf(key), std::to_string(wide), "an integer that fits in 32 bits");
  }
  field = static_cast<int>(wide);
}

void ObjectReader::Read(const char* key, bool& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  if (!v->is_boolean()) throw ConfigError(PathOf(key), Show(*v), "true or false");
  field = v->get<bool>();
}

void ObjectReader::Read(const char* key, std::string& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  if (!v->is_string()) throw ConfigError(PathOf(key), Show(*v), "a string");
  field = v->get<std::string>();
}

void ObjectReader::Read(const char* key, std::optional<double>& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  if (v->is_null()) {
    field.reset();
    return;
  }
  double d = 0.0;
  Read(key, d);
  field = d;
}

namespace {

// Each element of the array under `path` through `read` (which throws for a bad one).
template <typename T, typename ReadElement>
std::vector<T> ReadArray(const nlohmann::json& v, const std::string& path, const char* expected,
                         ReadElement read) {
  if (!v.is_array()) throw ConfigError(path, Show(v), expected);
  std::vector<T> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    out.push_back(read(v[i], path + "[" + std::to_string(i) + "]"));
  }
  return out;
}

}  // namespace

void ObjectReader::Read(const char* key, std::vector<std::string>& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  field = ReadArray<std::string>(*v, PathOf(key), "an array of strings",
                                 [](const nlohmann::json& e, const std::string& path) {
                                   if (!e.is_string()) throw ConfigError(path, Show(e), "a string");
                                   return e.get<std::string>();
                                 });
}

void ObjectReader::Read(const char* key, std::vector<int>& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  field = ReadArray<int>(*v, PathOf(key), "an array of integers",
                         [](const nlohmann::json& e, const std::string& path) {
                           const nlohmann::json one = {{"element", e}};
                           ObjectReader r(one, "");
                           int i = 0;
                           try {
                             r.Read("element", i);
                           } catch (const ConfigError& error) {
                             throw ConfigError(path, error.value(), error.expected());
                           }
                           return i;
                         });
}

void ObjectReader::Read(const char* key, std::vector<double>& field) {
  const nlohmann::json* v = Find(key);
  if (v == nullptr) return;
  field = ReadArray<double>(*v, PathOf(key), "an array of numbers",
                            [](const nlohmann::json& e, const std::string& path) {
                              if (!e.is_number()) throw ConfigError(path, Show(e), "a number");
                              const double d = e.get<double>();
                              if (!std::isfinite(d)) {
                                throw ConfigError(path, Show(e), "a finite number");
                              }
                              return d;
                            });
}

void ObjectReader::Finish() const {
  for (const auto& [key, value] : object_.items()) {
    if (known_.count(key) == 0) {
      std::string list;
      for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
      throw ConfigError(JoinPath(path_, key), Show(value),
                        "no such key here (known keys: " + list + ")");
    }
  }
}

void ThrowIfInvalid(const std::optional<common::FieldError>& error, const std::string& path) {
  if (!error) return;
  throw ConfigError(JoinPath(path, error->field), error->value, error->expected);
}

}  // namespace mergemu::config
