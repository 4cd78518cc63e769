#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/json_archive.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/net/training.hpp"
#include "net_data.hpp"

namespace mergemu::cli {
namespace {

const std::vector<FlagSpec> kFlags = {
    {"data", "FILES", "data sets from mergemu dataset, comma-separated (required)"},
    {"out", "FILE", "weights file to write (required), e.g. net/weights/mu_net.json"},
    {"curve", "FILE", "training curve CSV (default: OUT with .curve.csv)"},
    {"plot", "FILE", "training curve plot, PNG via gnuplot (default: OUT with .curve.png)"},
    {"epochs", "N", "epochs (default 400)"},
    {"learning-rate", "R", "Adam learning rate (default 0.00075)"},
    {"batch-size", "B", "mini-batch size (default 32)"},
    {"width", "H", "width of the branch layers (default 32)"},
    {"merge-widths", "LIST", "hidden merge layer widths, comma-separated (default 32,16)"},
    {"seed", "S", "seed of the split, shuffles and initial weights (default 1)"},
    {"feasible-only", "", "drop the samples where no mu meets the bounds"},
    {"position-input", "NAME", "relative (the seed's, default) or log_spacing (docs/network.md)"},
    {"gain-target", "NAME", "linear (the seed's, default) or log"},
    {"weight-decay", "D", "decoupled weight decay per step, relative to the rate (default 0)"},
    {"patience", "N", "stop when validation MSE has not improved for N epochs (default 0: never)"},
    {"overshoot-weight", "W",
     "weight of the squared error where the gain predicted is above mu* (default 1: MSE)"},
    {"config", "FILE", "JSON config the data sets were made with (default: the defaults)"},
};

constexpr const char* kHelp =
    "usage: mergemu train --data FILES --out FILE [--curve FILE] [--plot FILE] [--epochs N]\n"
    "                     [--learning-rate R] [--batch-size B] [--width H]\n"
    "                     [--merge-widths LIST] [--seed S] [--feasible-only] [--config FILE]\n\n"
    "Trains the mu network (seed Section 3.2) on the optimiser's gains: MSE on the normalised\n"
    "gain, Adam, an 85 / 7.5 / 7.5 % train / validation / test split drawn from --seed, and\n"
    "the weights of the epoch of least validation MSE kept; a data set that leaves fewer than 2\n"
    "samples in validation or in test is refused. Prints the curve every 10 epochs\n"
    "and the test figures, writes the curve as CSV and (when gnuplot is installed) as PNG.\n"
    "The same data, flags and binary give the same weights file.\n\nflags:\n";

std::string Replacing(const std::string& file, const std::string& suffix) {
  const auto slash = file.find_last_of('/');
  const auto dot = file.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? file.substr(0, dot) : file) + suffix;
}

std::vector<int> ParseWidths(const std::string& text, const std::string& flag) {
  std::vector<int> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || end != item.c_str() + item.size() || v < 1 || v > net::kMaxWidth) {
      throw UsageError("--" + flag + " = " + text + ": expected widths in [1, " +
                       std::to_string(net::kMaxWidth) + "], comma-separated");
    }
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) throw UsageError("--" + flag + " = " + text + ": expected at least one width");
  return out;
}

// The fewest samples the validation and the test set may each hold: a mean squared error over
// none (reported as 0) or one sample says nothing about how the network generalises.
constexpr int kMinHeldOutSamples = 2;

// Refuses a data set too small to leave kMinHeldOutSamples in validation and in test.
void CheckSplit(std::size_t count, const net::TrainingOptions& options) {
  const auto held_out = [&](int n) {
    const net::Split s = net::SplitIndices(n, options);
    return std::min(s.validation.size(), s.test.size());
  };
  const int n = static_cast<int>(std::min<std::size_t>(count, 1 << 30));
  if (held_out(n) >= static_cast<std::size_t>(kMinHeldOutSamples)) return;
  const net::Split s = net::SplitIndices(n, options);
  int needed = n + 1;
  while (needed < (1 << 20) && held_out(needed) < static_cast<std::size_t>(kMinHeldOutSamples)) {
    ++needed;
  }
  throw UsageError(
      "--data = " + std::to_string(count) + (count == 1 ? " sample" : " samples") + ", split " +
      std::to_string(s.train.size()) + " / " + std::to_string(s.validation.size()) + " / " +
      std::to_string(s.test.size()) + " (train / validation / test): expected at least " +
      std::to_string(kMinHeldOutSamples) + " samples in validation and in test (at least " +
      std::to_string(needed) + " samples)");
}

