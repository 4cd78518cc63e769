#include "scenario_files.hpp"

#include <cstdlib>
#include <vector>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

fs::path ExecutableDir() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::current_path() : exe.parent_path();
}

}  // namespace

std::string ResolvePath(const std::string& path, const std::optional<fs::path>& config_dir) {
  if (path.empty() || fs::path(path).is_absolute() || !config_dir) return path;
  const fs::path candidate = *config_dir / path;
  return fs::exists(candidate) ? candidate.lexically_normal().string() : path;
}

std::string FindScenario(const config::ScenarioConfig& s,
                         const std::optional<fs::path>& config_dir) {
  if (!s.sumocfg.empty()) {
    const std::string file = ResolvePath(s.sumocfg, config_dir);
    if (!fs::exists(file))
      throw config::ConfigError("scenario.sumocfg", "\"" + s.sumocfg + "\"",
                                "an existing .sumocfg file");
    return file;
  }
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("MERGEMU_SCENARIO_DIR")) roots.emplace_back(env);
  roots.push_back(ExecutableDir() / "scenarios");
  std::string tried;
  for (const fs::path& root : roots) {
    const fs::path file = root / s.name / (s.name + ".sumocfg");
    if (fs::exists(file)) return file.string();
    tried += (tried.empty() ? "" : ", ") + file.string();
  }
  throw config::ConfigError("scenario.name", "\"" + s.name + "\"",
                            "a scenario built by cmake (looked for " + tried + ")");
}

}  // namespace mergemu::cli
