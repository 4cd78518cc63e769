#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <thread>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/common/parallel.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/start_gains.hpp"
#include "mergemu/model/statistics.hpp"
#include "mergemu/net/mu_ensemble.hpp"
#include "mergemu/net/training.hpp"
#include "net_data.hpp"
#include "net_paths.hpp"

namespace mergemu::cli {
namespace {

const std::vector<FlagSpec> kFlags = {
    {"weights", "FILE", std::string("network weights (default ") + kDefaultWeights + ")"},
    {"data", "FILES", "data sets from mergemu dataset, comma-separated (required)"},
    {"subset", "WHICH",
     "all (default), or test: the held-out split of training (same --data list as train)"},
    {"time-optimizer", "K", "time the optimiser on the first K samples, one thread (default 20)"},
    {"jobs", "N", "threads for the closed-loop runs (default: all cores)"},
    {"config", "FILE", "JSON config; must match the parameters the weights were trained for"},
    {"out", "FILE", "also write the figures as JSON"},
};

constexpr const char* kHelp =
    "usage: mergemu eval-net --data FILES [--weights FILE] [--subset all|test]\n"
    "                            [--time-optimizer K] [--jobs N] [--config FILE] [--out FILE]\n\n"
    "Compares the network's gain mu_net with the optimiser's mu* on labelled samples: error\n"
    "of mu (MSE and RMSE, normalised over [mu_min, mu_max] and in mu), the regret\n"
    "J(mu_net)/J(mu*) - 1 where mu* is optimal, J(mu_net)/J(0.5), how often mu_net breaks the\n"
    "acceleration bounds where mu* meets them (also with the closed forms the certified policy\n"
    "applies first: mu_min in a zone that stays decoupled, else mu_net capped at the best gain\n"
    "that decouples the zone and moved into the gains that meet the bounds at t = 0), and the\n"
    "time of one prediction against the optimiser's. Prints a Markdown table.\n\nflags:\n";

struct Outcome {
  double mu_net{0.0};
  model::CostEvaluation net;
  // The gain the certified policy evaluates first (model/start_gains.hpp): mu_min in a zone
  // that stays decoupled (the optimum in closed form), else mu_net after model::ClosedFormGain;
  // the same evaluation where that is mu_net itself.
  model::CostEvaluation closed_forms;
};

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

std::string Sci(double v) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(3) << v;
  return out.str();
}

std::string Percent(std::size_t part, std::size_t whole) {
  if (whole == 0) return "n/a";
  return Fixed(100.0 * static_cast<double>(part) / static_cast<double>(whole), 1) + " %";
}

double Q(const std::vector<double>& v, double q) {
  return v.empty() ? std::nan("") : model::Quantile(v, q);
}

// The samples to evaluate: all of --data, or the held-out split of training.
std::vector<config::DataRecord> LoadEvalRecords(const std::string& data_list,
                                                const std::string& subset,
                                                const config::NetFile& file,
                                                const config::Config& cfg) {
  const bool feasible_only = subset == "test" && file.training.value("feasible_only", false);
  NetData data = LoadNetData(data_list, cfg, feasible_only);
  if (subset != "test") return std::move(data.records);
  // The split is a function of the sample count and the recorded seed and fractions, so
  // the same data list gives the same held-out samples as in training.
  const nlohmann::json& recorded = file.training.at("data");
  bool same = recorded.size() == data.sources.size();
  for (std::size_t i = 0; same && i < recorded.size(); ++i) {
    same = recorded[i].at("recipe") == data.sources[i].at("recipe") &&
           recorded[i].at("records") == data.sources[i].at("records");
  }
  if (!same) {
    throw config::ConfigError("--data", data_list,
                              "the data sets the weights were trained on, in the same order");
  }
  const nlohmann::json& o = file.training.at("options");
  net::TrainingOptions options;
  options.seed = o.at("seed").get<std::uint64_t>();
  options.train_fraction = o.at("train_fraction").get<double>();
  options.validation_fraction = o.at("validation_fraction").get<double>();
  const net::Split split = net::SplitIndices(static_cast<int>(data.records.size()), options);
  std::vector<config::DataRecord> records;
  for (int i : split.test) records.push_back(data.records[static_cast<std::size_t>(i)]);
  return records;
}

// The figures of the table (and of --out).
struct EvalFigures {
  std::size_t samples{0};
  std::size_t feasible{0};
  double mse_mu{0.0};
  double mse_normalised{0.0};
  double mse_mu_feasible{0.0};
  double mse_normalised_feasible{0.0};
  std::vector<double> regret, ratio_05_all, ratio_05_feasible, ratio_star_05, abs_error;
  std::size_t net_breaks{0};
  std::size_t baseline_breaks{0};
  std::vector<double> regret_closed_forms;
  std::size_t closed_forms_breaks{0};
  std::vector<double> violation_net, violation_star;
  long predictions{0};
  double predict_us{0.0};
  std::vector<double> optimizer_ms;
  double sink{0.0};  // Sum of every prediction, so the timed calls are not optimised away.
};

EvalFigures Score(const std::vector<config::DataRecord>& records,
                  const std::vector<Outcome>& outcomes, const config::Config& cfg) {
  EvalFigures f;
  f.samples = records.size();
  const double range = cfg.optimizer.mu_max - cfg.optimizer.mu_min;
  double sum_sq = 0.0, sum_sq_feasible = 0.0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const config::DataRecord& r = records[i];
    const Outcome& o = outcomes[i];
    const double e = o.mu_net - r.mu_star;
    sum_sq += e * e;
    f.abs_error.push_back(std::abs(e));
    f.ratio_05_all.push_back(o.net.cost / r.cost_0_5);
    if (r.feasible) {
      ++f.feasible;
      sum_sq_feasible += e * e;
      f.regret.push_back(o.net.cost / r.cost_star - 1.0);
      f.ratio_05_feasible.push_back(o.net.cost / r.cost_0_5);
      f.ratio_star_05.push_back(r.cost_star / r.cost_0_5);
      if (!o.net.feasible) ++f.net_breaks;
      f.regret_closed_forms.push_back(o.closed_forms.cost / r.cost_star - 1.0);
      if (!o.closed_forms.feasible) ++f.closed_forms_breaks;
      if (!r.feasible_0_5) ++f.baseline_breaks;
    } else {
      f.violation_net.push_back(o.net.violation_mps2);
      f.violation_star.push_back(r.violation_mps2);
    }
  }
  f.mse_mu = sum_sq / static_cast<double>(records.size());
  f.mse_normalised = f.mse_mu / (range * range);
  // The network is trained on feasible samples (net/README.md), so their error is reported
  // apart: elsewhere mu* is the gain of least violation, another target.
  f.mse_mu_feasible =
      f.feasible > 0 ? sum_sq_feasible / static_cast<double>(f.feasible) : std::nan("");
  f.mse_normalised_feasible = f.mse_mu_feasible / (range * range);
  return f;
}

