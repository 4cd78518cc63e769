// The libsumo backend: SUMO inside this process. Calls cost no round trip, and plain getters
// are faster than subscriptions here (docs/sumo.md: 1.13 against 1.54 times plain
// sumo), so every step is read with getters. libsumo holds one simulation per process. The
// only file besides backend_common.hpp that sees libsumo's headers. It is built as its own module
// (libmergemu_libsumo.so, loaded by libsumo_loader.cpp only when this backend is chosen), because
// loading libsumocpp.so costs a process about a quarter of a second of symbol relocation.
#include <libsumo/libsumo.h>

#include <atomic>
#include <memory>

#include "backend_common.hpp"
#include "backends.hpp"

namespace mergemu::sumo::detail {
namespace {

struct SumoApi {
  using Simulation = libsumo::Simulation;
  using Vehicle = libsumo::Vehicle;
  using Lane = libsumo::Lane;
  using Edge = libsumo::Edge;
};

// libsumo's state is global: a second simulation in the same process would share it.
std::atomic<bool> g_open{false};

class LibsumoSimulation final : public BackendBase<SumoApi> {
 public:
  ~LibsumoSimulation() override { Close(); }

  [[nodiscard]] Backend backend() const override { return Backend::kLibsumo; }

  Status Start(const LaunchOptions& options) {
    bool expected = false;
    if (!g_open.compare_exchange_strong(expected, true)) {
      return {StatusCode::kLaunchFailed,
              "libsumo allows one simulation per process and one is open"};
    }
    owns_slot_ = true;
    try {
      libsumo::Simulation::start(SumoArguments(options, std::nullopt));
      connected_ = true;
      end_time_s_ = libsumo::Simulation::getEndTime();
      version_ = libsumo::Simulation::getVersion().second;
      step_length_s_ = libsumo::Simulation::getDeltaT();
      ResetLists(libsumo::Simulation::getTime());
    } catch (const std::exception& e) {
      Close();
      return {StatusCode::kLaunchFailed,
              "libsumo could not load " + options.config_file + ": " + e.what()};
    }
    running_ = true;
    return {};
  }

  [[nodiscard]] Status Step() override {
    if (!running_ || EndReached()) {
      return last_error_.Ok() ? Status{StatusCode::kClosed, "the simulation is not running"}
                              : last_error_;
    }
    try {
      libsumo::Simulation::step();
      ReadWithGetters();
    } catch (const std::exception& e) {
      running_ = false;
      last_error_ = Lost(e.what());
      return last_error_;
    }
    ++counters_.steps;
    return {};
  }

  Status Close() override {
    if (connected_) {
      try {
        libsumo::Simulation::close();
      } catch (const std::exception&) {
        // Closing a simulation that failed: nothing more to release inside SUMO.
      }
      connected_ = false;
    }
    running_ = false;
    Release();
    last_error_ = {StatusCode::kClosed, "the simulation was closed"};
    return {};
  }

 private:
  Status Lost(const std::string& what) override {
    // In-process there is no connection to lose: an exception out of step() means SUMO stopped
    // (its end time, or an error it cannot continue from).
    try {
      if (!libsumo::Simulation::isLoaded()) return {StatusCode::kSimulationEnded, what};
    } catch (const std::exception&) {
      // Fall through: report what step() said.
    }
    return {StatusCode::kConnectionLost, "libsumo: " + what};
  }

  void Release() {
    if (owns_slot_) g_open = false;
    owns_slot_ = false;
  }

  bool owns_slot_{false};
};

}  // namespace

}  // namespace mergemu::sumo::detail

// The module's one entry point, looked up by libsumo_loader.cpp (C linkage: a plain name for
// dlsym; the types on either side are the same headers built by the same compiler).
extern "C" [[gnu::visibility("default")]] void mergemu_launch_libsumo(
    const mergemu::sumo::LaunchOptions* options, mergemu::sumo::OpenResult* out) {
  using mergemu::sumo::detail::LibsumoSimulation;
  auto simulation = std::make_unique<LibsumoSimulation>();
  mergemu::sumo::Status status = simulation->Start(*options);
  if (!status.Ok()) {
    *out = {std::move(status), nullptr};
    return;
  }
  *out = {{}, std::move(simulation)};
}
