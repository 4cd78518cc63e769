// A small flag parser: `--name value` and `--name=value`, boolean `--name`, and --help.
#pragma once

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace mergemu::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FlagSpec {
  std::string name;      // Without the dashes.
  std::string argument;  // Placeholder shown in help ("FILE"); empty for a boolean flag.
  std::string help;
};

class Args {
 public:
  // Throws UsageError for an unknown flag, a missing value or a stray positional argument
  // (beyond `positional` of them).
  Args(const std::vector<std::string>& argv, const std::vector<FlagSpec>& specs,
       std::size_t positional = 0);

  [[nodiscard]] bool Has(const std::string& name) const { return values_.count(name) > 0; }
  [[nodiscard]] std::optional<std::string> Get(const std::string& name) const;
  // Parsed numbers; UsageError naming the flag and value when it does not parse or is out of
  // [lo, hi]: "--NAME = TEXT: expected <what> in [lo, hi]". `what` is the word the flag's config
  // key uses for it ("a share" for loop.penetration), so both say the same.
  [[nodiscard]] std::optional<double> GetDouble(const std::string& name, double lo, double hi,
                                                const char* what = "a number") const;
  [[nodiscard]] std::optional<long> GetLong(const std::string& name, long lo, long hi) const;
  [[nodiscard]] const std::vector<std::string>& positional() const { return positional_; }
  [[nodiscard]] bool help() const { return help_; }

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
  bool help_{false};
};

// "  --name ARG   help" lines for a usage text.
[[nodiscard]] std::string FlagHelp(const std::vector<FlagSpec>& specs);

}  // namespace mergemu::cli
