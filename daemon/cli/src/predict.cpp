#include <chrono>
#include <cmath>
#include <memory>
#include <ostream>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/net/mu_ensemble.hpp"
#include "mergemu/runtime/network_policy.hpp"
#include "net_paths.hpp"

namespace mergemu::cli {
namespace {

const std::vector<FlagSpec> kFlags = {
    {"weights", "FILE",
     std::string("network weights (default ") + kDefaultWeights +
         ", relative to the current directory)"},
    {"input", "FILE", "read initial conditions from FILE instead of standard input"},
    {"config", "FILE", "JSON config; must match the parameters the weights were trained for"},
    {"certified", "",
     "print the learned policy's certified decision (the daemon's code, docs/network.md)"},
};

constexpr const char* kHelp =
    "usage: mergemu predict [--weights FILE] [--input FILE] [--config FILE] [--certified]\n\n"
    "Reads one initial condition per line, {\"positions\": [m...], \"speeds\": [m/s...]}\n"
    "(leader first; absolute or relative positions), as for simulate, and writes the mu\n"
    "network's gain for it: {\"mu\", \"micros\"} (micros: the time of the prediction alone),\n"
    "and for an ensemble file its members' \"spread\", max ln mu_k - min ln mu_k.\n"
    "Zones of fewer than 7 vehicles are padded behind with neutral vehicles; of more, the 7\n"
    "around the tightest pair are used (docs/network.md).\n"
    "With --certified: the gain the learned policy assigns after its certificate,\n"
    "{\"mu\", \"decision\" (closed_form, network, refined, optimiser or baseline),\n"
    "\"cost\" (J at mu), \"cost_at_baseline\" (J at coordinator.gain.certificate.baseline_mu),\n"
    "\"micros\" (the whole decision)}; a cost is null where the run left the state space.\n\n"
    "flags:\n";

// JSON has no infinity or NaN.
nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

// The certified decision for one zone, timed as the daemon times it (policy_latency_s).
nlohmann::json CertifiedLine(const coordinator::CertifiedGainPolicy& policy,
                             const model::PlatoonState& zone) {
  const auto start = std::chrono::steady_clock::now();
  const coordinator::CertifiedGain c = policy.Certify(zone);
  const auto micros =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  if (c.status == coordinator::CertificateStatus::kInvalidInput) {
    throw config::ConfigError("zone", "(this line)", c.message);
  }
  return {{"mu", c.mu},
          {"decision", coordinator::ToString(c.source)},
          {"cost", Finite(c.at_mu.cost)},
          {"cost_at_baseline", Finite(c.at_baseline.cost)},
          {"micros", micros}};
}

}  // namespace

int RunPredict(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  const config::NetworkSet set =
      config::LoadNetworkSet(args.Get("weights").value_or(kDefaultWeights));
  config::CheckTrainedFor(set, cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                          cfg.optimizer);
  const net::MuEnsemble network = set.Ensemble();
  const bool certified = args.Has("certified");
  if (certified) {
    config::CheckMu(cfg.coordinator.gain.certificate.baseline_mu,
                    "coordinator.gain.certificate.baseline_mu", cfg.optimizer);
  }
  const coordinator::CertifiedGainPolicy policy(
      std::make_unique<runtime::NetworkGainPolicy>(network),
      coordinator::CertificateModel{cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                                    cfg.optimizer, cfg.coordinator.gain.certificate});
  InputSource input(args, io.in);
  return ForEachJsonLine(input.stream(), io.err, "predict", [&](const nlohmann::json& j) {
    const config::InitialCondition ic =
        config::ParseInitialCondition(j, cfg.controller, cfg.optimizer);
    if (ic.mu.size() > 0) {
      throw config::ConfigError("mu", config::Show(j["mu"]), "no \"mu\" on predict's input lines");
    }
    if (certified) {
      WriteLine(io.out, CertifiedLine(policy, ic.state));
      return;
    }
    const auto start = std::chrono::steady_clock::now();
    const net::EnsemblePrediction p = network.Predict(ic.state);
    const auto micros =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    nlohmann::json line = {{"mu", p.mu}, {"micros", micros}};
    if (set.ensemble) line["spread"] = p.spread;
    WriteLine(io.out, line);
  });
}

}  // namespace mergemu::cli