// Inference time: every state of the set in turn, repeated until 0.2 s have passed; then the
// optimiser on the first `optimizer_samples` of them.
void TimeBoth(const std::vector<config::DataRecord>& records, const net::MuEnsemble& network,
              const config::Config& cfg, std::size_t optimizer_samples, EvalFigures& f) {
  const auto t0 = std::chrono::steady_clock::now();
  double elapsed_s = 0.0;
  while (elapsed_s < 0.2) {
    for (const config::DataRecord& r : records) f.sink += network.PredictMu(r.state);
    f.predictions += static_cast<long>(records.size());
    elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  f.predict_us = 1e6 * elapsed_s / static_cast<double>(f.predictions);
  for (std::size_t i = 0; i < std::min(optimizer_samples, records.size()); ++i) {
    const auto s = std::chrono::steady_clock::now();
    const model::MuSearchResult r = model::OptimizeMu(
        cfg.controller, cfg.horizon, cfg.acceleration_bounds, cfg.optimizer, records[i].state);
    f.sink += r.best.mu;
    f.optimizer_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s).count());
  }
}

void PrintEvalTable(std::ostream& o, const EvalFigures& f) {
  o << "| figure | value |\n|---|---|\n"
    << "| MSE of mu, normalised over [mu_min, mu_max] | " << Sci(f.mse_normalised) << " |\n"
    << "| RMSE of mu, normalised | " << Fixed(std::sqrt(f.mse_normalised), 4) << " |\n"
    << "| MSE of mu | " << Sci(f.mse_mu) << " |\n"
    << "| RMSE of mu | " << Fixed(std::sqrt(f.mse_mu), 4) << " |\n"
    << "| MSE / RMSE of mu, normalised, mu* feasible | " << Sci(f.mse_normalised_feasible) << " / "
    << Fixed(std::sqrt(f.mse_normalised_feasible), 4) << " |\n"
    << "| MSE / RMSE of mu, mu* feasible | " << Sci(f.mse_mu_feasible) << " / "
    << Fixed(std::sqrt(f.mse_mu_feasible), 4) << " |\n"
    << "| median / 90th pct abs error of mu | " << Fixed(Q(f.abs_error, 0.5), 4) << " / "
    << Fixed(Q(f.abs_error, 0.9), 4) << " |\n"
    << "| regret J(mu_net)/J(mu*) - 1, median (mu* feasible) | " << Fixed(Q(f.regret, 0.5), 4)
    << " |\n"
    << "| regret, 90th percentile | " << Fixed(Q(f.regret, 0.9), 4) << " |\n"
    << "| J(mu_net)/J(0.5), median (mu* feasible / all) | " << Fixed(Q(f.ratio_05_feasible, 0.5), 4)
    << " / " << Fixed(Q(f.ratio_05_all, 0.5), 4) << " |\n"
    << "| J(mu*)/J(0.5), median (mu* feasible) | " << Fixed(Q(f.ratio_star_05, 0.5), 4) << " |\n"
    << "| mu_net breaks the bounds where mu* meets them | " << Percent(f.net_breaks, f.feasible)
    << " (" << f.net_breaks << " of " << f.feasible << ") |\n"
    << "| with the closed forms (mu_min where decoupled, else mu_net capped at the best "
       "decoupling gain and moved into the gains meeting the bounds at t = 0): regret median / "
       "90th pct | "
    << Fixed(Q(f.regret_closed_forms, 0.5), 4) << " / " << Fixed(Q(f.regret_closed_forms, 0.9), 4)
    << " |\n"
    << "| the same gain breaks the bounds where mu* meets them | "
    << Percent(f.closed_forms_breaks, f.feasible) << " (" << f.closed_forms_breaks << " of "
    << f.feasible << ") |\n"
    << "| mu = 0.5 breaks the bounds where mu* meets them | "
    << Percent(f.baseline_breaks, f.feasible) << " |\n"
    << "| infeasible samples: median violation at mu_net / at mu* (m/s^2) | "
    << Fixed(Q(f.violation_net, 0.5), 3) << " / " << Fixed(Q(f.violation_star, 0.5), 3) << " |\n"
    << "| one prediction (mean over " << f.predictions << ", us) | " << Fixed(f.predict_us, 3)
    << " |\n"
    << "| optimiser on the same inputs (median of " << f.optimizer_ms.size() << ", ms) | "
    << Fixed(Q(f.optimizer_ms, 0.5), 1) << " |\n";
  if (!std::isfinite(f.sink)) o << "(non-finite prediction seen)\n";
}

