// How a SUMO simulation is started or joined: the backend, the launch options and the attach
// options. Plain structs with SI units in the names and defaults in one place; no SUMO headers.
//
// The launch options always add the flags the co-simulation relies on (docs/sumo.md):
//   --step-method.ballistic true       a position update is the exact double integrator, so
//                                      setSpeed(v + a dt) realises the acceleration a;
//   --collision.mingap-factor 0        only real overlaps count as collisions;
//   --collision.action warn            collisions stay visible and nobody is removed;
//   --seed S, --step-length dt         every random draw of SUMO from a recorded seed.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"

namespace mergemu::sumo {

enum class Backend {
  kLibtraci,  // A `sumo` process over a TraCI socket (libtracicpp); reads by subscription.
  kLibsumo,   // SUMO in this process (libsumocpp); one simulation per process, plain getters.
  // A `sumo` process over TraCI spoken by this project over Boost.Asio: a step's commands go in
  // the step's message (one round trip a step with one client); reads by subscription.
  kTraciBatched,
  kFake,  // FakeSimulation, constructed directly by tests; Launch() rejects it.
};

// The selectable backends by name (the fake is constructed directly, never chosen).
inline constexpr common::EnumName<Backend> kBackendNames[] = {
    {Backend::kLibtraci, "libtraci"},
    {Backend::kLibsumo, "libsumo"},
    {Backend::kTraciBatched, "traci-batched"}};
constexpr std::span<const common::EnumName<Backend>> EnumNames(Backend) { return kBackendNames; }

[[nodiscard]] const char* ToString(Backend backend);
// "libtraci", "libsumo" or "traci-batched"; nullopt for anything else (the fake is not
// selectable).
[[nodiscard]] std::optional<Backend> ParseBackend(std::string_view text);

struct LaunchOptions {
  std::string binary{"sumo"};  // Looked up on PATH unless it contains a '/'.
  std::string config_file;     // The scenario's .sumocfg (required).
  double step_length_s{0.1};   // --step-length.
  std::uint64_t seed{42};      // --seed (SUMO takes an int: at most 2^31 - 1).
  bool ballistic{true};        // --step-method.ballistic.
  double collision_mingap_factor{0.0};
  std::string collision_action{"warn"};  // none | warn | teleport | remove.
  // --time-to-teleport: a vehicle standing this long is teleported; <= 0 disables it (-1).
  double time_to_teleport_s{300.0};
  std::optional<double> end_time_s;  // --end; the .sumocfg's value when unset.
  // libtraci: where the child's stdout and stderr go ("" discards them). libsumo: --log FILE,
  // which copies SUMO's messages there; its warnings still reach this process's stderr.
  std::string output_file;
  // False passes --no-warnings (SUMO prints one line per collision, emergency brake and
  // teleport; the boundary reports them as lists anyway). Needed to keep a libsumo run quiet.
  bool sumo_warnings{true};
  // libtraci and traci-batched: --num-clients and this client's setOrder for co-simulation.
  int num_clients{1};
  int client_order{1};
  double connect_timeout_s{30.0};       // libtraci only: how long to wait for the port.
  std::vector<std::string> extra_args;  // Appended verbatim after the options above.

  // The fields a config sets. config_file and seed come from the scenario and the run,
  // end_time_s and sumo_warnings from the command line; ballistic and collision_mingap_factor
  // are what the co-simulation relies on.
  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(binary));
    a->Visit(MERGEMU_NVP(step_length_s));
    a->Visit(MERGEMU_NVP(time_to_teleport_s));
    a->Visit(MERGEMU_NVP(collision_action));
    a->Visit(MERGEMU_NVP(output_file));
    a->Visit(MERGEMU_NVP(num_clients));
    a->Visit(MERGEMU_NVP(client_order));
    a->Visit(MERGEMU_NVP(connect_timeout_s));
    a->Visit(MERGEMU_NVP(extra_args));
  }
  // Nothing when every value is usable (config_file set); otherwise the first bad field.
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Joining a `sumo` that someone else started with --remote-port (libtraci or traci-batched).
struct AttachOptions {
  Backend backend{Backend::kLibtraci};  // libtraci or traci-batched.
  std::string host{"localhost"};
  int port{8813};
  int retries{10};               // Further attempts after the first, retry_interval_s apart.
  double retry_interval_s{1.0};  // libtraci's own wait between attempts is fixed at 1 s.
  int client_order{1};           // Simulation::setOrder; must be unique among the clients.
  // sumo's --num-clients, which TraCI does not tell: traci-batched sends a step's commands with
  // the step only when it is 1 (otherwise their answers would go to another client).
  int num_clients{1};
  // Bound on each wait of the check before attaching (connect, the version request's answer):
  // a peer that is silent this long is not taken for SUMO.
  double handshake_timeout_s{10.0};

  // backend, client_order and num_clients are the config's sumo section's (one per client,
  // whether it launches or attaches).
  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(host));
    a->Visit(MERGEMU_NVP(port));
    a->Visit(MERGEMU_NVP(retries));
    a->Visit(MERGEMU_NVP(retry_interval_s));
    a->Visit(MERGEMU_NVP(handshake_timeout_s));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Resolves a program name on PATH as execvp would (a name with '/' is taken as a path); empty
// when nothing executable matches. Tests use it to say clearly that `sumo` is missing.
[[nodiscard]] std::string FindProgram(const std::string& name);

// The command line for a launch: binary, -c config, the fixed co-simulation flags, then the
// extra arguments. `remote_port` adds --remote-port and --num-clients (libtraci); nullopt is for
// libsumo, which runs in this process.
[[nodiscard]] std::vector<std::string> SumoArguments(const LaunchOptions& options,
                                                     std::optional<int> remote_port);

}  // namespace mergemu::sumo
