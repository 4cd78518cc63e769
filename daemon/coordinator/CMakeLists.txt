# The on-ramp coordinator (seed Section 5): cubic merge trajectories, the earliest feasible merge
# time, main-road arrival prediction, terminal-speed and gain policies. Pure planning over plain
# structs and Eigen types: Eigen and Boost headers only, no SUMO, Asio or JSON.
add_library(mergemu_coordinator
  src/cubic.cpp
  src/params.cpp
  src/planner.cpp
  src/ramp_scheduler.cpp
  src/hold.cpp
  src/road_control.cpp
  src/arrivals.cpp
  src/cooperation.cpp
  src/cooperative_planner.cpp
  src/forecast.cpp
  src/terminal_speed.cpp
  src/zone.cpp
  src/gain_policy.cpp
  src/certificate.cpp
  src/mixed_traffic.cpp)
target_include_directories(mergemu_coordinator PUBLIC include)
target_link_libraries(mergemu_coordinator
  PUBLIC mergemu_common mergemu_model Eigen3::Eigen Boost::headers
  PRIVATE mergemu_warnings)
