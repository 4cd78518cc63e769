// JSON value helpers shared by the network's file mappings (weights file, data sets).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config::detail {

inline std::string Element(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// The value under `key`, or a ConfigError "(missing)" naming what was expected.
inline const nlohmann::json& Required(ObjectReader& r, const char* key, const char* expected) {
  const nlohmann::json* v = r.Find(key);
  if (v == nullptr) throw ConfigError(r.PathOf(key), "(missing)", expected);
  return *v;
}

inline double ReadFinite(const nlohmann::json& v, const std::string& path) {
  if (!v.is_number()) throw ConfigError(path, Show(v), "a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw ConfigError(path, Show(v), "a finite number");
  return d;
}

// An array of finite numbers; of `expected_size` elements unless that is negative.
inline Eigen::VectorXd ReadVector(const nlohmann::json& v, const std::string& path,
                                  Eigen::Index expected_size) {
  if (!v.is_array()) throw ConfigError(path, Show(v), "an array of numbers");
  if (expected_size >= 0 && static_cast<Eigen::Index>(v.size()) != expected_size) {
    throw ConfigError(path, std::to_string(v.size()) + " elements",
                      std::to_string(expected_size) + " elements");
  }
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    out(static_cast<Eigen::Index>(i)) = ReadFinite(v[i], Element(path, i));
  }
  return out;
}

inline nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

}  // namespace mergemu::config::detail
