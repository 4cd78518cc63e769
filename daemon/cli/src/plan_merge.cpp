#include <algorithm>
#include <cmath>
#include <ostream>
#include <sstream>
#include <vector>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/config/coordinator_json.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/coordinator/arrivals.hpp"
#include "mergemu/coordinator/planner.hpp"
#include "mergemu/coordinator/terminal_speed.hpp"

namespace mergemu::cli {
namespace {

const std::vector<FlagSpec> kFlags = {
    {"input", "FILE", "read merge requests from FILE instead of standard input"},
    {"config", "FILE", "JSON config overriding the defaults (section \"coordinator\")"},
};

constexpr const char* kHelp =
    "usage: mergemu plan-merge [--input FILE] [--config FILE]\n\n"
    "Plans ramp vehicles into the main road (seed Section 5): for each request line\n"
    "  {\"time\": s, \"position\": m (negative, before the merge point), \"speed\": m/s,\n"
    "   \"terminal_speed\": m/s, \"main_arrivals\": [s...],\n"
    "   \"ramp_plans\": [{\"t_f\": s, \"coefficients\": [a, b, c, d]}...]}\n"
    "finds the earliest merge time t_f whose cubic (seed eq. phi_i) keeps the speed and\n"
    "acceleration bounds, the rear-end gap to the preceding ramp plan and the lateral gap t_min\n"
    "to every arrival, and writes {\"status\", \"reason\", \"message\", \"t_f\", "
    "\"coefficients\",\n"
    "\"max_accel\", \"min_accel\", \"min_speed\", \"max_speed\", \"terminal_speed\", ...}.\n"
    "Optional: \"terminal_speed\" absent takes the configured policy (\"vehicle\": id selects the\n"
    "seeded stream, else the record number); \"main_road\": {\"positions\", \"speeds\", \"mu\"}\n"
    "relative to the merge point adds its arrivals predicted by the closed loop. An output\n"
    "line's t_f and coefficients can be passed on as a later request's ramp_plans entry.\n"
    "Infeasible requests are results (status \"infeasible\" with the reason), not errors; a\n"
    "ramp_plans entry a vehicle cannot drive (not finite, or outside the speed or acceleration\n"
    "bounds between time and its t_f by more than 1e-3) is a bad input line.\n\n"
    "flags:\n";

// How far a preceding plan may stray outside the bounds and still count as one the planner
// wrote: its constants pass through JSON in absolute time, so re-expanding them about a later
// request time loses some digits.
constexpr double kPlanSpeedSlackMps = 1e-3;
constexpr double kPlanAccelSlackMps2 = 1e-3;

std::string Number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// A preceding ramp plan must be one a vehicle can drive: finite, and within the planner's speed
// and acceleration bounds over what is left of it, [now, t_f] (speed is quadratic in t, so its
// extremes are at the ends or the vertex; acceleration is linear). Empty when it is; else what
// was found.
std::string Unphysical(const coordinator::CubicTrajectory& c, double now_s,
                       const coordinator::PlannerParams& p) {
  // A plan whose t_f has passed is checked at t_f only: the planner extends it at that speed.
  const double tf = c.end_time_s(), from = std::min(now_s, tf);
  if (!std::isfinite(tf)) return "its t_f is not finite";
  if (!std::isfinite(c.start_position_m()) || !std::isfinite(c.start_speed_mps()) ||
      !std::isfinite(c.start_accel_mps2()) || !std::isfinite(c.jerk_mps3())) {
    return "its position, speed or acceleration is not finite at t = " + Number(now_s) + " s";
  }
  if (!std::isfinite(c.Position(tf))) {
    return "its position is not finite at t_f = " + Number(tf) + " s";
  }
  std::vector<double> times{from, tf};
  if (c.jerk_mps3() != 0.0) {
    const double vertex = c.start_time_s() - c.start_accel_mps2() / c.jerk_mps3();
    if (vertex > times[0] && vertex < times[1]) times.push_back(vertex);
  }
  for (const double t : times) {
    const double v = c.Speed(t), a = c.Accel(t);
    if (!std::isfinite(v) || v < p.min_speed_mps - kPlanSpeedSlackMps ||
        v > p.max_speed_mps + kPlanSpeedSlackMps) {
      return "its speed is " + Number(v) + " m/s at t = " + Number(t) + " s, outside [" +
             Number(p.min_speed_mps) + ", " + Number(p.max_speed_mps) + "] m/s";
    }
    if (!std::isfinite(a) || a < p.min_accel_mps2 - kPlanAccelSlackMps2 ||
        a > p.max_accel_mps2 + kPlanAccelSlackMps2) {
      return "its acceleration is " + Number(a) + " m/s^2 at t = " + Number(t) + " s, outside [" +
             Number(p.min_accel_mps2) + ", " + Number(p.max_accel_mps2) + "] m/s^2";
    }
  }
  return "";
}

void CheckRampPlans(const coordinator::MergeRequest& request, const coordinator::PlannerParams& p,
                    const nlohmann::json& line) {
  for (std::size_t i = 0; i < request.ramp_plans.size(); ++i) {
    const std::string why = Unphysical(request.ramp_plans[i], request.time_s, p);
    if (why.empty()) continue;
    throw config::ConfigError("ramp_plans[" + std::to_string(i) + "]",
                              config::Show(line.at("ramp_plans").at(i)),
                              "a plan a vehicle can drive (" + why + ")");
  }
}

}  // namespace

int RunPlanMerge(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  const coordinator::CoordinatorParams& params = cfg.coordinator;
  InputSource input(args, io.in);
  std::uint64_t record = 0;
  return ForEachJsonLine(input.stream(), io.err, "plan-merge", [&](const nlohmann::json& j) {
    config::PlanMergeInput in = config::ParsePlanMergeInput(j, cfg.controller, cfg.optimizer);
    coordinator::MergeRequest& request = in.request;
    CheckRampPlans(request, params.planner, j);
    if (!in.terminal_speed_mps) {
      request.terminal_speed_mps = coordinator::ChooseTerminalSpeed(
          params.terminal_speed, params.planner.max_speed_mps, cfg.controller.desired_speed_mps,
          in.vehicle.value_or(record));
    }
    ++record;
    if (in.main_road) {
      const config::InitialCondition& road = *in.main_road;
      const Eigen::VectorXd mu =
          road.mu.size() > 0
              ? road.mu
              : Eigen::VectorXd::Constant(road.state.position_m.size(), params.gain.fixed_mu);
      const coordinator::ArrivalPrediction predicted = coordinator::PredictArrivals(
          cfg.controller, params.prediction, road.state, mu, request.time_s);
      for (double t : predicted.KnownTimes()) request.main_arrival_times_s.push_back(t);
    }
    const coordinator::MergePlan plan = coordinator::PlanMerge(params.planner, request);
    if (plan.status == coordinator::PlanStatus::kInvalidInput) {
      throw config::ConfigError("request", config::Show(j), plan.message);
    }
    nlohmann::json out = config::ToJson(plan);
    if (!plan.Planned()) out["terminal_speed"] = request.terminal_speed_mps;
    if (in.main_road) out["main_arrivals"] = request.main_arrival_times_s;
    WriteLine(io.out, out);
  });
}

}  // namespace mergemu::cli
