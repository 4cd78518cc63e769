// What the CLI tests share: running `mergemu ARGS...` in process on string streams, and reading
// JSON-lines output and a run's summary.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mergemu/cli/cli.hpp"
#include "mergemu/config/run_json.hpp"

namespace mergemu::cli::testing {

struct Outcome {
  int code;
  std::string out;
  std::string err;
};

// `mergemu <args...>` with `input` on standard input.
inline Outcome RunWith(const std::vector<std::string>& args, const std::string& input = "") {
  std::istringstream in(input);
  std::ostringstream out, err;
  const int code = Run(args, {in, out, err});
  return {code, out.str(), err.str()};
}

// One JSON value per line of `text`.
inline std::vector<nlohmann::json> Lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// A run's summary.json through the reader the batch and the report use (which checks its
// format_version); throws when there is none.
inline nlohmann::json ReadSummary(const std::filesystem::path& file) {
  std::optional<nlohmann::json> summary = config::ReadRunSummary(file.string());
  if (!summary) throw std::runtime_error(file.string() + ": no summary, or not a JSON object");
  return *summary;
}

// A file's whole text ("" when it cannot be read).
inline std::string ReadText(const std::filesystem::path& file) {
  std::ostringstream text;
  text << std::ifstream(file).rdbuf();
  return text.str();
}

// A fresh folder under the temporary directory for the running test: `prefix`, the test's name
// and this process's id, so that tests run in parallel never share one.
inline std::filesystem::path FreshTestDir(const std::string& prefix) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      (prefix + "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "-" +
       std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace mergemu::cli::testing
