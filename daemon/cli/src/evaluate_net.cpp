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
#include "mergemu/model/statistics.hpp"
#include "mergemu/net/mu_network.hpp"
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
    "acceleration bounds where mu* meets them, and the time of one prediction against the\n"
    "optimiser's. Prints a Markdown table.\n\nflags:\n";

struct Outcome {
  double mu_net{0.0};
  model::CostEvaluation net;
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

}  // namespace

int RunEvaluateNet(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  const std::string weights_file = args.Get("weights").value_or(kDefaultWeights);
  const config::NetFile file = config::LoadNetFile(weights_file);
  config::CheckTrainedFor(file.trained_for, cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                          cfg.optimizer);
  const net::MuNetwork network(file.weights);
  const auto data_list = args.Get("data");
  if (!data_list) throw UsageError("--data is required");
  const std::string subset = args.Get("subset").value_or("all");
  if (subset != "all" && subset != "test") {
    throw UsageError("--subset = " + subset + ": expected all or test");
  }
  const auto time_optimizer =
      static_cast<std::size_t>(args.GetLong("time-optimizer", 0, 100000).value_or(20));
  const auto jobs = static_cast<unsigned>(
      args.GetLong("jobs", 1, 1024).value_or(std::max(1u, std::thread::hardware_concurrency())));

  std::vector<config::DataRecord> records;
  {
    const bool feasible_only = subset == "test" && file.training.value("feasible_only", false);
    NetData data = LoadNetData(*data_list, cfg, feasible_only);
    if (subset == "test") {
      // The split is a function of the sample count and the recorded seed and fractions, so
      // the same data list gives the same held-out samples as in training.
      const nlohmann::json& recorded = file.training.at("data");
      bool same = recorded.size() == data.sources.size();
      for (std::size_t i = 0; same && i < recorded.size(); ++i) {
        same = recorded[i].at("recipe") == data.sources[i].at("recipe") &&
               recorded[i].at("records") == data.sources[i].at("records");
      }
      if (!same) {
        throw config::ConfigError("--data", *data_list,
                                  "the data sets the weights were trained on, in the same order");
      }
      const nlohmann::json& o = file.training.at("options");
      net::TrainingOptions options;
      options.seed = o.at("seed").get<std::uint64_t>();
      options.train_fraction = o.at("train_fraction").get<double>();
      options.validation_fraction = o.at("validation_fraction").get<double>();
      const net::Split split = net::SplitIndices(static_cast<int>(data.records.size()), options);
      for (int i : split.test) records.push_back(data.records[static_cast<std::size_t>(i)]);
    } else {
      records = std::move(data.records);
    }
  }

  std::vector<Outcome> outcomes(records.size());
  common::ParallelFor(records.size(), jobs, [&](std::size_t i) {
    outcomes[i].mu_net = network.PredictMu(records[i].state);
    outcomes[i].net = model::EvaluateCost(cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                                          records[i].state, outcomes[i].mu_net);
  });

  const double range = cfg.optimizer.mu_max - cfg.optimizer.mu_min;
  double sum_sq = 0.0, sum_sq_feasible = 0.0;
  std::vector<double> regret, ratio_05_all, ratio_05_feasible, ratio_star_05, abs_error;
  std::size_t feasible = 0, net_breaks = 0, baseline_breaks = 0;
  std::vector<double> violation_net, violation_star;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const config::DataRecord& r = records[i];
    const Outcome& o = outcomes[i];
    const double e = o.mu_net - r.mu_star;
    sum_sq += e * e;
    abs_error.push_back(std::abs(e));
    ratio_05_all.push_back(o.net.cost / r.cost_0_5);
    if (r.feasible) {
      ++feasible;
      sum_sq_feasible += e * e;
      regret.push_back(o.net.cost / r.cost_star - 1.0);
      ratio_05_feasible.push_back(o.net.cost / r.cost_0_5);
      ratio_star_05.push_back(r.cost_star / r.cost_0_5);
      if (!o.net.feasible) ++net_breaks;
      if (!r.feasible_0_5) ++baseline_breaks;
    } else {
      violation_net.push_back(o.net.violation_mps2);
      violation_star.push_back(r.violation_mps2);
    }
  }
  const double count = static_cast<double>(records.size());
  const double mse_mu = sum_sq / count;
  const double mse_normalised = mse_mu / (range * range);
  // The network is trained on feasible samples (net/README.md), so their error is reported
  // apart: elsewhere mu* is the gain of least violation, another target.
  const double mse_mu_feasible =
      feasible > 0 ? sum_sq_feasible / static_cast<double>(feasible) : std::nan("");
  const double mse_normalised_feasible = mse_mu_feasible / (range * range);

  // Inference time: every state of the set in turn, repeated until 0.2 s have passed.
  double sink = 0.0;
  long predictions = 0;
  const auto t0 = std::chrono::steady_clock::now();
  double elapsed_s = 0.0;
  while (elapsed_s < 0.2) {
    for (const config::DataRecord& r : records) sink += network.PredictMu(r.state);
    predictions += static_cast<long>(records.size());
    elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const double predict_us = 1e6 * elapsed_s / static_cast<double>(predictions);
  std::vector<double> optimizer_ms;
  for (std::size_t i = 0; i < std::min(time_optimizer, records.size()); ++i) {
    const auto s = std::chrono::steady_clock::now();
    const model::MuSearchResult r = model::OptimizeMu(
        cfg.controller, cfg.horizon, cfg.acceleration_bounds, cfg.optimizer, records[i].state);
    sink += r.best.mu;
    optimizer_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s).count());
  }

  std::ostream& o = io.out;
  o << "# mu network evaluation\n\nweights " << weights_file << " (" << file.content_hash
    << "), data " << *data_list << ", subset " << subset << ": " << records.size() << " samples, "
    << feasible << " with a feasible mu*.\n\n"
    << "| figure | value |\n|---|---|\n"
    << "| MSE of mu, normalised over [mu_min, mu_max] | " << Sci(mse_normalised) << " |\n"
    << "| RMSE of mu, normalised | " << Fixed(std::sqrt(mse_normalised), 4) << " |\n"
    << "| MSE of mu | " << Sci(mse_mu) << " |\n"
    << "| RMSE of mu | " << Fixed(std::sqrt(mse_mu), 4) << " |\n"
    << "| MSE / RMSE of mu, normalised, mu* feasible | " << Sci(mse_normalised_feasible) << " / "
    << Fixed(std::sqrt(mse_normalised_feasible), 4) << " |\n"
    << "| MSE / RMSE of mu, mu* feasible | " << Sci(mse_mu_feasible) << " / "
    << Fixed(std::sqrt(mse_mu_feasible), 4) << " |\n"
    << "| median / 90th pct abs error of mu | " << Fixed(Q(abs_error, 0.5), 4) << " / "
    << Fixed(Q(abs_error, 0.9), 4) << " |\n"
    << "| regret J(mu_net)/J(mu*) - 1, median (mu* feasible) | " << Fixed(Q(regret, 0.5), 4)
    << " |\n"
    << "| regret, 90th percentile | " << Fixed(Q(regret, 0.9), 4) << " |\n"
    << "| J(mu_net)/J(0.5), median (mu* feasible / all) | " << Fixed(Q(ratio_05_feasible, 0.5), 4)
    << " / " << Fixed(Q(ratio_05_all, 0.5), 4) << " |\n"
    << "| J(mu*)/J(0.5), median (mu* feasible) | " << Fixed(Q(ratio_star_05, 0.5), 4) << " |\n"
    << "| mu_net breaks the bounds where mu* meets them | " << Percent(net_breaks, feasible) << " ("
    << net_breaks << " of " << feasible << ") |\n"
    << "| mu = 0.5 breaks the bounds where mu* meets them | " << Percent(baseline_breaks, feasible)
    << " |\n"
    << "| infeasible samples: median violation at mu_net / at mu* (m/s^2) | "
    << Fixed(Q(violation_net, 0.5), 3) << " / " << Fixed(Q(violation_star, 0.5), 3) << " |\n"
    << "| one prediction (mean over " << predictions << ", us) | " << Fixed(predict_us, 3) << " |\n"
    << "| optimiser on the same inputs (median of " << optimizer_ms.size() << ", ms) | "
    << Fixed(Q(optimizer_ms, 0.5), 1) << " |\n";
  if (!std::isfinite(sink)) o << "(non-finite prediction seen)\n";

  if (const auto out_file = args.Get("out")) {
    nlohmann::json j = {{"weights_hash", file.content_hash},
                        {"data", *data_list},
                        {"subset", subset},
                        {"samples", records.size()},
                        {"feasible_samples", feasible},
                        {"mse_normalised", mse_normalised},
                        {"rmse_normalised", std::sqrt(mse_normalised)},
                        {"mse_mu", mse_mu},
                        {"rmse_mu", std::sqrt(mse_mu)},
                        {"mse_normalised_feasible", mse_normalised_feasible},
                        {"mse_mu_feasible", mse_mu_feasible},
                        {"regret_median", Q(regret, 0.5)},
                        {"regret_p90", Q(regret, 0.9)},
                        {"cost_ratio_0_5_median_feasible", Q(ratio_05_feasible, 0.5)},
                        {"cost_ratio_0_5_median_all", Q(ratio_05_all, 0.5)},
                        {"net_breaks_bounds", net_breaks},
                        {"baseline_breaks_bounds", baseline_breaks},
                        {"predict_us", predict_us},
                        {"optimizer_ms_median", Q(optimizer_ms, 0.5)}};
    config::WriteFileAtomically(*out_file, j.dump(1) + "\n");
  }
  return kExitOk;
}

}  // namespace mergemu::cli