// Draws the curve with gnuplot; returns a message saying what happened.
std::string Plot(const std::string& curve_csv, const std::string& png, int best_epoch) {
  if (std::system("gnuplot --version > /dev/null 2>&1") != 0) {
    return "gnuplot not found: plot skipped (the curve CSV has the same data)";
  }
  for (const std::string& path : {curve_csv, png}) {
    if (path.find_first_of("'\"\n") != std::string::npos) {
      return "plot skipped: the path " + path + " holds a quote or newline";
    }
  }
  const std::string script = png + ".gp";
  {
    std::ofstream s(script);
    s << "set terminal pngcairo size 900,560\n"
      << "set output '" << png << "'\n"
      << "set datafile separator ','\n"
      << "set logscale y\nset grid\n"
      << "set xlabel 'epoch'\nset ylabel 'MSE (normalised mu)'\n"
      << "set title 'mu network training (best validation epoch " << best_epoch << ")'\n"
      << "set arrow from " << best_epoch << ", graph 0 to " << best_epoch
      << ", graph 1 nohead dt 2\n"
      << "plot '" << curve_csv << "' skip 1 using 1:2 with lines lw 2 title 'train', \\\n"
      << "     '" << curve_csv << "' skip 1 using 1:3 with lines lw 2 title 'validation'\n";
  }
  const int rc = std::system(("gnuplot '" + script + "' 2>&1").c_str());
  std::remove(script.c_str());
  return rc == 0 ? "wrote " + png : "gnuplot failed: plot skipped";
}

net::TrainingOptions TrainingOptionsOf(const Args& args) {
  net::TrainingOptions options;
  options.epochs = static_cast<int>(args.GetLong("epochs", 1, 1000000).value_or(options.epochs));
  options.learning_rate =
      args.GetDouble("learning-rate", 1e-12, 10.0).value_or(options.learning_rate);
  options.batch_size =
      static_cast<int>(args.GetLong("batch-size", 1, 1000000).value_or(options.batch_size));
  options.seed = static_cast<std::uint64_t>(args.GetLong("seed", 0, 1L << 62).value_or(1));
  options.weight_decay = args.GetDouble("weight-decay", 0.0, 0.999999).value_or(0.0);
  options.patience_epochs =
      static_cast<int>(args.GetLong("patience", 0, 1000000).value_or(options.patience_epochs));
  options.overshoot_weight =
      args.GetDouble("overshoot-weight", 1e-3, 1e3).value_or(options.overshoot_weight);
  return options;
}

template <typename E>
E EnumFlag(const Args& args, const char* flag, E fallback) {
  const auto text = args.Get(flag);
  if (!text) return fallback;
  if (const std::optional<E> e = common::ValueNamed<E>(*text)) return *e;
  throw UsageError(std::string("--") + flag + " = " + *text + ": expected " +
                   config::ExpectedNames<E>());
}

net::Architecture ArchitectureOf(const Args& args, const config::Config& cfg) {
  net::Architecture architecture;
  architecture.position_input = EnumFlag(args, "position-input", net::PositionInput::kRelative);
  architecture.gain_target = EnumFlag(args, "gain-target", net::GainTarget::kLinear);
  architecture.spacing_offset_m = cfg.controller.min_spacing_m;
  if (args.Has("width")) {
    const int h = static_cast<int>(*args.GetLong("width", 1, net::kMaxWidth));
    architecture.branch_widths = {h, h};
  }
  if (const auto m = args.Get("merge-widths"))
    architecture.merge_widths = ParseWidths(*m, "merge-widths");
  return architecture;
}

// RMSE of the kept network's gain (decoded and clamped, as PredictMu gives it) against mu on the
// test split, in mu: on the linear scale it is the encoded RMSE times the range, on the log
// scale it is not.
double TestRmseOfMu(const net::TrainingResult& result, const Eigen::MatrixXd& inputs,
                    const Eigen::VectorXd& mu) {
  if (result.split.test.empty()) return 0.0;
  const net::MuNetwork network(result.best);
  const net::Normalisation& n = result.best.normalisation;
  const net::Architecture& a = result.best.architecture;
  double sum = 0.0;
  for (int c : result.split.test) {
    const double y = network.PredictNormalised(net::EncodeInput(inputs.col(c), a));
    const double error =
        std::clamp(net::DecodeGain(y, n, a.gain_target), n.mu_min, n.mu_max) - mu(c);
    sum += error * error;
  }
  return std::sqrt(sum / static_cast<double>(result.split.test.size()));
}

// What the weights file records of its training: the data, the options, the split, the result.
nlohmann::json TrainingRecord(const NetData& data, bool feasible_only,
                              const net::TrainingOptions& options,
                              const net::TrainingResult& result, double test_rmse_mu) {
  return {{"data", data.sources},
          {"feasible_only", feasible_only},
          {"samples", data.records.size()},
          {"options", config::ToJson(options)},
          {"split",
           {{"train", result.split.train.size()},
            {"validation", result.split.validation.size()},
            {"test", result.split.test.size()}}},
          {"best_epoch", result.best_epoch},
          {"best_validation_mse", result.best_validation_mse},
          {"test_mse", result.test_mse},
          {"test_rmse_mu", test_rmse_mu}};
}

}  // namespace

