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
  const auto samples =
      static_cast<std::size_t>(args.GetLong("samples", 1, 10'000'000).value_or(1000));
  const auto seed = static_cast<std::uint64_t>(args.GetLong("seed", 0, 1L << 62).value_or(1));
  const auto jobs = static_cast<unsigned>(
      args.GetLong("jobs", 1, 1024).value_or(std::max(1u, std::thread::hardware_concurrency())));
  const model::BoxDistribution box;  // The seed's Section 4 box.

  std::vector<Sample> results(samples);
  Progress progress(io.err, "section4", samples, StderrIsTerminal());
  const auto start = std::chrono::steady_clock::now();
  common::ParallelFor(
      samples, jobs,
      [&](std::size_t i) {
        const model::PlatoonState s = model::SampleBox(box, seed, i);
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
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::vector<double> mu_all, mu_feasible, ratio_feasible, ratio_all, peak_star, peak_05, micros;
  std::vector<double> peak_star_feasible, peak_05_feasible;
  std::size_t feasible_star = 0, feasible_05 = 0, at_lo = 0, at_hi = 0;
  std::size_t beyond5 = 0, beyond5_to3 = 0, beyond5_feasible = 0, reduced40 = 0;
  std::vector<std::size_t> histogram(8, 0);
  const double bin = (cfg.optimizer.mu_max - cfg.optimizer.mu_min) / 8.0;
  for (const Sample& s : results) {
    const double mu = s.optimum.mu;
    mu_all.push_back(mu);
    micros.push_back(s.micros);
    histogram[std::min<std::size_t>(7,
                                    static_cast<std::size_t>((mu - cfg.optimizer.mu_min) / bin))]++;
    if (mu <= cfg.optimizer.mu_min + 1e-6) ++at_lo;
    if (mu >= cfg.optimizer.mu_max - 1e-6) ++at_hi;
    if (s.optimum.feasible) {
      ++feasible_star;
      mu_feasible.push_back(mu);
      ratio_feasible.push_back(s.optimum.cost / s.baseline.cost);
      peak_star_feasible.push_back(Peak(s.optimum));
      peak_05_feasible.push_back(Peak(s.baseline));
    }
    if (s.baseline.feasible) ++feasible_05;
    ratio_all.push_back(s.optimum.cost / s.baseline.cost);
    const double p_star = Peak(s.optimum), p_05 = Peak(s.baseline);
    peak_star.push_back(p_star);
    peak_05.push_back(p_05);
    if (p_05 > 5.0) {
      ++beyond5;
      if (p_star <= 3.0) ++beyond5_to3;
      if (s.optimum.feasible) ++beyond5_feasible;
    }
    if (p_star <= 0.6 * p_05) ++reduced40;
  }

  std::ostream& o = io.out;
  o << "# Section 4 reproduction\n\n"
    << samples << " initial conditions, seed " << seed << ", n = " << box.vehicles
    << ", s_i(0) ~ U(" << box.spacing_min_m << ", " << box.spacing_max_m << ") m, v_i(0) ~ U("
    << box.speed_min_mps << ", " << box.speed_max_mps << ") m/s; horizon " << cfg.horizon.horizon_s
    << " s, dt " << cfg.horizon.time_step_s << " s, mu in [" << cfg.optimizer.mu_min << ", "
    << cfg.optimizer.mu_max << "], bounds [" << cfg.acceleration_bounds.min_mps2 << ", "
    << cfg.acceleration_bounds.max_mps2 << "] m/s^2; " << Fixed(wall_s, 1) << " s on " << jobs
    << " threads.\n\n"
    << "| figure | value (median [q1, q3]) |\n|---|---|\n"
    << "| mu* (all samples) | " << QuartileText(mu_all, 3) << " |\n"
    << "| mu* (feasible samples) | " << QuartileText(mu_feasible, 3) << " |\n"
    << "| mu* at mu_min / at mu_max | " << Percent(at_lo, samples) << " / "
    << Percent(at_hi, samples) << " |\n"
    << "| feasible at mu* | " << Percent(feasible_star, samples) << " |\n"
    << "| feasible at mu = 0.5 | " << Percent(feasible_05, samples) << " |\n"
    << "| J(mu*)/J(0.5), feasible at mu* | " << QuartileText(ratio_feasible, 3) << " |\n"
    << "| J(mu*)/J(0.5), all | " << QuartileText(ratio_all, 3) << " |\n"
    << "| peak abs accel at mu* (m/s^2) | " << QuartileText(peak_star, 2) << " |\n"
    << "| peak abs accel at 0.5 (m/s^2) | " << QuartileText(peak_05, 2) << " |\n"
    << "| peak abs accel at mu*, feasible at mu* (m/s^2) | " << QuartileText(peak_star_feasible, 2)
    << " |\n"
    << "| peak abs accel at 0.5, same samples (m/s^2) | " << QuartileText(peak_05_feasible, 2)
    << " |\n"
    << "| optimiser time per sample (ms) | " << Fixed(model::Quantile(micros, 0.5) / 1000.0, 1)
    << " |\n\n"
    << "Histogram of mu* (" << 8 << " bins over [" << cfg.optimizer.mu_min << ", "
    << cfg.optimizer.mu_max << "]):";
  for (std::size_t b = 0; b < histogram.size(); ++b) o << (b ? ", " : " ") << histogram[b];
  o << "\n\n## Against the seed's claims\n\n| claim | measured |\n|---|---|\n"
    << "| at mu = 0.5 peaks exceed 5 m/s^2 | in " << Percent(beyond5, samples) << " of samples |\n"
    << "| ... brought to within 3 m/s^2 at mu* | in " << Percent(beyond5_to3, beyond5)
    << " of those |\n"
    << "| ... (of those, feasible at any mu) | " << Percent(beyond5_feasible, beyond5) << " |\n"
    << "| peak reduced by more than 40 % | in " << Percent(reduced40, samples) << " of samples |\n";

  if (const auto file = args.Get("out")) {
    nlohmann::json j;
    j["seed"] = seed;
    j["samples"] = samples;
    j["distribution"] = config::ToJson(box);
    j["config"] = config::ToJson(cfg);
    j["wall_s"] = wall_s;
    j["threads"] = jobs;
    j["figures"] = {{"mu_star", QuartileJson(mu_all)},
                    {"mu_star_feasible", QuartileJson(mu_feasible)},
                    {"fraction_mu_at_min", static_cast<double>(at_lo) / samples},
                    {"fraction_mu_at_max", static_cast<double>(at_hi) / samples},
                    {"fraction_feasible_at_mu_star", static_cast<double>(feasible_star) / samples},
                    {"fraction_feasible_at_0_5", static_cast<double>(feasible_05) / samples},
                    {"cost_ratio_feasible", QuartileJson(ratio_feasible)},
                    {"cost_ratio_all", QuartileJson(ratio_all)},
                    {"peak_abs_accel_mu_star", QuartileJson(peak_star)},
                    {"peak_abs_accel_0_5", QuartileJson(peak_05)},
                    {"peak_abs_accel_mu_star_feasible", QuartileJson(peak_star_feasible)},
                    {"peak_abs_accel_0_5_same_samples", QuartileJson(peak_05_feasible)},
                    {"fraction_of_those_feasible",
                     beyond5 ? static_cast<double>(beyond5_feasible) / beyond5 : 0.0},
                    {"mu_histogram", histogram},
                    {"fraction_peak_above_5_at_0_5", static_cast<double>(beyond5) / samples},
                    {"fraction_of_those_within_3_at_mu_star",
                     beyond5 ? static_cast<double>(beyond5_to3) / beyond5 : 0.0},
                    {"fraction_peak_reduced_40pct", static_cast<double>(reduced40) / samples}};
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
    config::WriteFileAtomically(*file, j.dump(1) + "\n");
  }
  return kExitOk;
}

}  // namespace mergemu::cli
