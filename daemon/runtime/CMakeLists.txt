# The co-simulation loop: wires the model, the coordinator and the network to a Simulation.
add_library(mergemu_runtime
  src/params.cpp
  src/road.cpp
  src/command.cpp
  src/describe_roads.cpp
  src/mixed_traffic.cpp
  src/control_loop.cpp
  src/fleet.cpp
  src/main_prediction.cpp
  src/paint.cpp
  src/latency_histogram.cpp
  src/merge_ledger.cpp
  src/served_demand.cpp
  src/trip_metrics.cpp
  src/step_clock.cpp
  src/step_view.cpp
  src/network_policy.cpp
  src/switchable_policy.cpp
  src/run_session.cpp)
target_include_directories(mergemu_runtime PUBLIC include)
target_link_libraries(mergemu_runtime
  PUBLIC mergemu_common mergemu_coordinator mergemu_net mergemu_sumo
  PRIVATE mergemu_warnings)
