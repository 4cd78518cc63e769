// --main-flow / --ramp-flow, shared by `mergemu run` and `mergemu batch`: any number is read, so
// that a bad one is named with what was expected (the insertion limit is checked once the
// scenario is known; config/demand.hpp).
#pragma once

#include <string>

namespace mergemu::cli {

// The rate `text` of flag `flag` ("main-flow"): a finite number >= 0 in veh/s, else UsageError
// "--main-flow = TEXT: expected ...".
[[nodiscard]] double ParseFlowFlag(const std::string& flag, const std::string& text);

}  // namespace mergemu::cli
