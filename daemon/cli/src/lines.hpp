// Shared plumbing of the line-oriented subcommands: config and input opening, and the loop over
// JSON input lines with the project's error convention (one line naming the input line, the
// field and the value; exit code 2; the output lines before the bad one stay written).
#pragma once

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "mergemu/config/config.hpp"

namespace mergemu::cli {

// Error lines are cut to this many bytes, so no input can make one huge (a 10 MB number).
inline constexpr std::size_t kMessageLimitBytes = 512;

// The config from --config FILE over the defaults (or the defaults alone).
[[nodiscard]] config::Config ConfigFromArgs(const Args& args);

// The stream named by --input FILE, or `fallback` (standard input). Throws config::ConfigError
// naming --input when the file cannot be opened or is not a regular file within
// config::kDataFileLimitBytes.
class InputSource {
 public:
  InputSource(const Args& args, std::istream& fallback);
  std::istream& stream() { return *stream_; }

 private:
  std::unique_ptr<std::istream> owned_;
  std::istream* stream_;
};

// Calls handle(json) for every non-blank line. A malformed line, or a config::ConfigError thrown
// by handle, is reported as "mergemu COMMAND: line N: ..." on err and ends the loop with
// kExitBadInput; otherwise returns kExitOk.
[[nodiscard]] int ForEachJsonLine(std::istream& in, std::ostream& err, const std::string& command,
                                  const std::function<void(const nlohmann::json&)>& handle);

// Writes one JSON object as a line and flushes it, so a later error leaves it in place.
void WriteLine(std::ostream& out, const nlohmann::json& j);

}  // namespace mergemu::cli