nlohmann::json ToJson(const EvalFigures& f, const std::string& weights_hash,
                      const std::string& data_list, const std::string& subset) {
  return {{"weights_hash", weights_hash},
          {"data", data_list},
          {"subset", subset},
          {"samples", f.samples},
          {"feasible_samples", f.feasible},
          {"mse_normalised", f.mse_normalised},
          {"rmse_normalised", std::sqrt(f.mse_normalised)},
          {"mse_mu", f.mse_mu},
          {"rmse_mu", std::sqrt(f.mse_mu)},
          {"mse_normalised_feasible", f.mse_normalised_feasible},
          {"mse_mu_feasible", f.mse_mu_feasible},
          {"regret_median", Q(f.regret, 0.5)},
          {"regret_p90", Q(f.regret, 0.9)},
          {"cost_ratio_0_5_median_feasible", Q(f.ratio_05_feasible, 0.5)},
          {"cost_ratio_0_5_median_all", Q(f.ratio_05_all, 0.5)},
          {"net_breaks_bounds", f.net_breaks},
          {"baseline_breaks_bounds", f.baseline_breaks},
          {"closed_forms_regret_median", Q(f.regret_closed_forms, 0.5)},
          {"closed_forms_regret_p90", Q(f.regret_closed_forms, 0.9)},
          {"closed_forms_breaks_bounds", f.closed_forms_breaks},
          {"predict_us", f.predict_us},
          {"optimizer_ms_median", Q(f.optimizer_ms, 0.5)}};
}

}  // namespace

