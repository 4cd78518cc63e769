#include "mergemu/runtime/step_clock.hpp"

#include <algorithm>

namespace mergemu::runtime {

const char* ToString(Phase phase) {
  switch (phase) {
    case Phase::kSimulation:
      return "simulation";
    case Phase::kObserve:
      return "observe";
    case Phase::kMerges:
      return "merges";
    case Phase::kPlanning:
      return "planning";
    case Phase::kControl:
      return "control";
    case Phase::kActuate:
      return "actuate";
    case Phase::kOutputs:
      return "outputs";
  }
  return "unknown";
}

void StepClock::BeginStep() { step_s_.fill(0.0); }

void StepClock::Add(Phase phase, Clock::duration d) {
  const double s = std::chrono::duration<double>(d).count();
  step_s_[Index(phase)] += s;
  total_s_[Index(phase)] += s;
}

StepClock::StepTime StepClock::EndStep() {
  StepTime t;
  for (double s : step_s_) t.total_s += s;
  t.control_s = t.total_s - step_s_[Index(Phase::kSimulation)];
  t.longest =
      static_cast<Phase>(std::max_element(step_s_.begin(), step_s_.end()) - step_s_.begin());
  max_control_s_ = std::max(max_control_s_, t.control_s);
  return t;
}

}  // namespace mergemu::runtime
