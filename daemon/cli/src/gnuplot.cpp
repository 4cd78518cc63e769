#include "gnuplot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iterator>
#include <sstream>
#include <vector>

extern char** environ;

namespace mergemu::cli {

namespace fs = std::filesystem;

std::string Quote(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

GnuplotOutcome RunGnuplot(const fs::path& script, const fs::path& log) {
  const char* env = std::getenv("MERGEMU_GNUPLOT");
  const std::string binary = env && *env ? env : "gnuplot";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  // The scripts name their data files relative to their own directory.
  std::string cd = "cd " + Quote(script.parent_path().string());
  const std::string script_text = script.string();
  std::vector<char*> argv = {const_cast<char*>(binary.c_str()), const_cast<char*>("-e"), cd.data(),
                             const_cast<char*>(script_text.c_str()), nullptr};
  pid_t pid = 0;
  const int error = posix_spawnp(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error == ENOENT || error == EACCES) return GnuplotOutcome::kMissing;
  if (error != 0) return GnuplotOutcome::kFailed;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return GnuplotOutcome::kFailed;
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) return GnuplotOutcome::kMissing;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? GnuplotOutcome::kOk
                                                       : GnuplotOutcome::kFailed;
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "?";
  std::ostringstream out;
  out << std::setprecision(10) << v;
  return out.str();
}

std::string Colour(std::size_t i) {
  static const char* const kColours[] = {"#1b6ac9", "#d1495b", "#2a9d8f", "#e9a23b", "#6d597a"};
  return kColours[i % std::size(kColours)];
}

std::string OpenLoop(const std::string& name, int width_px, int height_px) {
  std::ostringstream s;
  s << "# Drawn by mergemu report; rerun with: gnuplot " << name << ".gp (in this directory)\n"
    << "set datafile missing '?'\n"
    << "do for [fmt in 'png svg'] {\n"
    << "  if (fmt eq 'png') { set terminal pngcairo noenhanced size " << width_px << ","
    << height_px << " font 'Sans,10' } else { set terminal svg noenhanced size " << width_px << ","
    << height_px << " font 'Sans,10' dynamic }\n"
    << "  set output '" << name << ".'.fmt\n";
  return s.str();
}

AxisRange PaddedRange(double lo, double hi, double min_span, double pad) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi < lo) return {0.0, min_span};
  if (hi - lo < min_span) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_span;
    hi = mid + 0.5 * min_span;
  }
  const double margin = pad * (hi - lo);
  return {lo - margin, hi + margin};
}

std::string YRange(const AxisRange& r) {
  return "  set yrange [" + Num(r.lo) + ":" + Num(r.hi) + "]\n";
}

}  // namespace mergemu::cli