int RunTrain(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  const auto data_list = args.Get("data");
  if (!data_list) throw UsageError("--data is required");
  const auto out_file = args.Get("out");
  if (!out_file) throw UsageError("--out is required");
  const std::string curve_file = args.Get("curve").value_or(Replacing(*out_file, ".curve.csv"));
  const std::string plot_file = args.Get("plot").value_or(Replacing(*out_file, ".curve.png"));

  const net::TrainingOptions options = TrainingOptionsOf(args);
  const net::Architecture architecture = ArchitectureOf(args, cfg);
  const bool feasible_only = args.Has("feasible-only");

  net::ZoneRule zone_rule;
  zone_rule.padding_speed_mps = cfg.controller.desired_speed_mps;
  zone_rule.padding_spacing_m =
      std::max(zone_rule.padding_spacing_m, 3.0 * cfg.controller.interaction_range_m);

  const NetData data = LoadNetData(*data_list, cfg, feasible_only);
  CheckSplit(data.records.size(), options);
  // Opened before the run, so an unwritable path fails at once rather than after training.
  config::AtomicFile weights_out(*out_file);
  config::AtomicFile curve(curve_file);
  const Eigen::MatrixXd inputs = NetInputs(data.records, zone_rule);
  Eigen::VectorXd mu(static_cast<Eigen::Index>(data.records.size()));
  for (std::size_t i = 0; i < data.records.size(); ++i) {
    mu(static_cast<Eigen::Index>(i)) =
        std::clamp(data.records[i].mu_star, cfg.optimizer.mu_min, cfg.optimizer.mu_max);
  }
  io.out << "mergemu train: " << data.records.size() << " samples"
         << (feasible_only ? " (feasible only)" : " (feasible and infeasible)") << ", "
         << options.epochs << " epochs, Adam lr " << options.learning_rate << ", batch "
         << options.batch_size << ", branches " << architecture.branch_widths[0] << "-"
         << architecture.branch_widths[1] << ", merge";
  for (int w : architecture.merge_widths) io.out << " " << w;
  io.out << ", positions " << common::NameOf(architecture.position_input) << ", gain "
         << common::NameOf(architecture.gain_target);
  if (options.weight_decay > 0.0) io.out << ", weight decay " << options.weight_decay;
  if (options.patience_epochs > 0) io.out << ", patience " << options.patience_epochs;
  if (options.overshoot_weight != 1.0) io.out << ", overshoot weight " << options.overshoot_weight;
  io.out << "\n\n  epoch   train MSE   validation MSE\n";

  const net::TrainingResult result = net::Train(
      architecture, zone_rule, inputs, mu, cfg.optimizer.mu_min, cfg.optimizer.mu_max, options,
      [&](const net::EpochRecord& r) {
        if (r.epoch % 10 == 0 || r.epoch == 1) {
          io.out << std::setw(7) << r.epoch << std::scientific << std::setprecision(4)
                 << std::setw(12) << r.train_mse << std::setw(17) << r.validation_mse << "\n"
                 << std::defaultfloat << std::flush;
        }
      });

  const double test_rmse = std::sqrt(result.test_mse);
  const double test_rmse_mu = TestRmseOfMu(result, inputs, mu);
  io.out << "\nbest validation MSE " << result.best_validation_mse << " at epoch "
         << result.best_epoch << "\ntest set (" << result.split.test.size() << " samples): MSE "
         << result.test_mse << " encoded (RMSE " << test_rmse << "); in mu: MSE "
         << test_rmse_mu * test_rmse_mu << ", RMSE " << test_rmse_mu << "\n";

  config::NetFile file;
  file.weights = result.best;
  file.trained_for = {cfg.controller, cfg.horizon, cfg.acceleration_bounds, cfg.optimizer};
  file.training = TrainingRecord(data, feasible_only, options, result, test_rmse_mu);
  weights_out.stream() << config::ToJson(file).dump(1) << "\n";
  weights_out.Commit();
  curve.stream() << "epoch,train_mse,validation_mse\n" << std::setprecision(10);
  for (const net::EpochRecord& r : result.curve) {
    curve.stream() << r.epoch << "," << r.train_mse << "," << r.validation_mse << "\n";
  }
  curve.Commit();
  io.out << "wrote " << *out_file << " and " << curve_file << "\n"
         << Plot(curve_file, plot_file, result.best_epoch) << "\n";
  return kExitOk;
}

}  // namespace mergemu::cli
