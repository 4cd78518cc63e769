#include "mergemu/batch/plan.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "mergemu/common/number.hpp"

namespace mergemu::batch {
namespace {

// A whole non-negative decimal number, all of `text`.
std::optional<std::uint64_t> ParseUnsigned(const std::string& text) {
  if (text.empty() || text.size() > 18) return std::nullopt;
  for (char c : text)
    if (c < '0' || c > '9') return std::nullopt;
  return std::stoull(text);
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

}  // namespace

std::optional<std::vector<std::uint64_t>> ParseSeeds(const std::string& text,
                                                     std::string* message) {
  const std::string expected =
      "--seeds = " + text + ": expected ascending seeds and ranges such as 1-50 or 1,3,10-12";
  std::vector<std::uint64_t> seeds;
  for (const std::string& part : Split(text, ',')) {
    const auto dash = part.find('-');
    const auto lo = ParseUnsigned(part.substr(0, dash));
    const auto hi = dash == std::string::npos ? lo : ParseUnsigned(part.substr(dash + 1));
    if (!lo || !hi || *hi < *lo || (!seeds.empty() && *lo <= seeds.back()) ||
        *hi - *lo >= 1000000) {
      *message = expected;
      return std::nullopt;
    }
    for (std::uint64_t s = *lo; s <= *hi; ++s) seeds.push_back(s);
  }
  if (seeds.empty()) {
    *message = expected;
    return std::nullopt;
  }
  return seeds;
}

std::string PolicySpec::dir_name() const {
  std::string name = label;
  for (char& c : name)
    if (c == ':') c = '-';
  return name;
}

std::string PolicySpec::policy_label() const { return label.substr(0, label.find('@')); }

namespace {

// A share in [0, 1], all of `text`.
std::optional<double> ParseShare(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0 || !(v >= 0.0 && v <= 1.0)) return std::nullopt;
  return v;
}

// "learned", "fixed:0.5" (the part before any "@P") into `spec`; false when it is no policy.
bool ParsePolicyKind(const std::string& part, PolicySpec& spec) {
  if (part == "learned" || part == "learned-raw" || part == "optimal") {
    spec.kind = part;
    return true;
  }
  if (part.rfind("fixed:", 0) != 0) return false;
  const std::string number = part.substr(6);
  char* end = nullptr;
  errno = 0;
  const double mu = std::strtod(number.c_str(), &end);
  if (number.empty() || *end != '\0' || errno != 0 || !std::isfinite(mu) || mu <= 0.0) {
    return false;
  }
  spec.kind = "fixed";
  spec.fixed_mu = mu;
  return true;
}

}  // namespace

std::optional<std::vector<PolicySpec>> ParsePolicies(const std::string& text,
                                                     std::string* message) {
  std::vector<PolicySpec> policies;
  for (const std::string& part : Split(text, ',')) {
    PolicySpec spec;
    spec.label = part;
    const auto at = part.find('@');
    if (!ParsePolicyKind(part.substr(0, at), spec)) {
      *message = "--policies = " + text + ": '" + part +
                 "' expected fixed:M, learned, learned-raw or optimal (M > 0), optionally @P "
                 "with P in [0, 1]";
      return std::nullopt;
    }
    if (at != std::string::npos) {
      spec.penetration = ParseShare(part.substr(at + 1));
      if (!spec.penetration) {
        *message = "--policies = " + text + ": '" + part + "' expected @P with P in [0, 1]";
        return std::nullopt;
      }
    }
    for (const PolicySpec& other : policies) {
      if (other.label == spec.label) {
        *message = "--policies = " + text + ": '" + part + "' given twice";
        return std::nullopt;
      }
    }
    policies.push_back(spec);
  }
  if (policies.empty()) {
    *message = "--policies = " + text + ": expected at least one policy";
    return std::nullopt;
  }
  return policies;
}

std::optional<std::vector<double>> ParsePenetrations(const std::string& text,
                                                     std::string* message) {
  std::vector<double> shares;
  for (const std::string& part : Split(text, ',')) {
    const std::optional<double> share = ParseShare(part);
    if (!share) {
      *message = "--penetrations = " + text + ": '" + part + "' expected a share in [0, 1]";
      return std::nullopt;
    }
    if (std::find(shares.begin(), shares.end(), *share) != shares.end()) {
      *message = "--penetrations = " + text + ": '" + part + "' given twice";
      return std::nullopt;
    }
    shares.push_back(*share);
  }
  if (shares.empty()) {
    *message = "--penetrations = " + text + ": expected at least one share in [0, 1]";
    return std::nullopt;
  }
  return shares;
}

std::optional<std::vector<PolicySpec>> AtPenetrations(const std::vector<PolicySpec>& policies,
                                                      const std::vector<double>& penetrations,
                                                      std::string* message) {
  std::vector<PolicySpec> out;
  for (const double p : penetrations) {
    for (const PolicySpec& policy : policies) {
      if (policy.penetration) {
        *message = "--penetrations: the policy '" + policy.label +
                   "' already names its penetration (give one or the other)";
        return std::nullopt;
      }
      PolicySpec spec = policy;
      spec.penetration = p;
      spec.label += "@" + common::FormatNumber(p);
      out.push_back(std::move(spec));
    }
  }
  return out;
}

std::vector<std::size_t> BaselineIndices(const std::vector<PolicySpec>& policies) {
  std::vector<std::size_t> baselines;
  for (const PolicySpec& policy : policies) {
    std::size_t first = 0;
    while (policies[first].penetration != policy.penetration) ++first;
    baselines.push_back(first);
  }
  return baselines;
}

std::optional<common::FieldError> Shard::Validate() const {
  if (count < 1 || index < 1 || index > count) {
    return common::FieldError{"shard", std::to_string(index) + "/" + std::to_string(count),
                              "i/N with 1 <= i <= N"};
  }
  return std::nullopt;
}

std::optional<Shard> ParseShard(const std::string& text, std::string* message) {
  const auto slash = text.find('/');
  const auto i = slash == std::string::npos ? std::nullopt : ParseUnsigned(text.substr(0, slash));
  const auto n = slash == std::string::npos ? std::nullopt : ParseUnsigned(text.substr(slash + 1));
  if (!i || !n) {
    *message = "--shard = " + text + ": expected i/N with 1 <= i <= N";
    return std::nullopt;
  }
  const Shard shard{static_cast<std::size_t>(*i), static_cast<std::size_t>(*n)};
  if (const auto error = shard.Validate()) {
    *message = "--" + error->Message();
    return std::nullopt;
  }
  return shard;
}

std::vector<RunKey> ShardSlice(const std::vector<std::uint64_t>& seeds, std::size_t policies,
                               const Shard& shard) {
  std::vector<RunKey> slice;
  std::size_t k = 0;
  for (std::uint64_t seed : seeds) {
    for (std::size_t p = 0; p < policies; ++p, ++k) {
      if (k % shard.count + 1 == shard.index) slice.push_back({seed, p});
    }
  }
  return slice;
}

}  // namespace mergemu::batch
