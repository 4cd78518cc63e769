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
#include "mergemu/config/model_json.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/sampling.hpp"
#include "mergemu/model/statistics.hpp"
#include "progress.hpp"

namespace mergemu::cli {
namespace {

const std::vector<FlagSpec> kFlags = {
    {"samples", "N", "initial conditions to draw (default 1000)"},
    {"seed", "S", "seed of the draws (default 1); recorded in the output"},
    {"jobs", "N", "threads (default: all cores)"},
    {"config", "FILE", "JSON config overriding the defaults"},
    {"out", "FILE", "also write the figures and every sample as JSON"},
};

constexpr const char* kHelp =
    "usage: mergemu reproduce section4 [--samples N] [--seed S] [--jobs N] [--config FILE]\n"
    "                                  [--out FILE]\n\n"
    "Draws initial conditions from the seed's Section 4 box (n = 7, s_i(0) in (16, 24) m,\n"
    "v_i(0) in (27, 34) m/s), solves seed eq. (8) for each and compares mu* with mu = 0.5:\n"
    "the distribution of mu*, feasibility, J(mu*)/J(0.5) and peak |acceleration|, set against\n"
    "the seed's claims. Prints a Markdown table.\n\nflags:\n";

struct Sample {
  model::CostEvaluation optimum;
  model::CostEvaluation baseline;
  model::MuStatus status{model::MuStatus::kInvalidInput};
  double micros{0.0};
};

double Peak(const model::CostEvaluation& e) {
  return std::max(std::abs(e.max_accel_mps2), std::abs(e.min_accel_mps2));
}

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

std::string QuartileText(const std::vector<double>& v, int digits) {
  if (v.empty()) return "n/a";
  const model::Quartiles q = model::QuartilesOf(v);
  return Fixed(q.median, digits) + " [" + Fixed(q.q1, digits) + ", " + Fixed(q.q3, digits) + "]";
}

nlohmann::json QuartileJson(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  const model::Quartiles q = model::QuartilesOf(v);
  return {{"q1", q.q1}, {"median", q.median}, {"q3", q.q3}, {"count", v.size()}};
}

std::string Percent(std::size_t part, std::size_t whole) {
  if (whole == 0) return "n/a";
  return Fixed(100.0 * static_cast<double>(part) / static_cast<double>(whole), 1) + " %";
}

struct Section4Options {
  std::size_t samples{1000};
  std::uint64_t seed{1};
  unsigned jobs{1};
  model::BoxDistribution box;  // The seed's Section 4 box.
};

// mu* and mu = 0.5 for each drawn initial condition, with the optimiser's time.
std::vector<Sample> Solve(const config::Config& cfg, const Section4Options& opt,
                          std::ostream& err) {
  std::vector<Sample> results(opt.samples);
  Progress progress(err, "section4", opt.samples, StderrIsTerminal());
  common::ParallelFor(
      opt.samples, opt.jobs,
      [&](std::size_t i) {
        const model::PlatoonState s = model::SampleBox(opt.box, opt.seed, i);
        const auto t0 = std::chrono::steady_clock::now();
        const model::MuSearchResult r = model::OptimizeMu(
            cfg.controller, cfg.horizon, cfg.acceleration_bounds, cfg.optimizer, s);
        results[i].micros =
            std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                .count();
        results[i].optimum = r.best;
        results[i].status = r.status;
        results[i].baseline = model::EvaluateCost(cfg.controller, cfg.horizon,
                                                  cfg.acceleration_bounds, s, model::kBaselineMu);
      },
      [&](std::size_t done) { progress.Update(done); });
  progress.Finish();
  return results;
}

// The samples' figures, as the table and the JSON report them.
struct Tally {
  std::vector<double> mu_all, mu_feasible, ratio_feasible, ratio_all, peak_star, peak_05, micros;
  std::vector<double> peak_star_feasible, peak_05_feasible;
  std::size_t feasible_star = 0, feasible_05 = 0, at_lo = 0, at_hi = 0;
  std::size_t beyond5 = 0, beyond5_to3 = 0, beyond5_feasible = 0, reduced40 = 0;
  std::vector<std::size_t> histogram = std::vector<std::size_t>(8, 0);
};

Tally Count(const std::vector<Sample>& results, const model::OptimizerOptions& optimizer) {
  Tally t;
  const double bin = (optimizer.mu_max - optimizer.mu_min) / 8.0;
  for (const Sample& s : results) {
    const double mu = s.optimum.mu;
    t.mu_all.push_back(mu);
    t.micros.push_back(s.micros);
    t.histogram[std::min<std::size_t>(7,
                                      static_cast<std::size_t>((mu - optimizer.mu_min) / bin))]++;
    if (mu <= optimizer.mu_min + 1e-6) ++t.at_lo;
    if (mu >= optimizer.mu_max - 1e-6) ++t.at_hi;
    if (s.optimum.feasible) {
      ++t.feasible_star;
      t.mu_feasible.push_back(mu);
      t.ratio_feasible.push_back(s.optimum.cost / s.baseline.cost);
      t.peak_star_feasible.push_back(Peak(s.optimum));
      t.peak_05_feasible.push_back(Peak(s.baseline));
    }
    if (s.baseline.feasible) ++t.feasible_05;
    t.ratio_all.push_back(s.optimum.cost / s.baseline.cost);
    const double p_star = Peak(s.optimum), p_05 = Peak(s.baseline);
    t.peak_star.push_back(p_star);
    t.peak_05.push_back(p_05);
    if (p_05 > 5.0) {
      ++t.beyond5;
      if (p_star <= 3.0) ++t.beyond5_to3;
      if (s.optimum.feasible) ++t.beyond5_feasible;
    }
    if (p_star <= 0.6 * p_05) ++t.reduced40;
  }
  return t;
}

void PrintSection4(std::ostream& o, const Tally& t, const Section4Options& opt,
                   const config::Config& cfg, double wall_s) {
  const std::size_t samples = opt.samples;
  const model::BoxDistribution& box = opt.box;
  o << "# Section 4 reproduction\n\n"
    << samples << " initial conditions, seed " << opt.seed << ", n = " << box.vehicles
    << ", s_i(0) ~ U(" << box.spacing_min_m << ", " << box.spacing_max_m << ") m, v_i(0) ~ U("
    << box.speed_min_mps << ", " << box.speed_max_mps << ") m/s; horizon " << cfg.horizon.horizon_s
    << " s, dt " << cfg.horizon.time_step_s << " s, mu in [" << cfg.optimizer.mu_min << ", "
    << cfg.optimizer.mu_max << "], bounds [" << cfg.acceleration_bounds.min_mps2 << ", "
    << cfg.acceleration_bounds.max_mps2 << "] m/s^2; " << Fixed(wall_s, 1) << " s on " << opt.jobs
    << " threads.\n\n"
    << "| figure | value (median [q1, q3]) |\n|---|---|\n"
    << "| mu* (all samples) | " << QuartileText(t.mu_all, 3) << " |\n"
    << "| mu* (feasible samples) | " << QuartileText(t.mu_feasible, 3) << " |\n"
    << "| mu* at mu_min / at mu_max | " << Percent(t.at_lo, samples) << " / "
    << Percent(t.at_hi, samples) << " |\n"
    << "| feasible at mu* | " << Percent(t.feasible_star, samples) << " |\n"
    << "| feasible at mu = 0.5 | " << Percent(t.feasible_05, samples) << " |\n"
    << "| J(mu*)/J(0.5), feasible at mu* | " << QuartileText(t.ratio_feasible, 3) << " |\n"
    << "| J(mu*)/J(0.5), all | " << QuartileText(t.ratio_all, 3) << " |\n"
    << "| peak abs accel at mu* (m/s^2) | " << QuartileText(t.peak_star, 2) << " |\n"
    << "| peak abs accel at 0.5 (m/s^2) | " << QuartileText(t.peak_05, 2) << " |\n"
    << "| peak abs accel at mu*, feasible at mu* (m/s^2) | "
    << QuartileText(t.peak_star_feasible, 2) << " |\n"
    << "| peak abs accel at 0.5, same samples (m/s^2) | " << QuartileText(t.peak_05_feasible, 2)
    << " |\n"
    << "| optimiser time per sample (ms) | " << Fixed(model::Quantile(t.micros, 0.5) / 1000.0, 1)
    << " |\n\n"
    << "Histogram of mu* (" << 8 << " bins over [" << cfg.optimizer.mu_min << ", "
    << cfg.optimizer.mu_max << "]):";
  for (std::size_t b = 0; b < t.histogram.size(); ++b) o << (b ? ", " : " ") << t.histogram[b];
  o << "\n\n## Against the seed's claims\n\n| claim | measured |\n|---|---|\n"
    << "| at mu = 0.5 peaks exceed 5 m/s^2 | in " << Percent(t.beyond5, samples)
    << " of samples |\n"
    << "| ... brought to within 3 m/s^2 at mu* | in " << Percent(t.beyond5_to3, t.beyond5)
    << " of those |\n"
    << "| ... (of those, feasible at any mu) | " << Percent(t.beyond5_feasible, t.beyond5) << " |\n"
    << "| peak reduced by more than 40 % | in " << Percent(t.reduced40, samples)
    << " of samples |\n";
}

nlohmann::json FiguresJson(const Tally& t, std::size_t samples) {
  const auto n = static_cast<double>(samples);
  const auto of_beyond5 = [&](std::size_t part) {
    return t.beyond5 ? static_cast<double>(part) / static_cast<double>(t.beyond5) : 0.0;
  };
  return {{"mu_star", QuartileJson(t.mu_all)},
          {"mu_star_feasible", QuartileJson(t.mu_feasible)},
          {"fraction_mu_at_min", static_cast<double>(t.at_lo) / n},
          {"fraction_mu_at_max", static_cast<double>(t.at_hi) / n},
          {"fraction_feasible_at_mu_star", static_cast<double>(t.feasible_star) / n},
          {"fraction_feasible_at_0_5", static_cast<double>(t.feasible_05) / n},
          {"cost_ratio_feasible", QuartileJson(t.ratio_feasible)},
          {"cost_ratio_all", QuartileJson(t.ratio_all)},
          {"peak_abs_accel_mu_star", QuartileJson(t.peak_star)},
          {"peak_abs_accel_0_5", QuartileJson(t.peak_05)},
          {"peak_abs_accel_mu_star_feasible", QuartileJson(t.peak_star_feasible)},
          {"peak_abs_accel_0_5_same_samples", QuartileJson(t.peak_05_feasible)},
          {"fraction_of_those_feasible", of_beyond5(t.beyond5_feasible)},
          {"mu_histogram", t.histogram},
          {"fraction_peak_above_5_at_0_5", static_cast<double>(t.beyond5) / n},
          {"fraction_of_those_within_3_at_mu_star", of_beyond5(t.beyond5_to3)},
          {"fraction_peak_reduced_40pct", static_cast<double>(t.reduced40) / n}};
}

nlohmann::json ToJson(const std::vector<Sample>& results, const Tally& t,
                      const Section4Options& opt, const config::Config& cfg, double wall_s) {
  nlohmann::json j;
  j["seed"] = opt.seed;
  j["samples"] = opt.samples;
  j["distribution"] = config::ToJson(opt.box);
  j["config"] = config::ToJson(cfg);
  j["wall_s"] = wall_s;
  j["threads"] = opt.jobs;
  j["figures"] = FiguresJson(t, opt.samples);
  nlohmann::json rows = nlohmann::json::array();
  for (const Sample& s : results) {
    rows.push_back({{"mu_star", s.optimum.mu},
                    {"status", model::ToString(s.status)},
                    {"cost_star", s.optimum.cost},
                    {"cost_0_5", s.baseline.cost},
                    {"feasible_0_5", s.baseline.feasible},
                    {"peak_star", Peak(s.optimum)},
                    {"peak_0_5", Peak(s.baseline)}});
  }
  j["per_sample"] = rows;
  return j;
}

}  // namespace

int RunReproduce(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags, 1);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  if (args.positional().size() != 1 || args.positional()[0] != "section4") {
    throw UsageError("expected the figure to reproduce: section4");
  }
  const config::Config cfg = ConfigFromArgs(args);
  Section4Options opt;
  opt.samples = static_cast<std::size_t>(args.GetLong("samples", 1, 10'000'000).value_or(1000));
  opt.seed = static_cast<std::uint64_t>(args.GetLong("seed", 0, 1L << 62).value_or(1));
  opt.jobs = static_cast<unsigned>(
      args.GetLong("jobs", 1, 1024).value_or(std::max(1u, std::thread::hardware_concurrency())));

  const auto start = std::chrono::steady_clock::now();
  const std::vector<Sample> results = Solve(cfg, opt, io.err);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Tally tally = Count(results, cfg.optimizer);
  PrintSection4(io.out, tally, opt, cfg, wall_s);
  if (const auto file = args.Get("out")) {
    config::WriteFileAtomically(*file, ToJson(results, tally, opt, cfg, wall_s).dump(1) + "\n");
  }
  return kExitOk;
}

}  // namespace mergemu::cli
