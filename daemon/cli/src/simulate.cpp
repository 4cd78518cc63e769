#include <iomanip>
#include <memory>
#include <optional>
#include <ostream>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/model_json.hpp"
#include "mergemu/model/closed_loop.hpp"

namespace mergemu::cli {
namespace {

const std::vector<FlagSpec> kFlags = {
    {"mu", "M", "gain for every vehicle (default 0.5; a line's own \"mu\" wins)"},
    {"input", "FILE", "read initial conditions from FILE instead of standard input"},
    {"config", "FILE", "JSON config overriding the defaults"},
    {"trajectory", "FILE",
     "also write the time series as CSV: input,t,vehicle,position,speed,accel"},
};

constexpr const char* kHelp =
    "usage: mergemu simulate [--mu M] [--input FILE] [--config FILE] [--trajectory FILE]\n\n"
    "Reads one initial condition per line, {\"positions\": [m...], \"speeds\": [m/s...]}\n"
    "(leader first; absolute or relative positions; optional \"mu\": number or per vehicle),\n"
    "integrates the closed loop over the horizon and writes one line per input:\n"
    "{\"mu\", \"cost\", \"max_accel\", \"min_accel\", \"min_spacing\", \"min_speed\", "
    "\"max_speed\", \"completed\"}.\n\nflags:\n";

}  // namespace

int RunSimulate(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  std::optional<double> flag_mu;
  if (args.Has("mu")) {
    // The gain's own range, so that a number that does not parse is told what a gain must be.
    flag_mu = args.GetDouble("mu", cfg.optimizer.mu_min, cfg.optimizer.mu_max);
    config::CheckMu(*flag_mu, "--mu", cfg.optimizer);
  }
  InputSource input(args, io.in);
  std::unique_ptr<config::AtomicFile> trajectory;
  if (const auto file = args.Get("trajectory")) {
    trajectory = std::make_unique<config::AtomicFile>(*file);
    trajectory->stream() << "input,t,vehicle,position,speed,accel\n" << std::setprecision(10);
  }
  long record = 0;
  const int code =
      ForEachJsonLine(input.stream(), io.err, "simulate", [&](const nlohmann::json& j) {
        config::InitialCondition ic =
            config::ParseInitialCondition(j, cfg.controller, cfg.optimizer);
        const bool per_line_mu = ic.mu.size() > 0;
        if (!per_line_mu) {
          ic.mu = Eigen::VectorXd::Constant(ic.state.position_m.size(),
                                            flag_mu.value_or(model::kBaselineMu));
        }
        const model::RunResult run = model::SimulateClosedLoop(
            cfg.controller, cfg.horizon, ic.state, ic.mu, trajectory != nullptr);
        ++record;
        nlohmann::json out;
        if (per_line_mu) {
          out["mu"] = std::vector<double>(ic.mu.data(), ic.mu.data() + ic.mu.size());
        } else {
          out["mu"] = ic.mu(0);
        }
        const model::RunSummary& s = run.summary;
        out["cost"] = s.cost;
        out["max_accel"] = s.max_accel_mps2;
        out["min_accel"] = s.min_accel_mps2;
        out["min_spacing"] = std::isfinite(s.min_spacing_m) ? nlohmann::json(s.min_spacing_m)
                                                            : nlohmann::json(nullptr);
        out["min_speed"] = s.min_speed_mps;
        out["max_speed"] = s.max_speed_mps;
        out["completed"] = run.Completed();
        if (!run.Completed()) {
          out["reached_time"] = s.reached_time_s;
          out["message"] = run.message;
        }
        WriteLine(io.out, out);
        if (trajectory) {
          const model::Trajectory& t = run.trajectory;
          std::ostream& csv = trajectory->stream();
          for (std::size_t k = 0; k < t.time_s.size(); ++k) {
            const auto row = static_cast<Eigen::Index>(k);
            for (Eigen::Index i = 0; i < t.position_m.cols(); ++i) {
              csv << record << ',' << t.time_s[k] << ',' << (i + 1) << ',' << t.position_m(row, i)
                  << ',' << t.speed_mps(row, i) << ',' << t.accel_mps2(row, i) << '\n';
            }
          }
        }
      });
  // The series of the valid lines are kept even when a later line was bad.
  if (trajectory) trajectory->Commit();
  return code;
}

}  // namespace mergemu::cli
