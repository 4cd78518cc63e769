// Constructors of the SUMO backends, each in its own translation unit (see backend_common.hpp
// for the two over SUMO's client libraries); no SUMO headers here.
#pragma once

#include "mergemu/sumo/simulation.hpp"

namespace mergemu::sumo::detail {

[[nodiscard]] OpenResult LaunchLibtraci(const LaunchOptions& options);
[[nodiscard]] OpenResult AttachLibtraci(const AttachOptions& options,
                                        const std::function<bool()>& stop_requested);
[[nodiscard]] OpenResult LaunchLibsumo(const LaunchOptions& options);
[[nodiscard]] OpenResult LaunchTraciBatched(const LaunchOptions& options);
[[nodiscard]] OpenResult AttachTraciBatched(const AttachOptions& options,
                                            const std::function<bool()>& stop_requested);

}  // namespace mergemu::sumo::detail
