// Wall time of the control loop by phase: one scoped timer per phase of a step, the step's
// total and its longest phase, and the totals over the run.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>

namespace mergemu::runtime {

// The phases of ControlLoop::StepOnce, in their order.
enum class Phase {
  kSimulation,  // Simulation::Step(): SUMO's move and the reads (the round trip on libtraci).
  kObserve,     // Accounting, crossings, the step's view of both roads.
  kMerges,      // Gains of the control zone at a merge, merge windows that ended.
  kPlanning,    // The main road's predicted crossings and the ramp's schedule.
  kControl,     // The acceleration of every driven vehicle (cruise law, plan, hold).
  kActuate,     // Checked speed commands sent to the simulation.
  kOutputs,     // The observer (trajectory rows).
};
inline constexpr std::size_t kPhaseCount = 7;

[[nodiscard]] const char* ToString(Phase phase);

class StepClock {
 public:
  using Clock = std::chrono::steady_clock;

  // Adds the time from construction to destruction to its phase of the current step.
  class Scope {
   public:
    Scope(StepClock& clock, Phase phase) : clock_(clock), phase_(phase), start_(Clock::now()) {}
    ~Scope() { clock_.Add(phase_, Clock::now() - start_); }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    StepClock& clock_;
    Phase phase_;
    Clock::time_point start_;
  };

  struct StepTime {
    double total_s{0.0};    // The sum of its phases.
    double control_s{0.0};  // All but Simulation::Step().
    Phase longest{Phase::kSimulation};
  };

  void BeginStep();
  // Closes the step (a step the simulation failed is not closed: its phases count in the
  // totals only).
  StepTime EndStep();

  [[nodiscard]] double total_s(Phase phase) const { return total_s_[Index(phase)]; }
  // The longest step's time outside Simulation::Step().
  [[nodiscard]] double max_control_s() const { return max_control_s_; }

 private:
  static constexpr std::size_t Index(Phase p) { return static_cast<std::size_t>(p); }
  void Add(Phase phase, Clock::duration d);

  std::array<double, kPhaseCount> step_s_{};
  std::array<double, kPhaseCount> total_s_{};
  double max_control_s_{0.0};
};

}  // namespace mergemu::runtime
