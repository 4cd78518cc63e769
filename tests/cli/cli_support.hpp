// What the CLI tests share: running `mergemu ARGS...` in process on string streams, and reading
// JSON-lines and CSV output.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/cli/cli.hpp"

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

// The cells of each line of a CSV file without quoting (as runs.csv is written); a trailing comma
// is an empty last cell.
inline std::vector<std::vector<std::string>> ReadCsv(const std::filesystem::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream fields(line);
    while (std::getline(fields, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

}  // namespace mergemu::cli::testing
