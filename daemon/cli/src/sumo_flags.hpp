// The `run` flags that reach SUMO itself: --gui (sumo-gui, vehicles coloured by role) and SUMO's
// own outputs (--fcd-output, --tripinfo-output, --emission-output), passed to SUMO as its own
// options (appended to sumo.extra_args, where the config can give them too). Checked before SUMO
// starts: an output in a missing folder, a GUI without a display, with libsumo or when
// attaching stop with exit 2 naming the flag.
#pragma once

#include <vector>

#include "args.hpp"
#include "mergemu/config/config.hpp"

namespace mergemu::cli {

// The flags' specs, for a command's flag list and help.
[[nodiscard]] const std::vector<FlagSpec>& SumoFlagSpecs();

// Applies the flags over cfg.sumo.launch; throws UsageError naming the flag. --gui also asks
// the caller to colour vehicles by role (it reads args.Has("gui")).
void ApplySumoFlags(const Args& args, config::Config& cfg);

}  // namespace mergemu::cli
