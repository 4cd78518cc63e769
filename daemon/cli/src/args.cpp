#include "args.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "mergemu/config/bounded_file.hpp"

namespace mergemu::cli {

Args::Args(const std::vector<std::string>& argv, const std::vector<FlagSpec>& specs,
           std::size_t positional) {
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    if (a.rfind("--", 0) != 0) {
      if (positional_.size() >= positional) {
        throw UsageError("unexpected argument '" + a + "'");
      }
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2);
    std::optional<std::string> inline_value;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const auto spec =
        std::find_if(specs.begin(), specs.end(), [&](const FlagSpec& s) { return s.name == name; });
    if (spec == specs.end()) throw UsageError("unknown flag --" + name);
    if (spec->argument.empty()) {
      if (inline_value) throw UsageError("--" + name + " takes no value");
      values_[name] = "true";
    } else if (inline_value) {
      values_[name] = *inline_value;
    } else {
      if (i + 1 >= argv.size()) throw UsageError("--" + name + " needs a value " + spec->argument);
      values_[name] = argv[++i];
    }
  }
}

std::optional<std::string> Args::Get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::optional<double> Args::GetDouble(const std::string& name, double lo, double hi,
                                      const char* what) const {
  const auto text = Get(name);
  if (!text) return std::nullopt;
  double v = 0.0;
  const char* end = text->data() + text->size();
  const auto [ptr, ec] = std::from_chars(text->data(), end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream out;
    out << "--" << name << " = " << config::Excerpt(*text, config::kQuotedLimitBytes / 2)
        << ": expected " << what << " in [" << lo << ", " << hi << "]";
    if (ec == std::errc::result_out_of_range) out << " (it is out of range of a double)";
    throw UsageError(out.str());
  }
  return v;
}

std::optional<long> Args::GetLong(const std::string& name, long lo, long hi) const {
  const auto text = Get(name);
  if (!text) return std::nullopt;
  long v = 0;
  const char* end = text->data() + text->size();
  const auto [ptr, ec] = std::from_chars(text->data(), end, v);
  if (ec != std::errc() || ptr != end || v < lo || v > hi) {
    std::ostringstream out;
    out << "--" << name << " = " << config::Excerpt(*text, config::kQuotedLimitBytes / 2)
        << ": expected an integer in [" << lo << ", " << hi << "]";
    throw UsageError(out.str());
  }
  return v;
}

std::string FlagHelp(const std::vector<FlagSpec>& specs) {
  std::ostringstream out;
  for (const FlagSpec& s : specs) {
    std::string left = "  --" + s.name + (s.argument.empty() ? "" : " " + s.argument);
    if (left.size() < 24)
      left.resize(24, ' ');
    else
      left += "  ";
    out << left << s.help << "\n";
  }
  out << "  --help                show this text\n";
  return out.str();
}

}  // namespace mergemu::cli
