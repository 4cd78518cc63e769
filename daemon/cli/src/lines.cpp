#include "lines.hpp"

#include <istream>
#include <ostream>

#include "mergemu/cli/cli.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::cli {

config::Config ConfigFromArgs(const Args& args) {
  if (const auto file = args.Get("config")) return config::LoadConfig(*file);
  return config::Config{};
}

InputSource::InputSource(const Args& args, std::istream& fallback) : stream_(&fallback) {
  if (const auto file = args.Get("input")) {
    // Only a regular file: a device (/dev/zero) or a FIFO is refused at once by name.
    owned_ =
        std::make_unique<config::BoundedFileStream>("--input", *file, config::kDataFileLimitBytes);
    stream_ = owned_.get();
  }
}

int ForEachJsonLine(std::istream& in, std::ostream& err, const std::string& command,
                    const std::function<void(const nlohmann::json&)>& handle) {
  std::string line;
  long number = 0;
  for (;;) {
    const config::LineRead read = config::ReadLine(in, &line);
    if (read == config::LineRead::kEnd) break;
    ++number;
    const std::string where = "mergemu " + command + ": line " + std::to_string(number) + ": ";
    if (read == config::LineRead::kTooLong) {
      // Only the line's start was read: quote some of it, and not its (unknown) length.
      const std::string start = config::Excerpt(line, 40);
      err << where << start.substr(0, start.rfind("... (")) << "...: expected a line of at most "
          << config::DescribeLimit(config::kInputLineLimitBytes) << "\n";
      return kExitBadInput;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      // parse_error, and out_of_range for numbers beyond double (1e999): neither is usable.
      err << where << "malformed JSON (" << config::LibraryMessage(e.what()) << ")\n";
      return kExitBadInput;
    }
    try {
      handle(j);
    } catch (const config::ConfigError& e) {
      err << where << config::Excerpt(e.what(), kMessageLimitBytes) << "\n";
      return kExitBadInput;
    }
  }
  return kExitOk;
}

void WriteLine(std::ostream& out, const nlohmann::json& j) {
  out << j.dump() << '\n' << std::flush;
}

}  // namespace mergemu::cli