int RunEvaluateNet(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  const std::string weights_file = args.Get("weights").value_or(kDefaultWeights);
  const config::NetworkSet set = config::LoadNetworkSet(weights_file);
  config::CheckTrainedFor(set, cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                          cfg.optimizer);
  const net::MuEnsemble network = set.Ensemble();
  const auto data_list = args.Get("data");
  if (!data_list) throw UsageError("--data is required");
  const std::string subset = args.Get("subset").value_or("all");
  if (subset != "all" && subset != "test") {
    throw UsageError("--subset = " + subset + ": expected all or test");
  }
  if (subset == "test" && set.ensemble) {
    throw UsageError("--subset = test: expected all for an ensemble file (each member holds out "
                     "its own test split)");
  }
  const auto time_optimizer =
      static_cast<std::size_t>(args.GetLong("time-optimizer", 0, 100000).value_or(20));
  const auto jobs = static_cast<unsigned>(
      args.GetLong("jobs", 1, 1024).value_or(std::max(1u, std::thread::hardware_concurrency())));

  const std::vector<config::DataRecord> records =
      LoadEvalRecords(*data_list, subset, set.members.front(), cfg);
  std::vector<Outcome> outcomes(records.size());
  common::ParallelFor(records.size(), jobs, [&](std::size_t i) {
    outcomes[i].mu_net = network.PredictMu(records[i].state);
    Outcome& o = outcomes[i];
    o.net = model::EvaluateCost(cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                                records[i].state, o.mu_net);
    const model::PlatoonState& zone = records[i].state;
    const double moved =
        model::DecoupledOverHorizon(cfg.controller, cfg.horizon.horizon_s, cfg.optimizer.mu_min,
                                    zone)
            ? cfg.optimizer.mu_min
            : model::ClosedFormGain(cfg.controller, cfg.horizon.horizon_s, cfg.optimizer.mu_min,
                                    cfg.optimizer.mu_max,
                                    model::StartFeasibleGains(cfg.controller,
                                                              cfg.acceleration_bounds,
                                                              cfg.optimizer.mu_min,
                                                              cfg.optimizer.mu_max, zone),
                                    zone, o.mu_net);
    o.closed_forms = moved == o.mu_net
                      ? o.net
                      : model::EvaluateCost(cfg.controller, cfg.horizon,
                                            cfg.acceleration_bounds, records[i].state, moved);
  });
  EvalFigures figures = Score(records, outcomes, cfg);
  TimeBoth(records, network, cfg, time_optimizer, figures);

  io.out << "# mu network evaluation\n\nweights " << weights_file << " (" << set.content_hash
         << "), data " << *data_list << ", subset " << subset << ": " << records.size()
         << " samples, " << figures.feasible << " with a feasible mu*.\n\n";
  PrintEvalTable(io.out, figures);
  if (const auto out_file = args.Get("out")) {
    config::WriteFileAtomically(
        *out_file, ToJson(figures, set.content_hash, *data_list, subset).dump(1) + "\n");
  }
  return kExitOk;
}

}  // namespace mergemu::cli
